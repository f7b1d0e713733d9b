"""The control step: J·P = I, exact saturation against linprog, the paper rule's flaw,
limits, braking zones, singularity and slewing."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.verify.batch import control_steps
from boomtool.core.control import (
    MIN_REACH,
    SINGULAR_SIN,
    Controller,
    control_step,
    exact_saturation,
    planar_law,
    speed_box,
)
from boomtool.core.kinematics import elbow_angle, jacobian_3d, jacobian_planar
from boomtool.core.schedule import make_schedule
from boomtool.core.tables import TableTwinSchedule

from .conftest import BOOM_FILES

TOL = 1e-9


@pytest.fixture(scope="module")
def ctrl_exact(paper_spec) -> Controller:
    return Controller.from_spec(paper_spec, make_schedule(paper_spec.schedule), "exact")


def _with_asymmetric_limits(ctrl: Controller) -> Controller:
    """The paper boom with cylinders 40 % faster one way than the other."""
    return dataclasses.replace(
        ctrl,
        speed_pos=(ctrl.speed_pos[0], 0.88, 1.23, 0.42),
        speed_neg=(ctrl.speed_neg[0], 0.88 / 1.4, 1.23 / 1.4, 0.42 / 1.4),
    )


angles = st.floats(math.radians(8), math.radians(123))
jib_angles = st.floats(math.radians(2), math.radians(178))
extensions = st.floats(0.0, 1.4)
gradients = st.floats(-2.0, 2.0)
speeds = st.floats(-3.0, 3.0)


@settings(max_examples=300, deadline=None)
@given(t1=angles, t2=jib_angles, d3=extensions, f=gradients, g=gradients)
def test_jp_is_identity_and_third_row_is_gradient(ctrl_exact, t1, t2, d3, f, g):
    q = (0.0, t1, t2, d3)
    col_r, n, _, singular = planar_law(ctrl_exact, q, 1.0, 0.0, f, g)
    col_z, _, _, _ = planar_law(ctrl_exact, q, 0.0, 1.0, f, g)
    P = np.array([col_r, col_z]).T  # 3×2
    J = jacobian_planar(ctrl_exact_geometry(ctrl_exact), t1, t2, d3)
    if not singular:
        np.testing.assert_allclose(J @ P, np.eye(2), atol=1e-9)
    np.testing.assert_allclose(P[2], [f, g], atol=1e-12)
    np.testing.assert_allclose(J @ np.array(n), [0.0, 0.0], atol=1e-12)
    assert math.isclose(np.linalg.norm(n), 1.0)


def ctrl_exact_geometry(ctrl: Controller):
    from boomtool.core.spec import Geometry

    return Geometry(ctrl.column_height, ctrl.boom_length, ctrl.jib_length)


# ---------------------------------------------------------------- exact saturation vs linprog

def _linprog_optimum(p, n, lo, hi):
    """max s s.t. lo <= s p + λ n <= hi, 0 <= s <= 1 (variables s, λ)."""
    a_ub = np.vstack([np.column_stack([p, n]), -np.column_stack([p, n])])
    b_ub = np.concatenate([hi, -np.asarray(lo)])
    res = linprog([-1.0, 0.0], A_ub=a_ub, b_ub=b_ub, bounds=[(0, 1), (None, None)],
                  method="highs")
    assert res.status == 0
    s = res.x[0]
    lam_range = []
    for sign in (1.0, -1.0):
        r2 = linprog([0.0, sign], A_ub=a_ub, b_ub=b_ub, bounds=[(s - 1e-12, s), (None, None)],
                     method="highs")
        lam_range.append(r2.x[1] if r2.status == 0 else math.nan)
    return s, lam_range[0], lam_range[1]


def _coarse(lo: float, hi: float, small: float = 1e-6):
    """Floats in [lo, hi] that are 0 or at least ``small`` in size: linprog's tolerances (1e-7)
    cannot judge constraints like 1e-300·s <= 0, which exact_saturation solves exactly."""
    return st.floats(lo, hi).map(lambda x: 0.0 if abs(x) < small else x)


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
@settings(max_examples=400, deadline=None)
@given(
    p=st.lists(_coarse(-5, 5), min_size=3, max_size=3),
    n=st.lists(_coarse(-1, 1, small=1e-3), min_size=3, max_size=3).filter(
        lambda v: np.linalg.norm(v) > 0.1),
    lo=st.lists(_coarse(-2, 0), min_size=3, max_size=3),
    hi=st.lists(_coarse(0, 2), min_size=3, max_size=3),
    lam_pref=st.floats(-3, 3),
)
def test_exact_saturation_matches_linprog(p, n, lo, hi, lam_pref):
    n = list(np.array(n) / np.linalg.norm(n))
    s, lam = exact_saturation(p, n, lo, hi, lam_pref)
    s_lp, lam_min, lam_max = _linprog_optimum(p, n, lo, hi)
    assert s == pytest.approx(s_lp, abs=1e-7)
    qdot = s * np.array(p) + lam * np.array(n)
    assert np.all(qdot <= np.array(hi) + 1e-9) and np.all(qdot >= np.array(lo) - 1e-9)
    # the λ nearest the preferred one among the feasible λ at the optimum scale
    if not (math.isnan(lam_min) or math.isnan(lam_max)):
        expected = min(max(lam_pref, lam_min), lam_max)
        # (HiGHS's feasibility tolerance is 1e-7 relative, its λ range a few 1e-6 wide on
        # tiny boxes: a 1 µm/s box once gave λ_max = 1.00003e-6 for an exact 0)
        assert lam == pytest.approx(expected, abs=2e-6)


def test_exact_keeps_the_law_when_feasible():
    p, n = (0.2, -0.1, 0.05), (0.6, 0.0, 0.8)
    s, lam = exact_saturation(p, n, (-1, -1, -1), (1, 1, 1), lambda_pref=0.3)
    assert s == 1.0 and lam == 0.3


# ---------------------------------------------------------------- the paper rule's flaw

def _random_states_and_commands(rng, count):
    t1 = rng.uniform(math.radians(10), math.radians(120), count)
    t2 = rng.uniform(math.radians(10), math.radians(170), count)
    d3 = rng.uniform(0.0, 1.4, count)
    heading = rng.uniform(0, 2 * math.pi, count)
    speed = rng.uniform(0.2, 3.0, count)
    return t1, t2, d3, speed * np.cos(heading), speed * np.sin(heading)


def _compare_modes(ctrl_exact: Controller, count: int = 20000, seed: int = 7) -> dict:
    ctrl_paper = dataclasses.replace(ctrl_exact, mode="paper")
    rng = np.random.default_rng(seed)
    t1, t2, d3, rd, zd = _random_states_and_commands(rng, count)
    out = {"paper_exceed": 0, "paper_worst": 0.0, "exact_exceed": 0, "exact_below_paper": 0,
           "exact_above_paper": 0}
    for i in range(count):
        q = (0.0, t1[i], t2[i], d3[i])
        rp = control_step(ctrl_paper, q, rd[i], zd[i])
        re = control_step(ctrl_exact, q, rd[i], zd[i])
        ratio_p = _worst_ratio(ctrl_paper, q, rp.joint_speed)
        ratio_e = _worst_ratio(ctrl_exact, q, re.joint_speed)
        if ratio_e > 1 + TOL:
            out["exact_exceed"] += 1
        if ratio_p > 1 + TOL:
            out["paper_exceed"] += 1
            out["paper_worst"] = max(out["paper_worst"], ratio_p - 1)
        elif re.scale < rp.scale - 1e-9:
            out["exact_below_paper"] += 1
        elif re.scale > rp.scale + 1e-9:
            out["exact_above_paper"] += 1
    return out


def _worst_ratio(ctrl: Controller, q, qdot) -> float:
    worst = 0.0
    for i, v in enumerate(qdot):
        lo, hi = speed_box(ctrl, q, i)
        if v > 0:
            worst = max(worst, v / hi if hi > 0 else math.inf)
        elif v < 0:
            worst = max(worst, v / lo if lo < 0 else math.inf)
    return worst


def test_paper_rule_flaw_symmetric_limits(ctrl_exact):
    stats = _compare_modes(ctrl_exact)
    print("symmetric limits:", stats)
    assert stats["exact_exceed"] == 0
    assert stats["exact_below_paper"] == 0
    # the paper's rule (eqs. 34-38) never re-checks the third joint: a few cases exceed
    assert stats["paper_exceed"] >= 1
    assert stats["exact_above_paper"] > 0


def test_paper_rule_flaw_direction_dependent_limits(ctrl_exact):
    stats = _compare_modes(_with_asymmetric_limits(ctrl_exact))
    print("direction-dependent limits:", stats)
    assert stats["exact_exceed"] == 0
    assert stats["exact_below_paper"] == 0
    assert stats["paper_exceed"] > 10
    assert stats["paper_worst"] > 0.05


# ---------------------------------------------------------------- properties of the step

@settings(max_examples=500, deadline=None)
@given(t1=angles, t2=jib_angles, d3=extensions, rd=speeds, zd=speeds,
       asym=st.booleans())
def test_exact_within_limits_and_parallel(ctrl_exact, t1, t2, d3, rd, zd, asym):
    ctrl = _with_asymmetric_limits(ctrl_exact) if asym else ctrl_exact
    q = (0.0, t1, t2, d3)
    res = control_step(ctrl, q, rd, zd)
    assert 0.0 <= res.scale <= 1.0
    for i, v in enumerate(res.joint_speed):
        lo, hi = speed_box(ctrl, q, i)
        assert lo - TOL <= v <= hi + TOL
    if not res.singular:
        tip = jacobian_planar(ctrl_exact_geometry(ctrl), t1, t2, d3) @ np.array(
            res.joint_speed[1:])
        np.testing.assert_allclose(tip, res.scale * np.array([rd, zd]), atol=1e-8)


def test_unsaturated_step_is_the_law_with_tracking(ctrl_exact):
    q = (0.0, 0.9, 2.0, 0.3)  # d3 = 0.3 while the schedule asks 0 here
    res = control_step(ctrl_exact, q, 0.05, 0.0)
    r = ctrl_exact.boom_length * math.sin(0.9) + (ctrl_exact.jib_length + 0.3) * math.sin(2.9)
    assert res.d3_schedule == 0.0 and r < 3.5 + 3.5
    assert res.scale == 1.0
    # k (d3_sched − d3) = −6 m/s, limited to tracking_share × |command| = 0.05 m/s
    assert res.joint_speed[3] == pytest.approx(-ctrl_exact.tracking_share * 0.05)
    slow = control_step(ctrl_exact, (0.0, 0.9, 2.0, 0.001), 0.05, 0.0)
    assert slow.joint_speed[3] == pytest.approx(ctrl_exact.tracking_gain * -0.001)


def test_position_limit_blocks_the_direction_through_it(ctrl_exact):
    lower_boom = ctrl_exact.lower[1]
    q = (0.0, lower_boom, math.radians(100), 0.0)
    # find a command that drives the boom below its lower limit
    for heading in np.linspace(0, 2 * math.pi, 73):
        law = planar_law(ctrl_exact, q, math.cos(heading), math.sin(heading), 0.0, 0.0)[0]
        if law[0] < -0.05:
            res = control_step(ctrl_exact, q, math.cos(heading), math.sin(heading))
            assert res.joint_speed[1] >= 0.0
            assert res.blocked[1]
            tip = jacobian_planar(ctrl_exact_geometry(ctrl_exact), *q[1:]) @ np.array(
                res.joint_speed[1:])
            np.testing.assert_allclose(tip, res.scale * np.array(
                [math.cos(heading), math.sin(heading)]), atol=1e-8)
            return
    pytest.fail("no command drives the boom through its lower limit")


def test_braking_zone_tapers_the_speed_box(ctrl_exact):
    ctrl = dataclasses.replace(ctrl_exact, braking_zone=(0.1, 0.1, 0.1, 0.1))
    upper = ctrl.upper[2]
    full = speed_box(ctrl, (0, 1.0, upper - 0.5, 0.5), 2)
    half = speed_box(ctrl, (0, 1.0, upper - 0.05, 0.5), 2)
    at = speed_box(ctrl, (0, 1.0, upper, 0.5), 2)
    assert full == (-1.23, 1.23)
    assert half[1] == pytest.approx(1.23 * 0.5) and half[0] == -1.23
    assert at[1] == 0.0


@pytest.mark.parametrize("t2", [0.0, 1e-12, SINGULAR_SIN / 2, math.pi, math.pi - 1e-9])
@pytest.mark.parametrize("mode", ["exact", "paper"])
def test_singular_jib_gives_bounded_speeds_and_a_flag(ctrl_exact, t2, mode):
    ctrl = dataclasses.replace(ctrl_exact, mode=mode, lower=(-4, -4, -1, 0.0),
                               upper=(4, 4, 4, 1.4))
    res = control_step(ctrl, (0.0, 0.8, t2, 0.5), 1.0, -0.5)
    assert res.singular
    assert all(math.isfinite(v) for v in res.joint_speed)
    if mode == "exact":
        for i, v in enumerate(res.joint_speed):
            lo, hi = speed_box(ctrl, (0.0, 0.8, t2, 0.5), i)
            assert lo - TOL <= v <= hi + TOL


@settings(max_examples=300, deadline=None)
@given(t0=st.floats(-3, 3), t1=angles, t2=jib_angles, d3=extensions,
       vx=speeds, vy=speeds, vz=speeds)
def test_cartesian_mode_keeps_3d_velocity_parallel(ctrl_exact, t0, t1, t2, d3, vx, vy, vz):
    from boomtool.core.control import cartesian_to_cylindrical
    from boomtool.core.kinematics import forward_planar

    geo = ctrl_exact_geometry(ctrl_exact)
    r, _ = forward_planar(geo, t1, t2, d3)
    if r < 0.3:
        return
    q = (t0, t1, t2, d3)
    r_dot, slew_rate = cartesian_to_cylindrical(t0, float(r), vx, vy)
    res = control_step(ctrl_exact, q, r_dot, vz, slew_rate, couple_slew=True)
    lo, hi = speed_box(ctrl_exact, q, 0)
    assert lo - TOL <= res.joint_speed[0] <= hi + TOL
    if not res.singular:
        tip = jacobian_3d(geo, t0, t1, t2, d3) @ np.array(res.joint_speed)
        np.testing.assert_allclose(tip, res.scale * np.array([vx, vy, vz]), atol=1e-7)


def test_cylindrical_mode_clips_slew_alone(ctrl_exact):
    res = control_step(ctrl_exact, (0.0, 0.9, 2.0, 0.0), 0.1, 0.0, slew_rate=5.0)
    assert res.joint_speed[0] == pytest.approx(ctrl_exact.speed_pos[0])
    assert res.scale == 1.0


# ---------------------------------------------------------------- many states at once

def _one_by_one(ctrl: Controller, q, rd, zd, sr, couple) -> np.ndarray:
    """control_step row by row: (N, 5) speeds and scale."""
    out = []
    for k in range(len(q)):
        res = control_step(ctrl, tuple(q[k].tolist()), float(rd[k]), float(zd[k]), float(sr[k]),
                           bool(couple[k]))
        out.append([*res.joint_speed, res.scale])
    return np.array(out)


def _assert_same_bits(ctrl: Controller, q, rd, zd, sr, couple) -> None:
    speeds, scale = control_steps(ctrl, q, rd, zd, sr, couple)
    got = np.column_stack([speeds, scale])
    want = _one_by_one(ctrl, q, rd, zd, sr, couple)
    bad = np.flatnonzero(np.any(got.view(np.int64) != want.view(np.int64), axis=1))
    assert bad.size == 0, [(q[k].tolist(), rd[k], zd[k], sr[k], couple[k], got[k].tolist(),
                            want[k].tolist()) for k in bad[:3]]


def _near(values: list[float]) -> list[float]:
    """Each value and its two floating-point neighbours."""
    return [w for v in values for w in (np.nextafter(v, -np.inf), v, np.nextafter(v, np.inf))]


def _decision_states(ctrl: Controller, rng: np.random.Generator, count: int):
    """``count`` random states (up to 4 % beyond each position limit, inside the sensor window) and
    commands (up to 3 m/s and 1 rad/s, both joystick modes), then the same rows with one
    coordinate put on one of the step's decision boundaries (and its floating-point neighbours):
    each position limit, braking-zone and braking-reach edge, the singular band's edges (of the
    effective elbow) and a stretched or folded jib, the extension at MIN_REACH; zero, pure-slew,
    tiny and huge commands; NaN and inf readings (positions only without acceleration limits).
    Returns (q (N, 4), r_dot, z_dot, slew_rate, couple)."""
    lo, hi = np.array(ctrl.lower), np.array(ctrl.upper)
    span = hi - lo
    q = rng.uniform(lo - 0.04 * span, hi + 0.04 * span, (count, 4))  # < RANGE_MARGIN
    cmd = rng.uniform(-3.0, 3.0, (count, 3))
    cmd[:, 2] /= 3.0
    couple = rng.integers(0, 2, count).astype(bool)
    qs, cmds = [q], [cmd]

    def put(joint: int, values: list[float]) -> None:
        for v in _near(values):
            moved = q.copy()
            moved[:, joint] = v
            qs.append(moved)
            cmds.append(cmd)

    for i in range(4):
        reach_lo, reach_hi = ctrl.braking_reach[i]
        width = ctrl.braking_zone[i]
        put(i, [lo[i], hi[i], lo[i] + width, hi[i] - width, lo[i] + reach_lo, hi[i] - reach_hi])
    edge = math.asin(SINGULAR_SIN)
    d3 = q[:, 3]
    turn = elbow_angle(ctrl.geometry, 0.0, d3)  # ψ2 − θ2 at each row's extension
    for target in (-edge, edge, math.pi - edge, math.pi + edge, 0.0, math.pi):
        for v in _near([0.0]):
            moved = q.copy()
            moved[:, 2] = target - turn + v
            qs.append(moved)
            cmds.append(cmd)
    put(3, [MIN_REACH - ctrl.jib_length])
    for scale in (0.0, 1e-300, 1e-9, 40.0):
        qs.append(q)
        cmds.append(cmd * scale)
    slew_only = cmd.copy()
    slew_only[:, :2] = 0.0
    qs.append(q)
    cmds.append(slew_only)
    broken = q.copy()  # a sensor or a joystick reading NaN or inf (a NaN position stops
    if not ctrl.accel_limited:  # the step with acceleration limits: math.floor raises)
        broken[::2, 1] = np.nan
        broken[1::2, 0] = np.inf
    qs.append(broken)
    cmds.append(np.where(rng.random(cmd.shape) < 0.2, np.nan, cmd))
    q_all, cmd_all = np.concatenate(qs), np.concatenate(cmds)
    couple_all = np.tile(couple, len(qs))
    return q_all, cmd_all[:, 0], cmd_all[:, 1], cmd_all[:, 2], couple_all


def _variants(path) -> dict[str, Controller]:
    spec = load_spec(path)
    ctrl = Controller.from_spec(spec, make_schedule(spec.schedule), "exact", use_pump=False)
    out = {"exact": ctrl}
    # acceleration limits on every joint, decel unlike accel (the braking speed in the boxes)
    out["accel"] = dataclasses.replace(ctrl, accel=(0.8, 1.5, 2.0, 1.0),
                                       decel=(1.6, 3.0, 1.0, math.inf))
    out["no braking zone"] = dataclasses.replace(ctrl, braking_zone=(0.0, 0.0, 0.0, 0.0))
    if spec.hydraulics is not None:  # the pump (see also test_control_steps_with_the_pump)
        out["pump"] = Controller.from_spec(spec, make_schedule(spec.schedule), "exact")
    out["paper"] = dataclasses.replace(ctrl, mode="paper")
    return out


def _rows_left_to_control_step(ctrl: Controller, rows, monkeypatch) -> int:
    """How many rows control_steps hands to control_step (counted calls)."""
    from boomtool.adapters.verify import batch

    calls = []
    one = batch.control_step

    def counted(*args, **kwargs):
        calls.append(1)
        return one(*args, **kwargs)

    monkeypatch.setattr(batch, "control_step", counted)
    control_steps(ctrl, *rows)
    monkeypatch.undo()
    return len(calls)


BOOMS_WITH_SCHEDULES = [p for p in BOOM_FILES if load_spec(p).schedule is not None]


@pytest.mark.parametrize("path", [p if p.name == "paper-forwarder.yaml" else
                                  pytest.param(p, marks=pytest.mark.slow)
                                  for p in BOOMS_WITH_SCHEDULES], ids=lambda p: p.name)
def test_control_steps_equal_control_step_bit_for_bit(path, monkeypatch):
    """control_steps (numpy over many states) gives control_step's speeds and scale bit for
    bit, on random states and on the step's decision boundaries, for every boom with its own
    schedule and with acceleration limits, without braking zones, with the pump and in paper
    mode; the numpy path carries most rows (the rest go to control_step itself), paper mode
    none."""
    rng = np.random.default_rng(7)
    for name, ctrl in _variants(path).items():
        rows = _decision_states(ctrl, rng, 40)
        left = _rows_left_to_control_step(ctrl, rows, monkeypatch)
        if name == "paper":
            assert left == len(rows[0])
        else:
            assert 0 < left < 0.5 * len(rows[0]), (name, left)
        _assert_same_bits(ctrl, *rows)


def _pump_states(ctrl: Controller, rng: np.random.Generator, count: int):
    """``count`` random states (up to 4 % beyond each position limit, inside the sensor window), tip
    commands up to 2.5 m/s and slew rates up to 1 rad/s (both joystick modes), then the pump's
    decision boundaries: each row's command scaled by the scale control_step found for it and
    that scale's floating-point neighbours (the pump just binding, or just not), cylindrical
    slew rates whose flow is the whole pump (and neighbours), pure-slew and zero tip commands.
    Returns (q (N, 4), r_dot, z_dot, slew_rate, couple)."""
    lo, hi = np.array(ctrl.lower), np.array(ctrl.upper)
    span = hi - lo
    q = rng.uniform(lo - 0.04 * span, hi + 0.04 * span, (count, 4))  # < RANGE_MARGIN
    cmd = rng.uniform(-2.5, 2.5, (count, 3))
    cmd[:, 2] /= 2.5
    couple = rng.integers(0, 2, count).astype(bool)
    qs, cmds, couples = [q], [cmd], [couple]
    scales = _one_by_one(ctrl, q, cmd[:, 0], cmd[:, 1], cmd[:, 2], couple)[:, 4]
    for direction in (-np.inf, None, np.inf):
        factor = scales if direction is None else np.nextafter(scales, direction)
        qs.append(q)
        cmds.append(cmd * factor[:, None])
        couples.append(couple)
    assert ctrl.pump is not None
    whole = np.array([ctrl.pump.flow / ctrl.pump.displacement(tuple(row))[0][0] for row in q])
    for v in (np.nextafter(whole, -np.inf), whole, np.nextafter(whole, np.inf)):
        for sign in (1.0, -1.0):
            slew = cmd.copy()
            slew[:, 2] = sign * v
            qs.append(q)
            cmds.append(slew)
            couples.append(np.zeros(count, dtype=bool))
    for keep in ((2,), ()):
        only = np.zeros_like(cmd)
        only[:, keep] = cmd[:, keep]
        qs.append(q)
        cmds.append(only)
        couples.append(couple)
    cmd_all = np.concatenate(cmds)
    return (np.concatenate(qs), cmd_all[:, 0], cmd_all[:, 1], cmd_all[:, 2],
            np.concatenate(couples))


BOOMS_WITH_PUMPS = [p for p in BOOMS_WITH_SCHEDULES if load_spec(p).hydraulics is not None]


@pytest.mark.parametrize("path", BOOMS_WITH_PUMPS, ids=lambda p: p.name)
def test_control_steps_with_the_pump_bit_for_bit(path, monkeypatch):
    """With the pump (exact mode, memoryless) control_steps gives control_step's speeds and
    scale bit for bit on random states with commands up to 2.5 m/s and on the pump's decision
    boundaries, and numpy carries most rows, most of the rows where the pump binds among them."""
    spec = load_spec(path)
    ctrl = Controller.from_spec(spec, make_schedule(spec.schedule), "exact")
    rows = _pump_states(ctrl, np.random.default_rng(5), 300)
    left = _rows_left_to_control_step(ctrl, rows, monkeypatch)
    q, rd, zd, sr, couple = rows
    bound = sum(control_step(ctrl, tuple(q[k].tolist()), float(rd[k]), float(zd[k]),
                             float(sr[k]), bool(couple[k])).pump_limited for k in range(len(q)))
    assert left < 0.5 * len(q), left
    assert bound > 0.3 * len(q) and bound - left > 0.5 * bound, (bound, left)
    _assert_same_bits(ctrl, *rows)


@pytest.fixture(scope="module")
def offset_pump_ctrl() -> Controller:
    spec = load_spec(next(p for p in BOOMS_WITH_PUMPS if p.name == "truck-loader-offset.yaml"))
    return Controller.from_spec(spec, make_schedule(spec.schedule), "exact")


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-0.1, 1.1), st.floats(-0.1, 1.1), st.floats(-0.1, 1.1),
                          st.floats(-0.1, 1.1), st.floats(-2.5, 2.5), st.floats(-2.5, 2.5),
                          st.floats(-1.0, 1.0), st.booleans()), min_size=1, max_size=12))
def test_control_steps_with_the_pump_property(offset_pump_ctrl, rows):
    """Any states (as fractions of each joint's range, up to 10 % beyond) and commands: the
    pump step of control_steps is control_step's, bit for bit."""
    ctrl = offset_pump_ctrl
    table = np.array(rows)
    lo, hi = np.array(ctrl.lower), np.array(ctrl.upper)
    q = lo + table[:, :4] * (hi - lo)
    _assert_same_bits(ctrl, q, table[:, 4], table[:, 5], table[:, 6], table[:, 7] == 1.0)


@pytest.mark.slow
def test_control_steps_on_the_table_twin(paper_spec):
    """The table twin's numpy lookup (the exporters' Python reference) inside control_steps:
    the same bits as control_step on ~20,000 states (random and on decision boundaries).
    Slow, as the 10^6-state tests of tests/test_fixed_step.py that rely on it."""
    from boomtool.adapters.export.c_code import ExportOptions, build_c_package

    pkg = build_c_package(paper_spec, ExportOptions(max_bytes=3000, node_values="sampled"))
    ctrl = Controller.from_spec(paper_spec, TableTwinSchedule(pkg.tables), "exact")
    rows = _decision_states(ctrl, np.random.default_rng(11), 200)
    assert len(rows[0]) > 19_000
    _assert_same_bits(ctrl, *rows)
