"""The law's valve model (issue 27): the controller's model of lag and delay, braking on the
predicted position, the dead-band jump, no step over a deceleration limit at the position
limits, and what the exporters do with it."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boomtool.core.control import (
    Controller,
    StepState,
    advance_valves,
    control_step,
    reachable_speeds,
    undelivered,
    valve_commands,
)
from boomtool.core.plant import Plant, ValveDynamics, integrate

from .conftest import BOOMS

RAMPS = {"slew": (0.35, 0.5), "boom": (0.5, 0.8), "jib": (0.6, 0.9), "extension": (0.5, 0.8)}


@pytest.fixture(scope="module")
def truck():
    from boomtool.adapters.io.loader import load_spec

    return load_spec(BOOMS / "truck-loader.yaml")


def with_valves(spec, lag: float, delay: float, band: float, braking: str = "predicted"):
    joints = {n: dataclasses.replace(j, accel_max=RAMPS[n][0], decel_max=RAMPS[n][1],
                                     valve_lag=lag, valve_delay=delay, valve_dead_band=band)
              for n, j in spec.joints.items()}
    return dataclasses.replace(spec, joints=joints,
                               control=dataclasses.replace(spec.control, braking=braking))


# ---------------------------------------------------------------- the model


@settings(max_examples=50, deadline=None)
@given(st.floats(0.0, 0.15), st.floats(0.0, 0.05), st.lists(st.floats(-1.0, 1.0), min_size=1,
                                                             max_size=40))
def test_the_undelivered_distance_changes_by_command_minus_delivery(truck, lag, delay, commands):
    ctrl = Controller.from_spec(with_valves(truck, lag, delay, 0.0))
    state = StepState()
    dt = 1e-3
    for c in commands:
        before = undelivered(ctrl, state, 1)
        advance_valves(ctrl, state, (0.0, c, 0.0, 0.0), dt)
        # what entered (the command) minus what left (the delivered speed), over dt
        assert undelivered(ctrl, state, 1) - before == pytest.approx(
            (c - state.valve[1]) * dt, abs=1e-15)


def test_a_held_command_settles_at_delay_times_command_plus_lag_times_command(truck):
    ctrl = Controller.from_spec(with_valves(truck, 0.08, 0.03, 0.0))
    state = StepState()
    for _ in range(5000):
        advance_valves(ctrl, state, (0.1, -0.2, 0.0, 0.3), 1e-3)
    assert state.valve == pytest.approx([0.1, -0.2, 0.0, 0.3], rel=1e-9)
    assert undelivered(ctrl, state, 3) == pytest.approx(0.3 * (0.03 + 0.08), rel=1e-9)
    # and that is what the plant still moves after the command stops
    plant = Plant(ValveDynamics.from_spec(with_valves(truck, 0.08, 0.03, 0.0)), 1e-3)
    for _ in range(5000):
        plant.step((0.0, 0.0, 0.0, 0.3))
    moved = sum(plant.step((0.0, 0.0, 0.0, 0.0))[3] * 1e-3 for _ in range(3000))
    assert moved == pytest.approx(undelivered(ctrl, state, 3), rel=0.02)


def test_without_valve_data_or_with_measured_braking_there_is_no_model(truck):
    assert not Controller.from_spec(truck).valve_model
    measured = Controller.from_spec(with_valves(truck, 0.08, 0.03, 0.05, braking="measured"))
    assert not measured.valve_model and not any(measured.valve_dead_band)
    assert valve_commands(measured, (0.1, 0.0, -0.1, 0.0)) == (0.1, 0.0, -0.1, 0.0)


@settings(max_examples=100, deadline=None)
@given(st.floats(0.0, 0.2), st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4))
def test_the_dead_band_jump_delivers_the_speed_asked_for(truck, band, shares):
    spec = with_valves(truck, 0.0, 0.0, band)
    ctrl = Controller.from_spec(spec)
    speeds = tuple(s * (ctrl.speed_pos[i] if s > 0 else ctrl.speed_neg[i])
                   for i, s in enumerate(shares))
    delivered = Plant(ValveDynamics.from_spec(spec), 1e-3).step(valve_commands(ctrl, speeds))
    assert delivered == pytest.approx(speeds, abs=1e-12)


# ---------------------------------------------------------------- the law on the plant


def _push(spec, joint: int, toward: float, steps: int = 6000, dynamics=None):
    """Drive joint ``joint`` towards its limit on the side of ``toward`` at full speed through
    the law's box (a memoryful step fed a tip command that needs that joint), on the plant;
    return the commanded and achieved speeds (steps, 4)."""
    ctrl = Controller.from_spec(spec)
    plant = Plant(dynamics or ValveDynamics.from_spec(spec), 1e-3)
    state = StepState()
    q = [0.0, 0.9, 1.8, 0.6]
    cmds, achieved = [], []
    for _ in range(steps):
        res = control_step(ctrl, tuple(q), toward, 0.0, 0.0, False, state)
        delivered = plant.step(valve_commands(ctrl, res.joint_speed))
        achieved.append(integrate(q, delivered, ctrl.lower, ctrl.upper, 1e-3))
        cmds.append(res.joint_speed)
    return ctrl, np.array(cmds), np.array(achieved)


@settings(max_examples=25, deadline=None)
@given(st.floats(0.0, 0.15), st.floats(0.0, 0.05), st.floats(0.0, 0.1),
       st.sampled_from([0.5, 1.0, 1.5]), st.sampled_from([-0.6, 0.6]))
def test_no_command_step_beyond_the_limits_and_no_fast_arrival(truck, lag, delay, band,
                                                              mismatch, toward):
    """Random valve models, the plant's lag and delay off from the model by ``mismatch``:
    every commanded speed change stays within the joints' acceleration and deceleration
    limits (at the position limits too), and a joint reaching a limit arrives at most at
    10 % of its speed limit (5 % with the model exact)."""
    spec = with_valves(truck, lag, delay, band)
    dyn = ValveDynamics.from_spec(spec).scaled(mismatch)
    ctrl, cmds, achieved = _push(spec, 3, toward, dynamics=dyn)
    prev = np.zeros(4)
    for row in cmds:
        for i, up, down in ctrl.accel_steps:
            lo, hi = reachable_speeds(float(prev[i]), up, down)
            assert lo - 1e-12 <= row[i] <= hi + 1e-12
        prev = row
    # arrival: the achieved speed in the step before a joint stops at its limit
    assert _arrival(ctrl, achieved) <= (0.05 if mismatch == 1.0 else 0.10) + 1e-9


def _arrival(ctrl, achieved: np.ndarray) -> float:
    limits = np.array([max(a, b) for a, b in zip(ctrl.speed_pos, ctrl.speed_neg, strict=True)])
    stopped = (np.abs(achieved[1:]) == 0.0) & (np.abs(achieved[:-1]) > 0.0)
    return float(np.where(stopped, np.abs(achieved[:-1]) / limits, 0.0).max(initial=0.0))


def test_an_inward_push_reaches_the_stops_slowly_only_when_braking_on_the_prediction(truck):
    # pulling the tip in runs the extension, then the jib, into a stop
    ctrl, _, achieved = _push(with_valves(truck, 0.08, 0.03, 0.05), 3, -0.6)
    assert np.any(achieved == 0.0) and _arrival(ctrl, achieved) <= 0.05
    ctrl, _, before = _push(with_valves(truck, 0.08, 0.03, 0.05, "measured"), 3, -0.6)
    assert _arrival(ctrl, before) > 0.3


# ---------------------------------------------------------------- the exporters


def _verified(truck, tmp_path, **options):
    """The truck with issue 27's valves exported with ``options`` and --verify, passed."""
    from boomtool.adapters.export.package import export_target

    res = export_target(with_valves(truck, 0.08, 0.03, 0.05), tmp_path / "out", verify=True,
                        **options)
    assert res.verification is not None and res.verification.passed, res.verification
    return res


