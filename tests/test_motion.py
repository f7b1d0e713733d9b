"""Motion a crane can follow (issue 11): stop on release, joint acceleration limits, braking to
the position limits, the tip ramp and the joystick curve, in the Python control step."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog, lsq_linear

from boomtool.adapters.io.loader import load_spec
from boomtool.core import control
from boomtool.core.control import (
    Controller,
    StepState,
    box_least_squares,
    braking_speed,
    control_step,
    jacobian_rows,
    line_saturation,
    pump_half_planes,
    reachable_speeds,
    shape_deflection,
    speed_box,
)
from boomtool.core.hydraulics import joint_displacement, joint_flow
from boomtool.core.kinematics import forward_planar, jacobian_3d, jacobian_planar
from boomtool.core.schedule import make_schedule
from boomtool.core.simulate import simulate

from .conftest import BOOMS

ACCEL_BOOM = BOOMS / "paper-forwarder-accel.yaml"
TRUCK = BOOMS / "truck-loader.yaml"
DT = 1e-3
TOL = 1e-9


def _ctrl(spec, mode="exact", accel=None, decel=None) -> Controller:
    ctrl = Controller.from_spec(spec, make_schedule(spec.schedule), mode, dt=DT)
    if accel is not None:
        ctrl = dataclasses.replace(ctrl, accel=accel,
                                   decel=(math.inf,) * 4 if decel is None else decel)
    return ctrl


def _changes_ok(ctrl: Controller, prev, v) -> np.ndarray:
    """Per step and joint, True when the speed went from ``prev`` to ``v`` (..., 4) within
    the joint's acceleration (|v| growing) and deceleration (|v| shrinking) limits, checked
    from first principles: the time to slow to zero at the deceleration limit plus the time
    to grow again at the acceleration limit is at most dt."""
    prev, v = np.asarray(prev, dtype=float), np.asarray(v, dtype=float)
    a, b = np.array(ctrl.accel), np.array(ctrl.decel_limits)
    slack = (1 + TOL) * DT + 1e-12
    same = (prev == 0.0) | (v == 0.0) | ((prev > 0) == (v > 0))  # no sign change
    grow = np.abs(v) - np.abs(prev)
    took = np.where(same, np.where(grow >= 0, grow / a, -grow / b),
                    np.abs(prev) / b + np.abs(v) / a)
    return (took <= slack) | (a == math.inf)


@pytest.fixture(scope="module")
def specs(paper_spec):
    truck = load_spec(TRUCK)
    return {"paper": paper_spec, "accel": load_spec(ACCEL_BOOM), "truck": truck,
            "truck-decel": truck}


@pytest.fixture(scope="module")
def ctrls(specs):
    """Controllers with acceleration limits: the accel boom, and the truck (pump) with limits
    added, in both saturation modes."""
    truck_accel = (0.8, 1.5, 2.0, 1.0)
    out = {}
    for mode in ("exact", "paper"):
        out[("accel", mode)] = _ctrl(specs["accel"], mode)
        out[("truck", mode)] = _ctrl(specs["truck"], mode, truck_accel)
        out[("paper", mode)] = _ctrl(specs["paper"], mode)
        # ramp-down twice as steep as ramp-up (valve controllers), and one slower
        out[("truck-decel", mode)] = _ctrl(specs["truck"], mode, truck_accel,
                                           (1.6, 3.0, 1.0, 2.0))
    return out


def _random_q(ctrl: Controller, u: list[float]) -> tuple[float, float, float, float]:
    return tuple(ctrl.lower[i] + u[i] * (ctrl.upper[i] - ctrl.lower[i]) for i in range(4))


unit = st.floats(0.0, 1.0)
units4 = st.lists(unit, min_size=4, max_size=4)
signed4 = st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4)
cmd = st.floats(-2.5, 2.5)


# ---------------------------------------------------------------- stop on release

@settings(max_examples=400, deadline=None)
@given(boom=st.sampled_from(["paper", "accel", "truck"]), mode=st.sampled_from(["exact", "paper"]),
       u=units4, couple=st.booleans(), fresh=st.booleans())
def test_zero_command_gives_exactly_zero_speeds(ctrls, boom, mode, u, couple, fresh):
    ctrl = ctrls[(boom, mode)]
    q = _random_q(ctrl, u)
    state = StepState() if fresh else None
    res = control_step(ctrl, q, 0.0, 0.0, 0.0, couple, state)
    assert res.joint_speed == (0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("boom", ["accel", "truck"])
@pytest.mark.parametrize("where", range(7))  # q[0..3], then ṙ, ż, θ̇0
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_nan_or_infinite_input_stops_the_crane(ctrls, boom, where, bad):
    """A sensor fault or a broken command (NaN, ±inf in any joint position or command) stops
    every joint and forgets the remembered speeds, as the C's invalid-input path does; with
    acceleration limits this used to raise (math.floor of NaN in braking_speed)."""
    ctrl = ctrls[(boom, "exact")]
    values = [0.1, math.radians(60), math.radians(40), 0.5, 0.3, -0.2, 0.05]
    values[where] = bad
    state = StepState(speed=[0.05, 0.1, -0.1, 0.05])
    res = control_step(ctrl, tuple(values[:4]), *values[4:], True, state)
    assert res.joint_speed == (0.0, 0.0, 0.0, 0.0) and res.scale == 0.0
    assert state.speed == [0.0, 0.0, 0.0, 0.0]


def test_zero_command_far_off_schedule_does_not_move(ctrls):
    """The issue's case: d3 far from its schedule near a stretched jib; nothing moves."""
    ctrl = ctrls[("paper", "exact")]
    q = (0.0, math.radians(60), math.radians(15), 1.3)
    moving = control_step(ctrl, q, 1e-3, 0.0)
    assert abs(moving.joint_speed[3]) <= ctrl.tracking_share * 1e-3 + 1e-12
    assert control_step(ctrl, q, 0.0, 0.0).joint_speed == (0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("boom", ["accel", pytest.param("truck", marks=pytest.mark.slow),
                                  pytest.param("truck-decel", marks=pytest.mark.slow)])
def test_release_brakes_to_exactly_zero(ctrls, boom):
    """After motion, a released joystick brakes every joint at no more than its limit and
    reaches exactly zero speeds, which then stay zero."""
    ctrl = ctrls[(boom, "exact")]
    rng = np.random.default_rng(3)
    for trial in range(40):
        state = StepState()
        q = list(_random_q(ctrl, list(rng.uniform(0.25, 0.75, 4))))
        heading = rng.uniform(0, 2 * math.pi)
        vr, vz, slew = math.cos(heading), math.sin(heading), rng.uniform(-0.5, 0.5)
        for _ in range(400):  # get moving
            res = control_step(ctrl, tuple(q), vr, vz, slew, bool(trial % 2), state)
            q = [q[i] + DT * res.joint_speed[i] for i in range(4)]
        bound = max(abs(state.speed[i]) / (ctrl.decel_limits[i] * DT) for i in range(4))
        zero_at = None
        speeds = [list(state.speed)]
        for k in range(int(3 * bound) + 50):
            res = control_step(ctrl, tuple(q), 0.0, 0.0, 0.0, bool(trial % 2), state)
            speeds.append(res.joint_speed)
            q = [q[i] + DT * res.joint_speed[i] for i in range(4)]
            if res.joint_speed == (0.0, 0.0, 0.0, 0.0):
                zero_at = k if zero_at is None else zero_at
            else:
                assert zero_at is None, "moved again after stopping"
        assert zero_at is not None and zero_at <= 2 * bound + 2, (zero_at, bound)
        assert np.all(_changes_ok(ctrl, speeds[:-1], speeds[1:]))


# ---------------------------------------------------------------- acceleration limits

def _flow(spec, q, speeds) -> np.ndarray:
    """The pump flow [m³/s] at states q and joint speeds (..., 4)."""
    pos, neg = joint_displacement(spec, np.asarray(q, dtype=float))
    return joint_flow(pos, neg, np.asarray(speeds, dtype=float))


def _check_steps(ctrl, spec, q, prev, res: list, rd, zd, slew, couple) -> None:
    """Every invariant of N steps with acceleration limits, at once: q, prev (N, 4) the states
    and the speeds before each step, res the N StepResults, commands (N,), couple (N,)."""
    q, prev = np.asarray(q, dtype=float), np.asarray(prev, dtype=float)
    rd, zd, slew = (np.asarray(v, dtype=float) for v in (rd, zd, slew))
    couple = np.asarray(couple, dtype=bool)
    speeds = np.array([r.joint_speed for r in res])
    scale = np.array([r.scale for r in res])
    boxes = np.array([[speed_box(ctrl, tuple(row), i) for i in range(4)] for row in q.tolist()])
    inside = (boxes[..., 0] - TOL <= speeds) & (speeds <= boxes[..., 1] + TOL)
    assert inside.all(), [(q[k], boxes[k], speeds[k]) for k in np.flatnonzero(~inside.all(1))[:3]]
    steady = _changes_ok(ctrl, prev, speeds)
    assert steady.all(), [(prev[k], speeds[k]) for k in np.flatnonzero(~steady.all(1))[:3]]
    if spec.hydraulics is not None:
        assert np.all(_flow(spec, q, speeds) <= spec.hydraulics.pump_flow * (1 + 1e-9) + 1e-12)
    if ctrl.mode != "exact":
        return
    free = np.array([not r.deviated and not r.singular for r in res])
    assert np.all((scale[free] >= 0.0) & (scale[free] <= 1.0))
    geo = ctrl.geometry
    cartesian, cylindrical = free & couple, free & ~couple
    c0, s0 = np.cos(q[cartesian, 0]), np.sin(q[cartesian, 0])
    r = forward_planar(geo, q[cartesian, 1], q[cartesian, 2], q[cartesian, 3])[0]
    tip = np.einsum("nij,nj->ni", jacobian_3d(geo, *q[cartesian].T), speeds[cartesian])
    rc, zc, wc = rd[cartesian], zd[cartesian], slew[cartesian]
    want = np.stack([rc * c0 - r * wc * s0, rc * s0 + r * wc * c0, zc], axis=1)
    _on_the_line(tip, want, scale[cartesian], 1e-7)
    jac = jacobian_planar(geo, q[cylindrical, 1], q[cylindrical, 2], q[cylindrical, 3])
    planar = np.einsum("nij,nj->ni", jac, speeds[cylindrical, 1:])
    _on_the_line(planar, np.stack([rd[cylindrical], zd[cylindrical]], axis=1),
                 scale[cylindrical], 1e-8)


def _on_the_line(tip: np.ndarray, want: np.ndarray, scale: np.ndarray, atol: float) -> None:
    """The tip velocities (N, k) are σ × the commands (N, k): on the commanded line; σ is the
    scale reported where it lies in [0, 1], and beyond it (the on-line fallback: braking the
    old way, σ < 0, or down to the command, σ > 1) the scale reads 0 or 1."""
    size = np.einsum("ni,ni->n", want, want)
    sigma = np.where(size > 0, np.einsum("ni,ni->n", tip, want) / np.where(size > 0, size, 1),
                     scale)
    np.testing.assert_allclose(tip, sigma[:, None] * want, atol=atol)
    real = size > 1e-12  # σ of a command below 1 µm/s is rounding
    np.testing.assert_allclose(scale[real], np.clip(sigma[real], 0.0, 1.0), atol=1e-6)
    assert np.all((sigma[real] >= -control.ON_LINE_SCALE - 1e-6)
                  & (sigma[real] <= control.ON_LINE_SCALE + 1e-6))


@settings(max_examples=600, deadline=None)
@given(boom=st.sampled_from(["accel", "truck", "truck-decel"]),
       mode=st.sampled_from(["exact", "paper"]),
       u=units4, w=signed4, rd=cmd, zd=cmd, slew=st.floats(-1.0, 1.0), couple=st.booleans())
def test_step_never_exceeds_speed_accel_or_pump(ctrls, specs, boom, mode, u, w, rd, zd, slew,
                                                couple):
    ctrl = ctrls[(boom, mode)]
    q = _random_q(ctrl, u)
    prev = []
    for i in range(4):  # a previous speed inside the speed box here
        lo, hi = speed_box(ctrl, q, i)
        prev.append(w[i] * (hi if w[i] > 0 else -lo))
    spec = specs[boom]
    if spec.hydraulics is not None:  # a previous step the pump could feed
        used = float(_flow(spec, q, prev))
        if used > spec.hydraulics.pump_flow:
            prev = [v * spec.hydraulics.pump_flow / used for v in prev]
    state = StepState(speed=list(prev))
    res = control_step(ctrl, q, rd, zd, slew, couple, state)
    assert list(state.speed) == list(res.joint_speed)
    _check_steps(ctrl, spec, [q], [prev], [res], [rd], [zd], [slew], [couple])


def _lp_scale(p, n, lo, hi, planes):
    a_ub = [list(row) for row in np.vstack([np.column_stack([p, n]), -np.column_stack([p, n])])]
    b_ub = list(np.concatenate([hi, -np.asarray(lo)]))
    for alpha, beta, gamma in planes or ():
        a_ub.append([alpha, beta])
        b_ub.append(gamma)
    res = linprog([-1.0, 0.0], A_ub=a_ub, b_ub=b_ub, bounds=[(0, 1), (None, None)],
                  method="highs")
    return res.x[0] if res.status == 0 else None


def _coarse(lo: float, hi: float, small: float = 1e-6):
    return st.floats(lo, hi).map(lambda x: 0.0 if abs(x) < small else x)


@settings(max_examples=400, deadline=None)
@given(p=st.lists(_coarse(-5, 5), min_size=3, max_size=3),
       n=st.lists(_coarse(-1, 1, small=1e-3), min_size=3, max_size=3).filter(
           lambda v: np.linalg.norm(v) > 0.1),
       centre=st.lists(_coarse(-1.5, 1.5), min_size=3, max_size=3),
       width=st.lists(st.floats(1e-3, 1.0), min_size=3, max_size=3),
       pump=st.booleans(), lam_pref=st.floats(-3, 3))
def test_line_saturation_matches_linprog_for_boxes_without_zero(p, n, centre, width, pump,
                                                                 lam_pref):
    """Acceleration boxes need not contain 0: the largest feasible s (or infeasibility)
    agrees with linprog, with and without pump half-planes."""
    n = list(np.array(n) / np.linalg.norm(n))
    lo = [c - w for c, w in zip(centre, width, strict=True)]
    hi = [c + w for c, w in zip(centre, width, strict=True)]
    planes = pump_half_planes(p, n, (1.0, 0.8, 0.5), (0.7, 0.6, 0.3), 2.0) if pump else None
    s, lam, ok = line_saturation(p, n, lo, hi, lam_pref, 0.0, 1.0, planes)
    s_lp = _lp_scale(p, n, lo, hi, planes)
    if s_lp is None:
        assert not ok
        return
    if not ok:  # linprog's tolerance (1e-7) may accept a marginally infeasible problem
        assert _lp_scale(p, n, [x + 1e-6 for x in lo], [x - 1e-6 for x in hi], planes) is None
        return
    assert s == pytest.approx(s_lp, abs=1e-6)
    qdot = s * np.array(p) + lam * np.array(n)
    assert np.all(qdot <= np.array(hi) + 1e-9) and np.all(qdot >= np.array(lo) - 1e-9)


def _planes_by_definition(p, n, disp_pos, disp_neg, flow, slew_flow):
    """The pump's half-planes summed as defined: per sign pattern (bit i set: D⁺_i, else
    −D⁻_i) α = s_flow + Σ_i c_i p_i, β = 0 + Σ_i c_i n_i, in joint order."""
    planes = []
    for mask in range(8):
        alpha, beta = slew_flow, 0.0
        for i in range(3):
            c = disp_pos[i] if (mask >> i) & 1 else -disp_neg[i]
            alpha += c * p[i]
            beta += c * n[i]
        planes.append((alpha, beta, flow))
    return planes


@settings(max_examples=300, deadline=None)
@given(p=st.lists(st.floats(-5, 5), min_size=3, max_size=3),
       n=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
       disp_pos=st.lists(st.floats(0.0, 1e-2), min_size=3, max_size=3),
       disp_neg=st.lists(st.floats(0.0, 1e-2), min_size=3, max_size=3),
       flow=st.floats(0.0, 1e-2), slew_flow=st.floats(-1e-2, 1e-2))
def test_pump_half_planes_are_the_sign_patterns(p, n, disp_pos, disp_neg, flow, slew_flow):
    """pump_half_planes (partial sums shared between the planes) gives the definition's
    planes bit for bit, signed zeros too."""
    got = pump_half_planes(p, n, disp_pos, disp_neg, flow, slew_flow)
    want = _planes_by_definition(p, n, disp_pos, disp_neg, flow, slew_flow)
    assert [tuple(v.hex() for v in plane) for plane in got] == [
        tuple(v.hex() for v in plane) for plane in want]


@settings(max_examples=400, deadline=None)
@given(jac=st.lists(st.floats(-5, 5), min_size=6, max_size=6),
       target=st.lists(st.floats(-3, 3), min_size=2, max_size=2),
       centre=st.lists(st.floats(-1.5, 1.5), min_size=3, max_size=3),
       width=st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3))
