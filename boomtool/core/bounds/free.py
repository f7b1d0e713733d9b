"""The schedule-free bound: the lattice dynamic programme over path nodes × d3 cells, per
segment and chained over a cycle (:mod:`boomtool.core.bounds`, item 2)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from boomtool.core.bounds.paths import (
    CapacityFn,
    Point,
    SegmentPath,
    _check_speed,
    _describe,
    _frozen,
    _limits,
    _slew_valid,
    segment_path,
)
from boomtool.core.errors import BoundsError
from boomtool.core.hydraulics import joint_displacement
from boomtool.core.kinematics import inverse_planar
from boomtool.core.spec import JOINT_NAMES, BoomSpec

#: Grid points per joint for the integral of its displacement (flow bound).
FLOW_GRID = 2001


#: Default path-node spacing of the schedule-free DP [m], and the node count's range.
NODE_SPACING = 0.15


MIN_NODES = 6


MAX_NODES = 41


@dataclass(frozen=True)
class ScheduleFreeBound:
    """Lower bound over all extension trajectories, and the trajectory that achieves it.

    time_s: the DP's minimum time [s] (inf when no feasible cell sequence exists).
    trajectory_time_s: the time the returned trajectory itself needs by the same step rules at
    its exact points (no rounding slack) [s]; ≥ time_s, and the gap measures the grid's slack
    (the true optimum lies in between, up to the path discretisation). s: path nodes [m],
    shape (n_s,). d3: the optimal extension trajectory [m], shape (n_s,) (a representative
    point of each cell on the optimal cell sequence). theta: (θ0, θ1, θ2, d3) [rad, rad, rad, m]
    along it, shape (n_s, 4). step_time_s: the DP's time per step [s], shape (n_s − 1,).
    n_d3: number of d3 cells. feasible, message: as for :class:`FixedScheduleBound`.
    """

    time_s: float
    trajectory_time_s: float
    s: np.ndarray
    d3: np.ndarray
    theta: np.ndarray
    step_time_s: np.ndarray
    n_d3: int
    feasible: bool
    message: str


@dataclass(frozen=True)
class _FlowTable:
    """Per joint, lower Riemann sums of ∫ D⁺ dq and ∫ D⁻ dq over its range (module docstring):
    grid (FLOW_GRID, 4) [rad | m], cum_pos / cum_neg (FLOW_GRID, 4) [m³], pump_flow [m³/s]."""

    grid: np.ndarray
    cum_pos: np.ndarray
    cum_neg: np.ndarray
    pump_flow: float

    def cumulative(self, index: int, q: np.ndarray, up: bool) -> np.ndarray:
        """∫ D dq from the joint's lower limit to q [m³] (a lower bound), q's shape."""
        cum = self.cum_pos if up else self.cum_neg
        volume: np.ndarray = np.interp(q, self.grid[:, index], cum[:, index])
        return volume


def _flow_table(spec: BoomSpec) -> _FlowTable | None:
    if spec.hydraulics is None:
        return None
    joints = [spec.joints[n] for n in JOINT_NAMES]
    grid = np.stack([np.linspace(j.lower, j.upper, FLOW_GRID) for j in joints], axis=-1)
    d_pos, d_neg = joint_displacement(spec, grid)
    # each D_i must depend on q_i alone: re-evaluate with the other joints elsewhere
    shifted = np.stack([np.roll(grid[:, i], FLOW_GRID // 3) for i in range(4)], axis=-1)
    for i in range(4):
        probe = shifted.copy()
        probe[:, i] = grid[:, i]
        p_pos, p_neg = joint_displacement(spec, probe)
        if not (np.allclose(p_pos[:, i], d_pos[:, i], rtol=1e-9, atol=0)
                and np.allclose(p_neg[:, i], d_neg[:, i], rtol=1e-9, atol=0)):
            raise BoundsError(f"{spec.name}: the displacement of joint {JOINT_NAMES[i]} depends "
                              "on other joints; the flow bound assumes it does not",
                              what="hydraulics.displacement", value=JOINT_NAMES[i])
    step = np.diff(grid, axis=0)
    zero = np.zeros((1, 4))
    cum_pos = np.vstack([zero, np.cumsum(np.minimum(d_pos[:-1], d_pos[1:]) * step, axis=0)])
    cum_neg = np.vstack([zero, np.cumsum(np.minimum(d_neg[:-1], d_neg[1:]) * step, axis=0)])
    return _FlowTable(grid, cum_pos, cum_neg, spec.hydraulics.pump_flow)


@dataclass(frozen=True)
class _Lattice:
    """The DP's states: per node k and d3 cell c, boxes lo/hi of (θ1, θ2, d3) over the cell's
    feasible samples (n_s, n_d3, 3), NaN where the cell is infeasible; ok (n_s, n_d3); cell
    edges (n_d3 + 1,) [m]; rep: a feasible sample of each cell (n_s, n_d3, 3); and, with a
    pump, the cumulative displacement integrals at the box ends (n_s, n_d3, 3) each."""

    lo: np.ndarray
    hi: np.ndarray
    ok: np.ndarray
    edges: np.ndarray
    rep: np.ndarray
    flow_up_lo: np.ndarray | None
    flow_up_hi: np.ndarray | None
    flow_dn_lo: np.ndarray | None
    flow_dn_hi: np.ndarray | None


def schedule_free_bound(spec: BoomSpec, a: Point, b: Point, speed: float | None,
                        three_d: bool = False, n_s: int | None = None, n_d3: int = 1024,
                        capacity_floor: float | None = None,
                        capacity_fn: CapacityFn | None = None,
                        slew_start: float | None = None, substeps: int = 3,
                        band: int | None = None) -> ScheduleFreeBound:
    """Lower bound of the time over all extension trajectories on segment a → b (see module
    docstring), by DP over ``n_s`` path nodes × ``n_d3`` equal d3 cells.

    speed: commanded tip speed [m/s] (None: no cap). capacity_fn(r, z, d3) -> capacity ratio in
    [0, 1] (arrays of one shape, [m]); with ``capacity_floor`` states whose ratio is below it are
    excluded, and the bound is for that constrained problem. substeps: d3 samples per cell for
    the joint boxes (ends included). a, b, three_d, slew_start: as for :func:`segment_path`.

    Each step's rounding slack is about h·|∂q/∂d3| (h the cell width) however short the step,
    so the bound is tight when the extension moves many cells per step: refine n_d3 faster than
    n_s (n_d3 ∝ n_s² converges). n_s None picks one node per ``NODE_SPACING`` of path, between
    ``MIN_NODES`` and ``MAX_NODES``; with the default n_d3 that keeps the slack to a few per
    cent where the extension limits (see benchmarks/bench_bounds.py).

    Transitions between cells more than ``band`` apart are charged only the extension's own
    time (a lower bound of their full cost, found in O(n_d3) by prefix minima); if the optimal
    sequence uses one, the band is doubled and the DP rerun, so the result equals the full
    n_d3 × n_d3 DP (its optimal sequence costs the same in both). Default band: twice the cells
    the extension can cross at full speed while the tip covers one step at ``speed`` (1 m/s
    when uncapped).
    """
    cap = _check_speed(speed)
    _check_grid(n_d3, substeps, capacity_floor, capacity_fn)
    seg = _prepare(spec, a, b, cap, three_d, n_s, n_d3, substeps, capacity_floor, capacity_fn,
                   slew_start, band)
    if isinstance(seg, ScheduleFreeBound):
        return seg
    entry = np.where(seg.lattice.ok[0], 0.0, np.inf)
    total, cells, steps, _ = _chain(spec, [seg], cap, entry)
    if not math.isfinite(total):
        return _free_infeasible(seg.path, n_d3, "infeasible: no extension trajectory connects "
                                "the feasible states along the segment")
    return _free_result(spec, seg, cells[0], steps[0], total, speed)


def _check_grid(n_d3: int, substeps: int, capacity_floor: float | None,
                capacity_fn: CapacityFn | None) -> None:
    if n_d3 < 2 or substeps < 2:
        raise BoundsError(f"need n_d3 >= 2 and substeps >= 2, not {n_d3} and {substeps}")
    if (capacity_fn is None) != (capacity_floor is None):
        raise BoundsError("capacity_fn and capacity_floor go together: give both or neither")


@dataclass(frozen=True)
class _Segment:
    """One segment's DP setup: its path nodes, lattice and initial band."""

    path: SegmentPath
    lattice: _Lattice
    band: int


