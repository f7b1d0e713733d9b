"""Capacity map over the workspace, the capacity-optimal extension d3*(r, z), and schedule fits.

The map evaluates the static payload capacity (:mod:`boomtool.core.lift`) on a regular (r, z) grid
for a set of extension values. Where the optimum is flat (capacity within ``flat_tolerance`` of the
best) any of those extensions is admissible; the map then picks the admissible d3 closest to a
smoothed field of the raw optimum, the smoother choice the paper argues for.

Fits (both maximise the capacity ratio = capacity with the schedule / optimal capacity, averaged
over the reachable cells that can hold any payload):

- ``circles``: the paper's two-circle zones, parameters (z_c, C, w, ρ_min upper, ρ_min lower,
  d3 inside, d3 outside), with C the band's start on z = z_c and w its width, by
  ``scipy.optimize.differential_evolution`` (seeded: deterministic) on a subsampled grid, then
  Nelder-Mead on the full grid. A design tip speed V bounds the schedule's steepest slope,
  3|Δd3|/(2w), by v_ext/V (v_ext the slower extension speed), i.e. w ≥ 1.5 |Δd3| V / v_ext.
- ``table``: d3* resampled onto a regular grid: unreachable cells filled from the nearest
  reachable one, Gaussian-smoothed, then projected onto gradient-limited (Lipschitz) fields.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from boomtool.core.cycles import standard_cycles
from boomtool.core.kinematics import inverse_planar, workspace_envelope
from boomtool.core.lift import capacity
from boomtool.core.schedule import CircleZonesSchedule, Schedule, make_schedule
from boomtool.core.spec import BoomSpec, CircleSchedule, CircleZone, TableSchedule

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class CapacityMap:
    """Capacity over a grid. Axes [m]: r_axis (nr,), z_axis (nz,), d3_values (nd,).
    capacity (nr, nz, nd) [kg], NaN where (r, z) is out of reach with that d3.
    optimal_capacity (nr, nz) [kg], NaN where unreachable; optimal_d3 (nr, nz) [m], the chosen
    admissible extension; admissible_lo / admissible_hi (nr, nz) [m], the range of extensions
    within the flat tolerance; limiting (nr, nz), index into lift.LIFT_JOINTS (−1 unreachable)."""

    r_axis: np.ndarray
    z_axis: np.ndarray
    d3_values: np.ndarray
    capacity: np.ndarray
    optimal_capacity: np.ndarray
    optimal_d3: np.ndarray
    admissible_lo: np.ndarray
    admissible_hi: np.ndarray
    limiting: np.ndarray
    flat_tolerance: float

    @property
    def scored(self) -> np.ndarray:
        """Cells that count in capacity ratios: reachable and able to hold a payload."""
        scored: np.ndarray = np.isfinite(self.optimal_capacity) & (self.optimal_capacity > 0)
        return scored


def map_grid(spec: BoomSpec, nr: int, nz: int) -> tuple[np.ndarray, np.ndarray]:
    """A regular grid covering the workspace envelope (r ≥ 0) [m]."""
    env = workspace_envelope(spec.geometry, spec.joints)
    return (np.linspace(max(env.r_min, 0.0), env.r_max, nr),
            np.linspace(env.z_min, env.z_max, nz))


def capacity_map(spec: BoomSpec, nr: int = 200, nz: int = 200, nd3: int = 41,
                 flat_tolerance: float = 0.01, progress: Progress | None = None,
                 axes: tuple[np.ndarray, np.ndarray] | None = None) -> CapacityMap:
    """Capacity for every grid cell and extension value (vectorised per extension value)."""
    if spec.lift is None:
        raise ValueError("capacity_map needs a spec with lift data")
    r_axis, z_axis = axes if axes is not None else map_grid(spec, nr, nz)
    ext = spec.joints["extension"]
    d3_values = np.linspace(ext.lower, ext.upper, nd3)
    rr, zz = np.meshgrid(r_axis, z_axis, indexing="ij")
    cap = np.full((*rr.shape, nd3), np.nan)
    limiting_all = np.full((*rr.shape, nd3), -1, dtype=int)
    for k, d3 in enumerate(d3_values):
        sol = inverse_planar(spec.geometry, rr, zz, d3, spec.joints["boom"], spec.joints["jib"])
        ok = sol.valid
        c = capacity(spec.geometry, spec.lift, sol.theta_boom[ok], sol.theta_jib[ok], d3)
        cap[ok, k] = c.payload
        limiting_all[ok, k] = c.limiting
        if progress is not None:
            progress(k + 1, nd3)
    return optimum_from_capacity(r_axis, z_axis, d3_values, cap, flat_tolerance, limiting_all)


def optimum_from_capacity(r_axis: np.ndarray, z_axis: np.ndarray, d3_values: np.ndarray,
                          cap: np.ndarray, flat_tolerance: float,
                          limiting_all: np.ndarray | None = None) -> CapacityMap:
    """The optimum of a capacity array (nr, nz, nd) with the smooth choice in flat regions."""
    reachable = np.any(np.isfinite(cap), axis=-1)
    filled = np.where(np.isfinite(cap), cap, -np.inf)
    best = np.max(filled, axis=-1)
    best_capacity = np.where(reachable, best, np.nan)
    admissible = filled >= (best * (1.0 - flat_tolerance))[..., None]
    admissible &= np.isfinite(cap)
    d3_grid = np.broadcast_to(d3_values, cap.shape)
    lo = np.where(reachable, np.min(np.where(admissible, d3_grid, np.inf), axis=-1), np.nan)
    hi = np.where(reachable, np.max(np.where(admissible, d3_grid, -np.inf), axis=-1), np.nan)
    raw = np.where(reachable, d3_values[np.argmax(filled, axis=-1)], np.nan)
    smooth = _smooth_nan(raw, sigma=2.0)
    chosen = np.where(reachable, np.clip(smooth, lo, hi), np.nan)
    # snap to the nearest admissible sample (the admissible set need not be an interval)
    dist = np.where(admissible, np.abs(d3_grid - chosen[..., None]), np.inf)
    pick = np.argmin(dist, axis=-1)
    chosen = np.where(reachable, d3_values[pick], np.nan)
    if limiting_all is None:
        limiting = np.where(reachable, 0, -1)
    else:
        limiting = np.where(reachable,
                            np.take_along_axis(limiting_all, pick[..., None], axis=-1)[..., 0], -1)
    return CapacityMap(np.asarray(r_axis), np.asarray(z_axis), np.asarray(d3_values), cap,
                       best_capacity, chosen, lo, hi, limiting, flat_tolerance)


def _smooth_nan(values: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian smoothing that ignores NaN cells (normalised convolution)."""
    from scipy import ndimage  # imported where used: benchmarks/bench_cli_start.py

    mask = np.isfinite(values)
    num = ndimage.gaussian_filter(np.where(mask, values, 0.0), sigma, mode="nearest")
    den = ndimage.gaussian_filter(mask.astype(float), sigma, mode="nearest")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 1e-12, num / den, np.nan)


