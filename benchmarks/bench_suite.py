"""Wall and CPU time of the test lanes (issue 15: fast lane <= 90 s, full suite <= 6 min, 2 cores).

Run: python benchmarks/bench_suite.py [fast|slow|full ...] [--log FILE] [--quick] (default: fast)

Each lane runs as ``python -m pytest -q -n auto --dist loadfile -p no:randomly --cpu-durations 0``
(plus ``-m "not slow"`` / ``-m slow``). Printed per lane: the wall time, the CPU time of pytest and
its workers (user + system of the reaped process tree, so it includes the compilers, Chromium and
cppcheck the tests start), the CPU time the tests themselves used (the plugin's total), the
result line, and the ten files that used the most CPU. ``--log FILE``: pytest's whole output
(every test's CPU time) goes to FILE too, one lane after the other. On a shared machine the
wall time swings with the load; compare the CPU figures, or wall times taken in the same
conditions. --quick (CI, benchmarks/_quick.py): each lane on tests/test_constants.py alone.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

ROOT = Path(__file__).resolve().parent.parent
LANES = {"fast": ["-m", "not slow"], "slow": ["-m", "slow"], "full": []}
#: --quick: the lanes on this test file only (a few seconds)
QUICK_TESTS = ["tests/test_constants.py"]


def run_lane(name: str, log: Path | None = None, tests: list[str] | None = None) -> None:
    """Run lane ``name`` (on ``tests``, default: every test) and print its figures."""
    cmd = [sys.executable, "-m", "pytest", "-q", "-n", "auto", "--dist", "loadfile",
           "-p", "no:randomly", "--cpu-durations", "0", *LANES[name], *(tests or [])]
    before = os.times()
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = os.times()
    cpu = (after.children_user - before.children_user
           + after.children_system - before.children_system)
    out = proc.stdout
    if log is not None:
        with log.open("a", encoding="utf-8") as f:
            f.write(f"lane {name}\n{out}\n")
    total = re.search(r"CPU time per test \(total ([\d.]+) s\)", out)
    result = [line for line in out.splitlines() if re.search(r"\d+ (passed|failed)", line)]
    print(f"lane {name}: {' '.join(cmd[1:])}")
    print(f"  wall {wall:7.1f} s   CPU (pytest + workers + children) {cpu:7.1f} s   "
          f"CPU in tests {total.group(1) if total else '?'} s   load {os.getloadavg()[0]:.1f}")
    summary = result[-1].strip("= ") if result else f"no result line (exit {proc.returncode})"
    print(f"  {summary}")
    for line in out.splitlines():
        if line.startswith(("FAILED", "ERROR")):
            print(f"  {line}")
    files = out.split("CPU time per file", 1)[-1].splitlines()[1:11]
    for line in files:
        if line.strip() and not line.startswith("="):
            print(f"    {line.strip()}")


def main() -> None:
    args = sys.argv[1:]
    tests = QUICK_TESTS if _quick.take_flag(args) else None
    log = None
    if "--log" in args:
        at = args.index("--log")
        if at + 1 >= len(args):
            raise SystemExit("--log needs a file name")
        log = Path(args[at + 1])
        del args[at:at + 2]
    for name in args or ["fast"]:
        if name not in LANES:
            raise SystemExit(f"unknown lane {name!r}: one of {', '.join(LANES)}")
        run_lane(name, log, tests)


if __name__ == "__main__":
    main()
