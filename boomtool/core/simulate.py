"""Simulation of boom-tip control on straight tip segments and multi-segment work cycles.

Fixed step ``dt`` [s] with zero-order hold, as an ECU runs it: each step reads the joint state
(the measured positions: the controller sees nothing else), computes the tip from forward
kinematics, commands the tip along the segment at the cycle speed plus a proportional correction
of the cross-track error (position feedback, so numerical drift cannot build up), calls
:func:`boomtool.core.control.control_step` (with one :class:`boomtool.core.control.StepState` per
run), passes the commanded joint speeds through the actuators
(:class:`boomtool.core.plant.Plant`: delay, dead band, lag from the spec's ``valve_*``; ideal
without them) and integrates q += dt·q̇_achieved, clamping
positions to their limits. A segment ends when the tip is within ``END_TOLERANCE`` of its end.

Planar cycles move in the slewing plane at a fixed slew angle (the joystick's cylindrical mode).
Cycles with a slew angle per waypoint move along straight 3-D lines (the Cartesian mode, eqs. 5-7).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from boomtool.core.backend import PYTHON_STEP, StepBackend, StepFunction
from boomtool.core.control import (
    DT_MAX,
    DT_MIN,
    Controller,
    SaturationMode,
    StepResult,
    StepState,
    cartesian_to_cylindrical,
    control_step,
    undelivered,
    valve_commands,
)
from boomtool.core.errors import SimulationError
from boomtool.core.kinematics import (
    inverse_planar,
    planar_from_world,
    tip_scalar,
    world_scalar,
)
from boomtool.core.loads import LoadHolding
from boomtool.core.plant import Plant, ValveDynamics
from boomtool.core.schedule import Schedule, make_schedule
from boomtool.core.spec import JOINT_NAMES, BoomSpec, Cycle, Geometry

#: A segment ends when the tip is this close to its end point [m].
END_TOLERANCE = 1e-3
#: Gain of the cross-track position feedback [1/s].
PATH_FEEDBACK_GAIN = 20.0
#: A joint counts as saturated in a segment's summary above this total time [s].
SATURATION_REPORT_S = 0.030
#: A segment is abandoned when it takes this many times its ideal time (+ 5 s).
TIMEOUT_FACTOR = 10.0
#: Along-track acceleration of the cycle's speed profile when the boom has acceleration limits
#: and the spec no tip ramp (control.tip_accel) [m/s²]: every segment starts and ends at rest.
APPROACH_ACCEL = 1.0

SERIES_COLUMNS: tuple[str, ...] = (
    "t_s", "segment", "theta_slew_rad", "theta_boom_rad", "theta_jib_rad", "d3_m",
    "speed_slew_rad_per_s", "speed_boom_rad_per_s", "speed_jib_rad_per_s",
    "speed_extension_m_per_s",
    "scale", "r_m", "z_m", "d3_schedule_m", "path_error_m",
    "sat_slew", "sat_boom", "sat_jib", "sat_extension", "singular",
    "cmd_r_dot_m_per_s", "cmd_z_dot_m_per_s", "cmd_slew_rate_rad_per_s", "cmd_couple_slew",
    "accel_slew_rad_per_s2", "accel_boom_rad_per_s2", "accel_jib_rad_per_s2",
    "accel_extension_m_per_s2", "accel_limited", "deviated",
    "cmd_speed_slew_rad_per_s", "cmd_speed_boom_rad_per_s", "cmd_speed_jib_rad_per_s",
    "cmd_speed_extension_m_per_s",
    "cmd_accel_slew_rad_per_s2", "cmd_accel_boom_rad_per_s2", "cmd_accel_jib_rad_per_s2",
    "cmd_accel_extension_m_per_s2", "load_limited",
)
#: Column slices of the achieved joint speeds and accelerations (the plant's output) and of the
#: controller's commanded ones, in joint order.
SPEED_COLUMNS = slice(6, 10)
ACCEL_COLUMNS = slice(24, 28)
CMD_SPEED_COLUMNS = slice(30, 34)
CMD_ACCEL_COLUMNS = slice(34, 38)
#: Columns holding flags (0/1) or indices, written as integers.
FLAG_COLUMNS: frozenset[str] = frozenset(
    {"segment", "singular", "cmd_couple_slew", "accel_limited", "deviated", "load_limited"}
    | {c for c in SERIES_COLUMNS if c.startswith("sat_")})


@dataclass(frozen=True)
class SegmentResult:
    """Figures of one segment. Points are (r, z) [m] (and the slew angle [rad] for 3-D cycles);
    times [s]; saturated_s: seconds each joint spent at its speed limit; limit_margin: smallest
    distance to a position limit over the segment, per joint [rad | m]. max_accel, max_jerk:
    largest |Δq̇|/dt and |Δq̈|/dt per joint [rad/s², m/s² | rad/s³, m/s³] (from the first step
    of the segment on, against the speeds the previous segment ended with); accel_limited_s:
    time some joint was at its acceleration limit; deviated_s: time the step left the
    commanded line (:attr:`boomtool.core.control.StepResult.deviated`); min_scale: the
    smallest scale of the tip command over the steps on the line (a step off it reports no
    progress along the line, which is not a stall: it is counted in deviated_s); overshoot_m:
    largest distance the tip passed beyond the segment's end along the segment [m]."""

    index: int
    start: tuple[float, float]
    end: tuple[float, float]
    time_s: float
    ideal_time_s: float
    saturated_s: dict[str, float]
    min_scale: float
    max_path_error_m: float
    max_schedule_error_m: float
    limit_margin: dict[str, float]
    singular_s: float
    max_speed_ratio: float
    pump_limited_s: float = 0.0
    max_accel: dict[str, float] = field(default_factory=dict)
    max_jerk: dict[str, float] = field(default_factory=dict)
    accel_limited_s: float = 0.0
    deviated_s: float = 0.0
    overshoot_m: float = 0.0

    @property
    def saturated(self) -> list[str]:
        """Joints at a speed limit for more than ``SATURATION_REPORT_S`` in total."""
        return [j for j in JOINT_NAMES if self.saturated_s[j] > SATURATION_REPORT_S]


