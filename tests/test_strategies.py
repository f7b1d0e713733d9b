"""Redundancy strategies: every one respects the limits and keeps the tip on its command;
the compare command's JSON shape."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from boomtool.app.cli import cli
from boomtool.core.control import Controller, exact_saturation, speed_box
from boomtool.core.kinematics import jacobian_planar
from boomtool.core.schedule import make_schedule
from boomtool.core.strategies import (
    CapacityGradientStrategy,
    LookAheadStrategy,
    PseudoInverseStrategy,
)

from .conftest import PAPER


@pytest.fixture(scope="module")
def ctrl(paper_spec):
    return Controller.from_spec(paper_spec, make_schedule(paper_spec.schedule))


def _strategies(ctrl, spec):
    s = np.linspace(0.0, 4.0, 41)
    look = LookAheadStrategy(ctrl, [(s, np.linspace(0.0, 1.4, 41))])
    look.begin_segment(0, (1.5, 0.0, 1.0), (5.5, 0.0, 1.0))
    strict = LookAheadStrategy(ctrl, [(s, np.linspace(0.0, 1.4, 41))], strict=True)
    strict.begin_segment(0, (1.5, 0.0, 1.0), (5.5, 0.0, 1.0))
    return [PseudoInverseStrategy(ctrl), CapacityGradientStrategy(ctrl, spec), look, strict]


@settings(max_examples=60, deadline=None)
@given(t1=st.floats(math.radians(10), math.radians(120)),
       t2=st.floats(math.radians(5), math.radians(175)), d3=st.floats(0.0, 1.4),
       heading=st.floats(0, 2 * math.pi), speed=st.floats(0.1, 2.5),
       along=st.floats(0.0, 4.0))
def test_every_strategy_within_limits_and_parallel(paper_spec, ctrl, t1, t2, d3, heading,
                                                    speed, along):
    q = (0.0, t1, t2, d3)
    rd, zd = speed * math.cos(heading), speed * math.sin(heading)
    for strategy in _strategies(ctrl, paper_spec):
        res = strategy.step(q, rd, zd, 0.0, False, along)
        for i, v in enumerate(res.joint_speed):
            lo, hi = speed_box(ctrl, q, i)
            assert lo - 1e-9 <= v <= hi + 1e-9, strategy.name
        if not res.singular:
            tip = jacobian_planar(paper_spec.geometry, t1, t2, d3) @ np.array(
                res.joint_speed[1:])
            np.testing.assert_allclose(tip, res.scale * np.array([rd, zd]), atol=1e-8)


def test_pseudo_inverse_is_the_minimum_norm_solution(paper_spec, ctrl):
    q = (0.0, 0.9, 2.0, 0.7)
    res = PseudoInverseStrategy(ctrl).step(q, 0.1, -0.05, 0.0, False, 0.0)
    jac = jacobian_planar(paper_spec.geometry, *q[1:])
    np.testing.assert_allclose(res.joint_speed[1:], np.linalg.pinv(jac) @ [0.1, -0.05],
                               atol=1e-12)


def test_capacity_gradient_moves_towards_more_capacity(paper_spec, ctrl):
    from boomtool.core.lift import capacity

    q = (0.0, 0.9, 2.0, 1.2)
    strategy = CapacityGradientStrategy(ctrl, paper_spec)
    res = strategy.step(q, 0.0, 0.0, 0.0, False, 0.0)  # no tip motion: pure self-motion
    dt = 1e-3
    q_next = np.array(q) + dt * np.array(res.joint_speed)
    before = capacity(paper_spec.geometry, paper_spec.lift, q[1], q[2], q[3]).payload
    after = capacity(paper_spec.geometry, paper_spec.lift, q_next[1], q_next[2],
                     q_next[3]).payload
    assert float(after) >= float(before)


def test_strict_saturation_keeps_the_law_and_slows_the_tip():
    # the preferred λ needs more than the box allows at s = 1: strict keeps λ, lowers s
    p, n = (0.5, 0.2, 0.3), (0.0, 0.6, 0.8)
    lo, hi = (-1.0, -1.0, -0.42), (1.0, 1.0, 0.42)
    s_free, _ = exact_saturation(p, n, lo, hi, lambda_pref=0.3)
    s_strict, lam_strict = exact_saturation(p, n, lo, hi, lambda_pref=0.3, strict=True)
    assert lam_strict == pytest.approx(0.3)
    assert s_strict < s_free
    qdot = s_strict * np.array(p) + lam_strict * np.array(n)
    assert np.all(qdot <= np.array(hi) + 1e-12) and np.all(qdot >= np.array(lo) - 1e-12)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), tips=st.integers(1, 6), per_tip=st.integers(1, 40))
def test_capacity_ratio_with_repeated_tips_is_its_definition(paper_spec, seed, tips, per_tip):
    """point_capacity_ratio computes the best extension once per distinct tip point (the
    bound's lattice repeats each tip thousands of times): the same values, to the bit, as the
    definition, the capacity with d3 over the best over 41 extensions and d3 itself."""
    from boomtool.core.fit import point_capacity_ratio
    from boomtool.core.kinematics import inverse_planar
    from boomtool.core.lift import capacity

    rng = np.random.default_rng(seed)
    r = np.repeat(rng.uniform(-0.5, 9.0, tips), per_tip)
    z = np.repeat(rng.uniform(-4.0, 6.0, tips), per_tip)
    d3 = rng.uniform(-0.1, 1.5, r.size)
    ext = paper_spec.joints["extension"]
    grid = np.column_stack([np.tile(np.linspace(ext.lower, ext.upper, 41), (r.size, 1)), d3])
    sol = inverse_planar(paper_spec.geometry, r[:, None], z[:, None], grid,
                         paper_spec.joints["boom"], paper_spec.joints["jib"])
    cap = np.full(grid.shape, np.nan)
    cap[sol.valid] = capacity(paper_spec.geometry, paper_spec.lift, sol.theta_boom[sol.valid],
                              sol.theta_jib[sol.valid], grid[sol.valid]).payload
    best = np.max(np.where(np.isfinite(cap), cap, -np.inf), axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        expected = np.where(np.isfinite(cap[:, -1]),
                            np.minimum(np.where(best > 0, cap[:, -1] / best, 1.0), 1.0), np.nan)
    got = point_capacity_ratio(paper_spec, r.reshape(tips, per_tip), z.reshape(tips, per_tip),
                               d3.reshape(tips, per_tip))
    np.testing.assert_array_equal(got, expected.reshape(tips, per_tip))


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_compare_json_shape():
    result = CliRunner().invoke(cli, ["compare", str(PAPER), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert set(data) == {"boom", "cycles"}
    cycle = data["cycles"][0]
    assert set(cycle) == {"name", "bound_s", "strategies", "accel_reference_s"}
    assert cycle["bound_s"] == pytest.approx(13.657, abs=2e-3)
    assert cycle["accel_reference_s"] is None  # the paper boom has no acceleration limits
    names = [s["name"] for s in cycle["strategies"]]
    assert names[:2] == ["schedule-paper", "schedule-exact"]
    for s in cycle["strategies"]:
        assert set(s) == {"name", "time_s", "ratio_to_bound", "min_capacity_ratio",
                          "ratio_to_accel_reference"}
        # no strategy beats the lower bound (the simulation stops within 1 mm of each end)
        assert s["time_s"] >= cycle["bound_s"] - 0.01
        assert 0.0 < s["min_capacity_ratio"] <= 1.0


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_compare_reports_the_ratio_to_the_acceleration_reference():
    """With acceleration limits compare adds the acceleration-aware fixed-schedule reference
    (not a bound: the law may beat it) and each strategy's ratio to it; the schedule law with
    its state stays within 1 % of it."""
    from boomtool.adapters.io.loader import load_spec
    from boomtool.core.compare import compare_cycle

    spec = load_spec(PAPER.parent / "paper-forwarder-accel.yaml")
    res = compare_cycle(spec, spec.cycles[0], strategies=("schedule-exact",))
    assert res.accel_reference_s > res.bound_s
    ratio = res.strategies[0].ratio_to_accel_reference
    assert ratio == pytest.approx(res.strategies[0].time_s / res.accel_reference_s)
    assert 0.99 < ratio < 1.01
