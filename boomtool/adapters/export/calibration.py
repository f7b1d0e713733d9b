"""The calibratable constants of the C export and the joint conventions it states.

Every constant a machine engineer tunes (speed limits, braking zones, position limits, the d3
tracking gain, the pump flow, the sensor signs and zero offsets) is one ``const`` object with
external linkage in ``<prefix>_data.c`` (the calibration segment, next to the tables), declared
``extern`` in the header, read by the step at run time, and described in the A2L as a
CHARACTERISTIC (one VALUE per joint element, with the joint's own unit).

Sensor convention (one rule for every joint): ``q = sign * reading + offset`` with the spec's
``reading_sign`` and ``zero_offset`` as defaults (the spec's convention: ``position =
reading_sign * reading + zero_offset``; the URDF reader sets both from a URDF's axis and zero).
Speeds go back to the actuator's sense as ``v_actuator = sign * v``. Both are calibratable, so an
encoder that counts the other way is fixed on the machine without regenerating.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from boomtool.adapters.export.step_constants import export_limits
from boomtool.core.control import ControllerConstants
from boomtool.core.spec import GEOMETRY_OFFSETS, JOINT_NAMES, BoomSpec
from boomtool.core.tables import ScheduleTables
from boomtool.core.valves import CURVE_POINTS, MIN_FRACTION, ValveModel

#: What zero and the positive direction of each joint mean (boomtool's convention).
JOINT_CONVENTIONS = {
    "slew": ("theta0", "rad", "the spec's slew zero (x axis of the crane frame)",
             "counter-clockwise seen from above (right hand about +z)"),
    "boom": ("theta1", "rad", "main boom pointing straight up (from the vertical)",
             "boom lowers towards and below the horizontal (tip moves out)"),
    "jib": ("theta2", "rad", "jib in line with the main boom (relative angle)",
            "jib folds down/in, the same sense as theta1 (jib from vertical = theta1 + theta2)"),
    "extension": ("d3", "m", "extension fully retracted (jib length d2 to the tip)",
                  "extension slides out"),
}


@dataclass(frozen=True)
class CalParam:
    """One calibratable C object: ``const float <prefix>_<name>[count]`` (count 0: a scalar).

    values: SI values, one per element; units: per element, the physical unit the A2L shows
    (``deg``-based units are converted from rad by the A2L's COMPU_METHOD); limits: per element
    (lower, upper) in SI; element_names: A2L name suffix per element; text: description."""

    name: str
    values: tuple[float, ...]
    units: tuple[str, ...]
    limits: tuple[tuple[float, float], ...]
    element_names: tuple[str, ...]
    text: str
    scalar: bool = False

    @property
    def count(self) -> int:
        return len(self.values)


def _per_joint(spec: BoomSpec, name: str, text: str, values, unit_of, limits) -> CalParam:
    joints = [spec.joints[n] for n in JOINT_NAMES]
    return CalParam(name, tuple(float(v) for v in values),
                    tuple(unit_of(j) for j in joints), tuple(limits(j) for j in joints),
                    JOINT_NAMES, text)


def _angle(j) -> bool:
    return j.kind == "revolute"


def calibration_params(spec: BoomSpec, pump_flow: float | None) -> list[CalParam]:
    """The calibratable constants of the float C export, in file order (values from
    :class:`boomtool.core.control.ControllerConstants`)."""
    joints = [spec.joints[n] for n in JOINT_NAMES]
    k = ControllerConstants.from_spec(spec)

    def speed_unit(j):
        return "deg/s" if _angle(j) else "m/s"

    def pos_unit(j):
        return "deg" if _angle(j) else "m"

    def speed_limits(j):
        return (0.0, 3.0 * max(j.speed_pos, j.speed_neg))

    def accel_unit(j):
        return "deg/s^2" if _angle(j) else "m/s^2"

    def accel_limits(j):
        return (0.0, 3.0 * max(j.accel_max or 0.0, j.decel or 0.0) + 1.0)

    def range_limits(j):  # a calibration may narrow the spec's range (float32 margin)
        margin = 1e-6 * (j.upper - j.lower) + 1e-9
        return (j.lower - margin, j.upper + margin)

    def zone_limits(j):
        return (0.0, 0.5 * (j.upper - j.lower))

    def offset_limits(j):
        return (-2.0 * math.pi, 2.0 * math.pi) if _angle(j) else (-10.0, 10.0)

    out = [
        _per_joint(spec, "speed_pos", "largest speed in the positive direction",
                   k.speed_pos, speed_unit, speed_limits),
        _per_joint(spec, "speed_neg", "largest speed in the negative direction (> 0)",
                   k.speed_neg, speed_unit, speed_limits),
        _per_joint(spec, "accel", "largest speed change per second, both directions (0: no "
                   "acceleration limit)", export_limits(k.accel),
                   accel_unit, accel_limits),
        _per_joint(spec, "decel", "largest speed decrease per second (ramp-down, braking "
                   "before the limits; 0: the same as accel)",
                   export_limits(k.decel), accel_unit, accel_limits),
        _per_joint(spec, "braking", "braking zone: width before a limit where the speed "
                   "limit tapers to 0", k.braking_zone, pos_unit, zone_limits),
        _per_joint(spec, "lower", "software lower position limit (model convention)",
                   k.lower, pos_unit, range_limits),
        _per_joint(spec, "upper", "software upper position limit (model convention)",
                   k.upper, pos_unit, range_limits),
        _per_joint(spec, "sensor_sign", "sensor sign: q = sign * reading + offset (+1 or -1)",
                   [float(j.reading_sign) for j in joints], lambda j: "1",
                   lambda j: (-1.0, 1.0)),
        _per_joint(spec, "sensor_offset", "sensor zero offset: q at reading 0",
                   [j.zero_offset for j in joints], pos_unit, offset_limits),
        CalParam("gain", (k.tracking_gain,), ("1/s",), ((0.0, 100.0),),
                 ("",), "d3 tracking gain k [1/s]: needs k * call period <= 0.2", scalar=True),
        CalParam("share", (k.tracking_share,), ("1",), ((0.0, 10.0),),
                 ("",), "d3 tracking speed cap per unit of commanded tip speed [1]",
                 scalar=True),
    ]
    out += _shaping_params(spec)
    if k.valve_model:
        out += [_per_joint(spec, "valve_lag", "valve model: lag time constant (braking ahead "
                           "of the limits on the predicted position)", k.valve_lag,
                           lambda j: "s", lambda j: (0.0, 1.0)),
                _per_joint(spec, "valve_delay", "valve model: transport delay", k.valve_delay,
                           lambda j: "s", lambda j: (0.0, 1.0))]
    if any(k.valve_dead_band):
        out.append(_per_joint(spec, "valve_dead_band", "valve dead band, share of the speed "
                              "limit that the valve command jumps", k.valve_dead_band,
                              lambda j: "1", lambda j: (0.0, 0.5)))
    if pump_flow is not None:
        out.append(CalParam("pump_flow", (float(pump_flow),), ("L/min",),
                            ((0.0, 3.0 * float(pump_flow)),), ("",),
                            "pump flow shared by all functions", scalar=True))
        valves = ValveModel.from_spec(spec)
        for direction in ("pos", "neg"):
            rated = getattr(valves, f"rated_{direction}")
            out.append(CalParam(f"valve_rated_{direction}", tuple(rated), ("L/min",) * 4,
                                tuple((0.0, 3.0 * max(rated)) for _ in rated), JOINT_NAMES,
                                f"valve section: rated flow, {direction} direction (the flow "
                                f"at the speed limit)"))
    return out


def _shaping_params(spec: BoomSpec) -> list[CalParam]:
    """The joystick curve, and the tip ramp where the spec has one (the C has it only then)."""
    ctl = spec.control
    out = [CalParam("dead_band", (float(ctl.dead_band),), ("1",), ((0.0, 0.95),), ("",),
                    "joystick dead band: deflection share that commands nothing [1]",
                    scalar=True),
           CalParam("expo", (float(ctl.expo),), ("1",), ((0.0, 1.0),), ("",),
                    "joystick response curve: (1 - expo) x + expo x^3 [1]", scalar=True)]
    if ctl.tip_accel is not None or ctl.tip_jerk is not None or ctl.tip_decel is not None:
        accel = RAMP_NONE if ctl.tip_accel is None else float(ctl.tip_accel)
        out.append(CalParam("tip_accel", (accel,), ("m/s^2",), ((0.0, 3.0 * accel),), ("",),
                            "tip command ramp: largest tip acceleration", scalar=True))
        decel = 0.0 if ctl.tip_decel is None else float(ctl.tip_decel)
        out.append(CalParam("tip_decel", (decel,), ("m/s^2",),
                            ((0.0, 3.0 * max(decel, accel if accel < RAMP_NONE else 1.0)),),
                            ("",), "tip command ramp: largest tip deceleration while the "
                            "commanded speed falls (0: none, the joints stop at their own "
                            "deceleration limits)", scalar=True))
    if ctl.tip_jerk is not None:
        out.append(CalParam("tip_jerk", (float(ctl.tip_jerk),), ("m/s^3",),
                            ((0.0, 3.0 * float(ctl.tip_jerk)),), ("",),
                            "tip command ramp: largest tip jerk", scalar=True))
    return out


#: The tip acceleration the C ramp uses when the spec limits only the jerk [m/s²].
RAMP_NONE = 1e30


@dataclass(frozen=True)
class CalCurve:
    """A calibratable flow curve per joint: ``const float <prefix>_<name>[4][CURVE_POINTS]``,
    the valve command [mA] at flow fractions 0, 1/(n-1), .., 1 of the rated flow."""

    name: str
    rows: tuple[tuple[float, ...], ...]
    text: str


def valve_curves(spec: BoomSpec) -> list[CalCurve]:
    """The valve flow curves (none without hydraulics)."""
    valves = ValveModel.from_spec(spec)
    if valves is None:
        return []
    return [CalCurve(f"valve_curve_{d}", getattr(valves, f"curve_{d}"),
                     f"valve command [mA] vs flow fraction, {d} direction (first point: dead "
                     f"band)") for d in ("pos", "neg")]


def conventions_lines(spec: BoomSpec) -> list[str]:
    """Header comment lines: per joint its symbol, unit, zero, positive direction, the spec's
    zero offset and the limits."""
    lines = []
    for i, name in enumerate(JOINT_NAMES):
        j = spec.joints[name]
        symbol, unit, zero, positive = JOINT_CONVENTIONS[name]
        if unit == "rad":
            offset = f"{j.zero_offset:.9g} rad ({math.degrees(j.zero_offset):.6g} deg)"
            limits = (f"{j.lower:.6g} .. {j.upper:.6g} rad "
                      f"({math.degrees(j.lower):.6g} .. {math.degrees(j.upper):.6g} deg)")
        else:
            offset = f"{j.zero_offset:.9g} m"
            limits = f"{j.lower:.6g} .. {j.upper:.6g} m"
        sign = "" if j.reading_sign == 1 else f"; spec reading sign {j.reading_sign}"
        lines += [f"q[{i}] {name} ({symbol}) [{unit}]: 0 = {zero};",
                  f"    positive = {positive};",
                  f"    limits {limits}; spec zero offset {offset}{sign}"]
    return lines


def cal_segment_bytes(tables: ScheduleTables, params: list[CalParam], entry_bytes: int,
                      epk_bytes: int, curves: list[CalCurve] | tuple = ()) -> int:
    """Bytes the calibration objects of ``<prefix>_data.c`` take, in file order with natural
    (4-byte) alignment: the three tables, the constants, the curves, the EPK string."""
    size = 3 * tables.cells * entry_bytes
    size = (size + 3) // 4 * 4
    size += 4 * sum(p.count for p in params)
    size += 4 * sum(len(c.rows) * len(c.rows[0]) for c in curves)
    return size + epk_bytes


def epk_text(prefix: str, version: str, digest: str, tables: ScheduleTables) -> str:
    """The EPK string: prefix, tool version, spec hash (first 16 hex digits) and grid, so a
    calibration tool refuses data of another build."""
    return f"{prefix} boomtool {version} {digest[:16]} {tables.r.count}x{tables.z.count}"


def cal_context(spec: BoomSpec, tables: ScheduleTables, prefix: str, digest: str,
                version: str, c_float, fixed: bool, pump_flow: float | None) -> dict:
    """Template context for the header and the data file: conventions, geometry, call-period
    rule, the calibratable constants (none for the int16 variant, which has no step) and the
    EPK. ``c_float`` formats a float32 literal."""
    params = [] if fixed else calibration_params(spec, pump_flow)
    cal = []
    for c in params:
        init = ", ".join(c_float(v) for v in c.values)
        cal.append({"name": c.name, "scalar": c.scalar, "count": c.count, "text": c.text,
                    "init": init if c.scalar else "{ " + init + " }"})
    curves = [] if fixed or pump_flow is None else valve_curves(spec)
    curve_ctx = [{"name": c.name, "text": c.text, "points": CURVE_POINTS,
                  "init": "{ " + ", ".join("{ " + ", ".join(c_float(v) for v in row) + " }"
                                           for row in c.rows) + " }"} for c in curves]
    epk = epk_text(prefix, version, digest, tables)
    gain = spec.control.tracking_gain
    g = spec.geometry
    return {
        "conventions": conventions_lines(spec),
        # the spec's reading signs when any is -1 (the header then states the sign defaults)
        "reading_signs": (tuple(str(spec.joints[n].reading_sign) for n in JOINT_NAMES)
                          if any(spec.joints[n].reading_sign != 1 for n in JOINT_NAMES)
                          else ()),
        "geometry": tuple(f"{v:.9g}" for v in (g.column_height, g.boom_length, g.jib_length)),
        # the geometry offsets (issue 14), in the header's tip formula when there are any
        "geometry_offsets": (tuple(f"{getattr(g, n):.9g}" for n in GEOMETRY_OFFSETS)
                             if g.has_offsets else ()),
        "gain": f"{gain:.6g}",
        "period_max_ms": f"{200.0 / gain:.3g}" if gain > 0 else "any",
        "cal": cal, "cal_params": params, "epk": epk, "epk_len": len(epk) + 1,
        "curves": curve_ctx, "cal_curves": curves, "curve_points": CURVE_POINTS,
        "min_fraction": c_float(MIN_FRACTION),
    }
