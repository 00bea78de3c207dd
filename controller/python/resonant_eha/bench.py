"""The HIL bench from Python: `run(spec)` and `test(scenario)` drive the `hil` binary (found on
PATH, or given) and return typed results; a bad spec or scenario raises `BenchError` with the
bench's one-line message.

>>> from resonant_eha import bench
>>> result = bench.test("tests/scenarios/step-20-to-18.toml")
>>> result.passed, [(c.name, c.measured) for c in result.checks]
>>> result.assert_passed()

A spec or a scenario is a file or a dict of the file's keys (`hil run --print-spec`'s keys; a
scenario's `[run]`, `[[change]]`, `[[event]]`, `[faults]` and `[[expect]]`). Nothing here
computes a verdict: the measured values are the bench's, to the last digit.
"""

import dataclasses
import json
import os
import pathlib
import shutil
import subprocess
import tempfile

__all__ = [
    "BenchError", "Change", "CheckResult", "EventTaken", "Parameter", "RunResult", "ScenarioResult", "TestReport",
    "run", "test", "tune",
]

#: How long a run may take before the bench is given up on, s (beside its own timeouts).
TIMEOUT_S = 3600


class BenchError(Exception):
    """The bench refused its input (exit status 2) or failed; the message is its one line."""

    def __init__(self, message, status=None):
        super().__init__(message)
        self.status = status


@dataclasses.dataclass(frozen=True)
class CheckResult:
    """One expectation's verdict, as `hil test`'s report.json gives it."""

    name: str
    check: str
    from_s: float
    to_s: float
    measured: object  # float, or None when nothing could be measured (see `note`)
    bound: float
    relation: str  # "at_least" or "at_most"
    unit: str
    passed: bool
    note: object
    evidence: object  # path of the failing check's plot (SVG), or None
    recording: object = None  # the same periods as a Rerun recording (.rrd), or None


@dataclasses.dataclass(frozen=True)
class EventTaken:
    """A process event as it was applied."""

    name: object
    action: str
    target: str
    at_s: float
    sim_time_s: float
    tick: object = None  # a `set`: the tick its owner applied it at


@dataclasses.dataclass(frozen=True)
class Parameter:
    """A parameter of a running loop (`hil tune list`)."""

    owner: str
    name: str
    value: float
    unit: str
    range: str


@dataclasses.dataclass(frozen=True)
class Change:
    """A change applied (`hil tune set`): from `tick` on."""

    owner: str
    name: str
    value: float
    previous: float
    tick: int


@dataclasses.dataclass(frozen=True)
class ScenarioResult:
    """One scenario's run and verdicts."""

    file: str
    name: str
    dir: str
    realtime: bool
    wall_s: float
    error: object  # why the run gave no verdicts, or None
    events: list
    checks: list

    @property
    def passed(self):
        """Whether it ran and every check passed."""
        return self.error is None and all(c.passed for c in self.checks)

    def assert_passed(self):
        """Raises AssertionError naming each failed check (for pytest)."""
        if self.error is not None:
            raise AssertionError(f"scenario `{self.name}`: {self.error} (run folder {self.dir})")
        failed = [f"{c.name}: {describe(c)}" for c in self.checks if not c.passed]
        if failed:
            raise AssertionError(f"scenario `{self.name}` failed {len(failed)}: {'; '.join(failed)} (run folder {self.dir})")


@dataclasses.dataclass(frozen=True)
class TestReport:
    """A whole `hil test`: its scenarios and counts."""

    __test__ = False  # not a pytest test class

    scenarios: list
    checks: int
    failed: int
    errors: int
    wall_s: float

    @property
    def passed(self):
        return all(s.passed for s in self.scenarios)


class RunResult:
    """A `hil run`'s summary.json, its keys as attributes (nested tables too): `result.accounting
    .accounted`, `result.plant.force.net.rms_reduction`; `result.json` is the whole document."""

    def __init__(self, doc):
        self.json = doc
        for key, value in doc.items():
            setattr(self, key, _attributes(value))


class _Record:
    def __init__(self, doc):
        for key, value in doc.items():
            setattr(self, key, _attributes(value))

    def __repr__(self):
        return f"Record({vars(self)!r})"


