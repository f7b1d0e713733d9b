"""The schedule-free bound of a whole cycle: the segments' lattices chained, each segment
entered in the d3 cells the one before ends in, from the simulator's start extension
(:mod:`boomtool.core.bounds.free` holds the segment's dynamic programme)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from boomtool.core.bounds.free import (
    ScheduleFreeBound,
    _chain,
    _check_grid,
    _free_infeasible,
    _free_result,
    _make_lattice,
    _prepare,
    _Segment,
)
from boomtool.core.bounds.paths import (
    LIMIT_TOL,
    CapacityFn,
    _check_speed,
    _describe,
    _slew_valid,
    cycle_points,
)
from boomtool.core.errors import BoundsError
from boomtool.core.kinematics import inverse_planar
from boomtool.core.schedule import make_schedule
from boomtool.core.spec import BoomSpec, Cycle


@dataclass(frozen=True)
class CycleFreeBound:
    """Schedule-free lower bound of a whole cycle with d3 continuous across the waypoints.

    time_s: the chained DP's minimum time [s] (inf when infeasible). segments: per segment its
    part of the optimal chained trajectory (s, d3, theta, step_time_s as for
    :class:`ScheduleFreeBound`; its time_s is the segment's share of the cycle's bound, not a
    bound of the segment on its own; its trajectory_time_s the time of its part of the
    trajectory). trajectory_time_s: the whole trajectory's own time [s] (≥ time_s).
    start_d3: the extension the cycle starts from [m], None for a free start. feasible,
    message: as for :class:`ScheduleFreeBound` (the message names the segment).
    """

    time_s: float
    segments: tuple[ScheduleFreeBound, ...]
    trajectory_time_s: float
    feasible: bool
    message: str
    start_d3: float | None = None


def cycle_schedule_free_bound(spec: BoomSpec, cycle: Cycle, speed: float | None = None,
                              start_d3: float | str | None = None,
                              capacity_floor: float | None = None,
                              capacity_fn: CapacityFn | None = None, n_d3: int = 1024,
                              n_s: int | None = None, substeps: int = 3,
                              band: int | None = None) -> CycleFreeBound:
    """Schedule-free lower bound of ``cycle`` at ``speed`` [m/s] (default the cycle's own), by
    the DP of :func:`schedule_free_bound` chained over the segments: the cost of each d3 cell at
    a segment's last node is the entry cost of the same cell at the next segment's first node
    (the same waypoint and the same cells: the extension's range cut into ``n_d3`` cells for
    every segment), so d3 is continuous across the waypoints (module docstring).

    start_d3: the extension at the first waypoint [m] (only that state has cost 0: the first
    node's box of its cell is that exact joint state), ``"free"`` (any cell), or None (default):
    the simulator's initial state (:func:`boomtool.core.simulate.initial_state` with the spec's
    schedule) when the spec has a schedule, else free. The other arguments are as for
    :func:`schedule_free_bound` (n_s: nodes per segment, None for the per-length default).
    With a free start the result is at least the sum of the segments' own bounds (with the
    same grids), and a given start only raises it.
    """
    speed = cycle.speed if speed is None else speed
    cap = _check_speed(speed)
    _check_grid(n_d3, substeps, capacity_floor, capacity_fn)
    three_d, points, slews = cycle_points(cycle, spec.geometry)
    if start_d3 is None:
        start_d3 = simulator_start_d3(spec, cycle)
    elif isinstance(start_d3, str) and start_d3 != "free":
        raise BoundsError(f"start_d3 must be a number of metres, 'free' or None, not {start_d3!r}",
                          what="start_d3", value=start_d3)
    segs: list[_Segment] = []
    for i in range(len(points) - 1):
        seg = _prepare(spec, points[i], points[i + 1], cap, three_d, n_s, n_d3, substeps,
                       capacity_floor, capacity_fn, slews[i], band)
        if isinstance(seg, ScheduleFreeBound):
            return _cycle_infeasible(segs, f"segment {i + 1}: {seg.message}", None, seg)
        segs.append(seg)
    if not segs:
        raise BoundsError(f"cycle {cycle.name} has no segment")
    fixed = None if start_d3 == "free" else float(start_d3)
    entry = np.where(segs[0].lattice.ok[0], 0.0, np.inf)
    if fixed is not None:
        pinned = _pin_start(spec, segs[0], fixed, capacity_floor, capacity_fn)
        if isinstance(pinned, str):
            return _cycle_infeasible(segs, pinned, fixed)
        segs[0] = pinned
        entry = np.where(pinned.lattice.ok[0], 0.0, np.inf)
    total, cells, steps, fws = _chain(spec, segs, cap, entry)
    if not math.isfinite(total):
        dead = next(i for i, fw in enumerate(fws) if not np.any(np.isfinite(fw.total)))
        return _cycle_infeasible(segs, f"segment {dead + 1}: infeasible: no extension "
                                 "trajectory connects the feasible states from the start",
                                 fixed)
    parts = tuple(_free_result(spec, seg, c, st, float(np.sum(st)), speed)
                  for seg, c, st in zip(segs, cells, steps, strict=True))
    own = float(sum(p.trajectory_time_s for p in parts))
    return CycleFreeBound(total, parts, own, True, "", fixed)


def simulator_start_d3(spec: BoomSpec, cycle: Cycle) -> float | str:
    """The extension the simulator starts ``cycle`` from [m]: the d3 of
    :func:`boomtool.core.simulate.initial_state` with the spec's schedule at the first waypoint; or
    "free" when the spec has no schedule (or the first waypoint is out of reach, where the
    simulation fails anyway and the chained DP reports what it can)."""
    if spec.schedule is None:
        return "free"
    from boomtool.core.errors import SimulationError
    from boomtool.core.simulate import initial_state

    (r0, z0), slew0 = cycle.waypoints[0], (cycle.slew[0] if cycle.slew else 0.0)
    try:
        return initial_state(spec, make_schedule(spec.schedule), r0, z0, slew0)[3]
    except SimulationError:
        return "free"


def _pin_start(spec: BoomSpec, seg: _Segment, d3: float, capacity_floor: float | None,
               capacity_fn: CapacityFn | None) -> _Segment | str:
    """The segment with its first node restricted to the exact state with extension d3: only
    the cell(s) containing d3 stay feasible, each with the box of that one joint state. A
    message instead when that state is outside the limits (or below the capacity floor)."""
    path, lat = seg.path, seg.lattice
    ext = spec.joints["extension"]
    r, z = (np.array([v]) for v in path.tip[0])
    sol = inverse_planar(spec.geometry, r, z, np.array([d3]), spec.joints["boom"],
                         spec.joints["jib"])
    where = f"start d3 = {d3:.3f} m at {_describe(path, 0)}"
    if not (ext.lower - LIMIT_TOL <= d3 <= ext.upper + LIMIT_TOL):
        return f"the {where} is outside the extension's limits"
    if not (bool(sol.valid[0]) and bool(_slew_valid(spec, path.theta_slew[:1])[0])):
        return f"the {where} is outside the joint limits"
    if capacity_fn is not None and capacity_floor is not None:
        ratio = float(np.asarray(capacity_fn(r, z, np.array([d3])), dtype=float)[0])
        if not ratio >= capacity_floor:
            return f"the {where} has capacity ratio {ratio:.3f} < the floor {capacity_floor:g}"
    point = np.array([sol.theta_boom[0], sol.theta_jib[0], d3])
    inside = (lat.edges[:-1] <= d3 + LIMIT_TOL) & (lat.edges[1:] >= d3 - LIMIT_TOL)
    lo, hi, ok, rep = lat.lo.copy(), lat.hi.copy(), lat.ok.copy(), lat.rep.copy()
    ok[0] = inside
    lo[0], hi[0] = np.nan, np.nan
    lo[0, inside] = hi[0, inside] = rep[0, inside] = point
    return _Segment(path, _make_lattice(spec, lo, hi, ok, lat.edges, rep), seg.band)


def _cycle_infeasible(segs: list[_Segment], message: str, start_d3: float | None = None,
                      failed: ScheduleFreeBound | None = None) -> CycleFreeBound:
    """An infeasible cycle bound: the part of every segment in ``segs`` infeasible, then the
    ``failed`` segment's own result if given."""
    parts = [_free_infeasible(seg.path, seg.lattice.ok.shape[1], message) for seg in segs]
    if failed is not None:
        parts.append(failed)
    return CycleFreeBound(math.inf, tuple(parts), math.inf, False, message, start_d3)
