"""The scenario battery: what the crane does, on the plant model, in the situations an operator
creates, measured on achieved motion (docs/scenarios.md).

:func:`battery` generates the scenarios for any spec from its workspace, joint limits and
control settings alone: release from full deflection (radial, vertical, slew, combined; near,
mid and far reach), reversal at full deflection, pushes into every end stop and along the
workspace boundary, creep just above the joystick dead band, straight lines in both joystick
modes, and a late and uneven control task. Each is a joystick trace
(:class:`boomtool.core.replay.JoystickTrace`) from a start pose, replayed through the control
step and the valves (:func:`boomtool.core.replay.replay_joystick`).

:func:`plant_variants` gives the plants each scenario runs on: the spec's own valves, the ideal
plant, and valve lag and delay × 0.5 and × 1.5. :func:`measure` turns a run into
:class:`ScenarioMeasures`. Pure: numpy, SI units, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from boomtool.core.backend import StepBackend
from boomtool.core.control import Controller, valve_commands
from boomtool.core.cycles import standard_cycles
from boomtool.core.errors import BoomtoolError, SimulationError
from boomtool.core.kinematics import (
    forward_planar,
    inverse_planar,
    reachable_mask,
    workspace_envelope,
    world_xy,
)
from boomtool.core.plant import SETTLED_SPEED, Plant, ValveDynamics, controller_spec
from boomtool.core.rating import run_load
from boomtool.core.replay import JOYSTICK_MODES, JoystickTrace, TaskTiming, replay_joystick
from boomtool.core.schedule import Schedule, make_schedule
from boomtool.core.simulate import ACCEL_COLUMNS, CMD_SPEED_COLUMNS, SERIES_COLUMNS, SPEED_COLUMNS
from boomtool.core.spec import JOINT_NAMES, BoomSpec
from boomtool.core.sway import residual_sway

#: How much of the battery runs: ``full`` (every scenario on every plant, the default),
#: ``quick`` (the first scenario of each kind, on the spec's plant and the slowest valves) or
#: ``none`` (no scenario; the motion gates judge the cycles on the spec's plant only).
LEVELS: tuple[str, ...] = ("full", "quick", "none")
#: Kinds of scenario, in the battery's order.
KINDS: tuple[str, ...] = ("release", "reversal", "end_stop", "boundary", "creep", "line",
                          "timing")
#: Full deflection is held this long before a release [s] (less where the workspace is short).
HOLD_S = 1.5
#: After the release the run goes on until the valves are empty, at most this long [s].
SETTLE_S = 4.0
#: Creep deflection: this much above the joystick dead band [share of full deflection].
CREEP_ABOVE_DEAD_BAND = 0.02
#: The late task: ±30 % period jitter and one 20 ms stall (issue 26).
LATE_TASK = TaskTiming(jitter=0.30, stalls=((0.8, 0.020),), seed=26, substeps=10)
#: A joint "sits on a limit" within this share of its travel of it (chatter is counted there).
AT_LIMIT_SHARE = 0.005
#: Accelerations below this share of the joint's limit are not counted as sign changes.
CHATTER_FLOOR = 0.05
#: Factors on valve lag and delay of the robustness runs.
ROBUST_FACTORS: tuple[float, ...] = (0.5, 1.5)
#: End-stop pushes: the joint should reach its stop after this long at full deflection [s].
END_STOP_TIME_S = (0.6, 3.0)


@dataclass(frozen=True)
class Scenario:
    """One operator situation: a joystick trace in ``mode`` (deflections raw, before the dead
    band; columns of ``JOYSTICK_MODES[mode]``) from tip (r, z) = ``start`` [m] at slew angle
    ``slew`` [rad], full deflection = ``speed`` [m/s]; ``release_s``: the time the stick is
    let go for good [s] (None: held to the end); joint/side: the end stop an ``end_stop``
    scenario pushes into; timing: a late control task (None: on time)."""

    name: str
    kind: str
    mode: str
    start: tuple[float, float]
    slew: float
    trace: JoystickTrace = field(repr=False)
    speed: float
    release_s: float | None
    joint: str | None = None
    side: str | None = None
    timing: TaskTiming | None = None

    @property
    def direction(self) -> np.ndarray:
        """The first nonzero raw deflection (all of a scenario's phases share its line)."""
        for row in self.trace.deflection:
            if np.any(row != 0.0):
                return np.asarray(row, dtype=float)
        return np.zeros(3)


@dataclass(frozen=True)
class PlantVariant:
    """A plant the battery runs on: its name (``spec``, ``ideal``, ``lag x0.5``, ``lag x1.5``),
    the valves and how they were made (for the gate messages)."""

    name: str
    dynamics: ValveDynamics
    note: str = ""


@dataclass(frozen=True)
class Extreme:
    """A worst case: value, the joint ('' for the tip) and the time it happened [s]; ``part``:
    a share of the value where a measure splits it (the static part of an actuator load)."""

    value: float
    joint: str = ""
    t: float = 0.0
    part: float | None = None


@dataclass(frozen=True)
class ScenarioMeasures:
    """What one scenario did on one plant, from achieved motion (SI; shares are of the joint's
    speed limit in the direction of travel; None where the scenario does not measure it).

    stop_distance_m / stop_time_s: tip arc length and time from the release until the joints
    stop; release_reference_m: the arc the joints' deceleration limits and the valves allow
    from the same state; end_stop: the fastest arrival at a position limit (share);
    end_stop_reached: for an end-stop push, whether its joint reached its stop; off_line_m:
    largest distance of the tip from the commanded line ((r, z) plane in the cylindrical mode,
    the world in the Cartesian); overshoot_m: travel past the end of the integrated command
    along the line; over_speed: tip speed above the commanded speed [m/s]; accel: the largest
    achieved |acceleration| / the joint's limit (inf without a limit), steps into an end stop
    left out; max_accel / max_jerk per joint [rad/s², m/s² | rad/s³, m/s³]; chatter_per_s:
    acceleration sign changes per second while a joint sits on a limit; stuck_s: time the tip
    moved at under 5 % of a nonzero command; min_radius_m: the tip's smallest distance from the
    slewing axis; residual_sway_m: with a hanging load, the amplitude of its swing once the
    crane has stopped (:mod:`boomtool.core.sway`); actuator_load: with a rated load chart, the
    hardest-working actuator inside the chart's reach and height band, carrying the rated
    payload for the run's reach there (pressure / relief, :func:`boomtool.core.rating.run_load`;
    None without a chart or outside it); error: why the run failed ('' if it ran)."""

    scenario: str
    kind: str
    plant: str
    duration_s: float = 0.0
    stop_distance_m: float | None = None
    stop_time_s: float | None = None
    release_reference_m: float | None = None
    end_stop: Extreme = Extreme(0.0)
    end_stop_reached: bool | None = None
    off_line_m: Extreme = Extreme(0.0)
    overshoot_m: float = 0.0
    over_speed: float = 0.0
    accel: Extreme = Extreme(0.0)
    max_accel: dict[str, float] = field(default_factory=dict)
    max_jerk: dict[str, float] = field(default_factory=dict)
    chatter_per_s: Extreme = Extreme(0.0)
    stuck_s: float = 0.0
    min_radius_m: float = math.inf
    residual_sway_m: float | None = None
    actuator_load: Extreme | None = None
    error: str = ""


@dataclass(frozen=True)
class BatteryResult:
    """Every scenario on every plant: the scenarios, the plants, and the measures, one per
    (scenario, plant) in scenario-major order."""

    scenarios: tuple[Scenario, ...]
    plants: tuple[PlantVariant, ...]
    measures: tuple[ScenarioMeasures, ...]

    def on(self, plant: str) -> list[ScenarioMeasures]:
        return [m for m in self.measures if m.plant == plant]


def plant_variants(spec: BoomSpec) -> tuple[PlantVariant, ...]:
    """The spec's plant, the ideal one, and lag and delay × ``ROBUST_FACTORS`` (on boomtool's
    default valve timing, :data:`boomtool.core.plant.DEFAULT_VALVE_LAG`, where the spec gives
    none); duplicates dropped."""
    own = ValveDynamics.from_spec(spec)
    base, note = own, "the spec's valves"
    if not own.has_timing:
        base = own.with_default_timing()
        note = (f"boomtool's default valve timing (the spec gives none): lag "
                f"{base.lag[0] * 1e3:g} ms, delay {base.delay[0] * 1e3:g} ms")
    out = [PlantVariant("spec", own, "the spec's valves" if not own.ideal else
                        "the spec's plant (ideal: no valve data)"),
           PlantVariant("ideal", own.without_valves(), "no lag, delay or dead band")]
    for factor in ROBUST_FACTORS:
        out.append(PlantVariant(f"lag x{factor:g}", base.scaled(factor),
                                f"{note}, lag and delay x {factor:g}"))
    seen: set[ValveDynamics] = set()
    unique = []
    for variant in out:
        if variant.dynamics not in seen:
            seen.add(variant.dynamics)
            unique.append(variant)
    return tuple(unique)


def scenario_speed(spec: BoomSpec) -> float:
    """Full deflection's tip speed: the fastest standard cycle's [m/s]."""
    return max(c.speed for c in standard_cycles(spec))


# ---------------------------------------------------------------- generating the battery


@dataclass(frozen=True)
class _Workspace:
    """The slewing plane's reachable set, sampled: a height z0 and the reachable r there."""

    spec: BoomSpec
    schedule: Schedule
    z0: float
    r_lo: float
    r_hi: float

    def reachable(self, r: np.ndarray, z: np.ndarray) -> np.ndarray:
        return reachable_mask(self.spec.geometry, self.spec.joints, r, z, n_d3=21)

    def room(self, r: float, z: float, u: tuple[float, float], limit: float = 30.0) -> float:
        """Distance from (r, z) along unit u to the first unreachable point [m]."""
        s = np.linspace(0.0, limit, 601)
        ok = self.reachable(r + s * u[0], z + s * u[1])
        bad = np.flatnonzero(~ok)
        return float(s[bad[0] - 1]) if bad.size and bad[0] > 0 else (0.0 if bad.size else limit)

    def at(self, share: float) -> tuple[float, float]:
        return (self.r_lo + share * (self.r_hi - self.r_lo), self.z0)


def _workspace(spec: BoomSpec, schedule: Schedule) -> _Workspace:
    """The height of the widest reach between 30 % and 70 % of the height range, and the
    reachable interval of r there (pulled 5 % in from each end)."""
    env = workspace_envelope(spec.geometry, spec.joints)
    r = np.linspace(max(env.r_min, 0.0), env.r_max, 241)
    best = (-1.0, 0.0, 0.0, 0.0)
    for share in np.linspace(0.3, 0.7, 9):
        z = env.z_min + share * (env.z_max - env.z_min)
        ok = np.flatnonzero(reachable_mask(spec.geometry, spec.joints, r, np.full_like(r, z)))
        if ok.size and r[ok[-1]] - r[ok[0]] > best[0]:
            best = (r[ok[-1]] - r[ok[0]], float(z), float(r[ok[0]]), float(r[ok[-1]]))
    width, z0, lo, hi = best
    pad = 0.05 * width
    return _Workspace(spec, schedule, z0, lo + pad, hi - pad)


#: One phase of a trace: (duration [s], the raw deflection held over it)
_Phase = tuple[float, tuple[float, ...]]


def _trace(mode: str, phases: list[_Phase]) -> JoystickTrace:
    """A trace from (duration [s], raw deflection) phases; the last deflection held to the end."""
    t = [0.0]
    rows = []
    for duration, deflection in phases:
        rows.append(deflection)
        t.append(t[-1] + duration)
    rows.append(phases[-1][1])
    return JoystickTrace(mode, np.array(t), np.array(rows, dtype=float))


def _release_phases(deflection: tuple[float, ...], hold: float) -> list[_Phase]:
    return [(hold, deflection), (SETTLE_S, (0.0, 0.0, 0.0))]


def battery(spec: BoomSpec, schedule: Schedule | None = None) -> tuple[Scenario, ...]:
    """The scenarios for ``spec`` (which must have a schedule), in :data:`KINDS` order."""
    if schedule is None:
        if spec.schedule is None:
            raise SimulationError(f"{spec.name}: the spec has no d3 schedule; run `boomtool fit`")
        schedule = make_schedule(spec.schedule)
    ws = _workspace(spec, schedule)
    speed = scenario_speed(spec)
    slew = spec.joints["slew"]
    slew_limited = math.isfinite(slew.lower) and math.isfinite(slew.upper) and (
        slew.upper - slew.lower < 2 * math.pi - 1e-9)
    slew_mid = 0.5 * (slew.lower + slew.upper) if slew_limited else 0.0
    slew_speed = max(slew.speed_pos, slew.speed_neg)
    out: list[Scenario] = []

    def add(name: str, kind: str, mode: str, start: tuple[float, float], phases: list[_Phase],
            release: float, **kw: Any) -> None:
        out.append(Scenario(name, kind, mode, start, kw.pop("slew", slew_mid),
                            _trace(mode, phases), speed, release, **kw))

    def hold_for(start: tuple[float, float], u: tuple[float, float]) -> tuple[float, float]:
        """Deflection sign along u with the more room, and how long it can be held."""
        plus, minus = ws.room(start[0], start[1], u), ws.room(start[0], start[1], (-u[0], -u[1]))
        sign = 1.0 if plus >= minus else -1.0
        return sign, max(0.3, min(HOLD_S, 0.7 * max(plus, minus) / speed))

    reaches = (("near", 0.2), ("mid", 0.5), ("far", 0.8))
    for label, share in reaches:
        start = ws.at(share)
        for axis, u in (("radial", (1.0, 0.0)), ("vertical", (0.0, 1.0))):
            sign, hold = hold_for(start, u)
            d = (sign * u[0], sign * u[1], 0.0)
            add(f"release-{axis}-{label}", "release", "cylindrical", start,
                _release_phases(d, hold), hold)
        hold = HOLD_S
        if slew_limited:
            hold = min(hold, 0.45 * (slew.upper - slew.lower) / slew_speed)
        add(f"release-slew-{label}", "release", "cylindrical", start,
            _release_phases((0.0, 0.0, 1.0), hold), hold)
        u = (math.sqrt(0.5), math.sqrt(0.5))
        plus = ws.room(*start, u)
        minus = ws.room(*start, (-u[0], -u[1]))
        sign = 1.0 if plus >= minus else -1.0
        hold_c = max(0.3, min(hold, 0.7 * max(plus, minus) / speed))
        add(f"release-combined-{label}", "release", "cylindrical", start,
            _release_phases((sign, sign, 1.0), hold_c), hold_c)
    mid = ws.at(0.5)
    for axis, u in (("radial", (1.0, 0.0)), ("vertical", (0.0, 1.0))):
        sign, hold = hold_for(mid, u)
        hold = min(hold, 0.5 * HOLD_S)
        d = (sign * u[0], sign * u[1], 0.0)
        back = (-d[0], -d[1], 0.0)
        add(f"reversal-{axis}", "reversal", "cylindrical", mid,
            [(hold, d), (hold, back), (SETTLE_S, (0.0, 0.0, 0.0))], 2 * hold)
    hold = 0.5 * HOLD_S
    add("reversal-slew", "reversal", "cylindrical", mid,
        [(hold, (0.0, 0.0, 1.0)), (hold, (0.0, 0.0, -1.0)), (SETTLE_S, (0.0, 0.0, 0.0))],
        2 * hold)
    # end stops
    if slew_limited:
        travel = slew_speed * HOLD_S
        for side, sign, at in (("lower", -1.0, slew.lower + travel),
                               ("upper", 1.0, slew.upper - travel)):
            push = HOLD_S + 1.5
            add(f"end-stop-slew-{side}", "end_stop", "cylindrical", mid,
                _release_phases((0.0, 0.0, sign), push), push, slew=at, joint="slew", side=side)
    for joint in JOINT_NAMES[1:]:
        for side in ("lower", "upper"):
            found = _end_stop_push(spec, ws, speed, joint, side)
            if found is None:
                continue
            pose, heading, travel_s = found
            push = travel_s + 1.5
            add(f"end-stop-{joint}-{side}", "end_stop", "cylindrical", pose,
                _release_phases((heading[0], heading[1], 0.0), push), push, joint=joint,
                side=side)
    # workspace boundary
    for label, outward in (("outer", (1.0, 0.0)), ("inner", (-1.0, 0.0)), ("top", (0.0, 1.0)),
                           ("bottom", (0.0, -1.0))):
        edge = ws.room(mid[0], mid[1], outward)
        margin = min(edge, 0.8 * speed * HOLD_S)
        near_edge = (mid[0] + (edge - margin) * outward[0], mid[1] + (edge - margin) * outward[1])
        push = margin / speed + 1.5
        add(f"boundary-{label}", "boundary", "cylindrical", near_edge,
            _release_phases((outward[0], outward[1], 0.0), push), push)
    # creep just above the dead band
    creep = min(spec.control.dead_band + CREEP_ABOVE_DEAD_BAND, 1.0)
    for axis, d in (("radial", (1.0, 0.0, 0.0)), ("vertical", (0.0, 1.0, 0.0)),
                    ("slew", (0.0, 0.0, 1.0))):
        if axis != "slew":
            sign, _ = hold_for(mid, d[:2])
            d = (sign * d[0], sign * d[1], 0.0)
        add(f"creep-{axis}", "creep", "cylindrical", mid,
            _release_phases(tuple(creep * v for v in d), 3.0), 3.0)
    # straight lines, both modes
    u = (math.sqrt(0.5), math.sqrt(0.5))
    sign, hold = hold_for(mid, u)
    add("line-cylindrical-diagonal", "line", "cylindrical", mid,
        _release_phases((sign * 0.7071, sign * 0.7071, 0.0), hold), hold)
    for label, d in (("x", (1.0, 0.0, 0.0)), ("y", (0.0, 1.0, 0.0)),
                     ("diagonal", (0.7071, 0.7071, 0.0))):
        # a Cartesian line crosses the slewing plane: hold it for a short stroke only
        stroke = min(HOLD_S, 0.3 * (ws.r_hi - ws.r_lo) / speed)
        add(f"line-cartesian-{label}", "line", "cartesian", mid,
            _release_phases(d, stroke), stroke)
    # the late, uneven control task
    sign, hold = hold_for(mid, (1.0, 0.0))
    add("timing-radial-release", "timing", "cylindrical", mid,
        _release_phases((sign, 0.0, 0.0), hold), hold, timing=LATE_TASK)
    return tuple(out)


def _end_stop_push(spec: BoomSpec, ws: _Workspace, speed: float, joint: str, side: str
                   ) -> tuple[tuple[float, float], tuple[float, float], float] | None:
    """A start pose and a deflection (r, z) that drive ``joint`` into its ``side`` stop at
    speed: the schedule's joint path along straight tip lines from a grid of poses, the one
    whose joint reaches its stop after a time in ``END_STOP_TIME_S`` at the highest predicted
    speed (share of its limit). None if no line does."""
    geo, joints = spec.geometry, spec.joints
    index = JOINT_NAMES.index(joint)
    spec_joint = joints[joint]
    limit = spec_joint.lower if side == "lower" else spec_joint.upper
    toward = -1.0 if side == "lower" else 1.0
    speed_limit = spec_joint.speed_neg if side == "lower" else spec_joint.speed_pos
    ext = joints["extension"]
    # (the joint's predicted speed share, the start pose, the deflection, the time to the stop)
    best: tuple[float, tuple[float, float], tuple[float, float], float] | None = None
    fallback: tuple[float, tuple[float, float], tuple[float, float], float] | None = None
    s = np.linspace(0.0, speed * END_STOP_TIME_S[1], 121)
    angles = np.linspace(0.0, 2 * math.pi, 16, endpoint=False)
    starts = [(ws.r_lo + a * (ws.r_hi - ws.r_lo), ws.z0 + b * (ws.r_hi - ws.r_lo))
              for a in (0.15, 0.4, 0.65, 0.9) for b in (-0.3, 0.0, 0.3)]
    for r0, z0 in starts:
        if not ws.reachable(np.array(r0), np.array(z0)):
            continue
        for angle in angles:
            u = (math.cos(angle), math.sin(angle))
            r, z = r0 + s * u[0], z0 + s * u[1]
            d3 = np.clip(ws.schedule.evaluate(r, z).d3, ext.lower, ext.upper)
            sol = inverse_planar(geo, r, z, d3, joints["boom"], joints["jib"])
            ok = sol.reachable
            path = (sol.theta_boom, sol.theta_jib, d3)
            q = path[index - 1]
            # the joint's position along the line until the scheduled pose leaves the reach
            stop = np.flatnonzero(~ok)
            n = stop[0] if stop.size else len(s)
            if n < 3:
                continue
            past = np.flatnonzero(toward * (q[:n] - limit) >= 0.0)
            if past.size == 0 or past[0] == 0:
                continue
            k = past[0]
            travel = s[k] / speed
            if not END_STOP_TIME_S[0] <= travel <= END_STOP_TIME_S[1]:
                continue
            rate = toward * (q[k] - q[k - 1]) / (s[k] - s[k - 1]) * speed
            found = (rate / speed_limit, (float(r0), float(z0)), u, travel)
            # another joint at a stop first may halt the tip before this one arrives
            if any(np.any((path[j - 1][:k] <= joints[name].lower + 1e-9)
                          | (path[j - 1][:k] >= joints[name].upper - 1e-9))
                   for j, name in enumerate(JOINT_NAMES) if j and j != index):
                if fallback is None or found[0] > fallback[0]:
                    fallback = found
            elif best is None or found[0] > best[0]:
                best = found
    best = best or fallback
    if best is None:
        return None
    return best[1], best[2], best[3]


# ---------------------------------------------------------------- running and measuring


def run_battery(spec: BoomSpec, scenarios: tuple[Scenario, ...] | None = None,
                plants: tuple[PlantVariant, ...] | None = None, dt: float = 1e-3,
                level: str = "full", backend: StepBackend | None = None) -> BatteryResult:
    """Every scenario on every plant (default: :func:`battery`, :func:`plant_variants`, cut
    to ``level``, one of :data:`LEVELS`); backend: the control step's implementation
    (default the Python step, :mod:`boomtool.core.backend`)."""
    if level not in LEVELS:
        raise ValueError(f"scenario level {level!r}: must be one of {', '.join(LEVELS)}")
    if spec.schedule is None:
        raise SimulationError(f"{spec.name}: the spec has no d3 schedule; run `boomtool fit`")
    schedule = make_schedule(spec.schedule)
    scenarios = battery(spec, schedule) if scenarios is None else scenarios
    plants = plant_variants(spec) if plants is None else plants
    if level == "quick":
        first: dict[str, Scenario] = {}
        for sc in scenarios:
            first.setdefault(sc.kind, sc)
        scenarios = tuple(first.values())
        plants = tuple(dict.fromkeys([plants[0], plants[-1]]))
    elif level == "none":
        scenarios, plants = (), plants[:1]
    ctrl = Controller.from_spec(spec, schedule, dt=dt)
    out = []
    for sc in scenarios:
        for variant in plants:
            out.append(run_scenario(spec, sc, variant, schedule, ctrl, dt, backend))
    return BatteryResult(tuple(scenarios), tuple(plants), tuple(out))


def run_scenario(spec: BoomSpec, sc: Scenario, variant: PlantVariant, schedule: Schedule,
                 ctrl: Controller, dt: float = 1e-3, backend: StepBackend | None = None
                 ) -> ScenarioMeasures:
    """One scenario on one plant, measured; a run that fails gives its error."""
    try:
        series = scenario_series(spec, sc, variant, schedule, dt, backend)
    except BoomtoolError as exc:
        return ScenarioMeasures(sc.name, sc.kind, variant.name, error=str(exc))
    return measure(spec, ctrl, sc, variant, series)


def scenario_series(spec: BoomSpec, sc: Scenario, variant: PlantVariant,
                    schedule: Schedule | None = None, dt: float = 1e-3,
                    backend: StepBackend | None = None) -> np.ndarray:
    """The series (``SERIES_COLUMNS``) of one scenario on one plant, until the valves are
    empty after the release; raises SimulationError if it cannot run. backend: the control
    step's implementation (default the Python step)."""
    return replay_joystick(controller_spec(spec, variant.dynamics), sc.trace, sc.start,
                           sc.speed, dt=dt, slew=sc.slew,
                           dynamics=variant.dynamics, timing=sc.timing, schedule=schedule,
                           until_settled=True, path_error=False, backend=backend).run.series


def measure(spec: BoomSpec, ctrl: Controller, sc: Scenario, variant: PlantVariant,
            series: np.ndarray) -> ScenarioMeasures:
    """The measures of one run's series (``SERIES_COLUMNS``; rows at the plant's tick)."""
    col = SERIES_COLUMNS.index
    t = series[:, 0]
    tick = float(t[1] - t[0]) if len(t) > 1 else 1e-3
    q = series[:, 2:6]
    v = series[:, SPEED_COLUMNS]
    r, z = series[:, col("r_m")], series[:, col("z_m")]
    x, y = world_xy(spec.geometry, q[:, 0], r)
    world = np.stack([x, y, z], axis=1)
    fig = motion_figures(series, ctrl, task_accel=sc.timing is not None
                         and variant.dynamics.ideal)
    end_stop = fig.end_stop
    reached = None
    if sc.joint is not None:
        j = JOINT_NAMES.index(sc.joint)
        reached = fig.reached[j][0 if sc.side == "lower" else 1]
        if reached:
            end_stop = fig.arrival[j]
    # the commanded line
    d = sc.direction
    start_world = world[0]
    if sc.mode == "cylindrical":
        planar = np.array([d[0], d[1]])
        points = np.stack([r, z], axis=1)
        origin = points[0]
        if np.linalg.norm(planar) > 0:
            u = planar / np.linalg.norm(planar)
            along = (points - origin) @ u
            off = np.linalg.norm(points - origin - along[:, None] * u, axis=1)
            cmd_speed = float(np.linalg.norm(planar)) * sc.speed
        else:
            along = (q[:, 0] - q[0, 0]) * origin[0] * math.copysign(1.0, d[2])
            off = np.linalg.norm(points - origin, axis=1)
            cmd_speed = 0.0
        slew_speed = max(ctrl.speed_pos[0], ctrl.speed_neg[0])
        cmd_speed = math.hypot(cmd_speed, abs(d[2]) * slew_speed * origin[0])
    else:
        vec = np.array(d, dtype=float)
        u = vec / np.linalg.norm(vec)
        along = (world - start_world) @ u
        off = np.linalg.norm(world - start_world - along[:, None] * u, axis=1)
        cmd_speed = float(np.linalg.norm(vec)) * sc.speed
    k_off = int(np.argmax(off))
    off_line = Extreme(float(off[k_off]), "", float(t[k_off]))
    # along-line command, integrated (the raw deflection's sign through time)
    deflected = np.any(series[:, col("cmd_r_dot_m_per_s"):col("cmd_slew_rate_rad_per_s") + 1]
                       != 0.0, axis=1)
    sign = np.sign(_deflection_along(sc, t, u if np.linalg.norm(d[:2]) > 0 or
                                     sc.mode == "cartesian" else None))
    shaped = _shaped_scale(spec, sc)
    cmd_along = np.concatenate([[0.0], np.cumsum(sign[:-1] * shaped * cmd_speed * np.diff(t))]) \
        if len(t) > 1 else np.zeros(1)
    last_dir = sign[np.flatnonzero(sign)[-1]] if np.any(sign) else 0.0
    overshoot = max(0.0, float(last_dir * (along[-1] - cmd_along[-1])))
    # tip speed against the command
    step = np.linalg.norm(np.diff(world, axis=0), axis=1) / tick if len(t) > 1 else np.zeros(0)
    moving_cmd = deflected[:-1]
    over = float(np.max(step[moving_cmd] - shaped * cmd_speed)) if np.any(moving_cmd) else 0.0
    stuck = float(np.sum(moving_cmd & (step < 0.05 * shaped * cmd_speed)) * tick)
    # release: arc length from the release until the end, against the reference
    stop_distance = stop_time = reference = None
    if sc.release_s is not None and sc.release_s <= t[-1] + 1e-9:
        k_rel = int(np.searchsorted(t, sc.release_s - 1e-9))
        arc = np.linalg.norm(np.diff(world[k_rel:], axis=0), axis=1)
        stop_distance = float(arc.sum())
        moving = np.flatnonzero(np.any(np.abs(v[k_rel:]) > SETTLED_SPEED, axis=1))
        stop_time = float((moving[-1] + 1) * tick) if moving.size else 0.0
        reference = release_reference(spec, ctrl, variant.dynamics, series, k_rel, tick)
    return ScenarioMeasures(
        scenario=sc.name, kind=sc.kind, plant=variant.name, duration_s=float(t[-1] + tick),
        stop_distance_m=stop_distance, stop_time_s=stop_time, release_reference_m=reference,
        end_stop=end_stop, end_stop_reached=reached, off_line_m=off_line,
        overshoot_m=overshoot, over_speed=max(over, 0.0), accel=fig.accel,
        max_accel=fig.max_accel, max_jerk=fig.max_jerk, chatter_per_s=fig.chatter, stuck_s=stuck,
        min_radius_m=float(np.min(np.hypot(r, spec.geometry.lateral_offset))),
        residual_sway_m=(None if spec.hanging_load is None else
                         residual_sway(t, world, spec.hanging_load.length)),
        actuator_load=actuator_load(spec, t, q, r, z))


def actuator_load(spec: BoomSpec, t: np.ndarray, q: np.ndarray, r: np.ndarray,
                  z: np.ndarray) -> Extreme | None:
    """The hardest-working actuator along a run inside the load chart's envelope with the rated
    payload (``actuator_load`` of :class:`ScenarioMeasures`, :func:`boomtool.core.rating.
    run_load`); None without a chart or outside it."""
    load = run_load(spec, t, q, r, z)
    if load is None:
        return None
    return Extreme(load.use, ("boom", "jib", "extension")[load.joint], float(t[load.row]),
                   load.static)


@dataclass(frozen=True)
class MotionFigures:
    """Joint-level figures of one run's achieved motion (a scenario's or a cycle's).

    end_stop: the fastest arrival at a position limit (share of the speed limit in that
    direction); arrival: per joint its fastest arrival; reached: per joint (lower, upper)
    whether it reached that limit; accel: the largest achieved |acceleration| / its limit
    (the deceleration limit when slowing down; inf for a joint without a limit that moves),
    steps into or out of an end stop left out (the arrival is judged by its speed);
    max_accel / max_jerk per joint; chatter: acceleration sign changes per second while a
    joint sits on a limit (for at least 0.5 s)."""

    end_stop: Extreme
    arrival: tuple[Extreme, ...]
    reached: tuple[tuple[bool, bool], ...]
    accel: Extreme
    max_accel: dict[str, float]
    max_jerk: dict[str, float]
    chatter: Extreme


def motion_figures(series: np.ndarray, ctrl: Controller, task_accel: bool = False
                   ) -> MotionFigures:
    """The :class:`MotionFigures` of a series (``SERIES_COLUMNS``, at least one row).

    task_accel: measure accelerations between the instants the command changes (a late task
    on the ideal plant, whose speed steps there), else per row."""
    t = series[:, 0]
    tick = float(t[1] - t[0]) if len(t) > 1 else 1e-3
    q = series[:, 2:6]
    v = series[:, SPEED_COLUMNS]
    acc = series[:, ACCEL_COLUMNS]
    lower = np.array(ctrl.lower)
    upper = np.array(ctrl.upper)
    q_next = np.vstack([q[1:], q[-1:]])
    at_lo = q_next <= lower + 1e-12
    at_hi = q_next >= upper - 1e-12
    was_lo = q <= lower + 1e-12
    was_hi = q >= upper - 1e-12
    # end-stop arrivals: the row in which a joint reaches its limit, at its delivered speed
    # there or in the row before, whichever is the larger towards the stop (without
    # acceleration limits the last step may be cut to the rest of the way)
    v_before = np.vstack([v[:1], v[:-1]])
    toward_lo = np.maximum(-v, -v_before) / np.array(ctrl.speed_neg)
    toward_hi = np.maximum(v, v_before) / np.array(ctrl.speed_pos)
    share = np.maximum(np.where(at_lo & ~was_lo, toward_lo, 0.0),
                       np.where(at_hi & ~was_hi, toward_hi, 0.0))
    per_joint = []
    for j in range(4):
        k = int(np.argmax(share[:, j]))
        per_joint.append(Extreme(float(share[k, j]), JOINT_NAMES[j], float(t[k])))
    end_stop = max(per_joint, key=lambda e: e.value)
    reached = tuple((bool(np.any(at_lo[:, j] | was_lo[:, j])),
                     bool(np.any(at_hi[:, j] | was_hi[:, j]))) for j in range(4))
    if task_accel:
        tasks = np.flatnonzero(np.any(np.diff(series[:, CMD_SPEED_COLUMNS], axis=0) != 0.0,
                                      axis=1)) + 1
        acc = np.zeros_like(v)
        if tasks.size > 1:
            acc[tasks[1:]] = (v[tasks[1:]] - v[tasks[:-1]]) / (
                t[tasks[1:]] - t[tasks[:-1]])[:, None]
    near_stop = was_lo | was_hi | at_lo | at_hi
    near_stop = near_stop | np.vstack([near_stop[1:], near_stop[-1:]]) | np.vstack(
        [near_stop[:1], near_stop[:-1]])
    free = np.where(near_stop, 0.0, np.abs(acc))
    accel_limit = np.array(ctrl.accel)
    v_before = np.vstack([np.zeros((1, 4)), v[:-1]])
    limit = np.where(acc * v_before < 0.0, np.array(ctrl.decel_limits), accel_limit)
    jerk = np.abs(np.diff(acc, axis=0)) / tick if len(t) > 1 else np.zeros((1, 4))
    jerk = np.where(near_stop[1:], 0.0, jerk) if len(t) > 1 else jerk
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(limit), free / limit, np.where(free > 0, np.inf, 0.0))
    k_a, j_a = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    accel = Extreme(float(ratio[k_a, j_a]), JOINT_NAMES[j_a], float(t[k_a]))
    span = upper - lower
    band = np.where(np.isfinite(span), AT_LIMIT_SHARE * span, 0.0)
    on_limit = (q - lower <= band) | (upper - q <= band)
    floor = np.where(np.isfinite(accel_limit), CHATTER_FLOOR * accel_limit,
                     CHATTER_FLOOR * np.array(ctrl.speed_pos) / 0.1)
    chatter = Extreme(0.0)
    for j in range(4):
        on = on_limit[:, j]
        time_on = float(on.sum() * tick)
        if time_on < 0.5:
            continue
        a = acc[on, j]
        signs = np.sign(np.where(np.abs(a) >= floor[j], a, 0.0))
        signs = signs[signs != 0]
        flips = int(np.sum(signs[1:] != signs[:-1])) if signs.size > 1 else 0
        rate = flips / time_on
        if rate > chatter.value:
            chatter = Extreme(rate, JOINT_NAMES[j], float(t[np.flatnonzero(on)[0]]))
    return MotionFigures(
        end_stop, tuple(per_joint), reached, accel,
        dict(zip(JOINT_NAMES, (float(a) for a in free.max(axis=0)), strict=True)),
        dict(zip(JOINT_NAMES, (float(a) for a in jerk.max(axis=0)), strict=True)), chatter)


