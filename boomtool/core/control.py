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

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Literal, NamedTuple

import numpy as np

from boomtool.core.errors import SimulationError
from boomtool.core.hydraulics import CylinderGeometry, JointActuator, joint_actuators
from boomtool.core.kinematics import arm_scalar, jacobian_rows_scalar
from boomtool.core.schedule import Schedule, make_schedule
from boomtool.core.spec import GEOMETRY_OFFSETS, JOINT_NAMES, BoomSpec, Geometry

SaturationMode = Literal["exact", "paper"]
SATURATION_MODES: tuple[str, ...] = ("exact", "paper")

#: |sin θ2| below which the jib counts as stretched/folded: the step flags it [1].
SINGULAR_SIN = math.sin(math.radians(0.5))
#: Smallest distance from the jib joint to the tip the law accepts [m]: a sensor reporting the
#: extension further in (the tip at or behind the jib joint) is a fault, and the step stops.
MIN_REACH = 1e-3
#: Smallest fraction of full speed inside a braking zone before the limit is reached [1].
CREEP = 0.02
#: Null-vector components smaller than this are treated as zero [1].
NULL_EPS = 1e-12
#: Relative slope difference below which two saturation lines count as parallel [1].
PARALLEL_EPS = 1e-12
#: A joint counts as at its speed limit above this fraction of it [1].
AT_LIMIT = 1.0 - 1e-9
#: Relative slack within which rounding does not make the (s, λ) problem infeasible [1].
FEASIBLE_EPS = 1e-12


@dataclass(frozen=True)
class PumpModel:
    """Shared pump: flow [m³/s] and per joint (joint order) what sets its displacement, a
    :class:`boomtool.core.hydraulics.CylinderGeometry` or a fixed one."""

    flow: float
    joints: tuple[JointActuator, ...]

    @classmethod
    def from_spec(cls, spec: BoomSpec) -> PumpModel | None:
        models = joint_actuators(spec)
        if spec.hydraulics is None or models is None:
            return None
        return cls(spec.hydraulics.pump_flow, models)

    def displacement(self, q: tuple[float, ...]) -> tuple[list[float], list[float]]:
        """(D⁺, D⁻) per joint at q [m³/rad, m³/m]."""
        pos, neg = [0.0] * 4, [0.0] * 4
        for i, model in enumerate(self.joints):
            pos[i], neg[i] = model.displacement_scalar(q[i])
        return pos, neg


#: The step's tolerances in single precision, for the float32 ports of the step (C, ST): the
#: counterparts of NULL_EPS, PARALLEL_EPS, AT_LIMIT and FEASIBLE_EPS [1].
FLOAT32_TOLERANCES = {"null_eps": 1e-7, "parallel_eps": 1e-6, "at_limit": 1.0 - 1e-6,
                      "feasible_eps": 1e-6}


@dataclass(frozen=True)
class ControllerConstants:
    """Every per-boom constant of the control step, read from a spec once: what
    :meth:`Controller.from_spec` uses and what the exporters (C, Structured Text, A2L
    calibration) format. SI; tuples in joint order (slew, boom, jib, extension).

    column_height, boom_length, jib_length [m]; lower, upper: position limits [rad | m];
    speed_pos, speed_neg: speed limits (> 0) [rad/s | m/s]; braking_zone [rad | m]; accel:
    acceleration limits [rad/s² | m/s²] (inf: none); decel: deceleration limits (inf: the
    same as accel); tracking_gain k [1/s]; tracking_share [1];
    tip_accel [m/s²], tip_jerk [m/s³] of the tip ramp (inf: none); dead_band, expo: joystick
    shaping [1]; pump: the shared pump (None without hydraulics); offsets: the geometry's
    offsets [m] in ``spec.GEOMETRY_OFFSETS`` order (all 0: the paper's boom).
    valve_lag [s], valve_delay [s], valve_dead_band [share of the speed limit]: the
    controller's model of each joint's valve (the spec's ``valve_*``; all 0 when the spec's
    ``control.braking`` is ``measured``): the step brakes on the position it predicts and
    :func:`valve_commands` jumps the dead band."""

    column_height: float
    boom_length: float
    jib_length: float
    lower: tuple[float, float, float, float]
    upper: tuple[float, float, float, float]
    speed_pos: tuple[float, float, float, float]
    speed_neg: tuple[float, float, float, float]
    braking_zone: tuple[float, float, float, float]
    accel: tuple[float, float, float, float]
    decel: tuple[float, float, float, float]
    tracking_gain: float
    tracking_share: float
    tip_accel: float
    tip_jerk: float
    dead_band: float
    expo: float
    pump: PumpModel | None
    offsets: tuple[float, ...]
    valve_lag: tuple[float, float, float, float]
    valve_delay: tuple[float, float, float, float]
    valve_dead_band: tuple[float, float, float, float]

    @cached_property
    def valve_model(self) -> bool:
        """True when the step predicts what its valves still deliver (a lag or a delay)."""
        return any(self.valve_lag) or any(self.valve_delay)

    @cached_property
    def geometry(self) -> Geometry:
        """The boom's geometry (link lengths and offsets) for :mod:`boomtool.core.kinematics`."""
        return Geometry(self.column_height, self.boom_length, self.jib_length,
                        **dict(zip(GEOMETRY_OFFSETS, self.offsets, strict=True)))

    @cached_property
    def has_offsets(self) -> bool:
        """True when the geometry has an offset: the general P law replaces the closed form."""
        return self.geometry.has_offsets

    @classmethod
    def from_spec(cls, spec: BoomSpec) -> ControllerConstants:
        joints = [spec.joints[name] for name in JOINT_NAMES]

        def per_joint(values) -> tuple[float, float, float, float]:
            a, b, c, d = (float(v) for v in values)
            return a, b, c, d

        control = spec.control
        return cls(
            column_height=spec.geometry.column_height,
            boom_length=spec.geometry.boom_length,
            jib_length=spec.geometry.jib_length,
            lower=per_joint(j.lower for j in joints),
            upper=per_joint(j.upper for j in joints),
            speed_pos=per_joint(j.speed_pos for j in joints),
            speed_neg=per_joint(j.speed_neg for j in joints),
            braking_zone=per_joint(j.braking_zone for j in joints),
            accel=per_joint(math.inf if j.accel_max is None else j.accel_max for j in joints),
            decel=per_joint(math.inf if j.decel_max is None else j.decel_max for j in joints),
            tracking_gain=control.tracking_gain,
            tracking_share=control.tracking_share,
            tip_accel=math.inf if control.tip_accel is None else control.tip_accel,
            tip_jerk=math.inf if control.tip_jerk is None else control.tip_jerk,
            dead_band=control.dead_band,
            expo=control.expo,
            pump=PumpModel.from_spec(spec),
            offsets=tuple(getattr(spec.geometry, name) for name in GEOMETRY_OFFSETS),
            **_valve_model(spec),
        )

    @property
    def ramp(self) -> bool:
        """True when the tip command is ramped (a tip acceleration or jerk limit)."""
        return math.isfinite(self.tip_accel) or math.isfinite(self.tip_jerk)


@dataclass(frozen=True)
class Controller(ControllerConstants):
    """What the control step runs with: the boom's constants (:class:`ControllerConstants`,
    SI, joint order), the d3 schedule, the saturation mode and the control period dt [s] the
    acceleration limits refer to."""

    schedule: Schedule
    mode: SaturationMode = "exact"
    dt: float = 1e-3

    @classmethod
    def from_spec(cls, spec: BoomSpec, schedule: Schedule | None = None,
                  mode: SaturationMode = "exact", use_pump: bool = True,
                  dt: float = 1e-3) -> Controller:
        """The spec's constants and ``schedule`` (None: the spec's own; SimulationError if it
        has none); the pump limit applies when the spec has hydraulics and ``use_pump``."""
        if schedule is None:
            if spec.schedule is None:
                raise SimulationError(f"{spec.name}: the spec has no d3 schedule")
            schedule = make_schedule(spec.schedule)
        constants = ControllerConstants.from_spec(spec)
        values = {f.name: getattr(constants, f.name) for f in fields(constants)}
        if not use_pump:
            values["pump"] = None
        return cls(schedule=schedule, mode=mode, dt=dt, **values)

    @cached_property
    def ramped(self) -> bool:
        """True when the step with memory ramps the tip command (a tip acceleration or jerk
        limit below inf), read once."""
        return self.tip_accel < math.inf or self.tip_jerk < math.inf

    @cached_property
    def accel_limited(self) -> bool:
        """True when some joint has an acceleration limit."""
        return any(math.isfinite(a) for a in self.accel)

    @cached_property
    def decel_limits(self) -> tuple[float, ...]:
        """Per joint the deceleration limit in force [rad/s² | m/s²]: ``decel`` where given
        (finite), else the acceleration limit (inf = none)."""
        return tuple(d if d < math.inf else a for a, d in zip(self.accel, self.decel, strict=True))

    @cached_property
    def accel_steps(self) -> tuple[tuple[int, float, float], ...]:
        """(joint index, a·dt, b·dt) for the joints with an acceleration limit a (speeding up)
        and deceleration limit b (slowing down)."""
        return tuple((i, a * self.dt, self.decel_limits[i] * self.dt)
                     for i, a in enumerate(self.accel) if a < math.inf)

    @cached_property
    def box_params(self) -> tuple[tuple, ...]:
        """Per joint what :func:`speed_box` needs, read once: (lower, upper, speed_neg,
        speed_pos, False, braking_zone, dt) without an acceleration limit, (lower, upper,
        speed_neg, speed_pos, True, deceleration limit, its step b·dt, braking_reach lo, hi)
        with one [rad | m, rad/s | m/s, rad/s² | m/s²]."""
        out: list[tuple] = []
        for i in range(4):
            head = (self.lower[i], self.upper[i], self.speed_neg[i], self.speed_pos[i])
            if self.accel[i] < math.inf:
                accel = self.braking_decel[i]
                out.append((*head, True, accel, accel * self.dt, *self.braking_reach[i]))
            else:
                out.append((*head, False, self.braking_zone[i], self.dt))
        return tuple(out)

    @cached_property
    def sensor_window(self) -> tuple[tuple[float, float], ...]:
        """Per joint the measured positions the step accepts [rad | m]: the limits widened by
        RANGE_MARGIN of the travel (beyond: a sensor fault, the step stops)."""
        return tuple((lo - RANGE_MARGIN * (hi - lo), hi + RANGE_MARGIN * (hi - lo))
                     for lo, hi in zip(self.lower, self.upper, strict=True))

    @cached_property
    def braking_decel(self) -> tuple[float, ...]:
        """Per joint the deceleration [rad/s² | m/s²] the braking before a position limit
        plans with: the deceleration limit, or with a valve model the smaller of it and the
        acceleration limit (the last part of a stop runs in :attr:`reversal_window`)."""
        return tuple(min(d, a) if self.valve_model else d
                     for a, d in zip(self.accel, self.decel_limits, strict=True))

    @cached_property
    def reversal_window(self) -> tuple[float, ...]:
        """Per joint the speed [rad/s | m/s] below which the command slows at no more than its
        acceleration limit (where that is the smaller): a valve that lags τ behind a delay D
        carries the command's slope for about τ + D, past zero into a reversal, where the
        acceleration limit holds. BRAKING_MARGIN × (τ + D) × the deceleration limit; 0 without
        a valve model. It costs a stop v²/2 (1/a − 1/b) of extra travel at that speed v."""
        return tuple(BRAKING_MARGIN * (self.valve_lag[i] + self.valve_delay[i])
                     * self.decel_limits[i] if self.valve_model and self.accel[i] < math.inf
                     else 0.0 for i in range(4))

    @cached_property
    def braking_reach(self) -> tuple[tuple[float, float], ...]:
        """Per joint, the distances [rad | m] beyond which the braking speed exceeds the speed
        limit (towards the lower limit, towards the upper), i.e. the braking speed cannot bind;
        (0, 0) without an acceleration limit. D(v) of :func:`braking_speed`."""
        out = []
        for i in range(4):
            a = self.braking_decel[i]
            if self.accel[i] == math.inf:
                out.append((0.0, 0.0))
                continue
            step = a * self.dt
            out.append((_braking_distance(self.speed_neg[i], step, self.dt),
                        _braking_distance(self.speed_pos[i], step, self.dt)))
        return tuple(out)


