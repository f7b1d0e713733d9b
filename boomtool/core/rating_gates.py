"""The data-sheet gates: rated_load, pressure_margin, stroke, stability, structure.

Each is judged only when the spec holds its data (:class:`boomtool.core.spec.RequirementsSpec`,
the cylinders in ``lift``); otherwise it is not judged (passed None) and the verdict names it.
A failing gate says where and what would meet it (:mod:`boomtool.core.rating`).

``pressure_margin`` reads the actuators along the spec's cycles and the scenario battery on the
spec's plant where they run inside the load chart's reach and height band (the data sheet
promises nothing outside), each carrying the largest payload the chart rates at every reach
the run has there, its weight and inertia times the dynamic factor
(:func:`boomtool.core.rating.run_load`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from boomtool.core import rating, stability, stroke
from boomtool.core.gate_result import GateResult, gate, not_judged
from boomtool.core.spec import BoomSpec, Cylinder, RequirementsSpec

#: The gates of this module in verdict order.
RATING_GATES: tuple[str, ...] = ("rated_load", "pressure_margin", "stroke", "stability",
                                 "structure")
DEFAULT_RATING_THRESHOLDS: dict[str, float] = {
    "rated_load": 1.0,        # what the actuators lift / the rated payload, at least
    "pressure_margin": 0.0,   # 1 − largest actuator pressure / relief along the runs, at least
    "stroke": 1.0,            # stroke or closed length needed / available, at most
    "structure": 1.0,         # root bending stress × safety factor / yield, at most
}
RATING_MEANING: dict[str, str] = {
    "rated_load": "what the actuators lift at each chart point / its rated payload (worst over "
                  "the height band, best extension, ×dynamic factor), at least",
    "pressure_margin": "1 − the largest actuator pressure / relief along the cycles and "
                       "scenarios with the rated payload, at least",
    "stroke": "pin-to-pin travel a cylinder needs / what it (or a single-stage cylinder) "
              "gives, at most",
    "stability": "least stabilising / tipping moment about the support polygon's edges with "
                 "the rated payload, at least the spec's margin",
    "structure": "largest root bending stress × safety factor / yield with the rated payload, "
                 "at most",
}
_JOINT_NAMES = ("boom", "jib", "extension")


def _where(check: rating.ChartCheck) -> str:
    sector = check.point.sector
    where = f"at {check.point.reach:g} m reach (tip height {check.height:g} m"
    if sector is not None:
        where += f", slew sector {math.degrees(sector[0]):g}..{math.degrees(sector[1]):g} deg"
    return where + ")"


def rated_load_gate(spec: BoomSpec, checks: Sequence[rating.ChartCheck],
                    limit: float) -> GateResult:
    req = spec.requirements or RequirementsSpec()
    if spec.lift is None:
        return not_judged("rated_load", limit, "no lift section (actuators and masses)")
    if not checks:
        return not_judged("rated_load", limit, "no requirements.load_chart in the spec")
    out_of_reach = [c for c in checks if c.unreachable]
    if out_of_reach:
        c = out_of_reach[0]
        heights = (", ".join(f"{z:g}" for z in c.unreachable) if len(c.unreachable) <= 3 else
                   f"{c.unreachable[0]:g}..{c.unreachable[-1]:g} ({len(c.unreachable)} heights)")
        return gate("rated_load", False, 0.0, limit,
                    f"the chart promises {c.rated:.0f} kg at {c.point.reach:g} m reach, but the "
                    f"tip cannot reach {c.point.reach:g} m at tip height {heights} m within the "
                    f"joint limits (requirements.height_band and the chart's reaches must lie "
                    f"in the workspace)"
                    + (f"; also {len(out_of_reach) - 1} more point(s)"
                       if len(out_of_reach) > 1 else ""))
    worst = min(checks, key=lambda c: c.group_ratio("pressure"))
    value = worst.group_ratio("pressure")
    if value >= limit:
        return gate("rated_load", True, value, limit, "")
    lifted = worst.groups["pressure"]
    names = rating.actuator_names(spec)
    pressure = {n: v for n, v in worst.per_limit.items() if n in names}
    short = [n for n, v in sorted(pressure.items(), key=lambda kv: kv[1])
             if v < worst.rated * limit]
    fixes = "; ".join(rating.actuator_fix(spec, worst.point, names.index(n)) for n in short)
    return gate("rated_load", False, value, limit,
                f"{_where(worst)} the actuators lift {lifted:.0f} kg of the rated "
                f"{worst.rated:.0f} kg (×{req.dynamic_factor:g} dynamic factor): the "
                f"{short[0] if short else worst.limit} sets it; {fixes or 'see the load chart'}")


def stroke_gate(spec: BoomSpec, limit: float) -> GateResult:
    checks = stroke.stroke_checks(spec)
    if not checks:
        return not_judged("stroke", limit, "no cylinder in lift.actuators")
    worst = max(checks, key=lambda c: c.value)
    if worst.value <= limit:
        return gate("stroke", True, worst.value, limit, "")
    span = (f"the {worst.joint} cylinder's pin-to-pin length runs {worst.shortest:.3f}-"
            f"{worst.longest:.3f} m over the joint's range ({worst.ratio:.2f}:1, stroke "
            f"{worst.stroke_needed * 1e3:.0f} mm)")
    if worst.stroke is None or worst.closed_length is None:
        need = worst.stroke_needed + worst.dead_length
        return gate("stroke", False, worst.value, limit,
                    f"{span}: a single-stage cylinder closes to at least stroke + "
                    f"{worst.dead_length * 1e3:.0f} mm dead length = {need:.3f} m, longer than "
                    f"the {worst.shortest:.3f} m the joint needs; move its pins (a shorter "
                    f"lever) or use a telescopic cylinder")
    assert worst.closed_length is not None and worst.stroke is not None
    return gate("stroke", False, worst.value, limit,
                f"{span}: the cylinder given spans {worst.closed_length:.3f}-"
                f"{worst.closed_length + worst.stroke:.3f} m; it needs a closed length ≤ "
                f"{worst.shortest:.3f} m and closed + stroke ≥ {worst.longest:.3f} m")


def stability_gate(spec: BoomSpec, checks: Sequence[rating.ChartCheck]) -> GateResult:
    req = spec.requirements
    if req is None or req.stability is None:
        return not_judged("stability", None, "no requirements.stability in the spec")
    margin = req.stability.margin
    if not checks:
        return not_judged("stability", margin, "no requirements.load_chart to judge it with")
    judged = [c for c in checks if c.stability_ratio is not None and not c.unreachable]
    if not judged:
        return not_judged("stability", margin, "no chart point the tip reaches (rated_load "
                          "says which)")
    worst = min(judged, key=lambda c: c.stability_ratio or 0.0)
    value = float(worst.stability_ratio or 0.0)
    if value >= margin:
        return gate("stability", True, value, margin, "")
    assert worst.stability_where is not None
    z, slew, edge = worst.stability_where
    a, b = stability.support_edges(req.stability)[edge]
    holds = worst.groups.get("stability", 0.0)
    return gate("stability", False, value, margin,
                f"at {worst.point.reach:g} m reach, slew {math.degrees(slew):.0f} deg (tip "
                f"height {z:g} m) the crane with the rated {worst.rated:.0f} kg tips about the "
                f"support edge ({a[0]:g}, {a[1]:g})-({b[0]:g}, {b[1]:g}) m: stabilising / "
                f"tipping {value:.2f} < {margin:g}; it holds {holds:.0f} kg there (wider "
                f"supports, outriggers out or a counterweight)")


def structure_gate(spec: BoomSpec, checks: Sequence[rating.ChartCheck], runs: Sequence[Any],
                   limit: float) -> GateResult:
    """The chart points' root bending and, with the same payloads, the cycles' (``runs``:
    :class:`boomtool.core.gates.CycleRun` s) inside the chart's envelope."""
    req = spec.requirements
    if req is None or req.structure is None:
        return not_judged("structure", limit, "no requirements.structure in the spec")
    if not checks:
        return not_judged("structure", limit, "no requirements.load_chart to judge it with")
    reached = [c for c in checks if not c.unreachable]
    if not reached:
        return not_judged("structure", limit, "no chart point the tip reaches (rated_load "
                          "says which)")
    worst_link, where, value, point = "", "", -math.inf, reached[0]
    for c in reached:
        for link, u in c.utilisation.items():
            if u > value:
                worst_link, where, value, point = link, _where(c), u, c
    for run in runs:
        if run.result is None:
            continue
        s = run.result.series
        for link, (u, k) in rating.run_structure(spec, s[:, 2:6], s[:, 11], s[:, 12]).items():
            if u > value:
                worst_link, value = link, u
                where = f"on cycle {run.cycle.name} at t = {s[k, 0]:.2f} s"
    if value <= limit:
        return gate("structure", True, value, limit, "")
    sec = req.structure.sections[worst_link]
    need = sec.section_modulus * value / limit
    return gate("structure", False, value, limit,
                f"{where} the {worst_link}'s root bends to {value:.0%} of its allowed "
                f"stress (yield / {req.structure.safety_factor:g}) with the rated payload "
                f"(×{req.dynamic_factor:g}; {point.rated:.0f} kg at {point.point.reach:g} m): a "
                f"section modulus ≥ {need * 1e6:.0f} cm³ (now {sec.section_modulus * 1e6:.0f} "
                f"cm³) meets it")


