"""Rules that tie several fields of a spec together, beyond what one key's sign or range says
(and beyond JSON Schema): lower < upper, braking zone <= half the range, decel needs accel,
the knuckle-up joint ranges, rod < bore, no dead centre, equal circle bands, values within the
extension limits, unique cycle names, reachable waypoints, displacements for the pump.

Each function takes spec objects (SI) and returns :class:`Issue` s; the reader
(:mod:`boomtool.adapters.io.mapping`) turns them into problems with file paths, quoting values in
the unit the file used. Pure: standard library, numpy and the core only.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from boomtool.core import budget, units
from boomtool.core.errors import NO_VALUE
from boomtool.core.kinematics import reachable_mask
from boomtool.core.spec import (
    ChartPoint,
    CircleSchedule,
    CircleZone,
    Cycle,
    Cylinder,
    Geometry,
    HydraulicsSpec,
    JointSpec,
    LiftSpec,
    RequirementsSpec,
    TableSchedule,
    TorqueCurve,
)
from boomtool.core.specformat import JOINT_RANGES

#: Geometry and schedule lengths are matched to this tolerance [m].
LENGTH_TOL = 1e-6


@dataclass(frozen=True)
class Issue:
    """A broken rule.

    key: where, relative to the checked section's path ("" = the section itself); with ``dim``
        it is a quantity's base name, which the reader replaces by the key the file used.
    value: the value to quote (SI when ``dim`` is given: the reader quotes it as written).
    rule: the message; ``{name}`` placeholders are filled from ``refs``.
    refs: (placeholder, base, SI value) of other quantities of ``dim`` quoted in the rule, each
        shown as the file wrote it with its unit (``123 deg``).
    """

    key: str
    value: object
    rule: str
    dim: str | None = None
    refs: tuple[tuple[str, str, float], ...] = ()


def _deg_pair(joint: JointSpec) -> list[float]:
    return [round(units.deg(joint.lower), 6), round(units.deg(joint.upper), 6)]


def joint_issues(joint: JointSpec, pos_dim: str, accel_dim: str) -> list[Issue]:
    """lower < upper; 2·braking_zone <= upper − lower; decel only with accel."""
    out = []
    if joint.decel_max is not None and joint.accel_max is None:
        out.append(Issue("decel", joint.decel_max, "needs an acceleration limit (accel) too: "
                         "decel limits only slowing down", accel_dim))
    if joint.lower >= joint.upper:
        out.append(Issue("lower", joint.lower, "must be less than upper ({upper})", pos_dim,
                         (("upper", "upper", joint.upper),)))
    elif joint.braking_zone * 2 > (joint.upper - joint.lower) * (1 + 1e-12):  # exactly half
        # passes also after the unit conversion's rounding (55 deg of 10..120 deg)
        out.append(Issue("braking_zone", joint.braking_zone,
                         "must be at most half of the range upper - lower", pos_dim))
    return out


def joint_range_issues(joints: Mapping[str, JointSpec], geometry: Geometry | None) -> list[Issue]:
    """The knuckle-boom model's ranges: jib 0..180 deg, boom −180..180 deg, and
    jib length + extension lower > 0. Keys are joint names (relative to ``joints``)."""
    out = []
    jib, boom, ext = joints.get("jib"), joints.get("boom"), joints.get("extension")
    low, high = JOINT_RANGES["jib"]
    if jib is not None and (jib.lower < low or jib.upper > high):
        out.append(Issue("jib", _deg_pair(jib),
                         "jib limits must lie within 0..180 deg (the knuckle-up branch)"))
    low, high = JOINT_RANGES["boom"]
    if boom is not None and (boom.lower < low or boom.upper > high):
        out.append(Issue("boom", _deg_pair(boom),
                         "boom limits must lie within -180..180 deg from the vertical"))
    if ext is not None and geometry is not None and geometry.jib_length + ext.lower <= 0:
        out.append(Issue("extension.lower_m", ext.lower,
                         "jib length plus the extension's lower limit must be positive"))
    return out


def cylinder_issues(cylinder: Cylinder) -> list[Issue]:
    """rod < bore; attachment points off the joint axis (first broken rule only)."""
    if cylinder.rod >= cylinder.bore:
        return [Issue("rod_mm", units.from_si(cylinder.rod, "length", "mm"),
                      f"rod diameter must be less than the bore "
                      f"({units.from_si(cylinder.bore, 'length', 'mm'):g} mm)")]
    if math.hypot(*cylinder.base) == 0 or math.hypot(*cylinder.rod_end) == 0:
        return [Issue("", [list(cylinder.base), list(cylinder.rod_end)],
                      "attachment points must not lie on the joint axis")]
    return []


def torque_curve_issues(curve: TorqueCurve) -> list[Issue]:
    """Lists of equal length; positions strictly increasing (first broken rule only)."""
    lists = (curve.position, curve.torque_pos, curve.torque_neg)
    if not len(lists[0]) == len(lists[1]) == len(lists[2]):
        return [Issue("", [len(v) for v in lists],
                      "position and torque lists must have the same length")]
    if any(b <= a for a, b in itertools.pairwise(curve.position)):
        return [Issue("position_deg", [round(units.deg(x), 6) for x in curve.position],
                      "positions must be strictly increasing")]
    return []


def lever_issues(lift: LiftSpec, joints: Mapping[str, JointSpec]) -> list[Issue]:
    """A cylinder's lever arm dℓ/dθ = ab sin γ/ℓ, γ = θ + α_r − α_b, must keep its sign over
    its joint's range: where γ passes 0 or 180 deg the cylinder is at dead centre and holds
    nothing, and beyond it pushes the other way. Keys relative to ``lift``."""
    out = []
    for name, actuator in lift.actuators.items():
        joint = joints.get(name)
        if not isinstance(actuator, Cylinder) or joint is None:
            continue
        offset = math.atan2(actuator.base[1], actuator.base[0]) - math.atan2(
            actuator.rod_end[1], actuator.rod_end[0])  # θ where γ = 0
        k = math.floor((joint.lower - offset) / math.pi) + 1
        dead = offset + k * math.pi  # the first dead centre above the lower limit
        if joint.lower + 1e-9 < dead < joint.upper - 1e-9:
            out.append(Issue(f"actuators.{name}.cylinder", _deg_pair(joint),
                             f"the cylinder passes dead centre at {name} = "
                             f"{units.deg(dead):.1f} deg inside the joint's range (its lever "
                             f"arm changes sign there): move base_m or rod_end_m"))
    return out


def zone_issues(zone: CircleZone) -> list[Issue]:
    if zone.rho_min >= zone.rho_max:
        return [Issue("rho_min_m", zone.rho_min, f"must be less than rho_max ({zone.rho_max:g} m)")]
    return []


def _within(value: float, ext: JointSpec) -> bool:
    return ext.lower - LENGTH_TOL <= value <= ext.upper + LENGTH_TOL


def _outside_rule(ext: JointSpec) -> str:
    return f"must lie within the extension limits {ext.lower:g}..{ext.upper:g} m"


def circles_issues(schedule: CircleSchedule, ext: JointSpec | None) -> list[Issue]:
    """Equal band widths, the same start point C, d3_low / d3_high within the extension."""
    out = []
    upper, lower = schedule.upper, schedule.lower
    if abs((upper.rho_max - upper.rho_min) - (lower.rho_max - lower.rho_min)) > LENGTH_TOL:
        out.append(Issue("lower.rho_max_m", lower.rho_max,
                         "both zones must have bands of equal width (rho_max - rho_min)"))
    elif abs((upper.r_centre + upper.rho_min) - (lower.r_centre + lower.rho_min)) > LENGTH_TOL:
        out.append(Issue("lower.rho_min_m", lower.rho_min,
                         "both bands must start at the same point C on z = z_c: "
                         "r_centre + rho_min must be equal in both zones "
                         f"(upper gives {upper.r_centre + upper.rho_min:g} m)"))
    if ext is not None:
        for key, value in (("d3_low_m", schedule.d3_low), ("d3_high_m", schedule.d3_high)):
            if not _within(value, ext):
                out.append(Issue(key, value, _outside_rule(ext)))
    return out


def table_issues(schedule: TableSchedule, ext: JointSpec | None) -> list[Issue]:
    """Every d3 node within the extension limits."""
    if ext is None:
        return []
    return [Issue(f"d3_m[{i}][{j}]", value, _outside_rule(ext))
            for i, row in enumerate(schedule.values) for j, value in enumerate(row)
            if not _within(value, ext)]


def cycle_issues(cycles: tuple[Cycle, ...], positions: Sequence[int] | None = None) -> list[Issue]:
    """Unique names; one slew angle per waypoint. Keys ``[i].name``, i = ``positions[k]`` of
    the k-th cycle (default k: its place in the file)."""
    out = []
    names: set[str] = set()
    for k, cycle in enumerate(cycles):
        i = k if positions is None else positions[k]
        if cycle.name in names:
            out.append(Issue(f"[{i}].name", cycle.name, "cycle names must be unique"))
        names.add(cycle.name)
        if cycle.slew is not None and len(cycle.slew) != len(cycle.waypoints):
            out.append(Issue(f"[{i}].slew_deg", list(cycle.slew),
                             "must list one angle per waypoint"))
    return out


def cycles_time_issue(cycles: tuple[Cycle, ...]) -> Issue | None:
    """The cycles' ideal time beyond :data:`budget.MAX_CYCLES_TIME_S` (value: the total [s])."""
    total = sum(budget.ideal_time(c) for c in cycles)
    if total <= budget.MAX_CYCLES_TIME_S:
        return None
    return Issue("", total, f"the cycles may take at most {budget.MAX_CYCLES_TIME_S:g} s "
                 f"together at their speeds (so that every command simulating them stays "
                 f"bounded); raise their speeds or shorten them")


