"""C export: golden files, determinism, back-to-back verification on every boom, corruption
caught, names that cannot break the C."""

from __future__ import annotations

import copy
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from boomtool.adapters.export.c_code import ExportOptions, build_c_package, c_float, c_identifier
from boomtool.adapters.export.package import export_c
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.io.mapping import spec_from_mapping
from boomtool.adapters.verify.back_to_back import (
    STRICT_FLAGS,
    compile_harness,
    verify_lookup,
    verify_package,
)
from boomtool.app.cli import cli
from boomtool.core.errors import ExportError
from boomtool.core.tables import fixed_lookup, grid_in_mm, q_format_for

from .conftest import BOOM_FILES, BOOMS, PAPER, with_decel, with_tip_ramp

GOLDEN = Path(__file__).parent / "golden"
SMALL = {"tolerance": 0.005, "max_bytes": 1000}
#: Golden files use sampled node values: their bytes depend only on our code and IEEE
#: arithmetic, not on the LP solver's version (minimax determinism: test_same_spec_same_bytes).
GOLDEN_OPTIONS = {**SMALL, "node_values": "sampled"}


def small_spec(paper_mapping, name="golden-boom"):
    m = copy.deepcopy(paper_mapping)
    m["metadata"]["name"] = name
    return spec_from_mapping(m, "golden")


def test_golden_files(paper_mapping, tmp_path):
    spec = small_spec(paper_mapping)
    for storage, folder in (("float32", GOLDEN / "float32"), ("int16", GOLDEN / "int16")):
        res = export_c(spec, tmp_path / storage, storage=storage, **GOLDEN_OPTIONS)
        for name, text in sorted(res.package.files.items()):
            golden = folder / name
            if os.environ.get("BOOMTOOL_UPDATE_GOLDEN") == "1":
                golden.parent.mkdir(parents=True, exist_ok=True)
                golden.write_text(text)
            assert golden.read_text() == text, f"{golden} differs from the export"


def test_same_spec_same_bytes(paper_spec, tmp_path):
    a = export_c(paper_spec, tmp_path / "a")
    export_c(load_spec(PAPER), tmp_path / "b")
    for name in a.package.files:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_provenance_header_in_every_file(paper_spec):
    pkg = build_c_package(paper_spec)
    for name, text in pkg.files.items():
        if name.startswith("verify/"):
            continue
        head = text[:2500]
        for word in ("boomtool", "Spec SHA-256: " + pkg.spec_sha256, "Grid:", "Layout:",
                     "Units:", "Scaling:", "Extrapolation:", "Error bound:"):
            assert word in head, f"{name} lacks {word!r}"


def _verifiable_specs():
    out = []
    for path in BOOM_FILES:
        spec = load_spec(path)
        if spec.schedule is not None:
            out.append(pytest.param(path, id=path.name))
    return out


def _verify_cases() -> list:
    """int16 on every boom with a schedule; float32 (sampled nodes) on the paper boom only."""
    return [pytest.param(p.values[0], "int16", id=f"int16-{p.id}") for p in _verifiable_specs()
            ] + [pytest.param(PAPER, "float32", id=f"float32-{PAPER.name}")]


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
@pytest.mark.parametrize("path,storage", _verify_cases())
def test_verify_passes_on_every_boom_with_a_schedule(path, storage, tmp_path):
    """The C export verifies back to back on every boom. The float32 default export (minimax
    nodes) is verified on every boom by check's export gate (test_check_tune.py's
    booms_serial), so here float32 runs on the paper boom alone, with sampled nodes (no LP);
    int16 keeps the default minimax nodes on the paper boom (the verification does not depend
    on how the nodes were chosen; test_table_design.py fits int16 minimax tables at the
    default options)."""
    spec = load_spec(path)
    nodes = "minimax" if storage == "int16" and path.name == PAPER.name else "sampled"
    res = export_c(spec, tmp_path, storage=storage, verify=True, node_values=nodes)
    assert res.verification.passed, res.text()
    names = [c.name for c in res.verification.checks]
    assert any("sanitizer" in n for n in names)
    if storage == "float32":
        assert any("control step" in n for n in names)