def _harness(spec, tmp_path):
    """The float C step of ``spec`` compiled into the verification harness."""
    from boomtool.adapters.export.package import export_target
    from boomtool.adapters.verify.back_to_back import STRICT_FLAGS, compile_harness

    res = export_target(spec, tmp_path / "c", node_values="sampled", max_bytes=3000)
    return compile_harness(tmp_path / "c", res.package, tmp_path, STRICT_FLAGS, "harness")


@pytest.mark.slow  # a full float export with --verify: about 15 s
def test_the_float_c_step_carries_the_valve_model_back_to_back(truck, tmp_path):
    res = _verified(truck, tmp_path)
    source = (tmp_path / "out" / f"{res.package.prefix}.c").read_text()
    assert "_advance_valves(mem, out->speed, dt)" in source and "_valve_speed(" in source
    memory = [c for c in res.verification.checks if "with memory" in c.name]
    assert memory and all(c.passed for c in memory)
    assert math.isfinite(memory[0].worst)


@pytest.mark.slow  # the ST export with --verify (the ST interpreter): about 40 s
def test_the_st_step_carries_the_valve_model_back_to_back(truck, tmp_path):
    res = _verified(truck, tmp_path, target="st")
    text = (tmp_path / "out" / f"{res.package.prefix}.st").read_text()
    # the valve model's update, written inline from the law (advance_valves)
    assert ("mem_pipe[advance_valves_i] := valve_delay[advance_valves_i] * advance_valves_w;"
            in text and "valve_dead_band :" in text)
    params = (tmp_path / "out" / f"{res.package.prefix}_parameters.csv").read_text()
    assert "valve_lag[0],slew,s,0.0799999982," in params  # float32 of 80 ms


@pytest.mark.slow  # the int16 export with --verify: about 20 s
def test_the_int16_step_carries_the_valve_model_back_to_back(truck, tmp_path):
    res = _verified(truck, tmp_path, storage="int16")
    step = (tmp_path / "out" / f"{res.package.prefix}_step.c").read_text()
    assert "_fx_advance_valves(mem, out->speed);" in step and "_fx_valve_speed(" in step