# ------------------------------------------------------------------ evaluating a schedule

def forced_capacity(cmap: CapacityMap) -> np.ndarray:
    """Capacity (nr, nz, nd) with each unreachable extension replaced by the nearest reachable
    one of its cell: a tip held at (r, z) forces d3 into the reachable set, whatever the
    schedule asks, so that is the capacity the boom then has. NaN only for unreachable cells."""
    cap = cmap.capacity
    valid = np.isfinite(cap)
    idx = np.arange(cap.shape[-1])
    big = cap.shape[-1] * 4
    # nearest valid index along d3: forward and backward fill of indices
    fwd = np.where(valid, idx, -big)
    fwd = np.maximum.accumulate(fwd, axis=-1)
    bwd = np.where(valid, idx, 2 * big)
    bwd = np.flip(np.minimum.accumulate(np.flip(bwd, axis=-1), axis=-1), axis=-1)
    use_fwd = (idx - fwd) <= (bwd - idx)
    nearest = np.clip(np.where(use_fwd, fwd, bwd), 0, cap.shape[-1] - 1)
    return np.take_along_axis(cap, nearest, axis=-1)


class RatioEvaluator:
    """Fast capacity ratio of a candidate d3 field over the scored cells, interpolating the map
    along d3 (with :func:`forced_capacity` where the candidate cannot reach the cell)."""

    def __init__(self, cmap: CapacityMap, stride: int = 1):
        sel = np.zeros_like(cmap.scored)
        sel[::stride, ::stride] = True
        cells = cmap.scored & sel
        rr, zz = np.meshgrid(cmap.r_axis, cmap.z_axis, indexing="ij")
        self.r = rr[cells]
        self.z = zz[cells]
        self.cap = forced_capacity(cmap)[cells]  # (ncell, nd)
        self.best = cmap.optimal_capacity[cells]
        self.d3_values = cmap.d3_values
        self._step = cmap.d3_values[1] - cmap.d3_values[0]
        self._rows = np.arange(self.r.size)

    def ratios(self, d3: np.ndarray) -> np.ndarray:
        x = np.clip((d3 - self.d3_values[0]) / self._step, 0.0, self.d3_values.size - 1.0)
        i0 = np.minimum(np.floor(x).astype(int), self.d3_values.size - 2)
        w = x - i0
        cap = (1.0 - w) * self.cap[self._rows, i0] + w * self.cap[self._rows, i0 + 1]
        ratios: np.ndarray = np.minimum(cap / self.best, 1.0)
        return ratios

    def of_schedule(self, schedule: Schedule) -> np.ndarray:
        if isinstance(schedule, CircleZonesSchedule):  # the fit's objective: d3 only, fast
            return self.ratios(circle_d3(schedule.spec, self.r, self.z))
        return self.ratios(schedule.evaluate(self.r, self.z).d3)