@pytest.mark.slow  # two C builds, one of them with ASan and UBSan
def test_an_out_of_bounds_read_is_caught_by_the_sanitizer_build(paper_mapping, tmp_path):
    """The lookup's cell index may reach n - 1 (one past the last cell) in a corrupted C: at the
    top edge the interpolation then reads past the end of a table. The sanitizer build's
    harness stops on it (ASan), and the verification says so."""
    spec = small_spec(paper_mapping)
    res = export_c(spec, tmp_path, **SMALL)
    code = tmp_path / f"{res.package.prefix}.c"
    text = code.read_text()
    clamp = "if (i > (uint16_t)(n - 2U)) {\n        i = (uint16_t)(n - 2U);"
    assert text.count(clamp) == 1
    code.write_text(text.replace(clamp, clamp.replace("2U", "1U")))
    overflow = r"(?s)harness_san failed.*AddressSanitizer: global-buffer-overflow"
    with pytest.raises(ExportError, match=overflow):
        verify_package(spec, res.package, tmp_path)


def test_a_tip_near_a_node_line_is_mirrored_into_the_neighbouring_cell():
    """The verification's alternative lookup (verify._NeighbourCell): a tip within EDGE_CELLS
    of an inner node line goes to the same distance on its other side (exactly on the line:
    just below, since the lookup takes the upper cell there); farther tips, the grid's outer
    edges (clamps, not cell edges) and NaN stay where they are."""
    from boomtool.adapters.verify.back_to_back import EDGE_CELLS, _mirrored
    from boomtool.core.tables import Axis

    axis = Axis(-0.5, 0.164, 56)
    node = -0.5 + 21 * 0.164
    assert _mirrored(axis, node - 5e-7) == pytest.approx(node + 5e-7, abs=1e-12)
    assert _mirrored(axis, node + 5e-7) == pytest.approx(node - 5e-7, abs=1e-12)
    assert node - 1e-9 < _mirrored(axis, node) < node
    far = node + 2 * EDGE_CELLS * 0.164
    assert _mirrored(axis, far) == far
    for edge in (-0.5 + 1e-7, -0.5 + 55 * 0.164 - 1e-7):
        assert _mirrored(axis, edge) == edge
    assert math.isnan(_mirrored(axis, math.nan))


@pytest.mark.slow  # a C build and the step with memory along 6 sequences
def test_a_step_at_a_cell_edge_passes_in_the_neighbouring_cell_and_only_there(tmp_path):
    """The offset truck loader with decel limits and a tip ramp (every feature of the step):
    along the verification's random sequences one step has its tip 0.5 um from a table node
    line, the float32 C in the cell beyond it, the float64 Python step before it; the C's
    speeds there differ from Python's by 0.0031 of a limit (tolerance 0.002) and equal the
    Python step's in the neighbouring cell. verify_memory passes, naming the row; a wrong
    answer at that row is not taken for the neighbouring cell's."""
    from boomtool.adapters.verify import back_to_back as verify
    from boomtool.core.control import Controller
    from boomtool.core.spec import JOINT_NAMES
    from boomtool.core.tables import TableTwinSchedule

    spec = _offset_truck_with_every_step_feature()
    res = export_c(spec, tmp_path, node_values="sampled")
    exe = compile_harness(tmp_path, res.package, tmp_path, STRICT_FLAGS, "harness")
    ctrl = Controller.from_spec(spec, TableTwinSchedule(res.package.tables), "exact")
    checks = verify.verify_memory(exe, spec, res.package, ctrl)
    assert all(c.passed for c in checks), [c.line() for c in checks]
    assert "(1 at a table cell edge, compared in the neighbouring cell)" in checks[0].name
    lines: list[str] = []
    expected: list[tuple] = []
    kinds: list[int] = []
    inputs: list = []
    verify._memory_sequences(ctrl, lines, expected, kinds, inputs=inputs)
    got = np.array([[float(v) for v in row[:5]] for row, kind in zip(
        verify.run_harness(exe, lines), kinds, strict=True) if not kind])
    limits = np.array([max(spec.joints[n].speed_pos, spec.joints[n].speed_neg)
                       for n in JOINT_NAMES])
    err = np.abs(got[:, :4] - np.array(expected)[:, :4]) / limits
    over = np.flatnonzero(err.max(axis=1) > verify.STEP_TOL)
    assert len(over) == 1
    (i,) = over.tolist()
    row, memory = inputs[i]
    there = verify._at_a_cell_edge(ctrl, row, got[i], limits, memory)
    assert there is not None and there.max() < 1e-4
    wrong = got[i].copy()
    wrong[3] += 0.01 * limits[3]
    assert verify._at_a_cell_edge(ctrl, row, wrong, limits, memory) is None
    far = inputs[i - 200]  # a row away from every cell edge: no other cell to compare with
    assert verify._at_a_cell_edge(ctrl, far[0], got[i - 200] + 0.01, limits, far[1]) is None


