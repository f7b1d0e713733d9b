"""Cycle-time lower bounds (issue 8) on the paper cycle, against the simulation.

Run: python benchmarks/bench_bounds.py [--quick]
Prints per segment of the paper cycle A→B→C→A at 1 m/s: the ideal time (length / speed), the
fixed-schedule bound (d3 on the schedule exactly), the schedule-free bound (any extension
trajectory) with the DP's wall time, and the exact and paper simulated times; then the C→A
schedule-free bound capped at 1 m/s and uncapped, with the d3 trajectory that achieves it; the
bound's convergence on uncapped C→A; and every bundled boom's cycles. Target: ≤ 2 s per segment
for the default DP. --quick (CI, benchmarks/_quick.py): every DP on 128 d3 values, the fixed
bounds on 201 points, the convergence's two coarsest grids.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypedDict, TypeVar

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

from boomtool.adapters.io.loader import load_spec
from boomtool.core.bounds import (
    cycle_points,
    cycle_schedule_free_bound,
    default_nodes,
    fixed_schedule_bound,
    schedule_free_bound,
)
from boomtool.core.schedule import make_schedule
from boomtool.core.simulate import simulate_cycle

BOOMS = Path(__file__).resolve().parent.parent / "booms"
GRIDS = ((6, 64), (11, 256), (21, 1024), (41, 4096))
T = TypeVar("T")


class DpOptions(TypedDict, total=False):
    """Keywords of the schedule-free bounds (none: their defaults)."""

    n_d3: int


class FixedOptions(TypedDict, total=False):
    """Keywords of the fixed-schedule bounds (none: their defaults)."""

    n: int


#: --quick: the schedule-free DPs' d3 values and the fixed bounds' points
QUICK_DP: DpOptions = {"n_d3": 128}
QUICK_FIXED: FixedOptions = {"n": 201}


def timed(fn: Callable[..., T], *args: Any, **kwargs: Any) -> tuple[T, float]:
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0


def paper_table(dp: DpOptions, fixed_n: FixedOptions) -> None:
    spec = load_spec(BOOMS / "paper-forwarder.yaml")
    cycle = spec.cycle("paper-abc")
    assert spec.schedule is not None
    schedule = make_schedule(spec.schedule)
    three_d, points, _ = cycle_points(cycle)
    sims = {mode: simulate_cycle(spec, cycle, mode) for mode in ("exact", "paper")}
    names = "ABCA"
    print(f"{spec.name}, cycle {cycle.name} at {cycle.speed:g} m/s [s]")
    print(f"  {'seg':<5}{'ideal':>8}{'fixed':>8}{'free':>8}{'(own d3)':>9}{'exact':>8}"
          f"{'paper':>8}   DP wall (n_s x n_d3)")
    for i in range(len(points) - 1):
        a, b = points[i], points[i + 1]
        fixed = fixed_schedule_bound(spec, schedule, a, b, cycle.speed, three_d, **fixed_n)
        free, wall = timed(schedule_free_bound, spec, a, b, cycle.speed, three_d, **dp)
        ideal = sims["exact"].segments[i].ideal_time_s
        print(f"  {names[i]}->{names[i + 1]}{ideal:8.3f}{fixed.time_s:8.3f}{free.time_s:8.3f}"
              f"{free.trajectory_time_s:9.3f}{sims['exact'].segments[i].time_s:8.3f}"
              f"{sims['paper'].segments[i].time_s:8.3f}   {wall:.2f} s "
              f"({free.s.size} x {free.n_d3})")
    c, a = points[2], points[0]
    capped = schedule_free_bound(spec, c, a, cycle.speed, **dp)
    uncapped = schedule_free_bound(spec, c, a, None, **dp)
    fixed = fixed_schedule_bound(spec, schedule, c, a, None, **fixed_n)
    print("C->A, the paper's '5.66 s theoretically achievable':")
    print(f"  schedule-free bound at 1 m/s: {capped.time_s:.4f} s (= 4*sqrt(2) = 5.6569 s: "
          f"some extension trajectory lets the tip keep 1 m/s throughout)")
    print(f"  schedule-free bound uncapped: {uncapped.time_s:.4f} s (own trajectory "
          f"{uncapped.trajectory_time_s:.4f} s); with the schedule: {fixed.uncapped_time_s:.4f} s")
    step = max(1, capped.s.size // 8)
    print("  d3 along C->A at 1 m/s (free optimum) [m]: "
          + " ".join(f"{v:.2f}" for v in capped.d3[::step]))


def convergence(grids: tuple[tuple[int, int], ...]) -> None:
    spec = load_spec(BOOMS / "paper-forwarder.yaml")
    _, points, _ = cycle_points(spec.cycle("paper-abc"))
    print("uncapped C->A schedule-free bound against the grid (n_s, n_d3) [s]:")
    prev = None
    for n_s, n_d3 in grids:
        free, wall = timed(schedule_free_bound, spec, points[2], points[0], None, n_s=n_s,
                           n_d3=n_d3)
        change = "" if prev is None else f"  change {free.time_s - prev:+.4f}"
        print(f"  {n_s:3d} x {n_d3:5d}: {free.time_s:.4f} (own trajectory "
              f"{free.trajectory_time_s:.4f}){change}  {wall:.2f} s")
        prev = free.time_s


def all_booms(dp: DpOptions, fixed_n: FixedOptions) -> None:
    print("every bundled boom: cycle totals [s]; fixed and free without the pump, with the "
          "pump in brackets; chained with the pump (as the simulator runs)")
    for path in sorted(BOOMS.glob("*.yaml")):
        spec = load_spec(path)
        if spec.schedule is None or not spec.cycles:
            continue
        no_pump = dataclasses.replace(spec, hydraulics=None)
        schedule = make_schedule(spec.schedule)
        for cycle in spec.cycles:
            three_d, points, slews = cycle_points(cycle)
            sim = simulate_cycle(spec, cycle, "exact")
            ideal = fixed_t = free_t = pump_t = wall_max = 0.0
            for i in range(len(points) - 1):
                a, b = points[i], points[i + 1]
                ideal += sim.segments[i].ideal_time_s
                fixed_t += fixed_schedule_bound(no_pump, schedule, a, b, cycle.speed, three_d,
                                                slew_start=slews[i], **fixed_n).time_s
                free, wall = timed(schedule_free_bound, no_pump, a, b, cycle.speed, three_d,
                                   slew_start=slews[i], **dp)
                free_t += free.time_s
                wall_max = max(wall_max, wall)
                if spec.hydraulics is not None:
                    pump_t += schedule_free_bound(spec, a, b, cycle.speed, three_d,
                                                  slew_start=slews[i], **dp).time_s
            pump = f" [{pump_t:.3f}]" if spec.hydraulics is not None else ""
            chained, wall = timed(cycle_schedule_free_bound, spec, cycle, **dp)
            print(f"  {spec.name:<22}{cycle.name:<12} ideal {ideal:7.3f}  fixed {fixed_t:7.3f}  "
                  f"free {free_t:7.3f}{pump}  chained {chained.time_s:7.3f} ({wall:.1f} s)  "
                  f"exact sim {sim.time_s:7.3f}   slowest DP {wall_max:.2f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _quick.add_flag(parser)
    quick = parser.parse_args().quick
    dp, fixed_n = (QUICK_DP, QUICK_FIXED) if quick else (DpOptions(), FixedOptions())
    paper_table(dp, fixed_n)
    convergence(GRIDS[:2] if quick else GRIDS)
    all_booms(dp, fixed_n)
    print(f"(default DP nodes: one per 0.15 m of path, e.g. {default_nodes(4.0)} for 4 m)")


if __name__ == "__main__":
    main()
