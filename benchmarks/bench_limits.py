"""Time and peak memory of work at boomtool's documented limits (boomtool/core/budget.py), each in a
fresh process, so the limits' "within 60 s and 2 GiB" can be checked on this machine:

- the simulation's cost per step and per series row (paper cycle at dt = 1 ms and 0.1 ms);
- an export at MAX_TABLE_NODES nodes per table (minimax, float32);
- a circle fit at MAX_FIT_CELLS capacity-map cells;
- the refusals of the issue's cases (dt 1e-6, tolerance 0.01 mm under 64 MiB, an alias bomb).

Run: python benchmarks/bench_limits.py [--quick]
--quick (CI, benchmarks/_quick.py): the simulation at dt = 1 ms only, the export at a 50 mm
tolerance and the fit on a 40 x 40 grid (far from the limits), the refusals as they are.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "booms" / "paper-forwarder.yaml"
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


_CHILD = ("import atexit, resource, sys\n"
          "atexit.register(lambda: sys.stderr.write("
          "f'\\nMAXRSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}\\n'))\n"
          "sys.argv = ['boomtool'] + sys.argv[1:]\n"
          "from boomtool.app.cli import main\n"
          "main()\n")


def run(args: list[str]) -> tuple[float, float, int, str]:
    """(seconds, the boomtool process's peak RSS [MB], exit code, last output line)."""
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", _CHILD, *args], capture_output=True,
                          text=True, env=ENV)
    seconds = time.perf_counter() - start
    lines = [line for line in (done.stdout + done.stderr).splitlines() if line.strip()]
    peak = next((int(line.split()[1]) / 1024 for line in lines if line.startswith("MAXRSS")),
                math.nan)
    shown = [line for line in lines if not line.startswith("MAXRSS")]
    return seconds, peak, done.returncode, shown[-1] if shown else ""


def main() -> None:
    from boomtool.adapters.io.loader import load_spec
    from boomtool.core import budget
    from boomtool.core.simulate import simulate

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _quick.add_flag(parser)
    quick = parser.parse_args().quick
    tolerance_mm = "50" if quick else "1.7"
    grid = 40 if quick else math.isqrt(budget.MAX_FIT_CELLS)
    spec = load_spec(PAPER)
    print("simulation cost (paper-abc, in process):")
    for dt in (1e-3,) if quick else (1e-3, 1e-4):
        start = time.perf_counter()
        result = simulate(spec, list(spec.cycles), dt=dt)
        seconds = time.perf_counter() - start
        rows = sum(len(c.series) for c in result.cycles)
        print(f"  dt {dt:g} s: {rows} steps in {seconds:.2f} s = {seconds / rows * 1e6:.0f} us/step"
              f" (limit {budget.MAX_SIM_STEPS:,} steps ~ "
              f"{budget.MAX_SIM_STEPS * seconds / rows:.0f} s)")
    with tempfile.TemporaryDirectory() as tmp:
        cases = {
            f"export at the node limit (--tolerance-mm {tolerance_mm}, 64 MiB cap)":
                ["export", str(PAPER), "-o", f"{tmp}/c", "--max-table-bytes", "67108864",
                 "--tolerance-mm", tolerance_mm],
            f"fit at the cell limit (--grid {grid})": ["fit", str(PAPER), "--grid", str(grid)],
            "refused: simulate --dt 1e-6": ["simulate", str(PAPER), "--dt", "1e-6"],
            "refused: export --tolerance-mm 0.01 under 64 MiB":
                ["export", str(PAPER), "-o", f"{tmp}/d", "--max-table-bytes", "67108864",
                 "--tolerance-mm", "0.01"],
        }
        bomb = Path(tmp) / "bomb.yaml"
        text = 'a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n'
        for prev, name in zip("abcdefghijk", "bcdefghijkl", strict=True):
            text += f"{name}: &{name} [{', '.join([f'*{prev}'] * 9)}]\n"
        bomb.write_text(text)
        cases[f"refused: validate a {len(text)}-byte alias bomb"] = ["validate", str(bomb)]
        for label, args in cases.items():
            seconds, peak, code, last = run(args)
            print(f"{label}:\n  {seconds:.1f} s, peak RSS {peak:.0f} MB, exit {code}: "
                  f"{last[:110]}")


if __name__ == "__main__":
    main()