@dataclass(frozen=True)
class CycleResult:
    """A simulated cycle: its segments and the full time series (columns ``SERIES_COLUMNS``,
    shape (steps + 1, len(SERIES_COLUMNS)))."""

    name: str
    speed: float
    segments: tuple[SegmentResult, ...]
    series: np.ndarray = field(repr=False)

    @property
    def time_s(self) -> float:
        return sum(s.time_s for s in self.segments)

    def column(self, name: str) -> np.ndarray:
        return self.series[:, SERIES_COLUMNS.index(name)]


@dataclass(frozen=True)
class CycleRun:
    """A standard cycle and its simulation (None with ``error`` when it failed)."""

    cycle: Cycle
    result: CycleResult | None
    error: str = ""


@dataclass(frozen=True)
class SimResult:
    boom: str
    mode: SaturationMode
    dt: float
    cycles: tuple[CycleResult, ...]


def initial_state(spec: BoomSpec, schedule: Schedule, r: float, z: float,
                  theta_slew: float = 0.0) -> tuple[float, float, float, float]:
    """Joint state with the tip at (r, z): d3 from the schedule, or the nearest extension that
    reaches the point within the joint limits. Raises SimulationError if none does."""
    ext = spec.joints["extension"]
    d3_sched = float(schedule.evaluate_scalar(r, z)[0])
    candidates = np.concatenate([[d3_sched], np.linspace(ext.lower, ext.upper, 201)])
    candidates = candidates[np.argsort(np.abs(candidates - d3_sched), kind="stable")]
    sol = inverse_planar(spec.geometry, r, z, candidates, spec.joints["boom"], spec.joints["jib"])
    ok = np.flatnonzero(sol.valid)
    if ok.size == 0:
        raise SimulationError(f"({r:g}, {z:g}) m is outside the workspace within the joint limits")
    i = ok[0]
    return (theta_slew, float(sol.theta_boom[i]), float(sol.theta_jib[i]), float(candidates[i]))


class Strategy(Protocol):
    """How joint speeds are chosen for a tip command: the schedule law by default, or another
    redundancy resolution (:mod:`boomtool.core.strategies`). ``along`` is the tip's distance along
    the current segment [m]."""

    def begin_segment(self, index: int, a: tuple[float, float, float],
                      b: tuple[float, float, float]) -> None: ...

    def step(self, q: tuple[float, ...], r_dot: float, z_dot: float,
             slew_rate: float, couple_slew: bool, along: float) -> StepResult: ...