@dataclass(frozen=True)
class _Forward:
    """A forward pass over one segment: per step and destination cell the parent cell and
    whether the transition is outside the band (n_s − 1, n_d3), the step's cost [s], and the
    cost of each cell at the last node (n_d3,) [s]."""

    parent: np.ndarray
    far: np.ndarray
    step_cost: np.ndarray
    total: np.ndarray


def _prepare(spec: BoomSpec, a: Point, b: Point, cap: float, three_d: bool, n_s: int | None,
             n_d3: int, substeps: int, capacity_floor: float | None,
             capacity_fn: CapacityFn | None, slew_start: float | None,
             band: int | None) -> _Segment | ScheduleFreeBound:
    """Path nodes, lattice and band of segment a → b, or the infeasible result if some node
    has no feasible cell."""
    if n_s is None:
        n_s = default_nodes(math.dist(a, b))
    path = segment_path(a, b, three_d, n_s, slew_start, spec.geometry)
    slew_ok = _slew_valid(spec, path.theta_slew)
    lattice = _lattice(spec, path, n_d3, substeps, capacity_floor, capacity_fn, slew_ok)
    empty = ~np.any(lattice.ok, axis=1)
    if np.any(empty):
        k = int(np.argmax(empty))
        why = ("the slew angle is outside its limits" if not slew_ok[k] else
               "no extension reaches it within the joint limits"
               + (" and the capacity floor" if capacity_fn is not None else ""))
        return _free_infeasible(path, n_d3, f"infeasible at {_describe(path, k)}: {why}")
    if band is None:
        ext = spec.joints["extension"]
        pace = max(ext.speed_pos, ext.speed_neg) * path.length / (n_s - 1)
        pace /= cap if math.isfinite(cap) else 1.0
        band = math.ceil(2.0 * pace / max(lattice.edges[1] - lattice.edges[0], 1e-12))
    return _Segment(path, lattice, max(1, min(band, n_d3 - 1)))


