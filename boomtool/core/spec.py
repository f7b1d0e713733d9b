"""The boom spec: frozen, SI-only description of a 4-DOF knuckle boom.

Joints (paper Fig. 4, eqs. 10-11): ``slew`` θ0 about the vertical axis; ``boom`` θ1 measured from
the vertical; ``jib`` θ2 relative to the main boom (0 = in line); ``extension`` d3 along the jib.
Geometry: column height d0 (main boom joint above the slewing base), main boom length d1, jib
length d2 up to the extension's zero. The tip (TCP) is at the extension's end.

Angles in rad, lengths in m, speeds in rad/s or m/s, forces in N, torques in N·m, pressures in Pa.
Built by :mod:`boomtool.adapters.io.mapping` (from YAML or URDF); nothing here reads files.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

JOINT_NAMES: tuple[str, ...] = ("slew", "boom", "jib", "extension")
PLANAR_JOINTS: tuple[str, ...] = ("boom", "jib", "extension")
JointKind = Literal["revolute", "prismatic"]


@dataclass(frozen=True)
class JointSpec:
    """Limits of one joint.

    lower, upper: software position limits [rad] or [m].
    speed_pos, speed_neg: largest speed in the positive / negative direction, both > 0
        [rad/s] or [m/s] (hydraulic cylinders extend and retract at different speeds).
    accel_max: optional acceleration limit [rad/s²] or [m/s²]: how fast |speed| may grow.
    decel_max: optional deceleration limit [rad/s²] or [m/s²]: how fast |speed| may shrink
        (valve controllers' ramp-down, often shorter than the ramp-up); None = accel_max.
        Only given together with accel_max. The braking distance near a limit uses it.
    braking_zone: width before each position limit in which the speed limit tapers to zero
        [rad] or [m]; 0 disables the taper.
    zero_offset: position in boomtool's (the paper's) convention when the joint's own sensor or
        URDF reads 0: ``position = reading_sign * reading + zero_offset`` [rad] or [m].
    reading_sign: +1, or -1 when the sensor's (or the URDF axis's) positive sense is the
        opposite of boomtool's convention [1]; nothing but the sensor interface (URDF, the
        C package's sensor conversion) uses it: positions and limits are in boomtool's sense.
    valve_lag, valve_dead_band, valve_delay: the actuator's response in the simulator's plant
        model: first-order lag time constant [s], dead band as a fraction of the speed limit
        (commands below it give no motion) [1], transport delay [s]; 0 = ideal.
    """

    name: str
    kind: JointKind
    lower: float
    upper: float
    speed_pos: float
    speed_neg: float
    accel_max: float | None = None
    decel_max: float | None = None
    braking_zone: float = 0.0
    zero_offset: float = 0.0
    reading_sign: int = 1
    valve_lag: float = 0.0
    valve_dead_band: float = 0.0
    valve_delay: float = 0.0

    @property
    def symmetric(self) -> bool:
        return self.speed_pos == self.speed_neg

    @property
    def decel(self) -> float | None:
        """The deceleration limit in force: decel_max, else accel_max (None = no limit)."""
        return self.accel_max if self.decel_max is None else self.decel_max


@dataclass(frozen=True)
class Geometry:
    """Link lengths and offsets [m].

    column_height d0: main boom pivot above the slewing base. boom_length d1: along the main
    boom's line from its pivot to the foot of the jib joint. jib_length d2: along the jib's line
    from the jib joint to the extension's zero.

    Offsets of real cranes (all 0 on the paper's idealised boom). A link at direction φ (from the
    vertical, in the arm's r-z plane) has u = (sin φ, cos φ) along it and n = (−cos φ, sin φ)
    normal to it (n points up when the link points horizontally outward):
    pivot_offset: the main boom pivot's horizontal distance from the slewing axis, in the arm's
        plane (r of the pivot).
    lateral_offset: sideways distance of the arm's plane from the slewing axis (perpendicular
        to the plane), positive on the side the tip moves to as θ0 grows: the tip is at
        (x, y) = R(θ0)·(r, lateral_offset); the planar law works in the arm's plane.
    jib_joint_offset: the jib joint's distance from the main boom's line along the boom's n.
    extension_offset: the extension axis's distance from the jib's line along the jib's n.
    tool_along, tool_normal: the tool point (TCP) from the extension's end, along the jib's u
        and n.
    """

    column_height: float
    boom_length: float
    jib_length: float
    pivot_offset: float = 0.0
    lateral_offset: float = 0.0
    jib_joint_offset: float = 0.0
    extension_offset: float = 0.0
    tool_along: float = 0.0
    tool_normal: float = 0.0

    @property
    def has_offsets(self) -> bool:
        """True when any offset is non-zero (the paper's closed forms no longer hold)."""
        return any(getattr(self, name) != 0.0 for name in GEOMETRY_OFFSETS)


GEOMETRY_OFFSETS: tuple[str, ...] = ("pivot_offset", "lateral_offset", "jib_joint_offset",
                                     "extension_offset", "tool_along", "tool_normal")


@dataclass(frozen=True)
class Cylinder:
    """A hydraulic cylinder driving a revolute joint, in the plane of the boom.

    Attachment points are given relative to the joint axis in link frames: ``base`` in the parent
    link's frame, ``rod_end`` in the child link's frame. A link frame at direction angle φ (from
    the vertical, in the r-z plane) has u = (sin φ, cos φ) along the link and v = (cos φ, −sin φ),
    the direction the link end moves as φ grows. Coordinates (u, v) in m.
    bore, rod: piston and rod diameters [m]; relief_pressure [Pa].
    """

    base: tuple[float, float]
    rod_end: tuple[float, float]
    bore: float
    rod: float
    relief_pressure: float


@dataclass(frozen=True)
class TorqueCurve:
    """Tabulated holding torque against joint position.

    position: joint angles [rad], strictly increasing, shape (n,).
    torque_pos: largest torque [N·m] (>= 0) the actuator can exert in the joint's positive
    direction (so it holds a load that would turn the joint negative); torque_neg likewise in
    the negative direction; shape (n,) each, linearly interpolated, held constant outside.
    """

    position: tuple[float, ...]
    torque_pos: tuple[float, ...]
    torque_neg: tuple[float, ...]


@dataclass(frozen=True)
class LinkMass:
    """Mass [kg] of a link and its centre of mass along the link from the link's joint [m].

    For the extension the centre is measured from the jib joint along the jib with d3 = 0; it
    moves out with d3.
    """

    mass: float
    com: float


@dataclass(frozen=True)
class LiftSpec:
    """Data for the static lifting capacity (used by the fit).

    actuators: per revolute planar joint (``boom``, ``jib``) a :class:`Cylinder` or
    :class:`TorqueCurve`. extension_force: holding force of the extension [N].
    links: per link (``boom``, ``jib``, ``extension``) a :class:`LinkMass`.
    tool_mass: rotator and grapple hanging at the tip [kg]. gravity [m/s²].
    """

    actuators: dict[str, Cylinder | TorqueCurve]
    extension_force: float
    links: dict[str, LinkMass]
    tool_mass: float = 0.0
    gravity: float = 9.81


@dataclass(frozen=True)
class Displacement:
    """Oil volume one joint's actuator takes per unit joint motion, in its positive and negative
    direction [m³/rad or m³/m]."""

    pos: float
    neg: float


@dataclass(frozen=True)
class HydraulicsSpec:
    """One pump feeds all functions: the sum of the actuators' flows cannot exceed pump_flow
    [m³/s]. Displacements per joint: given here, or (boom, jib) derived from their cylinders
    in the lift data, position-dependent (see :mod:`boomtool.core.hydraulics`)."""

    pump_flow: float
    displacement: dict[str, Displacement]


@dataclass(frozen=True)
class CircleZone:
    """One zone of the two-circle schedule: centre (r_centre, z_c), band ρ ∈ [rho_min, rho_max]."""

    r_centre: float
    rho_min: float
    rho_max: float


@dataclass(frozen=True)
class CircleSchedule:
    """The paper's two-circle zones (Fig. 6, eqs. 16-19).

    z_c: height of the dividing line [m]. upper is used for z >= z_c, lower for z < z_c.
    Both bands have equal width and end at the same points C and D on z = z_c.
    d3_low, d3_high: extension inside ρ_min and outside ρ_max [m].
    """

    z_c: float
    upper: CircleZone
    lower: CircleZone
    d3_low: float
    d3_high: float
    type: Literal["circles"] = "circles"


@dataclass(frozen=True)
class TableSchedule:
    """d3 on a regular (r, z) grid [m]; values shape (len(r_axis), len(z_axis)), r index first."""

    r_axis: tuple[float, ...]
    z_axis: tuple[float, ...]
    values: tuple[tuple[float, ...], ...]
    type: Literal["table"] = "table"


ScheduleSpec = CircleSchedule | TableSchedule


@dataclass(frozen=True)
class Cycle:
    """A named work cycle: tip waypoints (r, z) [m], optional slew angle per waypoint [rad],
    commanded tip speed [m/s]."""

    name: str
    waypoints: tuple[tuple[float, float], ...]
    speed: float
    slew: tuple[float, ...] | None = None


@dataclass(frozen=True)
class ControlSpec:
    """Controller settings.

    tracking_gain: k [1/s] in ḋ3 = f ṙ + g ż + u, u = k (d3_sched − d3) limited to
        ±tracking_share·|commanded tip speed| (so u = 0 with the joystick released).
    tracking_share: that limit per unit of commanded tip speed [m/s per m/s].
    dead_band: joystick deflection (fraction of full travel, 0 .. <1) that commands nothing.
    expo: response curve, output = (1 − expo)·x + expo·x³ of the deflection x beyond the dead
        band (0 = linear, 1 = cubic).
    tip_accel, tip_jerk: limits of the ramp that the commanded tip velocity follows [m/s², m/s³];
        None = no ramp.
    tip_decel: the ramp's limit while the commanded tip speed falls (slowing down, stopping)
        [m/s²]; None = none: the tip command drops at once and the joints stop at their own
        deceleration limits (the start ramp does not lengthen the stop).
    braking: ``predicted`` (default): the controller carries the joints' valve model (lag,
        delay, dead band): it brakes ahead of the limits on the predicted position (measured +
        what the valves still deliver) and compensates the valve dead band; ``measured``: it
        brakes on the measured position and sends its speeds as they are (the law before
        issue 27, kept for comparison).
    """

    tracking_gain: float = 20.0
    tracking_share: float = 1.0
    dead_band: float = 0.0
    expo: float = 0.0
    tip_accel: float | None = None
    tip_jerk: float | None = None
    tip_decel: float | None = None
    braking: Literal["predicted", "measured"] = "predicted"


@dataclass(frozen=True)
class HangingLoad:
    """A load hanging from the tip on a rope or a free-swinging rotator, for the simulator's
    plant (the residual sway after a stop): pendulum length from the tip's pivot to the load's
    centre of mass [m] and the load's mass [kg] (with the tool)."""

    length: float
    mass: float


@dataclass(frozen=True)
class ChartPoint:
    """One point of the rated load chart: the payload [kg] the crane must lift at ``reach`` [m]
    (the tip's distance from the slew axis in the arm's plane), or instead the gross lifting
    moment ``moment`` [kg·m] ((payload + tool) × reach); ``sector`` (from, to) [rad]: the slew
    angles it holds for, from < to (None: every slew angle)."""

    reach: float
    payload: float | None = None
    moment: float | None = None
    sector: tuple[float, float] | None = None


@dataclass(frozen=True)
class StabilitySpec:
    """The vehicle the crane stands on, in the vehicle's horizontal frame (x, y) [m].

    vehicle_mass [kg], vehicle_com (x, y) [m]: everything that does not move with the arm
    (carrier, crane base, column, counterweight); supports: the wheels' or outriggers' ground
    contacts (x, y) [m], at least three, their convex hull the support polygon; slew_axis
    (x, y) [m]; slew_zero [rad]: the arm's heading in the vehicle frame at θ0 = 0 (from +x
    towards +y); margin [1]: the least ratio of stabilising to tipping moment about any edge.
    """

    vehicle_mass: float
    vehicle_com: tuple[float, float]
    supports: tuple[tuple[float, float], ...]
    slew_axis: tuple[float, float] = (0.0, 0.0)
    slew_zero: float = 0.0
    margin: float = 1.25


@dataclass(frozen=True)
class LinkSection:
    """A link's cross-section at its root: elastic section modulus [m³] about the bending axis
    (horizontal, normal to the arm's plane) and the steel's yield strength [Pa]."""

    section_modulus: float
    yield_strength: float


@dataclass(frozen=True)
class StructureSpec:
    """Root sections of ``boom`` and ``jib`` (:class:`LinkSection`, either or both) and the
    safety factor [1] on yield."""

    sections: dict[str, LinkSection]
    safety_factor: float = 1.5


@dataclass(frozen=True)
class CylinderStroke:
    """A cylinder's stroke and its closed (fully retracted) pin-to-pin length [m]."""

    stroke: float
    closed_length: float


@dataclass(frozen=True)
class CylindersSpec:
    """Stroke data per cylinder-driven joint (``boom``, ``jib``; optional) and, for those
    without, the dead length [m] a single-stage cylinder's closed length needs beyond its
    stroke (piston, guide, pin eyes)."""

    strokes: dict[str, CylinderStroke] = field(default_factory=dict)
    dead_length: float = 0.15


@dataclass(frozen=True)
class RequirementsSpec:
    """What the crane's data sheet promises, judged by the gates rated_load, pressure_margin,
    stability, structure and stroke (:mod:`boomtool.core.rating`).

    load_chart: the rated loads. height_band (low, high) [m]: tip heights at which every chart
    point must be lifted (None: the boom pivot's height only). dynamic_factor [1]: multiplies
    the hoisted load's (payload and tool) weight and inertia in every check.
    """

    load_chart: tuple[ChartPoint, ...] = ()
    height_band: tuple[float, float] | None = None
    dynamic_factor: float = 1.15
    stability: StabilitySpec | None = None
    structure: StructureSpec | None = None
    cylinders: CylindersSpec = field(default_factory=CylindersSpec)


@dataclass(frozen=True)
class Metadata:
    name: str
    manufacturer: str = ""
    variant: str = ""
    notes: str = ""


@dataclass(frozen=True)
class BoomSpec:
    """A whole boom: metadata, geometry, joints, and optional lift data, schedule and cycles."""

    metadata: Metadata
    geometry: Geometry
    joints: dict[str, JointSpec]
    lift: LiftSpec | None = None
    schedule: ScheduleSpec | None = None
    cycles: tuple[Cycle, ...] = ()
    control: ControlSpec = field(default_factory=ControlSpec)
    hydraulics: HydraulicsSpec | None = None
    hanging_load: HangingLoad | None = None
    requirements: RequirementsSpec | None = None

    @property
    def name(self) -> str:
        return self.metadata.name

    def joint(self, name: str) -> JointSpec:
        return self.joints[name]

    def cycle(self, name: str) -> Cycle:
        for c in self.cycles:
            if c.name == name:
                return c
        raise KeyError(name)
