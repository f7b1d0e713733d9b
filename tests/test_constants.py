"""The controller constants are read from a spec in one place (control.ControllerConstants):
the Python step and the exporters (C constants, A2L calibration) carry the same values."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from boomtool.adapters.export import c_code
from boomtool.adapters.export.calibration import calibration_params
from boomtool.adapters.export.step_constants import export_limits
from boomtool.adapters.io.loader import load_spec
from boomtool.core import control
from boomtool.core.control import Controller, ControllerConstants
from boomtool.core.errors import SimulationError
from boomtool.core.schedule import make_schedule
from boomtool.core.spec import JOINT_NAMES
from boomtool.core.tables import Axis, ScheduleTables

from .conftest import BOOM_FILES, BOOMS

STEP_ONLY = {"schedule", "mode", "dt"}  # what the controller adds to the spec's constants


def _specs():
    return [pytest.param(path, id=path.name) for path in BOOM_FILES]


def test_the_controller_adds_only_the_schedule_mode_and_period_to_the_constants():
    step = {f.name for f in dataclasses.fields(Controller)}
    assert step - {f.name for f in dataclasses.fields(ControllerConstants)} == STEP_ONLY


def _tables() -> ScheduleTables:
    grid = np.zeros((3, 4))
    return ScheduleTables(Axis(0.5, 0.25, 3), Axis(-1.0, 0.5, 4), grid, grid, grid, 0.0, 0.0, 0.0)


def _floats(text: str) -> list[float]:
    """The float32 values of a C initialiser list."""
    return [float(np.float32(v.rstrip("f"))) for v in text.split(", ")]


@pytest.mark.parametrize("path", _specs())
def test_python_and_exports_use_the_same_constants(path):
    spec = load_spec(path)
    k = ControllerConstants.from_spec(spec)
    if spec.schedule is None:
        schedule = make_schedule(load_spec(BOOMS / "paper-forwarder.yaml").schedule)
    else:
        schedule = make_schedule(spec.schedule)
        assert Controller.from_spec(spec).schedule.evaluate_scalar(5.0, 1.0) == \
            schedule.evaluate_scalar(5.0, 1.0)  # the spec's own schedule by default
    ctrl = Controller.from_spec(spec, schedule)
    for f in dataclasses.fields(Controller):
        if f.name not in STEP_ONLY:
            assert getattr(ctrl, f.name) == getattr(k, f.name), f.name
    assert Controller.from_spec(spec, schedule, use_pump=False).pump is None
    with pytest.raises(SimulationError, match="no d3 schedule"):
        Controller.from_spec(dataclasses.replace(spec, schedule=None))
    # the spec's own values, not defaults
    assert k.speed_pos == tuple(spec.joints[n].speed_pos for n in JOINT_NAMES)
    assert k.tracking_gain == spec.control.tracking_gain
    assert (k.pump is None) == (spec.hydraulics is None)

    c = c_code.c_constants(spec, _tables())
    assert _floats(c["d1"]) == [float(np.float32(k.boom_length))]
    assert _floats(c["d2"]) == [float(np.float32(k.jib_length))]
    # limits, speeds, ramps and gains are calibratables (the data file), not constants
    assert not {"lower", "upper", "speed_pos", "speed_neg", "accel", "gain", "share"} & set(c)
    assert c["ramp"] == k.ramp
    assert _floats(c["null_eps"]) == [float(np.float32(control.FLOAT32_TOLERANCES["null_eps"]))]

    params = {p.name: p.values for p in calibration_params(spec, None)}
    # "no limit" is the core's infinity and the exports' 0, converted in one place
    assert tuple(params["accel"]) == tuple(a if math.isfinite(a) else 0.0 for a in k.accel)
    assert tuple(params["accel"]) == export_limits(k.accel)
    assert params["speed_pos"] == k.speed_pos
    assert params["upper"] == k.upper
    assert params["braking"] == k.braking_zone
    assert params["share"] == (k.tracking_share,)