class ScheduleStrategy:
    """The paper's redundancy law: the d3 schedule with its tracking term (control_step)."""

    name = "schedule"

    def __init__(self, ctrl: Controller, step: StepFunction = control_step):
        self.ctrl = ctrl
        self.state = StepState()
        self.step_function = step

    def begin_segment(self, index: int, a: tuple[float, float, float],
                      b: tuple[float, float, float]) -> None:
        return None

    def step(self, q: tuple[float, ...], r_dot: float, z_dot: float, slew_rate: float,
             couple_slew: bool, along: float) -> StepResult:
        return self.step_function(self.ctrl, q, r_dot, z_dot, slew_rate, couple_slew,
                                  self.state)


def check_period(dt: float) -> None:
    """SimulationError unless ``dt`` [s] is a control period the step accepts
    (control.DT_MIN .. DT_MAX)."""
    if not (DT_MIN <= dt <= DT_MAX):
        raise SimulationError(f"time step dt = {dt!r} s: the control step accepts periods "
                              f"from {DT_MIN:g} to {DT_MAX:g} s")


def simulate_cycle(spec: BoomSpec, cycle: Cycle, mode: SaturationMode = "exact",
                   speed: float | None = None, dt: float = 1e-3,
                   schedule: Schedule | None = None,
                   strategy: Callable[[Controller], Strategy] | None = None,
                   dynamics: ValveDynamics | None = None,
                   backend: StepBackend | None = None) -> CycleResult:
    """Run one cycle from its first waypoint; raises SimulationError naming a failed segment.

    strategy: a factory taking the Controller (limits, pump, schedule) and returning the
    :class:`Strategy` to run; default the schedule law. dynamics: the valves (default the
    spec's own, :class:`boomtool.core.plant.ValveDynamics`). backend: the control step's
    implementation (default the Python step; :mod:`boomtool.core.backend`): its controller is
    the spec's without the tip ramp (see below), on the schedule the implementation carries."""
    check_period(dt)
    impl = PYTHON_STEP
    if backend is not None:
        if strategy is not None or mode != "exact":
            raise SimulationError(f"the {backend.name} control step runs the schedule law with "
                                  f"exact saturation only (mode {mode!r}"
                                  f"{', another strategy' if strategy is not None else ''})")
        impl = backend.implementation(_without_tip_ramp(spec))
        if impl.schedule is not None:
            schedule = impl.schedule
    speed = cycle.speed if speed is None else speed
    if not (speed > 0 and math.isfinite(speed)):
        raise SimulationError(f"tip speed must be a positive number in m/s, not {speed!r}")
    if schedule is None:
        if spec.schedule is None:
            raise SimulationError(f"{spec.name}: the spec has no d3 schedule; run `boomtool fit`")
        schedule = make_schedule(spec.schedule)
    ctrl = Controller.from_spec(spec, schedule, mode, dt=dt)
    approach = ctrl.tip_accel if ctrl.tip_accel < math.inf else APPROACH_ACCEL
    # the cycle's own profile is the smooth command; the step's tip ramp (for operator input)
    # would only lag the cross-track feedback
    ctrl = dataclasses.replace(ctrl, tip_accel=math.inf, tip_jerk=math.inf, tip_decel=math.inf)
    chooser = (strategy or ScheduleStrategy)(ctrl) if impl is PYTHON_STEP else ScheduleStrategy(
        ctrl, impl.step)
    slews = cycle.slew or (0.0,) * len(cycle.waypoints)
    three_d = cycle.slew is not None
    r0, z0 = cycle.waypoints[0]
    try:
        q = list(initial_state(spec, schedule, r0, z0, slews[0]))
    except SimulationError as exc:
        raise SimulationError(f"cycle {cycle.name}: start point {exc}") from None
    rows: list[tuple[float, ...]] = []
    segments = []
    t = 0.0
    motion = _Motion(Plant(spec if dynamics is None else dynamics, dt), ctrl, dt, impl.valve,
                     LoadHolding.of(spec))
    for index in range(len(cycle.waypoints) - 1):
        a = _point(spec.geometry, cycle.waypoints[index], slews[index], three_d)
        b = _point(spec.geometry, cycle.waypoints[index + 1], slews[index + 1], three_d)
        label = (f"cycle {cycle.name} segment {index + 1} "
                 f"({_fmt(cycle.waypoints[index])} -> {_fmt(cycle.waypoints[index + 1])})")
        chooser.begin_segment(index, a, b)
        seg, t = _run_segment(ctrl, chooser, q, a, b, speed, dt, t, index, three_d, rows, label,
                              motion, approach)
        segments.append(seg)
    return CycleResult(cycle.name, speed, tuple(segments), _series(rows))