def test_box_least_squares_is_the_constrained_optimum(jac, target, centre, width):
    rows = (tuple(jac[:3]), tuple(jac[3:]))
    lo = [c - w for c, w in zip(centre, width, strict=True)]
    hi = [c + w for c, w in zip(centre, width, strict=True)]
    v = np.array(box_least_squares(rows, tuple(target), lo, hi))
    assert np.all(v >= np.array(lo) - 1e-12) and np.all(v <= np.array(hi) + 1e-12)
    a = np.array(rows)
    ours = np.sum((a @ v - np.array(target)) ** 2)
    free = [i for i in range(3) if hi[i] > lo[i]]
    if not free:
        return
    fixed = np.array([lo[i] if i not in free else 0.0 for i in range(3)])
    ref = lsq_linear(a[:, free], np.array(target) - a @ fixed,
                     bounds=([lo[i] for i in free], [hi[i] for i in free]),
                     method="bvls", tol=1e-14)
    assert ours <= 2.0 * ref.cost + 1e-9


@settings(max_examples=300, deadline=None)
@given(prev=st.floats(-3.0, 3.0), a=st.floats(0.1, 10.0), b=st.floats(0.1, 10.0))
def test_reachable_speeds_are_the_exact_one_step_limits(prev, a, b):
    """Both ends of the reachable range take exactly one period dt (slow down at b, speed up
    at a), so they are the extreme speeds; with a = b they are prev -/+ a·dt."""
    lo, hi = reachable_speeds(prev, a * DT, b * DT)
    assert lo < prev < hi
    for v in (lo, hi):
        crosses = prev * v < 0.0
        grow = abs(v) - abs(prev)
        took = abs(prev) / b + abs(v) / a if crosses else (grow / a if grow >= 0 else -grow / b)
        assert took == pytest.approx(DT, rel=1e-9)
    if a == b:
        assert (lo, hi) == (pytest.approx(prev - a * DT), pytest.approx(prev + a * DT))


