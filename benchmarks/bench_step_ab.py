"""CPU time of the control step and the simulation loop, this tree against a revision, in one
process and interleaved: robust to a shared machine's load, which shifts both alike.

Run: python benchmarks/bench_step_ab.py REV [BOOM] [--repeats N]
REV's boomtool/core/control.py and simulate.py are loaded beside this tree's (``git archive``;
the rest of boomtool is this tree's), then, N times in turn (default 8): "exact", the memoryless
exact step on 64 random states and commands (bench_control.py's); "accel cycle", the paper boom
with acceleration limits replaying its paper cycle with one StepState; "sim exact", simulate of
BOOM (default paper-forwarder) per step. Prints the best CPU time (time.process_time) per step
of each and the change.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from revision import extract  # benchmarks/revision.py (scripts run from benchmarks/)

import boomtool.core.control as new_control
import boomtool.core.simulate as new_simulate
from boomtool.adapters.io.loader import load_spec
from boomtool.core.schedule import make_schedule
from boomtool.core.simulate import SERIES_COLUMNS

ROOT = Path(__file__).resolve().parent.parent


def _load(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _old_modules(tree: Path):
    """REV's control and simulate modules, simulate bound to REV's control."""
    control = _load(tree / "boomtool" / "core" / "control.py", "old_control")
    saved = sys.modules["boomtool.core.control"]
    sys.modules["boomtool.core.control"] = control
    try:
        simulate = _load(tree / "boomtool" / "core" / "simulate.py", "old_simulate")
    finally:
        sys.modules["boomtool.core.control"] = saved
    return control, simulate


def _cases(control, simulate, boom: str) -> dict:
    spec = load_spec(ROOT / "booms" / f"{boom}.yaml")
    paper = load_spec(ROOT / "booms" / "paper-forwarder.yaml")
    accel = load_spec(ROOT / "booms" / "paper-forwarder-accel.yaml")
    rng = np.random.default_rng(1)
    states = [(0.0, rng.uniform(0.3, 2.0), rng.uniform(0.3, 2.8), rng.uniform(0, 1.4))
              for _ in range(64)]
    cmds = [(math.cos(a), math.sin(a)) for a in rng.uniform(0, 2 * math.pi, 64)]
    run = new_simulate.simulate(accel).cycles[0]
    col = SERIES_COLUMNS.index
    seq = [(tuple(float(v) for v in row[col("theta_slew_rad"):col("d3_m") + 1]),
            float(row[col("cmd_r_dot_m_per_s")]), float(row[col("cmd_z_dot_m_per_s")]))
           for row in run.series]
    exact = control.Controller.from_spec(paper, make_schedule(paper.schedule), "exact")
    limited = control.Controller.from_spec(accel, make_schedule(accel.schedule), "exact")
    state = control.StepState()
    step = control.control_step

    def run_exact(count: int) -> int:
        for k in range(count):
            c = cmds[k & 63]
            step(exact, states[k & 63], c[0], c[1])
        return count

    def run_cycle(count: int) -> int:
        for k in range(count):
            q, rd, zd = seq[k % len(seq)]
            step(limited, q, rd, zd, 0.0, False, state)
        return count

    def run_sim(count: int) -> int:
        return sum(len(c.series) for c in simulate.simulate(spec).cycles)

    return {"exact": run_exact, "accel cycle": run_cycle, f"sim exact {boom}": run_sim}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rev")
    parser.add_argument("boom", nargs="?", default="paper-forwarder")
    parser.add_argument("--repeats", type=int, default=8)
    opts = parser.parse_args()
    rev, boom, repeats = opts.rev, opts.boom, opts.repeats
    with tempfile.TemporaryDirectory() as tmp:
        old = _cases(*_old_modules(extract(rev, Path(tmp))), boom)
    new = _cases(new_control, new_simulate, boom)
    best = {(side, name): math.inf for side in ("old", "new") for name in new}
    for _ in range(repeats):
        for name in new:
            for side, cases in (("old", old), ("new", new)):
                t0 = time.process_time()
                steps = cases[name](5000)
                best[side, name] = min(best[side, name],
                                       (time.process_time() - t0) / steps * 1e6)
    print(f"CPU per step, best of {repeats}, {rev} (old) against this tree (new)")
    for name in new:
        before, after = best["old", name], best["new", name]
        print(f"  {name:<32} old {before:6.2f} us  new {after:6.2f} us  "
              f"({(after / before - 1) * 100:+.0f} %)")


if __name__ == "__main__":
    main()
