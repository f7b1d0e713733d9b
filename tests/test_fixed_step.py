"""The integer-only control step of the int16 variant (issue 13, "Fixed point"): no floating
point in its translation unit, no division in its lookup, refusals for what it leaves out, the
exact integer saturation properties, and the error bound against the Python step, along whole
cycles and on 10^6 random states (slow)."""

from __future__ import annotations

import copy
import dataclasses
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boomtool.adapters.export.c_code import ExportOptions, build_c_package
from boomtool.adapters.export.fixed_step import (
    CMD_MAX,
    LSB,
    OFFSET_MAX,
    ONE,
    STEP_BOUND,
    reference_controller,
)
from boomtool.adapters.export.package import export_c
from boomtool.adapters.io.loader import load_spec, spec_from_mapping
from boomtool.adapters.verify import back_to_back as verify
from boomtool.adapters.verify.back_to_back import (
    STRICT_FLAGS,
    compare_fixed_step,
    compile_harness,
    fixed_step_answers,
    fixed_step_cases,
    fixed_step_checks,
    fixed_step_text,
    random_state_figures,
    run_harness,
    verify_fixed_step,
)
from boomtool.core.control import control_step
from boomtool.core.errors import ExportError
from boomtool.core.spec import JOINT_NAMES

from .conftest import BOOMS, PAPER

ACCEL = BOOMS / "paper-forwarder-accel.yaml"
TRUCK = BOOMS / "truck-loader.yaml"
OFFSET = BOOMS / "truck-loader-offset.yaml"
CC = shutil.which("gcc") or shutil.which("cc")


def _package(path: Path, tmp: Path, pow2: bool = False):
    spec = load_spec(path)
    res = export_c(spec, tmp, storage="int16", pow2_spacing=pow2, node_values="sampled",
                   max_bytes=3000)
    return spec, res.package


@pytest.fixture(scope="module")
def accel_harness(tmp_path_factory):
    """The accel boom's int16 package and its compiled harness."""
    tmp = tmp_path_factory.mktemp("fx")
    spec, pkg = _package(ACCEL, tmp / "out")
    exe = compile_harness(tmp / "out", pkg, tmp, STRICT_FLAGS, "harness")
    return spec, pkg, exe


def _code_of(text: str, function: str) -> str:
    """The body of a C function in generated text, comments removed."""
    start = text.index(f"{function}(")
    body_start = text.index("{", start)
    depth, i = 0, body_start
    while True:
        depth += {"{": 1, "}": -1}.get(text[i], 0)
        if depth == 0:
            break
        i += 1
    return re.sub(r"/\*.*?\*/", "", text[body_start:i + 1], flags=re.S)


