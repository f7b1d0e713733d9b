"""The FMI 2.0 co-simulation FMU of the control step (issue 29): fmpy validates it, fmpy's
simulation of it on the bundled joystick trace equals the Python step on the same tables, it
runs in closed loop with a plant as a co-simulation master would, and the export is
deterministic and refuses what it cannot carry."""

from __future__ import annotations

import json
import math
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from click.testing import CliRunner

from boomtool.adapters.export.fmu import build_fmu, fmi_platform, verify_fmu, write_fmu
from boomtool.adapters.io.joystick import read_joystick
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.verify.back_to_back import STEP_TOL
from boomtool.app.cli import cli
from boomtool.core.backend import PythonOnSchedule
from boomtool.core.cycles import standard_cycles
from boomtool.core.replay import replay_joystick
from boomtool.core.spec import JOINT_NAMES
from boomtool.core.tables import TableTwinSchedule

from .conftest import BOOMS

pytestmark = pytest.mark.usefixtures("require_compiler")
TRACE = BOOMS / "paper-forwarder-joystick.csv"


def _start(spec):
    cycle = standard_cycles(spec)[0]
    return cycle.waypoints[0], (cycle.slew[0] if cycle.slew else 0.0)


@pytest.mark.parametrize("name", [pytest.param("paper-forwarder", marks=pytest.mark.slow),
                                  "paper-forwarder-accel"])
def test_fmu_validates_and_equals_the_python_step_on_the_bundled_trace(name, tmp_path):
    # slow for one of the two: a build and a 12 s trace through fmpy (~5 s)
    spec = load_spec(BOOMS / f"{name}.yaml")
    fmu = build_fmu(spec)
    path = write_fmu(fmu, tmp_path)
    start, slew = _start(spec)
    checks = verify_fmu(spec, fmu, path, [("bundled trace", read_joystick(TRACE), start, slew)])
    assert checks[0].name == "fmpy validation" and checks[0].worst == 0.0
    (speeds,) = checks[1:]
    assert speeds.count > 11000 and speeds.worst <= STEP_TOL, speeds.line()


def test_the_fmu_in_closed_loop_with_a_plant_follows_the_python_run(tmp_path):
    """A co-simulation master's loop (fmpy's FMU2Slave): set the sensors and the joystick, step,
    read the speed commands, integrate an ideal plant; the joints follow the Python closed loop
    on the same tables (the example of docs/export.md)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    spec = load_spec(BOOMS / "paper-forwarder-accel.yaml")
    fmu = build_fmu(spec)
    path = write_fmu(fmu, tmp_path)
    trace = read_joystick(TRACE)
    start, slew = _start(spec)
    reference = replay_joystick(spec, trace, start, fmu.tip_speed, slew=slew, path_error=False,
                                backend=PythonOnSchedule(TableTwinSchedule(fmu.c_package.tables))
                                ).run.series
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="crane")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    joints = [spec.joints[n] for n in JOINT_NAMES]
    q = reference[0, 2:6].copy()
    lower = np.array([j.lower for j in joints])
    upper = np.array([j.upper for j in joints])
    sensors = [vr[f"sensor.{n}"] for n in JOINT_NAMES]
    sticks = [vr[f"joystick.{a}"] for a in ("radial", "vertical", "slew")]
    speeds = [vr[f"speed.{n}"] for n in JOINT_NAMES]
    dt = fmu.period
    got = []
    try:
        for k in range(len(reference)):
            t = k * dt
            row = int(np.searchsorted(trace.t, t + 1e-12, side="right") - 1)
            slave.setReal(sensors, [j.reading_sign * (x - j.zero_offset)
                                    for j, x in zip(joints, q, strict=True)])
            slave.setReal(sticks, list(trace.deflection[max(row, 0)]))
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
            v = np.array(slave.getReal(speeds))
            q = np.clip(q + dt * v, lower, upper)
            got.append(q.copy())
        slave.terminate()
    finally:
        slave.freeInstance()
    got = np.array(got)
    # the reference's row k holds q before its step; got[k] is after it
    err = np.abs(got[:-1] - reference[1:, 2:6])
    assert err.max() < 1e-3, err.max()
    assert not math.isclose(float(np.ptp(got[:, 1])), 0.0)  # the boom moved


def test_export_target_fmu_is_deterministic_and_describes_its_units(tmp_path):
    spec_file = BOOMS / "paper-forwarder-accel.yaml"
    runs = []
    for out in ("a", "b"):
        done = CliRunner().invoke(cli, ["export", str(spec_file), "-o", str(tmp_path / out),
                                        "--target", "fmu", "--json", "--max-table-bytes",
                                        "3000", "--node-values", "sampled"])
        assert done.exit_code == 0, done.output
        runs.append(json.loads(done.output))
    a, b = (tmp_path / o / "paper_forwarder_accel.fmu" for o in ("a", "b"))
    assert a.read_bytes() == b.read_bytes() and runs[0]["fmu_sha256"] == runs[1]["fmu_sha256"]
    with zipfile.ZipFile(a) as archive:
        names = archive.namelist()
        md = ET.fromstring(archive.read("modelDescription.xml"))
    assert f"binaries/{fmi_platform()}/paper_forwarder_accel.so" in names
    assert "sources/paper_forwarder_accel_fmu.c" in names
    assert "sources/paper_forwarder_accel_data.c" in names
    variables = {v.get("name"): v for v in md.iter("ScalarVariable")}
    assert variables["speed.extension"].find("Real").get("unit") == "m/s"
    assert variables["sensor.boom"].find("Real").get("unit") == "rad"
    assert variables["tip_speed"].get("variability") == "tunable"
    assert md.get("guid") == runs[0]["guid"] and md.get("fmiVersion") == "2.0"
    assert {u.get("name") for u in md.iter("Unit")} >= {"m", "rad", "m/s", "rad/s", "s"}


@pytest.mark.parametrize("extra,message", [(["--fixed", "int16"], "float C step"),
                                           (["--a2l"], "modelDescription.xml")])
def test_export_target_fmu_refuses_what_it_cannot_carry(tmp_path, extra, message):
    done = CliRunner().invoke(cli, ["export", str(BOOMS / "paper-forwarder.yaml"), "-o",
                                    str(tmp_path / "out"), "--target", "fmu", *extra])
    assert done.exit_code != 0 and message in done.output
    assert not (tmp_path / "out").exists()


@pytest.mark.slow  # the export's own verification: three battery traces through fmpy (~10 s)
def test_export_verify_target_fmu_passes_on_the_truck(tmp_path):
    done = CliRunner().invoke(cli, ["export", str(BOOMS / "truck-loader.yaml"), "-o",
                                    str(tmp_path), "--target", "fmu", "--verify", "--json"])
    assert done.exit_code == 0, done.output
    report = json.loads(done.output)["verification"]
    assert report["passed"] and len(report["checks"]) == 4