def test_braking_speed_stops_exactly_at_the_limit():
    a, dt = 1.5, DT
    for d in (0.0, 1e-4, 0.01, 0.3, 2.0):
        v = braking_speed(d, a, a * dt)
        assert v <= math.sqrt(2 * a * d) + 1e-15
        # braking at a·dt per step from v covers exactly d
        travelled, speed = 0.0, v
        while speed > 1e-15:
            travelled += dt * speed
            speed = max(speed - a * dt, 0.0)
        assert travelled <= d + 1e-12
        if d > 0:
            assert braking_speed(d - dt * v, a, a * dt) == pytest.approx(max(v - a * dt, 0.0),
                                                                          abs=1e-12)


def _sequences(ctrl: Controller, spec, count: int, length: int, seed: int) -> dict:
    """Random joystick-like command sequences (piecewise constant with jumps and reversals)
    through the step with integration; every invariant checked at every step (at once after
    each sequence, :func:`_check_steps`)."""
    rng = np.random.default_rng(seed)
    stats = {"steps": 0, "deviated": 0, "accel_limited": 0, "at_limit_zero": 0}
    lower, upper = np.array(ctrl.lower), np.array(ctrl.upper)
    brake = np.array(ctrl.decel_limits) * DT * (1 + TOL)
    for k in range(count):
        state = StepState()
        q = list(_random_q(ctrl, list(rng.uniform(0.05, 0.95, 4))))
        couple = bool(k % 2)
        rd = zd = slew = 0.0
        states, prevs, results, commands = [], [], [], []
        for _ in range(length):
            if rng.random() < 0.02:  # a new joystick position, sometimes released
                if rng.random() < 0.25:
                    rd = zd = slew = 0.0
                else:
                    heading, mag = rng.uniform(0, 2 * math.pi), rng.uniform(0.0, 2.0)
                    rd, zd = mag * math.cos(heading), mag * math.sin(heading)
                    slew = rng.uniform(-0.6, 0.6)
            prevs.append(list(state.speed))
            qt = tuple(q)
            res = control_step(ctrl, qt, rd, zd, slew, couple, state)
            states.append(qt)
            results.append(res)
            commands.append((rd, zd, slew))
            q = [min(max(q[i] + DT * res.joint_speed[i], ctrl.lower[i]), ctrl.upper[i])
                 for i in range(4)]
        cmd = np.array(commands)
        _check_steps(ctrl, spec, states, prevs, results, cmd[:, 0], cmd[:, 1], cmd[:, 2],
                     [couple] * length)
        qs = np.array(states)
        speeds = np.array([r.joint_speed for r in results])
        moved = qs + DT * speeds
        # braking keeps every joint inside its limits without the integrator's clamp
        assert np.all((moved >= lower - 1e-9) & (moved <= upper + 1e-9))
        at_limit = (moved <= lower) | (moved >= upper)  # clamped onto a limit
        assert np.all(np.abs(speeds[at_limit]) <= np.broadcast_to(brake, speeds.shape)[at_limit])
        stats["steps"] += length
        stats["deviated"] += sum(r.deviated for r in results)
        stats["accel_limited"] += sum(r.accel_limited for r in results)
        stats["at_limit_zero"] += int(at_limit.sum())
    return stats


