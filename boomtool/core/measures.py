"""What one scenario run did, from its series of achieved motion: the measures of
:class:`boomtool.core.scenario_data.ScenarioMeasures`, the motion figures the gates read
(end stops, accelerations, chatter) and the release's reference distance."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from boomtool.core.control import Controller, valve_commands
from boomtool.core.kinematics import (
    forward_planar,
    world_xy,
)
from boomtool.core.plant import SETTLED_SPEED, Plant, ValveDynamics
from boomtool.core.rating import run_load
from boomtool.core.scenario_data import (
    AT_LIMIT_SHARE,
    CHATTER_FLOOR,
    SETTLE_S,
    Extreme,
    PlantVariant,
    Scenario,
    ScenarioMeasures,
)
from boomtool.core.simulate import ACCEL_COLUMNS, CMD_SPEED_COLUMNS, SERIES_COLUMNS, SPEED_COLUMNS
from boomtool.core.spec import JOINT_NAMES, BoomSpec
from boomtool.core.sway import residual_sway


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
