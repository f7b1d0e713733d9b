"""Results as the JSON that pipelines read, as CSV time series and as text tables: simulation
(``simulate``) and strategy comparison (``compare``)."""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from boomtool.core.compare import CycleComparison
from boomtool.core.simulate import FLAG_COLUMNS, SERIES_COLUMNS, CycleResult, SimResult
from boomtool.core.spec import JOINT_NAMES


def _num(value: float, digits: int = 6) -> float:
    return round(float(value), digits)


def sim_to_json(result: SimResult) -> dict:
    """The documented ``boomtool simulate --json`` shape, nothing more."""
    return {
        "boom": result.boom,
        "mode": result.mode,
        "cycles": [
            {
                "name": cycle.name,
                "segments": [
                    {
                        "from": [_num(seg.start[0]), _num(seg.start[1])],
                        "to": [_num(seg.end[0]), _num(seg.end[1])],
                        "time_s": _num(seg.time_s),
                        "ideal_time_s": _num(seg.ideal_time_s),
                        "saturated": seg.saturated,
                        "saturated_s": {j: _num(seg.saturated_s[j]) for j in JOINT_NAMES},
                        "pump_limited_s": _num(seg.pump_limited_s),
                        "min_scale": _num(seg.min_scale),
                        "max_path_error_m": _num(seg.max_path_error_m, 9),
                        "overshoot_m": _num(seg.overshoot_m, 9),
                        "max_accel": {j: _num(seg.max_accel.get(j, 0.0)) for j in JOINT_NAMES},
                        "max_jerk": {j: _num(seg.max_jerk.get(j, 0.0), 3) for j in JOINT_NAMES},
                        "accel_limited_s": _num(seg.accel_limited_s),
                        "deviated_s": _num(seg.deviated_s),
                    }
                    for seg in cycle.segments
                ],
            }
            for cycle in result.cycles
        ],
    }


def fit_to_json(boom: str, method: str, result) -> dict:
    """The documented ``boomtool fit --json`` shape, from a :class:`boomtool.core.fit.FitResult`."""
    from boomtool.adapters.io.mapping import schedule_to_mapping

    stats = result.capacity_ratio
    return {"boom": boom, "method": method,
            "capacity_ratio": {"mean": round(stats.mean, 6), "p5": round(stats.p5, 6),
                               "min": round(stats.min, 6)},
            "max_gradient": round(result.max_gradient, 6),
            "schedule": schedule_to_mapping(result.spec.schedule)}


def series_to_csv(result: SimResult) -> str:
    """All cycles' time series in one CSV, with a ``cycle`` column first."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(("cycle", *SERIES_COLUMNS))
    for cycle in result.cycles:
        for row in cycle.series:
            cells = [cycle.name]
            for name, value in zip(SERIES_COLUMNS, row, strict=True):
                if name in FLAG_COLUMNS:
                    cells.append(str(int(value)))
                else:
                    cells.append(f"{value:.9g}")
            writer.writerow(cells)
    return out.getvalue()


def _nearest_limit(seg) -> str:
    """The joint that came closest to a position limit, in display units."""
    joint = min(seg.limit_margin, key=seg.limit_margin.__getitem__)
    margin = seg.limit_margin[joint]
    if joint == "extension":
        return f"{joint} {margin:.3f} m"
    return f"{joint} {math.degrees(margin):.1f} deg"


def format_cycle_table(cycle: CycleResult) -> str:
    """A fixed-width table of one cycle's segments."""
    lines = [f"cycle {cycle.name} at {cycle.speed:g} m/s",
             f"  {'segment':<28} {'time s':>8} {'ideal s':>8} {'slower':>7} {'min scale':>9} "
             f"{'path err mm':>11} {'d3 err m':>8} {'nearest limit':>16}  saturated (s)"]
    for seg in cycle.segments:
        name = (f"({seg.start[0]:.2f}, {seg.start[1]:.2f})->"
                f"({seg.end[0]:.2f}, {seg.end[1]:.2f})")
        slower = 100.0 * (seg.time_s / seg.ideal_time_s - 1.0)
        parts = [f"{j} {seg.saturated_s[j]:.2f}" for j in seg.saturated]
        if seg.pump_limited_s > 0.030:
            parts.append(f"pump {seg.pump_limited_s:.2f}")
        if seg.accel_limited_s > 0.030:
            parts.append(f"accel {seg.accel_limited_s:.2f}")
        if seg.deviated_s > 0.0:
            parts.append(f"off-line {seg.deviated_s:.3f}")
        sat = ", ".join(parts) or "-"
        lines.append(f"  {name:<28} {seg.time_s:8.3f} {seg.ideal_time_s:8.3f} {slower:+6.1f}% "
                     f"{seg.min_scale:9.3f} {seg.max_path_error_m * 1e3:11.3f} "
                     f"{seg.max_schedule_error_m:8.3f} {_nearest_limit(seg):>16}  {sat}")
    total_ideal = sum(s.ideal_time_s for s in cycle.segments)
    lines.append(f"  {'total':<28} {cycle.time_s:8.3f} {total_ideal:8.3f}")
    return "\n".join(lines)


def comparison_to_json(boom: str, cycles: list[CycleComparison]) -> dict:
    """The documented ``boomtool compare --json`` shape."""
    def num(v: float) -> float | None:
        return None if not np.isfinite(v) else round(float(v), 6)

    return {"boom": boom, "cycles": [
        {"name": c.name, "bound_s": num(c.bound_s), "strategies": [
            {"name": s.name, "time_s": num(s.time_s), "ratio_to_bound": num(s.ratio_to_bound),
             "min_capacity_ratio": num(s.min_capacity_ratio),
             "ratio_to_accel_reference": num(s.ratio_to_accel_reference)} for s in c.strategies],
         "accel_reference_s": num(c.accel_reference_s)}
        for c in cycles]}


def format_comparison(c: CycleComparison) -> str:
    lines = [f"cycle {c.name}: ideal {c.ideal_s:.3f} s, schedule-free bound {c.bound_s:.3f} s"
             + (f", with capacity >= {c.floor:.0%}: {c.floor_bound_s:.3f} s"
                if np.isfinite(c.floor_bound_s) else "")
             + (f"; reference with acceleration limits (d3 on its schedule, at rest at the "
                f"waypoints; not a bound) {c.accel_reference_s:.3f} s"
                if np.isfinite(c.accel_reference_s) else ""),
             f"  {'strategy':<18} {'time s':>8} {'/ bound':>8} {'min capacity':>12} "
             f"{'travel deg (boom+jib)':>21} {'d3 travel m':>11}"]
    for s in c.strategies:
        if s.failed:
            lines.append(f"  {s.name:<18} failed: {s.failed}")
            continue
        rev = np.degrees(s.travel["boom"] + s.travel["jib"])
        cap = f"{s.min_capacity_ratio:12.3f}" if np.isfinite(s.min_capacity_ratio) else (
            f"{'-':>12}")
        accel = (f" {s.ratio_to_accel_reference:7.3f} x accel reference"
                 if np.isfinite(s.ratio_to_accel_reference) else "")
        lines.append(f"  {s.name:<18} {s.time_s:8.3f} {s.ratio_to_bound:8.3f} {cap} "
                     f"{rev:21.1f} {s.travel['extension']:11.3f}{accel}")
    return "\n".join(lines)