@pytest.mark.parametrize("boom", ["accel", pytest.param("truck", marks=pytest.mark.slow),
                                  "truck-decel"])
def test_command_sequences_respect_every_limit(ctrls, specs, boom):
    stats = _sequences(ctrls[(boom, "exact")], specs[boom], count=6, length=1500, seed=11)
    print(boom, stats)
    assert stats["accel_limited"] > 0 and stats["deviated"] > 0


@pytest.mark.slow
@pytest.mark.parametrize("boom", ["accel", "truck", "truck-decel"])
def test_command_sequences_1e5_steps(ctrls, specs, boom):
    """10⁵ steps of random command sequences per boom (the issue's property-test size)."""
    stats = _sequences(ctrls[(boom, "exact")], specs[boom], count=50, length=2000, seed=5)
    print(boom, stats)
    assert stats["steps"] == 100_000


# ---------------------------------------------------------------- joystick curve and tip ramp

def test_shape_deflection_dead_band_and_expo():
    assert shape_deflection(0.04, 0.05, 0.3) == 0.0
    assert shape_deflection(-0.05, 0.05, 0.3) == 0.0
    assert shape_deflection(1.0, 0.05, 0.3) == pytest.approx(1.0)
    assert shape_deflection(-2.0, 0.05, 0.3) == pytest.approx(-1.0)
    assert shape_deflection(float("nan"), 0.05, 0.3) == 0.0
    x = (0.5 - 0.05) / 0.95
    assert shape_deflection(0.5, 0.05, 0.3) == pytest.approx(0.7 * x + 0.3 * x**3)
    values = [shape_deflection(v, 0.05, 0.6) for v in np.linspace(-1, 1, 401)]
    assert np.all(np.diff(values) >= 0.0)


