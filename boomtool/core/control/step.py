"""One control step (:func:`control_step`) and the tip command's ramp (:func:`ramp_command`).

Part of :mod:`boomtool.core.control` (see its docstring for the law).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from boomtool.core.control.boxes import braking_speed
from boomtool.core.control.constants import BRAKING_MARGIN, DT_MAX, DT_MIN, MIN_REACH
from boomtool.core.control.law import _planar_law
from boomtool.core.control.saturation import saturate
from boomtool.core.control.state import StepResult, undelivered
from boomtool.core.kinematics import arm_scalar

if TYPE_CHECKING:
    from boomtool.core.control.controller import Controller
    from boomtool.core.control.state import StepState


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
    command with an acceleration of at most ``ctrl.tip_accel`` (``ctrl.tip_decel`` while the
    commanded speed falls: the new command is slower than the ramped one; inf lets it drop at
    once, and the joints' own deceleration limits stop the tip) whose change per step is at most
    ``ctrl.tip_jerk``·dt, braking its acceleration in time (|a| ≤ √(2 j |Δv|)) so it does not
    overshoot (:func:`braking_speed` applied to the velocity gap). Updates ``state.tip`` and
    ``state.tip_rate``; returns (ṙ, ż, θ̇0)."""
    dt = ctrl.dt
    rad = max(radius, 0.05)
    goal = (r_dot, z_dot, slew_rate * rad)
    tip, rate = state.tip, state.tip_rate
    d = [goal[i] - tip[i] for i in range(3)]
    gap = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    goal_size = math.sqrt(goal[0] * goal[0] + goal[1] * goal[1] + goal[2] * goal[2])
    tip_size = math.sqrt(tip[0] * tip[0] + tip[1] * tip[1] + tip[2] * tip[2])
    limit = ctrl.tip_decel if goal_size < tip_size else ctrl.tip_accel
    want = min(limit, gap / dt)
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
