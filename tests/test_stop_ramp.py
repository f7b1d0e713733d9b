"""Issue 27, "one tip ramp sets both start and stop": the tip ramp's start limit
(control.tip_accel) no longer sets the stop. While the commanded tip speed falls the ramp
follows control.tip_decel, and without one the command drops at once: the joints then stop at
their own deceleration limits. The law is written once (core/control/step.law); the float C
and the ST carry it back to back, the int16 step refuses it before any work."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boomtool.adapters.export.c_code import build_c_package
from boomtool.adapters.export.options import ExportOptions
from boomtool.adapters.export.package import export_target
from boomtool.adapters.io.loader import load_spec
from boomtool.core.control import Controller, StepState
from boomtool.core.control.step import ramp_command
from boomtool.core.errors import ExportError
from boomtool.core.schedule import make_schedule

from .conftest import BOOMS, require_tool

DT = 1e-3


def _ctrl(tip_accel: float, tip_decel: float | None, tip_jerk: float | None = None):
    spec = load_spec(BOOMS / "truck-loader.yaml")
    spec = dataclasses.replace(spec, control=dataclasses.replace(
        spec.control, tip_accel=tip_accel, tip_decel=tip_decel, tip_jerk=tip_jerk))
    return spec, Controller.from_spec(spec, make_schedule(spec.schedule), dt=DT)


def _ramp_to(ctrl: Controller, state: StepState, goal: tuple[float, float], steps: int):
    out = []
    for _ in range(steps):
        out.append(ramp_command(ctrl, state, 5.0, goal[0], goal[1], 0.0))
    return out


def test_without_a_stop_limit_the_ramped_command_drops_at_once_on_release():
    _, ctrl = _ctrl(0.6, None)
    state = StepState()
    ramped = _ramp_to(ctrl, state, (0.8, 0.0), 3000)
    assert ramped[-1][0] == pytest.approx(0.8)  # reached after 0.8 / 0.6 = 1.33 s
    assert ramped[500][0] == pytest.approx(0.6 * 0.501, rel=1e-3)  # the start is ramped
    released = ramp_command(ctrl, state, 5.0, 0.0, 0.0, 0.0)
    assert released == (0.0, 0.0, 0.0)  # exactly zero: the joints' own limits stop the tip


def test_a_stop_limit_ramps_the_release_at_its_own_rate():
    _, ctrl = _ctrl(0.6, 2.0)
    state = StepState()
    _ramp_to(ctrl, state, (0.8, 0.0), 3000)
    stop = _ramp_to(ctrl, state, (0.0, 0.0), 600)
    assert stop[99][0] == pytest.approx(0.8 - 2.0 * 0.1, abs=1e-9)
    assert stop[399][0] == 0.0 and stop[-1] == (0.0, 0.0, 0.0)  # 0.4 s = 0.8 / 2.0


def test_a_reversal_speeds_up_at_the_start_limit_once_it_no_longer_slows():
    """Slowing uses tip_decel (here none: at once), speeding up again tip_accel."""
    _, ctrl = _ctrl(0.6, None)
    state = StepState()
    _ramp_to(ctrl, state, (0.5, 0.0), 2000)
    first = ramp_command(ctrl, state, 5.0, 0.2, 0.0, 0.0)  # slower, same way: at once
    assert first[0] == pytest.approx(0.2)
    faster = ramp_command(ctrl, state, 5.0, 0.5, 0.0, 0.0)
    assert faster[0] == pytest.approx(0.2 + 0.6 * DT)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.2, 3.0), st.one_of(st.none(), st.floats(0.2, 5.0)),
       st.lists(st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)), min_size=1,
                max_size=6), st.integers(50, 400))
def test_the_ramped_command_changes_at_most_at_its_limits(accel, decel, goals, hold):
    """Property: per step the ramped command's speed grows by at most tip_accel·dt, and it
    changes by more than tip_accel·dt only while its speed falls, by at most tip_decel·dt
    (any amount without tip_decel)."""
    _, ctrl = _ctrl(accel, decel)
    state = StepState()
    before = (0.0, 0.0)
    for goal in goals:
        for _ in range(hold):
            now = ramp_command(ctrl, state, 5.0, goal[0], goal[1], 0.0)
            change = math.hypot(now[0] - before[0], now[1] - before[1])
            grows = math.hypot(*now[:2]) > math.hypot(*before)
            limit = accel if grows else (math.inf if decel is None else max(accel, decel))
            assert change <= limit * DT * (1 + 1e-9) + 1e-12
            before = now[:2]


def test_the_int16_step_refuses_a_stop_limit_naming_the_field():
    spec, _ = _ctrl(0.6, 1.0)
    with pytest.raises(ExportError, match=r"control\.tip_accel|control\.tip_decel"):
        build_c_package(spec, ExportOptions(storage="int16"))
    only_stop = dataclasses.replace(spec, control=dataclasses.replace(
        spec.control, tip_accel=None))
    with pytest.raises(ExportError, match=r"control\.tip_decel"):
        build_c_package(only_stop, ExportOptions(storage="int16"))


@pytest.mark.parametrize("decel", [None, 1.5], ids=["no-stop-limit", "stop-limit"])
@pytest.mark.parametrize("target", ["c", "st"])
def test_the_c_and_the_st_carry_the_stop_limit_back_to_back(tmp_path, target, decel):
    if target == "c":
        require_tool("gcc", "gcc")
    spec, _ = _ctrl(0.6, decel)
    result = export_target(spec, tmp_path, ExportOptions(target=target, verify=True))
    assert result.verification is not None and result.verification.passed
    text = "".join(p.read_text() for p in tmp_path.glob("*.[cs]*"))
    assert "tip_decel" in text and "goal_size" in text