def _attributes(value):
    if isinstance(value, dict):
        return _Record(value)
    if isinstance(value, list):
        return [_attributes(v) for v in value]
    return value


def describe(c):
    """`measured ≥ bound` as the bench prints it (the numbers as JSON gives them)."""
    if c.measured is None:
        return f"{c.check}: {c.note}"
    op = {("at_least", True): "≥", ("at_least", False): "<", ("at_most", True): "≤", ("at_most", False): ">"}
    unit = f" {c.unit}" if c.unit else ""
    return f"{c.check} {c.measured!r}{unit} {op[(c.relation, c.passed)]} {c.bound!r}{unit}"


#: The folder of the bench's binaries (bridge/src/env.rs, `BIN_DIR`).
BIN_DIR = "HIL_BIN_DIR"


def find_hil(hil=None):
    """The `hil` binary: `hil` if given, else `$HIL_BIN_DIR/hil`, else `hil` on PATH."""
    folder = os.environ.get(BIN_DIR)
    path = hil or (str(pathlib.Path(folder) / "hil") if folder else None) or shutil.which("hil")
    if not path or not pathlib.Path(path).is_file():
        raise BenchError(f"no `hil` binary: give hil=PATH, set {BIN_DIR}, or put it on PATH (cargo build --release --bins)")
    return str(path)


def _call(args, hil):
    out = subprocess.run([find_hil(hil), *args], capture_output=True, text=True, timeout=TIMEOUT_S)
    if out.returncode == 2 or (out.returncode != 0 and out.returncode != 1):
        lines = [line for line in out.stderr.splitlines() if line.strip()]
        raise BenchError(lines[-1] if lines else f"hil exited with {out.returncode}", out.returncode)
    return out


def _as_file(value, folder, name):
    """A path as given, or a dict written as TOML into `folder`."""
    if isinstance(value, (str, os.PathLike)):
        return str(value)
    if not isinstance(value, dict):
        raise BenchError(f"a {name} is a file or a dict, got {type(value).__name__}")
    path = pathlib.Path(folder) / f"{name}.toml"
    path.write_text(to_toml(value))
    return str(path)


def run(spec, *, hil=None, out=None, controller_cmd=None, controller_fmu=None):
    """`hil run --spec SPEC`: the run's summary as a RunResult. A run that does not account for
    every sample, or is not bit-identical in lock-step, raises BenchError (exit status 1).
    `controller_cmd` or `controller_fmu` (a co-simulation FMU's path) is the controller under
    test instead of ours."""
    with tempfile.TemporaryDirectory(prefix="hil-bench-") as tmp:
        args = ["run", "--spec", _as_file(spec, tmp, "spec"), "--json", str(pathlib.Path(tmp) / "summary.json")]
        if out is not None:
            args += ["--out", str(out)]
        if controller_cmd is not None:
            args += ["--controller-cmd", controller_cmd]
        if controller_fmu is not None:
            args += ["--controller-fmu", str(controller_fmu)]
        result = _call(args, hil)
        if result.returncode != 0:
            lines = [line for line in result.stderr.splitlines() if line.strip()]
            raise BenchError(lines[-1] if lines else "hil run failed", result.returncode)
        return RunResult(json.loads((pathlib.Path(tmp) / "summary.json").read_text()))


def test(scenario, *, hil=None, out=None, controller_cmd=None, controller_fmu=None, realtime=False, record=False):
    """`hil test SCENARIO`: its ScenarioResult (a failed check is a result, not an exception;
    `assert_passed()` raises). A bad scenario raises BenchError with the bench's line. With
    `record`, its run is recorded (`recording.mcap` in its folder, `result.dir`)."""
    report = test_all([scenario], hil=hil, out=out, controller_cmd=controller_cmd, controller_fmu=controller_fmu,
                      realtime=realtime, record=record)
    return report.scenarios[0]