def _chain(spec: BoomSpec, segs: list[_Segment], cap: float, entry: np.ndarray
           ) -> tuple[float, list[np.ndarray], list[np.ndarray], list[_Forward]]:
    """The banded DP over consecutive segments, the cost at each segment's last node carried
    to the next one's first node (the same tip point and the same cells), from ``entry`` at the
    first node. Returns (least total time [s], cell per node and time per step of each segment
    on the optimal sequence, the forward passes). Where the optimal sequence uses a transition
    outside a segment's band, that band is doubled and the DP rerun from that segment, so the
    result equals the full DP's (module docstring and :func:`schedule_free_bound`)."""
    n_d3 = segs[0].lattice.ok.shape[1]
    bands = [seg.band for seg in segs]
    entries: list[np.ndarray] = [entry] + [entry] * (len(segs) - 1)
    fws: list[_Forward] = []
    first = 0
    while True:
        del fws[first:]
        for i in range(first, len(segs)):
            seg = segs[i]
            fws.append(_forward(spec, seg.path, seg.lattice, cap, bands[i], entries[i]))
            if i + 1 < len(segs):
                entries[i + 1] = np.where(segs[i + 1].lattice.ok[0], fws[i].total, np.inf)
        last = int(np.argmin(fws[-1].total))
        total = float(fws[-1].total[last])
        if not math.isfinite(total):
            return total, [], [], fws
        cells: list[np.ndarray] = []
        steps: list[np.ndarray] = []
        widen = []
        for i in range(len(segs) - 1, -1, -1):
            fw = fws[i]
            n_s = fw.parent.shape[0] + 1
            c = np.empty(n_s, dtype=np.intp)
            c[-1] = last
            used_far = False
            for k in range(n_s - 2, -1, -1):
                c[k] = fw.parent[k, c[k + 1]]
                used_far |= bool(fw.far[k, c[k + 1]])
            cells.insert(0, c)
            steps.insert(0, fw.step_cost[np.arange(n_s - 1), c[1:]])
            if used_far and bands[i] < n_d3 - 1:
                widen.append(i)
            last = int(c[0])
        if not widen:
            return total, cells, steps, fws
        for i in widen:
            bands[i] = min(2 * bands[i], n_d3 - 1)
        first = min(widen)


def _free_result(spec: BoomSpec, seg: _Segment, cells: np.ndarray, steps: np.ndarray,
                 time_s: float, speed: float | None) -> ScheduleFreeBound:
    """The result for one segment's part of an optimal cell sequence."""
    path, lat = seg.path, seg.lattice
    chosen = lat.rep[np.arange(path.s.size), cells]  # (n_s, 3)
    theta = np.column_stack([path.theta_slew, chosen])
    own = float(np.sum(step_times(spec, path.s, theta, speed)))
    return ScheduleFreeBound(time_s, own, path.s, _frozen(chosen[:, 2].copy()), _frozen(theta),
                             _frozen(np.asarray(steps, dtype=float).copy()),
                             lat.ok.shape[1], True, "")