def _offset_truck_with_every_step_feature():
    """The offset truck loader (pump, offsets) with accel and decel limits on every joint and a
    tip ramp."""
    return with_decel(with_tip_ramp(load_spec(BOOMS / "truck-loader-offset.yaml")))


def test_a_boom_without_a_schedule_gets_a_clear_error(tmp_path):
    spec = load_spec(Path(__file__).parent.parent / "booms" / "truck-loader.urdf")
    assert spec.schedule is None
    with pytest.raises(ExportError, match="no d3 schedule to export; run `boomtool fit` first"):
        export_c(spec, tmp_path)


def test_corrupted_table_is_caught(paper_mapping, tmp_path):
    spec = small_spec(paper_mapping)
    res = export_c(spec, tmp_path, **SMALL)
    data = tmp_path / f"{res.package.prefix}_data.c"
    text = data.read_text()
    start = text.index("_d3_table[")
    first = text.index("{", start) + 1
    # replace the first number of the d3 table
    end = text.index("f", first)
    data.write_text(text[:first] + "\n    0.25" + text[end:])
    report = verify_package(spec, res.package, tmp_path, sanitize=False)
    assert not report.passed
    failed = [c.name for c in report.checks if not c.passed]
    assert any("d3: C vs numpy" in n for n in failed), failed


#: Hostile boom names; the first runs in the fast lane (~0.7 s each).
HOSTILE_NAMES = ['*/ int evil; /*', 'x" ??/ #include <stdio.h> ??/', "123 for", "Ünïcödé kran ✓",
                 "auto", "a???/b ??= ??' ??("]


@pytest.mark.parametrize("name", [HOSTILE_NAMES[0], *(
    pytest.param(n, marks=pytest.mark.slow) for n in HOSTILE_NAMES[1:])])
def test_names_cannot_break_the_c(paper_mapping, tmp_path, name):
    """A hostile boom name gives C that compiles with the strict flags, links into the harness
    and answers its lookups (a name is only identifiers, comments and strings: the step's
    numbers are verified by test_verify_passes_on_every_boom_with_a_schedule)."""
    spec = small_spec(paper_mapping, name=name)
    res = export_c(spec, tmp_path / "c", **SMALL)
    exe = compile_harness(tmp_path / "c", res.package, tmp_path, STRICT_FLAGS, "harness")
    checks = verify_lookup(exe, spec, res.package)
    assert checks and all(c.passed for c in checks), checks
    assert res.package.prefix.isidentifier()
    assert not any("??" in text for text in res.package.files.values()), "a trigraph"


def test_identifier_and_literal_helpers():
    assert c_identifier("paper-forwarder") == "paper_forwarder"
    assert c_identifier("9 lives") == "b_9_lives"
    assert c_identifier("") == "boom"
    assert c_float(1.0) == "1.0f"
    assert c_float(0.1) == "0.100000001f"
    assert np.float32(float(c_float(1.4)[:-1])) == np.float32(1.4)
    with pytest.raises(ExportError):
        c_float(float("nan"))


