"""Designing the ECU's schedule tables: the grid (evenly spaced, on whole millimetres) and the
d3 node values, under an error tolerance and a byte cap.

Two ways to choose the d3 node values (the gradient tables are always sampled from the analytic
gradient):

- ``sampled``: the schedule's value at each node. Error bound a priori: B = h_r²/8·max|d3_rr| +
  h_z²/8·max|d3_zz|.
- ``minimax``: node values that minimise the largest |bilinear − schedule| over a sub-grid of
  ``sub`` × ``sub`` points per cell (a linear programme, HiGHS). Bilinear interpolation of
  sampled values errs to one side where the schedule curves, so shifting the nodes by about
  half the error roughly halves it, for the same bytes. Bound (certified, not a priori): inside
  each sub-cell the table is bilinear, so |table − d3| ≤ max over the sub-grid + B/sub² (the
  sub-cell's own interpolation bound). The lookup clips d3 to a range that holds the schedule,
  which can only reduce the error, so node values may leave the schedule's range (by at most
  B).

The grid search for ``minimax`` is guided by the a-priori bound: the ratio of the certified to
the a-priori bound measured on one grid predicts the next candidate.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from boomtool.core.errors import ExportError
from boomtool.core.kinematics import workspace_envelope
from boomtool.core.schedule import Schedule
from boomtool.core.spec import BoomSpec
from boomtool.core.tables import (
    ENTRY_BYTES,
    Axis,
    ScheduleTables,
    a_priori_bound,
    bilinear_lookup,
    curvature,
    find_jump_cells,
    in_jump_cell,
    prelookup,
)

if TYPE_CHECKING:
    from scipy.sparse import csr_matrix

NODE_VALUE_METHODS: tuple[str, ...] = ("minimax", "sampled")

#: Share of the tolerance allowed for the between-sub-samples term B/sub² of the certificate.
_SUB_SHARE = 0.05
#: Upper limit on LP sample points (keeps one solve near a second on a 2-core machine).
_MAX_SAMPLES = 120_000
#: Nodes whose neighbouring cells all err less than this share of the tolerance stay sampled.
_ACTIVE_SHARE = 0.02
#: HiGHS method for both LP stages (the tie-breaking stage narrows the method dependence).
_LP_METHOD = "highs-ipm"
#: Minimax node values are rounded to this many decimals of a metre (1 µm).
_NODE_DECIMALS = 6
#: Grid candidates tried by the minimax search (each is one LP).
_MAX_TRIES = 3
#: First guess of certified/a-priori bound ratio (measured 0.25-0.33 on the booms in booms/).
_FIRST_RATIO = 0.3
#: After a miss, the next candidate's predicted ratio is the measured one times this.
_GROW = 1.04
#: After a hit, try a smaller grid only if it saves more than this share of the nodes.
_WORTH_SHRINKING = 0.93


def table_domain(spec: BoomSpec) -> tuple[tuple[float, float], tuple[float, float]]:
    """(r range, z range) [m] the tables cover: the workspace envelope, r from 0 at least."""
    env = workspace_envelope(spec.geometry, spec.joints)
    return (max(env.r_min, 0.0), env.r_max), (env.z_min, env.z_max)


def mm_axis(start: float, step: float, count: int, pow2: bool = False) -> Axis:
    """An axis on whole millimetres (start rounded down, step up), so the fixed-point variant's
    integer-mm index search uses exactly the same nodes; it still covers the range. ``pow2``:
    the step is rounded up to a power of two millimetres (the int16 index is then a shift)."""
    return Axis(math.floor(start * 1000.0) / 1000.0, _mm_step(step, pow2), count)


def _mm_step(step: float, pow2: bool = False) -> float:
    """The step :func:`mm_axis` uses for ``step`` [m]."""
    if not pow2:
        return math.ceil(step * 1000.0) / 1000.0
    mm = max(math.ceil(step * 1000.0), 1)
    return (1 << (mm - 1).bit_length()) / 1000.0


def _grids(max_cells: int) -> Iterator[tuple[int, int]]:
    """Every (nr, nz) with at least 4 nodes per axis and nr·nz ≤ max_cells."""
    for nr in range(4, max_cells // 4 + 1):
        for nz in range(4, max_cells // nr + 1):
            yield nr, nz


def choose_grid(curv: tuple[float, float], r_range: tuple[float, float],
                z_range: tuple[float, float], tolerance: float, max_cells: int,
                ratio: float = 1.0, pow2: bool = False) -> tuple[Axis, Axis, bool]:
    """The grid with the fewest nodes whose predicted error ratio·B meets ``tolerance`` [m]
    within ``max_cells`` nodes per table; if none does, the one with the smallest B that fits.
    Returns (r axis, z axis, whether the prediction meets the tolerance)."""
    lr, lz = r_range[1] - r_range[0], z_range[1] - z_range[0]
    best_fit, best_any = None, None
    for nr, nz in _grids(max_cells):
        bound = a_priori_bound(curv, _mm_step(lr / (nr - 1), pow2),
                               _mm_step(lz / (nz - 1), pow2))
        if ratio * bound <= tolerance:
            key = (nr * nz, bound)
            if best_fit is None or key < best_fit[0]:
                best_fit = (key, nr, nz)
        if best_any is None or (bound, nr * nz) < best_any[0]:
            best_any = ((bound, nr * nz), nr, nz)
    chosen = best_fit or best_any
    assert chosen is not None  # at least one grid was tried
    _, nr, nz = chosen
    return (mm_axis(r_range[0], lr / (nr - 1), nr, pow2),
            mm_axis(z_range[0], lz / (nz - 1), nz, pow2), best_fit is not None)


def _interpolation_matrix(r: Axis, z: Axis, rs: np.ndarray, zs: np.ndarray) -> csr_matrix:
    """Sparse (m, nr·nz) matrix A with A @ table.ravel() = bilinear value at the m points."""
    import scipy.sparse as sp

    ir, wr, _ = prelookup(r, rs, np.float64)
    iz, wz, _ = prelookup(z, zs, np.float64)
    nz = z.count
    cols = np.stack([ir * nz + iz, ir * nz + iz + 1, (ir + 1) * nz + iz,
                     (ir + 1) * nz + iz + 1], axis=1).ravel()
    vals = np.stack([(1 - wr) * (1 - wz), (1 - wr) * wz, wr * (1 - wz), wr * wz],
                    axis=1).ravel()
    rows = np.repeat(np.arange(rs.size), 4)
    return sp.csr_matrix((vals, (rows, cols)), shape=(rs.size, r.count * nz))


def _sub_grid(r: Axis, z: Axis, sub: int) -> tuple[np.ndarray, np.ndarray]:
    """``sub`` points per cell along each axis, node-aligned (so each sub-cell lies in one
    table cell); flattened (r, z) arrays."""
    rs = np.linspace(r.start, r.stop, (r.count - 1) * sub + 1)
    zs = np.linspace(z.start, z.stop, (z.count - 1) * sub + 1)
    rr, zz = np.meshgrid(rs, zs, indexing="ij")
    return rr.ravel(), zz.ravel()


def sub_samples_for(bound: float, tolerance: float, cells: int) -> int:
    """Sub-samples per cell edge so that B/sub² ≤ _SUB_SHARE·tolerance (2 … 8), within the LP's
    sample budget."""
    need = math.ceil(math.sqrt(max(bound, 0.0) / (_SUB_SHARE * tolerance)))
    budget = max(2, int(math.sqrt(_MAX_SAMPLES / max(cells, 1))))
    return int(min(max(need, 2), 8, budget))


#: Stage 1 solutions of :func:`minimax_d3` by (r axis, z axis, sub-samples per cell edge).
Stage1Cache = dict[tuple[Axis, Axis, int], np.ndarray]


@dataclass(frozen=True)
class MinimaxFit:
    """values: d3 node values (nr, nz) [m]; bound: their certified error bound [m];
    value_range: (min, max) [m] that holds the schedule everywhere on the grid (the lookup may
    clip to it without adding error)."""

    values: np.ndarray
    bound: float
    value_range: tuple[float, float]


def _solve(cost: np.ndarray, a_ub: csr_matrix, b_ub: np.ndarray, bounds: np.ndarray
           ) -> np.ndarray:
    from scipy.optimize import linprog

    res = linprog(cost, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method=_LP_METHOD)
    if res.status != 0:
        raise ExportError(f"the minimax table fit failed ({res.message}); "
                          "use --node-values sampled")
    x: np.ndarray = res.x
    return x


def minimax_d3(schedule: Schedule, r: Axis, z: Axis, sampled: np.ndarray, bound: float,
               jump_cells: np.ndarray | None, sub: int, tolerance: float,
               unique: bool = True, stage1_cache: Stage1Cache | None = None) -> MinimaxFit:
    """d3 node values minimising the largest bilinear error on the ``sub`` sub-grid, each
    within ``bound`` of its sampled value, with their certified error bound.

    Stage 1 (LP): minimise t subject to |A x − d3| ≤ t on the sub-grid. The optimum is highly
    degenerate (only the nodes of the worst cells are pinned), so solvers and versions may
    return different optimal x. Stage 2 (``unique``): keep the error within t*(1 + 1e-6) and
    minimise Σ wᵢ|xᵢ − sampledᵢ| with generic weights wᵢ: nodes leave their samples only as far
    as the error needs (on the paper boom at 20 × 34: 161 nodes moved instead of 287), and the
    solution is nearly unique (interior point and simplex then differ in 4 nodes by up to
    2.4 mm, against 97 nodes by up to 83 mm after stage 1). Exports are byte-identical for one
    installation (HiGHS is deterministic); another scipy version may move a few nodes.
    Values are then rounded to whole µm and certified as rounded.

    Points in (or next to) a jump cell are left out; nodes whose cells all err less than
    _ACTIVE_SHARE·tolerance when sampled keep their sampled value (a smaller LP; the
    certificate is measured on every point either way). If the fit does not beat the samples'
    own bound, the samples are returned with it. ``stage1_cache`` (a dict owned by the caller)
    keeps stage 1's solution per (r, z, sub), so a grid fitted again with ``unique`` does not
    solve stage 1 twice."""
    from scipy.sparse import csr_matrix, hstack, identity, vstack

    rs, zs = _sub_grid(r, z, sub)
    exact = schedule.evaluate(rs, zs).d3
    between = bound / sub**2
    declared = schedule.value_range()
    value_range = declared if declared is not None else (
        float(exact.min()) - between, float(exact.max()) + between)
    a = _interpolation_matrix(r, z, rs, zs)
    x0 = sampled.ravel().astype(float)
    keep = ~in_jump_cell(ScheduleTables(r, z, sampled, sampled, sampled, bound, 0.0, 0.0,
                                        jump_cells), rs, zs)
    err0 = np.where(keep, np.abs(a @ x0 - exact), 0.0)
    plain = MinimaxFit(sampled.copy(), min(bound, float(err0.max()) + between), value_range)
    active = np.zeros(x0.size, dtype=bool)
    active[np.unique(a[err0 > _ACTIVE_SHARE * tolerance].indices)] = True
    if not active.any():
        return plain
    rows = keep & (np.asarray((a[:, active] != 0).sum(axis=1)).ravel() > 0)
    a_act = a[rows][:, active]
    target = exact[rows] - a[rows][:, ~active] @ x0[~active]
    m, n = a_act.shape
    box = np.column_stack([x0[active] - bound, x0[active] + bound])
    one = csr_matrix(np.ones((m, 1)))
    key = (r, z, sub)
    stage1 = None if stage1_cache is None else stage1_cache.get(key)
    if stage1 is None:
        stage1 = _solve(np.append(np.zeros(n), 1.0),
                        vstack([hstack([a_act, -one]), hstack([-a_act, -one])]).tocsr(),
                        np.concatenate([target, -target]), np.vstack([box, [0.0, np.inf]]))
        if stage1_cache is not None:
            stage1_cache[key] = stage1
    x_act = stage1[:n]
    if unique:
        t_max = stage1[-1] * (1.0 + 1e-6) + 1e-9
        eye, zeros = identity(n, format="csr"), csr_matrix((m, n))
        weights = 1.0 + 0.5 * np.modf(np.arange(n) * 0.6180339887498949)[0]
        stage2 = _solve(np.concatenate([np.zeros(n), weights]),
                        vstack([hstack([a_act, zeros]), hstack([-a_act, zeros]),
                                hstack([eye, -eye]), hstack([-eye, -eye])]).tocsr(),
                        np.concatenate([target + t_max, t_max - target, x0[active],
                                        -x0[active]]),
                        np.vstack([box, np.column_stack([np.zeros(n), np.full(n, np.inf)])]))
        x_act = stage2[:n]
    x = x0.copy()
    x[active] = np.round(x_act, _NODE_DECIMALS)
    err = np.where(keep, np.abs(a @ x - exact), 0.0)
    certified = float(err.max()) + between
    if certified >= plain.bound:
        return plain
    return MinimaxFit(x.reshape(sampled.shape), certified, value_range)


def tabulate(schedule: Schedule, r: Axis, z: Axis, node_values: str = "sampled",
             tolerance: float = 0.005, check_samples: int = 301,
             unique: bool = True, stage1_cache: Stage1Cache | None = None
             ) -> ScheduleTables:
    """The three tables on (r, z): d3 sampled or minimax-fitted (``unique``: with the second,
    tie-breaking LP stage of :func:`minimax_d3`), gradients sampled; their error bound and the
    achieved errors on a dense off-node check (outside cells where the schedule itself
    jumps)."""
    if node_values not in NODE_VALUE_METHODS:
        raise ExportError(f"unknown node values {node_values!r}; use one of "
                          f"{', '.join(NODE_VALUE_METHODS)}")
    rr, zz = np.meshgrid(r.values, z.values, indexing="ij")
    v = schedule.evaluate(rr, zz)
    curv = curvature(schedule, (r.start, r.stop), (z.start, z.stop))
    bound = a_priori_bound(curv, r.step, z.step)
    jumps = find_jump_cells(schedule, r, z)
    d3, certified = v.d3, None
    d3_range = (float(np.min(v.d3)), float(np.max(v.d3)))  # bilinear stays inside: no clip
    if node_values == "minimax":
        sub = sub_samples_for(bound, tolerance, r.count * z.count)
        fit = minimax_d3(schedule, r, z, v.d3, bound, jumps, sub, tolerance, unique,
                         stage1_cache)
        d3, certified, d3_range = fit.values, fit.bound, fit.value_range
    rc = np.linspace(r.start, r.stop, check_samples) + 0.37 * r.step / check_samples
    zc = np.linspace(z.start, z.stop, check_samples) + 0.41 * z.step / check_samples
    rc, zc = np.clip(rc, r.start, r.stop), np.clip(zc, z.start, z.stop)
    rcc, zcc = np.meshgrid(rc, zc, indexing="ij")
    exact = schedule.evaluate(rcc, zcc)
    tables = ScheduleTables(r, z, d3, v.d3_dr, v.d3_dz, bound, 0.0, 0.0, jumps,
                            node_values, d3_range, certified)
    t_d3, f, g, _ = bilinear_lookup(tables, rcc, zcc, dtype=np.float64)
    smooth = ~in_jump_cell(tables, rcc, zcc)
    err = float(np.max(np.abs(t_d3 - exact.d3)[smooth]))
    gerr = float(max(np.max(np.abs(f - exact.d3_dr)[smooth]),
                     np.max(np.abs(g - exact.d3_dz)[smooth])))
    return dataclasses.replace(tables, achieved_error_m=err, achieved_gradient_error=gerr)


def design_tables(schedule: Schedule, r_range: tuple[float, float],
                  z_range: tuple[float, float], tolerance: float, max_bytes: int,
                  storage: str = "float32", node_values: str = "minimax",
                  pow2: bool = False) -> ScheduleTables:
    """The smallest tables (three, one grid) whose d3 error bound meets ``tolerance`` [m]
    within ``max_bytes``; if none does, the most accurate ones that fit.

    ``sampled``: the grid follows from the a-priori bound directly. ``minimax``: candidates
    are predicted from the a-priori bound scaled by a certified/a-priori ratio (first a typical
    one, then the one measured on the previous candidate); each is fitted and certified, and the
    best is kept (at most _MAX_TRIES LPs, so not always the smallest possible grid; after
    misses, the grid whose a-priori bound meets the tolerance, which minimax values can only
    improve). The search solves stage 1 only; the chosen grid is solved again with the
    tie-breaking stage 2."""
    curv = curvature(schedule, r_range, z_range)
    max_cells = max(16, max_bytes // (3 * ENTRY_BYTES[storage]))
    if node_values == "sampled":
        r, z, _ = choose_grid(curv, r_range, z_range, tolerance, max_cells, pow2=pow2)
        return tabulate(schedule, r, z, "sampled", tolerance)
    ratio, best, tried = _FIRST_RATIO, None, set()
    stage1: Stage1Cache = {}
    for _ in range(_MAX_TRIES):
        r, z, _ = choose_grid(curv, r_range, z_range, tolerance, max_cells, ratio, pow2)
        if (r.count, z.count) in tried:
            break
        tried.add((r.count, z.count))
        tables = tabulate(schedule, r, z, "minimax", tolerance, unique=False,
                          stage1_cache=stage1)
        if best is None or _better(tables, best, tolerance):
            best = tables
        if tables.a_priori_bound_m <= 0.0:
            break
        measured = tables.error_bound_m / tables.a_priori_bound_m
        if tables.error_bound_m <= tolerance:
            # met: one more try only if the measured ratio promises a clearly smaller grid
            smaller_r, smaller_z, _ = choose_grid(curv, r_range, z_range, tolerance,
                                                  max_cells, measured, pow2)
            if smaller_r.count * smaller_z.count > _WORTH_SHRINKING * tables.cells:
                break
            ratio = measured
        else:
            ratio = measured * _GROW
    assert best is not None  # the first try always tabulates
    if best.error_bound_m > tolerance:  # after misses: the grid that sampled nodes meet
        r, z, meets = choose_grid(curv, r_range, z_range, tolerance, max_cells, 1.0, pow2)
        if meets and (r.count, z.count) not in tried:
            tables = tabulate(schedule, r, z, "minimax", tolerance, unique=False,
                              stage1_cache=stage1)
            if _better(tables, best, tolerance):
                best = tables
    # the chosen grid once more with the tie-breaking stage, so the bytes are reproducible
    return tabulate(schedule, best.r, best.z, "minimax", tolerance, unique=True,
                    stage1_cache=stage1)


def _better(a: ScheduleTables, b: ScheduleTables, tolerance: float) -> bool:
    """Meeting the tolerance first, then fewer nodes; failing both, the smaller bound."""
    a_ok, b_ok = a.error_bound_m <= tolerance, b.error_bound_m <= tolerance
    if a_ok != b_ok:
        return a_ok
    if a_ok:
        return (a.cells, a.error_bound_m) < (b.cells, b.error_bound_m)
    return (a.error_bound_m, a.cells) < (b.error_bound_m, b.cells)