def simulate(spec: BoomSpec, cycles: list[Cycle] | None = None, mode: SaturationMode = "exact",
             speed: float | None = None, dt: float = 1e-3,
             backend: StepBackend | None = None) -> SimResult:
    """Simulate the given cycles (default: all of the spec's); backend: as
    :func:`simulate_cycle`."""
    cycles = list(spec.cycles) if cycles is None else cycles
    if not cycles:
        raise SimulationError(f"{spec.name}: no cycles to simulate")
    schedule = make_schedule(spec.schedule) if spec.schedule is not None else None
    results = tuple(simulate_cycle(spec, c, mode, speed, dt, schedule, backend=backend)
                    for c in cycles)
    return SimResult(spec.name, mode, dt, results)


def _without_tip_ramp(spec: BoomSpec) -> BoomSpec:
    """The spec whose controller drives the cycles: the cycle's own profile is the smooth
    command, so the step's tip ramp (for operator input) is left out."""
    control = spec.control
    if control.tip_accel is None and control.tip_jerk is None and control.tip_decel is None:
        return spec
    return dataclasses.replace(spec, control=dataclasses.replace(
        control, tip_accel=None, tip_jerk=None, tip_decel=None))


def _series(rows: list[tuple[float, ...]]) -> np.ndarray:
    """``np.array(rows, dtype=float)`` for rows of equal length (each value's float), about
    a third faster: one flat pass."""
    if not rows:
        return np.array(rows, dtype=float)
    width = len(rows[0])
    return np.fromiter(itertools.chain.from_iterable(rows), float,
                       len(rows) * width).reshape(len(rows), width)


def _fmt(point: tuple[float, float]) -> str:
    return f"({point[0]:g}, {point[1]:g})"


def _point(geometry: Geometry, rz: tuple[float, float], slew: float,
           three_d: bool) -> tuple[float, float, float]:
    """Segment end in the simulation's frame: (x, y, z) for 3-D cycles (r in the arm's plane,
    slewed to θ0), else (r, 0, z)."""
    r, z = rz
    if three_d:
        return (*world_scalar(geometry, slew, r), z)
    return (r, 0.0, z)


class _Motion:
    """The joints' motion through a run: the plant (valves), the commanded and the achieved
    joint speeds and accelerations of the last step, and the figures of the current segment
    (largest achieved |acceleration| and |jerk|, smallest distance to a position limit, largest
    speed / speed limit, commanded or achieved). Carried across segments (``new_segment``
    resets the figures)."""

    def __init__(self, plant: Plant, ctrl: Controller, dt: float,
                 valve: Callable[[Controller, Sequence[float]], tuple[float, ...]]
                 = valve_commands, holding: LoadHolding | None = None):
        self.plant = plant
        self.holding = holding
        self.load_limited = 0
        self.ctrl = ctrl if any(ctrl.valve_dead_band) else None  # jumps the valves' dead band
        self.valve = valve
        self.lower, self.upper = ctrl.lower, ctrl.upper
        self.speed_pos, self.speed_neg = ctrl.speed_pos, ctrl.speed_neg
        self.dt = dt
        self.speed = [0.0] * 4
        self.accel = [0.0] * 4
        self.cmd_speed = [0.0] * 4
        self.cmd_accel = [0.0] * 4
        self.stopped = [False] * 4
        self.new_segment()

    def new_segment(self) -> None:
        self.max_accel = [0.0] * 4
        self.max_jerk = [0.0] * 4
        self.margin = [math.inf] * 4
        self.max_ratio = 0.0

    def advance(self, q: list[float], command: tuple[float, ...]
                ) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
        """One step: the command through the plant, q integrated in place (clamped at the
        limits). Returns the achieved speeds and accelerations and the commanded accelerations
        (tuples, joint order). Accelerations and jerks into or out of an end stop (the joint
        halted by its limit this step or the last) are left out of the figures: the arrival is
        judged by its speed."""
        dt = self.dt
        delivered = self.plant.step(command if self.ctrl is None
                                    else self.valve(self.ctrl, command))
        if self.holding is not None:  # a load the actuator cannot lift stops it that way
            blocked = self.holding.blocked(q)
            held = [0.0 if b * v > 0.0 else v for b, v in zip(blocked, delivered, strict=True)]
            self.load_limited = int(held != list(delivered))
            delivered = tuple(held)
        lower, upper = self.lower, self.upper
        speed, accel, cmd_speed, cmd_accel = self.speed, self.accel, self.cmd_speed, self.cmd_accel
        achieved = [0.0] * 4
        acc = [0.0] * 4
        cacc = [0.0] * 4
        ratio = self.max_ratio
        for i in range(4):
            v = delivered[i]
            x = q[i]
            lo, hi = lower[i], upper[i]
            stopped = (v < 0.0 and x <= lo) or (v > 0.0 and x >= hi)
            x += dt * v
            if x < lo:
                x = lo
            elif x > hi:
                x = hi
            q[i] = x
            m = x - lo
            if hi - x < m:
                m = hi - x
            if m < self.margin[i]:
                self.margin[i] = m
            if stopped:
                v = 0.0
            achieved[i] = v
            a = (v - speed[i]) / dt
            acc[i] = a
            c = command[i]
            ca = (c - cmd_speed[i]) / dt
            cacc[i] = ca
            if not (stopped or self.stopped[i]):
                if abs(a) > self.max_accel[i]:
                    self.max_accel[i] = abs(a)
                jerk = abs(a - accel[i]) / dt
                if jerk > self.max_jerk[i]:
                    self.max_jerk[i] = jerk
            self.stopped[i] = stopped
            for w in (c, v):
                r = (w / self.speed_pos[i]) if w > 0.0 else (-w / self.speed_neg[i])
                if r > ratio:
                    ratio = r
            speed[i] = v
            accel[i] = a
            cmd_speed[i] = c
            cmd_accel[i] = ca
        self.max_ratio = ratio
        return tuple(achieved), tuple(acc), tuple(cacc)