@pytest.mark.parametrize("tip_decel", [0.8, math.inf], ids=["stop-limit", "no-stop-limit"])
def test_tip_ramp_limits_acceleration_and_jerk(ctrls, tip_decel):
    """The start at tip_accel, the stop at tip_decel (none: the release is limited by the jerk
    alone; the joints' own deceleration limits stop the crane), jerk-limited throughout."""
    ctrl = dataclasses.replace(ctrls[("accel", "exact")], tip_accel=0.8, tip_jerk=4.0,
                               tip_decel=tip_decel)
    state = StepState()
    q = (0.0, 1.0, 1.6, 0.5)
    tips, rates = [], []
    for k in range(3000):
        goal = (1.0, 0.0) if k < 1500 else (0.0, 0.0)
        control_step(ctrl, q, goal[0], goal[1], 0.0, False, state)
        tips.append(list(state.tip))
        rates.append(list(state.tip_rate))
    tips, rates = np.array(tips), np.array(rates)
    acc = np.linalg.norm(np.diff(tips, axis=0), axis=1) / DT
    jerk = np.linalg.norm(np.diff(rates, axis=0), axis=1) / DT
    assert acc[:1499].max() <= 0.8 * (1 + 1e-9)  # the start
    assert acc.max() <= min(tip_decel, math.sqrt(2.0 * 4.0 * 1.0)) * (1 + 1e-9)  # sqrt(2 j dv)
    assert jerk.max() <= 4.0 * (1 + 1e-6)
    assert tips[1499, 0] == pytest.approx(1.0, abs=1e-6)  # reached the goal, no overshoot
    assert tips[:, 0].max() <= 1.0 + 1e-9
    assert np.all(tips[-1] == 0.0)  # released: exactly zero


