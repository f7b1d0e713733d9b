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
plant, and valve lag and delay × 0.5 and × 1.5. :func:`boomtool.core.measures.measure` turns
a run into :class:`boomtool.core.scenario_data.ScenarioMeasures`. Pure: numpy, SI units, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from boomtool.core.backend import StepBackend
from boomtool.core.control import Controller
from boomtool.core.cycles import standard_cycles
from boomtool.core.errors import BoomtoolError, SimulationError
from boomtool.core.kinematics import (
    inverse_planar,
    reachable_mask,
    workspace_envelope,
)
from boomtool.core.measures import measure
from boomtool.core.plant import ValveDynamics, controller_spec
from boomtool.core.replay import JOYSTICK_MODES, JoystickTrace, replay_joystick
from boomtool.core.scenario_data import (
    CREEP_ABOVE_DEAD_BAND,
    END_STOP_TIME_S,
    HOLD_S,
    LATE_TASK,
    LEVELS,
    ROBUST_FACTORS,
    SETTLE_S,
    BatteryResult,
    PlantVariant,
    Scenario,
    ScenarioMeasures,
)
from boomtool.core.schedule import Schedule, make_schedule
from boomtool.core.spec import JOINT_NAMES, BoomSpec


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


__all__ = ["JOYSTICK_MODES", "battery", "plant_variants", "run_battery", "run_scenario",
           "scenario_series"]
