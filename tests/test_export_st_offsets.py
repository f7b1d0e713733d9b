"""The Structured Text step with geometry offsets (issue 14) and per-direction limits (issue 11),
its golden file (zero offsets: the paper's closed forms, byte for byte) and its parameter list
``<prefix>_parameters.csv`` (issue 13: the calibratable VAR_INPUTs an integrator tunes),
checked against the VAR_INPUT declarations of the generated step."""

from __future__ import annotations

import copy
import csv
import os
import re
from pathlib import Path

import numpy as np
import pytest

from boomtool.adapters.export.c_code import ExportOptions
from boomtool.adapters.export.package import export_st
from boomtool.adapters.export.st import ST_CALIBRATABLES, build_st_package, parameter_list, st_real
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.io.mapping import spec_from_mapping
from boomtool.core.control import Controller, StepState, control_step
from boomtool.core.tables import TableTwinSchedule

from .conftest import BOOMS, DECEL_LIMITS, with_decel, with_tip_ramp

GOLDEN = Path(__file__).parent / "golden" / "st"
BOOM_SPECS = sorted(BOOMS.glob("*.yaml"))
SMALL = ExportOptions(max_bytes=256, node_values="sampled")  # 4 x 5 tables: quick to build
#: VAR_INPUTs of the step that are run-time inputs, not calibratables
RUN_TIME_INPUTS = {"q", "r_dot", "z_dot", "slew_rate", "couple_slew", "dt", "use_memory",
                   "reset"}

pytestmark = pytest.mark.usefixtures("st_parse_cache")


def _st_text(pkg) -> str:
    return pkg.files[f"{pkg.prefix}.st"]


def step_inputs(text: str, step_name: str) -> dict[str, list[str]]:
    """{name: initial value literals} of the VAR_INPUT block of FUNCTION_BLOCK ``step_name``
    (an empty list for an input without an initial value)."""
    body = text.split(f"FUNCTION_BLOCK {step_name}\n", 1)[1]
    block = body.split("VAR_INPUT\n", 1)[1].split("END_VAR\n", 1)[0]
    block = re.sub(r"\(\*.*?\*\)", "", block, flags=re.S)  # comments
    out = {}
    for decl in block.split(";"):
        decl = " ".join(decl.split())
        if not decl:
            continue
        m = re.fullmatch(r"(\w+) : (ARRAY\[0\.\.\d+\] OF )?(\w+)(?: := (.*))?", decl)
        assert m, decl
        init = (m.group(4) or "").strip("[]")
        out[m.group(1)] = [v.strip() for v in init.split(",")] if init else []
    return out


def read_parameters(text: str) -> list[dict[str, str]]:
    return list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))


# ---------------------------------------------------------------- golden (zero offsets)


def test_st_golden_files(paper_mapping, tmp_path):
    """The paper boom's ST step and parameter list, byte for byte (sampled node values: no LP
    solver in the bytes); BOOMTOOL_UPDATE_GOLDEN=1 rewrites them. The zero-offset step keeps
    the paper's closed forms: none of the offset code is emitted."""
    m = copy.deepcopy(paper_mapping)
    m["metadata"]["name"] = "golden-boom"
    spec = spec_from_mapping(m, "golden")
    res = export_st(spec, tmp_path, tolerance=0.005, max_bytes=1000, node_values="sampled")
    assert sorted(res.files) == ["golden_boom.st", "golden_boom_parameters.csv"]
    for name in res.files:
        text = (tmp_path / name).read_text()
        golden = GOLDEN / name
        if os.environ.get("BOOMTOOL_UPDATE_GOLDEN") == "1":
            golden.parent.mkdir(parents=True, exist_ok=True)
            golden.write_text(text)
        assert golden.read_text() == text, f"{golden} differs from the export"
    st_text = (tmp_path / "golden_boom.st").read_text()
    assert "PIVOT_OFFSET" not in st_text and "sin_elbow" not in st_text
    assert "n[2] := -D1 * reach * s2;" in st_text


# ---------------------------------------------------------------- offsets in the text


@pytest.mark.parametrize("boom", BOOM_SPECS, ids=[p.stem for p in BOOM_SPECS])
def test_offsets_are_in_the_st_exactly_when_the_spec_has_them(boom):
    """Every geometry offset of the spec is a VAR CONSTANT of the step with the C's float32
    value (tip normal = extension offset + tool normal); a zero-offset spec gets the paper's
    closed forms and no offset constant at all."""
    spec = load_spec(boom)
    pkg = build_st_package(spec, SMALL)
    text = _st_text(pkg)
    g = spec.geometry
    names = {"PIVOT_OFFSET": g.pivot_offset, "JIB_JOINT_OFFSET": g.jib_joint_offset,
             "TIP_NORMAL": g.extension_offset + g.tool_normal, "TOOL_ALONG": g.tool_along}
    if not g.has_offsets:
        assert not any(n in text for n in (*names, "LATERAL_OFFSET", "sin_elbow", "radius"))
        assert "s2 := SIN(qp[2]);" in text
        return
    for name, value in names.items():
        assert f"    {name} : REAL := {st_real(value)};" in text, name
    assert "s2 := SIN(qp[2]);" not in text and "den := (br * wz) - (bz * wr);" in text
    if g.lateral_offset != 0.0:
        assert f"LATERAL_OFFSET : REAL := {st_real(g.lateral_offset)};" in text
        assert "tangential := radius * sr;" in text
    assert build_st_package(spec, SMALL).files == pkg.files  # deterministic