def _valve_model(spec: BoomSpec) -> dict[str, tuple[float, float, float, float]]:
    """The controller's valve model: the spec's valves, or none when it brakes on the measured
    position (``control.braking: measured``)."""
    zero = (0.0, 0.0, 0.0, 0.0)
    if spec.control.braking == "measured":
        return {"valve_lag": zero, "valve_delay": zero, "valve_dead_band": zero}
    joints = [spec.joints[name] for name in JOINT_NAMES]

    def per_joint(attr: str) -> tuple[float, float, float, float]:
        a, b, c, d = (float(getattr(j, attr)) for j in joints)
        return a, b, c, d

    return {"valve_lag": per_joint("valve_lag"), "valve_delay": per_joint("valve_delay"),
            "valve_dead_band": per_joint("valve_dead_band")}


_INF = math.inf
#: Braking ahead of the limits counts the valves' undelivered motion this many times
#: (:func:`undelivered`): the step brakes as if lag and delay were 1.5 × the model, so a valve
#: that slow still stops short of the limit; with the nominal valves the joint stops a little
#: early and creeps the rest (the box reopens as the valves empty).
BRAKING_MARGIN = 1.5


class StepResult(NamedTuple):
    """Output of :func:`control_step` (a named tuple: cheap to build in the control loop).

    joint_speed: (θ̇0, θ̇1, θ̇2, ḋ3) [rad/s, m/s]. scale: s ∈ [0, 1] applied to the tip command.
    saturated: per joint, True when at its (tapered) speed limit. blocked: per joint, True when
    a position limit zeroed the direction the law asked for. singular: the jib is within
    ``SINGULAR_SIN`` of stretched or folded. d3_schedule: the schedule's d3 here [m].
    pump_limited: the shared pump's flow, not a joint, set the scale.
    accel_limited: some joint's speed changed by its acceleration limit × dt in this step.
    deviated: the acceleration bounds left no speeds that move the tip along the command
        (a reversal, a corner): the step took the least-squares tip velocity instead
        (see :func:`box_least_squares`), so the tip leaves the commanded line.
    """

    joint_speed: tuple[float, ...]
    scale: float
    saturated: tuple[bool, bool, bool, bool]
    blocked: tuple[bool, bool, bool, bool]
    singular: bool
    d3_schedule: float
    pump_limited: bool = False
    accel_limited: bool = False
    deviated: bool = False


#: The control periods [s] the step accepts (the time since its last call): beyond them it
#: stops, as for any invalid input (a clock fault, a task stalled past any ramp's meaning).
DT_MIN, DT_MAX = 1e-5, 0.1
#: A measured position this share of its joint's travel beyond a limit is a sensor fault: the
#: step stops (the cylinder cannot be there; a software limit a little beyond is not a fault).
RANGE_MARGIN = 0.05
#: Weight of the tip's motion across its line against its progress along it in the
#: least-squares fallback of :func:`saturate` (:func:`_line_rows`).
OFF_LINE_WEIGHT = 10.0
#: How far beyond the command's range [0, 1] the on-line fallback of :func:`saturate` looks
#: for a scale of the command (the tip on its line, braking) before the least-squares one:
#: a reversal needs about −1; beyond (a full-speed tip cut to a creep command) the weighted
#: least squares keeps the tip near its line. 2: the fixed-point step's proved range.
ON_LINE_SCALE = 2.0

#: StepResult(*fields) without the named tuple's Python-level __new__ (the control loop's)
_new_result = tuple.__new__


@dataclass
class StepState:
    """What the control step remembers between calls (one per crane; updated in place by
    :func:`control_step`). speed: joint speeds of the previous step [rad/s, m/s] (joint order);
    tip: the ramped tip command (ṙ, ż, tangential r·θ̇0) [m/s]; tip_rate: its rate of change
    [m/s²] (for the jerk limit); pipe, valve: the valve model's state per joint (what the
    delay still holds [rad | m], the speed the lag delivers [rad/s | m/s];
    :func:`advance_valves`). A fresh state is a crane at rest."""

    speed: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0])
    tip: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    tip_rate: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    pipe: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0])
    valve: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0])

    def copy(self) -> StepState:
        """An independent state with the same values."""
        return StepState(list(self.speed), list(self.tip), list(self.tip_rate), list(self.pipe),
                         list(self.valve))

    def reset(self) -> None:
        """At rest, nothing in the valves (after invalid input)."""
        self.speed[:] = self.pipe[:] = self.valve[:] = (0.0, 0.0, 0.0, 0.0)


def undelivered(ctrl: ControllerConstants, state: StepState, index: int) -> float:
    """How far joint ``index`` will still move on what its valve holds [rad | m], signed: the
    delay's content plus the lag's tail (τ × the delivered speed), by the controller's model.
    The joint's final position after a stop command is q + this + the distance the new
    commands add."""
    return state.pipe[index] + ctrl.valve_lag[index] * state.valve[index]


def advance_valves(ctrl: ControllerConstants, state: StepState, speeds: Sequence[float],
                   dt: float) -> None:
    """The valve model one period dt [s] on: each joint's command c (``speeds``) enters the
    delay, modelled as a first-order store of time constant D (its content p, p' = c − p/D),
    whose output w = p/D feeds the lag τ (v' = (w − v)/τ); both by implicit Euler, so that the
    undelivered distance p + τ v changes by exactly (c − v)·dt and a held command c settles at
    p = D c, v = c. In place; D = 0 or τ = 0 pass straight through."""
    pipe, valve = state.pipe, state.valve
    for i in range(4):
        delay = ctrl.valve_delay[i]
        w = (pipe[i] + speeds[i] * dt) / (delay + dt)
        pipe[i] = delay * w
        lag = ctrl.valve_lag[i]
        valve[i] = (lag * valve[i] + dt * w) / (lag + dt)


def valve_commands(ctrl: ControllerConstants, speeds: Sequence[float]) -> tuple[float, ...]:
    """The valve commands [rad/s | m/s] that deliver ``speeds`` through a valve whose dead band
    is the share b of its speed limit v_max: the valve passes (|u| − b v_max)/(1 − b) beyond
    its dead band, so u = sign(c)(b v_max + (1 − b)|c|) (0 for c = 0); ``speeds`` unchanged
    where the model has no dead band."""
    out = list(speeds)
    for i, band in enumerate(ctrl.valve_dead_band):
        c = out[i]
        if band > 0.0 and c != 0.0:
            top = ctrl.speed_pos[i] if c > 0.0 else ctrl.speed_neg[i]
            out[i] = math.copysign(band * top + (1.0 - band) * abs(c), c)
    return tuple(out)


def speed_box(ctrl: Controller, q: tuple[float, ...], index: int) -> tuple[float, float]:
    """(lo, hi) speed bounds of joint ``index`` at position q[index]: lo ≤ 0 ≤ hi. With an
    acceleration limit the bound near a position limit is the braking speed
    (:func:`braking_speed`, at the deceleration limit), else the linear braking zone, and
    never more than reaches the limit in one period (distance / dt: without a braking zone a
    joint a hair off its stop would else be sent back into it at full speed, and chatter)."""
    return _box(ctrl.box_params[index], q[index])


def _box(params: tuple, pos: float) -> tuple[float, float]:
    """:func:`speed_box` of one joint at position ``pos`` from its ``Controller.box_params``."""
    if params[4]:
        lower, upper, neg, top, _, accel, step, reach_lo, reach_hi = params
        to_upper = upper - pos
        to_lower = pos - lower
        lo = (-neg if to_lower >= reach_lo
              else -min(neg, braking_speed(to_lower, accel, step)))
        hi = (top if to_upper >= reach_hi
              else min(top, braking_speed(to_upper, accel, step)))
        return lo, hi
    lower, upper, neg, top, _, width, dt = params
    to_upper = upper - pos
    to_lower = pos - lower
    # _taper of both sides, written out (this runs for every joint in every step)
    if to_lower <= 0.0:
        t_lo = 0.0
    elif width <= 0.0 or to_lower >= width:
        t_lo = 1.0
    else:
        t_lo = max(to_lower / width, CREEP)
    if to_upper <= 0.0:
        t_hi = 0.0
    elif width <= 0.0 or to_upper >= width:
        t_hi = 1.0
    else:
        t_hi = max(to_upper / width, CREEP)
    lo, hi = neg * t_lo, top * t_hi
    if to_lower < lo * dt:  # reach: at most to the limit in this period
        lo = to_lower / dt if to_lower > 0.0 else 0.0
    if to_upper < hi * dt:
        hi = to_upper / dt if to_upper > 0.0 else 0.0
    return -lo, hi


