"""URDF-based specs through the whole pipeline: a continuous slew, geometry offsets and axes
that turn the other way from boomtool's convention (reading sign -1) read from a URDF,
validated, simulated on a cycle and exported with --verify."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.io.urdf import is_unlimited
from boomtool.app.cli import cli

from .conftest import BOOMS
from .test_urdf import VEHICLE, VEHICLE_CRANE, mirror_axes


def truck_variant(folder: Path, edits: dict[str, str], mirrored: tuple[str, ...] = ()) -> Path:
    """booms/truck-loader.yaml beside a copy of its URDF with text replacements applied and the
    ``mirrored`` joints' axes reversed (limits negated and swapped)."""
    text = (BOOMS / "truck-loader.urdf").read_text()
    for old, new in edits.items():
        assert old in text, old
        text = text.replace(old, new)
    if mirrored:
        text = mirror_axes(text, mirrored)
    (folder / "truck-loader.urdf").write_text(text)
    shutil.copy(BOOMS / "truck-loader.yaml", folder / "truck-loader.yaml")
    return folder / "truck-loader.yaml"


CONTINUOUS = {
    '<joint name="slew" type="revolute">': '<joint name="slew" type="continuous">',
    '<limit lower="-3.490658503988659" upper="3.490658503988659" velocity="0.5235987755982988"':
        '<limit velocity="0.5235987755982988"',
}
OFFSETS = {
    '<origin xyz="0 0 1.9" rpy="0 0 0"/>': '<origin xyz="0.3 -0.2 1.9" rpy="0 0 0"/>',
    '<origin xyz="3.0 0 0" rpy="0 0 0"/>': '<origin xyz="3.0 0 -0.15" rpy="0 0 0"/>',
}


#: The URDF tests export with sampled table nodes: the minimax LP (the default, verified on
#: every boom by test_export.py) has nothing to do with how a URDF is read.
SAMPLED = ("--node-values", "sampled")


def run(*args: str) -> str:
    result = CliRunner().invoke(cli, list(args))
    assert result.exit_code == 0, result.output
    return result.output


@pytest.fixture(scope="module")
def truck_simulation() -> dict:
    """`boomtool simulate booms/truck-loader.yaml --json`: the reference of the URDF variants."""
    return json.loads(run("simulate", str(BOOMS / "truck-loader.yaml"), "--json"))


def test_continuous_slew_validates_and_simulates(tmp_path, truck_simulation):
    spec_path = truck_variant(tmp_path, CONTINUOUS)
    assert is_unlimited(load_spec(spec_path).joints["slew"])
    summary = json.loads(run("validate", str(spec_path), "--json"))["files"][0]["summary"]
    assert "continuous slew 'slew': unlimited, represented by the limits ±1800 deg" \
        in summary["urdf"]
    result = json.loads(run("simulate", str(spec_path), "--json"))
    reference = truck_simulation
    assert result == reference  # the ±200 deg slew never bound on this cycle: same results


@pytest.mark.slow
def test_continuous_slew_exports_and_verifies(tmp_path):
    spec_path = truck_variant(tmp_path, CONTINUOUS)
    output = run("export", str(spec_path), "-o", str(tmp_path / "out"), "--verify", *SAMPLED)
    assert "FAIL" not in output


def test_offsets_from_the_urdf_reach_the_spec(tmp_path):
    geo = load_spec(truck_variant(tmp_path, OFFSETS)).geometry
    assert (geo.pivot_offset, geo.lateral_offset, geo.extension_offset) == pytest.approx(
        (0.3, -0.2, -0.15))


@pytest.mark.slow
def test_offset_urdf_simulates_and_exports(tmp_path):
    spec_path = truck_variant(tmp_path, OFFSETS)
    run("validate", str(spec_path))
    result = json.loads(run("simulate", str(spec_path), "--json"))
    segments = result["cycles"][0]["segments"]
    assert segments and all(s["max_path_error_m"] < 0.01 for s in segments)  # tip on its path
    output = run("export", str(spec_path), "-o", str(tmp_path / "out"), "--verify", *SAMPLED)
    assert "FAIL" not in output


#: The truck loader's four joints, each read the other way round in MIRRORED's URDF (positive
#: boom rotation raises the boom, the slew turns clockwise, the extension axis points back).
MIRRORED = ("slew", "boom_joint", "jib_joint", "extension_joint")


