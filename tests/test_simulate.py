"""The simulator reproduces the paper's table and never exceeds a limit in exact mode."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boomtool.core.errors import SimulationError
from boomtool.core.gates import DEFAULT_THRESHOLDS, end_stop_speeds
from boomtool.core.kinematics import reachable_mask
from boomtool.core.simulate import SERIES_COLUMNS, simulate, simulate_cycle
from boomtool.core.spec import Cycle


@pytest.fixture(scope="module")
def paper_runs(paper_spec):
    return {mode: simulate(paper_spec, mode=mode).cycles[0] for mode in ("paper", "exact")}


def test_paper_mode_reproduces_the_paper_table(paper_runs):
    ab, bc, ca = paper_runs["paper"].segments
    # A→B: 4.00 s, nothing saturated, d3 does not move
    assert ab.time_s == pytest.approx(4.00, abs=0.005)
    assert ab.saturated == []
    series = paper_runs["paper"].series
    d3 = series[series[:, SERIES_COLUMNS.index("segment")] == 0, SERIES_COLUMNS.index("d3_m")]
    assert np.ptp(d3) < 1e-9
    # B→C: 4.00 s, the extension reaches its speed limit, no scaling needed
    assert bc.time_s == pytest.approx(4.00, abs=0.005)
    assert bc.saturated == ["extension"]
    assert bc.min_scale == 1.0
    # C→A: 5.77 s ± 0.05, jib and extension saturated, the command scaled
    assert ca.time_s == pytest.approx(5.77, abs=0.05)
    assert set(ca.saturated) == {"jib", "extension"}
    assert ca.min_scale < 0.5
    assert ca.ideal_time_s == pytest.approx(4 * math.sqrt(2), abs=1e-9)


def test_exact_mode_is_at_least_as_good(paper_runs):
    paper, exact = paper_runs["paper"].segments, paper_runs["exact"].segments
    for p, e in zip(paper, exact, strict=True):
        assert e.time_s <= p.time_s + 1e-9
        assert e.max_speed_ratio <= 1.0 + 1e-9
    assert exact[2].time_s <= 5.67
    assert exact[2].min_scale == 1.0


def test_path_followed_and_within_limits(paper_runs, paper_spec):
    for run in paper_runs.values():
        for seg in run.segments:
            assert seg.max_path_error_m < 1e-3
            assert all(m >= 0.0 for m in seg.limit_margin.values())
        series = run.series
        for i, name in enumerate(("slew", "boom", "jib", "extension")):
            joint = paper_spec.joints[name]
            col = series[:, 2 + i]
            assert col.min() >= joint.lower - 1e-12 and col.max() <= joint.upper + 1e-12


def test_time_step_independence(paper_spec):
    coarse = simulate(paper_spec, mode="paper", dt=1e-3).cycles[0].segments[2].time_s
    fine = simulate(paper_spec, mode="paper", dt=5e-4).cycles[0].segments[2].time_s
    assert abs(coarse - fine) < 0.01


def test_unreachable_start_names_the_cycle(paper_spec):
    cycle = Cycle("far", ((20.0, 0.0), (3.0, 0.0)), 1.0)
    with pytest.raises(SimulationError, match="cycle far: start point"):
        simulate_cycle(paper_spec, cycle)


def test_stuck_segment_names_the_segment(paper_spec):
    # an end point outside the workspace: the tip runs into the limits and stops
    cycle = Cycle("reach-out", ((3.0, 0.0), (12.0, 0.0)), 1.0)
    pattern = r"cycle reach-out segment 1 \(\(3, 0\) -> \(12, 0\)\)"
    with pytest.raises(SimulationError, match=pattern):
        simulate_cycle(paper_spec, cycle)


def test_bad_dt_and_speed(paper_spec):
    with pytest.raises(SimulationError, match="dt"):
        simulate(paper_spec, dt=0.0)
    with pytest.raises(SimulationError, match="speed"):
        simulate(paper_spec, speed=math.nan)


@settings(max_examples=15, deadline=None)
@given(r0=st.floats(1.5, 7.0), z0=st.floats(-3.0, 3.0), r1=st.floats(1.5, 7.0),
       z1=st.floats(-3.0, 3.0), speed=st.floats(0.3, 2.0), asym=st.booleans())
def test_random_segments_exact_mode_respects_limits(paper_spec, r0, z0, r1, z1, speed, asym):
    spec = paper_spec
    if asym:
        joints = dict(spec.joints)
        joints["jib"] = dataclasses.replace(joints["jib"], speed_neg=0.8)
        joints["extension"] = dataclasses.replace(joints["extension"], speed_neg=0.3)
        spec = dataclasses.replace(spec, joints=joints)
    pts = np.linspace([r0, z0], [r1, z1], 60)
    if math.dist((r0, z0), (r1, z1)) < 0.05 or not reachable_mask(
            spec.geometry, spec.joints, pts[:, 0], pts[:, 1]).all():
        return
    try:
        run = simulate_cycle(spec, Cycle("random", ((r0, z0), (r1, z1)), speed))
    except SimulationError:
        return  # a straight line can need joint travel beyond a limit; that is reported
    seg = run.segments[0]
    assert seg.max_speed_ratio <= 1.0 + 1e-9
    if max(end_stop_speeds(spec, run).values()) > DEFAULT_THRESHOLDS["end_stop_speed"]:
        # a joint ran into its end stop at speed, which check's end_stop_speed gate fails:
        # the step that crosses the stop is cut there while the other joints keep their speed,
        # so the tip jumps (test_running_into_an_end_stop_is_reported)
        return
    # the segment ends within 1 mm of its end point: at most 1 mm / speed + one step early;
    # zero-order-hold integration moves the tip along chords, which can run ahead of the
    # commanded speed by a few parts in 10^4 (there is no along-track time reference), and by
    # up to 0.5 % next to a stretched jib, where the joints move fast (hypothesis found
    # (7, 0) -> (7, -1) m at 1 m/s, jib at 4 deg: 0.995 s for 1.000 s, before issue 11 too)
    assert seg.time_s >= seg.ideal_time_s * (1 - 1e-2) - 1e-3 / speed - 1e-3
    assert seg.max_path_error_m < 5e-3


def test_running_into_an_end_stop_is_reported(paper_spec):
    """Found by hypothesis (session 8): from (7, -1.5) to (7, -1.75) m at 0.5 m/s the boom and
    the jib turn against each other next to a stretched jib, the jib at its speed limit, until
    the jib reaches its 2 deg stop at its full speed (the paper boom has no braking zone and no
    acceleration limits). The run reports it: the jib arrives at its stop at 100 % of its speed
    limit (the speed of its last full step: the step that reaches the stop is cut to the rest
    of the way), which check's end_stop_speed gate (25 %) fails. Before session 12 that last
    step was not cut: the step ended at the stop while the boom kept its speed, the tip jumped
    2 mm and the segment ended 2 % early; now the tip stays on its line."""
    run = simulate_cycle(paper_spec, Cycle("random", ((7.0, -1.5), (7.0, -1.75)), 0.5))
    stops = end_stop_speeds(paper_spec, run)
    assert stops["jib"] == pytest.approx(1.0)
    assert stops["jib"] > DEFAULT_THRESHOLDS["end_stop_speed"]
    assert run.segments[0].max_path_error_m < 1e-4
    assert run.segments[0].time_s == pytest.approx(run.segments[0].ideal_time_s, abs=2e-3)
