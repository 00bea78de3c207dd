"""Live tuning for a Python control law: the parameters it declares (:class:`Parameter`), served
on ``<ns>/parameters/controller`` as the Rust runner serves a law's, so that ``hil tune``, a
scenario's ``set`` event and ``bench.tune`` change them during a run.

The payloads mirror ``bridge/src/params.rs`` (``ParamRequest`` 56 bytes, ``ParamReply`` 120
bytes, ``#[repr(C)]``). A change is checked against its parameter's range, applied just before
the step of the sample it applies from (never within one) and answered with that sample's
``seq``, its tick.
"""

import ctypes
import math

u32, u64, f64 = ctypes.c_uint32, ctypes.c_uint64, ctypes.c_double

NAME_LEN = 32
UNIT_LEN = 16
#: ``at_tick`` of a request for the next tick boundary.
NEXT_TICK = (1 << 64) - 1
#: Most changes a summary lists (the rest are counted), as the Rust runner.
MAX_CHANGES_LISTED = 1024
PARAM_MAX_CLIENTS = 8
PARAM_MAX_ACTIVE_REQUESTS = 16
PARAM_MAX_REPLIES = 64
PARAM_OWNERS = 2
PARAM_CHANGES_MAX_SUBSCRIBERS = 4
PARAM_CHANGES_BUFFER = 256
#: Most requests taken at one look, and most changes waiting for their tick.
MAX_PER_LOOK = 4
MAX_WAITING = 16

LIST, GET, SET = 0, 1, 2
OK, APPLIED, UNKNOWN, OUT_OF_RANGE, REFUSED = 0, 1, 2, 3, 4


class ParamRequest(ctypes.Structure):
    """A request to a parameter's owner (56 bytes, alignment 8)."""

    _fields_ = [
        ("op", u32),
        ("reserved", u32),
        ("name", ctypes.c_char * NAME_LEN),
        ("value", f64),
        ("at_tick", u64),
    ]

    @classmethod
    def type_name(cls):
        """The Rust type name, as iceoryx2 must see it."""
        return "resonant_eha::ParamRequest::v1"


class ParamReply(ctypes.Structure):
    """One reply (120 bytes, alignment 8)."""

    _fields_ = [
        ("status", u32),
        ("index", u32),
        ("count", u32),
        ("reserved", u32),
        ("name", ctypes.c_char * NAME_LEN),
        ("unit", ctypes.c_char * UNIT_LEN),
        ("range", ctypes.c_char * UNIT_LEN),
        ("value", f64),
        ("previous", f64),
        ("min", f64),
        ("max", f64),
        ("tick", u64),
    ]

    @classmethod
    def type_name(cls):
        """The Rust type name, as iceoryx2 must see it."""
        return "resonant_eha::ParamReply::v1"


def _number(v):
    """A bound as the Rust ranges print it (``inf``, ``18``, ``0.5``)."""
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return str(int(v)) if v == int(v) and abs(v) < 1e15 else repr(v)


class Parameter:
    """A parameter the law lets ``hil tune`` change: ``value`` is what the law reads at each step.

    The range is ``[low, high]``, or ``[low, high)`` with ``below=True``; a value outside it, or
    not finite, is refused. The name is at most 32 ASCII characters, the unit 16.
    """

    def __init__(self, name, value, low, high, *, unit="1", below=False):
        if not (0 < len(name) <= NAME_LEN and name.isascii()) or not (len(unit) <= UNIT_LEN and unit.isascii()):
            raise ValueError(f"parameter {name!r}: a name of 1 to 32 ASCII characters, a unit of at most 16")
        if not (low <= high) or math.isnan(low) or math.isnan(high):
            raise ValueError(f"parameter {name!r}: low {low} must be at most high {high}")
        self.name, self.unit, self.low, self.high, self.below = name, unit, float(low), float(high), below
        if not self.admits(float(value)):
            raise ValueError(f"parameter {name!r}: its value {value} must be within {self.range_text()}")
        self.value = float(value)

    def admits(self, v):
        """Whether ``v`` is within the range (and finite)."""
        if not math.isfinite(v) or v < self.low:
            return False
        return v < self.high if self.below else v <= self.high

    def range_text(self):
        """The range as the replies carry it: ``[0, 1]``, ``[0.001, 500)``; an infinite end is
        open, as the Rust ranges print it (``(-inf, inf)``: any finite number)."""
        low = "(" if math.isinf(self.low) else "["
        high = ")" if self.below or math.isinf(self.high) else "]"
        return f"{low}{_number(self.low)}, {_number(self.high)}{high}"

    def reply(self, status=OK):
        """A reply about it, its value now."""
        return ParamReply(
            status, 0, 1, 0, self.name.encode(), self.unit.encode(), self.range_text().encode()[:UNIT_LEN],
            self.value, 0.0, self.low, self.high, 0,
        )


