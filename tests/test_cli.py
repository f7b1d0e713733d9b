"""The command line: exit codes, exact output, JSON shapes, no tracebacks for bad input."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from boomtool.app.cli import cli

from .conftest import BOOM_FILES, PAPER


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


@pytest.mark.parametrize("path", BOOM_FILES, ids=lambda p: p.name)
def test_every_bundled_boom_validates(runner, path):
    result = runner.invoke(cli, ["validate", str(path)])
    assert result.exit_code == 0, result.output
    assert result.output.startswith(f"OK   {path}")


def test_validate_json(runner):
    result = runner.invoke(cli, ["validate", "--json", str(PAPER)])
    data = json.loads(result.output)
    assert data["valid"] is True
    summary = data["files"][0]["summary"]
    assert summary["name"] == "paper-forwarder"
    assert summary["joints"]["boom"]["lower_deg"] == pytest.approx(8.0)
    assert 8.0 < summary["reach_m"] < 8.34 + 1e-9


def test_validate_collects_problems_of_every_file(runner, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(PAPER.read_text().replace("boom_length_m: 3.7", "boom_length_m: -3.7")
                   .replace("speed_rad_per_s: 1.23", "speed_rad_per_s: 0"))
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    result = runner.invoke(cli, ["validate", str(PAPER), str(bad), str(empty),
                                 str(tmp_path / "missing.yaml")])
    assert result.exit_code == 1
    out = result.output
    assert f"OK   {PAPER}" in out
    assert f"FAIL {bad}: 2 problem(s)" in out
    assert f"{bad}: geometry.boom_length_m: -3.7: must be greater than zero" in out
    assert f"{bad}: joints.jib.speed_rad_per_s: 0: must be greater than zero" in out
    assert f"{empty}: file is empty" in out
    assert "missing.yaml: file not found" in out
    assert "Traceback" not in out


@pytest.mark.parametrize("text,rule", [
    ("metadata: [\n", "malformed YAML"),
    ("- 1\n- 2\n", "a spec must be a mapping"),
    ("a: &a [1, 2]\nb: *a\n", "unknown key"),
    ("metadata: {name: x}\ngeometry: {column_height_m: .nan}\n", "finite"),
])
def test_validate_bad_yaml_never_tracebacks(runner, tmp_path, text, rule):
    path = tmp_path / "x.yaml"
    path.write_text(text)
    result = runner.invoke(cli, ["validate", str(path)])
    assert result.exit_code == 1
    assert rule in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)


def test_validate_usage_errors_exit_2(runner):
    assert runner.invoke(cli, ["validate"]).exit_code == 2
    assert runner.invoke(cli, ["validate", "--nope", str(PAPER)]).exit_code == 2


def test_unknown_format(runner, tmp_path):
    path = tmp_path / "boom.txt"
    path.write_text("x")
    result = runner.invoke(cli, ["validate", str(path)])
    assert result.exit_code == 1
    assert "unknown spec format" in result.output


def test_simulate_json_shape(runner):
    result = runner.invoke(cli, ["simulate", str(PAPER), "--mode", "paper", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert set(data) == {"boom", "mode", "cycles"}
    assert data["boom"] == "paper-forwarder" and data["mode"] == "paper"
    cycle = data["cycles"][0]
    assert set(cycle) == {"name", "segments"} and cycle["name"] == "paper-abc"
    seg = cycle["segments"][2]
    assert set(seg) == {"from", "to", "time_s", "ideal_time_s", "saturated", "saturated_s",
                        "min_scale", "max_path_error_m", "overshoot_m", "max_accel", "max_jerk",
                        "accel_limited_s", "deviated_s", "pump_limited_s"}
    assert set(seg["max_accel"]) == set(seg["max_jerk"]) == {"slew", "boom", "jib", "extension"}
    assert seg["pump_limited_s"] == 0.0  # no hydraulics section: no pump
    assert seg["from"] == [5.5, -3.0] and seg["to"] == [1.5, 1.0]
    assert seg["time_s"] == pytest.approx(5.77, abs=0.05)
    assert seg["saturated"] == ["jib", "extension"]
    assert set(seg["saturated_s"]) == {"slew", "boom", "jib", "extension"}


def test_simulate_table_and_csv(runner, tmp_path):
    out = tmp_path / "series.csv"
    result = runner.invoke(cli, ["simulate", str(PAPER), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "cycle paper-abc at 1 m/s" in result.output
    lines = out.read_text().splitlines()
    assert lines[0].startswith("cycle,t_s,segment,theta_slew_rad")
    assert len(lines) > 13000
    assert "nan" not in out.read_text().lower()


def test_simulate_builtin_cycle_by_name(runner):
    result = runner.invoke(cli, ["simulate", str(PAPER), "--cycle", "forwarder-near", "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.output)["cycles"][0]["name"] == "forwarder-near"


def test_simulate_unknown_cycle_and_failed_segment(runner, tmp_path):
    result = runner.invoke(cli, ["simulate", str(PAPER), "--cycle", "nope"])
    assert result.exit_code == 1
    assert "no cycle named 'nope'" in result.output
    # the paper boom's own cycle has a built-in one's name: each name is listed once
    assert "known: paper-abc, forwarder-near, forwarder-far, truck-load" in result.output
    spec = tmp_path / "far.yaml"
    spec.write_text(PAPER.read_text().replace("[5.5, -3.0]", "[7.9, 1.5]"))
    result = runner.invoke(cli, ["simulate", str(spec), "--speed", "2"])
    assert result.exit_code in (0, 1)
    assert "Traceback" not in result.output


def test_schema_command_prints_json(runner):
    result = runner.invoke(cli, ["schema"])
    assert result.exit_code == 0
    assert json.loads(result.output)["type"] == "object"


@pytest.mark.parametrize("path", [p for p in BOOM_FILES if p.suffix == ".yaml"],
                         ids=lambda p: p.name)
def test_convert_yaml_urdf_yaml_keeps_what_urdf_holds(runner, tmp_path, path):
    from boomtool.adapters.io.loader import load_spec

    urdf = tmp_path / "boom.urdf"
    back = tmp_path / "back.yaml"
    assert runner.invoke(cli, ["convert", str(path), "-o", str(urdf)]).exit_code == 0
    assert runner.invoke(cli, ["convert", str(urdf), "-o", str(back)]).exit_code == 0
    a, b = load_spec(path), load_spec(back)
    # a jib joint offset or a tool point along the jib folds into the boom line and the zero
    # offsets (same motion: tests/test_urdf.py); the lengths and limits then differ by design
    folded = bool(a.geometry.jib_joint_offset or a.geometry.tool_along)
    if not folded:
        assert a.geometry.boom_length == pytest.approx(b.geometry.boom_length, abs=1e-9)
        assert a.geometry.jib_length == pytest.approx(b.geometry.jib_length, abs=1e-9)
    assert a.geometry.column_height == pytest.approx(b.geometry.column_height, abs=1e-9)
    for name, joint in a.joints.items():
        other = b.joints[name]
        if not folded or name == "slew":
            assert joint.lower == pytest.approx(other.lower, abs=1e-9)
            assert joint.upper == pytest.approx(other.upper, abs=1e-9)
        # URDF holds one speed per joint: the slower direction, so limits stay safe
        assert other.speed_pos == pytest.approx(min(joint.speed_pos, joint.speed_neg))


def test_convert_yaml_to_yaml_is_lossless(runner, tmp_path):
    from boomtool.adapters.io.loader import load_spec

    from .spec_compare import assert_specs_close

    out = tmp_path / "copy.yaml"
    assert runner.invoke(cli, ["convert", str(PAPER), "-o", str(out)]).exit_code == 0
    assert_specs_close(load_spec(out), load_spec(PAPER))