# ---------------------------------------------------------------- parameter list


@pytest.mark.parametrize("variant", ["plain", "ramped+decel"])
@pytest.mark.parametrize("boom", BOOM_SPECS, ids=[p.stem for p in BOOM_SPECS])
def test_parameter_list_is_the_var_input_list(boom, variant):
    """<prefix>_parameters.csv has one row per calibratable VAR_INPUT element of the step, in
    declaration order, whose default is the VAR_INPUT's initial value literally; SI units (as
    the ST holds them), a range that holds the default, and nothing that is not a VAR_INPUT."""
    spec = load_spec(boom)
    if variant != "plain":
        spec = with_decel(with_tip_ramp(spec))
    pkg = build_st_package(spec, SMALL)
    inputs = step_inputs(_st_text(pkg), pkg.step_name)
    calibratable = {k: v for k, v in inputs.items() if k not in RUN_TIME_INPUTS}
    assert set(calibratable) <= set(ST_CALIBRATABLES)
    assert ("pump_flow" in calibratable) == (spec.hydraulics is not None)
    assert ("tip_jerk" in calibratable) == (variant != "plain")
    expected = [(name if len(values) == 1 else f"{name}[{k}]", value)
                for name, values in calibratable.items() for k, value in enumerate(values)]
    rows = read_parameters(parameter_list(spec, pkg))
    assert [(r["variable"], r["default"]) for r in rows] == expected
    for row in rows:
        assert float(row["min"]) <= float(row["default"]) <= float(row["max"]), row
        assert "deg" not in row["unit"] and "L/min" not in row["unit"], row
        assert row["description"]
    joints = [r["joint"] for r in rows if r["variable"].startswith("speed_pos[")]
    assert joints == ["slew", "boom", "jib", "extension"]
    if variant != "plain":
        accel = {r["variable"]: float(r["default"]) for r in rows if r["variable"][:5] in
                 ("accel", "decel")}
        assert accel["decel[1]"] == pytest.approx(2.5) and accel["accel[1]"] == pytest.approx(1.2)
    assert parameter_list(spec, pkg) == parameter_list(spec, build_st_package(spec, SMALL))


def test_parameter_list_is_written_next_to_the_st(tmp_path):
    spec = load_spec(BOOMS / "truck-loader.yaml")
    res = export_st(spec, tmp_path, max_bytes=256, node_values="sampled")
    assert sorted(res.files) == ["truck_loader.st", "truck_loader_parameters.csv"]
    text = (tmp_path / "truck_loader_parameters.csv").read_text()
    assert f"spec sha256 {res.package.spec_sha256}" in text
    rows = {r["variable"]: r for r in read_parameters(text)}
    assert rows["pump_flow"]["unit"] == "m^3/s"
    assert rows["speed_pos[0]"]["unit"] == "rad/s" and rows["speed_pos[3]"]["unit"] == "m/s"
    assert float(rows["speed_pos[0]"]["default"]) == pytest.approx(
        spec.joints["slew"].speed_pos, rel=1e-7)


# ---------------------------------------------------------------- back to back (slow)


