"""Cycle-time lower bounds (issue 8): no simulated time is below its bound, the bounds converge,
and they equal length / speed where no joint saturates."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from boomtool.adapters.io.loader import load_spec
from boomtool.core.bounds import (
    BoundsError,
    CycleFreeBound,
    cycle_bounds,
    cycle_points,
    cycle_schedule_free_bound,
    fixed_schedule_bound,
    schedule_free_bound,
    segment_path,
    step_times,
    topp_time,
)
from boomtool.core.control import Controller, planar_law
from boomtool.core.errors import SimulationError
from boomtool.core.kinematics import inverse_planar
from boomtool.core.schedule import make_schedule
from boomtool.core.simulate import END_TOLERANCE, initial_state, simulate_cycle
from boomtool.core.spec import Cycle, Displacement, HydraulicsSpec

from .conftest import BOOMS

YAML_BOOMS = sorted(p for p in BOOMS.glob("*.yaml"))
DT = 1e-3
#: Coarser grids than the defaults where a test only needs *a* valid bound (any grid gives one).
FAST = {"n_d3": 256}

PAPER_A, PAPER_B, PAPER_C = (1.5, 0.0, 1.0), (5.5, 0.0, 1.0), (5.5, 0.0, -3.0)


def sim_tolerance(speed: float, ideal: float) -> float:
    """The simulation stops within 1 mm of the end, and zero-order-hold integration can run
    ahead by a few 1e-4 of the ideal time [s]."""
    return END_TOLERANCE / speed + DT + 1e-3 * ideal


def _bounded_specs(fast: tuple[str, ...] | None = None):
    """Every boom with a schedule and cycles; with ``fast``, the booms not named there are
    marked slow (the fast lane keeps the property on those named)."""
    out = []
    for path in YAML_BOOMS:
        spec = load_spec(path)
        if spec.schedule is not None and spec.cycles:
            marks = [pytest.mark.slow] if fast is not None and path.stem not in fast else []
            out.append(pytest.param(path, id=path.stem, marks=marks))
    return out


@pytest.fixture(scope="module")
def paper(paper_spec):
    return paper_spec


@pytest.fixture(scope="module")
def boom_runs():
    """Per boom with a schedule and cycles: (spec, {cycle: (bounds without the pump,
    bounds with it, {mode: simulation})})."""
    cache = {}

    def get(path):
        if path not in cache:
            spec = load_spec(path)
            # The simulation applies the pump: it is compared with the bounds with the pump, and
            # those with the bounds without it (the pump can only slow the boom down).
            no_pump = dataclasses.replace(spec, hydraulics=None)
            runs = {}
            for cycle in spec.cycles:
                sims = {}
                for mode in ("exact", "paper"):
                    try:
                        sims[mode] = simulate_cycle(spec, cycle, mode, dt=DT)
                    except SimulationError:
                        # the paper's saturation rule with joint acceleration limits can stall
                        # at an end stop (the harvester's fell-far in paper mode; NOTES,
                        # session 10): a run that never ends has no time to bound
                        assert mode == "paper", (path, cycle.name)
                        sims[mode] = None
                with_pump = cycle_bounds(spec, cycle) if spec.hydraulics is not None else None
                runs[cycle.name] = (cycle_bounds(no_pump, cycle), with_pump, sims)
            cache[path] = (spec, runs)
        return cache[path]

    return get


# --- the path -------------------------------------------------------------------------------


def test_segment_path_planar():
    path = segment_path(PAPER_B, PAPER_C, False, 11)
    assert path.length == pytest.approx(4.0)
    assert path.s[-1] == pytest.approx(4.0)
    np.testing.assert_allclose(path.tip[0], (5.5, 1.0))
    np.testing.assert_allclose(path.tip[-1], (5.5, -3.0))
    np.testing.assert_allclose(path.theta_slew, 0.0)
    np.testing.assert_allclose(path.tip_rate, np.broadcast_to((0.0, -1.0), (11, 2)))


def test_segment_path_3d_unwraps_the_slew_and_its_rates_match_differences():
    a = (3.0 * math.cos(math.radians(170)), 3.0 * math.sin(math.radians(170)), 0.5)
    b = (3.0 * math.cos(math.radians(-170)), 3.0 * math.sin(math.radians(-170)), -0.5)
    path = segment_path(a, b, True, 2001, slew_start=math.radians(170))
    theta = path.theta_slew
    assert theta[0] == pytest.approx(math.radians(170))
    assert theta[-1] == pytest.approx(math.radians(190))  # continuous through ±180°
    assert np.max(np.abs(np.diff(theta))) < 1e-3
    inner = slice(1, -1)  # central differences
    np.testing.assert_allclose(path.slew_rate[inner], np.gradient(theta, path.s)[inner],
                               atol=2e-5)
    np.testing.assert_allclose(path.tip_rate[inner, 0],
                               np.gradient(path.tip[:, 0], path.s)[inner], atol=2e-5)
    with pytest.raises(BoundsError, match="slewing axis"):
        segment_path((-1.0, 0.0, 0.0), (1.0, 0.0, 0.0), True, 11)


def test_joint_rate_matches_finite_differences_and_the_law(paper):
    schedule = make_schedule(paper.schedule)
    fixed = fixed_schedule_bound(paper, schedule, PAPER_C, PAPER_A, 1.0, n=4001)
    path = segment_path(PAPER_C, PAPER_A, False, 4001)
    r, z = path.tip[:, 0], path.tip[:, 1]
    d3 = schedule.evaluate(r, z).d3
    sol = inverse_planar(paper.geometry, r, z, d3)
    q = np.stack([sol.theta_boom, sol.theta_jib, d3], axis=-1)
    fd = np.gradient(q, path.s, axis=0)
    # the schedule's cubic has a kink in its second derivative: compare away from the ends
    np.testing.assert_allclose(fixed.joint_rate[5:-5, 1:], fd[5:-5], atol=2e-3)
    ctrl = Controller.from_spec(paper, schedule)
    for k in range(0, 4001, 400):
        _, f, g = schedule.evaluate_scalar(r[k], z[k])
        p, _, _, _ = planar_law(ctrl, (0.0, *q[k]), *path.tip_rate[k], f, g)
        np.testing.assert_allclose(fixed.joint_rate[k, 1:], p, rtol=1e-9, atol=1e-12)


# --- length / speed where nothing saturates --------------------------------------------------


def test_paper_a_to_b_is_length_over_speed(paper):
    schedule = make_schedule(paper.schedule)
    fixed = fixed_schedule_bound(paper, schedule, PAPER_A, PAPER_B, 1.0)
    free = schedule_free_bound(paper, PAPER_A, PAPER_B, 1.0)
    assert fixed.feasible and free.feasible
    assert np.all(fixed.tip_speed_max >= 1.0)  # no joint saturates at 1 m/s
    assert fixed.time_s == pytest.approx(4.0, abs=1e-9)
    assert free.time_s == pytest.approx(4.0, abs=1e-9)
    assert fixed.uncapped_time_s < 4.0
    assert fixed.accel_time_s is None  # the paper boom has no acceleration limits


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_unsaturated_segments_are_length_over_speed(boom_runs):
    """Wherever the schedule's joint path never limits the tip below the commanded speed, both
    bounds equal the ideal time."""
    checked = 0
    for path in YAML_BOOMS:
        _, runs = boom_runs(path)
        for no_pump, _, _ in runs.values():
            for seg in no_pump.segments:
                if seg.fixed is not None and np.all(seg.fixed.tip_speed_max >= no_pump.speed):
                    assert seg.fixed.time_s == pytest.approx(seg.ideal_time_s, rel=1e-9)
                    assert seg.free.time_s == pytest.approx(seg.ideal_time_s, rel=1e-9)
                    checked += 1
    assert checked >= 5


# --- no simulated time below its bound -------------------------------------------------------


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
@pytest.mark.parametrize("path", _bounded_specs())
@pytest.mark.parametrize("mode", ["exact", "paper"])
def test_simulation_is_never_below_the_bounds(boom_runs, path, mode):
    _, runs = boom_runs(path)
    tracked = 0
    for no_pump, with_pump, sims in runs.values():
        sim = sims[mode]
        if sim is None:
            continue
        for seg, bound in zip(sim.segments, no_pump.segments, strict=True):
            tol = sim_tolerance(sim.speed, seg.ideal_time_s)
            assert bound.free.feasible, bound.free.message
            assert seg.time_s >= bound.free.time_s - tol
            # the schedule is one feasible extension trajectory
            assert bound.free.time_s <= bound.fixed.time_s + 1e-6
            # The fixed-schedule bound is for a motion that follows the schedule's joint path;
            # the controller lets d3 lag behind the schedule while the extension is saturated
            # (and can then beat it, see the next test), so compare where it tracked.
            if seg.max_schedule_error_m <= 1e-3:  # on schedule to 1 mm
                assert seg.time_s >= bound.fixed.time_s - tol
                tracked += 1
        if with_pump is not None:
            for seg, bound, pumped in zip(sim.segments, no_pump.segments, with_pump.segments,
                                          strict=True):
                assert pumped.free.time_s >= bound.free.time_s - 1e-9
                assert pumped.fixed.time_s >= bound.fixed.time_s - 1e-9
                tol = sim_tolerance(sim.speed, seg.ideal_time_s)
                assert seg.time_s >= pumped.free.time_s - tol
    assert tracked >= 1


def test_controller_beats_exact_tracking_by_letting_d3_lag(boom_runs):
    """Paper B→C: with d3 on its schedule the extension would have to slow the tip (4.83 s);
    the controller lets d3 lag and keeps 1 m/s (4.000 s), which the schedule-free bound allows."""
    _, runs = boom_runs(BOOMS / "paper-forwarder.yaml")
    no_pump, _, sims = runs["paper-abc"]
    bc = no_pump.segments[1]
    sim = sims["exact"].segments[1]
    assert bc.fixed.time_s > 4.5
    assert sim.time_s == pytest.approx(4.0, abs=2e-3)
    assert sim.max_schedule_error_m > 0.1
    assert bc.free.time_s == pytest.approx(4.0, abs=1e-9)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(r0=st.floats(2.0, 6.5), z0=st.floats(-3.0, 2.5), r1=st.floats(2.0, 6.5),
       z1=st.floats(-3.0, 2.5), speed=st.floats(0.5, 2.5))
def test_random_segments_simulated_not_below_the_bound(paper_spec, r0, z0, r1, z1, speed):
    assume(math.hypot(r1 - r0, z1 - z0) > 0.3)
    a, b = (r0, 0.0, z0), (r1, 0.0, z1)
    free = schedule_free_bound(paper_spec, a, b, speed, **FAST)
    assume(free.feasible)
    try:
        sim = simulate_cycle(paper_spec, Cycle("random", ((r0, z0), (r1, z1)), speed), dt=DT)
    except SimulationError:
        assume(False)  # the schedule drives the boom into a limit: no time to compare
    seg = sim.segments[0]
    assert seg.time_s >= free.time_s - sim_tolerance(speed, seg.ideal_time_s)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(mid=st.floats(0.1, 1.3), amp=st.floats(0.0, 0.7), waves=st.floats(0.2, 3.0),
       phase=st.floats(0.0, 2 * math.pi), speed=st.one_of(st.none(), st.floats(0.5, 3.0)))
def test_free_bound_is_below_any_extension_trajectory(paper_spec, mid, amp, waves, phase, speed):
    """Any d3(s) that keeps C→A within the limits takes at least the bound: its own step times on
    a finer grid that contains the DP's nodes are a lower bound of its time, and at least the
    bound (max of sums ≤ sum of maxes)."""
    n_s = 11
    path = segment_path(PAPER_C, PAPER_A, False, 8 * (n_s - 1) + 1)
    d3 = np.clip(mid + amp * np.sin(2 * math.pi * waves * path.s / path.length + phase),
                 0.0, 1.4)
    r, z = path.tip[:, 0], path.tip[:, 1]
    sol = inverse_planar(paper_spec.geometry, r, z, d3, paper_spec.joints["boom"],
                         paper_spec.joints["jib"])
    assume(bool(np.all(sol.valid)))
    q = np.stack([path.theta_slew, sol.theta_boom, sol.theta_jib, d3], axis=-1)
    own = float(np.sum(step_times(paper_spec, path.s, q, speed)))
    free = schedule_free_bound(paper_spec, PAPER_C, PAPER_A, speed, n_s=n_s, **FAST)
    assert free.time_s <= own + 1e-9


# --- the schedule-free bound ------------------------------------------------------------------


def test_free_bound_is_below_the_schedule_and_its_own_trajectory(paper):
    schedule = make_schedule(paper.schedule)
    for a, b in ((PAPER_A, PAPER_B), (PAPER_B, PAPER_C), (PAPER_C, PAPER_A)):
        fixed = fixed_schedule_bound(paper, schedule, a, b, None)
        free = schedule_free_bound(paper, a, b, None)
        assert free.time_s <= fixed.uncapped_time_s
        assert free.time_s <= free.trajectory_time_s
        assert np.all(np.diff(free.s) > 0) and free.d3.shape == free.s.shape
        assert free.theta.shape == (free.s.size, 4)
        assert np.all((free.d3 >= 0.0) & (free.d3 <= 1.4))
        assert float(np.sum(free.step_time_s)) == pytest.approx(free.time_s, rel=1e-9)
        # the returned trajectory keeps the tip on the path
        from boomtool.core.kinematics import forward_planar

        r, z = forward_planar(paper.geometry, free.theta[:, 1], free.theta[:, 2], free.theta[:, 3])
        path = segment_path(a, b, False, free.s.size)
        np.testing.assert_allclose(np.stack([r, z], axis=-1), path.tip, atol=1e-9)


def test_free_bound_converges(paper):
    """Uncapped C→A (the boom's own limit): refining n_d3 ∝ n_s² raises the bound by less and
    less, and it stays below the time of its own trajectory."""
    grids = ((6, 64), (11, 256), (21, 1024))
    bounds = [schedule_free_bound(paper, PAPER_C, PAPER_A, None, n_s=n_s, n_d3=n_d3)
              for n_s, n_d3 in grids]
    times = [b.time_s for b in bounds]
    steps = np.diff(times)
    assert np.all(steps > 0)
    assert steps[1] < 0.75 * steps[0]
    assert times[-1] <= bounds[-1].trajectory_time_s
    assert bounds[-1].trajectory_time_s - times[-1] < 0.05 * times[-1]


def test_free_bound_is_monotone_in_nested_d3_cells(paper):
    times = [schedule_free_bound(paper, PAPER_C, PAPER_A, None, n_s=11, n_d3=n).time_s
             for n in (64, 128, 256, 512)]
    assert all(b >= a - 1e-12 for a, b in itertools.pairwise(times))


def test_band_gives_the_full_dp(paper):
    for speed in (None, 1.5):
        dense = schedule_free_bound(paper, PAPER_C, PAPER_A, speed, n_s=11, n_d3=128, band=127)
        banded = schedule_free_bound(paper, PAPER_C, PAPER_A, speed, n_s=11, n_d3=128, band=2)
        assert banded.time_s == pytest.approx(dense.time_s, rel=1e-12)


def _plain_dp_time(spec, a, b, speed, n_s, n_d3):
    """The schedule-free DP by its definition: every cell to every cell at every step (no band,
    no windows), on the product's own lattice; the least total time [s] from a free start."""
    from boomtool.core.bounds import free
    from boomtool.core.bounds.paths import _limits

    seg = free._prepare(spec, a, b, speed, False, n_s, n_d3, 3, None, None, None, None)
    lat, path = seg.lattice, seg.path
    lim_pos, lim_neg = _limits(spec)
    flow = free._flow_table(spec)
    total = np.where(lat.ok[0], 0.0, np.inf)
    for k in range(n_s - 1):
        t = np.full((n_d3, n_d3), (path.s[k + 1] - path.s[k]) / speed)  # [source, destination]
        vol = np.zeros((n_d3, n_d3))
        for j in range(3):
            up = lat.lo[k + 1][None, :, j] - lat.hi[k][:, None, j]
            dn = lat.lo[k][:, None, j] - lat.hi[k + 1][None, :, j]
            t = np.maximum(t, np.maximum(up / lim_pos[j + 1], dn / lim_neg[j + 1]))
            if flow is not None:
                with np.errstate(invalid="ignore"):
                    vol += np.where(up > 0, lat.flow_up_lo[k + 1][None, :, j]
                                    - lat.flow_up_hi[k][:, None, j], 0.0)
                    vol += np.where(dn > 0, lat.flow_dn_lo[k][:, None, j]
                                    - lat.flow_dn_hi[k + 1][None, :, j], 0.0)
        if flow is not None:
            t = np.maximum(t, vol / flow.pump_flow)
        cost = np.where(lat.ok[k][:, None] & lat.ok[k + 1][None, :], total[:, None] + t, np.inf)
        total = np.min(cost, axis=0)
    return float(np.min(total))


@pytest.mark.parametrize("boom, a, b", [("paper-forwarder", PAPER_C, PAPER_A),
                                        ("truck-loader", (2.0, 0.0, 0.5), (6.0, 0.0, 2.0))])
def test_banded_dp_equals_the_plain_dp(boom, a, b):
    """The DP's banded windows (and the band's doubling) give the plain all-cells DP's time,
    with and without the pump (the truck loader has one)."""
    spec = load_spec(BOOMS / f"{boom}.yaml")
    plain = _plain_dp_time(spec, a, b, 4.0, 9, 48)
    for band in (None, 1, 47):
        bound = schedule_free_bound(spec, a, b, 4.0, n_s=9, n_d3=48, band=band)
        assert bound.time_s == pytest.approx(plain, rel=1e-12), band
    assert plain > 1.01 * math.dist(a, b) / 4.0  # some joint limits: the test is not trivial


def test_capacity_floor_constrains_the_extension(paper):
    base = schedule_free_bound(paper, PAPER_C, PAPER_A, None, n_s=11, **FAST)

    def short_extension(r, z, d3):  # a capacity ratio that only allows d3 <= 0.3 m
        return np.where(d3 <= 0.3, 1.0, 0.5)

    held = schedule_free_bound(paper, PAPER_C, PAPER_A, None, n_s=11, capacity_floor=0.95,
                               capacity_fn=short_extension, **FAST)
    assert held.feasible
    assert held.time_s >= base.time_s - 1e-12
    assert np.all(held.d3 <= 0.3 + 1e-12)
    with pytest.raises(BoundsError, match="together"):
        schedule_free_bound(paper, PAPER_C, PAPER_A, None, capacity_fn=short_extension)


def test_capacity_floor_with_the_lift_model(paper):
    from boomtool.core.fit import point_capacity_ratio

    def ratio(r, z, d3):
        return point_capacity_ratio(paper, r, z, d3, nd3=15)

    base = schedule_free_bound(paper, PAPER_B, PAPER_C, None, n_s=6, n_d3=64)
    held = schedule_free_bound(paper, PAPER_B, PAPER_C, None, n_s=6, n_d3=64,
                               capacity_floor=0.95, capacity_fn=ratio)
    assert held.feasible, held.message
    assert held.time_s >= base.time_s - 1e-12


# --- the pump ---------------------------------------------------------------------------------


def test_pump_flow_tightens_the_bounds():
    spec = load_spec(BOOMS / "truck-loader.yaml")
    cycle = spec.cycles[0]
    small = dataclasses.replace(spec, hydraulics=dataclasses.replace(
        spec.hydraulics, pump_flow=spec.hydraulics.pump_flow / 4))
    none = dataclasses.replace(spec, hydraulics=None)
    three_d, points, slews = cycle_points(cycle)
    a, b = points[0], points[1]
    schedule = make_schedule(spec.schedule)
    free = {name: schedule_free_bound(s, a, b, cycle.speed, three_d, slew_start=slews[0], **FAST)
            for name, s in (("none", none), ("pump", spec), ("small", small))}
    fixed = {name: fixed_schedule_bound(s, schedule, a, b, cycle.speed, three_d, n=1001,
                                        slew_start=slews[0])
             for name, s in (("none", none), ("pump", spec), ("small", small))}
    for bounds in (free, fixed):
        assert bounds["none"].time_s <= bounds["pump"].time_s <= bounds["small"].time_s
        assert bounds["small"].time_s > 1.2 * bounds["none"].time_s


def test_pump_only_limit_is_the_oil_over_the_flow(paper):
    """With fast joints and constant displacements the fixed bound is Σ D_i TV(q_i) / Q, and the
    schedule-free bound is at most that."""
    joints = {name: dataclasses.replace(j, speed_pos=100.0, speed_neg=100.0)
              for name, j in paper.joints.items()}
    disp = {"slew": Displacement(1e-3, 1e-3), "boom": Displacement(4e-3, 3e-3),
            "jib": Displacement(3e-3, 2e-3), "extension": Displacement(2e-3, 1e-3)}
    flow = 60e-3 / 60.0
    spec = dataclasses.replace(paper, joints=joints, hydraulics=HydraulicsSpec(flow, disp))
    schedule = make_schedule(paper.schedule)
    fixed = fixed_schedule_bound(spec, schedule, PAPER_C, PAPER_A, None, n=4001)
    path = segment_path(PAPER_C, PAPER_A, False, 4001)
    r, z = path.tip[:, 0], path.tip[:, 1]
    d3 = schedule.evaluate(r, z).d3
    sol = inverse_planar(paper.geometry, r, z, d3)
    oil = 0.0
    for name, q in (("boom", sol.theta_boom), ("jib", sol.theta_jib), ("extension", d3)):
        dq = np.diff(q)
        oil += disp[name].pos * dq[dq > 0].sum() - disp[name].neg * dq[dq < 0].sum()
    assert fixed.uncapped_time_s == pytest.approx(oil / flow, rel=1e-3)
    assert np.all(fixed.limiting == 4)  # the pump sets the speed everywhere
    free = schedule_free_bound(spec, PAPER_C, PAPER_A, None, **FAST)
    assert free.time_s <= fixed.uncapped_time_s


# --- the fixed-schedule bound ------------------------------------------------------------------


def test_fixed_bound_converges_in_n(paper):
    schedule = make_schedule(paper.schedule)
    times = [fixed_schedule_bound(paper, schedule, PAPER_C, PAPER_A, 1.0, n=n).time_s
             for n in (251, 1001, 4001)]
    assert abs(times[2] - times[1]) < 0.25 * abs(times[1] - times[0]) + 1e-9
    assert abs(times[2] - times[1]) < 1e-3


def test_topp_matches_the_trapezoidal_profile():
    """One joint q = s, speed limit v, acceleration limit a, at rest at both ends."""
    for length, v, a in ((4.0, 1.0, 0.5), (1.0, 2.0, 0.5)):
        s = np.linspace(0.0, length, 4001)
        rate = np.ones((s.size, 1))
        t = topp_time(s, rate, np.zeros_like(rate), np.array([a]), np.full(s.size, v * v))
        expected = length / v + v / a if length >= v * v / a else 2.0 * math.sqrt(length / a)
        assert t == pytest.approx(expected, rel=2e-3)


def test_accel_time_on_the_truck_loader():
    spec = load_spec(BOOMS / "truck-loader.yaml")  # slew has accel_rad_per_s2: 0.35
    cycle = spec.cycles[0]
    three_d, points, slews = cycle_points(cycle)
    schedule = make_schedule(spec.schedule)
    segment = (points[1], points[2], cycle.speed, three_d)  # the slewing segment
    times = [fixed_schedule_bound(spec, schedule, *segment, n=n, slew_start=slews[1])
             for n in (501, 2001)]
    for fixed in times:
        assert fixed.accel_time_s is not None and fixed.accel_time_s > fixed.time_s
    assert times[1].accel_time_s == pytest.approx(times[0].accel_time_s, rel=2e-3)


# --- failures and results --------------------------------------------------------------------


def test_infeasible_segment_names_the_first_invalid_s(paper):
    schedule = make_schedule(paper.schedule)
    a, b = (3.0, 0.0, 0.0), (11.0, 0.0, 0.0)  # the far end is out of reach
    fixed = fixed_schedule_bound(paper, schedule, a, b, 1.0, n=801)
    free = schedule_free_bound(paper, a, b, 1.0, **FAST)
    for bound in (fixed, free):
        assert not bound.feasible
        assert math.isinf(bound.time_s)
        assert "infeasible at s = " in bound.message
    s_fixed = float(fixed.message.split("s = ")[1].split(" m")[0])
    assert 3.0 < s_fixed < 8.0


def test_bad_inputs_raise(paper):
    with pytest.raises(BoundsError, match="tip speed"):
        schedule_free_bound(paper, PAPER_A, PAPER_B, 0.0)
    with pytest.raises(BoundsError, match="at least 2"):
        segment_path(PAPER_A, PAPER_B, False, 1)
    with pytest.raises(BoundsError, match="no length"):
        segment_path(PAPER_A, PAPER_A, False, 5)


def test_results_are_frozen(paper):
    free = schedule_free_bound(paper, PAPER_A, PAPER_B, 1.0, n_s=6, n_d3=32)
    with pytest.raises(ValueError):
        free.d3[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        free.time_s = 0.0  # type: ignore[misc]


def test_cycle_totals(boom_runs):
    _, runs = boom_runs(BOOMS / "paper-forwarder.yaml")
    no_pump, _, _ = runs["paper-abc"]
    assert no_pump.ideal_time_s == pytest.approx(8.0 + 4.0 * math.sqrt(2.0))
    assert no_pump.free_time_s == pytest.approx(no_pump.ideal_time_s, abs=1e-9)
    assert no_pump.fixed_time_s is not None and no_pump.fixed_time_s > no_pump.free_time_s


def test_bounds_module_is_pure():
    code = ("import sys, json\nimport boomtool.core.bounds\n"
            "print(json.dumps([m for m in ('click', 'yaml', 'matplotlib', 'jinja2', 'yourdfpy',"
            " 'toppra') if m in sys.modules]))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == []


# --- the chained (cycle-level) schedule-free bound ---------------------------------------------


def _all_cycles():
    return [pytest.param(path, cycle.name, id=f"{path.stem}-{cycle.name}")
            for path in YAML_BOOMS for cycle in load_spec(path).cycles]


@pytest.mark.parametrize("path, name", _all_cycles())
def test_chained_bound_is_at_least_the_sum_and_a_start_only_raises_it(path, name):
    spec = load_spec(path)
    cycle = spec.cycle(name)
    three_d, points, slews = cycle_points(cycle)
    for s in (spec, dataclasses.replace(spec, hydraulics=None)):
        summed = sum(schedule_free_bound(s, a, b, cycle.speed, three_d, slew_start=slew,
                                         **FAST).time_s
                     for (a, b), slew in zip(itertools.pairwise(points), slews, strict=False))
        free = cycle_schedule_free_bound(s, cycle, start_d3="free", **FAST)
        assert free.feasible, free.message
        assert free.time_s >= summed - 1e-9
        assert free.start_d3 is None
        ext = s.joints["extension"]
        for d3 in (ext.lower, 0.5 * (ext.lower + ext.upper), ext.upper):
            held = cycle_schedule_free_bound(s, cycle, start_d3=d3, **FAST)
            if held.feasible:
                assert held.time_s >= free.time_s - 1e-9
                assert held.segments[0].d3[0] == pytest.approx(d3, abs=1e-12)


def test_chained_trajectory_is_continuous_and_adds_up(paper):
    cycle = paper.cycle("paper-abc")
    bound = cycle_schedule_free_bound(paper, cycle, speed=2.0, start_d3=0.3, **FAST)
    assert isinstance(bound, CycleFreeBound) and bound.feasible
    assert len(bound.segments) == len(cycle.waypoints) - 1
    assert bound.start_d3 == 0.3
    assert bound.segments[0].d3[0] == pytest.approx(0.3, abs=1e-12)
    for part, nxt in itertools.pairwise(bound.segments):
        # the same cell at the same waypoint: the same representative state
        np.testing.assert_allclose(part.theta[-1, 1:], nxt.theta[0, 1:], atol=1e-9)
    shares = [float(np.sum(p.step_time_s)) for p in bound.segments]
    assert [p.time_s for p in bound.segments] == pytest.approx(shares, rel=1e-12)
    assert sum(shares) == pytest.approx(bound.time_s, rel=1e-9)
    assert bound.trajectory_time_s == pytest.approx(
        sum(p.trajectory_time_s for p in bound.segments), rel=1e-12)
    assert bound.trajectory_time_s >= bound.time_s
    # the returned joint states keep the tip on the path
    from boomtool.core.kinematics import forward_planar

    _, points, _ = cycle_points(cycle)
    for part, (a, b) in zip(bound.segments, itertools.pairwise(points), strict=True):
        r, z = forward_planar(paper.geometry, part.theta[:, 1], part.theta[:, 2],
                              part.theta[:, 3])
        tip = segment_path(a, b, False, part.s.size).tip
        np.testing.assert_allclose(np.stack([r, z], axis=-1), tip, atol=1e-9)


def test_chained_bound_of_one_segment_is_the_segment_bound(paper):
    cycle = Cycle("one", ((PAPER_C[0], PAPER_C[2]), (PAPER_A[0], PAPER_A[2])), 1.5)
    chained = cycle_schedule_free_bound(paper, cycle, start_d3="free", n_s=11, n_d3=128)
    single = schedule_free_bound(paper, PAPER_C, PAPER_A, 1.5, n_s=11, n_d3=128)
    assert chained.time_s == pytest.approx(single.time_s, rel=1e-12)
    np.testing.assert_allclose(chained.segments[0].d3, single.d3)


def test_chained_band_gives_the_full_dp(paper):
    cycle = paper.cycle("paper-abc")
    for speed in (1.0, 3.0):
        dense = cycle_schedule_free_bound(paper, cycle, speed, 0.2, n_s=11, n_d3=128, band=127)
        banded = cycle_schedule_free_bound(paper, cycle, speed, 0.2, n_s=11, n_d3=128, band=1)
        assert banded.time_s == pytest.approx(dense.time_s, rel=1e-12)


def test_chained_paper_cycle_is_length_over_speed(paper):
    """Nothing saturates so badly on the paper cycle at 1 m/s that the extension could not
    carry over from one segment to the next: the chained bound is the ideal time, from the
    simulator's initial state."""
    cycle = paper.cycle("paper-abc")
    bound = cycle_schedule_free_bound(paper, cycle, 1.0)
    r0, z0 = cycle.waypoints[0]
    start = initial_state(paper, make_schedule(paper.schedule), r0, z0)[3]
    assert bound.feasible and bound.start_d3 == pytest.approx(start)
    assert bound.time_s == pytest.approx(8.0 + 4.0 * math.sqrt(2.0), abs=1e-3)
    assert bound.time_s == pytest.approx(13.657, abs=1e-3)


@pytest.fixture(scope="module")
def chained_bounds():
    """Per boom with a schedule and cycles: {cycle: chained bound (with the pump, from the
    simulator's initial state)}."""
    cache = {}

    def get(path):
        if path not in cache:
            spec = load_spec(path)
            cache[path] = {c.name: cycle_schedule_free_bound(spec, c) for c in spec.cycles}
        return cache[path]

    return get


@pytest.mark.parametrize("path", _bounded_specs(fast=("paper-forwarder",)))
@pytest.mark.parametrize("mode", ["exact", "paper"])
def test_simulation_is_never_below_the_chained_bound(boom_runs, chained_bounds, path, mode):
    _, runs = boom_runs(path)
    ran = 0
    for name, (no_pump, _, sims) in runs.items():
        sim = sims[mode]
        if sim is None:
            continue
        ran += 1
        bound = chained_bounds(path)[name]
        assert bound.feasible, bound.message
        assert bound.start_d3 is not None  # the simulator's initial extension
        tol = sum(sim_tolerance(sim.speed, seg.ideal_time_s) for seg in sim.segments)
        assert sim.time_s >= bound.time_s - tol
        # chaining only tightens the summed bound (with the pump: the no-pump sum is lower)
        assert bound.time_s >= no_pump.free_time_s - 1e-9
    assert ran >= 1


def test_chained_bound_converges(paper):
    """Paper cycle at 5 m/s (the joints limit): refining n_d3 ∝ n_s² raises the bound by
    less and less, the optimal trajectory's own time stays above it and the gap shrinks; for a
    fixed path grid halving the cells never lowers it."""
    cycle = paper.cycle("paper-abc")
    grids = ((6, 64), (11, 256), (21, 1024))
    runs = [cycle_schedule_free_bound(paper, cycle, 5.0, 0.0, n_s=n_s, n_d3=n_d3)
            for n_s, n_d3 in grids]
    times = [b.time_s for b in runs]
    gaps = [b.trajectory_time_s - b.time_s for b in runs]
    steps = np.diff(times)
    assert np.all(steps > 0)
    assert steps[1] < 0.75 * steps[0]
    assert all(g >= 0 for g in gaps) and gaps[2] < gaps[0]
    assert gaps[2] < 0.05 * times[2]
    nested = [cycle_schedule_free_bound(paper, cycle, 5.0, 0.0, n_s=11, n_d3=n).time_s
              for n in (64, 128, 256, 512)]
    assert all(b >= a - 1e-12 for a, b in itertools.pairwise(nested))


def test_chained_bound_infeasible_start_and_bad_inputs(paper):
    cycle = paper.cycle("paper-abc")
    out = cycle_schedule_free_bound(paper, cycle, start_d3=5.0, **FAST)
    assert not out.feasible and math.isinf(out.time_s)
    assert "outside the extension's limits" in out.message
    assert len(out.segments) == len(cycle.waypoints) - 1
    with pytest.raises(BoundsError, match="start_d3"):
        cycle_schedule_free_bound(paper, cycle, start_d3="fixed", **FAST)
    with pytest.raises(BoundsError, match="tip speed"):
        cycle_schedule_free_bound(paper, cycle, speed=-1.0, **FAST)
    far = Cycle("far", ((3.0, 0.0), (11.0, 0.0)), 1.0)
    out = cycle_schedule_free_bound(paper, far, start_d3="free", **FAST)
    assert not out.feasible and out.message.startswith("segment 1: infeasible at s = ")


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_compare_uses_the_chained_bound(paper, chained_bounds):
    from boomtool.core.compare import compare_cycle

    cycle = paper.cycle("paper-abc")
    c = compare_cycle(paper, cycle, strategies=())
    chained = chained_bounds(BOOMS / "paper-forwarder.yaml")["paper-abc"]
    assert c.bound_s == pytest.approx(chained.time_s, rel=1e-12)


@pytest.mark.slow  # a compare (five strategies and three bounds) per example (~4 s each)
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(name=st.sampled_from(["paper-forwarder", "paper-forwarder-accel"]),
       points=st.lists(st.tuples(st.floats(2.5, 6.5), st.floats(-2.5, 2.0)), min_size=3,
                       max_size=3),
       speed=st.floats(0.5, 1.5))
def test_no_strategy_and_no_simulated_cycle_beats_a_figure_called_a_bound(name, points, speed):
    """Issue 31: every figure named a bound (compare's schedule-free cycle bound, the report's,
    the sweep's: one function; the capacity-floor bound for the strategies that hold the floor)
    is met by every strategy and by the simulated cycle; the fixed-schedule acceleration figure
    is a reference, which the law may beat."""
    from boomtool.core.compare import CAPACITY_FLOOR, compare_cycle

    spec = load_spec(BOOMS / f"{name}.yaml")
    assume(all(math.dist(a, b) > 0.5 for a, b in itertools.pairwise(points)))
    cycle = Cycle("random", tuple(points), speed)
    result = compare_cycle(spec, cycle)
    assume(np.isfinite(result.bound_s))
    tol = sum(sim_tolerance(speed, math.dist(a, b) / speed)
              for a, b in itertools.pairwise(points))
    ran = [s for s in result.strategies if not s.failed]
    assume(ran)
    for s in ran:
        assert s.time_s >= result.bound_s - tol, (s.name, s.time_s, result.bound_s)
        if np.isfinite(result.floor_bound_s) and s.min_capacity_ratio >= CAPACITY_FLOOR:
            assert s.time_s >= result.floor_bound_s - tol, (s.name, "floor")
    try:
        sim = simulate_cycle(spec, cycle)
    except SimulationError:
        return
    assert sim.time_s >= result.bound_s - tol