@pytest.mark.parametrize("pow2", [False, True], ids=["multiply-shift", "pow2"])
@pytest.mark.parametrize("path", [PAPER, OFFSET], ids=lambda p: p.name)
def test_step_translation_unit_has_no_floating_point(path, pow2, tmp_path):
    """-mgeneral-regs-only makes gcc refuse any floating-point code (x86-64); the object file
    needs nothing but its d3 table (no soft-float or libm calls). The negative control (one
    float added to the same file) must fail, so the check can fail. The offset boom has the
    general law and its square root."""
    _, pkg = _package(path, tmp_path, pow2)
    step = tmp_path / f"{pkg.prefix}_step.c"
    flags = [*STRICT_FLAGS, "-mgeneral-regs-only", f"-I{tmp_path}", "-c"]
    done = subprocess.run([CC, *flags, str(step), "-o", str(tmp_path / "step.o")],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    undefined = subprocess.run(["nm", "-u", str(tmp_path / "step.o")], capture_output=True,
                               text=True, check=True).stdout.split()
    assert [s for s in undefined if s != "U"] == [f"{pkg.prefix}_d3_table"]
    bad = tmp_path / "bad.c"
    bad.write_text(step.read_text() + "\nfloat fx_bad(float x);\nfloat fx_bad(float x) "
                   "{ return x * 2.0f; }\n")
    done = subprocess.run([CC, *flags, str(bad), "-o", str(tmp_path / "bad.o")],
                          capture_output=True, text=True)
    assert done.returncode != 0


@pytest.mark.parametrize("pow2", [False, True], ids=["multiply-shift", "pow2"])
def test_step_lookup_has_no_division(pow2, tmp_path):
    _, pkg = _package(PAPER, tmp_path, pow2)
    text = pkg.files[f"{pkg.prefix}_step.c"]
    for function in (f"{pkg.prefix}_fx_axis", f"{pkg.prefix}_fx_schedule"):
        code = _code_of(text, function)
        assert "/" not in code and "%" not in code, function
    axis = _code_of(text, f"{pkg.prefix}_fx_axis")
    if pow2:
        assert "* mul" not in axis and ">> (uint32_t)step" in axis
    else:
        assert "(u * mul) >> 48U" in axis


def test_header_documents_q_formats_and_what_is_left_out(tmp_path):
    _spec, pkg = _package(TRUCK, tmp_path)
    head = pkg.files[f"{pkg.prefix}_step.h"]
    for word in ("Q7.24", "state q[4]", "r_dot, z_dot", "output speed[4]", "scale",
                 "d3_schedule", "P-matrix", "lambda", "sin, cos Q30", "square roots",
                 "Call period: 1 ms", "Left out", "pump", "NOT applied", "Error bound"):
        assert word in head, word
    docs = (Path(__file__).resolve().parent.parent / "docs" / "export.md").read_text()
    assert "## Fixed-point control step" in docs and "Q7.24" in docs
    assert f"{STEP_BOUND:.0e}".replace("e-0", "e-") in docs  # "2e-4"


def _with(mapping: dict, section: str, key: str, value) -> dict:
    m = copy.deepcopy(mapping)
    m[section][key] = value
    return m


def test_offsets_beyond_the_proved_range_are_refused(paper_mapping):
    """Offsets are in the integer step (the general P law), up to OFFSET_MAX: beyond it the
    products are not proved, and the message names the field."""
    mapping = _with(paper_mapping, "geometry", "pivot_offset_m", OFFSET_MAX + 1)
    del mapping["cycles"]  # its waypoints leave the moved workspace
    spec = spec_from_mapping(mapping, "t.yaml")
    with pytest.raises(ExportError, match=r"geometry\.pivot_offset_m = 5 m"):
        build_c_package(spec, ExportOptions(storage="int16", max_bytes=3000,
                                            node_values="sampled"))
    build_c_package(spec, ExportOptions(max_bytes=3000, node_values="sampled"))  # float: fine


def test_offset_boom_back_to_back(tmp_path):
    """booms/truck-loader-offset.yaml (every offset non-zero): the integer step with the general
    P law, the offset tip and Jacobian and the lateral radius, against the Python step on
    random states in both joystick modes (the cycles run in the export --verify test)."""
    spec, pkg = _package(OFFSET, tmp_path / "out")
    assert spec.geometry.has_offsets and spec.geometry.lateral_offset != 0.0
    text = pkg.files[f"{pkg.prefix}_step.c"]
    assert "along_jib" in text and "_fx_lateral_offset" in text
    exe = compile_harness(tmp_path / "out", pkg, tmp_path, STRICT_FLAGS, "harness")
    checks = verify_fixed_step(exe, spec, pkg, random_states=4000, cycles=False)
    assert all(c.passed for c in checks), [c.line() for c in checks]
    assert checks[0].count >= 4000
    assert 0.0 < checks[0].worst <= STEP_BOUND


@pytest.mark.parametrize("offsets", [
    {"lateral_offset_m": -0.3},
    {"pivot_offset_m": -0.2, "jib_joint_offset_m": -0.1, "extension_offset_m": -0.12,
     "tool_along_m": 0.3, "tool_normal_m": 0.05},
    {"pivot_offset_m": 0.4, "jib_joint_offset_m": 0.25, "tool_along_m": -0.2},
], ids=["lateral-only", "negative", "large-jib-joint"])
def test_other_offset_geometries_back_to_back(paper_mapping, offsets, tmp_path):
    """The paper boom with other offsets (signs, a lateral offset alone, which keeps the
    planar closed form's values but takes the general branch): random states in both modes."""
    paper_mapping["geometry"].update(offsets)
    del paper_mapping["cycles"]  # waypoints of the paper's geometry
    spec = spec_from_mapping(paper_mapping, "t.yaml")
    res = export_c(spec, tmp_path / "out", storage="int16", node_values="sampled",
                   max_bytes=3000)
    exe = compile_harness(tmp_path / "out", res.package, tmp_path, STRICT_FLAGS, "harness")
    checks = verify_fixed_step(exe, spec, res.package, random_states=3000, cycles=False)
    assert all(c.passed for c in checks), [c.line() for c in checks]
    assert 0.0 < checks[0].worst <= STEP_BOUND


def test_zero_offset_step_keeps_the_closed_form(tmp_path):
    """A zero-offset spec's step has the paper's closed form (no offset constants, no square
    root for the singular band); the golden files pin its bytes (test_export)."""
    _, pkg = _package(PAPER, tmp_path)
    text = pkg.files[f"{pkg.prefix}_step.c"]
    assert "along_jib" not in text and "_offset" not in _code_of(
        text, f"void {pkg.prefix}_fx_control_step")
    assert "fx_reachable" not in text and "brake_step" not in text


@pytest.fixture(scope="module")
def decel_harness(tmp_path_factory):
    """The accel boom with deceleration limits unlike its acceleration limits (faster on the
    boom, slower on the jib and the extension, none given on the slew)."""
    import yaml

    m = yaml.safe_load(ACCEL.read_text())
    m["joints"]["boom"]["decel_rad_per_s2"] = 3.0
    m["joints"]["jib"]["decel_rad_per_s2"] = 0.8
    m["joints"]["extension"]["decel_m_per_s2"] = 0.5
    spec = spec_from_mapping(m, str(ACCEL))
    tmp = tmp_path_factory.mktemp("fxd")
    res = export_c(spec, tmp / "out", storage="int16", node_values="sampled", max_bytes=3000)
    exe = compile_harness(tmp / "out", res.package, tmp, STRICT_FLAGS, "harness")
    return spec, res.package, exe


@pytest.mark.slow  # its own int16 export and harness (~3 s); the Python decel: test_motion
def test_decel_other_than_accel_back_to_back(decel_harness):
    """decel != accel: the braking speed at decel, the reachable speeds (control.
    reachable_speeds: accel away from zero, decel towards it) and the proportional brake,
    along every cycle with the memory and on random command sequences."""
    spec, pkg, exe = decel_harness
    text = pkg.files[f"{pkg.prefix}_step.c"]
    assert "_fx_reachable(" in text and "_fx_brake_step" in text
    checks = verify_fixed_step(exe, spec, pkg, random_states=500)
    assert all(c.passed for c in checks), [c.line() for c in checks]
    assert checks[0].count > 10000
    assert 0.0 < checks[0].worst <= STEP_BOUND


@pytest.mark.slow  # the harness of test_decel_other_than_accel_back_to_back
def test_decel_reachable_speeds_exact(decel_harness):
    """With memory, each joint's speed change stays within what control.reachable_speeds
    allows from the previous output (integers, 2 LSB), past zero too: speeds alternate
    between full commands in opposite directions."""
    spec, _pkg, exe = decel_harness
    from boomtool.core.control import Controller, reachable_speeds

    ctrl = Controller.from_spec(spec, None, "exact", use_pump=False)
    lo = np.array([spec.joints[n].lower for n in JOINT_NAMES])
    hi = np.array([spec.joints[n].upper for n in JOINT_NAMES])
    q = np.round((0.5 * (lo + hi)) * ONE).astype(np.int64)
    lines = ["R"]
    for k in range(2000):
        sign = 1 if (k // 500) % 2 == 0 else -1
        lines.append(f"Y {' '.join(str(int(v)) for v in q)} {sign * int(0.8 * ONE)} "
                     f"{-sign * int(0.6 * ONE)} {sign * int(0.3 * ONE)} 0")
    out = [[int(v) for v in row[:4]] for row in run_harness(exe, lines)[1:]]
    prev = [0, 0, 0, 0]
    crossed = 0
    for row in out:
        for i, up, down in ctrl.accel_steps:
            r_lo, r_hi = reachable_speeds(prev[i] * LSB, up, down)
            assert r_lo / LSB - 2 <= row[i] <= r_hi / LSB + 2, (i, prev[i], row[i])
            crossed += int(prev[i] * row[i] < 0)
        prev = row
    assert crossed > 0  # the speeds did pass zero


def test_refuses_the_tip_ramp(paper_mapping):
    spec = spec_from_mapping(_with(paper_mapping, "control", "tip_accel_m_per_s2", 1.0),
                             "t.yaml")
    with pytest.raises(ExportError, match=r"control\.tip_accel"):
        build_c_package(spec, ExportOptions(storage="int16", max_bytes=3000,
                                            node_values="sampled"))


def _raw_lines(kind: str, q: np.ndarray, cmd: np.ndarray, couple: np.ndarray) -> list[str]:
    return [f"{kind} " + " ".join(str(int(v)) for v in (*qi, *ci)) + f" {int(k)}"
            for qi, ci, k in zip(q, cmd, couple, strict=True)]


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), reach=st.floats(0.0, 0.2), fast=st.booleans())
def test_integer_saturation_is_exact(accel_harness, seed, reach, fast):
    """Over random states (inside and up to ``reach`` of the range beyond each limit), commands
    up to the input range and a memory carried through them: no output ever beyond its
    speed limit (integers, no tolerance); a zero command from rest gives exactly 0; inputs
    beyond the documented ranges stop (INPUT_INVALID, zero speeds)."""
    spec, _pkg, exe = accel_harness
    rng = np.random.default_rng(seed)
    lo = np.array([spec.joints[n].lower for n in JOINT_NAMES])
    hi = np.array([spec.joints[n].upper for n in JOINT_NAMES])
    count = 400
    q = rng.uniform(lo - reach * (hi - lo), hi + reach * (hi - lo), (count, 4))
    top = CMD_MAX if fast else 1.0
    cmd = rng.uniform(-top, top, (count, 3))
    couple = rng.integers(0, 2, count)
    qr, cr = np.round(q * ONE).astype(np.int64), np.round(cmd * ONE).astype(np.int64)
    lines = ["R", *_raw_lines("Y", qr, cr, couple), *_raw_lines("X", qr, 0 * cr, couple)]
    invalid = cr.copy()
    invalid[:, 0] = int(CMD_MAX * ONE) + 1 + rng.integers(0, 2**20, count)
    lines += _raw_lines("X", qr, invalid, couple)
    out = np.array([[int(v) for v in row] for row in run_harness(exe, lines)[1:]])
    speeds = out[:, :4]
    pos = np.floor(np.array([spec.joints[n].speed_pos for n in JOINT_NAMES]) * ONE)
    neg = np.floor(np.array([spec.joints[n].speed_neg for n in JOINT_NAMES]) * ONE)
    assert np.all(speeds <= pos) and np.all(speeds >= -neg)
    assert np.all(speeds[count:2 * count] == 0)
    assert np.all(speeds[2 * count:] == 0) and np.all(out[2 * count:, 8] == 8)