# ---------------------------------------------------------------- cycles

@pytest.fixture(scope="module")
def accel_cycle(specs):
    """The paper cycle simulated on the boom with acceleration limits."""
    return simulate(specs["accel"]).cycles[0]


def test_paper_cycle_with_acceleration_limits(specs, accel_cycle):
    """The paper cycle on the boom with acceleration limits: every joint within its limits,
    the tip within 2 mm of the path, no waypoint overshoot beyond 1 mm."""
    spec = specs["accel"]
    run = accel_cycle
    limits = {n: spec.joints[n].accel_max for n in spec.joints}
    for seg in run.segments:
        print(seg.time_s, seg.max_accel, seg.accel_limited_s, seg.deviated_s,
              seg.max_path_error_m, seg.overshoot_m)
        for name, value in seg.max_accel.items():
            assert value <= limits[name] * (1 + 1e-9)
        assert seg.max_speed_ratio <= 1 + 1e-9
        assert seg.max_path_error_m < 2e-3
        assert seg.overshoot_m < 1e-3
    assert run.time_s > simulate(specs["paper"]).cycles[0].time_s


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_paper_cycle_with_a_steeper_ramp_down(specs, accel_cycle):
    """decel = 2 x accel on every joint (valve ramp-down shorter than ramp-up): the cycle is
    no slower, no joint exceeds max(accel, decel), and the acceleration-aware lower bound
    (bounds.topp_time with per-direction limits) drops and stays below the simulation."""
    from boomtool.core.bounds import cycle_bounds

    spec = specs["accel"]
    joints = {n: dataclasses.replace(j, decel_max=2.0 * j.accel_max)
              for n, j in spec.joints.items()}
    steep = dataclasses.replace(spec, joints=joints)
    base_run, steep_run = accel_cycle, simulate(steep).cycles[0]
    print(base_run.time_s, steep_run.time_s)
    assert steep_run.time_s <= base_run.time_s + 1e-9
    for seg in steep_run.segments:
        for name, value in seg.max_accel.items():
            assert value <= 2.0 * spec.joints[name].accel_max * (1 + 1e-9)
    bound = [sum(b.fixed.accel_time_s for b in cycle_bounds(s, s.cycles[0]).segments)
             for s in (spec, steep)]
    print(bound)
    assert bound[1] < bound[0] and bound[1] <= steep_run.time_s


