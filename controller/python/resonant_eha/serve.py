"""``serve``: runs a user's control law behind the bridge, over iceoryx2 shared memory.

The loop busy-polls the sensor subscriber, answers the newest sample with one command (numbered
and stamped), answers handshakes, keeps the books on every sample, and writes the controller
summary (the Rust ``ControllerSummary``) at the end.
"""

import ctypes
import gc
import json
import math
import os
import signal
import sys
import time

from .latency import Histogram
from .params import Tuning
from .sample import Command, CommandFlags, SensorFlags, SensorSample

DEFAULT_NAMESPACE = "resonant-eha"
SENSOR_MAX_SUBSCRIBERS = 8
SENSOR_MAX_BUFFER = 4096
CONTROLLER_SENSOR_BUFFER = 64
COMMAND_MAX_SUBSCRIBERS = 4
COMMAND_MAX_BUFFER = 4096
EVENT_MAX_PORTS = 4
#: Numbers further ahead than this are a jump of the sender, not a loss (as the Rust tracker).
MAX_GAP = 360_000_000
#: After this long without a sample in a run, look whether the plant is still alive, ns.
PLANT_TIMEOUT_NS = 1_000_000_000
#: Re-count the command-ready listeners every this many commands (and at every handshake).
LISTENER_REFRESH = 64
#: How often the idle loop looks for parameter requests, ns (as the Rust runner).
TUNING_LOOK_NS = 50_000

_SAMPLE_SIZE = ctypes.sizeof(SensorSample)
_NOW = time.clock_gettime_ns
_MONOTONIC = time.CLOCK_MONOTONIC
_END_OF_RUN = SensorFlags.END_OF_RUN
_HANDSHAKE = SensorFlags.HANDSHAKE
_BACKLOG = SensorFlags.BACKLOG


def _check_namespace(ns):
    ok = 0 < len(ns) <= 64 and all(c.isascii() and (c.isalnum() or c in "-_") for c in ns)
    if not ok:
        raise ValueError(f"namespace {ns!r}: use 1 to 64 letters, digits, '-' and '_'")
    return ns


def _check_domain(domain):
    """A domain name (letters, digits and '-', at most 32; empty: iceoryx2's default) as
    iceoryx2's file prefix, the bench's rule: ``iox2_`` for the default, ``hil_<domain>_``."""
    ok = len(domain) <= 32 and all(c.isascii() and (c.isalnum() or c == "-") for c in domain)
    if not ok:
        raise ValueError(f"domain {domain!r}: use at most 32 letters, digits and '-'")
    return f"hil_{domain}_" if domain else "iox2_"


def _is_finite(s):
    """Whether the simulated time and all eight channels are finite (x*0 is 0 for finite x,
    NaN otherwise, so the sum is finite exactly when every term is)."""
    c = s.channels
    return math.isfinite(
        s.sim_time_s * 0.0
        + c.load_cell_force_n * 0.0
        + c.p1_pa * 0.0
        + c.p2_pa * 0.0
        + c.resolver_angle_rad * 0.0
        + c.test_machine_position_m * 0.0
        + c.cylinder_extension_m * 0.0
        + c.motor_speed_rad_per_s * 0.0
        + c.motor_current_a * 0.0
    )