def test_q_format_and_integer_twin_never_overflow(paper_spec):
    pkg = build_c_package(paper_spec, ExportOptions(storage="int16", max_bytes=2000))
    for name, fmt in pkg.fixed.formats.items():
        assert np.max(np.abs(pkg.tables.table(name))) * fmt.scale <= 32767
        assert q_format_for(pkg.tables.table(name)) == fmt
    big = 2**31 - 1
    r = np.array([-big, big, 0, 5000])
    z = np.array([big, -big, 0, 1000])
    out, flags = fixed_lookup(pkg.tables, pkg.fixed, r, z, grid_in_mm(pkg.tables))
    for values in out.values():
        assert np.all(np.abs(values) <= 32767)
    assert flags[0] and flags[1]


def test_export_cli_json_and_verify(tmp_path):
    result = CliRunner().invoke(cli, ["export", str(PAPER), "-o", str(tmp_path), "--verify",
                                      "--json", "--max-table-bytes", "4000"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["verification"]["passed"] is True
    assert data["storage"] == "float32"
    assert data["table_bytes"] <= 4000
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [".boomtool-manifest.json", "paper_forwarder.h", "paper_forwarder.c",
         "paper_forwarder_data.c", "verify"])


def test_export_cli_without_schedule_exits_1(tmp_path):
    urdf = Path(__file__).parent.parent / "booms" / "truck-loader.urdf"
    result = CliRunner().invoke(cli, ["export", str(urdf), "-o", str(tmp_path)])
    assert result.exit_code == 1
    assert "run `boomtool fit` first" in result.output


def test_golden_spec_is_the_paper_boom_renamed(paper_mapping):
    # keeps the golden files honest: they come from the bundled paper spec
    assert yaml.safe_load(PAPER.read_text())["geometry"] == paper_mapping["geometry"]


def test_extension_behind_the_jib_joint_stops_without_dividing(paper_spec, tmp_path):
    """A sensor reporting d3 at or behind -d2 (reach <= 0: the law would divide by zero) stops
    the C step with INPUT_INVALID and finite zero speeds, and the Python step stops too
    (issue 17); with memory the next step starts from rest."""
    from boomtool.adapters.verify.back_to_back import STRICT_FLAGS, compile_harness, run_harness
    from boomtool.core.control import MIN_REACH, Controller, StepState, control_step
    from boomtool.core.schedule import make_schedule

    res = export_c(paper_spec, tmp_path, node_values="sampled", max_bytes=3000)
    exe = compile_harness(tmp_path, res.package, tmp_path, STRICT_FLAGS, "harness")
    d2 = paper_spec.geometry.jib_length
    ctrl = Controller.from_spec(paper_spec, make_schedule(paper_spec.schedule))
    for d3 in (-d2, -d2 - 1.0, -d2 + 0.5 * MIN_REACH, -1e30):
        q = (0.1, 0.8, 1.2, d3)
        for kind in ("S", "M"):
            out = run_harness(exe, [f"{kind} {q[0]} {q[1]} {q[2]} {d3:.9g} 1 0.5 0.2 1 0.001"])
            speeds = [float(v) for v in out[0][:4]]
            assert speeds == [0.0, 0.0, 0.0, 0.0]
            assert int(out[0][-1]) & 8, out  # <prefix>_STEP_INPUT_INVALID
        state = StepState()
        step = control_step(ctrl, q, 1.0, 0.5, 0.2, couple_slew=True, state=state)
        assert step.joint_speed == (0.0, 0.0, 0.0, 0.0) and step.singular
        assert list(state.speed) == [0.0, 0.0, 0.0, 0.0]


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_cartesian_slew_never_exceeds_its_limit_in_the_c(paper_spec, tmp_path):
    """The Cartesian-mode slew speed s·slew_rate is clipped to the slew's box in the C, so
    rounding cannot push it over the float32 speed limit (issue 17: 2.4k of 10^6 steps were
    over by up to 8.5e-8 relative)."""
    from boomtool.adapters.verify.back_to_back import STRICT_FLAGS, compile_harness, run_harness

    res = export_c(paper_spec, tmp_path, node_values="sampled", max_bytes=3000)
    exe = compile_harness(tmp_path, res.package, tmp_path, STRICT_FLAGS, "harness")
    slew = paper_spec.joints["slew"]
    rng = np.random.default_rng(3)
    lines = []
    for _ in range(20000):
        q = (rng.uniform(-1, 1), rng.uniform(0.3, 1.5), rng.uniform(0.5, 2.5),
             rng.uniform(0.0, 1.4))
        cmd = (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.choice([-1, 1]) * rng.uniform(0, 3))
        lines.append("S " + " ".join(f"{v:.9g}" for v in (*q, *cmd)) + " 1 0.001")
    got = np.array([float(row[0]) for row in run_harness(exe, lines)])
    assert np.all(got <= np.float32(slew.speed_pos)) and np.all(got >= -np.float32(slew.speed_neg))
    assert np.sum(np.abs(got) >= 0.999 * np.float32(slew.speed_pos)) > 100  # the cap was hit


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_tip_ramp_in_the_c_matches_python(tmp_path):
    """The joystick tip ramp (control.tip_accel / tip_jerk, Python's ramp_command) is in the
    generated step too: the truck loader with a ramp verifies back to back along the random
    command sequences with memory, and the ramp code is there (issue 11)."""
    import dataclasses

    spec = load_spec(BOOMS / "truck-loader.yaml")
    ramped = dataclasses.replace(spec, control=dataclasses.replace(
        spec.control, tip_accel=1.0, tip_jerk=8.0))
    res = export_c(ramped, tmp_path, node_values="sampled", verify=True)
    assert res.verification.passed, res.text()
    source = res.package.files[f"{res.package.prefix}.c"]
    assert "_ramp(r, dt, mem, &rd, &zd, &sr)" in source and "_tip_jerk" in source
    plain = export_c(spec, tmp_path / "plain", node_values="sampled")
    assert "_ramp(" not in plain.package.files[f"{plain.package.prefix}.c"]


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_decel_limits_in_the_c_match_python(tmp_path):
    """Per-direction limits (issue 11: accel while |speed| grows, decel while it shrinks and for
    braking before the limits): the truck loader with both, different per joint, verifies back
    to back along the random command sequences with memory; decel is calibratable."""
    import dataclasses

    spec = load_spec(BOOMS / "truck-loader.yaml")
    limits = {"slew": (0.35, 0.7), "boom": (1.2, 2.5), "jib": (1.5, 0.9), "extension": (0.8, 1.6)}
    joints = {name: dataclasses.replace(j, accel_max=limits[name][0], decel_max=limits[name][1])
              for name, j in spec.joints.items()}
    res = export_c(dataclasses.replace(spec, joints=joints), tmp_path, node_values="sampled",
                   verify=True)
    assert res.verification.passed, res.text()
    assert any("memory" in check.name for check in res.verification.checks), res.text()
    data = res.package.files[f"{res.package.prefix}_data.c"]
    assert f"{res.package.prefix}_decel[4]" in data


def test_joystick_shaping_in_the_c_matches_python(paper_mapping, tmp_path):
    """<prefix>_shape_deflection (dead band and expo of the spec's control section) equals
    control.shape_deflection at float32 precision, NaN and |v| > 1 included (issue 11)."""
    import subprocess

    from boomtool.adapters.verify.back_to_back import find_compiler
    from boomtool.core.control import shape_deflection

    paper_mapping["control"]["dead_band_percent"] = 8
    paper_mapping["control"]["expo_percent"] = 35
    spec = spec_from_mapping(paper_mapping, "shaped")
    res = export_c(spec, tmp_path, node_values="sampled", max_bytes=3000)
    prefix = res.package.prefix
    (tmp_path / "main.c").write_text(
        f'#include "{prefix}.h"\n#include <stdio.h>\nint main(void) {{ float v;\n'
        f'  while (scanf("%f", &v) == 1) {{\n'
        f'    printf("%.9g\\n", (double){prefix}_shape_deflection(v)); }}\n'
        "  return 0; }\n")
    exe = tmp_path / "shape"
    subprocess.run([find_compiler(), "-std=c99", "-O2", f"-I{tmp_path}", str(tmp_path / "main.c"),
                    str(tmp_path / f"{prefix}.c"), str(tmp_path / f"{prefix}_data.c"), "-lm",
                    "-o", str(exe)], check=True)
    values = [*np.linspace(-1.3, 1.3, 2001), 0.08, -0.08, 0.0800001, float("nan")]
    out = subprocess.run([str(exe)], input="\n".join(f"{v:.9g}" for v in values) + "\n",
                         capture_output=True, text=True, check=True).stdout.split()
    got = np.array([float(v) for v in out])
    want = np.array([shape_deflection(float(np.float32(v)), 0.08, 0.35) for v in values])
    np.testing.assert_allclose(got, want, atol=2e-6)
    inside = np.abs(np.array(values[:-1], dtype=np.float32)) <= np.float32(0.08)
    assert got[-1] == 0.0 and np.all(got[:-1][inside] == 0.0)


def test_released_joystick_gives_exactly_zero_in_the_c(tmp_path):
    """Stop on release in the compiled step with memory (issue 11): after moving at full
    command, a zero command brakes within the acceleration limits and then gives exactly 0.0
    for every joint, and it stays 0.0; memoryless, a zero command is exactly 0.0 at once."""
    from boomtool.adapters.verify.back_to_back import STRICT_FLAGS, compile_harness, run_harness

    spec = load_spec(BOOMS / "paper-forwarder-accel.yaml")
    res = export_c(spec, tmp_path, node_values="sampled", max_bytes=3000)
    exe = compile_harness(tmp_path, res.package, tmp_path, STRICT_FLAGS, "harness")
    q = [0.2, 0.9, 1.6, 0.3]
    lines, moving = ["R"], 300
    for k in range(moving + 1500):
        cmd = (0.8, -0.4, 0.3) if k < moving else (0.0, 0.0, 0.0)
        lines.append("M " + " ".join(f"{v:.9g}" for v in (*q, *cmd)) + " 0 0.001")
    out = run_harness(exe, lines)[1:]
    speeds = np.array([[float(v) for v in row[:4]] for row in out])
    assert np.any(speeds[moving - 1] != 0.0)  # it was moving
    stopped = np.flatnonzero(np.all(speeds[moving:] == 0.0, axis=1))
    assert stopped.size and np.all(speeds[moving + stopped[0]:] == 0.0)
    accel = np.array([spec.joints[n].accel_max for n in ("slew", "boom", "jib", "extension")])
    assert np.all(np.abs(np.diff(speeds, axis=0)) <= accel * 0.001 * (1 + 1e-4) + 1e-9)
    still = run_harness(exe, ["S " + " ".join(f"{v:.9g}" for v in q) + " 0 0 0 1 0.001"])
    assert [float(v) for v in still[0][:4]] == [0.0, 0.0, 0.0, 0.0]


@pytest.mark.slow  # an export with its verification in a subprocess under a memory limit (~6 s)
def test_verify_under_an_address_space_limit_says_what_did_not_run(tmp_path):
    """Issue 31: under `ulimit -v` / `prlimit --as=2G` AddressSanitizer cannot reserve its
    shadow memory and every `export --verify` failed; now that check reads "not run" with the
    reason, the others run and decide."""
    import resource
    import subprocess
    import sys

    from .conftest import ROOT

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (2 * 1024**3, 2 * 1024**3))

    done = subprocess.run([sys.executable, "-m", "boomtool.app.cli", "export", str(PAPER),
                           "-o", str(tmp_path / "out"), "--verify", "--json",
                           "--max-table-bytes", "3000", "--node-values", "sampled"],
                          capture_output=True, text=True, preexec_fn=limit, timeout=300,
                          cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads(done.stdout)["verification"]
    assert report["passed"] and len(report["checks"]) >= 4
    assert any("sanitizer" in note and "not run" in note for note in report["not_run"])
