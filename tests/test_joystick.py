"""Recorded joystick input (``simulate --joystick``) and the simulator's actuator model."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from boomtool.adapters.io.joystick import read_joystick
from boomtool.adapters.io.loader import load_spec
from boomtool.app.cli import cli
from boomtool.core.errors import SpecError
from boomtool.core.plant import Plant
from boomtool.core.replay import replay_joystick
from boomtool.core.simulate import SERIES_COLUMNS, simulate

from .conftest import BOOMS, PAPER

TRACE = BOOMS / "paper-forwarder-joystick.csv"
ACCEL = BOOMS / "paper-forwarder-accel.yaml"


def _with_valves(spec, lag=0.0, band=0.0, delay=0.0):
    joints = {n: dataclasses.replace(j, valve_lag=lag, valve_dead_band=band, valve_delay=delay)
              for n, j in spec.joints.items()}
    return dataclasses.replace(spec, joints=joints)


@pytest.fixture(scope="module")
def trace():
    return read_joystick(TRACE)


def _released(run, trace, spec) -> np.ndarray:
    """Per step: True where every shaped deflection is zero."""
    from boomtool.core.control import shape_deflection

    t = run.column("t_s")
    k = np.searchsorted(trace.t, t + 1e-12, side="right") - 1
    shaped = np.vectorize(lambda v: shape_deflection(v, spec.control.dead_band,
                                                     spec.control.expo))(trace.deflection[k])
    return np.all(shaped == 0.0, axis=1)


def test_example_trace_reads_as_cylindrical(trace):
    assert trace.mode == "cylindrical"
    assert trace.t[0] == 0.0 and np.all(np.diff(trace.t) > 0)
    assert np.abs(trace.deflection).max() <= 1.0
    assert np.any(np.all(trace.deflection == 0.0, axis=1))  # it has releases


def test_ideal_boom_stops_dead_on_release(paper_spec, trace):
    res = replay_joystick(paper_spec, trace, paper_spec.cycles[0].waypoints[0], 1.0)
    run = res.run
    speeds = run.series[:, SERIES_COLUMNS.index("speed_slew_rad_per_s"):
                        SERIES_COLUMNS.index("speed_extension_m_per_s") + 1]
    released = _released(run, trace, paper_spec)
    assert released.sum() > 1000
    assert np.all(speeds[released] == 0.0)
    assert res.release_drift_m == 0.0
    assert np.abs(speeds[~released]).max() > 0.1  # it did move in between


def test_accel_boom_brakes_within_its_limits(trace):
    spec = load_spec(ACCEL)
    res = replay_joystick(spec, trace, spec.cycles[0].waypoints[0], 1.0)
    seg = res.run.segments[0]
    for name, joint in spec.joints.items():
        assert seg.max_accel[name] <= joint.accel_max * (1 + 1e-9)
    assert seg.max_speed_ratio <= 1 + 1e-9
    speeds = res.run.series[:, SERIES_COLUMNS.index("speed_slew_rad_per_s"):
                            SERIES_COLUMNS.index("speed_extension_m_per_s") + 1]
    assert np.all(speeds[-1] == 0.0)  # the trace ends released: stopped exactly
    assert 0.0 < res.release_drift_m < 0.02
    print("accel boom: release travel", res.release_drift_m, "off-line", seg.deviated_s)


def test_valve_lag_makes_the_tip_drift_after_release(paper_spec, trace):
    """With a 80 ms valve lag the joints keep moving after the command is zero: the tip drifts
    (the reason hold-to-run must stop the command, not rely on the tip staying still)."""
    laggy = _with_valves(paper_spec, lag=0.08)
    res = replay_joystick(laggy, trace, paper_spec.cycles[0].waypoints[0], 1.0)
    print("80 ms lag: tip travel after release", res.release_drift_m)
    assert res.release_drift_m > 0.01


def test_plant_lag_delay_and_dead_band(paper_spec):
    dt = 1e-3
    plant = Plant(_with_valves(paper_spec, lag=0.05, band=0.1, delay=0.02), dt)
    out = [plant.step((0.0, 0.5, 0.05, 0.2)) for _ in range(600)]
    out = np.array(out)
    assert np.all(out[:20] == 0.0)  # transport delay of 20 steps
    assert np.all(out[:, 2] == 0.0)  # 0.05 rad/s is inside 10 % of 1.23 rad/s
    # beyond the dead band the flow grows from 0: (0.5 - 10 % of the limit) / (1 - 10 %)
    flow = (0.5 - 0.1 * paper_spec.joints["boom"].speed_pos) / 0.9
    k = 20 + 50  # one time constant after the delay
    assert out[k - 1, 1] == pytest.approx(flow * (1 - math.exp(-1.0)), rel=1e-3)
    assert out[-1, 1] == pytest.approx(flow, rel=1e-3)
    ideal = Plant(paper_spec, dt)
    assert ideal.step((0.1, 0.2, 0.3, 0.4)) == (0.1, 0.2, 0.3, 0.4)


def test_ideal_plant_leaves_cycles_unchanged(paper_spec):
    """No valve_* keys: the same times as the paper table (the plant passes commands through)."""
    times = [round(s.time_s, 3) for s in simulate(paper_spec, mode="paper").cycles[0].segments]
    assert times == [4.0, 4.0, 5.77]


def test_cartesian_trace_and_cli_json(tmp_path):
    path = tmp_path / "cart.csv"
    rows = ["t_s,x,y,vertical"] + [f"{k * 0.1:.1f},0.5,0.3,0.2" for k in range(20)]
    rows += [f"{k * 0.1:.1f},0,0,0" for k in range(20, 30)]
    path.write_text("\n".join(rows) + "\n")
    result = CliRunner().invoke(cli, ["simulate", str(PAPER), "--joystick", str(path), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["cycles"][0]["name"] == "joystick (cartesian)"
    assert data["release_drift_m"] == 0.0
    seg = data["cycles"][0]["segments"][0]
    assert seg["time_s"] == pytest.approx(2.901, abs=1e-9)


@pytest.mark.parametrize("text, where", [
    ("t_s,radial,vertical\n0,0,0\n", "header"),
    ("t_s,radial,vertical,slew\n0,0,0,0\n0.1,1.5,0,0\n", "row 3.radial"),
    ("t_s,radial,vertical,slew\n0,0,0,0\n0,0,0,0\n", "row 3.t_s"),
    ("t_s,radial,vertical,slew\n0.5,0,0,0\n", "row 2.t_s"),
    ("t_s,radial,vertical,slew\n0,zero,0,0\n", "row 2.radial"),
    # issue 31: a column twice (one would be used silently), an unknown column
    ("t_s,radial,vertical,slew,radial\n0,0,0,0,1\n", "header.radial"),
    ("t_s,radial,vertical,slew,boom\n0,0,0,0,1\n", "header.boom"),
])
def test_bad_traces_name_file_row_and_column(tmp_path, text, where):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(SpecError) as exc:
        read_joystick(path)
    assert str(path) in str(exc.value) and where in str(exc.value)
    result = CliRunner().invoke(cli, ["simulate", str(PAPER), "--joystick", str(path)])
    assert result.exit_code == 1 and where in result.output


def test_a_byte_order_mark_is_skipped(tmp_path):
    """Spreadsheets write a UTF-8 BOM before the header (issue 31)."""
    path = tmp_path / "excel.csv"
    path.write_bytes(b"\xef\xbb\xbft_s,radial,vertical,slew\r\n0,0,0,0\r\n1,0.5,0,0\r\n")
    trace = read_joystick(path)
    assert trace.mode == "cylindrical" and trace.t.tolist() == [0.0, 1.0]


@pytest.mark.parametrize("end", ["100000", "1e308"])
def test_a_trace_beyond_the_step_budget_is_refused_before_any_work(tmp_path, end):
    """Issue 31: a 47-byte trace with t_s = 100000 ran for minutes, 1e308 raised
    OverflowError; both are refused up front, naming the file, with the estimate."""
    path = tmp_path / "long.csv"
    path.write_text(f"t_s,radial,vertical,slew\n0,0,0,0\n{end},0.5,0,0\n")
    result = CliRunner().invoke(cli, ["simulate", str(PAPER), "--joystick", str(path)])
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert f"{path}: t_s:" in result.output and "500,000 steps" in result.output