def step_times(spec: BoomSpec, s: np.ndarray, q: np.ndarray,
               speed: float | None) -> np.ndarray:
    """Least time of each step of a joint path q (n, 4) at path nodes s (n,) [m]: max of the tip
    (Δs / speed), each joint (|Δq_i| / limit in its direction) and the pump (oil between the
    nodes over pump_flow) [s], shape (n − 1,)."""
    cap = _check_speed(speed)
    lim_pos, lim_neg = _limits(spec)
    dq = np.diff(q, axis=0)
    t = np.max(np.where(dq > 0, dq / lim_pos, -dq / lim_neg), axis=1)
    t = np.maximum(t, np.diff(s) / cap)
    flow = _flow_table(spec)
    if flow is not None:
        vol = np.zeros(dq.shape[0])
        for i in range(4):
            up = flow.cumulative(i, q[1:, i], True) - flow.cumulative(i, q[:-1, i], True)
            dn = flow.cumulative(i, q[:-1, i], False) - flow.cumulative(i, q[1:, i], False)
            vol += np.where(dq[:, i] > 0, up, dn)
        t = np.maximum(t, vol / flow.pump_flow)
    times: np.ndarray = t
    return times


def default_nodes(length: float) -> int:
    """Path nodes of the schedule-free DP for a segment of ``length`` [m] (see its docstring)."""
    return int(min(MAX_NODES, max(MIN_NODES, math.ceil(length / NODE_SPACING) + 1)))


def _lattice(spec: BoomSpec, path: SegmentPath, n_d3: int, substeps: int,
             capacity_floor: float | None, capacity_fn: CapacityFn | None,
             slew_ok: np.ndarray) -> _Lattice:
    ext = spec.joints["extension"]
    edges = np.linspace(ext.lower, ext.upper, n_d3 + 1)
    frac = np.linspace(0.0, 1.0, substeps)
    d3 = edges[:-1, None] + (edges[1:] - edges[:-1])[:, None] * frac[None, :]  # (n_d3, m)
    r = path.tip[:, 0][:, None, None]
    z = path.tip[:, 1][:, None, None]
    sol = inverse_planar(spec.geometry, r, z, d3[None, :, :], spec.joints["boom"],
                         spec.joints["jib"])
    valid = sol.valid & slew_ok[:, None, None]  # (n_s, n_d3, m)
    if capacity_fn is not None and capacity_floor is not None:
        rr, zz, dd = np.broadcast_arrays(r, z, d3[None, :, :])
        valid &= np.asarray(capacity_fn(rr, zz, dd), dtype=float) >= capacity_floor
    ok = np.any(valid, axis=-1)
    values = np.stack([sol.theta_boom, sol.theta_jib, np.broadcast_to(d3[None], valid.shape)],
                      axis=-1)  # (n_s, n_d3, m, 3)
    lo = np.min(np.where(valid[..., None], values, np.inf), axis=2)
    hi = np.max(np.where(valid[..., None], values, -np.inf), axis=2)
    lo[~ok] = np.nan
    hi[~ok] = np.nan
    centre_order = np.argsort(np.abs(frac - 0.5), kind="stable")
    pick = centre_order[np.argmax(valid[:, :, centre_order], axis=-1)]  # (n_s, n_d3)
    rep = np.take_along_axis(values, pick[:, :, None, None], axis=2)[:, :, 0, :]
    return _make_lattice(spec, lo, hi, ok, edges, rep)


def _make_lattice(spec: BoomSpec, lo: np.ndarray, hi: np.ndarray, ok: np.ndarray,
                  edges: np.ndarray, rep: np.ndarray) -> _Lattice:
    """A :class:`_Lattice` from its boxes, with the flow integrals at the box ends."""
    flow = _flow_table(spec)
    cums: list[np.ndarray | None] = [None, None, None, None]
    if flow is not None:
        cums = [np.stack([flow.cumulative(j + 1, box[..., j], up) for j in range(3)], axis=-1)
                for up, box in ((True, lo), (True, hi), (False, lo), (False, hi))]
    return _Lattice(lo, hi, ok, edges, rep, *cums)


