"""The spec file format, declared once: sections, keys, dimensions, defaults, sign and range rules
and meanings. The YAML reader and writer (:mod:`boomtool.adapters.io.mapping`), the JSON Schema
(:mod:`boomtool.adapters.schema`) and the key tables of docs/spec-format.md are generated from it.

A quantity key ``base`` is written ``base_<unit>`` with a unit of its dimension
(:data:`boomtool.core.units.DIMENSIONS`). Defaults are the spec dataclasses' own (``Key.attr`` names
the attribute), never repeated here. Joint-relative dimensions (``joint.pos``, ``joint.speed``,
``joint.accel``, ``joint.volume``) resolve by the joint's kind. Rules tying several fields
together are in :mod:`boomtool.core.spec_rules`.

Data and pure functions only (standard library, :mod:`boomtool.core.spec`,
:mod:`boomtool.core.units`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from boomtool.core import units
from boomtool.core.spec import (
    GEOMETRY_OFFSETS,
    ChartPoint,
    CircleSchedule,
    CircleZone,
    ControlSpec,
    Cycle,
    Cylinder,
    CylindersSpec,
    CylinderStroke,
    Displacement,
    Geometry,
    HangingLoad,
    HydraulicsSpec,
    JointSpec,
    LiftSpec,
    LinkMass,
    LinkSection,
    Metadata,
    RequirementsSpec,
    StabilitySpec,
    StructureSpec,
    TableSchedule,
    TorqueCurve,
)

FORMAT_VERSION = 1
#: No default: the key is required unless ``Key.optional``.
MISSING: Any = dataclasses.MISSING

JOINT_KINDS: dict[str, str] = {
    "slew": "revolute", "boom": "revolute", "jib": "revolute", "extension": "prismatic"}
#: Position limits the reader enforces on lower/upper [rad] (spec_rules.joint_range_problems).
JOINT_RANGES: dict[str, tuple[float, float]] = {"boom": (-math.pi, math.pi), "jib": (0.0, math.pi)}
JOINT_MEANING: dict[str, str] = {
    "slew": "θ0, slewing about the vertical axis",
    "boom": "θ1, main boom angle from the vertical (0 = upright, grows as the boom goes down)",
    "jib": "θ2, jib angle relative to the main boom (0 = in line, grows as the jib folds in)",
    "extension": "d3, telescopic extension along the jib (0 = tip at the jib length d2)",
}
_JOINT_DIMS: dict[str, dict[str, str]] = {
    "revolute": {"joint.pos": "angle", "joint.speed": "angular_speed",
                 "joint.accel": "angular_accel", "joint.volume": "volume_per_angle"},
    "prismatic": {"joint.pos": "length", "joint.speed": "speed", "joint.accel": "accel",
                  "joint.volume": "volume_per_length"},
}


def dimension(dim: str, kind: str | None = None) -> str:
    """The :data:`units.DIMENSIONS` name of ``dim``; ``joint.*`` resolved for joint ``kind``."""
    return _JOINT_DIMS[kind or "revolute"][dim] if dim.startswith("joint.") else dim


#: Every file key of a quantity: ``unit_keys(base, dim)`` = {``base_<unit>``: unit}.
unit_keys = units.keys_for


@dataclass(frozen=True)
class Key:
    """One key of a section.

    name: quantity base (``lower``) or, for plain keys, the key itself (``urdf``).
    dim: dimension (or ``joint.*``) of a quantity; None for a plain key.
    meaning: what it is (schema description, docs).
    sign: "positive" (> 0), "nonnegative" (>= 0) or "".
    attr: the dataclass attribute holding it (default ``name``; "" = not stored as such).
    optional: not required even without a dataclass default (alternatives, derived defaults).
    shape: "number", "list" (>= 2 numbers), "point" ([u, v]) or "points" ([[r, z], ...]).
    below: (bound, inclusive, message) of an upper bound in SI, e.g. a fraction below 1.
    doc_default: the docs' "required" text when it is not the dataclass default.
    rule: text of a rule checked elsewhere (spec_rules, or the reader's structure), for the
        docs and the schema's descriptions.
    unit: the unit boomtool writes (default units.PREFERRED).
    schema: JSON Schema of a plain key (without its description).
    """

    name: str
    dim: str | None
    meaning: str
    sign: str = ""
    attr: str | None = None
    optional: bool = False
    shape: str = "number"
    below: tuple[float, bool, str] | None = None
    doc_default: str = ""
    rule: str = ""
    unit: str = ""
    schema: dict[str, Any] | None = None

    @property
    def field(self) -> str:
        return self.name if self.attr is None else self.attr

    def keys(self, kind: str | None = None) -> dict[str, str]:
        """File keys {key: unit} (a plain key: {name: ""})."""
        if self.dim is None:
            return {self.name: ""}
        return unit_keys(self.name, dimension(self.dim, kind))


@dataclass(frozen=True)
class Section:
    """A mapping in the file: its keys, the dataclass it builds (defaults come from it), and
    whether the writer writes values equal to their default."""

    name: str
    meaning: str
    keys: tuple[Key, ...]
    cls: type | None = None
    write_defaults: bool = False
    #: Required keys are optional with a URDF underneath (the docs mark them with *).
    urdf_optional: bool = False
    #: Prefix of the keys' names in the docs' units table (``displacement.``).
    label: str = ""

    def key(self, name: str) -> Key:
        return next(k for k in self.keys if k.name == name)

    def quantities(self) -> tuple[Key, ...]:
        return tuple(k for k in self.keys if k.dim is not None)

    def file_keys(self, kind: str | None = None) -> set[str]:
        """Every key the section accepts."""
        out: set[str] = set()
        for key in self.keys:
            out |= set(key.keys(kind))
        return out

    def default(self, key: Key) -> Any:
        """The dataclass default of ``key`` (:data:`MISSING` if none)."""
        if self.cls is None or not key.field:
            return MISSING
        for f in dataclasses.fields(self.cls):
            if f.name == key.field:
                if callable(f.default_factory):
                    return f.default_factory()
                return f.default
        return MISSING

    def required(self, key: Key) -> bool:
        return not key.optional and self.default(key) is MISSING


def _q(name: str, dim: str, meaning: str, **kw: Any) -> Key:
    return Key(name, dim, meaning, **kw)


def _plain(name: str, schema: dict[str, Any], meaning: str, **kw: Any) -> Key:
    return Key(name, None, meaning, schema=schema, **kw)


_TEXT = {"type": ["string", "null"]}
_NAME = {"type": "string", "minLength": 1}

METADATA = Section("metadata", "Names and notes.", (
    _plain("name", {"type": "string", "pattern": r"\S"}, "spec name, not blank"),
    _plain("manufacturer", _TEXT, "manufacturer"),
    _plain("variant", _TEXT, "variant or model"),
    _plain("notes", _TEXT, "free notes (may have newlines and tabs)"),
), Metadata)

_OFFSETS = {
    "pivot_offset": "main boom pivot's horizontal distance from the slewing axis, in the arm's "
                    "plane",
    "lateral_offset": "sideways distance of the arm's plane from the slewing axis",
    "jib_joint_offset": "jib joint's distance from the main boom's line, along the boom's "
                        "normal n",
    "extension_offset": "extension axis's distance from the jib's line, along the jib's normal n",
    "tool_along": "tool point (TCP) from the extension's end, along the jib",
    "tool_normal": "tool point from the extension's end, along the jib's normal n",
}
assert tuple(_OFFSETS) == GEOMETRY_OFFSETS

GEOMETRY = Section("geometry", "Link lengths and offsets. The three lengths are required unless "
                   "urdf is given (then they override the URDF's).", (
    _q("column_height", "length", "d0, main boom joint above the slewing base",
       sign="nonnegative"),
    _q("boom_length", "length", "d1, boom joint to jib joint", sign="positive"),
    _q("jib_length", "length", "d2, jib joint to the tip at d3 = 0", sign="positive"),
    _plain("urdf", _NAME, "path of a URDF (relative to this YAML file) supplying geometry and "
           "joints; the YAML's fields override it", attr="", optional=True),
    _plain("base_link", _NAME, "only with urdf: the URDF link where the boom chain starts "
           "(default: found from the tree)", attr="", optional=True),
    _plain("tip_link", _NAME, "only with urdf: the URDF link where the boom chain ends "
           "(default: found from the tree)", attr="", optional=True),
    *(_q(name, "length", meaning) for name, meaning in _OFFSETS.items()),
), Geometry, urdf_optional=True)

JOINT = Section("joint", "One joint's limits. Positions, speeds and accelerations are angular "
                "for slew, boom and jib, linear for the extension.", (
    _q("lower", "joint.pos", "lower position limit", rule="less than upper"),
    _q("upper", "joint.pos", "upper position limit"),
    _q("speed", "joint.speed", "largest speed in both directions (instead of speed_pos and "
       "speed_neg)", sign="positive", attr="", optional=True, doc_default="one of two forms"),
    _q("speed_pos", "joint.speed", "largest speed in the positive direction (position growing)",
       sign="positive", optional=True, doc_default="one of two forms"),
    _q("speed_neg", "joint.speed", "largest speed in the negative direction (position "
       "shrinking), a positive number", sign="positive", optional=True,
       doc_default="one of two forms"),
    _q("accel", "joint.accel", "acceleration limit: the control step changes the speed by at "
       "most this × dt per step and brakes before the position limits (v ≤ √(2 a d), replacing "
       "the braking zone)", sign="positive", attr="accel_max", doc_default="no limit"),
    _q("decel", "joint.accel", "deceleration limit: how fast the speed may shrink (valve "
       "ramp-down), also the braking distance before the limits (v ≤ √(2 decel d))",
       sign="positive", attr="decel_max", doc_default="= accel", rule="needs accel"),
    _q("braking_zone", "joint.pos", "width before each limit in which the speed limit tapers "
       "to zero", sign="nonnegative", rule="at most half the range"),
    _q("zero_offset", "joint.pos", "position in boomtool's convention when the joint's sensor "
       "or URDF reads 0: position = reading_sign × reading + zero_offset"),
    _plain("reading_sign", {"enum": [1, -1]}, "sense of the joint's sensor (or URDF axis): "
           "position = reading_sign × reading + zero_offset; -1 when the reading grows the "
           "other way from boomtool's convention (positions and limits stay in boomtool's sense)",
           rule="+1 or -1; with a URDF it comes from the URDF's axis"),
    _q("valve_lag", "time", "simulator plant: first-order lag time constant of the actuator",
       sign="nonnegative"),
    _q("valve_dead_band", "fraction", "simulator plant: commands below this share of the speed "
       "limit give no motion", sign="nonnegative",
       below=(1.0, False, "must be below 1 (100 % of the speed limit)")),
    _q("valve_delay", "time", "simulator plant: transport delay of the actuator",
       sign="nonnegative"),
), JointSpec, urdf_optional=True)

CYLINDER = Section("cylinder", "A hydraulic cylinder between two links, attachment points "
                   "relative to the driven joint's axis in link frames (u along the link, v the "
                   "side its end moves to as the link's angle grows).", (
    _q("base", "length", "base pin [u, v] in the parent link's frame (the column for the boom, "
       "the boom for the jib), from the joint", shape="point", rule="not (0, 0)"),
    _q("rod_end", "length", "rod-end pin [u, v] in the child link's frame, from the joint",
       shape="point", rule="not (0, 0)"),
    _q("bore", "length", "piston (bore) diameter", sign="positive", unit="mm"),
    _q("rod", "length", "rod diameter", sign="positive", unit="mm",
       rule="less than the bore"),
    _q("relief_pressure", "pressure", "relief pressure", sign="positive"),
), Cylinder)

TORQUE_CURVE = Section("torque_curve", "Holding torque tabulated against the joint position, "
                       "linear in between, held constant outside. Give torque, or torque_pos "
                       "and torque_neg; all lists as long as position.", (
    _q("position", "angle", "joint positions", shape="list", rule="strictly increasing"),
    _q("torque", "torque", "the same torque in both directions, one per position (instead of "
       "torque_pos and torque_neg)", sign="nonnegative", shape="list", attr="", optional=True,
       doc_default="one of two forms"),
    _q("torque_pos", "torque", "largest torque in the joint's positive direction, one per "
       "position", sign="nonnegative", shape="list", optional=True,
       doc_default="one of two forms"),
    _q("torque_neg", "torque", "largest torque in the joint's negative direction (holds a load "
       "that turns the joint positive), one per position", sign="nonnegative", shape="list",
       optional=True, doc_default="one of two forms"),
), TorqueCurve)

LINK = Section("link", "Mass of a link and its centre of mass along the link from the link's "
               "joint (for the extension: from the jib joint with d3 = 0; it moves out with d3).", (
    _q("mass", "mass", "link mass", sign="nonnegative"),
    _q("com", "length", "centre of mass along the link from its joint (extension: from the jib "
       "joint with d3 = 0; it moves out with d3)"),
), LinkMass)

LIFT = Section("lift", "Data for the static lifting capacity.", (
    _plain("actuators", {"type": "object"}, "boom and jib, both required; each has exactly one "
           "of cylinder or torque_curve"),
    _q("extension_force", "force", "holding force of the extension", sign="positive"),
    _plain("links", {"type": "object"}, "boom, jib and extension, all required"),
    _q("tool_mass", "mass", "rotator and tool hanging at the tip", sign="nonnegative"),
    _q("gravity", "accel", "gravity", sign="positive"),
), LiftSpec, write_defaults=True)

CIRCLE_ZONE = Section("circle_zone", "One zone of the circle schedule: band rho_min <= ρ <= "
                      "rho_max around (r_centre, z_c).", (
    _q("r_centre", "length", "radius of the circles' centre (r_centre, z_c)"),
    _q("rho_min", "length", "inner radius of the band (d3 = d3_low inside)", sign="nonnegative",
       rule="less than rho_max"),
    _q("rho_max", "length", "outer radius of the band (d3 = d3_high outside)",
       sign="positive"),
), CircleZone)

SCHEDULE_CIRCLES = Section("schedule_circles", "The two-circle d3 schedule (paper Fig. 6). "
                           "Both bands have equal widths and start at the same point C on "
                           "z = z_c (r_centre + rho_min equal).", (
    _plain("type", {"const": "circles"}, "schedule kind", attr=""),
    _q("z_c", "length", "height of the dividing line: upper zone for z >= z_c, lower below"),
    _plain("upper", {"type": "object"}, "zone used for z >= z_c"),
    _plain("lower", {"type": "object"}, "zone used for z < z_c", optional=True,
           doc_default="= upper"),
    _q("d3_low", "length", "d3 inside rho_min", optional=True,
       doc_default="extension lower limit", rule="within the extension limits"),
    _q("d3_high", "length", "d3 outside rho_max", optional=True,
       doc_default="extension upper limit", rule="within the extension limits"),
), CircleSchedule)

_COUNT = {"type": "integer", "minimum": 4}
SCHEDULE_TABLE = Section("schedule_table", "d3 tabulated on a regular (r, z) grid, "
                         "interpolated.", (
    _plain("type", {"const": "table"}, "schedule kind", attr=""),
    *(k for axis in ("r", "z") for k in (
        _q(f"{axis}_start", "length", f"first {axis} of the grid", attr=""),
        _q(f"{axis}_stop", "length", f"last {axis} of the grid", attr="",
           rule=f"greater than {axis}_start"),
        _plain(f"{axis}_count", _COUNT, f"number of {axis} grid points, an integer (not 4.0)",
               attr="", rule="at least 4"))),
    _plain("d3_m", {"type": "array", "minItems": 4, "items": {
        "type": "array", "minItems": 4, "items": {"type": "number"}}},
        "d3 [m] on the grid: r_count rows of z_count numbers (r index first)", attr="values",
        rule="within the extension limits"),
), TableSchedule)

CYCLE = Section("cycle", "A named work cycle: the tip through waypoints (r, z) at a commanded "
                "speed.", (
    _plain("name", {"type": "string"}, "cycle name", rule="unique among the cycles"),
    _q("speed", "speed", "commanded tip speed", sign="positive"),
    _q("waypoints", "length", "tip waypoints [r, z], at least two", shape="points",
       rule="consecutive ones at least 1 mm apart, each reachable within the joint limits"),
    _q("slew", "angle", "slew angle at each waypoint", shape="list",
       rule="one per waypoint, within the slew limits"),
), Cycle)

#: The control section's braking choices (ControlSpec.braking).
BRAKING = ("predicted", "measured")

CONTROL = Section("control", "Controller settings.", (
    _q("tracking_gain", "gain", "k in ḋ3 = f ṙ + g ż + k (d3_schedule − d3)",
       sign="nonnegative"),
    _q("tracking_share", "fraction", "the tracking speed is limited to this × the commanded tip "
       "speed (zero with the joystick released)", sign="nonnegative"),
    _q("dead_band", "fraction", "joystick dead band, fraction of full deflection",
       sign="nonnegative", below=(1.0, False, "must be below 1 (100 %)")),
    _q("expo", "fraction", "joystick curve (1 − e) x + e x³ (0 = linear)", sign="nonnegative",
       below=(1.0, True, "must be at most 1 (100 %)")),
    _q("tip_accel", "accel", "ramp of the commanded tip velocity: acceleration limit",
       sign="positive"),
    _q("tip_jerk", "jerk", "ramp of the commanded tip velocity: jerk limit", sign="positive"),
    _q("tip_decel", "accel", "ramp of the commanded tip velocity: deceleration limit while the "
       "commanded speed falls (none: the command drops at once and the joints stop at their "
       "own deceleration limits)", sign="positive"),
    _plain("braking", {"enum": list(BRAKING)}, "`predicted`: brake ahead of the limits on the "
           "position the valve model (the joints' valve_* fields) predicts, and compensate the "
           "valve dead band; `measured`: brake on the measured position, speeds sent as they "
           "are (the law before the valve model)", optional=True, doc_default="predicted"),
), ControlSpec, write_defaults=True)

DISPLACEMENT = Section("displacement", "Oil volume of one joint's actuator per unit motion, "
                       "each direction.", (
    _q("pos", "joint.volume", "volume per motion in the positive direction", sign="nonnegative"),
    _q("neg", "joint.volume", "volume per motion in the negative direction", sign="nonnegative"),
), Displacement, label="displacement.")

HYDRAULICS = Section("hydraulics", "One pump feeds all functions: the actuators' flows add up "
                     "to at most the pump flow.", (
    _q("pump_flow", "flow", "pump flow", sign="positive"),
    _plain("displacement", {"type": "object"}, "per joint (slew, boom, jib, extension): "
           "pos_<volume>, neg_<volume>", optional=True,
           rule="every planar joint needs one; boom and jib may take it from their cylinder"),
), HydraulicsSpec)

HANGING_LOAD = Section("hanging_load", "A load hanging from the tip (rope or free-swinging "
                       "rotator): the simulator's plant swings it as a pendulum and the "
                       "scenario battery measures the sway left after a stop.", (
    _q("length", "length", "pendulum length, from the tip's pivot to the load's centre of mass",
       sign="positive"),
    _q("mass", "mass", "the load's mass with its tool", sign="nonnegative"),
), HangingLoad)

#: A factor or margin (a plain number, 1 .. 100).
FACTOR = {"type": "number", "minimum": 1, "maximum": 100}
#: Bounds of a plain factor key (inclusive).
FACTOR_RANGE = (1.0, 100.0)

CHART_POINT = Section("chart_point", "One point of the rated load chart: the payload the crane "
                      "must lift at a reach (or the gross lifting moment), in a slew sector.", (
    _q("reach", "length", "the tip's distance from the slew axis (radius r in the arm's plane)",
       sign="positive"),
    _q("payload", "mass", "rated payload at that reach (without the tool)", sign="nonnegative",
       optional=True, doc_default="one of two forms"),
    _q("moment", "moment", "rated gross lifting moment (payload + tool) × reach, instead of "
       "the payload", sign="positive", optional=True, doc_default="one of two forms",
       rule="at least tool × reach"),
    _q("sector", "angle", "slew angles [from, to] the point holds for", shape="list",
       doc_default="every slew angle", rule="two angles, from < to, within the slew limits"),
), ChartPoint)

STABILITY = Section("stability", "The vehicle the crane stands on, in its horizontal frame "
                    "(x forward, y to the left) [m].", (
    _q("vehicle_mass", "mass", "everything that does not move with the arm: carrier, crane "
       "base and column, counterweight", sign="positive"),
    _q("vehicle_com", "length", "that mass's centre [x, y]", shape="point"),
    _q("supports", "length", "ground contacts of the wheels or outriggers [[x, y], ...]; their "
       "convex hull is the support polygon", shape="points",
       rule="at least three, not on one line"),
    _q("slew_axis", "length", "the slew axis [x, y]", shape="point", doc_default="[0, 0]"),
    _q("slew_zero", "angle", "the arm's heading in the vehicle frame at slew angle 0 (from x "
       "towards y)"),
    _plain("margin", FACTOR, "least ratio of stabilising to tipping moment about any edge of "
           "the support polygon (boomtool's default; EN 12999 prescribes its own test loads)"),
), StabilitySpec)

LINK_SECTION = Section("link_section", "A link's cross-section at its root (where its cylinder's "
                       "rod end sits).", (
    _q("section_modulus", "section_modulus", "elastic section modulus about the bending axis",
       sign="positive"),
    _q("yield_strength", "pressure", "yield strength of the steel", sign="positive",
       unit="mpa"),
), LinkSection)

STRUCTURE = Section("structure", "Root sections of the boom and the jib for the bending check "
                    "(either or both).", (
    _plain("boom", {"type": "object"}, "the boom's root section", attr="", optional=True),
    _plain("jib", {"type": "object"}, "the jib's root section", attr="", optional=True),
    _plain("safety_factor", FACTOR, "safety factor on yield (boomtool's default)"),
), StructureSpec)

CYLINDER_STROKE = Section("cylinder_stroke", "A cylinder's stroke and closed length.", (
    _q("stroke", "length", "stroke", sign="positive", unit="mm"),
    _q("closed_length", "length", "pin-to-pin length fully retracted", sign="positive",
       unit="mm"),
), CylinderStroke)

CYLINDERS = Section("cylinders", "Stroke data of the boom and jib cylinders; without it "
                    "boomtool judges a single-stage cylinder with the dead length below.", (
    _plain("boom", {"type": "object"}, "the boom cylinder's stroke", attr="", optional=True),
    _plain("jib", {"type": "object"}, "the jib cylinder's stroke", attr="", optional=True),
    _q("dead_length", "length", "closed length a single-stage cylinder needs beyond its stroke "
       "(piston, guide, pin eyes; boomtool's default)", sign="nonnegative"),
), CylindersSpec)

REQUIREMENTS = Section("requirements", "What the crane's data sheet promises: the rated load "
                       "chart, the dynamic factor, stability, structure and cylinder strokes "
                       "(gates rated_load, pressure_margin, stability, structure, stroke).", (
    _plain("load_chart", {"type": "array"}, "rated loads: a list of chart points",
           optional=True, doc_default="none"),
    _q("height_band", "length", "tip heights [low, high] at which every chart point must be "
       "lifted", shape="list", doc_default="the boom pivot's height",
       rule="two heights, low < high"),
    _plain("dynamic_factor", FACTOR, "multiplies the hoisted load's (payload and tool) weight "
           "and inertia in every check (boomtool's default; EN 12999 derives it from the "
           "hoisting class)"),
    _plain("stability", {"type": "object"}, "the vehicle and its supports", optional=True),
    _plain("structure", {"type": "object"}, "root sections of boom and jib", optional=True),
    _plain("cylinders", {"type": "object"}, "stroke data of the cylinders", optional=True,
           doc_default="single-stage cylinders, the default dead length"),
), RequirementsSpec)

TOP = Section("top", "A boomtool spec.", (
    _plain("boomtool_spec", {"const": FORMAT_VERSION}, f"format version; must be "
           f"{FORMAT_VERSION}", optional=True, doc_default=str(FORMAT_VERSION)),
    _plain("metadata", {"type": "object"}, "names and notes"),
    _plain("geometry", {"type": "object"}, "link lengths, or urdf: pointing to a URDF"),
    _plain("joints", {"type": "object"}, "the four joints", optional=True,
           doc_default="yes, unless geometry.urdf"),
    _plain("lift", {"type": "object"}, "lifting-capacity data", optional=True),
    _plain("schedule", {"type": "object"}, "the d3 schedule", optional=True),
    _plain("cycles", {"type": "array"}, "list of work cycles", optional=True),
    _plain("control", {"type": "object"}, "controller settings", optional=True),
    _plain("hydraulics", {"type": "object"}, "the shared pump's flow limit", optional=True),
    _plain("hanging_load", {"type": "object"}, "a load swinging below the tip (simulator "
           "plant)", optional=True),
    _plain("requirements", {"type": "object"}, "what the data sheet promises: rated loads, "
           "stability, structure, strokes", optional=True),
))

SECTIONS: dict[str, Section] = {s.name: s for s in (
    TOP, METADATA, GEOMETRY, JOINT, LIFT, CYLINDER, TORQUE_CURVE, LINK, SCHEDULE_CIRCLES,
    CIRCLE_ZONE, SCHEDULE_TABLE, CYCLE, CONTROL, HYDRAULICS, DISPLACEMENT, HANGING_LOAD,
    REQUIREMENTS, CHART_POINT, STABILITY, STRUCTURE, LINK_SECTION, CYLINDERS, CYLINDER_STROKE)}
