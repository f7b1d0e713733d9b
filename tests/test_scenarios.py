"""The scenario battery (core/scenarios.py) and the motion gates it feeds: achieved motion in
the series, the battery for every boom, its measures on synthetic series, and issue 26's proof
that today's law fails the truck loader with realistic valves while the ideal truck passes the
end-stop gate."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boomtool.core import gates as core_gates
from boomtool.core.control import Controller
from boomtool.core.measures import motion_figures
from boomtool.core.replay import JoystickTrace, TaskTiming, replay_joystick
from boomtool.core.scenario_data import KINDS, Scenario
from boomtool.core.scenarios import battery, plant_variants, run_battery
from boomtool.core.simulate import (
    ACCEL_COLUMNS,
    CMD_SPEED_COLUMNS,
    SERIES_COLUMNS,
    SPEED_COLUMNS,
    simulate_cycle,
)
from boomtool.core.tip_path import commanded_path, path_error

from .conftest import BOOM_FILES, BOOMS

#: Acceleration and deceleration limits a truck loader's ECU ramps with [rad/s², m/s²].
TRUCK_RAMPS = {"slew": (0.35, 0.5), "boom": (0.5, 0.8), "jib": (0.6, 0.9),
               "extension": (0.5, 0.8)}


def ramped(spec, valves: bool, braking: str = "predicted"):
    """``spec`` with :data:`TRUCK_RAMPS` on every joint and, with ``valves``, issue 26's valve
    model: 80 ms lag, 30 ms delay, 5 % dead band; ``braking``: the law's (``measured``: the law
    before issue 27, which brakes on the measured position only)."""
    extra = dict(valve_lag=0.08, valve_delay=0.03, valve_dead_band=0.05) if valves else {}
    joints = {n: dataclasses.replace(j, accel_max=TRUCK_RAMPS[n][0], decel_max=TRUCK_RAMPS[n][1],
                                     **extra) for n, j in spec.joints.items()}
    return dataclasses.replace(spec, joints=joints,
                               control=dataclasses.replace(spec.control, braking=braking))


@pytest.fixture(scope="module")
def truck():
    from boomtool.adapters.io.loader import load_spec

    return load_spec(BOOMS / "truck-loader.yaml")


def _line(mode: str, deflection, hold: float, settle: float = 2.0) -> JoystickTrace:
    return JoystickTrace(mode, np.array([0.0, hold, hold + settle]),
                         np.array([deflection, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)], dtype=float))


# ---------------------------------------------------------------- achieved motion in the series


def test_series_has_achieved_and_commanded_motion_and_integrates_the_achieved(truck):
    spec = ramped(truck, valves=True)
    res = replay_joystick(spec, _line("cylindrical", (1.0, 0.0, 0.0), 1.0), (5.0, 0.7), 0.5)
    s = res.run.series
    dt = 1e-3
    v, cmd = s[:, SPEED_COLUMNS], s[:, CMD_SPEED_COLUMNS]
    # the valves' lag and delay: the achieved speed trails the command
    assert np.max(np.abs(v - cmd)) > 0.01
    assert np.all(v[:30] == 0.0) and np.any(cmd[:30] != 0.0)  # 30 ms delay
    # positions move by the achieved speed (no limit is reached here)
    q = s[:, 2:6]
    assert np.allclose(np.diff(q, axis=0), dt * v[:-1], atol=1e-12)
    # accelerations are the achieved speeds' differences
    acc = s[:, ACCEL_COLUMNS]
    assert np.allclose(acc[1:], np.diff(v, axis=0) / dt)
    assert len(SERIES_COLUMNS) == s.shape[1]


def test_joystick_path_error_is_measured_against_the_commanded_line(truck):
    spec = ramped(truck, valves=True)
    res = replay_joystick(spec, _line("cylindrical", (1.0, 1.0, 0.0), 1.0), (4.0, 0.7), 0.5)
    err = res.run.column("path_error_m")
    seg = res.run.segments[0]
    assert seg.max_path_error_m == pytest.approx(float(err.max()))
    assert seg.max_path_error_m > 1e-4  # no longer always 0 in --joystick mode
    # the same figure from the line itself: the command is a constant diagonal
    r, z = res.run.column("r_m"), res.run.column("z_m")
    u = np.array([1.0, 1.0]) / math.sqrt(2.0)
    d = np.stack([r - r[0], z - z[0]], axis=1)
    off = np.abs(d @ np.array([-u[1], u[0]]))
    assert float(off.max()) == pytest.approx(seg.max_path_error_m, rel=1e-6, abs=1e-9)


def test_at_an_end_stop_the_achieved_speed_is_zero(truck):
    spec = ramped(truck, valves=False)
    slew = spec.joints["slew"]
    start = slew.upper - 0.05
    trace = _line("cylindrical", (0.0, 0.0, 1.0), 1.5)
    res = replay_joystick(spec, trace, (5.0, 0.7), 0.5, slew=start)
    s = res.run.series
    at = s[:, 2] >= slew.upper - 1e-12
    assert at.any()
    assert np.all(s[at, SPEED_COLUMNS.start] <= 0.0)  # never pushed on into the stop


# ---------------------------------------------------------------- the commanded tip path


def test_tip_path_lag_along_the_line_is_no_error_a_side_step_is():
    t = np.arange(0.0, 2.0, 0.001)
    v = np.tile([0.5, 0.0, 0.0], (len(t), 1))
    path = commanded_path(t, v, np.zeros(3))
    lagging = path.copy()
    lagging[:, 0] -= 0.2  # 0.2 m behind, on the line (and before the start: extended)
    assert np.max(path_error(t, lagging, path)) < 1e-12
    # a stroke of 1 s, released; the tip coasts 0.3 m past its end along the line: that is
    # overshoot, not path error
    stroke = np.where(t[:, None] < 1.0, v, 0.0)
    ended = commanded_path(t, stroke, np.zeros(3))
    coasting = ended.copy()
    coasting[:, 0] += np.clip(t - 1.0, 0.0, 0.3)
    assert coasting[-1, 0] == pytest.approx(ended[-1, 0] + 0.3)
    assert np.max(path_error(t, coasting, ended)) < 1e-12
    aside = path.copy()
    aside[:, 2] += 0.01
    assert np.allclose(path_error(t, aside, path), 0.01)


@settings(max_examples=30, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(0.001, 0.05))
def test_tip_path_error_of_a_corner_is_the_distance_to_the_nearest_leg(a, b, offset):
    # an L-shaped command: +x for 1 s, then (a, b) for 1 s; a point offset from the first leg
    t = np.arange(0.0, 2.0, 0.01)
    v = np.where(t[:, None] < 1.0, [1.0, 0.0], [a, b])
    path = commanded_path(t, v, np.zeros(2))
    first_leg = t < 1.0
    tip = path + np.where(first_leg[:, None], [0.0, offset], 0.0)
    err = path_error(t, tip, path)
    assert np.all(err[first_leg] <= offset + 1e-9)
    assert np.all(err[~first_leg] <= 1e-9)


# ---------------------------------------------------------------- the battery, any boom


@pytest.mark.parametrize("path", [p for p in BOOM_FILES if p.suffix == ".yaml"],
                         ids=lambda p: p.stem)
def test_battery_is_generated_for_every_boom(path):
    from boomtool.adapters.io.loader import load_spec
    from boomtool.core.kinematics import reachable_mask

    spec = load_spec(path)
    scenarios = battery(spec)
    names = [s.name for s in scenarios]
    assert len(names) == len(set(names))
    assert {s.kind for s in scenarios} == set(KINDS)
    for sc in scenarios:
        assert isinstance(sc, Scenario) and sc.trace.mode in ("cylindrical", "cartesian")
        assert reachable_mask(spec.geometry, spec.joints, sc.start[0], sc.start[1]), sc.name
        assert np.all(np.abs(sc.trace.deflection) <= 1.0)
        assert sc.release_s is None or 0 < sc.release_s < sc.trace.t[-1]
    pushes = {(s.joint, s.side) for s in scenarios if s.kind == "end_stop"}
    assert {(j, side) for j in ("slew", "boom", "jib", "extension")
            for side in ("lower", "upper")} >= pushes and len(pushes) >= 4


def test_plant_variants_scale_the_valves_and_default_a_spec_without_timing(truck):
    plants = plant_variants(truck)  # no valve data: spec == ideal, robust on the default
    assert [p.name for p in plants] == ["spec", "lag x0.5", "lag x1.5"]
    assert plants[0].dynamics.ideal
    assert "default valve timing" in plants[2].note
    assert plants[2].dynamics.lag[0] == pytest.approx(1.5 * 0.06)
    real = plant_variants(ramped(truck, valves=True))
    assert [p.name for p in real] == ["spec", "ideal", "lag x0.5", "lag x1.5"]
    assert real[3].dynamics.delay == tuple(0.045 for _ in range(4))
    assert real[3].dynamics.dead_band == real[0].dynamics.dead_band


# ---------------------------------------------------------------- measures on synthetic series


def _series(q: np.ndarray, v: np.ndarray, dt: float = 1e-3) -> np.ndarray:
    n = len(q)
    s = np.zeros((n, len(SERIES_COLUMNS)))
    s[:, 0] = np.arange(n) * dt
    s[:, 2:6] = q
    s[:, SPEED_COLUMNS] = v
    s[:, CMD_SPEED_COLUMNS] = v
    s[1:, ACCEL_COLUMNS] = np.diff(v, axis=0) / dt
    return s


def test_motion_figures_read_an_arrival_an_acceleration_and_chatter(truck):
    spec = ramped(truck, valves=False)
    ctrl = Controller.from_spec(spec)
    n = 2000
    q = np.tile([0.0, 1.0, 1.0, 0.5], (n, 1))
    v = np.zeros((n, 4))
    ext = spec.joints["extension"]
    # the extension runs into its upper stop at 0.2 m/s (57 % of 0.35 m/s)
    q[:100, 3] = ext.upper - 0.2 * 1e-3 * np.arange(100, 0, -1)
    v[:100, 3] = 0.2
    q[100:, 3] = ext.upper
    # the jib speeds up at 0.3 rad/s² (half its limit) and brakes at 0.9 (its decel limit)
    v[200:400, 2] = 0.3 * 1e-3 * np.arange(200)
    v[400:466, 2] = v[399, 2] - 0.9 * 1e-3 * np.arange(1, 67)
    fig = motion_figures(_series(q, v), ctrl)
    assert fig.end_stop.joint == "extension"
    assert fig.end_stop.value == pytest.approx(0.2 / ext.speed_pos)
    assert fig.reached[3] == (False, True)
    assert fig.accel.value == pytest.approx(1.0, rel=1e-6) and fig.accel.joint == "jib"
    # a boom sitting on its lower stop with its speed alternating every 50 ms: 20 flips/s
    q2 = np.tile([0.0, spec.joints["boom"].lower, 1.0, 0.5], (n, 1))
    v2 = np.zeros((n, 4))
    v2[:, 1] = np.where((np.arange(n) // 50) % 2, 0.01, -0.01)
    chatter = motion_figures(_series(q2, v2), ctrl).chatter
    assert chatter.joint == "boom" and chatter.value == pytest.approx(20.0, rel=0.05)


def test_release_reference_is_zero_without_valves_or_limits(paper_spec):
    # the paper's boom: no acceleration limits, an ideal plant: the joints stop at once
    result = run_battery(paper_spec, scenarios=battery(paper_spec)[:1],
                         plants=plant_variants(paper_spec)[:1])
    (m,) = result.measures
    assert m.stop_distance_m == 0.0 and m.release_reference_m == 0.0


def test_a_late_task_is_seeded_and_tells_the_step_its_period(truck):
    spec = ramped(truck, valves=True)
    trace = _line("cylindrical", (1.0, 0.0, 0.0), 1.0)
    late = TaskTiming(jitter=0.3, stalls=((0.5, 0.02),), seed=3, substeps=10)
    a = replay_joystick(spec, trace, (5.0, 0.7), 0.5, timing=late).run.series
    b = replay_joystick(spec, trace, (5.0, 0.7), 0.5, timing=late).run.series
    assert np.array_equal(a, b)
    cmd = a[:, CMD_SPEED_COLUMNS]
    changes = np.flatnonzero(np.any(np.diff(cmd, axis=0) != 0.0, axis=1)) + 1
    gaps = np.diff(changes) * 1e-4
    assert gaps.max() >= 0.02  # the stall
    # per task the command changes by at most the limit × the period the step was told
    ideal = replay_joystick(ramped(truck, valves=False), trace, (5.0, 0.7), 0.5,
                            timing=late).run
    fig = motion_figures(ideal.series, Controller.from_spec(spec), task_accel=True)
    assert fig.accel.value <= 1.0 + 1e-6


# ---------------------------------------------------------------- issue 26's proof


def _evaluate(spec, level: str):
    return core_gates.evaluate_spec(spec, scenarios=level)


@pytest.mark.parametrize("level", ["quick", pytest.param("full", marks=pytest.mark.slow)])
def test_today_law_fails_the_truck_with_realistic_valves(truck, level):
    """Issue 26: accel/decel on every joint, 80 ms lag, 30 ms delay, 5 % dead band, under
    today's law (it brakes on the measured position only): end_stop_speed (achieved), off_line
    and robust fail, each naming a scenario."""
    ev = _evaluate(ramped(truck, valves=True, braking="measured"), level)
    for name in ("end_stop_speed", "off_line", "robust"):
        g = ev.gate(name)
        assert g.passed is False, (name, g)
        assert "scenario " in g.message, (name, g.message)
    assert ev.gate("end_stop_speed").value > 0.3  # the jib or boom arrives at a third of speed
    assert ev.gate("off_line").value > 0.05
    assert ev.gate("scenarios").passed is True


@pytest.mark.parametrize("level", ["quick", pytest.param("full", marks=pytest.mark.slow)])
def test_the_valve_aware_law_stops_the_realistic_truck_at_its_limits(truck, level):
    """Issue 27: braking on the predicted position (the controller's valve model), with the
    dead band jumped: every end stop and push arrives at <= 5 % of its speed limit on the
    spec's valves (under the law before it: 30-60 %), no joint changes its command by more
    than its limits allow."""
    ev = _evaluate(ramped(truck, valves=True), level)
    g = ev.gate("end_stop_speed")
    assert g.passed is True and g.value <= 0.05, g
    before = _evaluate(ramped(truck, valves=True, braking="measured"), "quick")
    assert before.gate("end_stop_speed").value > 6 * max(g.value, 0.05)


@pytest.mark.parametrize("level", ["quick", pytest.param("full", marks=pytest.mark.slow)])
def test_the_ideal_truck_with_acceleration_limits_passes_the_end_stop_gate(truck, level):
    ev = _evaluate(ramped(truck, valves=False), level)
    g = ev.gate("end_stop_speed")
    assert g.passed is True and g.value <= 0.10, g
    assert ev.gate("accel_limits").passed is True, ev.gate("accel_limits")


def test_a_cycle_on_slow_valves_arrives_at_its_stop_faster_than_commanded(truck):
    """Issue 26: on the spec's cycle the extension reaches its stop at far more of its speed
    than the command says once the valves lag."""
    spec = ramped(truck, valves=True)
    run = simulate_cycle(spec, spec.cycles[0])
    achieved = core_gates.end_stop_speeds(spec, run)
    s = run.series.copy()
    s[:, SPEED_COLUMNS] = s[:, CMD_SPEED_COLUMNS]
    commanded = core_gates.end_stop_speeds(spec, dataclasses.replace(run, series=s))
    print("end-stop arrival, achieved vs commanded:", achieved, commanded)
    assert max(achieved.values()) > max(commanded.values())


# ---------------------------------------------------------------- the report's scenarios page


@pytest.mark.slow  # a whole report with the quick battery on two plants: about 25 s
def test_report_has_a_scenarios_page_after_the_verdict(truck):
    from boomtool.adapters.report.html import render_html
    from boomtool.adapters.report.model import ReportOptions
    from boomtool.adapters.report.pdf import page_plan
    from boomtool.app.report import build_report

    spec = ramped(truck, valves=True, braking="measured")  # the law before issue 27 fails
    d = build_report(spec, ReportOptions(scenarios="quick", grid=20))
    table = d.scenario_table
    assert table is not None and table.columns[-2:] == ("spec", "lag x1.5")
    assert len(table.rows) == len(KINDS)  # quick: one scenario of each kind
    assert any(cell != "pass" for row in table.rows for cell in row[-2:])
    keys = [getattr(p, "key", None) for p in page_plan(d)]
    worst = keys.index("scenario-worst")
    assert keys[:worst] == [None] * worst and keys[worst + 1] is None  # after the text pages
    title = next(f.title for f in d.figures if f.key == "scenario-worst")
    assert title.startswith("Worst scenario: ")
    html = render_html(d)
    assert '<section id="scenarios">' in html and html.index('id="scenarios"') < html.index(
        'id="summary"')
    failing = {g.gate for g in d.gates if g.passed is False}
    assert d.verdict is False and {"end_stop_speed", "off_line", "robust"} <= failing