# ---------------------------------------------------------------- the singular band

band = st.one_of(st.floats(-math.radians(0.499), math.radians(0.499)),
                 st.floats(math.pi - math.radians(0.499), math.pi + math.radians(0.499)))


@settings(max_examples=500, deadline=None)
@given(t1=st.floats(0.2, 2.0), t2=band, d3=st.floats(0.0, 1.4), rd=cmd, zd=cmd,
       accel=st.booleans(), w=signed4)
def test_singular_band_never_moves_the_tip_against_the_command(ctrls, t1, t2, d3, rd, zd,
                                                               accel, w):
    """Within 0.5° of a stretched or folded jib the law's P is approximate: the tip still never
    moves against the command, the scale is the progress actually made, speeds are finite and
    within their boxes (and their acceleration limits)."""
    ctrl = dataclasses.replace(ctrls[("accel" if accel else "paper", "exact")],
                               lower=(-4.0, -4.0, -1.0, 0.0), upper=(4.0, 4.0, 4.0, 1.4))
    q = (0.0, t1, t2, d3)
    state = None
    prev = [0.0] * 4
    if accel:
        prev = []
        for i in range(4):  # a previous speed inside the speed box here
            lo, hi = speed_box(ctrl, q, i)
            prev.append(w[i] * (hi if w[i] > 0 else -lo))
        state = StepState(speed=list(prev))
    res = control_step(ctrl, q, rd, zd, 0.0, False, state)
    assert res.singular
    assert all(math.isfinite(v) for v in res.joint_speed)
    tip = np.array(jacobian_rows(ctrl, q)) @ np.array(res.joint_speed[1:])
    progress = float(tip @ np.array([rd, zd]))
    for i in range(4):
        lo, hi = speed_box(ctrl, q, i)
        assert lo - TOL <= res.joint_speed[i] <= hi + TOL
        if accel:
            assert _changes_ok(ctrl, prev[i], res.joint_speed[i])[i]
    if not res.deviated:
        assert progress >= -1e-9
        if rd * rd + zd * zd > 0.0:
            assert res.scale <= progress / (rd * rd + zd * zd) + 1e-9