class Tuning:
    """The parameter service of a Python controller, and the changes it applied."""

    def __init__(self, iox, node, ns, parameters):
        self.params = list(parameters)
        names = [p.name for p in self.params]
        if len(set(names)) != len(names):
            raise ValueError(f"parameters: a name twice in {names}")
        if len(names) > PARAM_MAX_REPLIES:
            raise ValueError(f"parameters: at most {PARAM_MAX_REPLIES}, got {len(names)}")
        self.by_name = {p.name: i for i, p in enumerate(self.params)}
        service = (
            node.service_builder(iox.ServiceName.new(f"{ns}/parameters/controller"))
            .request_response(ParamRequest, ParamReply)
            .max_servers(1)
            .max_clients(PARAM_MAX_CLIENTS)
            .max_active_requests_per_client(PARAM_MAX_ACTIVE_REQUESTS)
            .max_response_buffer_size(PARAM_MAX_REPLIES)
            .open_or_create()
        )
        changes = (
            node.service_builder(iox.ServiceName.new(f"{ns}/parameter_changes"))
            .publish_subscribe(ParamReply)
            .max_publishers(PARAM_OWNERS)
            .max_subscribers(PARAM_CHANGES_MAX_SUBSCRIBERS)
            .history_size(0)
            .subscriber_max_buffer_size(PARAM_CHANGES_BUFFER)
            .enable_safe_overflow(True)
            .open_or_create()
        )
        self._services = (service, changes)
        self.server = service.server_builder().create()
        self.announcer = changes.publisher_builder().create()
        self.waiting = []  # [active request, index, value, at_tick or None, reply or None]
        self.applied = []
        self.not_listed = self.refused = self.replies_lost = 0

    def _send(self, active, reply):
        try:
            active.send_copy(reply)
        except Exception:  # the asker gone or full: its affair, counted
            self.replies_lost += 1

    def _refuse(self, active, reply, status):
        self.refused += 1
        reply.status = status
        self._send(active, reply)

    def look(self, next_tick):
        """Takes the requests waiting (a few): a list or a read answered at once, a change
        checked and queued for its tick (``next_tick`` is the next sample's)."""
        for _ in range(MAX_PER_LOOK):
            try:
                active = self.server.receive()
            except Exception:
                self.replies_lost += 1
                return
            if active is None:
                return
            self._take(active, next_tick)

    def _take(self, active, next_tick):
        r = active.payload().contents
        op, name, value, at_tick = r.op, r.name, r.value, r.at_tick
        if op == LIST:
            if not self.params:
                self._send(active, ParamReply(count=0))
            for i, p in enumerate(self.params):
                reply = p.reply()
                reply.index, reply.count = i, len(self.params)
                self._send(active, reply)
            return
        try:
            index = self.by_name.get(name.decode("ascii"))
        except UnicodeDecodeError:
            index = None
        if index is None or op not in (GET, SET):
            asked = ParamReply(name=name, count=1)
            return self._refuse(active, asked, UNKNOWN if index is None else REFUSED)
        p = self.params[index]
        now = p.reply()
        if op == GET:
            return self._send(active, now)
        if not p.admits(value):
            return self._refuse(active, now, OUT_OF_RANGE)
        at = None if at_tick == NEXT_TICK else at_tick
        if len(self.waiting) >= MAX_WAITING or (at is not None and at < next_tick):
            now.tick = next_tick
            return self._refuse(active, now, REFUSED)
        self.waiting.append([active, index, value, at, None])

    def apply_due(self, seq):
        """Before the law steps sample ``seq``: applies the changes due at it."""
        for w in self.waiting:
            if w[4] is not None or (w[3] is not None and w[3] > seq):
                continue
            p = self.params[w[1]]
            previous, p.value = p.value, w[2]
            if len(self.applied) < MAX_CHANGES_LISTED:
                self.applied.append(
                    {"name": p.name, "value": p.value, "previous": previous, "tick": seq, "at_tick": w[3]}
                )
            else:
                self.not_listed += 1
            reply = p.reply(APPLIED)
            reply.previous, reply.tick = previous, seq
            w[4] = reply

    def answer_applied(self):
        """After the sample's command went: answers the changes applied to it."""
        done = [w for w in self.waiting if w[4] is not None]
        if not done:
            return
        self.waiting = [w for w in self.waiting if w[4] is None]
        for active, _, _, _, reply in done:
            self._send(active, reply)
            try:
                # An announcement names its owner: 1, the controller.
                announced = ParamReply.from_buffer_copy(reply)
                announced.reserved = 1
                self.announcer.send_copy(announced)
            except Exception:
                self.replies_lost += 1

    def summary(self):
        """The summary's keys of live tuning, as the Rust controller writes them."""
        return {
            "parameter_changes": self.applied,
            "parameter_changes_not_listed": self.not_listed,
            "parameter_requests_refused": self.refused,
            "parameter_replies_lost": self.replies_lost,
        }