def braking_speed(distance: float, accel: float, step: float) -> float:
    """Largest speed [rad/s | m/s] from which a joint ``distance`` from its limit still stops
    before it when each step of the control period dt lowers the speed by at most ``step`` =
    a·dt and moves the joint by dt × its new speed (≈ √(2 a d), slightly below).

    From speed v the joint covers D(v) = dt·Σ_j max(v − j·a·dt, 0), piecewise linear in v with
    D(m·a·dt) = a·dt²·m(m+1)/2; v is D's inverse at ``distance``. Since D(v) = dt·v + D(v − a·dt),
    a joint at its bound can brake by a·dt and be within the next step's bound."""
    if distance <= 0.0:
        return 0.0
    dt = step / accel
    unit = step * dt  # a·dt²
    m = math.floor(0.5 * (math.sqrt(1.0 + 8.0 * distance / unit) - 1.0))
    return (distance / dt + 0.5 * step * m * (m + 1)) / (m + 1)


def _braking_distance(speed: float, step: float, dt: float) -> float:
    """D(v) = dt·Σ_j max(v − j·step, 0): how far a joint at ``speed`` moves while braking."""
    m = math.floor(speed / step)
    return dt * ((m + 1) * speed - 0.5 * step * m * (m + 1))


def jacobian_rows(ctrl: Controller, q: tuple[float, ...]
                  ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The planar Jacobian (eq. 15, with offsets) as two rows in (θ1, θ2, d3) order."""
    return jacobian_rows_scalar(ctrl.geometry, q[1], q[2], q[3])


def planar_law(ctrl: Controller, q: tuple[float, ...], r_dot: float, z_dot: float,
               f: float, g: float) -> tuple[tuple[float, float, float],
                                             tuple[float, float, float], float, bool]:
    """The particular solution p = P·(ṙ, ż) (eqs. 20-27), the unit null vector n of J, and
    n's third component; plus the singular flag. p, n in (θ1, θ2, d3) order.

    P is defined by J P = I and its third row (f, g) (derived in docs/control.md): with J₁₂
    J's first two columns and j3 its third, P's first two rows are J₁₂⁻¹ (I − j3 (f, g)).
    Without offsets (det J₁₂ = −d1·L·s2):
    p11 = (s12 − f)/(d1 s2), p12 = (c12 − g)/(d1 s2),
    p21 = [f (d1 c2 + L) − d1 s1 − L s12]/(d1 L s2),
    p22 = [g (d1 c2 + L) − d1 c1 − L c12]/(d1 L s2),
    p31 = f, p32 = g; with offsets see :func:`_planar_law_offsets`.
    """
    return _planar_law(ctrl, q, arm_scalar(ctrl.geometry, q[1], q[2], q[3]), r_dot, z_dot, f, g)


def _planar_law(ctrl: Controller, q: tuple[float, ...], arm: tuple[float, ...], r_dot: float,
                z_dot: float, f: float, g: float) -> tuple[tuple[float, float, float],
                                                          tuple[float, float, float], float,
                                                          bool]:
    """:func:`planar_law` with the arm's :func:`boomtool.core.kinematics.arm_scalar` at q."""
    if ctrl.has_offsets:
        return _planar_law_offsets(ctrl, q, r_dot, z_dot, f, g, arm)
    t2 = q[2]
    d1 = ctrl.boom_length
    reach = ctrl.jib_length + q[3]
    s1, c1, s12, c12 = arm[0], arm[1], arm[2], arm[3]
    s2, c2 = math.sin(t2), math.cos(t2)
    singular = abs(s2) < SINGULAR_SIN
    if singular:
        s2 = SINGULAR_SIN if s2 >= 0.0 else -SINGULAR_SIN
    den = d1 * s2
    k = d1 * c2 + reach
    p1 = ((s12 - f) * r_dot + (c12 - g) * z_dot) / den
    p2 = ((f * k - d1 * s1 - reach * s12) * r_dot
          + (g * k - d1 * c1 - reach * c12) * z_dot) / (den * reach)
    p3 = f * r_dot + g * z_dot
    # n = row1 × row2 of J, which simplifies to (L, −(d1 c2 + L), −d1 L s2)
    n1, n2, n3 = reach, -k, -d1 * reach * s2
    norm = math.sqrt(n1 * n1 + n2 * n2 + n3 * n3)
    m3 = n3 / norm
    return (p1, p2, p3), (n1 / norm, n2 / norm, m3), m3, singular


def _planar_law_offsets(ctrl: Controller, q: tuple[float, ...], r_dot: float, z_dot: float,
                        f: float, g: float, arm: tuple[float, ...] | None = None
                        ) -> tuple[tuple[float, float, float], tuple[float, float, float],
                                   float, bool]:
    """:func:`planar_law` for a geometry with offsets. With b (pivot → jib joint), w (jib joint
    → tip), u2 the jib's direction and L = w·u2 (kinematics module doc):
    Δ = det J₁₂ = b_r w_z − b_z w_r = −|b| |w| sin ψ2 (ψ2 the effective elbow), k = (b + w)·u2,
    p1 = [(L f − w_r) ṙ + (L g − w_z) ż]/Δ, p2 = [(b_r + w_r − k f) ṙ + (b_z + w_z − k g) ż]/Δ,
    p3 = f ṙ + g ż, n ∝ (L, −k, Δ). The singular band is |sin ψ2| < ``SINGULAR_SIN``. arm:
    :func:`boomtool.core.kinematics.arm_scalar` at q if already made."""
    if arm is None:
        arm = arm_scalar(ctrl.geometry, q[1], q[2], q[3])
    _, _, s12, c12, br, bz, wr, wz, reach = arm
    lengths = math.hypot(br, bz) * math.hypot(wr, wz)
    det = br * wz - bz * wr
    sin_elbow = -det / lengths
    singular = abs(sin_elbow) < SINGULAR_SIN
    if singular:
        det = -lengths * (SINGULAR_SIN if sin_elbow >= 0.0 else -SINGULAR_SIN)
    k = (br + wr) * s12 + (bz + wz) * c12
    p1 = ((reach * f - wr) * r_dot + (reach * g - wz) * z_dot) / det
    p2 = ((br + wr - k * f) * r_dot + (bz + wz - k * g) * z_dot) / det
    p3 = f * r_dot + g * z_dot
    norm = math.sqrt(reach * reach + k * k + det * det)
    m3 = det / norm
    return (p1, p2, p3), (reach / norm, -k / norm, m3), m3, singular


def exact_saturation(p: tuple[float, ...], n: tuple[float, ...], lo: tuple[float, ...],
                     hi: tuple[float, ...], lambda_pref: float, s_max: float = 1.0,
                     half_planes: list[tuple[float, float, float]] | None = None,
                     strict: bool = False) -> tuple[float, float]:
    """Largest s ∈ [0, s_max] with some λ such that lo ≤ s·p + λ·n ≤ hi componentwise (and
    α s + β λ ≤ γ for each extra half-plane (α, β, γ) with γ ≥ 0, e.g. the pump flow), then the
    λ nearest ``lambda_pref`` at that s. Requires lo ≤ 0 ≤ hi. Returns (s, λ).

    Every constraint is a lower line λ ≥ a + b·s, an upper line λ ≤ a + b·s, or a bound on s
    alone; feasibility for a given s is max(lower lines) ≤ min(upper lines), i.e. every
    (lower, upper) pair, a linear condition on s. (s, λ) = (0, 0) is always feasible.

    strict: keep the redundancy law first: λ = λ_pref (or the nearest λ feasible at s = 0), and
    the largest s for that λ; the tip slows down rather than the law giving way.
    """
    s, lam, _ = line_saturation(p, n, lo, hi, lambda_pref, 0.0, s_max, half_planes, strict)
    return s, lam


def line_saturation(p: tuple[float, ...], n: tuple[float, ...], lo: tuple[float, ...],
                    hi: tuple[float, ...], lambda_pref: float, s_min: float = 0.0,
                    s_max: float = 1.0,
                    half_planes: list[tuple[float, float, float]] | None = None,
                    strict: bool = False) -> tuple[float, float, bool]:
    """:func:`exact_saturation` for boxes that need not contain 0 (the acceleration limits):
    the largest s ∈ [s_min, s_max] with some λ inside the boxes and half-planes, then the λ
    nearest ``lambda_pref``. Returns (s, λ, feasible); when no s in [s_min, s_max] is feasible
    the result is (s_min, 0, False). Each (lower, upper) line pair bounds s from above or from
    below (by the sign of its slope difference), or, when parallel, needs a_lo ≤ a_hi.
    strict requires boxes containing 0 (see :func:`exact_saturation`)."""
    # lines (a, b, 1 + |b|, tag): a joint's lower and upper line have the same b, so that pair
    # is parallel and holds iff lo ≤ hi (a_lo ≤ a_hi then: rounding is monotonic); it is
    # skipped by its equal tags (the joint index), except for an inverted box (tags −3, −4),
    # and the half-planes' lines never pair with themselves (tags −1, −2)
    lower: list[tuple[float, float, float, int]] = []
    upper: list[tuple[float, float, float, int]] = []
    s_best = s_max
    s_low = s_min
    feasible = True
    for i, (pi, ni, lo_i, hi_i) in enumerate(zip(p, n, lo, hi, strict=False)):
        if -NULL_EPS <= ni <= NULL_EPS:
            if pi > 0.0:
                top, bottom = hi_i / pi, lo_i / pi
            elif pi < 0.0:
                top, bottom = lo_i / pi, hi_i / pi
            else:
                if lo_i > 0.0 or hi_i < 0.0:
                    feasible = False
                continue
            if top < s_best:
                s_best = top
            if bottom > s_low:
                s_low = bottom
            continue
        b = -pi / ni
        size = 1.0 + abs(b)
        if lo_i > hi_i:
            tag_lo, tag_hi = -3, -4
        else:
            tag_lo = tag_hi = i
        if ni > 0.0:
            lower.append((lo_i / ni, b, size, tag_lo))
            upper.append((hi_i / ni, b, size, tag_hi))
        else:
            lower.append((hi_i / ni, b, size, tag_lo))
            upper.append((lo_i / ni, b, size, tag_hi))
    for alpha, beta, gamma in half_planes or ():
        if -NULL_EPS <= beta <= NULL_EPS:
            if alpha > 0.0 and gamma / alpha < s_best:
                s_best = gamma / alpha
            elif alpha < 0.0 and gamma / alpha > s_low:
                s_low = gamma / alpha
            elif alpha == 0.0 and gamma < 0.0:
                feasible = False
        else:
            ratio = alpha / beta  # −ratio is −α/β (up to a NaN's sign: only ever compared)
            if beta > 0.0:
                upper.append((gamma / beta, -ratio, 1.0 + abs(ratio), -2))
            else:
                lower.append((gamma / beta, -ratio, 1.0 + abs(ratio), -1))
    if strict:
        lam = lambda_pref
        lam0_lo = max((line[0] for line in lower), default=-math.inf)
        lam0_hi = min((line[0] for line in upper), default=math.inf)
        lam = min(max(lam, lam0_lo), lam0_hi)
        for a, b, _, _ in lower:  # λ ≥ a + b s
            if b > 0.0 and (lam - a) / b < s_best:
                s_best = (lam - a) / b
        for a, b, _, _ in upper:  # λ ≤ a + b s
            if b < 0.0 and (a - lam) / -b < s_best:
                s_best = (a - lam) / -b
        return max(s_best, 0.0), lam, True
    for a_lo, b_lo, m_lo, t_lo in lower:
        for a_hi, b_hi, m_hi, t_hi in upper:
            if t_lo == t_hi:
                continue
            slope = b_lo - b_hi
            tol = PARALLEL_EPS * (m_lo + m_hi - 1.0)
            if slope > tol:
                crossing = (a_hi - a_lo) / slope
                if crossing < s_best:
                    s_best = crossing
            elif slope < -tol:
                crossing = (a_hi - a_lo) / slope
                if crossing > s_low:
                    s_low = crossing
            elif a_lo > a_hi + FEASIBLE_EPS * (1.0 + abs(a_lo) + abs(a_hi)):
                # parallel lines never cross: the pair holds for every s or for none
                feasible = False
    if not feasible or not s_low <= s_best + FEASIBLE_EPS * (1.0 + min(abs(s_best), 1e300)):
        return s_min, 0.0, False
    if s_best < s_low:  # only by rounding
        s_best = s_low
    lam_lo, lam_hi = -math.inf, math.inf
    for a, b, _, _ in lower:
        line = a + b * s_best
        if line > lam_lo:
            lam_lo = line
    for a, b, _, _ in upper:
        line = a + b * s_best
        if line < lam_hi:
            lam_hi = line
    if lam_lo > lam_hi:  # only by rounding at the optimum: the feasible λ is a point
        lam = 0.5 * (lam_lo + lam_hi)
    elif lambda_pref < lam_lo:
        lam = lam_lo
    elif lambda_pref > lam_hi:
        lam = lam_hi
    else:
        lam = lambda_pref
    if not math.isfinite(lam):
        lam = 0.0
    return s_best, lam, True


def box_least_squares(jac: tuple[tuple[float, ...], tuple[float, ...]],
                      target: tuple[float, float], lo: tuple[float, ...],
                      hi: tuple[float, ...]) -> tuple[float, float, float]:
    """argmin ‖J v − target‖² over the box lo ≤ v ≤ hi (three planar joints, J 2×3 as two
    rows): the tip velocity nearest the command that the speed and acceleration bounds allow.

    The objective is convex, so its minimum over the box is on a face (one joint at a bound,
    the other two solving J v = target exactly, a 2×2 system) or, when no face has an exact
    solution inside the box, on an edge (two joints at bounds, the third the 1-D least squares
    clipped to its range, which covers the vertices). Exact solutions end the search."""
    best = (min(max(0.0, lo[0]), hi[0]), min(max(0.0, lo[1]), hi[1]),
            min(max(0.0, lo[2]), hi[2]))
    tr, tz = target
    row_r, row_z = jac
    best_err = math.inf
    for free, i, j in _FREE_AND_OTHERS:
        cr, cz = row_r[free], row_z[free]
        ri, rj, zi, zj = row_r[i], row_r[j], row_z[i], row_z[j]
        lo_i, hi_i, lo_j, hi_j = lo[i], hi[i], lo[j], hi[j]
        norm = cr * cr + cz * cz
        # face: joint `free` at a bound, i and j exact
        det = ri * zj - rj * zi
        if abs(det) > 1e-12:
            for bound in (lo[free], hi[free]):
                rr, rz = tr - cr * bound, tz - cz * bound
                vi = (rr * zj - rj * rz) / det
                vj = (ri * rz - rr * zi) / det
                if lo_i <= vi <= hi_i and lo_j <= vj <= hi_j:
                    out = [0.0, 0.0, 0.0]
                    out[free], out[i], out[j] = bound, vi, vj
                    return (out[0], out[1], out[2])
        # edges: i and j at bounds, `free` by 1-D least squares
        lo_f, hi_f = lo[free], hi[free]
        for bi in (lo_i, hi_i):
            for bj in (lo_j, hi_j):
                rr = tr - ri * bi - rj * bj
                rz = tz - zi * bi - zj * bj
                v = (cr * rr + cz * rz) / norm if norm > 0.0 else 0.0
                if lo_f > v:  # min(max(v, lo_f), hi_f) without the calls
                    v = lo_f
                if hi_f < v:
                    v = hi_f
                er, ez = rr - cr * v, rz - cz * v
                err = er * er + ez * ez
                if err < best_err:
                    best_err = err
                    out = [0.0, 0.0, 0.0]
                    out[free], out[i], out[j] = v, bi, bj
                    best = (out[0], out[1], out[2])
    return best


#: (free joint, the other two) for :func:`box_least_squares`, in its search order
_FREE_AND_OTHERS = ((0, 1, 2), (1, 0, 2), (2, 0, 1))


def pump_half_planes(p: tuple[float, ...], n: tuple[float, ...], disp_pos: Sequence[float],
                     disp_neg: Sequence[float], flow: float,
                     slew_flow_per_scale: float = 0.0) -> list[tuple[float, float, float]]:
    """The pump limit Σ_i flow_i(s p_i + λ n_i) + s·slew_flow_per_scale ≤ flow as half-planes
    in (s, λ): flow_i(v) = max(D⁺_i v, −D⁻_i v), so the sum is at most ``flow`` iff it is for
    every choice of sign per joint (2³ linear constraints). Joints (θ1, θ2, d3).

    Plane ``mask`` takes D⁺_i for the joints whose bit i is set, −D⁻_i for the others, and sums
    the joints in order (α = ((s_flow + c0 p0) + c1 p1) + c2 p2, β alike from 0), the partial
    sums of the first two joints shared between the planes."""
    neg0, neg1, neg2 = -disp_neg[0], -disp_neg[1], -disp_neg[2]
    pos0, pos1, pos2 = disp_pos[0], disp_pos[1], disp_pos[2]
    a_lo, a_hi = slew_flow_per_scale + neg0 * p[0], slew_flow_per_scale + pos0 * p[0]
    b_lo, b_hi = 0.0 + neg0 * n[0], 0.0 + pos0 * n[0]
    a1, a2 = neg1 * p[1], pos1 * p[1]
    b1, b2 = neg1 * n[1], pos1 * n[1]
    alpha = (a_lo + a1, a_hi + a1, a_lo + a2, a_hi + a2)  # by the bits of joints 0 and 1
    beta = (b_lo + b1, b_hi + b1, b_lo + b2, b_hi + b2)
    planes = []
    for c in (neg2, pos2):
        ap, bn = c * p[2], c * n[2]
        planes += [(alpha[0] + ap, beta[0] + bn, flow), (alpha[1] + ap, beta[1] + bn, flow),
                   (alpha[2] + ap, beta[2] + bn, flow), (alpha[3] + ap, beta[3] + bn, flow)]
    return planes


def paper_saturation(jac: tuple[tuple[float, ...], tuple[float, ...]], r_dot: float,
                     z_dot: float, q_cmd: tuple[float, float, float], lo: tuple[float, ...],
                     hi: tuple[float, ...]) -> tuple[tuple[float, float, float], float]:
    """The paper's rule (eqs. 29-38) on the commanded planar joint speeds ``q_cmd``.

    jac: J's two rows in (θ1, θ2, d3) order. Returns (joint speeds, β). The third joint is not
    re-checked after two are saturated (the paper's flaw, kept on purpose). When eq. 34 has no
    solution with 0 ≤ β ≤ 1 (a case the paper does not cover) the step-two speeds are scaled
    down uniformly instead.
    """
    alpha = [_alpha(q_cmd[i], lo[i], hi[i]) for i in range(3)]
    first = max(range(3), key=alpha.__getitem__)
    if alpha[first] <= 1.0:
        return q_cmd, 1.0
    others = [k for k in range(3) if k != first]
    q1 = hi[first] if q_cmd[first] > 0.0 else lo[first]
    # eq. 32: the other two from J q̇ = ẋ with the first at its limit
    j, k = others
    rhs_r = r_dot - jac[0][first] * q1
    rhs_z = z_dot - jac[1][first] * q1
    det = jac[0][j] * jac[1][k] - jac[0][k] * jac[1][j]
    if abs(det) < 1e-12:
        return _uniform(q_cmd, max(alpha)), 1.0 / max(alpha)
    qj = (rhs_r * jac[1][k] - jac[0][k] * rhs_z) / det
    qk = (jac[0][j] * rhs_z - rhs_r * jac[1][j]) / det
    step2 = [0.0, 0.0, 0.0]
    step2[first], step2[j], step2[k] = q1, qj, qk
    alpha2 = {j: _alpha(qj, lo[j], hi[j]), k: _alpha(qk, lo[k], hi[k])}
    second = max(alpha2, key=alpha2.__getitem__)
    if alpha2[second] <= 1.0:
        return (step2[0], step2[1], step2[2]), 1.0
    third = k if second == j else j
    q2 = hi[second] if step2[second] > 0.0 else lo[second]
    # eq. 34: β ẋ = J_first q1 + J_second q2 + J_third q3, unknowns β and q3
    known_r = jac[0][first] * q1 + jac[0][second] * q2
    known_z = jac[1][first] * q1 + jac[1][second] * q2
    det34 = -r_dot * jac[1][third] + jac[0][third] * z_dot
    if abs(det34) > 1e-12:
        beta = (-known_r * jac[1][third] + jac[0][third] * known_z) / det34
        if 0.0 <= beta <= 1.0:
            q3 = (r_dot * known_z - z_dot * known_r) / det34
            out = [0.0, 0.0, 0.0]
            out[first], out[second], out[third] = q1, q2, q3
            return (out[0], out[1], out[2]), beta
    worst = max(_alpha(step2[i], lo[i], hi[i]) for i in range(3))
    return _uniform(tuple(step2), worst), 1.0 / worst


def _alpha(value: float, lo: float, hi: float) -> float:
    """|q̇| over the limit in its direction (eq. 29); inf when that limit is zero."""
    if value > 0.0:
        return value / hi if hi > 0.0 else math.inf
    if value < 0.0:
        return value / lo if lo < 0.0 else math.inf
    return 0.0


def _uniform(q: tuple[float, ...], alpha: float) -> tuple[float, float, float]:
    if not math.isfinite(alpha) or alpha <= 0.0:
        return (0.0, 0.0, 0.0)
    return (q[0] / alpha, q[1] / alpha, q[2] / alpha)


def control_step(ctrl: Controller, q: tuple[float, ...], r_dot: float,
                 z_dot: float, slew_rate: float = 0.0, couple_slew: bool = False,
                 state: StepState | None = None) -> StepResult:
    """Joint speeds for a tip-velocity command at joint state q = (θ0, θ1, θ2, d3).

    r_dot, z_dot: commanded tip velocity in the slewing plane [m/s]; slew_rate: commanded θ̇0
    [rad/s]. couple_slew: True for the Cartesian joystick mode (eqs. 5-7), where slewing belongs
    to the tip velocity and is scaled with it so the 3-D velocity stays parallel to the command;
    False for the cylindrical mode, where θ̇0 is clipped on its own.

    state: the step's memory (:class:`StepState`, updated in place). With it the tip command
    first follows the tip ramp (``ctrl.tip_accel``, ``ctrl.tip_jerk``) and every joint's speed
    changes by at most its acceleration limit × ``ctrl.dt`` from the previous step. Without it
    the step is memoryless (no ramp, no acceleration limit).

    Stop on release: the d3 tracking speed u = k (d3_schedule − d3) is limited to
    ±tracking_share × the commanded tip speed, so a zero command (after the ramp) gives
    λ_pref = 0, p = 0 and exactly zero joint speeds (from rest; with acceleration limits the
    joints first brake to zero at their limits).
    """
    window = ctrl.sensor_window
    if not (DT_MIN <= ctrl.dt <= DT_MAX and window[0][0] <= q[0] <= window[0][1]
            and window[1][0] <= q[1] <= window[1][1] and window[2][0] <= q[2] <= window[2][1]
            and window[3][0] <= q[3] <= window[3][1]):
        # a period outside the window or a position sensor beyond its joint's range (NaN
        # included): stop, as the C's invalid-input path
        if state is not None:
            state.reset()
        return StepResult((0.0, 0.0, 0.0, 0.0), 0.0, (False,) * 4, (False,) * 4, True, 0.0)
    ahead = BRAKING_MARGIN
    if state is not None and ctrl.valve_model:
        # the law runs at the predicted joints, q + what the valves still deliver: its
        # commands then add up along the commanded path (d/dt (q + undelivered) = command),
        # and the measured joints follow that path behind the valves (a Smith predictor)
        q = (q[0] + undelivered(ctrl, state, 0), q[1] + undelivered(ctrl, state, 1),
             q[2] + undelivered(ctrl, state, 2), q[3] + undelivered(ctrl, state, 3))
        ahead = BRAKING_MARGIN - 1.0
    d3 = q[3]
    reach = ctrl.jib_length + d3
    if not (reach >= MIN_REACH
            and math.isfinite(q[0] + q[1] + q[2] + d3 + r_dot + z_dot + slew_rate)):
        # a sensor fault (the tip at the jib joint, a NaN or an infinite input; a sum beyond
        # the double range is infinite in float32 too): stop, as the C's invalid-input path
        if state is not None:
            state.reset()
        return StepResult((0.0, 0.0, 0.0, 0.0), 0.0, (False,) * 4, (False,) * 4, True, 0.0)
    geo = ctrl.geometry
    arm = arm_scalar(geo, q[1], q[2], d3)
    # the tip (kinematics.tip_scalar) and its distance from the slewing axis (horizontal_radius)
    r = geo.pivot_offset + arm[4] + arm[6]
    z = geo.column_height + arm[5] + arm[7]
    lateral = geo.lateral_offset
    radius = r if lateral == 0.0 else math.hypot(r, lateral)
    if state is not None and ctrl.ramped:
        r_dot, z_dot, slew_rate = ramp_command(ctrl, state, radius, r_dot, z_dot, slew_rate)
    d3_sched, f, g = ctrl.schedule.evaluate_scalar(r, z)
    p, n, n3, singular = _planar_law(ctrl, q, arm, r_dot, z_dot, f, g)
    tangential = radius * slew_rate
    cap = ctrl.tracking_share * math.sqrt(r_dot * r_dot + z_dot * z_dot
                                          + tangential * tangential)
    track = ctrl.tracking_gain * (d3_sched - d3)
    if track > cap:
        track = cap
    elif track < -cap:
        track = -cap
    lambda_pref = track / n3
    return saturate(ctrl, q, p, n, lambda_pref, r_dot, z_dot, slew_rate, couple_slew, singular,
                    d3_sched, False, state, ahead)


def ramp_command(ctrl: Controller, state: StepState, radius: float, r_dot: float, z_dot: float,
                 slew_rate: float) -> tuple[float, float, float]:
    """The tip command after the ramp: the vector (ṙ, ż, r·θ̇0) [m/s] moves towards the new
    command with an acceleration of at most ``ctrl.tip_accel`` whose change per step is at most
    ``ctrl.tip_jerk``·dt, braking its acceleration in time (|a| ≤ √(2 j |Δv|)) so it does not
    overshoot (:func:`braking_speed` applied to the velocity gap). Updates ``state.tip`` and
    ``state.tip_rate``; returns (ṙ, ż, θ̇0)."""
    dt = ctrl.dt
    rad = max(radius, 0.05)
    goal = (r_dot, z_dot, slew_rate * rad)
    tip, rate = state.tip, state.tip_rate
    d = [goal[i] - tip[i] for i in range(3)]
    gap = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    want = min(ctrl.tip_accel, gap / dt)
    if ctrl.tip_jerk < math.inf:  # brake the acceleration in time: the braking speed of gap
        want = min(want, braking_speed(gap, ctrl.tip_jerk, ctrl.tip_jerk * dt))
    desired = [d[i] / gap * want if gap > 0.0 else 0.0 for i in range(3)]
    if ctrl.tip_jerk < math.inf:
        c = [desired[i] - rate[i] for i in range(3)]
        size = math.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2])
        limit = ctrl.tip_jerk * dt
        if size > limit:
            desired = [rate[i] + c[i] * limit / size for i in range(3)]
    size = math.sqrt(desired[0] ** 2 + desired[1] ** 2 + desired[2] ** 2)
    if size * dt >= gap * (1.0 - 1e-12):  # this step reaches the goal: land on it exactly
        for i in range(3):  # (so a released joystick gives exactly zero)
            rate[i] = d[i] / dt
            tip[i] = goal[i]
    else:
        for i in range(3):
            rate[i] = desired[i]
            tip[i] += desired[i] * dt
    return tip[0], tip[1], tip[2] / rad


