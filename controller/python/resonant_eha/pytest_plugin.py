"""A pytest plugin (registered as `resonant_eha` under `pytest11`): each scenario file of
`--hil-scenarios PATH` (a file or a folder of `*.toml`) is a test module, each of its
expectations a test, so `pytest --hil-scenarios tests/scenarios --junitxml r.xml` gives CI its
report; and a `hil_bench` fixture, the `resonant_eha.bench` module with the session's `hil`,
controller and options bound.

Each scenario runs once (`hil test FILE`), when its first expectation is reached; its
expectations then pass or fail on that run's verdicts. A bad scenario fails each of its tests
with the bench's one-line message.
"""

import functools
import pathlib

import pytest

try:
    import tomllib  # Python 3.11
except ImportError:  # pragma: no cover
    tomllib = None

from . import bench


def pytest_addoption(parser):
    group = parser.getgroup("resonant_eha", "the resonant EHA HIL bench")
    group.addoption("--hil-scenarios", action="append", default=[], metavar="PATH",
                    help="run these scenario files (or folders of them) as tests")
    group.addoption("--hil", default=None, metavar="PATH", help="the hil binary (default: $HIL_BIN_DIR/hil, or hil on PATH)")
    group.addoption("--hil-controller-cmd", default=None, metavar="CMD",
                    help="put this controller under every scenario (hil test --controller-cmd)")
    group.addoption("--hil-controller-fmu", default=None, metavar="F.fmu",
                    help="put this co-simulation FMU under every scenario (hil test --controller-fmu)")
    group.addoption("--hil-realtime", action="store_true", help="run lock-step scenarios in real time")
    group.addoption("--hil-out", default=None, metavar="DIR", help="the scenarios' run folders")


def _options(config):
    return {
        "hil": config.getoption("--hil"),
        "controller_cmd": config.getoption("--hil-controller-cmd"),
        "controller_fmu": config.getoption("--hil-controller-fmu"),
        "realtime": config.getoption("--hil-realtime"),
    }


def _files(paths):
    for p in map(pathlib.Path, paths):
        if p.is_dir():
            yield from sorted(f for f in p.glob("*.toml") if f.is_file())
        else:
            yield p


def pytest_collection_modifyitems(session, config, items):
    for path in _files(config.getoption("--hil-scenarios")):
        module = ScenarioFile.from_parent(session, path=path.resolve())
        items.extend(module.collect())


class ScenarioFile(pytest.File):
    """A scenario file: a test per expectation, all on one run."""

    def collect(self):
        if tomllib is None:
            raise pytest.UsageError("--hil-scenarios needs Python 3.11 or newer (tomllib)")
        try:
            doc = tomllib.loads(self.path.read_text())
            names = [e.get("name", f"expect {i + 1}") for i, e in enumerate(doc.get("expect", []))]
        except (OSError, tomllib.TOMLDecodeError) as e:
            names, self.load_error = ["(scenario)"], f"{self.path}: {e}"
        for name in names:
            yield Expectation.from_parent(self, name=str(name))

    @functools.cached_property
    def result(self):
        out = self.config.getoption("--hil-out")
        folder = pathlib.Path(out) / self.path.stem if out else None
        return bench.test(self.path, out=folder, **_options(self.config))


class Expectation(pytest.Item):
    """One expectation of a scenario, its verdict from the scenario's run."""

    def runtest(self):
        error = getattr(self.parent, "load_error", None)
        if error:
            raise bench.BenchError(error)
        result = self.parent.result
        if result.error is not None:
            raise bench.BenchError(f"{result.name}: {result.error} (run folder {result.dir})")
        check = next((c for c in result.checks if c.name == self.name), None)
        if check is None:
            raise bench.BenchError(f"{result.name}: no verdict for `{self.name}`")
        self.user_properties.append(("measured", check.measured))
        self.user_properties.append(("bound", check.bound))
        if not check.passed:
            evidence = f"; evidence {check.evidence}" if check.evidence else ""
            raise AssertionError(f"{bench.describe(check)} (window {check.from_s} s to {check.to_s} s){evidence}")

    def repr_failure(self, excinfo):
        if isinstance(excinfo.value, (AssertionError, bench.BenchError)):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self):
        return self.path, None, f"{self.parent.path.name}::{self.name}"


class _Bench:
    """`resonant_eha.bench` with the session's options as defaults."""

    BenchError = bench.BenchError

    def __init__(self, options):
        self._options = options

    def run(self, spec, **kw):
        kw.setdefault("hil", self._options["hil"])
        kw.setdefault("controller_cmd", self._options["controller_cmd"])
        kw.setdefault("controller_fmu", self._options["controller_fmu"])
        return bench.run(spec, **kw)

    def test(self, scenario, **kw):
        for k, v in self._options.items():
            kw.setdefault(k, v)
        return bench.test(scenario, **kw)


@pytest.fixture
def hil_bench(request):
    """The bench: `hil_bench.test(scenario)` and `hil_bench.run(spec)`, with --hil,
    --hil-controller-cmd, --hil-controller-fmu and --hil-realtime applied."""
    return _Bench(_options(request.config))