def _run_segment(ctrl: Controller, chooser: Strategy, q: list[float],
                 a: tuple[float, float, float], b: tuple[float, float, float],
                 speed: float, dt: float, t: float, index: int, three_d: bool,
                 rows: list[tuple[float, ...]], label: str, motion: _Motion,
                 a_tip: float = APPROACH_ACCEL) -> tuple[SegmentResult, float]:
    """Drive the tip from a to b; q is updated in place. Returns the segment figures and time.

    Without acceleration limits the along-track command is the cycle speed (cut to the rest of
    the segment in the last step), as in the paper. With them it is a profile that starts and
    ends at rest: it changes by at most a_t·dt per step and stays below √(2 a_t · rest), a_t
    (``a_tip``) the spec's tip_accel or ``APPROACH_ACCEL``; past the end it turns back."""
    geo = ctrl.geometry
    lateral = geo.lateral_offset
    ux, uy, uz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    length = math.sqrt(ux * ux + uy * uy + uz * uz)
    ux, uy, uz = ux / length, uy / length, uz / length
    ideal = length / speed
    max_steps = int((TIMEOUT_FACTOR * ideal + 5.0) / dt)
    sat_time = [0.0, 0.0, 0.0, 0.0]
    min_scale, max_path, max_sched, singular_s = 1.0, 0.0, 0.0, 0.0
    pump_s = 0.0
    steps = 0
    stalled = 0
    profiled = ctrl.accel_limited
    v_along = 0.0
    motion.new_segment()
    advance = motion.advance
    accel_s = deviated_s = overshoot = 0.0
    # the schedule law's step called directly (ScheduleStrategy.step without the method call)
    direct = type(chooser) is ScheduleStrategy
    step_ctrl = chooser.ctrl if isinstance(chooser, ScheduleStrategy) else ctrl
    step_state = chooser.state if isinstance(chooser, ScheduleStrategy) else None
    step_function = chooser.step_function if isinstance(chooser, ScheduleStrategy) else None
    predict = step_state is not None and step_ctrl.valve_model
    while True:
        r, z = tip_scalar(geo, q[1], q[2], q[3])
        if three_d:
            x, y = world_scalar(geo, q[0], r)
        else:
            x, y = r, 0.0
        ex, ey, ez = x - a[0], y - a[1], z - a[2]
        along = ex * ux + ey * uy + ez * uz
        px, py, pz = ex - along * ux, ey - along * uy, ez - along * uz
        path_error = math.sqrt(px * px + py * py + pz * pz)
        to_end = math.sqrt((b[0] - x) ** 2 + (b[1] - y) ** 2 + (b[2] - z) ** 2)
        if path_error > max_path:
            max_path = path_error
        if along - length > overshoot:
            overshoot = along - length
        if to_end <= END_TOLERANCE:
            break
        if steps >= max_steps:
            held = ("; the load is more than the actuators lift there (the plant's hanging "
                    "load: its joints cannot move against it)" if motion.load_limited else "")
            raise SimulationError(f"{label}: not completed within {max_steps * dt:.1f} s "
                                  f"(ideal {ideal:.2f} s); the tip is {to_end:.3f} m short{held}")
        if predict:  # feed back where the tip will be once the valves are empty (a Smith
            # predictor: the controller's valve model takes the lag and delay out of the loop)
            assert step_state is not None
            pr, pz_ = tip_scalar(geo, q[1] + undelivered(step_ctrl, step_state, 1),
                                 q[2] + undelivered(step_ctrl, step_state, 2),
                                 q[3] + undelivered(step_ctrl, step_state, 3))
            if three_d:
                px_, py_ = world_scalar(geo, q[0] + undelivered(step_ctrl, step_state, 0), pr)
            else:
                px_, py_ = pr, 0.0
            ex, ey, ez = px_ - a[0], py_ - a[1], pz_ - a[2]
            along = ex * ux + ey * uy + ez * uz
            px, py, pz = ex - along * ux, ey - along * uy, ez - along * uz
        if profiled:
            rest = length - along
            goal = math.copysign(min(speed, math.sqrt(2.0 * a_tip * abs(rest))), rest)
            v_along += min(max(goal - v_along, -a_tip * dt), a_tip * dt)
            v = v_along
        else:
            v = min(speed, max(length - along, 0.0) / dt)
        k = PATH_FEEDBACK_GAIN
        cx, cy, cz = v * ux - k * px, v * uy - k * py, v * uz - k * pz
        if three_d:
            r_dot, slew_rate = cartesian_to_cylindrical(q[0], r, cx, cy, lateral=lateral)
            res = (step_function(step_ctrl, tuple(q), r_dot, cz, slew_rate, True, step_state)
                   if step_function is not None and direct
                   else chooser.step(tuple(q), r_dot, cz, slew_rate, True, along))
            command = (r_dot, cz, slew_rate, 1)
        else:
            res = (step_function(step_ctrl, tuple(q), cx, cz, 0.0, False, step_state)
                   if step_function is not None and direct
                   else chooser.step(tuple(q), cx, cz, 0.0, False, along))
            command = (cx, cz, 0.0, 0)
        speeds, scale, saturated, blocked, singular, d3_schedule, pump_limited, \
            accel_limited, deviated = res
        q0, q1, q2, q3 = q
        achieved, acc, cmd_acc = advance(q, speeds)
        if accel_limited:
            accel_s += dt
        if deviated:
            deviated_s += dt
        rows.append((t, index, q0, q1, q2, q3, *achieved, scale, r, z, d3_schedule,
                     path_error, *saturated, singular, *command, *acc, accel_limited, deviated,
                     *speeds, *cmd_acc, motion.load_limited))
        if scale < min_scale and not deviated:
            min_scale = scale
        err = abs(d3_schedule - q3)
        if err > max_sched:
            max_sched = err
        if singular:
            singular_s += dt
        if pump_limited:
            pump_s += dt
        for i in range(4):
            if saturated[i]:
                sat_time[i] += dt
        stalled = stalled + 1 if scale <= 1e-6 and any(blocked) else 0
        if stalled * dt > 0.5:
            names = [JOINT_NAMES[i] for i in range(4) if blocked[i]]
            raise SimulationError(f"{label}: stuck at the position limit of "
                                  f"{', '.join(names)} at t = {t:.2f} s")
        t += dt
        steps += 1
    seg = SegmentResult(
        index=index,
        start=(float(planar_from_world(geo, a[0], a[1])[0]) if three_d else a[0], a[2]),
        end=(float(planar_from_world(geo, b[0], b[1])[0]) if three_d else b[0], b[2]),
        time_s=steps * dt,
        ideal_time_s=ideal,
        saturated_s=dict(zip(JOINT_NAMES, sat_time, strict=True)),
        min_scale=min_scale,
        max_path_error_m=max_path,
        max_schedule_error_m=max_sched,
        limit_margin=dict(zip(JOINT_NAMES, motion.margin, strict=True)),
        singular_s=singular_s,
        max_speed_ratio=motion.max_ratio,
        pump_limited_s=pump_s,
        max_accel=dict(zip(JOINT_NAMES, motion.max_accel, strict=True)),
        max_jerk=dict(zip(JOINT_NAMES, motion.max_jerk, strict=True)),
        accel_limited_s=accel_s,
        deviated_s=deviated_s,
        overshoot_m=overshoot,
    )
    return seg, t