def shape_deflection(value: float, dead_band: float, expo: float) -> float:
    """Joystick deflection in [−1, 1] after the dead band and the response curve: 0 inside
    ±dead_band, else x = (|v| − dead_band)/(1 − dead_band) mapped to (1 − expo)·x + expo·x³,
    with the sign of v; |v| > 1 counts as 1, NaN as 0."""
    if not math.isfinite(value) and not math.isinf(value):
        return 0.0
    mag = min(abs(value), 1.0)
    if mag <= dead_band:
        return 0.0
    x = (mag - dead_band) / (1.0 - dead_band)
    out = (1.0 - expo) * x + expo * x * x * x
    return out if value > 0.0 else -out


def reachable_speeds(prev: float, up: float, down: float) -> tuple[float, float]:
    """(lo, hi): the speeds one step can reach from ``prev`` when |speed| may grow by at most
    ``up`` = a·dt and shrink by at most ``down`` = b·dt per step [rad/s | m/s].

    Towards zero the speed falls at b; past zero it grows again at a for the rest of the
    period: from prev ≥ 0 the lowest speed is prev − down if that is ≥ 0, else
    −up·(1 − prev/down) (continuous in prev; prev − up when a = b). Mirrored for prev < 0."""
    if prev >= 0.0:
        lo = prev - down if prev >= down else -up * (1.0 - prev / down)
        return lo, prev + up
    hi = prev + down if -prev >= down else up * (1.0 + prev / down)
    return prev - up, hi