def circle_d3(spec: CircleSchedule, r: np.ndarray, z: np.ndarray) -> np.ndarray:
    """d3 [m] of two-circle zones at (r, z) (arrays of one shape): the value of
    :meth:`CircleZonesSchedule.evaluate` without its gradient (to rounding), for the fit's
    inner loop."""
    upper = z >= spec.z_c
    u, lo = spec.upper, spec.lower
    rho = np.hypot(r - np.where(upper, u.r_centre, lo.r_centre), z - spec.z_c)
    p = np.where(upper, 0.5 * (u.rho_max + u.rho_min), 0.5 * (lo.rho_max + lo.rho_min))
    q = np.where(upper, 0.5 * (u.rho_max - u.rho_min), 0.5 * (lo.rho_max - lo.rho_min))
    t = np.clip((rho - p) / q, -1.0, 1.0)
    d3: np.ndarray = (spec.d3_low
                      + (spec.d3_high - spec.d3_low) * 0.5 * (1.0 + t * (1.5 - 0.5 * t * t)))
    return d3


@dataclass(frozen=True)
class RatioStats:
    mean: float
    p5: float
    min: float


def ratio_stats(ratios: np.ndarray) -> RatioStats:
    return RatioStats(float(np.mean(ratios)), float(np.percentile(ratios, 5)),
                      float(np.min(ratios)))


def schedule_capacity_ratio(spec: BoomSpec, cmap: CapacityMap, schedule: Schedule) -> np.ndarray:
    """Capacity ratio of ``schedule`` at every scored cell, shape (nr, nz), NaN unscored.

    Evaluated exactly at the schedule's d3 where that reaches the cell; elsewhere the boom is
    forced to the nearest reachable extension (:func:`forced_capacity`)."""
    rr, zz = np.meshgrid(cmap.r_axis, cmap.z_axis, indexing="ij")
    cells = cmap.scored
    ext = spec.joints["extension"]
    d3 = np.clip(schedule.evaluate(rr[cells], zz[cells]).d3, ext.lower, ext.upper)
    sol = inverse_planar(spec.geometry, rr[cells], zz[cells], d3, spec.joints["boom"],
                         spec.joints["jib"])
    ok = sol.valid
    cap = RatioEvaluator(cmap).ratios(d3) * cmap.optimal_capacity[cells]
    assert spec.lift is not None  # a capacity map needs lift data
    cap[ok] = capacity(spec.geometry, spec.lift, sol.theta_boom[ok], sol.theta_jib[ok],
                       d3[ok]).payload
    out = np.full(rr.shape, np.nan)
    out[cells] = np.minimum(cap / cmap.optimal_capacity[cells], 1.0)
    return out


