"""The control step's constants for the generated steps, as numbers: one source that the C
(:mod:`boomtool.adapters.export.c_code`) and the Structured Text
(:mod:`boomtool.adapters.export.st`) print in their own literals, so both steps carry the same
binary32 values. The joint limits, speeds, ramps and gains are calibratables (the data file, the
ST's VAR_INPUTs: :mod:`boomtool.adapters.export.calibration`), not constants.

"No limit" is infinity in the core (as ruckig and toppra write it) and 0 in the C, the ST and
the A2L (a calibratable of 0 switches the limit off): :func:`export_limit` converts, in one
place.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from boomtool.core import control
from boomtool.core.hydraulics import CylinderGeometry
from boomtool.core.spec import BoomSpec
from boomtool.core.tables import ScheduleTables

#: What the exported steps and the A2L read as "no limit" (the core's infinity).
NO_LIMIT = 0.0

#: A constant: a number, a per-joint tuple, a switch, or None (left out of the code).
Constant = float | tuple[float, ...] | bool | None


def export_limit(value: float) -> float:
    """A limit for the exports: itself, or :data:`NO_LIMIT` for the core's infinity."""
    return value if math.isfinite(value) else NO_LIMIT


def export_limits(values: Iterable[float]) -> tuple[float, ...]:
    """:func:`export_limit` of each (a per-joint limit)."""
    return tuple(export_limit(v) for v in values)


def step_constants(spec: BoomSpec, tables: ScheduleTables) -> dict[str, Constant]:
    """The step's constants by template key: the grid, the geometry (offsets only when the
    spec has some, so a zero-offset spec's code is the paper boom's closed forms), the law's
    tolerances and margins, the period range and the switches for the ramp, the valve model
    and the dead-band jump."""
    k = control.ControllerConstants.from_spec(spec)
    geo = spec.geometry
    return {
        "r0": tables.r.start, "z0": tables.z.start,
        "inv_hr": 1.0 / tables.r.step, "inv_hz": 1.0 / tables.z.step,
        "d0": k.column_height, "d1": k.boom_length, "d2": k.jib_length,
        "offsets": geo.has_offsets,
        "pivot_offset": geo.pivot_offset, "jib_joint_offset": geo.jib_joint_offset,
        "tip_normal": geo.extension_offset + geo.tool_normal, "tool_along": geo.tool_along,
        "lateral": geo.lateral_offset if geo.lateral_offset != 0.0 else None,
        "singular_sin": control.SINGULAR_SIN, "creep": control.CREEP,
        "min_reach": control.MIN_REACH,
        **control.FLOAT32_TOLERANCES,
        # the tip ramp of control.ramp_command (only with memory; its limits are calibratable)
        "ramp": k.ramp, "jerk": math.isfinite(k.tip_jerk),
        # the valve model (control.advance_valves; only with memory; calibratable) and the
        # dead-band jump (control.valve_commands): emitted only when the spec has them
        "valve": k.valve_model, "braking_margin": control.BRAKING_MARGIN,
        "dead_band": any(k.valve_dead_band),
        "on_line_scale": control.ON_LINE_SCALE,
        "dt_min": control.DT_MIN, "dt_max": control.DT_MAX,
        "range_margin": control.RANGE_MARGIN,
        "off_line_weight": control.OFF_LINE_WEIGHT,
    }


@dataclass(frozen=True)
class PumpConstants:
    """The pump model for the steps: flow [m³/s]; per joint its kind (1: a cylinder's
    geometry a, b, γ0, piston, annulus; 0: fixed displacements pos, neg, then zeros)."""

    flow: float
    kinds: tuple[int, ...]
    rows: tuple[tuple[float, float, float, float, float], ...]


def pump_constants(spec: BoomSpec) -> PumpConstants | None:
    """The spec's pump model (None without hydraulics)."""
    model = control.PumpModel.from_spec(spec)
    if model is None:
        return None
    kinds, rows = [], []
    for entry in model.joints:
        if isinstance(entry, CylinderGeometry):
            kinds.append(1)
            rows.append((entry.a, entry.b, entry.gamma0, entry.piston, entry.annulus))
        else:
            kinds.append(0)
            rows.append((entry.pos, entry.neg, 0.0, 0.0, 0.0))
    return PumpConstants(model.flow, tuple(kinds), tuple(rows))


#: The law's switches (``OPT.x`` in boomtool/core/control/step.law) by step-constant key.
_SWITCHES = ("offsets", "valve", "dead_band", "ramp", "jerk")


def law_options(spec: BoomSpec, tables: ScheduleTables) -> dict[str, bool]:
    """The switches of the law for ``spec``: which parts the printed steps carry."""
    constants = step_constants(spec, tables)
    options = {key: bool(constants[key]) for key in _SWITCHES}
    options["lateral"] = constants["lateral"] is not None
    options["pump"] = pump_constants(spec) is not None
    return options