def test_mirrored_axes_give_the_same_spec_with_sign_minus_one(tmp_path, truck_simulation):
    spec_path = truck_variant(tmp_path, {}, MIRRORED)
    spec, reference = load_spec(spec_path), load_spec(BOOMS / "truck-loader.yaml")
    assert spec.geometry == reference.geometry
    for name, joint in spec.joints.items():
        assert joint.reading_sign == -1
        assert dataclasses.replace(joint, reading_sign=1) == reference.joints[name]
    summary = json.loads(run("validate", str(spec_path), "--json"))["files"][0]["summary"]
    assert "reading sign -1 (the URDF axis turns the other way from boomtool's convention): " \
           "slew, boom_joint, jib_joint, extension_joint" in summary["urdf"]
    result = json.loads(run("simulate", str(spec_path), "--json"))
    reference_result = truck_simulation
    assert result == reference_result  # the signs live at the sensor interface only


@pytest.mark.slow
def test_mirrored_axes_export_with_the_signs_and_verify(tmp_path):
    spec_path = truck_variant(tmp_path, {}, MIRRORED)
    output = run("export", str(spec_path), "-o", str(tmp_path / "out"), "--verify", *SAMPLED)
    assert "FAIL" not in output
    data = next((tmp_path / "out").glob("*_data.c")).read_text()
    assert "_sensor_sign[4] = { -1.0f, -1.0f, -1.0f, -1.0f };" in data


#: A spec over the whole-vehicle URDF (tests/data): the chain picked by the YAML keys, a cycle
#: on the forwarder's side and a d3 table (the URDF holds no schedule).
VEHICLE_YAML = """boomtool_spec: 1
metadata: {name: vehicle}
geometry: {urdf: vehicle.urdf, base_link: crane_pedestal, tip_link: boom_tip}
cycles:
  - name: pick
    speed_m_per_s: 0.5
    waypoints_m: [[6.0, -1.0], [6.0, 1.5], [4.0, 1.5], [4.0, 0.5]]
    slew_deg: [-90, -90, -30, 0]
schedule:
  type: table
  r_start_m: 0.0
  r_stop_m: 10.0
  r_count: 5
  z_start_m: -4.0
  z_stop_m: 10.0
  z_count: 4
  d3_m: [[0.4, 0.4, 0.4, 0.4], [0.6, 0.6, 0.6, 0.6], [0.9, 0.9, 0.9, 0.9], [1.2, 1.2, 1.2, 1.2],
         [1.5, 1.5, 1.5, 1.5]]
"""


def vehicle_spec(folder: Path, mirrored: bool) -> Path:
    """VEHICLE_YAML beside the vehicle URDF, its crane's axes reversed if ``mirrored``."""
    folder.mkdir(parents=True, exist_ok=True)
    text = VEHICLE.read_text()
    (folder / "vehicle.urdf").write_text(mirror_axes(text, VEHICLE_CRANE) if mirrored else text)
    (folder / "v.yaml").write_text(VEHICLE_YAML)
    return folder / "v.yaml"


@pytest.mark.slow  # a whole vehicle chain read and simulated (~3 s); URDF reading: test_urdf
def test_mirrored_vehicle_chain_validates_and_simulates(tmp_path):
    """The stand-in for a real machine's URDF (none with a licence was found, tests/data/
    README.md): a vehicle tree whose crane's axes all turn the other way, with offsets and a
    continuous slew, the chain picked by the YAML keys; it simulates the cycle exactly as the
    unmirrored vehicle does."""
    spec_path = vehicle_spec(tmp_path / "mirrored", mirrored=True)
    assert [j.reading_sign for j in load_spec(spec_path).joints.values()] == [-1] * 4
    summary = json.loads(run("validate", str(spec_path), "--json"))["files"][0]["summary"]
    assert "reading sign -1 (the URDF axis turns the other way from boomtool's convention): " \
           "slew, boom_lift, jib_fold, telescope" in summary["urdf"]
    result = json.loads(run("simulate", str(spec_path), "--json"))
    segments = result["cycles"][0]["segments"]
    assert len(segments) == 3 and all(s["max_path_error_m"] < 0.01 for s in segments)
    reference = json.loads(run("simulate", str(vehicle_spec(tmp_path / "plain", False)),
                               "--json"))
    assert result["cycles"] == reference["cycles"]


@pytest.mark.slow
def test_mirrored_vehicle_chain_exports_and_verifies(tmp_path):
    spec_path = vehicle_spec(tmp_path, mirrored=True)
    output = run("export", str(spec_path), "-o", str(tmp_path / "out"), "--verify", *SAMPLED)
    assert "verification" in output and "FAIL" not in output
    data = next((tmp_path / "out").glob("*_data.c")).read_text()
    assert "_sensor_sign[4] = { -1.0f, -1.0f, -1.0f, -1.0f };" in data