def write_json_atomic(path, data):
    """Writes ``data`` as JSON to ``path`` via a temporary file and ``os.replace``."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    tmp = f"{path}.tmp.{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)


class _Accounts:
    """The books on the samples received and the commands sent (as the Rust controller's)."""

    def __init__(self):
        self.received = self.lost = self.before_join = self.skipped = self.duplicates = 0
        self.sent = self.rejected = self.limited = 0
        self.run_sent = 0  # commands sent in this plant run: the next command's seq
        self.plant_runs = self.end_markers = self.plant_losses = 0
        self.last = None  # last seq seen in this run
        self.handshaken = False  # this controller answered the handshake of the coming run

    def sequence(self, seq):
        """Accounts one received sample's ``seq``: gaps are lost, a new run is counted; returns
        False for a repeat of the last number (the same sample again: not answered twice)."""
        last = self.last
        if last is not None and seq == last:
            self.duplicates += 1
            return False
        self.last = seq
        if last is None or seq < last:  # first of a run, or the plant counts again
            self.plant_runs += 1
            skipped = seq if seq <= MAX_GAP else 0
            if self.handshaken:
                self.lost += skipped  # we were there from sample 0: the first ones were lost
            else:
                self.before_join += skipped
            self.handshaken = False
        elif seq - last - 1 <= MAX_GAP:
            self.lost += seq - last - 1
        return True

    def handshake(self):
        """The plant asked for a controller: a new run starts after this."""
        self.handshaken = True
        self.last = None
        self.run_sent = 0  # each plant run's commands are numbered from 0

    def end_of_run(self, count):
        """The end-of-run marker: its ``seq`` is the number of samples of the run."""
        if self.last is not None:
            tail = count - self.last - 1 if count > self.last else 0
            self.lost += tail if tail <= MAX_GAP else 0
        elif count <= MAX_GAP:
            if self.handshaken:
                self.lost += count
            else:
                self.before_join += count
        self.last = None
        self.handshaken = False
        self.end_markers += 1


class _Stop:
    """SIGINT/SIGTERM set a flag; the loop checks it at every poll."""

    def __init__(self):
        self.requested = False
        self.saved = {}

    def __call__(self, signum, frame):
        self.requested = True

    def install(self):
        try:
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.saved[sig] = signal.signal(sig, self)
            return True
        except ValueError:  # not the main thread: signals stay as they are
            return False

    def restore(self):
        for sig, handler in self.saved.items():
            signal.signal(sig, handler)


class _Transport:
    """The controller's end: node ``<ns>/controller``, the sensor subscriber, the command
    publisher and the command-ready notifier."""

    def __init__(self, ns, prefix, parameters):
        import iceoryx2 as iox

        self.iox = iox
        self.ns = ns
        iox.set_log_level(iox.LogLevel.Error)
        # iceoryx2's defaults with the domain's file prefix, as the Rust ends pin them (no
        # configuration file found on the machine changes them).
        config = iox.config.default()
        config.global_cfg.prefix = iox.FileName.new(prefix)
        self.node = (
            iox.NodeBuilder.new()
            .config(config)
            .name(iox.NodeName.new(f"{ns}/controller"))
            .signal_handling_mode(iox.SignalHandlingMode.Disabled)
            .create(iox.ServiceType.Ipc)
        )
        sensor = (
            self.node.service_builder(iox.ServiceName.new(f"{ns}/sensor"))
            .publish_subscribe(SensorSample)
            .max_publishers(1)
            .max_subscribers(SENSOR_MAX_SUBSCRIBERS)
            .history_size(0)
            .subscriber_max_buffer_size(SENSOR_MAX_BUFFER)
            .enable_safe_overflow(True)
            .open_or_create()
        )
        command = (
            self.node.service_builder(iox.ServiceName.new(f"{ns}/command"))
            .publish_subscribe(Command)
            .max_publishers(1)
            .max_subscribers(COMMAND_MAX_SUBSCRIBERS)
            .history_size(0)
            .subscriber_max_buffer_size(COMMAND_MAX_BUFFER)
            .enable_safe_overflow(True)
            .open_or_create()
        )
        # The subscription exists before the publisher, so a plant that sees us can start.
        self.subscriber = sensor.subscriber_builder().buffer_size(CONTROLLER_SENSOR_BUFFER).create()
        self.ready = (
            self.node.service_builder(iox.ServiceName.new(f"{ns}/command_ready"))
            .event()
            .max_listeners(EVENT_MAX_PORTS)
            .max_notifiers(EVENT_MAX_PORTS)
            .open_or_create()
        )
        self.notifier = self.ready.notifier_builder().create()
        self.publisher = command.publisher_builder().create()
        self.calls = 0
        self.listeners = False
        self.tuning = Tuning(iox, self.node, ns, parameters)

    def send(self, cmd, refresh=False):
        """Stamps ``send_time_ns``, publishes ``cmd`` and wakes the plant if it listens."""
        loan = self.publisher.loan_uninit()
        cmd.send_time_ns = _NOW(_MONOTONIC)
        loan.write_payload(cmd).send()
        self.calls += 1
        if refresh or self.calls % LISTENER_REFRESH == 0:
            self.listeners = self.ready.dynamic_config.number_of_listeners > 0
        if self.listeners:
            self.notifier.notify()

    def plant_alive(self):
        """Whether a live node ``<ns>/plant`` is registered."""
        iox = self.iox
        name = f"{self.ns}/plant"
        for state in iox.Node.list(iox.ServiceType.Ipc, self.node.config):
            if isinstance(state, iox.NodeState.Alive):
                details = state._0.details  # the AliveNodeView of the variant
                if details is not None and details.name.as_str() == name:
                    return True
        return False


def _iceoryx2_version():
    try:
        from importlib.metadata import PackageNotFoundError, version
    except ImportError:  # Python < 3.8
        return "unknown"
    try:
        return version("iceoryx2")
    except PackageNotFoundError:
        return "unknown"


def _env_choice(value, env, default, allowed):
    value = value if value is not None else os.environ.get(env) or default
    if value not in allowed:
        raise ValueError(f"{env}/on_plant_end must be one of {allowed}, got {value!r}")
    return value


def serve(step, *, namespace=None, summary=None, on_plant_end=None, mode="python", parameters=()):
    """Runs the control law ``step`` against the plant until SIGINT/SIGTERM (or, with
    ``on_plant_end="exit"``, the plant's first end-of-run marker); returns the summary dict.

    ``step(sample)`` gets a :class:`SensorSample` (a private copy) and returns the torque demand
    in N·m, or ``(torque, flags)`` with :class:`CommandFlags` bits. It is called once per command,
    for the newest sample waiting, never for a handshake, an end-of-run marker, a repeat of the
    last sample or a sample with a non-finite channel or an unknown flag bit (the last torque is
    held then, flagged ``INPUT_REJECTED``). A non-finite
    torque is never sent: the last one is held, flagged ``OUTPUT_LIMITED``.

    ``parameters`` are the law's :class:`~resonant_eha.params.Parameter` s that live tuning may
    change (``hil tune``): each change is checked against its range and set on its ``value``
    just before the step of the sample it applies from; the summary lists them
    (``parameter_changes``).

    Defaults come from the environment the bench's launcher sets: ``namespace`` from
    ``HIL_NAMESPACE`` (else ``resonant-eha``), the domain from ``HIL_DOMAIN`` (else iceoryx2's
    default), ``summary`` (a JSON file path) from
    ``HIL_CONTROLLER_SUMMARY`` (else none), ``on_plant_end`` from ``HIL_ON_PLANT_END``
    (``"wait"``, the default: serve the next plant run; ``"exit"``: return).
    """
    ns = _check_namespace(namespace or os.environ.get("HIL_NAMESPACE") or DEFAULT_NAMESPACE)
    prefix = _check_domain(os.environ.get("HIL_DOMAIN") or "")
    summary = summary if summary is not None else os.environ.get("HIL_CONTROLLER_SUMMARY") or None
    exit_at_end = _env_choice(on_plant_end, "HIL_ON_PLANT_END", "wait", ("wait", "exit")) == "exit"

    notes = [
        f"python {sys.version.split()[0]}, iceoryx2 python bindings {_iceoryx2_version()}",
        "wait: spin (busy-poll of the sensor subscriber)",
        "gc: objects older than the loop frozen (gc.freeze)",
    ]
    stop = _Stop()
    if not stop.install():
        notes.append("not in the main thread: SIGINT/SIGTERM not handled")
    a = _Accounts()
    compute, sensor_leg = Histogram(), Histogram()
    t = None
    try:
        t = _Transport(ns, prefix, parameters)
        # What exists now (the user's preallocated logs, say) is moved out of the collector's
        # reach: a full collection over it would stall the loop for milliseconds.
        gc.collect()
        gc.freeze()
        _run(step, t, a, compute, sensor_leg, stop, exit_at_end)
    except BaseException as e:
        notes.append(f"stopped by {type(e).__name__}: {e}")
        raise
    finally:
        gc.unfreeze()
        stop.restore()
        result = {
            "namespace": ns,
            "pid": os.getpid(),
            "mode": mode,
            "wait": "spin",
            "samples_received": a.received,
            "samples_lost": a.lost,
            "samples_before_join": a.before_join,
            "samples_skipped": a.skipped,
            "samples_duplicate": a.duplicates,
            "commands_sent": a.sent,
            "inputs_rejected": a.rejected,
            "outputs_limited": a.limited,
            "plant_runs": a.plant_runs,
            "end_markers": a.end_markers,
            "plant_losses": a.plant_losses,
            "latency_ns": {"compute": compute.percentiles(), "sensor_leg": sensor_leg.percentiles()},
            "notes": notes,
        }
        if t is not None:
            result.update(t.tuning.summary())
        if summary:
            write_json_atomic(summary, result)
    return result


def _run(step, t, a, compute, sensor_leg, stop, exit_at_end):
    """The loop: poll, drain what came (answering handshakes, noting end markers), answer the
    newest sample, and look for a lost plant after a silence."""
    receive = t.subscriber.receive
    send = t.send
    memmove, addressof = ctypes.memmove, ctypes.addressof
    last_torque = 0.0
    last_arrival = looked = _NOW(_MONOTONIC)
    tuning = t.tuning
    held = None  # a replay's backlog sample that ended a drain: it waits for the next one
    while not stop.requested:
        raw = receive()
        if raw is None:
            now = _NOW(_MONOTONIC)
            if now - looked >= TUNING_LOOK_NS:
                looked = now
                tuning.look(0 if a.last is None else a.last + 1)
            if a.last is not None and _NOW(_MONOTONIC) - last_arrival > PLANT_TIMEOUT_NS:
                last_arrival = _NOW(_MONOTONIC)
                if not t.plant_alive():
                    print(
                        f"controller: the plant is gone after sample {a.last} (no end of run)",
                        file=sys.stderr,
                    )
                    a.plant_losses += 1
                    a.last = None
                    held = None
                    if exit_at_end:
                        return
            continue
        newest, held = held, None  # (sample, receive time)
        while raw is not None:
            rx = _NOW(_MONOTONIC)
            s = SensorSample()
            memmove(addressof(s), raw.payload_ptr, _SAMPLE_SIZE)
            raw = None  # hand the shared-memory sample back
            if s.flags & _END_OF_RUN:
                # The run is over: a sample still waiting would be answered to nobody.
                if newest is not None:
                    a.skipped += 1
                    newest = None
                a.end_of_run(s.seq)
                if exit_at_end:
                    return
            elif s.flags & _HANDSHAKE:
                send(Command(s.seq, 0, 0.0, rx, 0, CommandFlags.HANDSHAKE, 0), refresh=True)
                a.handshake()
            else:
                a.received += 1
                if not a.sequence(s.seq):
                    raw = receive()
                    continue
                if newest is not None:
                    a.skipped += 1
                newest = (s, rx)
            raw = receive()
        if newest is None:
            continue
        if newest[0].flags & _BACKLOG:
            held = newest  # never answered: the newer sample follows it
            continue
        s, rx = newest
        last_arrival = rx
        flags = 0
        if tuning.waiting:
            tuning.apply_due(s.seq)
        if _is_finite(s) and not s.flags & ~SensorFlags.KNOWN:
            torque = step(s)
            if type(torque) is tuple:
                torque, flags = torque
                flags = int(flags) & (CommandFlags.INPUT_REJECTED | CommandFlags.OUTPUT_LIMITED)
            torque = float(torque)
            if not math.isfinite(torque):
                torque = last_torque
                flags |= CommandFlags.OUTPUT_LIMITED
        else:
            a.rejected += 1
            torque = last_torque
            flags = CommandFlags.INPUT_REJECTED
        if flags & CommandFlags.OUTPUT_LIMITED:
            a.limited += 1
        last_torque = torque
        cmd = Command(s.seq, a.run_sent, torque, rx, 0, flags, 0)
        send(cmd)
        if tuning.waiting:
            tuning.answer_applied()
        a.sent += 1
        a.run_sent += 1
        compute.record(cmd.send_time_ns - rx)
        sensor_leg.record(rx - s.send_time_ns if rx > s.send_time_ns else 0)