def max_gradient(schedule: Schedule, cmap: CapacityMap) -> float:
    """Largest |∇d3| [m/m] of the schedule over the reachable cells."""
    rr, zz = np.meshgrid(cmap.r_axis, cmap.z_axis, indexing="ij")
    cells = np.isfinite(cmap.optimal_capacity)
    v = schedule.evaluate(rr[cells], zz[cells])
    return float(np.max(np.hypot(v.d3_dr, v.d3_dz)))


# ------------------------------------------------------------------ circle fit

def circles_from_params(x: np.ndarray) -> CircleSchedule:
    """(z_c, C, w, ρ_min upper, ρ_min lower, d3 inside, d3 outside) -> a CircleSchedule."""
    z_c, band_start, width, rho_u, rho_l, d3_in, d3_out = (float(v) for v in x)
    return CircleSchedule(
        z_c=z_c,
        upper=CircleZone(band_start - rho_u, rho_u, rho_u + width),
        lower=CircleZone(band_start - rho_l, rho_l, rho_l + width),
        d3_low=d3_in, d3_high=d3_out)


def circle_params(schedule: CircleSchedule) -> np.ndarray:
    u, lo = schedule.upper, schedule.lower
    return np.array([schedule.z_c, u.r_centre + u.rho_min, u.rho_max - u.rho_min, u.rho_min,
                     lo.rho_min, schedule.d3_low, schedule.d3_high])


def min_band_width(spec: BoomSpec, design_speed: float | None, d3_span: float) -> float:
    """Narrowest band whose steepest slope 3|Δd3|/(2w) keeps ḋ3 within the extension's slower
    speed at tip speed ``design_speed`` [m/s]; a small positive floor without one [m]."""
    if design_speed is None:
        return 0.05
    ext = spec.joints["extension"]
    return max(0.05, 1.5 * abs(d3_span) * design_speed / min(ext.speed_pos, ext.speed_neg))


#: The circle fit's global search stops once its population has gathered: the spread (standard
#: deviation) of its mean capacity ratios within this share of their mean (scipy's ``tol``),
#: or after DE_GENERATIONS; Nelder-Mead on the full grid then finishes. On every bundled boom
#: this gives the optimum of 80 full generations to 1e-5 of the mean ratio in 5-46 of them
#: (tests/test_lift_fit.py::test_the_circle_fit_stops_at_the_optimum_of_80_generations;
#: python benchmarks/bench_fit.py --generations).
DE_TOLERANCE = 3e-3
DE_GENERATIONS = 80


