"""Every script in benchmarks/ runs in its quick mode (issue 30: benchmarks in CI).

Each script runs as a user runs it, ``python benchmarks/<script> --quick`` from the repository
root in a fresh interpreter, and must exit 0 and print its figures: a benchmark that a library
change broke fails here, not weeks later when someone wants its numbers. The quick
mode (benchmarks/_quick.py) takes the same code paths at the smallest sizes; the figures are
not checked. Modules the scripts import and nobody runs have no quick mode: :data:`HELPERS`.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import pytest

from .conftest import ROOT, missing_tool

pytestmark = pytest.mark.slow

BENCHMARKS = ROOT / "benchmarks"
#: imported by the scripts, not run: benchmarks/_quick.py (the quick mode), realistic.py (the
#: realistic truck loader), revision.py (a git revision's tree)
HELPERS = frozenset({"_quick.py", "realistic.py", "revision.py"})
SCRIPTS = sorted(p.name for p in BENCHMARKS.glob("*.py") if p.name not in HELPERS)
#: what a script needs beyond boomtool's own requirements: "cc" a C compiler (the generated C
#: compiled and run), else a Python package of the test extra that the script imports
NEEDS: dict[str, tuple[str, ...]] = {
    "bench_export.py": ("cc",),
    "bench_sanitizer_build.py": ("cc",),
    "bench_sil.py": ("cc",),
    "bench_st_verify.py": ("blark",),
    "bench_suite.py": ("xdist",),
    "bench_sweep.py": ("distributed",),
    "bench_tune.py": ("cc",),
    "bench_urdf_reader.py": ("yourdfpy",),
    "fixed_step_states.py": ("cc",),
    "st_vs_c_step.py": ("cc", "blark"),
    "verify_feature_mix.py": ("cc",),
}
#: per script [s]: quick runs take seconds to half a minute; this is for a loaded CI machine
TIMEOUT_S = 300


def _require(script: str, request: pytest.FixtureRequest) -> None:
    for need in NEEDS.get(script, ()):
        if need == "cc":
            request.getfixturevalue("require_compiler")
        elif importlib.util.find_spec(need) is None:
            missing_tool(f"benchmarks/{script} needs the Python package {need}: "
                         f"pip install -e '.[test]'")


def test_the_lists_name_scripts_that_exist() -> None:
    assert SCRIPTS, "no benchmark scripts found"
    assert set(NEEDS) <= set(SCRIPTS)
    assert all((BENCHMARKS / name).is_file() for name in HELPERS)


@pytest.mark.parametrize("script", SCRIPTS)
def test_every_script_has_a_quick_mode(script: str) -> None:
    """A new script without ``--quick`` would run its full mode here (minutes) or refuse the
    flag: each one takes it from benchmarks/_quick.py."""
    assert "import _quick" in (BENCHMARKS / script).read_text(encoding="utf-8")


@pytest.mark.parametrize("script", SCRIPTS)
def test_quick_mode_runs(script: str, request: pytest.FixtureRequest) -> None:
    _require(script, request)
    if "blark" in NEEDS.get(script, ()):
        # the ST scripts share blark's parse of the step's skeleton (half a minute) through
        # the session's parse cache folder (BOOMTOOL_ST_PARSE_CACHE, inherited by the script)
        request.getfixturevalue("st_parse_cache")
    done = subprocess.run([sys.executable, str(BENCHMARKS / script), "--quick"], cwd=ROOT,
                          capture_output=True, text=True, timeout=TIMEOUT_S)
    tail = "\n".join((done.stdout + done.stderr).splitlines()[-30:])
    assert done.returncode == 0, f"benchmarks/{script} --quick exited {done.returncode}:\n{tail}"
    assert done.stdout.strip(), f"benchmarks/{script} --quick printed nothing:\n{tail}"
