"""What the step remembers between calls (:class:`StepState`), its result, and the valve model
the law brakes ahead of (undelivered motion, the dead-band jump).

Part of :mod:`boomtool.core.control` (see its docstring for the law).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

if TYPE_CHECKING:
    from boomtool.core.control.controller import ControllerConstants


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
