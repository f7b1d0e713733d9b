"""One control step of boom-tip control: the P-matrix law, velocity saturation, limits.

The step is a pure function of (controller constants, joint state, tip-velocity command); the C
export mirrors it line by line. Joint order everywhere: (slew θ0, boom θ1, jib θ2, extension d3).

Redundancy law (paper eqs. 20-27, derived in ``docs/control.md``): with J the 2×3 planar Jacobian
(eq. 15) and (f, g) the schedule's gradient, the particular solution p = P ẋ satisfies J P = I and
P's third row is (f, g). Every joint-speed vector that moves the tip along s·ẋ is
q̇ = s·p + λ·n, n the unit null vector of J. The d3 tracking term (a choice of ours; the paper
leaves it open) asks for λ_pref with (λ_pref·n)₃ = k (d3_schedule − d3), so without saturation
ḋ3 = f ṙ + g ż + k (d3_schedule − d3) and the tip is unaffected.

Saturation modes:

- ``exact``: the largest s ≤ 1 for which some λ keeps every joint inside its speed box, then the
  λ nearest λ_pref. Each joint i gives lo_i ≤ s p_i + λ n_i ≤ hi_i, i.e. a lower and an upper line
  λ ≥ a + b s, λ ≤ a' + b' s; the box contains q̇ = 0, so (s, λ) = (0, 0) is feasible and
  s* = min(1, min over line pairs of their crossing) in closed form.
- ``paper``: eqs. 29-38: saturate the joint with the largest α, re-solve the other two exactly,
  and if one of them is still too fast saturate it too and scale the command by β, solving the
  2×2 system of eq. 34 directly (not eq. 36, which divides by s12). As in the paper, the third
  joint is not re-checked after that, so it can exceed its limit.

Speed boxes are direction-dependent ([−speed_neg, +speed_pos]) and taper linearly to zero in a
braking zone before each position limit (never below ``CREEP`` of the full speed until the limit
is reached, so the limit is reached in finite time); at a limit the box side that would drive
through it is zero (the paper's "mechanical limitations").

Near s2 = 0 (jib stretched or folded) P is unbounded: the step clamps |s2| to ``SINGULAR_SIN``
for the computation, raises the ``singular`` flag and still returns bounded, finite speeds.
"""

from __future__ import annotations

from boomtool.core.control.boxes import (
    _at_limit,
    _blocked,
    _box,
    _braking_distance,
    braking_speed,
    reachable_speeds,
)
from boomtool.core.control.constants import (
    _INF,
    AT_LIMIT,
    BRAKING_MARGIN,
    CREEP,
    DT_MAX,
    DT_MIN,
    FEASIBLE_EPS,
    FLOAT32_TOLERANCES,
    MIN_REACH,
    NULL_EPS,
    OFF_LINE_WEIGHT,
    ON_LINE_SCALE,
    PARALLEL_EPS,
    RANGE_MARGIN,
    SATURATION_MODES,
    SINGULAR_SIN,
    SaturationMode,
)
from boomtool.core.control.controller import (
    Controller,
    ControllerConstants,
    PumpModel,
    _valve_model,
    speed_box,
)
from boomtool.core.control.law import (
    _planar_law,
    _planar_law_offsets,
    cartesian_to_cylindrical,
    jacobian_rows,
    planar_law,
    shape_deflection,
)
from boomtool.core.control.saturation import (
    _FREE_AND_OTHERS,
    _alpha,
    _line_rows,
    _pump_shrink,
    _uniform,
    box_least_squares,
    exact_saturation,
    line_saturation,
    paper_saturation,
    pump_half_planes,
    saturate,
)
from boomtool.core.control.state import (
    StepResult,
    StepState,
    _new_result,
    advance_valves,
    undelivered,
    valve_commands,
)
from boomtool.core.control.step import (
    control_step,
    ramp_command,
)

__all__ = [
    "AT_LIMIT",
    "BRAKING_MARGIN",
    "CREEP",
    "DT_MAX",
    "DT_MIN",
    "FEASIBLE_EPS",
    "FLOAT32_TOLERANCES",
    "MIN_REACH",
    "NULL_EPS",
    "OFF_LINE_WEIGHT",
    "ON_LINE_SCALE",
    "PARALLEL_EPS",
    "RANGE_MARGIN",
    "SATURATION_MODES",
    "SINGULAR_SIN",
    "_FREE_AND_OTHERS",
    "_INF",
    "Controller",
    "ControllerConstants",
    "PumpModel",
    "SaturationMode",
    "StepResult",
    "StepState",
    "_alpha",
    "_at_limit",
    "_blocked",
    "_box",
    "_braking_distance",
    "_line_rows",
    "_new_result",
    "_planar_law",
    "_planar_law_offsets",
    "_pump_shrink",
    "_uniform",
    "_valve_model",
    "advance_valves",
    "box_least_squares",
    "braking_speed",
    "cartesian_to_cylindrical",
    "control_step",
    "exact_saturation",
    "jacobian_rows",
    "line_saturation",
    "paper_saturation",
    "planar_law",
    "pump_half_planes",
    "ramp_command",
    "reachable_speeds",
    "saturate",
    "shape_deflection",
    "speed_box",
    "undelivered",
    "valve_commands",
]
