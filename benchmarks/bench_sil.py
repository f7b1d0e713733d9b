"""The generated C step in the simulator's loop (issue 29), against the Python step, in the
same run.

Run: python benchmarks/bench_sil.py [--repeat N] [--check] [--scenarios full|quick|none] [--quick]

Prints, on this machine, CPU seconds (process time) of:
- the build: the default float C package made, shimmed and compiled into the loop's shared
  library, from an empty cache (the one-time cost per spec; later runs load it from the cache);
- the control step alone: the paper cycle's states and commands through the Python step and
  through the C step called by ctypes (per step, µs);
- the paper boom's cycle simulated with each step in the loop (best of N), and the ratio;
- the realistic truck's scenario battery (benchmarks/realistic.py) with each;
- with --check: `check booms/` (--jobs 1, --controller python / c) in this process.
The loop around the step (plant, tip geometry, records) stays Python in both: the ratio of a
whole cycle is bounded by the share of the step in it. --quick (CI, benchmarks/_quick.py):
--repeat 1 and --scenarios quick unless given.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Callable

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)
from realistic import realistic_truck  # benchmarks/realistic.py
from revision import ROOT

from boomtool.adapters import sil
from boomtool.adapters.io.loader import load_spec
from boomtool.core.control import Controller, StepState, control_step
from boomtool.core.scenarios import run_battery
from boomtool.core.schedule import make_schedule
from boomtool.core.simulate import SERIES_COLUMNS, simulate


def _cpu(fn: Callable[[], object], repeat: int = 1) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, help="default 3 (with --quick: 1)")
    parser.add_argument("--check", action="store_true", help="also time check booms/")
    parser.add_argument("--scenarios", choices=("full", "quick", "none"),
                        help="default: full (with --quick: quick)")
    _quick.add_flag(parser)
    args = parser.parse_args()
    if args.repeat is None:
        args.repeat = 1 if args.quick else 3
    if args.scenarios is None:
        args.scenarios = "quick" if args.quick else "full"
    paper = load_spec(ROOT / "booms" / "paper-forwarder.yaml")
    truck = realistic_truck(ROOT)
    backend = sil.CBackend()
    with tempfile.TemporaryDirectory() as tmp:
        before = os.environ.get("BOOMTOOL_CACHE_DIR")
        os.environ["BOOMTOOL_CACHE_DIR"] = tmp
        sil.clear_loaded()
        t0 = time.perf_counter()
        c0 = time.process_time()
        impl = backend.implementation(paper)
        cpu, wall = time.process_time() - c0, time.perf_counter() - t0
        print(f"build (paper boom, empty cache): {wall:.2f} s wall, {cpu:.2f} s CPU in this "
              f"process (the compiler runs in a child)")
        backend.implementation(truck)  # built here too, then dropped with the folder below
        sil.clear_loaded()
        if before is None:
            os.environ.pop("BOOMTOOL_CACHE_DIR", None)
        else:
            os.environ["BOOMTOOL_CACHE_DIR"] = before
    impl = backend.implementation(paper)
    backend.implementation(truck)
    run = simulate(paper).cycles[0]
    cols = {n: i for i, n in enumerate(SERIES_COLUMNS)}
    rows = [(tuple(r[2:6]), r[cols["cmd_r_dot_m_per_s"]], r[cols["cmd_z_dot_m_per_s"]])
            for r in run.series.tolist()]
    assert paper.schedule is not None
    ctrl = Controller.from_spec(paper, make_schedule(paper.schedule))

    def steps(fn: Callable[..., object]) -> None:
        state = StepState()
        for q, rd, zd in rows:
            fn(ctrl, q, rd, zd, 0.0, False, state)

    py_step = _cpu(lambda: steps(control_step), args.repeat) / len(rows) * 1e6
    c_step = _cpu(lambda: steps(impl.step), args.repeat) / len(rows) * 1e6
    print(f"control step alone, {len(rows)} paper-cycle states: python {py_step:.2f} us, "
          f"c (ctypes) {c_step:.2f} us per step: {py_step / c_step:.1f}x")
    py = _cpu(lambda: simulate(paper), args.repeat)
    c = _cpu(lambda: simulate(paper, backend=backend), args.repeat)
    print(f"paper cycle ({len(rows)} steps): python {py:.3f} s, c {c:.3f} s CPU: "
          f"{py / c:.2f}x ({py / len(rows) * 1e6:.1f} / {c / len(rows) * 1e6:.1f} us per step "
          f"of the loop)")
    if args.scenarios != "none":
        py = _cpu(lambda: run_battery(truck, level=args.scenarios))
        c = _cpu(lambda: run_battery(truck, level=args.scenarios, backend=backend))
        print(f"realistic truck, {args.scenarios} battery: python {py:.1f} s, c {c:.1f} s CPU: "
              f"{py / c:.2f}x")
    if args.check:
        import dataclasses

        from boomtool.app.check import Criteria, run_checks, spec_paths

        paths = spec_paths([str(ROOT / "booms")])
        for name in ("python", "c"):
            rules = dataclasses.replace(Criteria(), scenarios=args.scenarios, controller=name)
            t0 = time.perf_counter()
            results = run_checks(paths, rules, 1)
            print(f"check booms/ --controller {name} --scenarios {args.scenarios} --jobs 1: "
                  f"{time.perf_counter() - t0:.1f} s wall, "
                  f"{sum(r.passed for r in results)} of {len(results)} pass, judged "
                  f"{sorted({r.controller for r in results})}")


if __name__ == "__main__":
    main()
