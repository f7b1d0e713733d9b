"""The integer-only control step of the int16 variant (``<prefix>_step.c``/``.h``).

Every signal of the step is a signed integer with 24 fractional bits (Q7.24 in the int32
interface, int64 with the same scaling inside), trigonometry is a quarter-wave sine table with
a second-order correction, square roots are bit-by-bit, and the schedule is read from the int16
d3 table by a division-free index search (multiply-shift, or a shift with ``--pow2-spacing``).
The step is :func:`boomtool.core.control.control_step` in exact mode with the step memory, without
the pump limit and the tip ramp (see :func:`check_supported` and docs/export.md); with the
geometry's offsets (the general P law) and deceleration limits where the spec has them.

This module builds the template context (all constants as integer literals), the Python
reference the C is compared with (the float64 step on the dequantised int16 d3 table) and the
stated error bound.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import cast

import numpy as np

from boomtool.core import control
from boomtool.core.control import BRAKING_MARGIN, OFF_LINE_WEIGHT, ON_LINE_SCALE, Controller
from boomtool.core.errors import ExportError
from boomtool.core.schedule import Schedule
from boomtool.core.spec import GEOMETRY_OFFSETS, JOINT_NAMES, BoomSpec
from boomtool.core.tables import FixedTables, ScheduleTables, TableTwinSchedule, grid_in_mm

#: fractional bits of every signal (Q7.24 in int32): LSB 2^-24 ≈ 5.96e-8 [rad, m, rad/s, m/s]
FRAC = 24
ONE = 1 << FRAC
LSB = 1.0 / ONE
#: the control period the step is generated for [s] (accel steps, braking speeds)
DT = 1e-3
#: input ranges the integer arithmetic is proved for; beyond them the step stops
#: (INPUT_INVALID): |theta1|, |theta2| [rad], d2 + d3 [m], |command| [m/s, rad/s]
ANGLE_MAX = 8.0
REACH_MAX = 32.0
CMD_MAX = 4.0
#: largest |geometry offset| the integer products are proved for [m] (the tip's distance
#: along the jib, d2 + d3 + tool_along, then stays below REACH_MAX + OFFSET_MAX = 36 m)
OFFSET_MAX = 4.0
#: intervals of the quarter-wave sine table (Q30 entries sin(k pi / 1024), k = 0..512)
SIN_INTERVALS = 512
#: stated bound of |fixed − float64 step| per joint, as a fraction of the joint's speed limit,
#: away from the step's decision boundaries (see docs/export.md "Fixed-point control step")
STEP_BOUND = 2e-4


def check_supported(spec: BoomSpec) -> None:
    """ExportError for what the integer step does not implement and would silently change
    (the tip ramp, ``control.tip_accel`` / ``tip_jerk`` / ``tip_decel``) and for constants
    beyond the ranges its integer arithmetic is proved for (limits, lengths, offsets)."""
    for key in ("tip_accel", "tip_jerk", "tip_decel"):
        if getattr(spec.control, key) is not None:
            raise ExportError(f"{spec.name}: control.{key} is set: the fixed-point control "
                              "step (--fixed int16) has no tip ramp; ramp the command before "
                              "the step, or export the float32 step")
    for offset in GEOMETRY_OFFSETS:
        value = getattr(spec.geometry, offset)
        if not abs(value) <= OFFSET_MAX:
            raise ExportError(f"{spec.name}: geometry.{offset}_m = {value:g} m: beyond the "
                              f"fixed-point step's offset range (|offset| <= {OFFSET_MAX:g} m)")
    for name in JOINT_NAMES:
        j = spec.joints[name]
        for what, limit in (("accel", j.accel_max), ("decel", j.decel_max)):
            if limit is not None and raw_down(limit * DT) < 16:
                raise ExportError(f"{spec.name}: joints.{name}.{what} = {limit:g}: below the "
                                  "fixed-point step's resolution (its step per 1 ms call must "
                                  "be at least 16 LSB of Q7.24, i.e. >= 1e-3 per s²)")
        for what, value in (("lower", j.lower), ("upper", j.upper)):
            if not abs(value) < 64.0:
                raise ExportError(f"{spec.name}: joints.{name}.{what} = {value}: beyond the "
                                  "fixed-point step's Q7.24 range (|x| < 64)")
    if not 0.0 < spec.geometry.boom_length <= 16.0:
        raise ExportError(f"{spec.name}: geometry.boom_length = {spec.geometry.boom_length} m: "
                          "the fixed-point step's products are proved for at most 16 m")
    if not spec.geometry.jib_length + spec.joints["extension"].upper < REACH_MAX:
        raise ExportError(f"{spec.name}: geometry.jib_length + joints.extension.upper is beyond "
                          f"the fixed-point step's reach range ({REACH_MAX} m)")


def raw(value: float) -> int:
    """round(value · 2^24) (ties away from 0), the Q24 integer of ``value``."""
    return int(math.copysign(math.floor(abs(value) * ONE + 0.5), value))


def raw_down(value: float) -> int:
    """The Q24 integer at or below |value| (towards 0): limits never grow by rounding."""
    return int(math.copysign(math.floor(abs(value) * ONE), value))


def fixed_twin_tables(tables: ScheduleTables, fixed: FixedTables) -> ScheduleTables:
    """The tables as the integer step reads them: d3 = the int16 nodes × LSB, clip range the
    int16 clip range × LSB (float64)."""
    lsb = fixed.formats["d3"].lsb
    lo, hi = fixed.d3_clip_raw
    return replace(tables, d3=fixed.raw["d3"].astype(float) * lsb, d3_range=(lo * lsb, hi * lsb))


def integer_limits(ctrl: Controller) -> Controller:
    """``ctrl`` with the acceleration and deceleration limits the integer step compiles in:
    a·dt and b·dt rounded down to Q24 (so never faster than the spec's), i.e. each limit
    lowered by less than 2^-24 / dt (6e-5 rad/s² or m/s² at 1 ms). With memory, a rounded
    step would otherwise add up: up to one LSB per step along a ramp."""
    def lowered(value: float) -> float:
        return raw_down(value * ctrl.dt) * LSB / ctrl.dt if math.isfinite(value) else value

    return replace(ctrl, accel=cast(tuple[float, float, float, float],
                                    tuple(lowered(a) for a in ctrl.accel)),
                   decel=cast(tuple[float, float, float, float],
                              tuple(lowered(b) for b in ctrl.decel)))


def reference_controller(spec: BoomSpec, tables: ScheduleTables,
                         fixed: FixedTables) -> Controller:
    """The Python step the integer C is verified against: exact saturation, no pump, at DT,
    on the integer step's own constants: the dequantised int16 d3 table
    (:func:`fixed_twin_tables`) and the compiled acceleration limits (:func:`integer_limits`)."""
    schedule = cast(Schedule, TableTwinSchedule(fixed_twin_tables(tables, fixed)))
    return integer_limits(Controller.from_spec(spec, schedule, "exact", use_pump=False, dt=DT))


def _sin_table() -> list[int]:
    return [round(math.sin(k * math.pi / (2 * SIN_INTERVALS)) * 2**30)
            for k in range(SIN_INTERVALS + 1)]


def _axis(start_mm: int, step_mm: int, count: int, pow2: bool) -> dict:
    """Index-search constants along one axis in units of 2^-16 mm: exact multiply-shift
    (u·mul) >> 48 plus one correction, weight (e·wmul) >> 32 in Q20; pow2: shifts."""
    span = step_mm * (count - 1)
    shift = step_mm.bit_length() - 1 if pow2 else None
    if shift is not None and (1 << shift) != step_mm:
        raise ExportError("--pow2-spacing: the grid's steps are not powers of two mm")
    return {"x0": start_mm * 65536, "span": span * 65536, "step": step_mm * 65536,
            "count": count, "mul": (1 << 32) // step_mm, "wmul": ((1 << 36) + step_mm // 2)
            // step_mm, "shift": None if shift is None else shift + 16, "wshift": shift}


def _grad_const(frac: int, step_mm: int) -> tuple[int, int]:
    """(K, S): Q24 gradient = (Δv · K) >> S for Δv in table LSB × 2^20 across one step."""
    value = 1000.0 * 2.0 ** (4 - frac) / step_mm  # Q24 per (LSB·2^20) per step
    s = 40
    while s > 0 and value * 2**s >= 2**23:
        s -= 1
    return round(value * 2**s), s


def step_context(spec: BoomSpec, tables: ScheduleTables, fixed: FixedTables,
                 pow2: bool) -> dict:
    """Template context of ``c/boom_fixed_step.*.j2``: every constant as an integer."""
    check_supported(spec)
    given = Controller.from_spec(spec, cast(Schedule, TableTwinSchedule(tables)), "exact",
                                 use_pump=False, dt=DT)
    ctrl = integer_limits(given)  # the braking reach at the compiled limits
    joints = [spec.joints[n] for n in JOINT_NAMES]
    r0, hr, z0, hz = grid_in_mm(tables)
    frac = fixed.formats["d3"].frac_bits
    kr, sr = _grad_const(frac, hr)
    kz, sz = _grad_const(frac, hz)
    clip = tuple(v * 2 ** (FRAC - frac) for v in fixed.d3_clip_raw)
    accel_on = [math.isfinite(a) for a in given.accel]
    step = [raw_down(a * DT) if on else 0 for a, on in zip(given.accel, accel_on, strict=True)]
    brake = [raw_down(b * DT) if on else 0
             for b, on in zip(given.decel_limits, accel_on, strict=True)]
    # the braking curve's step: b dt, or min(a, b) dt with a valve model (braking_decel)
    box = [raw_down(b * DT) if on else 0
           for b, on in zip(given.braking_decel, accel_on, strict=True)]
    unit = [round(b * DT * 2.0**24) for b in box]  # b dt^2 in Q48 of the compiled b dt
    geo = spec.geometry
    reach_lo = [raw(lo) for lo, _ in ctrl.braking_reach]
    reach_hi = [raw(hi) for _, hi in ctrl.braking_reach]

    def row(values: list[int]) -> str:
        return ", ".join(str(v) for v in values)

    return {
        "fx": {
            "frac": FRAC, "one": ONE, "dt_ms": DT * 1000.0,
            # the on-line fallback's s range and the least-squares weight (control.saturate)
            "on_line_scale": f"{raw(ON_LINE_SCALE)}LL",
            # the valve model (control.advance_valves) and the dead-band jump
            "valve": given.valve_model, "dead_band": any(given.valve_dead_band),
            "valve_lag": row([raw(v) for v in given.valve_lag]),
            "valve_delay": row([raw(v) for v in given.valve_delay]),
            "inv_delay_dt": row([raw(1.0 / (v + DT)) for v in given.valve_delay]),
            "inv_lag_dt": row([raw(1.0 / (v + DT)) for v in given.valve_lag]),
            "window": row([raw(w) for w in given.reversal_window]),
            "box_step": row(box), "dt_q": f"{raw(DT)}LL",
            "margin_less_one": f"{raw(BRAKING_MARGIN - 1.0)}LL",
            "dead_band_q": row([raw(b) for b in given.valve_dead_band]),
            # a measured position beyond these is a sensor fault (Controller.sensor_window;
            # inside: the Python step's window, rounded inwards)
            "sensor_lo": row([math.ceil(lo * ONE) for lo, _ in given.sensor_window]),
            "sensor_hi": row([math.floor(hi * ONE) for _, hi in given.sensor_window]),
            "off_line_weight": f"{int(OFF_LINE_WEIGHT)}LL",
            "d0": raw(spec.geometry.column_height), "d1": raw(spec.geometry.boom_length),
            "d2": raw(spec.geometry.jib_length),
            "lower": row([raw(j.lower) for j in joints]),
            "upper": row([raw(j.upper) for j in joints]),
            "speed_pos": row([raw_down(j.speed_pos) for j in joints]),
            "speed_neg": row([raw_down(j.speed_neg) for j in joints]),
            "braking": row([raw(j.braking_zone) for j in joints]),
            "accel_on": row([1 if on else 0 for on in accel_on]),
            "accel_step": row(step), "accel_unit": row(unit),
            # decel != accel somewhere: the braking side's steps b dt (else accel_step)
            "decel": brake != step, "brake_step": row(brake),
            # offsets: the general P law (else the zero-offset closed form, unchanged)
            "offsets": geo.has_offsets, "pivot": raw(geo.pivot_offset),
            "jib_joint_offset": raw(geo.jib_joint_offset),
            "tip_normal": raw(geo.extension_offset + geo.tool_normal),
            "tool_along": raw(geo.tool_along), "lateral": raw(geo.lateral_offset),
            "b_len": raw(math.hypot(geo.boom_length, geo.jib_joint_offset)),
            "reach_lo": row(reach_lo), "reach_hi": row(reach_hi),
            "inv_dt_q8": round(256.0 / DT),
            "gain": raw(spec.control.tracking_gain), "share": raw(spec.control.tracking_share),
            "share2_lo": math.floor(spec.control.tracking_share**2 * 65536 * 0.99),
            "singular_sin": round(control.SINGULAR_SIN * 2**30),
            "creep": raw(control.CREEP), "min_reach": raw(control.MIN_REACH),
            "angle_max": raw(ANGLE_MAX), "reach_max": raw(REACH_MAX), "cmd_max": raw(CMD_MAX),
            "turn": round(2.0**36 / (2.0 * math.pi)),
            "half_pi_q30": round(math.pi / 2.0 * 2**30),
            "sin_table": _rows(_sin_table()), "sin_n": SIN_INTERVALS,
            "ax_r": _axis(r0, hr, tables.r.count, pow2), "ax_z": _axis(z0, hz, tables.z.count,
                                                                      pow2),
            "d3_shift": 16 + frac, "kr": kr, "sr": sr, "kz": kz, "sz": sz,
            "clip_lo": clip[0], "clip_hi": clip[1], "d3_format": fixed.formats["d3"].name,
            "pump_left_out": spec.hydraulics is not None,
            "bound": STEP_BOUND, "lsb": LSB, "pow2": pow2,
        },
    }


def _rows(values: list[int], per_line: int = 6) -> list[str]:
    out = []
    for i in range(0, len(values), per_line):
        chunk = ", ".join(str(v) for v in values[i:i + per_line])
        out.append(chunk + ("," if i + per_line < len(values) else ""))
    return out


def to_raw_array(values: np.ndarray) -> np.ndarray:
    """Q24 integers of an array (round to nearest)."""
    return np.round(np.asarray(values, dtype=float) * ONE).astype(np.int64)