def reach_issues(geometry: Geometry, joints: Mapping[str, JointSpec],
                 cycles: tuple[Cycle, ...]) -> list[Issue]:
    """Slew angles within the slew limits; waypoints reachable for some extension within its
    limits (tested at 41 extension values). Keys ``[i].slew_deg[j]``, ``[i].waypoints_m[j]``."""
    out = []
    slew = joints["slew"]
    for i, cycle in enumerate(cycles):
        for j, angle in enumerate(cycle.slew or ()):
            if not slew.lower - 1e-9 <= angle <= slew.upper + 1e-9:
                out.append(Issue(f"[{i}].slew_deg[{j}]", round(units.deg(angle), 6),
                                 f"is outside the slew limits {units.deg(slew.lower):g}.."
                                 f"{units.deg(slew.upper):g} deg"))
        pts = np.array(cycle.waypoints)
        ok = reachable_mask(geometry, dict(joints), pts[:, 0], pts[:, 1], n_d3=41)
        for j in np.flatnonzero(~ok).tolist():
            out.append(Issue(f"[{i}].waypoints_m[{j}]", list(cycle.waypoints[j]),
                             "is outside the workspace within the joint limits"))
    return out


def hydraulics_issues(hydraulics: HydraulicsSpec, lift: LiftSpec | None,
                      lift_failed: bool = False) -> list[Issue]:
    """Every planar joint needs a displacement, or (boom, jib) a cylinder in the lift data.
    ``lift_failed``: the lift section had problems, so boom and jib are excused."""
    out = []
    cylinders = {n for n, a in (lift.actuators if lift else {}).items() if isinstance(a, Cylinder)}
    for name in ("boom", "jib", "extension"):
        excused = lift_failed and name != "extension"
        if name not in hydraulics.displacement and name not in cylinders and not excused:
            unit = "l_per_m" if name == "extension" else "l_per_rad"
            out.append(Issue(f"displacement.{name}", NO_VALUE,
                             f"is required: the pump flow limit needs every planar joint's oil "
                             f"volume per motion (pos_{unit}, neg_{unit})"
                             + ("" if name == "extension" else
                                ", or a cylinder for it in lift.actuators")))
    return out