def _forward(spec: BoomSpec, path: SegmentPath, lat: _Lattice, cap: float, band: int,
             entry: np.ndarray) -> _Forward:
    """The banded DP's forward pass over one segment from the cost ``entry`` (n_d3,) [s] of each
    cell at its first node (inf where the cell is infeasible or not allowed)."""
    lim_pos, lim_neg = _limits(spec)
    flow = _flow_table(spec)
    n_s, n_d3 = lat.ok.shape
    ds = np.diff(path.s)
    d_slew = np.diff(path.theta_slew)
    base = np.maximum(ds / cap, np.where(d_slew > 0, d_slew / lim_pos[0], -d_slew / lim_neg[0]))
    if flow is not None:
        t0 = path.theta_slew
        slew_vol = np.where(d_slew > 0,
                            flow.cumulative(0, t0[1:], True) - flow.cumulative(0, t0[:-1], True),
                            flow.cumulative(0, t0[:-1], False) - flow.cumulative(0, t0[1:], False))
    dest = np.arange(n_d3)
    # the candidate sources of destination cell b are cells b - band .. b + band: windows
    # (n_d3, 2 band + 1) of arrays padded by ``band`` on each side (no gathers)
    offsets = np.arange(-band, band + 1)
    edges = lat.edges
    # transitions further than the band: only the extension's own time, by prefix minima
    far_up = dest - band - 1  # sources a <= b - band - 1 (d3 grows from a to b)
    far_dn = dest + band + 1  # sources a >= b + band + 1
    total = np.asarray(entry, dtype=float)
    parent = np.empty((n_s - 1, n_d3), dtype=np.intp)
    far = np.zeros((n_s - 1, n_d3), dtype=bool)
    step_cost = np.empty((n_s - 1, n_d3))
    hi = [_padded(box, band, np.nan) for box in _joint_major(lat.hi)]
    lo = [_padded(box, band, np.nan) for box in _joint_major(lat.lo)]
    flows = None
    if flow is not None:
        boxes = [[_padded(b, band, np.nan) for b in _joint_major(box)]
                 for box in (lat.flow_up_lo, lat.flow_up_hi, lat.flow_dn_lo, lat.flow_dn_hi)]
        flows = [[box[j] for box in boxes] for j in range(3)]
    bad = _padded(~lat.ok, band, True)
    work = _Buffers((n_d3, 2 * band + 1), flow is not None)
    for k in range(n_s - 1):
        pump = None if flow is None or flows is None else (slew_vol[k], flow.pump_flow, flows)
        cand = _transition_times(k, band, base[k], lim_pos, lim_neg, lo, hi, pump, work)
        np.add(_window(_padded(total[None], band, np.inf)[0], band), cand, out=cand)
        # candidate cost, inf where infeasible (or outside the cells):
        np.copyto(cand, np.inf, where=_window(bad[k], band) | bad[k + 1][band:-band or None,
                                                                          None])
        best = np.argmin(cand, axis=1)
        near_value = cand[dest, best]
        near_parent = np.clip(dest + offsets[best], 0, n_d3 - 1)
        # far sources: cost >= max(base, gap_d3 / lim) with the d3 gap between the cell edges
        masked = np.where(lat.ok[k], total, np.inf)
        up_key = masked - edges[1:] / lim_pos[3]
        dn_key = masked + edges[:-1] / lim_neg[3]
        up_min, up_arg = _running_min(up_key)
        dn_min, dn_arg = _running_min(dn_key[::-1])
        dn_min, dn_arg = dn_min[::-1], (n_d3 - 1 - dn_arg)[::-1]
        far_value = np.full(n_d3, np.inf)
        far_parent = np.zeros(n_d3, dtype=np.intp)
        has_up = far_up >= 0
        iu = far_up[has_up]
        far_value[has_up] = up_min[iu] + edges[:-1][has_up] / lim_pos[3]
        far_parent[has_up] = up_arg[iu]
        has_dn = far_dn <= n_d3 - 1
        idn = far_dn[has_dn]
        dn_value = dn_min[idn] - edges[1:][has_dn] / lim_neg[3]
        better = dn_value < far_value[has_dn]
        far_value[has_dn] = np.where(better, dn_value, far_value[has_dn])
        far_parent[has_dn] = np.where(better, dn_arg[idn], far_parent[has_dn])
        far_value = np.maximum(far_value, np.min(masked) + base[k])
        far_value = np.where(lat.ok[k + 1], far_value, np.inf)
        use_far = far_value < near_value
        new_total = np.where(use_far, far_value, near_value)
        parent[k] = np.where(use_far, far_parent, near_parent)
        far[k] = use_far
        step_cost[k] = new_total - np.where(np.isfinite(new_total), total[parent[k]], 0.0)
        total = new_total
    return _Forward(parent, far, step_cost, total)