def saturate(ctrl: Controller, q: tuple[float, ...], p: tuple[float, float, float],
             n: tuple[float, float, float], lambda_pref: float, r_dot: float, z_dot: float,
             slew_rate: float, couple_slew: bool, singular: bool,
             d3_sched: float, strict: bool = False, state: StepState | None = None,
             ahead: float = BRAKING_MARGIN) -> StepResult:
    """Joint speeds q̇ = s·p + λ·n (p a particular solution for the tip command, n the null
    vector, λ_pref the redundancy law's choice) within the speed boxes, position limits and the
    pump, by ``ctrl.mode``. Shared by the schedule law and the other strategies; pass
    n = (0, 0, 0) to keep q̇ ∥ p (uniform scaling); strict: see :func:`exact_saturation`.

    state: with it, each box is also limited to the previous speed ± a·dt (joints with an
    acceleration limit), the largest feasible s is taken as before (:func:`line_saturation`),
    and when no s ∈ [0, 1] is feasible the planar speeds minimise the tip-velocity error
    ‖J q̇ − ẋ‖² over the boxes (:func:`box_least_squares`; ``deviated``), then shrink towards
    the boxes' smallest speeds if the pump needs it. ``state.speed`` is updated. With a valve
    model the boxes sit at q + ``ahead`` × :func:`undelivered` (q measured: BRAKING_MARGIN;
    q already predicted, as :func:`control_step` passes it: BRAKING_MARGIN − 1)."""
    params = ctrl.box_params
    if state is not None and ctrl.valve_model:  # brake on the predicted positions
        at = [q[i] + ahead * undelivered(ctrl, state, i) for i in range(4)]
        speed_boxes = (_box(params[0], at[0]), _box(params[1], at[1]), _box(params[2], at[2]),
                       _box(params[3], at[3]))
    else:
        speed_boxes = (_box(params[0], q[0]), _box(params[1], q[1]), _box(params[2], q[2]),
                       _box(params[3], q[3]))
    limited = state is not None and ctrl.accel_limited
    reach: list[tuple[int, float, float]] = []  # (joint, reachable lo, hi) this step
    if limited and state is not None:
        boxes = list(speed_boxes)
        prev = state.speed
        window = ctrl.reversal_window
        released = r_dot == 0.0 and z_dot == 0.0 and slew_rate == 0.0  # no reversal ahead
        for i, up, down in ctrl.accel_steps:
            before = prev[i]
            if -window[i] < before < window[i] and up < down and not released:
                down = up  # near zero: the valve's lag carries this slope past it
            r_lo, r_hi = reachable_speeds(before, up, down)
            reach.append((i, r_lo, r_hi))
            # the speed box within reach; if it has moved further than a step allows (rounding,
            # or valves that deliver more than the model says), the reach's nearest side wins:
            # never a step over the acceleration or deceleration limit
            b_lo, b_hi = boxes[i]
            a = r_lo if r_lo > b_lo else b_lo  # max(b_lo, r_lo), min(b_hi, r_hi)
            b = r_hi if r_hi < b_hi else b_hi
            boxes[i] = ((a, b) if a <= b
                        else (r_lo, r_lo) if before > b_hi else (r_hi, r_hi))
        (slew_lo, slew_hi), (lo0, hi0), (lo1, hi1), (lo2, hi2) = boxes
    else:
        (slew_lo, slew_hi), (lo0, hi0), (lo1, hi1), (lo2, hi2) = speed_boxes
    lo = (lo0, lo1, lo2)
    hi = (hi0, hi1, hi2)
    slew_cap, slew_min = 1.0, 0.0
    slew_ok = True
    released = r_dot == 0.0 and z_dot == 0.0 and slew_rate == 0.0
    if couple_slew:
        if slew_rate > 0.0:
            slew_cap = min(1.0, slew_hi / slew_rate)
            slew_min = max(0.0, slew_lo / slew_rate)
        elif slew_rate < 0.0:
            slew_cap = min(1.0, slew_lo / slew_rate)
            slew_min = max(0.0, slew_hi / slew_rate)
        else:
            slew_ok = slew_lo <= 0.0 <= slew_hi
    p0, p1, p2 = p
    n0, n1, n2 = n
    wanted = (p0 + lambda_pref * n0, p1 + lambda_pref * n1, p2 + lambda_pref * n2)
    # min(max(slew_rate, slew_lo), slew_hi) without the calls (the same value, ties included)
    slew_fixed = slew_lo if slew_lo > slew_rate else slew_rate
    if slew_hi < slew_fixed:
        slew_fixed = slew_hi
    planes = None
    pump_limited = False
    deviated = False
    dpos = dneg = None
    flow = slew_term = 0.0
    if ctrl.pump is not None:
        dpos, dneg = ctrl.pump.displacement(q)
        flow = ctrl.pump.flow
        if couple_slew:
            slew_term = dpos[0] * slew_rate if slew_rate > 0.0 else -dneg[0] * slew_rate
        else:  # the slew motor takes its share first; never more than the whole pump
            slew_flow = dpos[0] * slew_fixed if slew_fixed > 0.0 else -dneg[0] * slew_fixed
            if slew_flow > flow:
                slew_fixed *= flow / slew_flow
                slew_flow = flow
                pump_limited = True
            flow -= slew_flow
        planes = pump_half_planes(p, n, dpos[1:], dneg[1:], flow, slew_term)
    planar: list[float]
    if ctrl.mode == "exact":
        if limited:
            scale, lam, ok = line_saturation(p, n, lo, hi, lambda_pref, slew_min, slew_cap,
                                             planes, strict)
            ok = ok and slew_ok
        else:  # exact_saturation
            scale, lam, _ = line_saturation(p, n, lo, hi, lambda_pref, 0.0, slew_cap, planes,
                                            strict)
            ok = True
        if ok:
            # clipped to the boxes: remove rounding excursions of the order of 1e-16
            v0, v1, v2 = scale * p0 + lam * n0, scale * p1 + lam * n1, scale * p2 + lam * n2
            planar = [hi0 if v0 > hi0 else lo0 if v0 < lo0 else v0,
                      hi1 if v1 > hi1 else lo1 if v1 < lo1 else v1,
                      hi2 if v2 > hi2 else lo2 if v2 < lo2 else v2]
            if planes is not None and scale < slew_cap - 1e-12:
                # the pump set the scale if its flow is used up at the solution
                used = scale * slew_term
                assert dpos is not None and dneg is not None  # set with the pump
                for i in range(3):
                    v = planar[i]
                    used += dpos[i + 1] * v if v > 0.0 else -dneg[i + 1] * v
                pump_limited = used >= flow * (1.0 - 1e-9)
    else:
        paper_planar, scale = paper_saturation(jacobian_rows(ctrl, q), r_dot, z_dot, wanted, lo,
                                               hi)
        planar = list(paper_planar)
        if scale > slew_cap:
            cap = max(slew_cap, 0.0)
            planar = [v * cap / scale for v in planar] if scale > 0.0 else planar
            scale = cap
        if ctrl.pump is not None:  # the paper has no pump: scale the result down uniformly
            assert dpos is not None and dneg is not None  # set with the pump
            used = couple_slew * scale * slew_term
            for i in range(3):
                v = planar[i]
                used += dpos[i + 1] * v if v > 0.0 else -dneg[i + 1] * v
            available = max(flow, 0.0)  # nothing left when the slew took the whole pump
            if used > available:
                planar = [v * available / used for v in planar]
                scale *= available / used
                pump_limited = True
        ok = not limited or (all(lo[i] <= planar[i] <= hi[i] for i in range(3)) and slew_ok
                             and (not couple_slew or slew_min <= scale <= slew_cap))
    if not ok and ctrl.mode == "exact" and limited and not released and not couple_slew:
        # no progress along the command is reachable (a reversal, a command cut faster than
        # the joints brake): stay on the line through the tip along the command, the nearest
        # s below 0 (still going the old way, braking) or above 1 (braking to the command)
        scale, lam, ok = line_saturation(p, n, lo, hi, lambda_pref, -ON_LINE_SCALE, 0.0,
                                         planes, strict)
        if not ok:
            minus_p = (-p0, -p1, -p2)  # s' = −s: the pump's half-planes change the s sign
            minus_planes = None if planes is None else [(-a, b, c) for a, b, c in planes]
            scale, lam, ok = line_saturation(minus_p, n, lo, hi, lambda_pref, -ON_LINE_SCALE,
                                             -1.0, minus_planes, strict)
            scale = -scale
        if ok:
            v0, v1, v2 = scale * p0 + lam * n0, scale * p1 + lam * n1, scale * p2 + lam * n2
            planar = [hi0 if v0 > hi0 else lo0 if v0 < lo0 else v0,
                      hi1 if v1 > hi1 else lo1 if v1 < lo1 else v1,
                      hi2 if v2 > hi2 else lo2 if v2 < lo2 else v2]
            scale = 0.0 if scale < 0.0 else 1.0  # the progress reported: none, or all of it
    if not ok:
        if released:  # brake all joints in proportion: the tip stops along its path
            assert state is not None  # only the acceleration-limited step can fail
            prev = state.speed
            steps = max(abs(prev[i]) / (ctrl.decel_limits[i] * ctrl.dt) for i in range(4))
            keep = max(0.0, 1.0 - 1.0 / steps) if steps > 0.0 else 0.0
            planar = [min(max(keep * prev[i + 1], lo[i]), hi[i]) for i in range(3)]
            slew_fixed = min(max(keep * prev[0], slew_lo), slew_hi)
        else:
            if couple_slew:  # the slew leaves the tip command: clipped on its own
                slew_fixed = min(max(slew_rate, slew_lo), slew_hi)
            planar = list(box_least_squares(*_line_rows(jacobian_rows(ctrl, q), r_dot, z_dot),
                                            lo, hi))
        slew_flow = 0.0
        if couple_slew and dpos is not None and dneg is not None:  # not yet taken from the pump
            slew_flow = dpos[0] * slew_fixed if slew_fixed > 0.0 else -dneg[0] * slew_fixed
        planar, pump_limited = _pump_shrink(planar, lo, hi, dpos, dneg, flow, slew_flow)
        deviated = True
        scale = 0.0
    if singular and ctrl.mode == "exact" and not deviated and r_dot * r_dot + z_dot * z_dot > 0.0:
        # P is only approximate in the singular band: measure the tip velocity J q̇ and never
        # move the tip against the command (stop instead, or brake as far as the boxes allow);
        # the scale reported is the progress along the command actually made
        jac = jacobian_rows(ctrl, q)
        along = ((jac[0][0] * planar[0] + jac[0][1] * planar[1] + jac[0][2] * planar[2]) * r_dot
                 + (jac[1][0] * planar[0] + jac[1][1] * planar[1] + jac[1][2] * planar[2])
                 * z_dot) / (r_dot * r_dot + z_dot * z_dot)
        if along < 0.0:
            planar = [min(max(0.0, lo[i]), hi[i]) for i in range(3)]
            deviated = limited and any(v != 0.0 for v in planar)
            along = 0.0
        scale = min(scale, along)
    # Cartesian mode: s·slew_rate is within the slew box but for rounding; clip it there
    if couple_slew and not deviated:
        slew = scale * slew_rate
        slew = slew_lo if slew_lo > slew else slew  # min(max(·, slew_lo), slew_hi)
        if slew_hi < slew:
            slew = slew_hi
    else:
        slew = slew_fixed
    v0, v1, v2 = planar
    speeds = (slew, v0, v1, v2)
    # every value finite (a comparison is False for NaN)
    if not (-_INF < slew < _INF and -_INF < v0 < _INF and -_INF < v1 < _INF
            and -_INF < v2 < _INF and -_INF < scale < _INF):
        speeds, scale, singular = (0.0, 0.0, 0.0, 0.0), 0.0, True
    saturated = (_at_limit(speeds[0], speed_boxes[0]), _at_limit(speeds[1], speed_boxes[1]),
                 _at_limit(speeds[2], speed_boxes[2]), _at_limit(speeds[3], speed_boxes[3]))
    blocked = (_blocked(slew_rate, speed_boxes[0]), _blocked(wanted[0], speed_boxes[1]),
               _blocked(wanted[1], speed_boxes[2]), _blocked(wanted[2], speed_boxes[3]))
    accel_hit = False
    if state is not None:
        if limited:
            prev = state.speed
            for i, reach_lo, reach_hi in reach:
                change = speeds[i] - prev[i]
                if (change >= (reach_hi - prev[i]) * AT_LIMIT
                        or -change >= (prev[i] - reach_lo) * AT_LIMIT):
                    accel_hit = True
                    break
        state.speed[:] = speeds
        if ctrl.valve_model:
            advance_valves(ctrl, state, speeds, ctrl.dt)
    return _new_result(StepResult, (speeds, scale, saturated, blocked, singular, d3_sched,
                                    pump_limited, accel_hit, deviated))