@pytest.mark.slow
def test_every_feature_of_the_st_step_verifies_back_to_back(tmp_path):
    """The offset truck loader with accel and decel limits on every joint (decel above accel
    on some, below on others), a tip ramp (accel and jerk), the shared pump and every geometry
    offset: ``export --target st --verify`` (the written ST parsed with blark and run against
    the Python step along the standard cycles, 2,000 random states, and with memory along the
    cycles and 6 random command sequences of 1,500 steps) passes; the figures are printed
    (pytest -s). One step of the sequences has its tip at a table cell edge and is compared in
    the neighbouring cell, as in the C (test_export.py's
    test_a_step_at_a_cell_edge_passes_in_the_neighbouring_cell_and_only_there). Every feature
    of the ST step in one text, so one blark parse: the booms without offsets verify in
    test_export_st_step.py's test_export_st_verify_every_boom."""
    spec = with_decel(with_tip_ramp(load_spec(BOOMS / "truck-loader-offset.yaml")))
    assert spec.geometry.has_offsets and spec.hydraulics is not None
    res = export_st(spec, tmp_path, verify=True, node_values="sampled")
    assert res.verification is not None
    print(res.text())
    assert res.verification.passed, res.text()
    names = [c.name for c in res.verification.checks]
    assert any("cycles: speeds ST vs Python" in n for n in names), names
    assert any("random states: speeds ST vs Python" in n for n in names), names
    memory = [c for c in res.verification.checks if "step with memory" in c.name]
    assert memory and memory[0].count > 9000, names
    assert "(1 at a table cell edge, compared in the neighbouring cell)" in memory[0].name
    accel = [c for c in res.verification.checks if "ST acceleration over its limit" in c.name]
    assert accel and accel[0].count > 20000
    text = (tmp_path / f"{res.package.prefix}.st").read_text()
    assert "mem_tip" in text and "tip_jerk" in text and "pump_flow" in text
    inputs = step_inputs(text, res.package.step_name)
    np.testing.assert_allclose([float(v) for v in inputs["decel"]],
                               [DECEL_LIMITS[n][1] for n in DECEL_LIMITS], rtol=1e-7)
    np.testing.assert_allclose([float(inputs["tip_accel"][0]), float(inputs["tip_jerk"][0])],
                               [1.0, 8.0], rtol=1e-7)
    # the ramp really acts: the first step from rest is below the command
    ctrl = Controller.from_spec(spec, TableTwinSchedule(res.package.tables), "exact")
    first = control_step(ctrl, (0.1, 0.5, 1.0, 0.5), 1.0, 0.0, 0.0, False, StepState())
    assert first.scale > 0.0 and abs(first.joint_speed[1]) < 0.01


# ---------------------------------------------------------------- the in-process parse memo


def test_a_text_is_parsed_once_per_process(monkeypatch):
    """load_st keeps the compiled program of the last texts: the same text again needs no
    blark (a broken blark import is not reached), and each call still gets fresh instances
    (no state shared between programs); a new text is parsed again."""
    from boomtool.adapters.verify import st_eval

    text = ("FUNCTION_BLOCK memo_t\nVAR\nx : REAL;\na : ARRAY[0..1] OF REAL := [1.0, 2.0];\n"
            "END_VAR\nx := x + a[1];\na[0] := x;\nEND_FUNCTION_BLOCK\n")
    first = st_eval.load_st(text)
    assert first.parsed is not None and first.parsed.exception is None

    def no_blark():
        raise AssertionError("parsed again")

    monkeypatch.setattr(st_eval, "_blark", no_blark)
    second = st_eval.load_st(text)
    assert second.parsed is first.parsed and second.namespace is not first.namespace
    fb1, fb2 = first.new("memo_t"), second.new("memo_t")
    fb1()
    fb1()
    fb2()
    assert (fb1.v_x, fb1.v_a[0], fb2.v_x, fb2.v_a[0]) == (4.0, 4.0, 2.0, 2.0)
    with pytest.raises(AssertionError, match="parsed again"):
        st_eval.load_st(text.replace("memo_t", "memo_u"))


# ---------------------------------------------------------------- A2L units


def test_a2l_angle_units_convert_from_radians(tmp_path):
    """Every COMPU_METHOD of a unit in degrees converts with pi/180 (acceleration limits too:
    they were shown as rad/s^2 labelled deg/s^2), so the A2L shows the spec's own degree
    values: the slew's acceleration limit reads back as the spec file's accel_deg_per_s2."""
    import math

    import yaml

    from boomtool.adapters.export.package import export_c

    path = BOOMS / "paper-forwarder-accel.yaml"
    res = export_c(load_spec(path), tmp_path, a2l=True, max_bytes=1000, node_values="sampled")
    text = (tmp_path / f"{res.package.prefix}.a2l").read_text()
    blocks = re.findall(r'/begin COMPU_METHOD \w+\n.*?RAT_FUNC "[^"]*" "([^"]+)"\n\s*COEFFS '
                        r"0 (\S+) 0 0 0 1", text, re.S)
    units = {unit: float(coeff) for unit, coeff in blocks}
    assert {"deg", "deg/s", "deg/s^2"} <= set(units)
    for unit, coeff in units.items():
        assert coeff == pytest.approx(math.pi / 180.0 if "deg" in unit else
                                      {"L/min": 1 / 60000.0, "%": 0.01}.get(unit, 1.0)), unit
    internal = res.package.files[f"{res.package.prefix}_data.c"]
    m = re.search(rf"{res.package.prefix}_accel\[4\] = \{{ ?([^}}]*)\}}", internal)
    slew_si = float(m.group(1).split(",")[0].strip().rstrip("f"))
    declared = yaml.safe_load(path.read_text())["joints"]["slew"]["accel_deg_per_s2"]
    assert slew_si / units["deg/s^2"] == pytest.approx(declared, rel=1e-6)