@pytest.fixture(scope="module")
def accel_cases(accel_harness):
    """verify_fixed_step's rows for the accel boom (every standard cycle with the memory, 500
    random states and their zero commands, random command sequences) with the reference
    controller and the compiled step's answers."""
    spec, pkg, exe = accel_harness
    ctrl = reference_controller(spec, pkg.tables, pkg.fixed)
    cases = fixed_step_cases(spec, ctrl, random_states=500)
    return ctrl, cases, fixed_step_answers(exe, cases)


def test_back_to_back_along_cycles_with_memory(accel_harness, accel_cases):
    """The accel boom (acceleration limits: the step memory, braking speeds, the
    least-squares fallback) along every standard cycle and random command sequences."""
    spec = accel_harness[0]
    ctrl, cases, answers = accel_cases
    checks = fixed_step_checks(compare_fixed_step(spec, ctrl, cases, answers))
    assert all(c.passed for c in checks), [c.line() for c in checks]
    assert checks[0].count > 10000  # the cycles' steps are there
    assert 0.0 < checks[0].worst <= STEP_BOUND


def _figures_row_by_row(spec, ctrl, cases, answers) -> dict:
    """compare_fixed_step's figures computed row by row, as it did before numpy did it."""
    limits = np.array([max(spec.joints[n].speed_pos, spec.joints[n].speed_neg)
                       for n in JOINT_NAMES])
    pos = np.array([np.floor(spec.joints[n].speed_pos / LSB) for n in JOINT_NAMES])
    neg = np.array([np.floor(spec.joints[n].speed_neg / LSB) for n in JOINT_NAMES])
    worst, worst_scale, beyond, at_boundary, over_limit, nonzero, steps = 0.0, 0.0, 0, 0, 0, 0, 0
    worst_any, accel_excess, prev, prev_ref = 0.0, 0, None, None
    for k in range(len(cases)):
        if cases.kind[k] == 1:
            prev = prev_ref = None
            continue
        case = cases.case(k)
        steps += 1
        speeds = np.array([int(v) for v in answers[k, :4]], dtype=np.int64)
        if cases.memory[k]:
            ref_raw = case[4][:4] / LSB
            if prev is not None and prev_ref is not None:
                accel_excess += int(verify._beyond_reach(ctrl, case[0], prev, prev_ref, speeds,
                                                         ref_raw, limits))
            prev, prev_ref = speeds, ref_raw
        over_limit += int(np.any(speeds > pos) or np.any(speeds < -neg))
        if cases.kind[k] == 2:
            nonzero += int(np.any(speeds != 0))
        ref = case[4]
        err = float(np.max(np.abs(speeds * LSB - ref[:4]) / limits))
        worst_any = max(worst_any, err)
        if err > STEP_BOUND:
            beyond += 1
            if verify.near_boundary(ctrl, case, STEP_BOUND, limits):
                at_boundary += 1
                continue
        worst = max(worst, err)
        if np.any(case[1] != 0):
            worst_scale = max(worst_scale, abs(int(answers[k, 4]) * LSB - ref[4]))
    return {"steps": steps, "worst": worst, "worst_scale": worst_scale, "worst_any": worst_any,
            "beyond": beyond, "at_boundary": at_boundary, "over_limit": over_limit,
            "nonzero_release": nonzero, "zero_cases": int(np.sum(cases.kind == 2)),
            "accel_excess": accel_excess}