def pressure_margin_gate(spec: BoomSpec, runs: Sequence[Any], scenario_loads: Sequence[Any],
                         limit: float) -> GateResult:
    """runs: :class:`boomtool.core.gates.CycleRun` s on the spec's plant; scenario_loads: the
    battery's measures on the spec's plant."""
    req = spec.requirements
    if req is None or not req.load_chart or spec.lift is None:
        return not_judged("pressure_margin", limit, "no requirements.load_chart in the spec")
    worst = (-math.inf, "", "", 0.0, 0.0)  # utilisation, where, joint, t, static part
    for run in runs:
        if run.result is None:
            continue
        s = run.result.series
        load = rating.run_load(spec, s[:, 0], s[:, 2:6], s[:, 11], s[:, 12])
        if load is not None and load.use > worst[0]:
            worst = (load.use, f"cycle {run.cycle.name}", _JOINT_NAMES[load.joint],
                     float(s[load.row, 0]), load.static)
    for m in scenario_loads:
        ex = m.actuator_load
        if ex is not None and ex.value > worst[0]:
            worst = (ex.value, f"scenario {m.scenario}", ex.joint, ex.t,
                     ex.part if ex.part is not None else ex.value)
    if not math.isfinite(worst[0]):
        return not_judged("pressure_margin", limit, "no cycle or scenario ran inside the load "
                          "chart's reach and height band")
    value = 1.0 - worst[0]
    if value >= limit:
        return gate("pressure_margin", True, value, limit, "")
    use, where, joint, t, static = worst
    act = spec.lift.actuators.get(joint) if joint != "extension" else None
    what = (f"the {joint} cylinder reaches {use * act.relief_pressure / 1e5:.0f} bar of its "
            f"{act.relief_pressure / 1e5:.0f} bar relief" if isinstance(act, Cylinder) else
            f"the {joint} actuator works at {use:.0%} of its limit")
    unramped = [n for n in _JOINT_NAMES if spec.joints[n].accel_max is None]
    if static > 1.0 - limit:
        why = ("its weight alone needs more than that there: the load cannot be moved there; "
               "a larger cylinder, a higher relief or a lower rating")
    else:
        why = (f"its weight takes {static:.0%} and its inertia the rest: the relief opens while "
               f"it accelerates, "
               + (f"the {', '.join(unramped)} without acceleration limits (an unramped speed "
                  f"step)" if unramped else "its ramps are too steep for the rated load at this "
                  "reach") + "; gentler ramps, a larger cylinder or a lower rating")
    return gate("pressure_margin", False, value, limit,
                f"{what} ({use:.0%}) on {where} at t = {t:.2f} s, carrying the rated payload "
                f"for its reach ×{req.dynamic_factor:g} with its inertia: {why}")


def rating_gates(spec: BoomSpec, runs: Sequence[Any], scenario_loads: Sequence[Any],
                 thresholds: Mapping[str, float]) -> list[GateResult]:
    """Every gate of :data:`RATING_GATES` (the chart judged once)."""
    t = {**DEFAULT_RATING_THRESHOLDS, **thresholds}
    checks = rating.check_chart(spec)
    return [rated_load_gate(spec, checks, t["rated_load"]),
            pressure_margin_gate(spec, runs, scenario_loads, t["pressure_margin"]),
            stroke_gate(spec, t["stroke"]),
            stability_gate(spec, checks),
            structure_gate(spec, checks, runs, t["structure"])]
