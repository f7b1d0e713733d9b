"""The report's data-sheet section (issue 28): the spec's ``requirements`` judged, in kilograms,
bar and tonne-metres.

:func:`build_datasheet` makes the section's data (a pure function, as :mod:`.build`): the rated
load chart against what the crane lifts (:func:`boomtool.core.rating.check_chart` and
:func:`~boomtool.core.rating.chart_curve` per slew sector), the stability diagram (the support
polygon and the load's circle about the slew axis, coloured by the stability ratio), the
actuators' pressures along the report's simulated cycles carrying the payload the
pressure_margin gate uses, and the cylinders' strokes. The figures are drawn by
:mod:`.figures` (``draw_rated_chart``, ``draw_stability``, ``draw_pressures``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from boomtool.adapters.io.gate_text import gate_value_text
from boomtool.adapters.report import figures
from boomtool.adapters.report.model import (
    ActuatorScale,
    ChartCurve,
    CycleView,
    DataSheet,
    PressureTrace,
    ReportFigure,
    StabilityCurve,
    StabilityView,
    Table,
    sector_text,
)
from boomtool.adapters.report.style import FIGURE_WIDTH_IN
from boomtool.core import rating, stability, stroke
from boomtool.core.gate_result import GateResult
from boomtool.core.kinematics import world_xy
from boomtool.core.loads import utilisation_along
from boomtool.core.rating_gates import RATING_GATES, RATING_MEANING
from boomtool.core.spec import BoomSpec, ChartPoint, Cylinder, RequirementsSpec, StabilitySpec

#: The lifted curve's reaches besides the chart's own: a sixth of the report's map grid,
#: within these bounds (each reach is a whole chart point's check, ~0.05 s).
CURVE_REACHES_MIN, CURVE_REACHES_MAX = 12, 40


def curve_reach_count(grid: int) -> int:
    """How many reaches spread over the workspace the lifted curve has for a report of
    ``grid`` map cells per axis: grid / 6 within ``CURVE_REACHES_MIN .. CURVE_REACHES_MAX``
    (the default grid of 120 gives 20; the chart points' reaches are added)."""
    return max(CURVE_REACHES_MIN, min(CURVE_REACHES_MAX, grid // 6))


def _ratio_text(value: float | None) -> str:
    if value is None:
        return "—"
    return "no tipping" if math.isinf(value) else f"{value:.2f}"


# ------------------------------------------------------------------ the section

def not_judged_text(spec: BoomSpec) -> str:
    """The one sentence the section shows when nothing of the data sheet can be judged."""
    if spec.requirements is not None:
        return ("The spec has a requirements section but no lift data, so nothing of the data "
                "sheet could be judged.")
    if stroke.stroke_checks(spec):
        dead = RequirementsSpec().cylinders.dead_length
        return ("The spec has no requirements section, so nothing of its data sheet (rated "
                "loads, pressure margin, stability, structure) was judged; only the stroke "
                "gate ran, from the cylinders' pin positions with a single-stage cylinder's "
                f"default {dead * 1e3:.0f} mm dead length (the table below).")
    return "The spec has no requirements section, so nothing of the data sheet was judged."


def gates_text(spec: BoomSpec, gates: Sequence[GateResult]) -> str:
    """The paragraph on the five data-sheet gates (what each means, its result in the
    verdict) and the dynamic factor used."""
    assert spec.requirements is not None and spec.lift is not None
    by_gate = {g.gate: g for g in gates}
    parts = []
    for name in RATING_GATES:
        g = by_gate.get(name)
        result = ("not in the verdict" if g is None else
                  "not judged" if g.passed is None else
                  f"{'PASS' if g.passed else 'FAIL'}, {gate_value_text(name, g.value)}")
        parts.append(f"{name} ({result}): {RATING_MEANING[name]}")
    phi = spec.requirements.dynamic_factor
    return ("The data sheet is judged by five gates, which show in the verdict with their "
            "values and thresholds: " + "; ".join(parts) + ". Every figure of this section "
            f"carries the hoisted load, the payload and the {spec.lift.tool_mass:.0f} kg tool, "
            f"with the dynamic factor φ = {phi:g} on its weight (and, along the cycles, on its "
            "inertia); a gate whose data the spec lacks is not judged.")


def build_datasheet(spec: BoomSpec, views: Sequence[CycleView], gates: Sequence[GateResult],
                    grid: int) -> tuple[DataSheet, tuple[ReportFigure, ...]]:
    """The data-sheet section and its figures for ``spec`` (the report's, fitted if it was):
    ``views`` the report's cycles (their simulations give the pressures), ``gates`` the
    verdict's, ``grid`` the report's map grid (:func:`curve_reach_count`)."""
    strokes = stroke.stroke_checks(spec)
    if spec.requirements is None or spec.lift is None:
        table = stroke_table(strokes, {}) if strokes else None
        return DataSheet(False, not_judged_text(spec), stroke_table=table, strokes=strokes), ()
    checks = rating.check_chart(spec)
    forces = rating.pin_forces(spec, checks) if checks else {}
    figs = datasheet_figures(spec, checks, views, grid)
    text = gates_text(spec, gates)
    if not checks:
        text += (" The requirements hold no load chart, so nothing is drawn against one and "
                 "no pressure or stability is shown.")
    elif "datasheet-pressure" not in {f.key for f in figs}:
        text += (" No simulated cycle runs inside the chart's reach and height band, so no "
                 "pressures along the cycles are shown.")
    sheet = DataSheet(True, text, chart_table=chart_table(spec, checks) if checks else None,
                      stroke_table=stroke_table(strokes, forces) if strokes else None,
                      checks=checks, strokes=strokes)
    return sheet, figs


def datasheet_figures(spec: BoomSpec, checks: Sequence[rating.ChartCheck],
                      views: Sequence[CycleView], grid: int) -> tuple[ReportFigure, ...]:
    """The rated chart, the stability diagram and the pressures along the cycles (each where
    the spec has its data)."""
    req = spec.requirements
    assert req is not None and spec.lift is not None
    w = FIGURE_WIDTH_IN
    phi = req.dynamic_factor
    out = []
    if checks:
        curves = chart_curves(spec, checks, rating.default_reaches(spec, curve_reach_count(grid)))
        out.append(ReportFigure(
            "datasheet-chart", "Rated load chart against what the crane lifts",
            f"Left: the chart's rated payloads (markers) and what the crane lifts against "
            f"reach under every limit together (line, per slew sector), at the worst tip "
            f"height of the band and slew angle of the sector with the best extension, the "
            f"hoisted load ×{phi:g}; each dot is coloured by the limit that sets it (gaps: a "
            f"height of the band out of reach). Right: the same as gross lifting moment, "
            f"(payload + {spec.lift.tool_mass:.0f} kg tool) × reach, in t·m.", (w, 4.8),
            functools.partial(figures.draw_rated_chart, checks=checks, curves=curves,
                              tool_mass=spec.lift.tool_mass)))
    view = stability_view(spec, checks) if req.stability is not None and checks else None
    if view is not None:
        worst = view.curves[view.worst]
        out.append(ReportFigure(
            "datasheet-stability", "Stability with the rated load",
            f"Left: plan view in the vehicle's frame: the support polygon (the supports' convex "
            f"hull), the vehicle's centre of mass, the slew axis and, for the chart point with "
            f"the least stability ratio ({worst.point.reach:g} m, {worst.rated:.0f} kg), the "
            f"load's position at each slew angle of its sector, coloured by the stabilising / "
            f"tipping moment S/T there (worst tip height, best extension, ×{phi:g}); the edge it "
            f"tips about is red. Right: the least S/T against the slew angle for every chart "
            f"point, with the margin {view.margin:g} (the stability gate).", (w, 5.4),
            functools.partial(figures.draw_stability, view=view)))
    traces = pressure_traces(spec, views)
    if traces:
        out.append(ReportFigure(
            "datasheet-pressure", "Actuator pressures along the cycles with the rated load",
            "Each actuator along the report's cycles carrying the smallest rated payload over "
            "the reaches the cycle visits inside the chart's reach and height band (the load "
            f"pressure_margin judges), weight and inertia ×{phi:g}: a cylinder's pressure on "
            "its holding side against its relief, a torque curve's or the extension's share of "
            "its limit. Faint: outside the chart's band (not judged); the dot marks each "
            "cycle's peak inside it.", (w, 6.6),
            functools.partial(figures.draw_pressures, traces=traces,
                              scales=actuator_scales(spec))))
    return tuple(out)


# ------------------------------------------------------------------ tables

def chart_table(spec: BoomSpec, checks: Sequence[rating.ChartCheck]) -> Table:
    """One row per chart point: reach, sector, rated payload and moment, what the crane lifts,
    the ratio, the limit that sets it and where, the least stability ratio and the roots'
    bending with the rated payload."""
    req = spec.requirements
    assert req is not None and spec.lift is not None
    tool = spec.lift.tool_mass
    rows = []
    for c in checks:
        util = ", ".join(f"{link} {c.bending[link] / 1e3:.0f} kN·m"
                         + (f" ({c.utilisation[link]:.0%})" if link in c.utilisation else "")
                         for link in c.bending)
        rows.append((f"{c.point.reach:g}", sector_text(c.point.sector), f"{c.rated:.0f}",
                     f"{(c.rated + tool) * c.point.reach / 1e3:.2f}", f"{c.lifted:.0f}",
                     "—" if math.isinf(c.ratio) else f"{c.ratio:.2f}", c.limit,
                     f"{c.height:g}", _ratio_text(c.stability_ratio), util or "—"))
    band = (f"over the tip heights {req.height_band[0]:g}..{req.height_band[1]:g} m (every "
            f"{rating.HEIGHT_STEP_M:g} m)" if req.height_band is not None else
            f"at the boom pivot's height {spec.geometry.column_height:g} m")
    stab = ("" if req.stability is None else
            f" Least S/T: stabilising / tipping moment about the support polygon's edges with "
            f"the rated payload (stability gate, at least {req.stability.margin:g}).")
    struct = (" Root bending: the bending moment at each link's root section with the rated "
              "payload" + ("" if req.structure is None else
                           f", and in brackets its stress × safety factor "
                           f"{req.structure.safety_factor:g} / yield (structure gate, at most "
                           f"100 %)") + ".")
    note = (f"Each point is judged {band} and over its slew sector (every "
            f"{math.degrees(rating.SECTOR_STEP_RAD):g} deg), with the best extension at each: "
            f"lifted is the least over them of the largest payload every limit admits together "
            f"(the actuators at relief, stability with its margin, the roots' bending), the "
            f"hoisted load ×{req.dynamic_factor:g}; set by: the limit that binds there, at that "
            f"tip height. The rated_load gate judges the actuators alone. Rated moment: (rated "
            f"payload + {tool:.0f} kg tool) × reach." + stab + struct)
    return Table("Rated load chart judged",
                 ("reach [m]", "sector", "rated [kg]", "rated moment [t·m]", "lifted [kg]",
                  "lifted / rated", "set by", "tip height [m]", "least S/T",
                  "root bending (of allowed)"), tuple(rows), note)


def stroke_table(strokes: Sequence[stroke.StrokeCheck], forces: dict[str, float]) -> Table:
    """One row per cylinder-driven joint: its pin-to-pin lengths over the joint's range, the
    stroke that needs, the cylinder given (or derived), the figure the stroke gate judges and
    the largest pin force with the rated loads (``forces`` [N] by joint)."""
    rows = []
    for s in strokes:
        given = (f"derived: single-stage, dead length {s.dead_length * 1e3:.0f} mm"
                 if s.stroke is None or s.closed_length is None else
                 f"stroke {s.stroke * 1e3:.0f} mm, closed {s.closed_length * 1e3:.0f} mm")
        force = forces.get(s.joint)
        rows.append((s.joint, f"{s.shortest * 1e3:.0f}", f"{s.longest * 1e3:.0f}",
                     f"{s.stroke_needed * 1e3:.0f}", f"{s.ratio:.2f}", given, f"{s.value:.2f}",
                     "—" if force is None or not math.isfinite(force) else f"{force / 1e3:.1f}"))
    note = ("Pin-to-pin lengths over the joint's whole range. Needed / available (the stroke "
            "gate, at most 1): for a derived single-stage cylinder its closed length (the "
            "stroke needed + the dead length) / the shortest pin-to-pin length; with stroke "
            "data the larger of closed / shortest and longest / (closed + stroke). Largest "
            "pin force: the cylinder's force with each chart point's rated payload (×dynamic "
            "factor) over the height band, at the extension that needs the least; — without a "
            "load chart.")
    return Table("Cylinder strokes", ("joint", "shortest [mm]", "longest [mm]",
                                      "stroke needed [mm]", "longest / shortest",
                                      "cylinder", "needed / available",
                                      "largest pin force [kN]"), tuple(rows), note)


# ------------------------------------------------------------------ figure data

def chart_curves(spec: BoomSpec, checks: Sequence[rating.ChartCheck],
                 reaches: np.ndarray) -> tuple[ChartCurve, ...]:
    """What the crane lifts in each distinct slew sector of the chart points (in the chart's
    order; one curve when no point has a sector): at ``reaches`` [m] and at the sector's chart
    points (their checks' figures, so the curve passes through the table's)."""
    out = []
    for sector in dict.fromkeys(c.point.sector for c in checks):
        lifted, limits = rating.chart_curve(spec, reaches, sector)
        at = {float(r): (float(m), lim) for r, m, lim in zip(reaches, lifted, limits,
                                                             strict=True)}
        at |= {c.point.reach: (c.lifted, c.limit) for c in checks if c.point.sector == sector}
        order = sorted(at)
        out.append(ChartCurve(sector, np.array(order), np.array([at[r][0] for r in order]),
                              tuple(at[r][1] for r in order)))
    return tuple(out)


def stability_curve(spec: BoomSpec, stab: StabilitySpec, point: ChartPoint,
                    rated: float) -> StabilityCurve:
    """The point's least S/T with its rated payload per slew angle of its sector, on the grid
    :func:`boomtool.core.rating.check_point` judges it on (its minimum is the check's
    ``stability_ratio``)."""
    assert spec.lift is not None and spec.requirements is not None
    phi = spec.requirements.dynamic_factor
    grid = rating.point_grid(spec, point.reach, point.sector)
    moments = stability.stability_moments(spec, stab, phi, grid.theta_boom, grid.theta_jib,
                                       grid.d3_grid, grid.slew_grid)
    least = moments.ratio(phi * rated * spec.lift.gravity).min(axis=0)  # over edges
    best = np.max(np.where(grid.valid, least, -np.inf), axis=1)  # the best extension
    ratio = np.where(best > -np.inf, best, 0.0).min(axis=0)  # the worst tip height
    x, y = world_xy(spec.geometry, stab.slew_zero + grid.slew, point.reach)
    return StabilityCurve(point, rated, grid.slew, ratio, x + stab.slew_axis[0],
                          y + stab.slew_axis[1])


def stability_view(spec: BoomSpec, checks: Sequence[rating.ChartCheck]) -> StabilityView | None:
    """The stability diagram's data (None without stability data or chart points)."""
    req = spec.requirements
    judged = [i for i, c in enumerate(checks) if c.stability_ratio is not None]
    if req is None or req.stability is None or not judged:
        return None
    stab = req.stability
    worst = min(judged, key=lambda i: checks[i].stability_ratio or 0.0)
    where = checks[worst].stability_where
    assert where is not None
    curves = tuple(stability_curve(spec, stab, c.point, c.rated) for c in checks)
    return StabilityView(stability.support_edges(stab), stab.supports, stab.vehicle_com,
                         stab.slew_axis, stab.margin, curves, worst, where[2])


def pressure_traces(spec: BoomSpec, views: Sequence[CycleView]) -> tuple[PressureTrace, ...]:
    """Each simulated cycle that enters the chart's envelope, its actuators' utilisation
    carrying the payload :func:`boomtool.core.rating.run_load` (the pressure_margin gate)
    carries there (series columns: t 0, joints 2:6, r 11, z 12)."""
    req = spec.requirements
    assert req is not None
    out = []
    for v in views:
        if v.result is None:
            continue
        s = v.result.series
        t, q, r, z = s[:, 0], s[:, 2:6], s[:, 11], s[:, 12]
        load = rating.run_load(spec, t, q, r, z)
        if load is None:
            continue
        out.append(PressureTrace(v.name, load.payload, t, utilisation_along(
            spec, t, q, load.payload, req.dynamic_factor), rating.chart_envelope(spec, r, z)))
    return tuple(out)


def actuator_scales(spec: BoomSpec) -> tuple[ActuatorScale, ...]:
    """How the boom, jib and extension actuators' utilisation shows: a cylinder's in bar
    (relief × utilisation), a torque curve's and the extension's in % of the limit."""
    assert spec.lift is not None
    out = []
    for joint, name in zip(("boom", "jib", "extension"), rating.actuator_names(spec),
                           strict=True):
        act = spec.lift.actuators.get(joint)
        if isinstance(act, Cylinder):
            out.append(ActuatorScale(name, "bar", act.relief_pressure / 1e5))
        else:
            kind = "holding force" if joint == "extension" else "torque"
            out.append(ActuatorScale(f"{name} ({kind})", "%", 100.0))
    return tuple(out)