def test_vectorised_figures_equal_the_per_row_ones(accel_harness, accel_cases, monkeypatch):
    """compare_fixed_step (numpy over the rows, a loop only over the rows beyond the bound and
    the rows with memory) gives the per-row figures exactly on a mixed case set: the accel
    boom's cycles with the memory, random states, zero commands, command sequences; the
    compiled step's answers with rows spoilt (beyond the bound, over a speed limit, a zero
    command not 0, a jump beyond the reachable speeds, a wrong scale), with the real boundary
    test and with one calling every other spoilt state a boundary."""
    spec = accel_harness[0]
    ctrl, every, all_answers = accel_cases
    # every reset and zero command, a quarter of the rest (the per-row figures are slow)
    rows = np.flatnonzero((every.kind != 0) | (np.arange(len(every)) % 4 == 0))
    cases = dataclasses.replace(every, text="", **{
        name: getattr(every, name)[rows]
        for name in ("q", "cmd", "couple", "kind", "memory", "prev", "ref")})
    answers = all_answers[rows]
    assert np.any(cases.memory) and np.any(cases.kind == 2) and np.any(cases.kind == 1)
    rng = np.random.default_rng(5)
    bad = answers.copy()
    rows = np.flatnonzero(cases.kind != 1)
    zero_rows = np.flatnonzero(cases.kind == 2)
    memory_rows = np.flatnonzero(cases.memory)
    bad[rng.choice(rows, 40), rng.integers(0, 4, 40)] += rng.integers(-10**5, 10**5, 40)
    bad[rng.choice(rows, 5), 1] = int(spec.joints["boom"].speed_pos * ONE) + 1
    bad[rng.choice(zero_rows, 5), 3] = 1
    bad[rng.choice(memory_rows, 10), 2] += 10**6
    bad[rng.choice(rows, 20), 4] += 10**4
    spoilt = compare_fixed_step(spec, ctrl, cases, bad)
    assert spoilt == _figures_row_by_row(spec, ctrl, cases, bad)
    assert spoilt["beyond"] > 0 and spoilt["over_limit"] > 0 and spoilt["accel_excess"] > 0
    assert spoilt["nonzero_release"] > 0 and spoilt["worst_scale"] > 1e-4
    monkeypatch.setattr(verify, "near_boundary", lambda _c, case, _t, _l: case[0][1] % 2 == 0)
    halved = compare_fixed_step(spec, ctrl, cases, bad)
    assert halved == _figures_row_by_row(spec, ctrl, cases, bad)
    assert 0 < halved["at_boundary"] < halved["beyond"]


