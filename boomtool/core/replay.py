"""Replaying recorded joystick input through the control step and the plant: the operator's
trace (:class:`JoystickTrace`), a late control task (:class:`TaskTiming`) and
:func:`replay_joystick`. The cycle driver and the per-step motion are
:mod:`boomtool.core.simulate`'s.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from boomtool.core.backend import StepBackend, step_for
from boomtool.core.budget import check_replay
from boomtool.core.control import (
    Controller,
    SaturationMode,
    StepResult,
    StepState,
    cartesian_to_cylindrical,
)
from boomtool.core.errors import SimulationError
from boomtool.core.kinematics import (
    tip_scalar,
    world_scalar,
)
from boomtool.core.loads import LoadHolding
from boomtool.core.plant import Plant, ValveDynamics
from boomtool.core.schedule import Schedule, make_schedule
from boomtool.core.simulate import (
    SERIES_COLUMNS,
    CycleResult,
    SegmentResult,
    _Motion,
    _series,
    check_period,
    initial_state,
)
from boomtool.core.spec import JOINT_NAMES, BoomSpec

#: Joystick modes of a recorded trace and their deflection columns (docs/control.md, "Actuators
#: and recorded joystick input").
JOYSTICK_MODES: dict[str, tuple[str, str, str]] = {
    "cylindrical": ("radial", "vertical", "slew"),
    "cartesian": ("x", "y", "vertical"),
}


@dataclass(frozen=True)
class JoystickTrace:
    """Recorded operator input: sample times t [s], shape (n,), strictly increasing from 0;
    deflections in [−1, 1], shape (n, 3), in the columns of ``JOYSTICK_MODES[mode]``; held from
    one sample to the next."""

    mode: str
    t: np.ndarray
    deflection: np.ndarray


@dataclass(frozen=True)
class JoystickResult:
    """A replayed trace: the run as one segment (start/end tip points, duration, figures) and
    its series (``SERIES_COLUMNS``; path_error_m against the commanded tip path,
    :mod:`boomtool.core.tip_path`); release_drift_m: the largest distance the tip moved from
    where it was when the joystick was released (every shaped deflection 0) [m]."""

    run: CycleResult
    release_drift_m: float


@dataclass(frozen=True)
class TaskTiming:
    """When the control task runs, for a late or uneven ECU: each period is the nominal one
    × (1 + U(−jitter, +jitter)), and a period that contains a time of ``stalls`` [s] lasts
    that stall's length more [s]; the plant runs in ``substeps`` ticks per nominal period and
    the step is told the period it actually had. Seeded: the same timing gives the same run."""

    jitter: float = 0.0
    stalls: tuple[tuple[float, float], ...] = ()
    seed: int = 0
    substeps: int = 10


def replay_joystick(spec: BoomSpec, trace: JoystickTrace, start: tuple[float, float],
                    speed: float, mode: SaturationMode = "exact", dt: float = 1e-3,
                    slew: float = 0.0, *, dynamics: ValveDynamics | None = None,
                    timing: TaskTiming | None = None, schedule: Schedule | None = None,
                    until_settled: bool = False, path_error: bool = True,
                    backend: StepBackend | None = None) -> JoystickResult:
    """Drive the boom with recorded joystick deflections from tip position ``start`` = (r, z)
    [m] at slew angle ``slew`` [rad]. Each deflection goes through the spec's dead band and curve
    (:func:`boomtool.core.control.shape_deflection`); full deflection commands ``speed`` [m/s] along
    r/z/x/y and the slew's speed limit about the slew axis (cylindrical mode). Cartesian mode:
    (x, y) in the base frame, converted by eqs. 6-7, slewing coupled to the tip.

    dynamics: the valves (default the spec's own); timing: a late or uneven control task
    (default: the step runs every dt); until_settled: end early once the joystick has been
    released for good (no later deflection), the step commands zero and the valves are empty;
    path_error: measure the path error against the integrated command (else 0; it costs
    about a fifth of the run); backend: the control step's implementation (default the
    Python step), on the schedule it carries."""
    from boomtool.core.control import shape_deflection

    impl = step_for(backend, spec)
    if impl.schedule is not None:
        if mode != "exact":
            raise SimulationError(f"the {impl.name} control step runs exact saturation only "
                                  f"(mode {mode!r})")
        schedule = impl.schedule

    if schedule is None:
        if spec.schedule is None:
            raise SimulationError(f"{spec.name}: the spec has no d3 schedule; run `boomtool fit`")
        schedule = make_schedule(spec.schedule)
    if trace.mode not in JOYSTICK_MODES:
        raise SimulationError(f"unknown joystick mode {trace.mode!r}")
    check_period(dt)
    substeps = timing.substeps if timing is not None else 1
    tick = dt / substeps
    check_replay(float(trace.t[-1]), tick)  # before any work (a trace may say t = 1e308 s)
    ctrl = Controller.from_spec(spec, schedule, mode, dt=dt)
    motion = _Motion(Plant(spec if dynamics is None else dynamics, tick), ctrl, tick,
                     impl.valve, LoadHolding.of(spec))
    step_function = impl.step
    periods = _task_periods(timing, dt, float(trace.t[-1])) if timing is not None else None
    period_ctrl: dict[int, Controller] = {substeps: ctrl}
    state = StepState()
    q = list(initial_state(spec, schedule, start[0], start[1], slew))
    geo = ctrl.geometry
    cfg = spec.control
    steps = round(float(trace.t[-1]) / tick) + 1
    active = np.flatnonzero(np.any(np.abs(trace.deflection) > cfg.dead_band, axis=1))
    last_active = float(trace.t[active[-1] + 1]) if active.size and active[-1] + 1 < len(
        trace.t) else (math.inf if active.size else 0.0)
    rows: list[tuple[float, ...]] = []
    sat_time = [0.0] * 4
    accel_s = deviated_s = pump_s = singular_s = drift = 0.0
    min_scale = 1.0
    released_at: tuple[float, float, float] | None = None
    k_sample = 0
    slew_max = max(spec.joints["slew"].speed_pos, spec.joints["slew"].speed_neg)
    command: tuple[float, float, float, int] = (0.0, 0.0, 0.0, 0)
    res: StepResult | None = None
    next_task = tasks = last_task = 0
    shaped: tuple[float, ...] | None = None
    tip_points: list[tuple[float, float, float]] = []
    velocity: list[tuple[float, float, float]] = []
    for step in range(steps):
        t = step * tick
        r, z = tip_scalar(geo, q[1], q[2], q[3])
        x, y = world_scalar(geo, q[0], r)
        if res is None or step >= next_task:
            sample = k_sample
            while k_sample + 1 < len(trace.t) and trace.t[k_sample + 1] <= t + 1e-12:
                k_sample += 1
            if shaped is None or sample != k_sample:
                shaped = tuple(shape_deflection(float(v), cfg.dead_band, cfg.expo)
                               for v in trace.deflection[k_sample])
            a, b, c = shaped
            if trace.mode == "cylindrical":
                command = (a * speed, b * speed, c * slew_max, 0)
                wanted = (a * speed, 0.0, b * speed)  # (r, -, z), as tip_points
            else:
                r_dot, slew_rate = cartesian_to_cylindrical(q[0], r, a * speed, b * speed,
                                                            lateral=geo.lateral_offset)
                command = (r_dot, c * speed, slew_rate, 1)
                wanted = (a * speed, b * speed, c * speed)
            # the step is told the time since its last run, as an ECU measures it
            elapsed = step - last_task if tasks else substeps
            step_ctrl = period_ctrl.get(elapsed)
            if step_ctrl is None:
                step_ctrl = period_ctrl[elapsed] = dataclasses.replace(ctrl, dt=elapsed * tick)
            res = step_function(step_ctrl, tuple(q), command[0], command[1], command[2],
                                bool(command[3]), state)
            last_task = step
            next_task = step + (substeps if periods is None else
                                periods[min(tasks, len(periods) - 1)])
            tasks += 1
        if command[0] == 0.0 and command[1] == 0.0 and command[2] == 0.0:
            if released_at is None:
                released_at = (x, y, z)
            drift = max(drift, math.dist(released_at, (x, y, z)))
        else:
            released_at = None
        speeds = res.joint_speed
        q0, q1, q2, q3 = q
        achieved, acc, cmd_acc = motion.advance(q, speeds)
        for i in range(4):
            if res.saturated[i]:
                sat_time[i] += tick
        accel_s += tick * res.accel_limited
        deviated_s += tick * res.deviated
        pump_s += tick * res.pump_limited
        singular_s += tick * res.singular
        if not res.deviated:
            min_scale = min(min_scale, res.scale)
        if path_error:
            tip_points.append((r, 0.0, z) if trace.mode == "cylindrical" else (x, y, z))
            velocity.append(wanted)
        rows.append((t, 0, q0, q1, q2, q3, *achieved, res.scale, r, z, res.d3_schedule,
                     0.0, *res.saturated, res.singular, *command, *acc, res.accel_limited,
                     res.deviated, *speeds, *cmd_acc, motion.load_limited))
        if (until_settled and released_at is not None and t >= last_active
                and not any(speeds) and motion.plant.settled):
            break
    series = _series(rows)
    if len(rows) and path_error:
        from boomtool.core.tip_path import commanded_path
        from boomtool.core.tip_path import path_error as distance

        tips = np.array(tip_points)
        times = series[:, 0]
        path = commanded_path(times, np.array(velocity), tips[0])
        series[:, SERIES_COLUMNS.index("path_error_m")] = distance(times, tips, path)
    duration = len(rows) * tick
    first = ((float(series[0, 11]), float(series[0, 12])) if len(rows)
             else (float(start[0]), float(start[1])))
    last = ((float(series[-1, 11]), float(series[-1, 12])) if len(rows)
            else (float(start[0]), float(start[1])))
    seg = SegmentResult(
        index=0, start=first, end=last, time_s=duration, ideal_time_s=duration,
        saturated_s=dict(zip(JOINT_NAMES, sat_time, strict=True)), min_scale=min_scale,
        max_path_error_m=float(np.max(series[:, 14])) if len(rows) else 0.0,
        max_schedule_error_m=0.0,
        limit_margin=dict(zip(JOINT_NAMES, motion.margin, strict=True)), singular_s=singular_s,
        max_speed_ratio=motion.max_ratio, pump_limited_s=pump_s,
        max_accel=dict(zip(JOINT_NAMES, motion.max_accel, strict=True)),
        max_jerk=dict(zip(JOINT_NAMES, motion.max_jerk, strict=True)),
        accel_limited_s=accel_s, deviated_s=deviated_s)
    run = CycleResult(f"joystick ({trace.mode})", speed, (seg,), series)
    return JoystickResult(run, drift)


def _task_periods(timing: TaskTiming, dt: float, duration: float) -> list[int]:
    """The control task's periods in plant ticks (dt / substeps each), one per nominal period
    of the run: jittered, and stretched by the stalls."""
    rng = np.random.default_rng(timing.seed)
    n = int(duration / dt) + 2
    ticks = np.rint(timing.substeps * (1.0 + rng.uniform(-timing.jitter, timing.jitter, n)))
    ticks = np.maximum(ticks, 1).astype(int)
    for at, length in timing.stalls:
        k = min(int(at / dt), n - 1)
        ticks[k] += round(length / dt * timing.substeps)
    return [int(v) for v in ticks]