def test_all(scenarios, *, hil=None, out=None, controller_cmd=None, controller_fmu=None, realtime=False,
             pattern=None, junit=None, record=False):
    """`hil test PATH...` (files, folders or dicts): the whole TestReport."""
    with tempfile.TemporaryDirectory(prefix="hil-bench-") as tmp:
        paths = [_as_file(s, tmp, f"scenario-{i}") for i, s in enumerate(scenarios)]
        report_path = pathlib.Path(tmp) / "report.json"
        args = ["test", *paths, "--json", str(report_path)]
        flags = [("--out", out), ("-k", pattern), ("--controller-cmd", controller_cmd),
                 ("--controller-fmu", controller_fmu), ("--junit", junit)]
        for flag, value in flags:
            if value is not None:
                args += [flag, str(value)]
        if realtime:
            args.append("--realtime")
        if record:
            args.append("--record")
        result = _call(args, hil)
        if not report_path.is_file():
            lines = [line for line in result.stderr.splitlines() if line.strip()]
            raise BenchError(lines[-1] if lines else "hil test wrote no report", result.returncode)
        return _report(json.loads(report_path.read_text()))


def _known(cls, doc):
    """`cls` from the keys of `doc` it has: a key the bench added later is left out, not an error."""
    names = {f.name for f in dataclasses.fields(cls)}
    return cls(**{k: v for k, v in doc.items() if k in names})


def tune(namespace, *, set=None, at_tick=None, hil=None, timeout_s=2.0):
    """`hil tune` of the loop running in `namespace`. With `set` (a dict of NAME: VALUE), the
    changes, each applied at the next tick (or at `at_tick`), as a list of Change; without, every
    parameter as a list of Parameter. An unknown name or a value out of range raises BenchError
    (status 2) and changes nothing."""
    args = ["tune", "--namespace", namespace, "--json", "--timeout-s", str(timeout_s)]
    if set is None:
        args.append("list")
    else:
        args += ["set", *[f"{k}={v!r}" for k, v in set.items()]]
        if at_tick is not None:
            args += ["--at-tick", str(int(at_tick))]
    result = _call(args, hil)
    if result.returncode != 0:
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        raise BenchError(lines[-1] if lines else "hil tune failed", result.returncode)
    cls = Parameter if set is None else Change
    return [_known(cls, d) for d in json.loads(result.stdout)]


def _report(doc):
    scenarios = []
    for s in doc["scenarios"]:
        checks = [_known(CheckResult, c) for c in s["checks"]]
        events = [_known(EventTaken, e) for e in s.get("events", [])]
        fields = {k: v for k, v in s.items() if k not in ("checks", "events")}
        scenarios.append(ScenarioResult(**fields, events=events, checks=checks))
    return TestReport(scenarios=scenarios, checks=doc["checks"], failed=doc["failed"], errors=doc["errors"], wall_s=doc["wall_s"])


def to_toml(doc):
    """A dict of a spec's or a scenario's keys as TOML: tables, arrays of tables, strings,
    numbers, booleans and arrays of them."""
    lines = []
    _table(doc, [], lines)
    return "\n".join(lines) + "\n"


def _table(doc, path, lines):
    plain = {k: v for k, v in doc.items() if not _is_table(v) and not _is_tables(v)}
    for key, value in plain.items():
        lines.append(f"{_key(key)} = {_value(value)}")
    for key, value in doc.items():
        if _is_table(value):
            lines.append(f"\n[{'.'.join(_key(k) for k in path + [key])}]")
            _table(value, path + [key], lines)
        elif _is_tables(value):
            for item in value:
                lines.append(f"\n[[{'.'.join(_key(k) for k in path + [key])}]]")
                _table(item, path + [key], lines)


def _is_table(v):
    return isinstance(v, dict)


def _is_tables(v):
    return isinstance(v, list) and v and all(isinstance(x, dict) for x in v)


def _key(k):
    return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v) if v == v and v not in (float("inf"), float("-inf")) else ("nan" if v != v else ("inf" if v > 0 else "-inf"))
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, os.PathLike):
        return json.dumps(str(v))
    raise BenchError(f"a TOML value cannot be a {type(v).__name__}")


# Not pytest tests, though their names start with `test`.
test.__test__ = False
test_all.__test__ = False