def test_harness_text_reads_back():
    """The fixed-width harness lines (sign and 10 digits per integer) read back as the
    integers, at the extremes too; "R" lines carry no numbers."""
    values = np.array([[0, -1, 1, 2**31 - 1, -(2**31), 10**10 - 1, -(10**10 - 1), 7],
                       [5, 6, 7, 8, 9, 10, 11, 12]], dtype=np.int64)
    text = fixed_step_text(np.array([ord("X"), ord("R")], dtype=np.uint8), values)
    first, second = text.splitlines()
    assert [int(v) for v in first.split()[1:]] == values[0].tolist()
    assert second.split() == ["R"]
    with pytest.raises(ExportError):
        fixed_step_text(np.array([ord("X")], dtype=np.uint8), np.array([[10**10]], dtype=np.int64))


def test_reference_is_the_int16_table(accel_harness):
    """The Python reference reads the dequantised int16 d3 nodes, not the float table."""
    spec, pkg, _ = accel_harness
    ctrl = reference_controller(spec, pkg.tables, pkg.fixed)
    nodes = ctrl.schedule.tables.d3
    lsb = pkg.fixed.formats["d3"].lsb
    assert np.array_equal(nodes, pkg.fixed.raw["d3"] * lsb)
    assert not np.array_equal(nodes, pkg.tables.d3)