def _joint_major(box: np.ndarray | None) -> list[np.ndarray]:
    """A lattice array (n_s, n_d3, 3) as three contiguous (n_s, n_d3) arrays, one per joint
    (the DP's windows on a contiguous row are faster than strided ones)."""
    assert box is not None
    return [np.ascontiguousarray(box[..., j]) for j in range(3)]


def _padded(rows: np.ndarray, band: int, fill: float | bool) -> np.ndarray:
    """(n_s, n_d3) rows padded with ``fill`` by ``band`` cells on each side."""
    return np.pad(rows, ((0, 0), (band, band)), constant_values=fill)


def _window(row: np.ndarray, band: int) -> np.ndarray:
    """The (n_d3, 2 band + 1) view of a padded row whose [b, o] is the unpadded row's cell
    b + o − band (the source of destination b at offset o − band; the pad outside the cells)."""
    return np.lib.stride_tricks.sliding_window_view(row, 2 * band + 1)


class _Buffers:
    """Scratch arrays of the transition times, reused across the nodes of a forward pass."""

    def __init__(self, shape: tuple[int, int], pump: bool):
        self.gap = np.empty(shape)
        self.part = np.empty(shape)
        self.up = np.empty(shape, dtype=bool)
        self.vol = np.empty(shape) if pump else None


def _transition_times(k: int, band: int, base: float, lim_pos: np.ndarray,
                      lim_neg: np.ndarray, lo: list[np.ndarray], hi: list[np.ndarray],
                      pump: tuple[float, float, list[list[np.ndarray]]] | None,
                      work: _Buffers) -> np.ndarray:
    """Least time [s] of each banded transition from node k's cell b + o − band to node
    k + 1's cell b, shape (n_d3, 2 band + 1): max of ``base`` (tip and slew), each joint's box
    gap over its limit and, with ``pump`` = (slew oil volume, pump flow, per joint the flow
    integrals up_lo, up_hi, dn_lo, dn_hi), the oil over the flow. lo, hi: per joint
    (n_s, n_d3 + 2 band), padded (:func:`_padded`); a new array, the rest of ``work`` scratch.

    A gap <= 0 costs nothing: it cannot raise the max over ``base`` >= 0, so the times need no
    mask (NaN, an infeasible cell or the pad, only appears in transitions the caller masks
    out); the pump volume keeps its mask and its sum order, so the result is the same to the
    last bit as with masked times."""
    inner = slice(band, -band or None)  # the destination cells of a padded row
    t = np.full(work.gap.shape, base)
    gap, part, up = work.gap, work.part, work.up
    vol = None
    if pump is not None and work.vol is not None:
        vol = work.vol
        vol.fill(pump[0])
    for j in range(3):
        for rising in (True, False):
            if rising:  # the joint must rise from the source's box to the destination's
                np.subtract(lo[j][k + 1][inner, None], _window(hi[j][k], band), out=gap)
            else:
                np.subtract(_window(lo[j][k], band), hi[j][k + 1][inner, None], out=gap)
            if vol is not None and pump is not None:
                up_lo, up_hi, dn_lo, dn_hi = pump[2][j]
                with np.errstate(invalid="ignore"):
                    np.greater(gap, 0, out=up)
                if rising:
                    np.subtract(up_lo[k + 1][inner, None], _window(up_hi[k], band), out=part)
                else:
                    np.subtract(_window(dn_lo[k], band), dn_hi[k + 1][inner, None], out=part)
                np.copyto(part, 0.0, where=~up)
                np.add(vol, part, out=vol)
            np.divide(gap, lim_pos[j + 1] if rising else lim_neg[j + 1], out=gap)
            np.maximum(t, gap, out=t)
    if vol is not None and pump is not None:
        np.divide(vol, pump[1], out=vol)
        np.maximum(t, vol, out=t)
    return t


def _running_min(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Prefix minimum of a 1-D array and the index where it is attained."""
    acc = np.minimum.accumulate(values)
    idx = np.arange(values.size)
    hit = np.where(values <= acc, idx, 0)
    return acc, np.maximum.accumulate(hit)


def _free_infeasible(path: SegmentPath, n_d3: int, message: str) -> ScheduleFreeBound:
    n = path.s.size
    return ScheduleFreeBound(math.inf, math.inf, path.s, _frozen(np.full(n, np.nan)),
                             _frozen(np.full((n, 4), np.nan)),
                             _frozen(np.full(n - 1, np.inf)), n_d3, False, message)
