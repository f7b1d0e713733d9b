"""CPU time of the control step and the simulation loop, this tree against a revision, in one
process and interleaved: robust to a shared machine's load, which shifts both alike.

Run: python benchmarks/bench_step_ab.py REV [BOOM] [--repeats N] [--quick]
REV's boomtool/core/control (the module control.py, or since its split the package control/)
and simulate.py are loaded beside this tree's (``git archive``; the rest of boomtool is this
tree's), then, N times in turn (default 8): "exact", the memoryless
exact step on 64 random states and commands (bench_control.py's); "accel cycle", the paper boom
with acceleration limits replaying its paper cycle with one StepState; "sim exact", simulate of
BOOM (default paper-forwarder) per step. Prints the best CPU time (time.process_time) per step
of each and the change. --quick (CI, benchmarks/_quick.py): one repeat of 500 steps; REV may be
left out: this tree against itself.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)
import numpy as np
from revision import tree_at  # benchmarks/revision.py

import boomtool.core.control as new_control
import boomtool.core.simulate as new_simulate
from boomtool.adapters.io.loader import load_spec
from boomtool.core.schedule import make_schedule
from boomtool.core.simulate import SERIES_COLUMNS

ROOT = Path(__file__).resolve().parent.parent
CONTROL = "boomtool.core.control"


def _load(path: Path, name: str, package: Path | None = None) -> ModuleType:
    """The module at ``path`` as ``name`` (``package``: its folder, for a package)."""
    spec = importlib.util.spec_from_file_location(
        name, path, submodule_search_locations=None if package is None else [str(package)])
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _control_modules() -> dict[str, ModuleType]:
    return {n: m for n, m in sys.modules.items() if n == CONTROL or n.startswith(CONTROL + ".")}


def _old_modules(tree: Path) -> tuple[ModuleType, ModuleType]:
    """REV's control and simulate modules, simulate bound to REV's control. The control package
    (and its submodules, which it imports by their absolute names) is loaded under this tree's
    names, which are given back to this tree's modules afterwards."""
    saved = _control_modules()
    for name in saved:
        del sys.modules[name]
    try:
        folder = tree / "boomtool" / "core" / "control"
        control = (_load(folder / "__init__.py", CONTROL, folder) if folder.is_dir()
                   else _load(folder.with_suffix(".py"), CONTROL))
        simulate = _load(tree / "boomtool" / "core" / "simulate.py", "old_simulate")
    finally:
        for name in _control_modules():
            del sys.modules[name]
        sys.modules.update(saved)
    return control, simulate


def _cases(control: ModuleType, simulate: ModuleType, boom: str
           ) -> dict[str, Callable[[int], int]]:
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
    assert paper.schedule is not None and accel.schedule is not None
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
    parser.add_argument("rev", nargs="?", help="required, except with --quick")
    parser.add_argument("boom", nargs="?", default="paper-forwarder")
    parser.add_argument("--repeats", type=int)
    _quick.add_flag(parser)
    opts = parser.parse_args()
    if opts.rev is None and not opts.quick:
        parser.error("the following arguments are required: rev")
    rev, boom = opts.rev, opts.boom
    repeats = opts.repeats or (1 if opts.quick else 8)
    steps_per_case = 500 if opts.quick else 5000
    with tempfile.TemporaryDirectory() as tmp:
        old_control, old_simulate = _old_modules(tree_at(rev, Path(tmp)))
        old = _cases(old_control, old_simulate, boom)
    new = _cases(new_control, new_simulate, boom)
    best = {(side, name): math.inf for side in ("old", "new") for name in new}
    for _ in range(repeats):
        for name in new:
            for side, cases in (("old", old), ("new", new)):
                t0 = time.process_time()
                steps = cases[name](steps_per_case)
                best[side, name] = min(best[side, name],
                                       (time.process_time() - t0) / steps * 1e6)
    print(f"CPU per step, best of {repeats}, {rev or 'this tree'} (old) against this tree (new)")
    for name in new:
        before, after = best["old", name], best["new", name]
        print(f"  {name:<32} old {before:6.2f} us  new {after:6.2f} us  "
              f"({(after / before - 1) * 100:+.0f} %)")


if __name__ == "__main__":
    main()