def _line_rows(jac: tuple[tuple[float, ...], tuple[float, ...]], r_dot: float, z_dot: float
               ) -> tuple[tuple[tuple[float, ...], tuple[float, ...]], tuple[float, float]]:
    """The least-squares problem of a command no joint speeds can follow: the tip velocity's
    components along the command u and across it, J q̇ ≈ (|ẋ| u), the across one weighted by
    :data:`OFF_LINE_WEIGHT` (the tip brakes its motion off the line first, then makes what
    progress it can). Returns (rows, target) for :func:`box_least_squares`; the plain rows
    and the command for a zero planar command."""
    speed = math.sqrt(r_dot * r_dot + z_dot * z_dot)
    if speed == 0.0:
        return jac, (r_dot, z_dot)
    ur, uz = r_dot / speed, z_dot / speed
    along = tuple(ur * jac[0][k] + uz * jac[1][k] for k in range(3))
    across = tuple(OFF_LINE_WEIGHT * (uz * jac[0][k] - ur * jac[1][k]) for k in range(3))
    return (along, across), (speed, 0.0)


def _pump_shrink(planar: list[float], lo: tuple[float, ...], hi: tuple[float, ...], dpos, dneg,
                 flow: float, slew_term: float) -> tuple[list[float], bool]:
    """``planar`` moved towards each box's smallest speed until the pump can feed it (the
    flow is linear along that segment). Returns (speeds, pump_limited)."""
    if dpos is None:
        return planar, False
    least = [min(max(0.0, lo[i]), hi[i]) for i in range(3)]

    def used(v: list[float]) -> float:
        total = slew_term
        for i in range(3):
            total += dpos[i + 1] * v[i] if v[i] > 0.0 else -dneg[i + 1] * v[i]
        return total

    full, floor = used(planar), used(least)
    if full <= flow:
        return planar, False
    if floor >= flow:  # the pump cannot even feed the slowest speeds the bounds allow
        factor = flow / floor if floor > 0.0 else 0.0
        return [v * factor for v in least], True
    sigma = (flow - floor) / (full - floor)
    return [least[i] + sigma * (planar[i] - least[i]) for i in range(3)], True