def fit_circles(spec: BoomSpec, cmap: CapacityMap, design_speed: float | None = None,
                seed: int = 0) -> CircleSchedule:
    """Two-circle zones maximising the mean capacity ratio (see the module doc)."""
    ext = spec.joints["extension"]
    span = ext.upper - ext.lower
    reach = float(cmap.r_axis[-1])
    z_lo, z_hi = float(cmap.z_axis[0]), float(cmap.z_axis[-1])
    w_min = min_band_width(spec, design_speed, span)
    # Variables (z_c, C, w, t_upper, t_lower, d3 inside, d3 outside) with ρ_min = C/2 + t,
    # t >= 0: each zone's inner circle then passes behind the slewing axis (r_i <= ρ_min,i), so
    # two zones with different centres never meet discontinuously at r >= 0 (they disagree on
    # z = z_c only left of their centres, between r_i − ρ_max,i and r_i − ρ_min,i).
    bounds = [(z_lo, z_hi), (0.0, reach), (w_min, max(w_min * 1.01, 2.0 * reach + w_min)),
              (0.0, 2.0 * reach), (0.0, 2.0 * reach), (ext.lower, ext.upper),
              (ext.lower, ext.upper)]
    # The slope bound holds for any (d3 inside, d3 outside) once w >= w_min, as |Δd3| <= span.

    def to_params(x: np.ndarray) -> np.ndarray:
        x = np.clip(x, [b[0] for b in bounds], [b[1] for b in bounds])
        return np.array([x[0], x[1], x[2], 0.5 * x[1] + x[3], 0.5 * x[1] + x[4], x[5], x[6]])

    def objective(evaluator: RatioEvaluator) -> Callable[[np.ndarray], float]:
        def f(x: np.ndarray) -> float:
            return -float(np.mean(evaluator.of_schedule(CircleZonesSchedule(
                circles_from_params(to_params(x))))))
        return f

    from scipy import optimize

    coarse = RatioEvaluator(cmap, stride=3)
    result = optimize.differential_evolution(objective(coarse), bounds, seed=seed, popsize=12,
                                             maxiter=DE_GENERATIONS, tol=DE_TOLERANCE,
                                             polish=False, init="sobol")
    fine = RatioEvaluator(cmap, stride=1)
    polished = optimize.minimize(objective(fine), result.x, method="Nelder-Mead",
                                 options={"xatol": 1e-5, "fatol": 1e-9, "maxiter": 4000})
    return _round_schedule(circles_from_params(to_params(polished.x)))


def _round_schedule(s: CircleSchedule) -> CircleSchedule:
    """Round to 0.1 mm so the tuned spec reads well and reloads exactly."""
    def r4(v: float) -> float:
        return round(v, 4)

    def zone(z: CircleZone) -> CircleZone:
        return CircleZone(r4(z.r_centre), r4(z.rho_min), r4(z.rho_max))
    upper, lower = zone(s.upper), zone(s.lower)
    # keep the shared band ends exact after rounding
    lower = CircleZone(lower.r_centre, r4(upper.r_centre + upper.rho_min - lower.r_centre),
                       r4(upper.r_centre + upper.rho_max - lower.r_centre))
    return CircleSchedule(r4(s.z_c), upper, lower, r4(s.d3_low), r4(s.d3_high))


# ------------------------------------------------------------------ table fit

def fit_table(spec: BoomSpec, cmap: CapacityMap, nr: int = 25, nz: int = 25,
              design_speed: float | None = None, sigma_m: float = 0.3) -> TableSchedule:
    """A regular-grid d3 table from the map's d3* (see the module doc)."""
    from scipy import ndimage
    from scipy.interpolate import RegularGridInterpolator

    ext = spec.joints["extension"]
    target = cmap.optimal_d3
    reach = np.isfinite(target)
    # fill unreachable cells from the nearest reachable one so interpolation stays sane
    _, (ii, jj) = ndimage.distance_transform_edt(~reach, return_indices=True)
    filled = target[ii, jj]
    h_map = min(np.diff(cmap.r_axis)[0], np.diff(cmap.z_axis)[0])
    smooth = ndimage.gaussian_filter(filled, sigma_m / h_map, mode="nearest")
    r_axis = np.linspace(cmap.r_axis[0], cmap.r_axis[-1], nr)
    z_axis = np.linspace(cmap.z_axis[0], cmap.z_axis[-1], nz)
    interp = RegularGridInterpolator((cmap.r_axis, cmap.z_axis), smooth)
    rr, zz = np.meshgrid(r_axis, z_axis, indexing="ij")
    values = interp(np.stack([rr, zz], axis=-1))
    if design_speed is not None:
        g_max = min(ext.speed_pos, ext.speed_neg) / design_speed
        # bicubic interpolation can overshoot node slopes a little: keep 20 % in hand
        values = lipschitz_limit(values, r_axis[1] - r_axis[0], z_axis[1] - z_axis[0],
                                 0.8 * g_max)
    values = np.clip(values, ext.lower, ext.upper)
    return TableSchedule(tuple(float(round(v, 6)) for v in r_axis),
                         tuple(float(round(v, 6)) for v in z_axis),
                         tuple(tuple(float(round(v, 5)) for v in row) for row in values))