def chart_point_issues(point: ChartPoint, slew: JointSpec | None,
                       tool_mass: float | None) -> list[Issue]:
    """One of payload or moment; a moment at least the tool's (tool × reach); a sector
    [from, to] with from < to, within the slew limits, at most one turn wide."""
    out = []
    if (point.payload is None) == (point.moment is None):
        out.append(Issue("payload_kg", NO_VALUE, "give exactly one of payload or moment"))
    if point.moment is not None and tool_mass is not None \
            and point.moment < tool_mass * point.reach:
        out.append(Issue("moment", point.moment, "is less than the tool's moment (tool × reach "
                         f"= {tool_mass * point.reach / 1e3:.4g} t·m): it rates no payload",
                         dim="moment"))
    if point.sector is not None:
        lo, hi = point.sector if len(point.sector) == 2 else (0.0, 0.0)
        if len(point.sector) != 2 or not lo < hi:
            out.append(Issue("sector", list(point.sector), "must be two angles [from, to] with "
                             "from < to", dim="angle"))
        elif hi - lo > 2.0 * math.pi + 1e-9:
            out.append(Issue("sector", list(point.sector), "must be at most one turn wide",
                             dim="angle"))
        elif slew is not None and (lo < slew.lower - 1e-9 or hi > slew.upper + 1e-9):
            out.append(Issue("sector", list(point.sector), "must lie within the slew limits "
                             "({lower} .. {upper})", dim="angle",
                             refs=(("lower", "lower", slew.lower),
                                   ("upper", "upper", slew.upper))))
    return out


def supports_issues(supports: tuple[tuple[float, float], ...]) -> list[Issue]:
    """At least three support points that are not all on one line (a polygon with area)."""
    pts = np.asarray(supports, dtype=float)
    if len(pts) >= 3:
        rel = pts - pts[0]
        area = np.abs(rel[1:, 0, None] * rel[None, 1:, 1] - rel[1:, 1, None] * rel[None, 1:, 0])
        if area.max() > 1e-6:
            return []
    return [Issue("supports", [list(p) for p in supports], "must be at least three points "
                  "that are not all on one line (the support polygon needs an area)",
                  dim="length")]


def requirements_issues(req: RequirementsSpec, lift: LiftSpec | None) -> list[Issue]:
    """A height band low < high; stroke data only for joints driven by a cylinder (without
    lift data nothing is judged: the gates say so)."""
    out = []
    band = req.height_band
    if band is not None and (len(band) != 2 or not band[0] < band[1]):
        out.append(Issue("height_band", list(band), "must be two heights [low, high] with "
                         "low < high", dim="length"))
    for joint in req.cylinders.strokes:
        if lift is not None and not isinstance(lift.actuators.get(joint), Cylinder):
            out.append(Issue(f"cylinders.{joint}", NO_VALUE, f"the {joint} has no cylinder in "
                             "lift.actuators (a torque curve has no stroke)"))
    return out
