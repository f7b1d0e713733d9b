"""Strategies on the same cycles against the schedule-free lower bound (issue 8).

For each cycle: the schedule-free bound of the whole cycle
(:func:`boomtool.core.bounds.cycle_schedule_free_bound`: d3 continuous across the waypoints, from
the simulator's initial extension when the spec has a schedule), and for each strategy of
:mod:`boomtool.core.strategies` the simulated cycle time, its ratio to the bound, the smallest
capacity ratio along the path (capacity with the extension the strategy chose over the best
extension at that tip position, sampled along the time series) and the joint travel. The
look-ahead strategy follows, segment by segment, the optimal d3 trajectory of the same chained
bound computed under a capacity floor (default 95 % of the optimal capacity at each path point).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from boomtool.core import bounds
from boomtool.core.bounds import cycle_points
from boomtool.core.control import SaturationMode
from boomtool.core.errors import SimulationError
from boomtool.core.fit import point_capacity_ratio
from boomtool.core.schedule import make_schedule
from boomtool.core.simulate import SERIES_COLUMNS, CycleResult, simulate_cycle
from boomtool.core.spec import JOINT_NAMES, BoomSpec, Cycle
from boomtool.core.strategies import factory

STRATEGIES: tuple[str, ...] = ("schedule-paper", "schedule-exact", "pseudo-inverse",
                               "capacity-gradient", "look-ahead", "look-ahead-strict")
#: Capacity floor of the look-ahead strategy, as a ratio of the optimal capacity [1].
CAPACITY_FLOOR = 0.95
#: Capacity ratios along a path are sampled every this many steps.
SAMPLE_EVERY = 25


@dataclass(frozen=True)
class StrategyResult:
    """name; time_s [s]; ratio_to_bound [1]; min_capacity_ratio [1] (NaN without lift data);
    travel: per joint total |Δq| [rad | m]; failed: the error message if the cycle failed."""

    name: str
    time_s: float
    ratio_to_bound: float
    min_capacity_ratio: float
    travel: dict[str, float]
    failed: str = ""
    ratio_to_accel_reference: float = float("nan")


@dataclass(frozen=True)
class CycleComparison:
    name: str
    bound_s: float
    floor_bound_s: float
    ideal_s: float
    strategies: tuple[StrategyResult, ...]
    floor: float = CAPACITY_FLOOR
    accel_reference_s: float = float("nan")


def capacity_along(spec: BoomSpec, run: CycleResult) -> float:
    """Smallest capacity ratio along a simulated cycle (NaN without lift data)."""
    if spec.lift is None:
        return float("nan")
    series = run.series[::SAMPLE_EVERY]
    col = SERIES_COLUMNS.index
    ratio = point_capacity_ratio(spec, series[:, col("r_m")], series[:, col("z_m")],
                                 series[:, col("d3_m")])
    return float(np.nanmin(ratio))


def travel(run: CycleResult) -> dict[str, float]:
    q = run.series[:, 2:6]
    return {name: float(np.sum(np.abs(np.diff(q[:, i])))) for i, name in enumerate(JOINT_NAMES)}


def capacity_fn(spec: BoomSpec) -> bounds.CapacityFn:
    """(r, z, d3) arrays -> capacity ratio, for the bound's capacity floor."""
    def fn(r: np.ndarray, z: np.ndarray, d3: np.ndarray) -> np.ndarray:
        ratio: np.ndarray = np.nan_to_num(point_capacity_ratio(spec, r, z, d3), nan=0.0)
        return ratio
    return fn


def compare_cycle(spec: BoomSpec, cycle: Cycle, speed: float | None = None,
                  strategies: tuple[str, ...] = STRATEGIES,
                  floor: float = CAPACITY_FLOOR) -> CycleComparison:
    speed = cycle.speed if speed is None else speed
    _, points, _ = cycle_points(cycle, spec.geometry)
    start = bounds.simulator_start_d3(spec, cycle)  # simulate.initial_state's d3, or free
    free = bounds.cycle_schedule_free_bound(spec, cycle, speed, start_d3=start)
    floored = None
    if spec.lift is not None:
        floored = bounds.cycle_schedule_free_bound(spec, cycle, speed, start_d3=start,
                                                   capacity_floor=floor,
                                                   capacity_fn=capacity_fn(spec))
        if not floored.feasible and start != "free":
            # the initial state itself may be below the floor: hold it from there on
            floored = bounds.cycle_schedule_free_bound(spec, cycle, speed, start_d3="free",
                                                       capacity_floor=floor,
                                                       capacity_fn=capacity_fn(spec))
    bound_s = free.time_s
    floor_s = floored.time_s if floored is not None else float("nan")
    accel_s = accel_reference(spec, cycle, speed)
    ideal = sum(float(np.linalg.norm(np.subtract(b, a)))
                for a, b in itertools.pairwise(points)) / speed
    results = []
    for name in strategies:
        try:
            if name in ("schedule-paper", "schedule-exact"):
                if spec.schedule is None:
                    raise SimulationError("the spec has no d3 schedule")
                mode: SaturationMode = "paper" if name == "schedule-paper" else "exact"
                run = simulate_cycle(spec, cycle, mode, speed=speed)
            elif name.startswith("look-ahead"):
                source = floored if floored is not None and floored.feasible else free
                if not source.feasible:
                    raise SimulationError(f"no schedule-free trajectory: {source.message}")
                trajectories = [(b.s, b.d3) for b in source.segments]
                run = simulate_cycle(spec, cycle, speed=speed,
                                     strategy=factory(name, spec, trajectories))
            else:
                if name == "capacity-gradient" and spec.lift is None:
                    raise SimulationError("the capacity-gradient strategy needs lift data")
                run = simulate_cycle(spec, cycle, speed=speed, strategy=factory(name, spec))
        except SimulationError as exc:
            results.append(StrategyResult(name, float("nan"), float("nan"), float("nan"), {},
                                          str(exc)))
            continue
        results.append(StrategyResult(name, run.time_s, run.time_s / bound_s,
                                      capacity_along(spec, run), travel(run),
                                      ratio_to_accel_reference=run.time_s / accel_s))
    return CycleComparison(cycle.name, bound_s, floor_s, ideal, tuple(results), floor, accel_s)


def accel_reference(spec: BoomSpec, cycle: Cycle, speed: float) -> float:
    """The acceleration-aware fixed-schedule reference time of the cycle [s]: the sum over
    segments of :attr:`boomtool.core.bounds.FixedScheduleBound.accel_time_s` (at rest at every
    waypoint, as the simulator's profile with acceleration limits); NaN without acceleration
    limits or schedule. A reference, not a bound: d3 held on its schedule, which the controller
    lets lag, so a simulated cycle may beat it (by 1-4 % against an independent time-optimal
    solver, issue 31); "bound" is kept for what nothing beats."""
    if spec.schedule is None or all(j.accel_max is None for j in spec.joints.values()):
        return float("nan")
    schedule = make_schedule(spec.schedule)
    three_d, points, slews = cycle_points(cycle, spec.geometry)
    total = 0.0
    for i in range(len(points) - 1):
        seg = bounds.fixed_schedule_bound(spec, schedule, points[i], points[i + 1], speed,
                                          three_d, 2001, slews[i])
        if seg.accel_time_s is None:
            return float("nan")
        total += seg.accel_time_s
    return total