def lipschitz_limit(values: np.ndarray, hr: float, hz: float, g_max: float,
                    iterations: int = 200) -> np.ndarray:
    """Project a grid onto |Δ| ≤ g_max·h between neighbours, symmetrically: alternately lower
    each node to its neighbours' upper envelope and raise it to their lower envelope."""
    v: np.ndarray = values.copy()
    for _ in range(iterations):
        before = v.copy()
        for axis, h in ((0, hr), (1, hz)):
            step = g_max * h
            for shift in (1, -1):
                nb = np.roll(v, shift, axis=axis)
                edge: list[slice | int] = [slice(None)] * v.ndim
                edge[axis] = 0 if shift == 1 else -1
                nb[tuple(edge)] = v[tuple(edge)]
                v = np.minimum(v, nb + step)
                v = np.maximum(v, np.minimum(nb - step, v))
        if np.max(np.abs(v - before)) < 1e-9:
            break
    return v


# ------------------------------------------------------------------ the fit command's result

@dataclass(frozen=True)
class TradeoffPoint:
    """Capacity of the best circle schedule designed for tip speed ``design_speed`` [m/s]."""

    design_speed: float
    capacity_ratio_mean: float
    max_gradient: float


@dataclass(frozen=True)
class FitResult:
    method: str
    spec: BoomSpec
    capacity_ratio: RatioStats
    max_gradient: float
    design_speed: float | None
    extension_speed_needed: float | None
    table_error_m: float | None
    map: CapacityMap
    tradeoff: tuple[TradeoffPoint, ...]
    paper_capacity_ratio: RatioStats | None = None


def fit(spec: BoomSpec, method: str = "circles", design_speed: float | None = None,
        grid: int = 200, nd3: int = 41, table_size: tuple[int, int] = (25, 25),
        tradeoff_speeds: tuple[float, ...] = (), progress: Progress | None = None) -> FitResult:
    """Fit a d3 schedule to the boom's capacity map; returns the spec with it and the figures."""
    cmap = capacity_map(spec, grid, grid, nd3, progress=progress)
    table_error = None
    schedule_spec: CircleSchedule | TableSchedule
    if method == "circles":
        schedule_spec = fit_circles(spec, cmap, design_speed)
    elif method == "table":
        schedule_spec = fit_table(spec, cmap, *table_size, design_speed=design_speed)
    else:
        raise ValueError(f"unknown fit method {method!r}; use circles or table")
    schedule = make_schedule(schedule_spec)
    ratios = schedule_capacity_ratio(spec, cmap, schedule)
    stats = ratio_stats(ratios[np.isfinite(ratios)])
    grad = max_gradient(schedule, cmap)
    if method == "table":
        table_error = table_error_bound(schedule, cmap)
    tradeoff = []
    for v in tradeoff_speeds:
        s = CircleZonesSchedule(fit_circles(spec, cmap, v))
        r = schedule_capacity_ratio(spec, cmap, s)
        tradeoff.append(TradeoffPoint(v, float(np.nanmean(r)), max_gradient(s, cmap)))
    paper_stats = None
    if isinstance(spec.schedule, CircleSchedule):
        r = schedule_capacity_ratio(spec, cmap, make_schedule(spec.schedule))
        paper_stats = ratio_stats(r[np.isfinite(r)])
    return FitResult(method=method, spec=replace(spec, schedule=schedule_spec),
                     capacity_ratio=stats, max_gradient=grad, design_speed=design_speed,
                     extension_speed_needed=grad * design_speed if design_speed else None,
                     table_error_m=table_error, map=cmap, tradeoff=tuple(tradeoff),
                     paper_capacity_ratio=paper_stats)