#: truck-loader states (raw Q7.24 harness lines) that were up to 1.29e-3 of the limit off the
#: Python step: the jib folded to 140-150 deg, so n's jib component is ~1e-4, and the scale is
#: set where the jib's and the extension's constraint lines cross; lambda read off the jib's
#: line carried the scale's 1-LSB rounding times |p1 / n1|.
VERTEX_STATES = [
    "X -26981928 11026779 41372066 741956 31294537 10031253 14708740 0",
    "X -39752834 11871106 41536436 1144072 26411322 -3247050 4833996 0",
    "X 7152691 24691884 41521135 1070542 -32902374 22865799 5591107 0",
    "X 4531699 5045751 41568437 1220701 40770522 1475333 -1755738 1",
    "X -42302925 19101741 41236943 362484 -41133655 3594183 13093307 1",
]


def test_vertex_with_a_small_null_component(tmp_path):
    """At a vertex of the saturation (two constraint lines crossing) lambda comes from the
    better-conditioned line: the states that broke the bound are now within it."""
    spec, pkg = _package(TRUCK, tmp_path / "out")
    exe = compile_harness(tmp_path / "out", pkg, tmp_path, STRICT_FLAGS, "harness")
    ctrl = reference_controller(spec, pkg.tables, pkg.fixed)
    limits = np.array([max(spec.joints[n].speed_pos, spec.joints[n].speed_neg)
                       for n in JOINT_NAMES])
    for line, row in zip(VERTEX_STATES, run_harness(exe, VERTEX_STATES), strict=True):
        v = [int(x) * LSB for x in line.split()[1:]]
        res = control_step(ctrl, (v[0], v[1], v[2], v[3]), v[4], v[5], v[6], bool(v[7]))
        assert res.saturated[2] and res.saturated[3]  # the jib and the extension bind
        err = np.abs(np.array([int(x) for x in row[:4]]) * LSB - res.joint_speed) / limits
        assert err.max() <= 0.01 * STEP_BOUND, (line, err)


@pytest.mark.slow
@pytest.mark.parametrize("path", [PAPER, TRUCK, OFFSET], ids=lambda p: p.name)
def test_error_bound_on_a_million_random_states(path, tmp_path):
    """10^6 random states and commands (memoryless, both joystick modes) through the compiled
    integer step and the Python step: every state within STEP_BOUND of each joint's speed
    limit, except states within 1e-6 of a decision boundary of the Python step itself."""
    spec, pkg = _package(path, tmp_path / "out")
    exe = compile_harness(tmp_path / "out", pkg, tmp_path, STRICT_FLAGS, "harness")
    total = random_state_figures(exe, spec, pkg)
    print(f"\n{path.name}: {total}")
    assert total["steps"] == 1_000_000
    assert total["worst"] <= STEP_BOUND
    assert total["beyond"] == total["at_boundary"]
    assert total["beyond"] <= total["steps"] * 1e-4
    assert total["over_limit"] == 0
    assert LSB < STEP_BOUND
