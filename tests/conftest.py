"""Shared fixtures: the bundled booms and a loader of the paper spec as a mutable mapping."""

from __future__ import annotations

import copy
import dataclasses
import os
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
BOOMS = ROOT / "booms"
PAPER = BOOMS / "paper-forwarder.yaml"
BOOM_FILES = sorted(p for p in BOOMS.iterdir() if p.suffix in (".yaml", ".yml", ".urdf"))
#: accel, decel per joint [SI]: decel above accel on some joints, below on others
DECEL_LIMITS = {"slew": (0.35, 0.7), "boom": (1.2, 2.5), "jib": (1.5, 0.9),
                "extension": (0.8, 1.6)}


def with_tip_ramp(spec):
    """``spec`` with a tip ramp: 1 m/s², 8 m/s³ and the stop at 1 m/s² too (every switch of
    the ramp in the step; tests/test_stop_ramp.py covers the stop without its own limit)."""
    return dataclasses.replace(spec, control=dataclasses.replace(
        spec.control, tip_accel=1.0, tip_jerk=8.0, tip_decel=1.0))


def with_decel(spec):
    """``spec`` with the accel and decel limits of :data:`DECEL_LIMITS` on every joint."""
    joints = {name: dataclasses.replace(j, accel_max=DECEL_LIMITS[name][0],
                                        decel_max=DECEL_LIMITS[name][1])
              for name, j in spec.joints.items()}
    return dataclasses.replace(spec, joints=joints)


@pytest.fixture(scope="session", autouse=True)
def _sil_cache(tmp_path_factory):
    """The compiled C steps of the run in one folder shared by the xdist workers (not the
    user's ~/.cache): boomtool.adapters.sil builds each spec's library once per run."""
    import os

    folder = tmp_path_factory.getbasetemp().parent / "sil-cache"
    folder.mkdir(exist_ok=True)
    before = os.environ.get("BOOMTOOL_CACHE_DIR")
    os.environ["BOOMTOOL_CACHE_DIR"] = str(folder)
    yield folder
    if before is None:
        os.environ.pop("BOOMTOOL_CACHE_DIR", None)
    else:
        os.environ["BOOMTOOL_CACHE_DIR"] = before


#: CI (.ci/run) installs every system tool the tests use and sets this: there a missing tool
#: fails its tests instead of skipping them, so a green CI proves every test ran.
REQUIRE_TOOLS = os.environ.get("BOOMTOOL_REQUIRE_TOOLS") == "1"


def missing_tool(reason: str) -> None:
    """Skip the test with ``reason`` (a fresh machine without the tool: README's apt-get line
    installs it), or fail with it where BOOMTOOL_REQUIRE_TOOLS=1 (CI)."""
    if REQUIRE_TOOLS:
        pytest.fail(reason, pytrace=False)
    pytest.skip(reason)


def require_tool(name: str, package: str) -> str:
    """The path of the system tool ``name`` a test needs (:func:`missing_tool` when absent)."""
    import shutil

    path = shutil.which(name)
    if path is None:
        missing_tool(f"{name} not found: install it with `apt-get install -y {package}` "
                     f"(.ci/run does)")
    assert path is not None
    return path


@pytest.fixture
def require_compiler() -> None:
    """A C compiler (cc, gcc or clang; :func:`missing_tool` when there is none)."""
    from boomtool.adapters import sil

    if not sil.available():
        missing_tool("no C compiler (cc, gcc or clang) on PATH: apt-get install -y gcc")


@pytest.fixture(scope="session")
def paper_mapping_master() -> dict:
    return yaml.safe_load(PAPER.read_text())


@pytest.fixture
def paper_mapping(paper_mapping_master: dict) -> dict:
    """A fresh deep copy of the paper spec's mapping, for tests that break one field."""
    return copy.deepcopy(paper_mapping_master)


@pytest.fixture(scope="session")
def paper_spec():
    from boomtool.adapters.io.mapping import spec_from_mapping

    return spec_from_mapping(yaml.safe_load(PAPER.read_text()), str(PAPER))


def console_script(name: str) -> str:
    """Path of an installed console script next to the running interpreter (not from PATH)."""
    import shutil
    import sys

    beside = Path(sys.executable).parent / name
    if beside.exists():
        return str(beside)
    found = shutil.which(name)
    return found if found else name


# ------------------------------------------------------------------ --cpu-durations
# CPU seconds per test (this process and its reaped children: compilers, Chromium, process
# pools), setup + call + teardown. On a machine shared with other jobs the wall-clock
# --durations swing with the load; CPU time barely does, so it ranks the tests fairly.
# Works under pytest-xdist (each report carries its figure to the controller).

def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--cpu-durations", type=int, default=None, metavar="N",
                     help="show the N tests that used the most CPU time (0: all) and the "
                          "CPU time per file")


def _cpu_seconds() -> float:
    import os

    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None):
    item.stash[_CPU_START] = _cpu_seconds()
    return (yield)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    report = yield
    if call.when == "teardown" and _CPU_START in item.stash:
        report.user_properties.append(("cpu_s", _cpu_seconds() - item.stash[_CPU_START]))
    return report


_CPU_START = pytest.StashKey[float]()
_CPU_SECONDS: dict[str, float] = {}


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    for key, value in report.user_properties:
        if key == "cpu_s":
            _CPU_SECONDS[report.nodeid] = value


def pytest_terminal_summary(terminalreporter, exitstatus: int, config: pytest.Config) -> None:
    n = config.getoption("--cpu-durations")
    if n is None or not _CPU_SECONDS:
        return
    ranked = sorted(_CPU_SECONDS.items(), key=lambda kv: -kv[1])
    total = sum(_CPU_SECONDS.values())
    per_file: dict[str, float] = {}
    for nodeid, seconds in ranked:
        per_file[nodeid.split("::")[0]] = per_file.get(nodeid.split("::")[0], 0.0) + seconds
    write = terminalreporter.write_line
    terminalreporter.section(f"CPU time per test (total {total:.1f} s)")
    for nodeid, seconds in ranked[: n or None]:
        write(f"{seconds:8.2f}s {100 * seconds / total:5.1f}%  {nodeid}")
    terminalreporter.section("CPU time per file")
    for path, seconds in sorted(per_file.items(), key=lambda kv: -kv[1]):
        write(f"{seconds:8.2f}s {100 * seconds / total:5.1f}%  {path}")


@pytest.fixture(scope="session")
def st_parse_cache(tmp_path_factory):
    """One folder of blark parse trees of ST skeletons for the whole session, shared by the
    xdist workers (boomtool.adapters.verify.st_eval.PARSE_CACHE_ENV): texts of one template
    are parsed once per session, not once per test or per worker."""
    import os

    from boomtool.adapters.verify.st_eval import PARSE_CACHE_ENV

    base = tmp_path_factory.getbasetemp()
    folder = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "st-parse-cache"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(PARSE_CACHE_ENV, str(folder))
        yield folder