def default_design_speed(spec: BoomSpec) -> float:
    """The design tip speed [m/s] a fit uses by default: the fastest of the spec's standard
    cycles (its own, else the built-in ones), so the fitted schedule suits what it is run at."""
    return max(cycle.speed for cycle in standard_cycles(spec))


def table_error_bound(schedule: Schedule, cmap: CapacityMap) -> float:
    """Largest distance [m] from the schedule's d3 to the admissible range of the map, over the
    reachable cells: 0 means it is capacity-optimal within the flat tolerance everywhere."""
    rr, zz = np.meshgrid(cmap.r_axis, cmap.z_axis, indexing="ij")
    cells = np.isfinite(cmap.optimal_capacity)
    d3 = schedule.evaluate(rr[cells], zz[cells]).d3
    lo, hi = cmap.admissible_lo[cells], cmap.admissible_hi[cells]
    return float(np.max(np.maximum(lo - d3, 0.0) + np.maximum(d3 - hi, 0.0)))


def point_capacity_ratio(spec: BoomSpec, r: np.ndarray, z: np.ndarray, d3: np.ndarray,
                         nd3: int = 41) -> np.ndarray:
    """Capacity at (r, z) with extension d3 over the best over ``nd3`` extensions (and d3
    itself), arrays of one shape; NaN where (r, z, d3) is out of reach, 1 where no extension
    can hold a payload there. The best over the ``nd3`` extensions depends on the tip point
    only, so it is computed once per distinct (r, z) (a bound's lattice asks for thousands of
    d3 values at each point)."""
    r, z, d3 = np.broadcast_arrays(np.asarray(r, float), np.asarray(z, float),
                                   np.asarray(d3, float))
    ext = spec.joints["extension"]
    tips = np.stack([r.ravel(), z.ravel()], axis=-1)
    # distinct tip points by their bits (0.0 and -0.0 stay apart, as the kinematics may)
    _, first, where = np.unique(tips.view(np.int64), axis=0, return_index=True,
                                return_inverse=True)
    grid = np.linspace(ext.lower, ext.upper, nd3)
    cap = _payload(spec, tips[first, 0][:, None], tips[first, 1][:, None], grid[None, :])
    best = np.max(np.where(np.isfinite(cap), cap, -np.inf), axis=-1)[where.ravel()]
    own = _payload(spec, r.ravel(), z.ravel(), d3.ravel())
    best = np.maximum(best, np.where(np.isfinite(own), own, -np.inf))
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(best > 0, own / best, 1.0)
    return np.where(np.isfinite(own), np.minimum(ratio, 1.0), np.nan).reshape(r.shape)


def _payload(spec: BoomSpec, r: np.ndarray, z: np.ndarray, d3: np.ndarray) -> np.ndarray:
    """Static payload capacity [kg] at tip (r, z) [m] with extension d3 [m] (broadcast), NaN
    where out of reach."""
    r, z, d3 = np.broadcast_arrays(r, z, d3)
    sol = inverse_planar(spec.geometry, r, z, d3, spec.joints["boom"], spec.joints["jib"])
    cap = np.full(d3.shape, np.nan)
    ok = sol.valid
    assert spec.lift is not None  # a capacity map needs lift data
    cap[ok] = capacity(spec.geometry, spec.lift, sol.theta_boom[ok], sol.theta_jib[ok],
                       d3[ok]).payload
    return cap


def lifting_moment(spec: BoomSpec, cmap: CapacityMap) -> tuple[float, float, float, float]:
    """The largest gross lifting moment (payload and tool × reach) [t·m] over the map, with
    the payload [kg] and the tip position (r, z) [m] where it is reached."""
    assert spec.lift is not None
    cap = np.where(cmap.scored, cmap.optimal_capacity, np.nan)
    moment = (cap + spec.lift.tool_mass) * cmap.r_axis[:, None] / 1000.0
    if not np.any(np.isfinite(moment)):
        return np.nan, np.nan, np.nan, np.nan
    i, j = np.unravel_index(np.nanargmax(moment), moment.shape)
    return float(moment[i, j]), float(cap[i, j]), float(cmap.r_axis[i]), float(cmap.z_axis[j])