# ---------------------------------------------------------------- the step's inputs


@pytest.mark.parametrize("dt", [-0.001, 0.0, 1e-20, 3.4e38, 1.0, float("nan")])
def test_a_period_outside_the_window_stops_the_c_and_the_python_step(truck, tmp_path, dt):
    """Issue 27: the float C step refused no period; dt = -1 ms with the joystick released
    commanded full slew speed, a 1 s stall let the slew jump 0 -> 0.35 rad/s. Outside
    control.DT_MIN .. DT_MAX both steps stop, flag INPUT_INVALID and start again from rest."""
    from boomtool.adapters.verify.back_to_back import run_harness
    from boomtool.core.control import DT_MAX, DT_MIN

    spec = with_valves(truck, 0.08, 0.03, 0.05)
    exe = _harness(spec, tmp_path)
    q = "0.1 0.9 1.8 0.6"
    lines = ["R"] + [f"M {q} 0 0 0.3 0 0.001"] * 300 + [f"M {q} 0 0 0 0 {dt!r}",
                                                       f"M {q} 0 0 0 0 0.001"]
    out = run_harness(exe, lines)
    moving, bad, after = out[-3], out[-2], out[-1]
    assert abs(float(moving[0])) > 0.05  # the slew was turning
    assert [float(v) for v in bad[:4]] == [0.0, 0.0, 0.0, 0.0] and int(bad[-1]) & 8, bad
    assert [float(v) for v in after[:4]] == [0.0, 0.0, 0.0, 0.0]  # from rest, released
    ctrl = Controller.from_spec(spec)
    state = StepState(speed=[0.2, 0.0, 0.0, 0.0])
    told = dataclasses.replace(ctrl, dt=dt)
    assert not DT_MIN <= dt <= DT_MAX
    assert control_step(told, (0.1, 0.9, 1.8, 0.6), 0.0, 0.0, 0.0, False, state).joint_speed \
        == (0.0, 0.0, 0.0, 0.0)
    assert state.speed == [0.0, 0.0, 0.0, 0.0] and state.pipe == [0.0] * 4


def test_a_late_but_valid_period_ramps_within_the_limits(truck):
    ctrl = Controller.from_spec(with_valves(truck, 0.08, 0.03, 0.05))
    state = StepState()
    late = dataclasses.replace(ctrl, dt=0.02)  # a 20 ms stall
    res = control_step(late, (0.1, 0.9, 1.8, 0.6), 0.0, 0.0, 0.3, False, state)
    assert 0.0 < res.joint_speed[0] <= RAMPS["slew"][0] * 0.02 + 1e-12


@pytest.mark.parametrize("joint, beyond", [(1, 0.06), (3, -0.06), (2, 0.5)])
def test_a_position_beyond_its_range_is_a_sensor_fault(truck, tmp_path, joint, beyond):
    """A measured position further than control.RANGE_MARGIN of the travel beyond a limit
    stops both steps (INPUT_INVALID in the C); within the margin the step runs."""
    from boomtool.adapters.verify.back_to_back import run_harness
    from boomtool.core.control import RANGE_MARGIN

    ctrl = Controller.from_spec(truck)
    q = [0.1, 0.9, 1.8, 0.6]
    travel = ctrl.upper[joint] - ctrl.lower[joint]
    edge = ctrl.upper[joint] if beyond > 0 else ctrl.lower[joint]
    q[joint] = edge + beyond * travel
    exe = _harness(truck, tmp_path)
    out = run_harness(exe, ["S " + " ".join(f"{v!r}" for v in q) + " 0.3 0.1 0 0 0.001"])
    python = control_step(ctrl, tuple(q), 0.3, 0.1, 0.0)
    assert abs(beyond) > RANGE_MARGIN
    assert [float(v) for v in out[0][:4]] == [0.0] * 4 and int(out[0][-1]) & 8
    assert python.joint_speed == (0.0, 0.0, 0.0, 0.0)
    q[joint] = edge + math.copysign(0.5 * RANGE_MARGIN * travel, beyond)  # inside the margin
    out = run_harness(exe, ["S " + " ".join(f"{v!r}" for v in q) + " 0.3 0.1 0 0 0.001"])
    assert not int(out[0][-1]) & 8


@pytest.mark.parametrize("value", ["sideways", 1, None, ""])
def test_a_bad_braking_choice_is_refused_by_name(tmp_path, value):
    """control.braking accepts predicted or measured only; anything else is a spec error that
    names the file, the field and the rule (exit 1), never a traceback."""
    import yaml
    from click.testing import CliRunner

    from boomtool.app.cli import cli

    data = yaml.safe_load((BOOMS / "paper-forwarder.yaml").read_text())
    data.setdefault("control", {})["braking"] = value
    path = tmp_path / "braking.yaml"
    path.write_text(yaml.safe_dump(data))
    result = CliRunner().invoke(cli, ["validate", str(path)])
    assert result.exit_code == 1, result.output
    assert "control.braking" in result.output and "predicted, measured" in result.output
    assert str(path) in result.output and "Traceback" not in result.output
