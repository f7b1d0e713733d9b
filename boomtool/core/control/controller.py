"""The controller's constants from a spec: :class:`ControllerConstants` (what the C and ST
exports carry) and :class:`Controller` (with the schedule), the pump model.

Part of :mod:`boomtool.core.control` (see its docstring for the law).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, fields
from functools import cached_property
from typing import TYPE_CHECKING

from boomtool.core.control.boxes import BoxParams, _box, _braking_distance
from boomtool.core.control.constants import BRAKING_MARGIN, RANGE_MARGIN
from boomtool.core.errors import SimulationError
from boomtool.core.hydraulics import JointActuator, joint_actuators
from boomtool.core.schedule import Schedule, make_schedule
from boomtool.core.spec import GEOMETRY_OFFSETS, JOINT_NAMES, BoomSpec, Geometry

if TYPE_CHECKING:
    from boomtool.core.control.constants import SaturationMode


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


@dataclass(frozen=True)
class ControllerConstants:
    """Every per-boom constant of the control step, read from a spec once: what
    :meth:`Controller.from_spec` uses and what the exporters (C, Structured Text, A2L
    calibration) format. SI; tuples in joint order (slew, boom, jib, extension).

    column_height, boom_length, jib_length [m]; lower, upper: position limits [rad | m];
    speed_pos, speed_neg: speed limits (> 0) [rad/s | m/s]; braking_zone [rad | m]; accel:
    acceleration limits [rad/s² | m/s²] (inf: none); decel: deceleration limits (inf: the
    same as accel); tracking_gain k [1/s]; tracking_share [1];
    tip_accel [m/s²], tip_jerk [m/s³], tip_decel [m/s²] (while the commanded speed falls) of
    the tip ramp (inf: none); dead_band, expo: joystick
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
    tip_decel: float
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

        def per_joint(values: Iterable[float]) -> tuple[float, float, float, float]:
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
            tip_decel=math.inf if control.tip_decel is None else control.tip_decel,
            dead_band=control.dead_band,
            expo=control.expo,
            pump=PumpModel.from_spec(spec),
            offsets=tuple(getattr(spec.geometry, name) for name in GEOMETRY_OFFSETS),
            **_valve_model(spec),
        )

    @property
    def ramp(self) -> bool:
        """True when the tip command is ramped (a tip acceleration, jerk or deceleration
        limit)."""
        return (math.isfinite(self.tip_accel) or math.isfinite(self.tip_jerk)
                or math.isfinite(self.tip_decel))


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
        return self.tip_accel < math.inf or self.tip_jerk < math.inf or self.tip_decel < math.inf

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
    def box_params(self) -> tuple[BoxParams, ...]:
        """Per joint what :func:`speed_box` needs, read once: (lower, upper, speed_neg,
        speed_pos, False, braking_zone, dt) without an acceleration limit, (lower, upper,
        speed_neg, speed_pos, True, deceleration limit, its step b·dt, braking_reach lo, hi)
        with one [rad | m, rad/s | m/s, rad/s² | m/s²]."""
        out: list[BoxParams] = []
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


def speed_box(ctrl: Controller, q: tuple[float, ...], index: int) -> tuple[float, float]:
    """(lo, hi) speed bounds of joint ``index`` at position q[index]: lo ≤ 0 ≤ hi. With an
    acceleration limit the bound near a position limit is the braking speed
    (:func:`braking_speed`, at the deceleration limit), else the linear braking zone, and
    never more than reaches the limit in one period (distance / dt: without a braking zone a
    joint a hair off its stop would else be sent back into it at full speed, and chatter)."""
    return _box(ctrl.box_params[index], q[index])