def _deflection_along(sc: Scenario, t: np.ndarray, u: np.ndarray | None) -> np.ndarray:
    """Per row, the raw deflection's component along the scenario's line (slew for a pure
    slew command), sample-held."""
    k = np.searchsorted(sc.trace.t, t + 1e-12, side="right") - 1
    k = np.clip(k, 0, len(sc.trace.t) - 1)
    rows = sc.trace.deflection[k]
    if u is None:
        slew: np.ndarray = rows[:, 2]
        return slew
    if sc.mode == "cylindrical":
        planar: np.ndarray = rows[:, :2] @ u
        return planar
    along: np.ndarray = rows @ u
    return along


def _shaped_scale(spec: BoomSpec, sc: Scenario) -> float:
    """The shaped deflection's magnitude of the scenario's direction / the raw one's."""
    from boomtool.core.control import shape_deflection

    raw = float(np.max(np.abs(sc.direction)))
    if raw == 0.0:
        return 0.0
    return shape_deflection(raw, spec.control.dead_band, spec.control.expo) / raw


def release_reference(spec: BoomSpec, ctrl: Controller, dynamics: ValveDynamics,
                      series: np.ndarray, k_rel: int, tick: float) -> float:
    """The tip arc [m] that the joints' deceleration limits and the valves allow from the state
    at row ``k_rel``: the valves fed the run's commands up to the release, then, per joint, a
    ramp from the command at the release to zero at its deceleration limit (a step without
    one), the joints integrated with their end stops, the tip by forward kinematics."""
    plant = Plant(dynamics, tick)
    cmds = series[:, CMD_SPEED_COLUMNS]

    def valve(speeds: Iterable[float]) -> tuple[float, ...]:
        # what the law sends its valves (the dead band)
        return valve_commands(ctrl, tuple(speeds)) if any(ctrl.valve_dead_band) else tuple(
            speeds)

    for k in range(k_rel):
        plant.step(valve(cmds[k]))
    q = list(series[k_rel, 2:6])
    command = list(cmds[k_rel - 1]) if k_rel > 0 else [0.0] * 4
    decel = ctrl.decel_limits
    lower, upper = ctrl.lower, ctrl.upper
    path = [tuple(q)]
    for _ in range(int(SETTLE_S / tick)):
        for i in range(4):
            b = decel[i] * tick
            c = command[i]
            command[i] = 0.0 if not math.isfinite(b) or abs(c) <= b else c - math.copysign(b, c)
        delivered = plant.step(valve(command))
        for i in range(4):
            q[i] = min(max(q[i] + tick * delivered[i], lower[i]), upper[i])
        path.append(tuple(q))
        if not any(command) and plant.settled:
            break
    arr = np.array(path)
    r, z = forward_planar(spec.geometry, arr[:, 1], arr[:, 2], arr[:, 3])
    x, y = world_xy(spec.geometry, arr[:, 0], r)
    pts = np.stack([x, y, z], axis=1)
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


__all__ = ["JOYSTICK_MODES", "KINDS", "BatteryResult", "PlantVariant", "Scenario",
           "ScenarioMeasures", "battery", "measure", "plant_variants", "run_battery",
           "run_scenario", "scenario_series"]