def _blocked(wanted: float, box: tuple[float, float]) -> bool:
    return (wanted > 0.0 and box[1] == 0.0) or (wanted < 0.0 and box[0] == 0.0)


def _at_limit(value: float, box: tuple[float, float]) -> bool:
    lo, hi = box
    return (value > 0.0 and hi > 0.0 and value >= hi * AT_LIMIT) or (
        value < 0.0 and lo < 0.0 and value <= lo * AT_LIMIT)


def cartesian_to_cylindrical(theta_slew: float, radius: float, x_dot: float, y_dot: float,
                             min_radius: float = 0.05,
                             lateral: float = 0.0) -> tuple[float, float]:
    """(ṙ, θ̇0) from a Cartesian tip command (eqs. 6-7). radius: the tip's r in the arm's plane
    [m]; lateral: the arm plane's offset ℓ from the slewing axis [m]. The tip is at
    R(θ0)·(r, ℓ), so R(−θ0)·(ẋ, ẏ) = (ṙ − ℓ θ̇0, r θ̇0). Near r = 0 (below ``min_radius``
    [m]) θ̇0 is computed at ``min_radius`` to stay bounded."""
    s0, c0 = math.sin(theta_slew), math.cos(theta_slew)
    slew_rate = (-s0 * x_dot + c0 * y_dot) / max(radius, min_radius)
    r_dot = c0 * x_dot + s0 * y_dot + lateral * slew_rate
    return r_dot, slew_rate


