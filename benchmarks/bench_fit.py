"""Capacity map and circle fit speed, against a per-point Python loop in the same run.

Run: python benchmarks/bench_fit.py [--generations] [--quick]

--generations: per bundled boom with lift data, the circle fit (at the check's map grid and the
cycles' design speed) stopping once converged (fit.DE_TOLERANCE) against the full 80
generations (tol 1e-7, never met), in the same run: CPU seconds, generations, and the mean
capacity ratio each finds (issue 29: the same optimum for less CPU).
Targets (issue 4): the capacity map on a 200×200 (r, z) grid × 41 d3 values ≤ 2 s; the whole
circle fit ≤ 10 s. The per-point loop (inverse kinematics and capacity for one configuration at a
time, plain Python over numpy scalars) runs on a random sample of the map's points, and its full
time is extrapolated from the sample: running it over all 1.64 million points would take minutes.
--quick (CI, benchmarks/_quick.py): a 40 x 40 x 9 map, 200 sampled points, one run each; with
--generations, the paper boom and the truck loader on a 40 x 40 map.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)
import numpy as np

from boomtool.adapters.io.loader import load_spec
from boomtool.core.fit import capacity_map, fit_circles
from boomtool.core.kinematics import inverse_planar
from boomtool.core.lift import capacity
from boomtool.core.spec import BoomSpec, LiftSpec

SPEC = Path(__file__).resolve().parent.parent / "booms" / "paper-forwarder.yaml"
T = TypeVar("T")


def best_of(fn: Callable[[], T], repeat: int = 3) -> tuple[float, T]:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def per_point(spec: BoomSpec, lift: LiftSpec, r: float, z: float, d3: float) -> float:
    """The capacity at one configuration (r, z, d3: numpy scalars, the map's axes' values)."""
    sol = inverse_planar(spec.geometry, r, z, d3, spec.joints["boom"], spec.joints["jib"])
    if not bool(sol.valid):
        return math.nan
    # the angles: 0-d arrays, as capacity takes them
    return float(capacity(spec.geometry, lift, sol.theta_boom, sol.theta_jib,
                          np.asarray(d3)).payload)


def generations(quick: bool = False) -> None:
    from scipy import optimize

    import boomtool.core.fit as fit
    from boomtool.core.cycles import standard_cycles
    from boomtool.core.gates import MAP_GRID, MAP_ND3
    from boomtool.core.schedule import CircleZonesSchedule

    real = optimize.differential_evolution
    used: list[int] = []

    def counted(*args, **kwargs):
        result = real(*args, **kwargs)
        used.append(result.nit)
        return result

    optimize.differential_evolution = counted
    saved = []
    early_tolerance = fit.DE_TOLERANCE
    paths = sorted((SPEC.parent).glob("*.yaml"))
    grid = 40 if quick else MAP_GRID
    for path in _quick.booms(paths) if quick else paths:
        spec = load_spec(path)
        if spec.lift is None:
            continue
        cmap = fit.capacity_map(spec, grid, grid, MAP_ND3)
        speed = max(c.speed for c in standard_cycles(spec))
        row = []
        for tol in (early_tolerance, 1e-7):
            fit.DE_TOLERANCE = tol
            t0 = time.process_time()
            schedule = fit.fit_circles(spec, cmap, speed)
            cpu = time.process_time() - t0
            ratio = float(np.nanmean(fit.RatioEvaluator(cmap).of_schedule(
                CircleZonesSchedule(schedule))))
            row.append((cpu, used[-1], ratio))
        fit.DE_TOLERANCE = early_tolerance
        (c_early, g_early, r_early), (c_full, _, r_full) = row
        saved.append(c_full / c_early)
        print(f"{spec.name:<24} converged: {c_early:5.2f} s CPU, {g_early:2d} generations, "
              f"mean ratio {r_early:.6f} | 80 generations: {c_full:5.2f} s, {r_full:.6f} | "
              f"{c_full / c_early:.1f}x less CPU, ratio {r_early - r_full:+.1e}")
    print(f"CPU saved: {min(saved):.1f}x .. {max(saved):.1f}x")


def main() -> None:
    import sys

    quick = _quick.take_flag(sys.argv)
    if "--generations" in sys.argv[1:]:
        generations(quick)
        return
    spec = load_spec(SPEC)
    assert spec.lift is not None  # (the paper boom has lift data)
    lift = spec.lift
    (n_rz, n_d3), sample, repeat = ((40, 9), 200, 1) if quick else ((200, 41), 2000, 3)
    t_map, cmap = best_of(lambda: capacity_map(spec, n_rz, n_rz, n_d3), repeat)
    n_points = cmap.capacity.size
    rng = np.random.default_rng(0)
    ir = rng.integers(0, n_rz, sample)
    iz = rng.integers(0, n_rz, sample)
    idd = rng.integers(0, n_d3, sample)
    t0 = time.perf_counter()
    loop_values = [per_point(spec, lift, cmap.r_axis[a], cmap.z_axis[b], cmap.d3_values[c])
                   for a, b, c in zip(ir, iz, idd, strict=True)]
    t_loop = (time.perf_counter() - t0) / sample * n_points
    same = np.allclose(np.array(loop_values), cmap.capacity[ir, iz, idd], equal_nan=True)
    print(f"capacity map {n_rz} x {n_rz} x {n_d3} on {spec.name} ({n_points} configurations)")
    print(f"  vectorised        {t_map:7.3f} s  (target <= 2 s)")
    print(f"  per-point loop    {t_loop:7.1f} s  extrapolated from {sample} points "
          f"({t_loop / t_map:.0f} x slower); same values: {same}")
    t_fit, schedule = best_of(lambda: fit_circles(spec, cmap), repeat=1)
    print(f"circle fit on the {n_rz} x {n_rz} map: {t_fit:.2f} s (target <= 10 s)")
    print(f"  total map + fit: {t_map + t_fit:.2f} s")
    print(f"  schedule: z_c {schedule.z_c} m, upper centre {schedule.upper.r_centre} m "
          f"rho {schedule.upper.rho_min}-{schedule.upper.rho_max} m, lower centre "
          f"{schedule.lower.r_centre} m")


if __name__ == "__main__":
    main()