def control_steps(ctrl: Controller, q: np.ndarray, r_dot: np.ndarray, z_dot: np.ndarray,
                  slew_rate: np.ndarray, couple_slew: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Memoryless :func:`control_step` for N states at once: q (N, 4), commands and couple_slew
    (N,) → (joint speeds (N, 4), scales (N,)), equal bit for bit to calling control_step per
    row (tests/test_control.py proves it; the same IEEE operations in the same order, the
    trigonometry from :mod:`math`).

    numpy carries the common case (exact saturation, with or without the pump, off the
    singular band, every null-vector component beyond ``NULL_EPS``); the other rows, and every
    row in paper mode, are handed to control_step itself."""
    q = np.asarray(q, dtype=float)
    rd, zd, sr = (np.asarray(v, dtype=float) for v in (r_dot, z_dot, slew_rate))
    couple = np.asarray(couple_slew, dtype=bool)
    count = len(q)
    speeds, scale = np.zeros((count, 4)), np.zeros(count)
    window = np.array(ctrl.sensor_window)  # (4, 2)
    with np.errstate(invalid="ignore"):
        faulty = ~np.all((q >= window[:, 0]) & (q <= window[:, 1]), axis=1)
    if ctrl.mode == "exact":
        with np.errstate(all="ignore"):  # rows left to control_step may divide by zero
            slow = _batch_rows(ctrl, q, rd, zd, sr, couple, speeds, scale)
    else:
        slow = np.arange(count)
    if faulty.any():  # a position sensor beyond its joint's range: the step stops
        speeds[faulty] = 0.0  # (rows left to control_step stop there too)
        scale[faulty] = 0.0
    for k in slow.tolist():
        qk = q[k].tolist()
        res = control_step(ctrl, (qk[0], qk[1], qk[2], qk[3]), float(rd[k]), float(zd[k]),
                           float(sr[k]), bool(couple[k]))
        speeds[k] = res.joint_speed
        scale[k] = res.scale
    return speeds, scale


def _math(fn, *arrays: np.ndarray) -> np.ndarray:
    """``fn`` of :mod:`math` element by element (the scalar step's exact values)."""
    return np.fromiter(map(fn, *(a.tolist() for a in arrays)), float, len(arrays[0]))


def _min(x, y) -> np.ndarray:
    """Python's min(x, y) element by element: y where y < x, else x."""
    return np.where(y < x, y, x)


def _max(x, y) -> np.ndarray:
    """Python's max(x, y) element by element: y where y > x, else x."""
    return np.where(y > x, y, x)


def _speed_boxes(ctrl: Controller, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """:func:`speed_box` of every joint for N states (N, 4): per joint (lo, hi), (N,) each."""
    out = []
    for i in range(4):
        pos = q[:, i]
        to_upper = ctrl.upper[i] - pos
        to_lower = pos - ctrl.lower[i]
        if ctrl.accel[i] < math.inf:
            accel = ctrl.decel_limits[i]
            step = accel * ctrl.dt
            reach_lo, reach_hi = ctrl.braking_reach[i]
            lo = np.where(to_lower >= reach_lo, -ctrl.speed_neg[i],
                          -_min(ctrl.speed_neg[i], _braking_speeds(to_lower, accel, step)))
            hi = np.where(to_upper >= reach_hi, ctrl.speed_pos[i],
                          _min(ctrl.speed_pos[i], _braking_speeds(to_upper, accel, step)))
        else:
            width = ctrl.braking_zone[i]
            # at most to the limit in one period (see _box)
            lo = -_min(ctrl.speed_neg[i] * _tapers(to_lower, width),
                       np.maximum(to_lower, 0.0) / ctrl.dt)
            hi = _min(ctrl.speed_pos[i] * _tapers(to_upper, width),
                      np.maximum(to_upper, 0.0) / ctrl.dt)
        out.append((lo, hi))
    return out


def _braking_speeds(distance: np.ndarray, accel: float, step: float) -> np.ndarray:
    """:func:`braking_speed` element by element."""
    dt = step / accel
    unit = step * dt
    d = np.maximum(distance, 0.0)
    m = np.floor(0.5 * (np.sqrt(1.0 + 8.0 * d / unit) - 1.0))
    return np.where(distance <= 0.0, 0.0, (d / dt + 0.5 * step * m * (m + 1.0)) / (m + 1.0))


def _tapers(distance: np.ndarray, width: float) -> np.ndarray:
    """The taper of :func:`_box` (no acceleration limit) element by element."""
    if width <= 0.0:
        return np.where(distance <= 0.0, 0.0, 1.0)
    inside = _max(distance / width, CREEP)
    return np.where(distance <= 0.0, 0.0, np.where(distance >= width, 1.0, inside))


def _batch_rows(ctrl: Controller, q: np.ndarray, rd: np.ndarray, zd: np.ndarray,
                sr: np.ndarray, couple: np.ndarray, speeds: np.ndarray,
                scale: np.ndarray) -> np.ndarray:
    """:func:`control_steps`' numpy path (exact mode, no memory): fills ``speeds``
    and ``scale`` in place and returns the indices of the rows it leaves to control_step."""
    geo = ctrl.geometry
    t1, t2, d3 = q[:, 1], q[:, 2], q[:, 3]
    fallback = ~(ctrl.jib_length + d3 >= MIN_REACH)
    fallback |= ~np.isfinite(q[:, 0] + q[:, 1] + t2 + d3 + rd + zd + sr)  # control_step's test
    s1, c1 = _math(math.sin, t1), _math(math.cos, t1)
    t12 = t1 + t2
    s12, c12 = _math(math.sin, t12), _math(math.cos, t12)
    # the tip (kinematics.tip_scalar) and its horizontal radius
    d1, e1 = geo.boom_length, geo.jib_joint_offset
    along = geo.jib_length + d3 + geo.tool_along
    h = geo.extension_offset + geo.tool_normal
    br, bz = d1 * s1 - e1 * c1, d1 * c1 + e1 * s1
    wr, wz = along * s12 - h * c12, along * c12 + h * s12
    r = geo.pivot_offset + br + wr
    z = geo.column_height + bz + wz
    radius = r if geo.lateral_offset == 0.0 else _math(math.hypot, r,
                                                        np.full(len(r), geo.lateral_offset))
    d3_sched, f, g = _schedule_rows(ctrl.schedule, r, z)
    # the planar law (planar_law, _planar_law_offsets)
    if ctrl.has_offsets:
        lengths = _math(math.hypot, br, bz) * _math(math.hypot, wr, wz)
        det = br * wz - bz * wr
        fallback |= np.abs(-det / lengths) < SINGULAR_SIN
        k = (br + wr) * s12 + (bz + wz) * c12
        p = ((along * f - wr) * rd + (along * g - wz) * zd) / det, \
            ((br + wr - k * f) * rd + (bz + wz - k * g) * zd) / det, f * rd + g * zd
        norm = np.sqrt(along * along + k * k + det * det)
        n = (along / norm, -k / norm, det / norm)
    else:
        reach = ctrl.jib_length + d3
        s2, c2 = _math(math.sin, t2), _math(math.cos, t2)
        fallback |= np.abs(s2) < SINGULAR_SIN
        den = d1 * s2
        k = d1 * c2 + reach
        p = (((s12 - f) * rd + (c12 - g) * zd) / den,
             ((f * k - d1 * s1 - reach * s12) * rd + (g * k - d1 * c1 - reach * c12) * zd)
             / (den * reach), f * rd + g * zd)
        n1, n2, n3 = reach, -k, -d1 * reach * s2
        norm = np.sqrt(n1 * n1 + n2 * n2 + n3 * n3)
        n = (n1 / norm, n2 / norm, n3 / norm)
    tangential = radius * sr
    cap = ctrl.tracking_share * np.sqrt(rd * rd + zd * zd + tangential * tangential)
    track = ctrl.tracking_gain * (d3_sched - d3)
    track = np.where(track > cap, cap, np.where(track < -cap, -cap, track))
    lambda_pref = track / n[2]
    # saturate: the speed boxes, the slew's cap on the scale, exact saturation
    boxes = _speed_boxes(ctrl, q)
    slew_lo, slew_hi = boxes[0]
    lo = [boxes[i + 1][0] for i in range(3)]
    hi = [boxes[i + 1][1] for i in range(3)]
    up = np.where(sr > 0.0, slew_hi / sr, slew_lo / sr)
    slew_cap = np.where(couple & (sr != 0.0), _min(1.0, up), 1.0)
    for i in range(3):
        fallback |= (n[i] >= -NULL_EPS) & (n[i] <= NULL_EPS)
    slew_fixed = _min(_max(sr, slew_lo), slew_hi)
    planes = None
    if ctrl.pump is not None:
        slew_fixed, planes = _pump_rows(ctrl.pump, q, p, n, sr, couple, slew_fixed)
    s, lam = _exact_rows(p, n, lo, hi, lambda_pref, slew_cap, planes)
    planar = []
    for i in range(3):
        v = s * p[i] + lam * n[i]
        planar.append(np.where(v > hi[i], hi[i], np.where(v < lo[i], lo[i], v)))
    slew = np.where(couple, _min(_max(s * sr, slew_lo), slew_hi), slew_fixed)
    out = np.stack([slew, *planar], axis=1)
    finite = np.all(np.isfinite(out), axis=1) & np.isfinite(s)
    speeds[:] = np.where(finite[:, None], out, 0.0)
    scale[:] = np.where(finite, s, 0.0)
    return np.flatnonzero(fallback)


def _displacements(pump: PumpModel, q: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """:meth:`PumpModel.displacement` for N states (N, 4): (D⁺, D⁻) per joint, (N,) each, with
    :meth:`CylinderGeometry.length_lever`'s operations (its trigonometry from :mod:`math`)."""
    pos, neg = [], []
    for i, model in enumerate(pump.joints):
        if not isinstance(model, CylinderGeometry):
            big, small = model.displacement(0.0)
            pos.append(np.full(len(q), big))
            neg.append(np.full(len(q), small))
            continue
        a, b = model.a, model.b
        gamma = q[:, i] + model.gamma0
        length = np.sqrt(np.abs(a * a + b * b - 2.0 * a * b * _math(math.cos, gamma)))
        lever = a * b * _math(math.sin, gamma) / (length + (length == 0.0))
        mag = np.abs(lever)
        big, small = model.piston * mag, model.annulus * mag
        extends = lever >= 0.0
        pos.append(np.where(extends, big, small))
        neg.append(np.where(extends, small, big))
    return pos, neg


#: a half-plane α s + β λ ≤ γ for N rows: (α, β, γ), (N,) each
_Plane = tuple[np.ndarray, np.ndarray, np.ndarray]


def _pump_rows(pump: PumpModel, q: np.ndarray, p, n, sr: np.ndarray, couple: np.ndarray,
               slew_fixed: np.ndarray) -> tuple[np.ndarray, list[_Plane]]:
    """:func:`saturate`'s pump for N memoryless rows: the slew's share (the cylindrical slew
    cut to the whole pump) and :func:`pump_half_planes`. Returns (the cylindrical slew speed
    [rad/s] (N,), the 8 half-planes (α, β, γ), (N,) each)."""
    dpos, dneg = _displacements(pump, q)
    flow = pump.flow
    slew_term = np.where(couple, np.where(sr > 0.0, dpos[0] * sr, -dneg[0] * sr), 0.0)
    slew_flow = np.where(slew_fixed > 0.0, dpos[0] * slew_fixed, -dneg[0] * slew_fixed)
    over = ~couple & (slew_flow > flow)
    slew_fixed = np.where(over, slew_fixed * (flow / slew_flow), slew_fixed)
    gamma = np.where(couple, flow, np.where(over, flow - flow, flow - slew_flow))
    # pump_half_planes, element by element
    neg0, neg1, neg2 = -dneg[1], -dneg[2], -dneg[3]
    pos0, pos1, pos2 = dpos[1], dpos[2], dpos[3]
    a_lo, a_hi = slew_term + neg0 * p[0], slew_term + pos0 * p[0]
    b_lo, b_hi = 0.0 + neg0 * n[0], 0.0 + pos0 * n[0]
    a1, a2 = neg1 * p[1], pos1 * p[1]
    b1, b2 = neg1 * n[1], pos1 * n[1]
    alpha = (a_lo + a1, a_hi + a1, a_lo + a2, a_hi + a2)
    beta = (b_lo + b1, b_hi + b1, b_lo + b2, b_hi + b2)
    planes: list[_Plane] = []
    for c in (neg2, pos2):
        ap, bn = c * p[2], c * n[2]
        planes += [(alpha[k] + ap, beta[k] + bn, gamma) for k in range(4)]
    return slew_fixed, planes


def _schedule_rows(schedule: Schedule, r: np.ndarray, z: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(d3, f, g) of ``schedule.evaluate_scalar`` at N points: the table twin's numpy lookup
    (the same operations), any other schedule point by point."""
    from boomtool.core.tables import TableTwinSchedule

    if isinstance(schedule, TableTwinSchedule):
        value = schedule.evaluate(r, z)
        return value.d3, value.d3_dr, value.d3_dz
    rows = np.array([schedule.evaluate_scalar(a, b) for a, b in zip(r.tolist(), z.tolist(),
                                                                     strict=True)])
    return rows[:, 0], rows[:, 1], rows[:, 2]


def _exact_rows(p, n, lo, hi, lambda_pref: np.ndarray, s_max: np.ndarray,
                half_planes: list[_Plane] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`exact_saturation` (not strict) element by element, for null components beyond
    NULL_EPS: (s, λ), (N,) each. half_planes: (α, β, γ), (N,) each, as exact_saturation's;
    each row's lines in the scalar's order (a line a row does not have is masked out)."""
    count = len(s_max)
    # (a, b, 1 + |b|, the rows that have the line: a mask, or None for every row) per line
    lower: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]] = []
    upper: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]] = []
    for i in range(3):
        b = -p[i] / n[i]
        size = 1.0 + np.abs(b)
        positive = n[i] > 0.0
        lower.append((np.where(positive, lo[i], hi[i]) / n[i], b, size, None))
        upper.append((np.where(positive, hi[i], lo[i]) / n[i], b, size, None))
    s_best, s_low = s_max, np.zeros(count)
    feasible = np.ones(count, dtype=bool)
    for alpha, beta, gamma in half_planes or ():
        null = (beta >= -NULL_EPS) & (beta <= NULL_EPS)
        ratio = gamma / alpha
        s_best = np.where(null & (alpha > 0.0) & (ratio < s_best), ratio, s_best)
        s_low = np.where(null & (alpha < 0.0) & (ratio > s_low), ratio, s_low)
        feasible &= ~(null & (alpha == 0.0) & (gamma < 0.0))
        b = -alpha / beta
        line = (gamma / beta, b, 1.0 + np.abs(alpha / beta))
        upper.append((*line, ~null & (beta > 0.0)))
        lower.append((*line, ~null & ~(beta > 0.0)))
    for k, (a_lo, b_lo, m_lo, in_lo) in enumerate(lower):
        for j, (a_hi, b_hi, m_hi, in_hi) in enumerate(upper):
            if k == j and k >= 3:  # a half-plane is a lower or an upper line, never both
                continue
            slope = b_lo - b_hi
            tol = PARALLEL_EPS * (m_lo + m_hi - 1.0)
            crossing = (a_hi - a_lo) / slope
            above, below = slope > tol, slope < -tol
            parallel_ok = (above | below
                           | ~(a_lo > a_hi + FEASIBLE_EPS * (1.0 + np.abs(a_lo) + np.abs(a_hi))))
            pair = _both(in_lo, in_hi)
            if pair is not None:
                above, below, parallel_ok = above & pair, below & pair, parallel_ok | ~pair
            s_best = np.where(above & (crossing < s_best), crossing, s_best)
            s_low = np.where(below & (crossing > s_low), crossing, s_low)
            feasible &= parallel_ok
    ok = feasible & (s_low <= s_best + FEASIBLE_EPS * (1.0 + _min(np.abs(s_best), 1e300)))
    s_best = np.where(s_best < s_low, s_low, s_best)
    lam_lo = np.full(count, -math.inf)
    lam_hi = np.full(count, math.inf)
    for a, b, _, mask in lower:
        line = a + b * s_best
        better = line > lam_lo
        lam_lo = np.where(better if mask is None else better & mask, line, lam_lo)
    for a, b, _, mask in upper:
        line = a + b * s_best
        better = line < lam_hi
        lam_hi = np.where(better if mask is None else better & mask, line, lam_hi)
    lam = np.where(lam_lo > lam_hi, 0.5 * (lam_lo + lam_hi),
                   np.where(lambda_pref < lam_lo, lam_lo,
                            np.where(lambda_pref > lam_hi, lam_hi, lambda_pref)))
    lam = np.where(np.isfinite(lam), lam, 0.0)
    return np.where(ok, s_best, 0.0), np.where(ok, lam, 0.0)


def _both(x: np.ndarray | None, y: np.ndarray | None) -> np.ndarray | None:
    """x & y for optional masks (None: every row)."""
    if x is None:
        return y
    return x if y is None else x & y
