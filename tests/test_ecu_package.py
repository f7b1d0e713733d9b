"""The C package as an integrator gets it (issue 13): conventions and sensor conversions checked
against the truck loader's URDF, fast-math refused, C++ linkage, a reproducible hash, MISRA
required/mandatory findings, calibration through the A2L (addresses from the ELF, values read
back), a calibration edit of the d3 table patched into the compiled binary, and the
division-free int16 lookup."""

from __future__ import annotations

import hashlib
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from boomtool.adapters.export.a2l import UNIT_FACTORS
from boomtool.adapters.export.calibration import calibration_params
from boomtool.adapters.export.package import export_c, export_target
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.verify.back_to_back import (
    STEP_TOL,
    STRICT_FLAGS,
    compile_harness,
    run_harness,
)
from boomtool.core.control import Controller, control_step
from boomtool.core.errors import ExportError
from boomtool.core.kinematics import forward_3d, forward_planar
from boomtool.core.schedule import ScheduleValue
from boomtool.core.simulate import SERIES_COLUMNS, simulate_cycle
from boomtool.core.spec import JOINT_NAMES
from boomtool.core.tables import (
    MAX_SPAN_MM,
    Axis,
    TableTwinSchedule,
    bilinear_lookup,
    fixed_axis,
    law_lookup,
)

from .conftest import BOOMS, PAPER, console_script, require_tool
from .test_urdf import urdf_tip

TRUCK = BOOMS / "truck-loader.yaml"
TRUCK_URDF = BOOMS / "truck-loader.urdf"
SMALL = {"node_values": "sampled", "max_bytes": 3000}
CATEGORIES = Path(__file__).resolve().parent.parent / ".ci" / "misra-c2012-categories.txt"
CC = shutil.which("gcc") or shutil.which("cc")


def _compile(out: Path, sources: list[Path], exe: Path, flags=("-std=c99", "-O1")) -> None:
    done = subprocess.run([CC, *flags, f"-I{out}", *map(str, sources), "-lm", "-o", str(exe)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def _package_sources(out: Path, prefix: str) -> list[Path]:
    return [out / f"{prefix}.c", out / f"{prefix}_data.c"]


# ---------------------------------------------------------------- conventions and safety


@pytest.fixture(scope="module")
def truck(tmp_path_factory):
    out = tmp_path_factory.mktemp("truck")
    spec = load_spec(TRUCK)
    res = export_target(spec, out, a2l=True, spec_bytes=TRUCK.read_bytes(),
                        spec_file=TRUCK.name, **SMALL)
    return spec, res, out


def test_header_states_every_joint_convention_and_offset(truck):
    spec, _res, out = truck
    header = (out / "truck_loader.h").read_text()
    for i, name in enumerate(JOINT_NAMES):
        joint = spec.joints[name]
        assert f"q[{i}] {name} (" in header
        assert f"spec zero offset {joint.zero_offset:.9g}" in header
    # the URDF's boom zero is the horizontal boom: +90 deg, stated in rad and deg
    assert "spec zero offset 1.57079633 rad (90 deg)" in header
    assert "Call period:" in header and "k * T <= 0.2 (T <= 10 ms)" in header
    assert "truck_loader_state_t holds q[4]" in header


def _driver(prefix: str) -> str:
    """stdin: four sensor readings per line; stdout: q, actuator speeds for speed = q, and the
    measurement copy of one control_task call."""
    return f"""#include "{prefix}.h"
#include <stdio.h>
int main(void)
{{
    float reading[4];
    while (scanf("%f %f %f %f", &reading[0], &reading[1], &reading[2], &reading[3]) == 4) {{
        {prefix}_state_t st;
        {prefix}_command_t cmd = {{0.2f, -0.1f, 0.05f, 0U, 0.001f}};
        {prefix}_output_t out;
        float act[4];
        {prefix}_sensor_to_model(reading, &st);
        {prefix}_model_to_actuator(st.q, act);
        {prefix}_control_task(&st, &cmd, NULL, &out);
        printf("%.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %u %u\\n", (double)st.q[0],
               (double)st.q[1], (double)st.q[2], (double)st.q[3], (double)act[0],
               (double)act[3], (double)({prefix}_m_speed[1] - out.speed[1]),
               (double)({prefix}_m_q[2] - st.q[2]), (double){prefix}_m_scale,
               (double){prefix}_m_cmd[1], (unsigned){prefix}_m_flags, (unsigned)out.flags);
    }}
    return 0;
}}
"""


def test_sensor_conversion_matches_the_urdf_kinematics(truck, tmp_path):
    """Raw URDF joint values through the generated sensor_to_model give joint positions whose
    boomtool forward kinematics put the tip where the URDF's own chained transforms do."""
    spec, res, out = truck
    prefix = res.package.prefix
    (tmp_path / "driver.c").write_text(_driver(prefix))
    exe = tmp_path / "driver"
    _compile(out, [tmp_path / "driver.c", *_package_sources(out, prefix)], exe,
             flags=STRICT_FLAGS)
    rng = np.random.default_rng(3)
    offsets = np.array([spec.joints[n].zero_offset for n in JOINT_NAMES])
    lower = np.array([spec.joints[n].lower for n in JOINT_NAMES]) - offsets
    upper = np.array([spec.joints[n].upper for n in JOINT_NAMES]) - offsets
    readings = rng.uniform(lower, upper, (200, 4)).astype(np.float32)
    done = subprocess.run([str(exe)], input="\n".join(" ".join(f"{v:.9g}" for v in row)
                                                      for row in readings) + "\n",
                          capture_output=True, text=True, check=True)
    rows = np.array([[float(v) for v in line.split()] for line in done.stdout.splitlines()])
    assert rows.shape == (200, 12)
    text = TRUCK_URDF.read_text()
    for reading, row in zip(readings.astype(float), rows, strict=True):
        tip, slew_point = urdf_tip(text, list(reading))
        np.testing.assert_allclose(forward_3d(spec.geometry, *row[:4]), tip - slew_point,
                                   atol=2e-5)
    np.testing.assert_allclose(rows[:, 1], readings[:, 1] + math.pi / 2, atol=1e-6)
    np.testing.assert_allclose(rows[:, 4], rows[:, 0], atol=0)  # sign +1: speeds unchanged
    np.testing.assert_allclose(rows[:, 5], rows[:, 3], atol=0)
    assert np.all(rows[:, 6] == 0) and np.all(rows[:, 7] == 0)  # measurement copies
    np.testing.assert_allclose(rows[:, 9], -0.1, atol=1e-7)
    assert np.array_equal(rows[:, 10], rows[:, 11])


def test_reading_signs_are_the_c_sensor_conversion_defaults(tmp_path):
    """The truck loader with every URDF axis reversed (reading_sign -1 on all four joints): the
    generated sensor_to_model, with its default calibration, turns raw URDF joint values into
    positions whose forward kinematics put the tip where the mirrored URDF's transforms do, and
    model_to_actuator turns speeds back into the actuators' (reversed) sense."""
    from .test_urdf_pipeline import MIRRORED, truck_variant

    spec_path = truck_variant(tmp_path, {}, MIRRORED)
    spec = load_spec(spec_path)
    out = tmp_path / "out"
    res = export_target(spec, out, spec_bytes=spec_path.read_bytes(), spec_file=spec_path.name,
                        **SMALL)
    prefix = res.package.prefix
    assert f"{prefix}_sensor_sign[4] = {{ -1.0f, -1.0f, -1.0f, -1.0f }}" in \
        (out / f"{prefix}_data.c").read_text()
    header = (out / f"{prefix}.h").read_text()
    assert "Defaults: sign = the spec's reading sign (-1, -1, -1, -1)" in header
    assert header.count("; spec reading sign -1") == 4
    (tmp_path / "driver.c").write_text(_driver(prefix))
    exe = tmp_path / "driver"
    _compile(out, [tmp_path / "driver.c", *_package_sources(out, prefix)], exe,
             flags=STRICT_FLAGS)
    rng = np.random.default_rng(4)
    joints = [spec.joints[n] for n in JOINT_NAMES]
    ends = np.array([[(j.lower - j.zero_offset) * -1, (j.upper - j.zero_offset) * -1]
                     for j in joints])
    readings = rng.uniform(ends.min(axis=1), ends.max(axis=1), (100, 4)).astype(np.float32)
    done = subprocess.run([str(exe)], input="\n".join(" ".join(f"{v:.9g}" for v in row)
                                                      for row in readings) + "\n",
                          capture_output=True, text=True, check=True)
    rows = np.array([[float(v) for v in line.split()] for line in done.stdout.splitlines()])
    assert rows.shape == (100, 12)
    text = (tmp_path / "truck-loader.urdf").read_text()
    for reading, row in zip(readings.astype(float), rows, strict=True):
        tip, slew_point = urdf_tip(text, list(reading))
        np.testing.assert_allclose(forward_3d(spec.geometry, *row[:4]), tip - slew_point,
                                   atol=2e-5)
    np.testing.assert_allclose(rows[:, 1], -readings[:, 1] + math.pi / 2, atol=1e-6)
    np.testing.assert_allclose(rows[:, 4], -rows[:, 0], atol=0)  # sign -1: speeds reversed
    np.testing.assert_allclose(rows[:, 5], -rows[:, 3], atol=0)


def test_sensor_sign_is_read_from_the_calibration_data(truck, tmp_path):
    spec, res, out = truck
    prefix = res.package.prefix
    data = (out / f"{prefix}_data.c").read_text()
    edited = data.replace(f"{prefix}_sensor_sign[4] = {{ 1.0f, 1.0f, 1.0f, 1.0f }}",
                          f"{prefix}_sensor_sign[4] = {{ 1.0f, 1.0f, -1.0f, 1.0f }}")
    assert edited != data
    (tmp_path / f"{prefix}_data.c").write_text(edited)
    (tmp_path / "driver.c").write_text(_driver(prefix))
    exe = tmp_path / "driver"
    _compile(out, [tmp_path / "driver.c", out / f"{prefix}.c", tmp_path / f"{prefix}_data.c"],
             exe)
    done = subprocess.run([str(exe)], input="0.1 -0.2 0.5 0.3\n", capture_output=True,
                          text=True, check=True)
    q = [float(v) for v in done.stdout.split()[:4]]
    assert q[2] == pytest.approx(-0.5 + spec.joints["jib"].zero_offset, abs=1e-7)
    assert q[1] == pytest.approx(-0.2 + math.pi / 2, abs=1e-6)


def test_fast_math_is_refused_and_cxx_links(truck, tmp_path):
    _spec, res, out = truck
    prefix = res.package.prefix
    for flag in ("-ffast-math", "-ffinite-math-only"):
        done = subprocess.run([CC, "-std=c99", flag, f"-I{out}", "-c", str(out / f"{prefix}.c"),
                               "-o", str(tmp_path / "x.o")], capture_output=True, text=True)
        assert done.returncode != 0
        assert "removes the NaN guards" in done.stderr
    gxx = require_tool("g++", "g++")  # the extern "C" check
    objs = []
    for src in _package_sources(out, prefix):
        obj = tmp_path / (src.stem + ".o")
        _compile(out, [src], obj, flags=("-std=c99", "-O1", "-c"))
        objs.append(obj)
    (tmp_path / "main.cpp").write_text(
        f'#include "{prefix}.h"\nint main() {{ {prefix}_state_t s = {{{{0.0f, 1.0f, 1.0f, 0.5f}}}};'
        f" {prefix}_command_t c = {{0.1f, 0.0f, 0.0f, 0U, 0.001f}}; {prefix}_output_t o;"
        f" {prefix}_memory_t m; {prefix}_memory_init(&m);"
        f" {prefix}_control_step(&s, &c, &m, &o); return o.scale >= 0.0f ? 0 : 1; }}\n")
    done = subprocess.run([gxx, f"-I{out}", str(tmp_path / "main.cpp"), *map(str, objs), "-lm",
                           "-o", str(tmp_path / "cxx")], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert subprocess.run([str(tmp_path / "cxx")]).returncode == 0


def test_hash_is_sha256sum_of_the_spec_file(tmp_path):
    from click.testing import CliRunner

    from boomtool.app.cli import cli

    spec_file = tmp_path / "my boom.yaml"
    spec_file.write_bytes(PAPER.read_bytes() + b"# a comment changes the hash\n")
    done = CliRunner().invoke(cli, ["export", str(spec_file), "-o", str(tmp_path / "out"),
                                    "--max-table-bytes", "1000", "--node-values", "sampled",
                                    "--a2l"])
    assert done.exit_code == 0, done.output
    expected = hashlib.sha256(spec_file.read_bytes()).hexdigest()
    assert expected != hashlib.sha256(PAPER.read_bytes()).hexdigest()
    sha256sum = shutil.which("sha256sum")
    if sha256sum:  # coreutils: the documented command gives the same digest
        assert subprocess.run([sha256sum, str(spec_file)], capture_output=True,
                              text=True).stdout.split()[0] == expected
    for path in (tmp_path / "out").iterdir():
        if path.is_file() and path.name != ".boomtool-manifest.json":  # boomtool's own record
            text = path.read_text()
            assert f"Spec SHA-256: {expected}" in text, path.name
            assert "= sha256sum my boom.yaml (the spec file's bytes)" in text, path.name


# ---------------------------------------------------------------- MISRA


def _categories() -> dict[str, str]:
    out = {}
    for line in CATEGORIES.read_text().splitlines():
        if line and not line.startswith("#"):
            rule, category = line.split()
            out[rule] = category
    return out


@pytest.mark.slow  # cppcheck's MISRA addon: ~3.5 s of the test per case plus cppcheck's own CPU
@pytest.mark.parametrize("storage,pow2", [("float32", False), ("int16", False), ("int16", True)])
def test_misra_no_required_or_mandatory_findings(tmp_path, storage, pow2):
    cppcheck = require_tool("cppcheck", "cppcheck")
    spec = load_spec(PAPER)
    res = export_c(spec, tmp_path, storage=storage, pow2_spacing=pow2, **SMALL)
    done = subprocess.run([cppcheck, "--addon=misra", "--std=c99", "--quiet",
                           *sorted(str(p) for p in tmp_path.glob("*.c"))],
                          capture_output=True, text=True, timeout=300)
    rules = re.findall(r"misra-c2012-([0-9.]+)", done.stdout + done.stderr)
    categories = _categories()
    assert len(categories) >= 143
    counted = [categories.get(rule, "Required") for rule in rules]
    assert rules, "no findings at all: is the misra addon running?"  # advisory ones exist
    bad = sorted({r for r, c in zip(rules, counted, strict=True) if c != "Advisory"})
    assert bad == [], f"required/mandatory MISRA findings in {res.package.prefix}: {bad}"


# ---------------------------------------------------------------- calibration (A2L)


def _section(elf: Path, name: str, tmp: Path) -> tuple[int, bytes]:
    """(address, bytes) of an ELF section, by binutils."""
    heads = subprocess.run(["objdump", "-h", str(elf)], capture_output=True, text=True,
                           check=True).stdout
    m = re.search(rf"^\s*\d+\s+{re.escape(name)}\s+([0-9a-f]+)\s+([0-9a-f]+)", heads, re.M)
    assert m, heads
    blob = tmp / "section.bin"
    subprocess.run(["objcopy", "-O", "binary", f"--only-section={name}", str(elf), str(blob)],
                   check=True)
    return int(m.group(2), 16), blob.read_bytes()


@pytest.mark.slow  # compiles an object file and reads it back with objcopy (~3 s)
def test_a2l_constants_read_back_from_the_elf(truck, tmp_path):
    """Compile the package with debug info, let a2ltool fill in every address from the ELF,
    then read each CHARACTERISTIC's value at its address in the ELF's read-only data, convert
    it with its COMPU_METHOD and compare with the spec; MEASUREMENTs and the EPK likewise."""
    import pya2l
    import pya2l.model as model
    from pya2l.api.inspect import Characteristic, Measurement

    spec, res, out = truck
    prefix = res.package.prefix
    a2ltool = console_script("a2ltool")
    check = subprocess.run([a2ltool, "--check", "--strict", str(out / f"{prefix}.a2l")],
                           capture_output=True, text=True)
    assert check.returncode == 0, check.stdout + check.stderr
    elf = tmp_path / "boom.elf"
    _compile(out, [out / "verify" / "harness.c", *_package_sources(out, prefix)], elf,
             flags=("-std=c99", "-O0", "-g"))
    updated = tmp_path / "updated.a2l"
    done = subprocess.run([a2ltool, "--elffile", str(elf), "--update", "ADDRESSES", "--output",
                           str(updated), str(out / f"{prefix}.a2l")], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    base, rodata = _section(elf, ".rodata", tmp_path)
    session = pya2l.import_a2l(str(updated), in_memory=True, progress_bar=False,
                               loglevel="ERROR")
    model_flow = res.package.context["cal_params"]
    assert [c.name for c in model_flow] == [c.name for c in calibration_params(
        spec, spec.hydraulics.pump_flow)]
    checked = 0
    for param in model_flow:
        for k in range(param.count):
            suffix = f"_{param.element_names[k]}" if param.element_names[k] else ""
            ch = Characteristic(session, f"{prefix}_{param.name}{suffix}")
            assert ch.type == "VALUE" and ch.address != 0
            raw = np.frombuffer(rodata, dtype="<f4", count=1, offset=ch.address - base)[0]
            coeffs = ch.compuMethod.coeffs
            physical = (coeffs.f * float(raw) - coeffs.c) / coeffs.b
            expected = param.values[k] / UNIT_FACTORS.get(param.units[k], 1.0)
            assert physical == pytest.approx(expected, rel=1e-6, abs=1e-9), ch.name
            assert ch.lowerLimit <= physical <= ch.upperLimit, ch.name
            checked += 1
    # 11 per-joint arrays; the gain, the share, the joystick dead band and expo, the pump flow
    assert checked == 4 * 11 + 5
    for curve in res.package.context["cal_curves"]:
        for k, joint in enumerate(JOINT_NAMES):
            ch = Characteristic(session, f"{prefix}_{curve.name}_{joint}")
            assert ch.type == "CURVE" and ch.address != 0
            raw = np.frombuffer(rodata, dtype="<f4", count=len(curve.rows[k]),
                                offset=ch.address - base)
            np.testing.assert_allclose(raw, curve.rows[k], rtol=1e-7)
            (axis,) = ch.axisDescriptions
            assert axis.fixAxisParDist.numberapo == len(curve.rows[k])
    speed = Characteristic(session, f"{prefix}_speed_pos_boom")
    assert speed.compuMethod.unit == "deg/s"
    assert speed.lowerLimit == 0.0
    names = {m.name for m in session.query(model.Measurement).all()}
    for var in ("q_slew", "q_extension", "cmd_r_dot", "speed_jib", "scale", "d3_schedule",
                "saturated", "blocked", "flags", "singular"):
        assert f"{prefix}_m_{var}" in names
        assert Measurement(session, f"{prefix}_m_{var}").ecuAddress != 0
    assert Measurement(session, f"{prefix}_m_singular").bitMask == 4
    epk = session.query(model.ModPar).first().epk.identifier
    assert epk == res.package.context["epk"]
    for table in ("d3_dr", "d3_dz"):
        assert Characteristic(session, f"{prefix}_{table}_table").readOnly
    assert not Characteristic(session, f"{prefix}_d3_table").readOnly


# ---------------------------------------------------------------- a calibration edit


def _edited(d3: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """A calibration edit: every node remapped within the clip range (squares the normalised
    extension, so the shape, not only the level, changes)."""
    u = np.clip((d3 - lo) / (hi - lo), 0.0, 1.0)
    return lo + (hi - lo) * u**2


class _AnalyticGradientTwin:
    """d3 from the (edited) d3 table but the gradient from the gradient tables: what the law
    did before issue 13, for comparison."""

    def __init__(self, tables):
        import dataclasses

        self.tables = tables
        # the scalar path: each table's bilinear value by the table twin's scalar lookup (the
        # float64 bilinear_lookup's operations; the gradient tables unclipped)
        free = (-math.inf, math.inf)
        self._lookups = [TableTwinSchedule(tables)] + [
            TableTwinSchedule(dataclasses.replace(tables, d3=t, d3_range=free))
            for t in (tables.d3_dr, tables.d3_dz)]

    def evaluate_scalar(self, r, z):
        d3, f, g = (lookup.evaluate_scalar(r, z)[0] for lookup in self._lookups)
        return d3, f, g

    def evaluate(self, r, z):
        d3, f, g, _ = bilinear_lookup(self.tables, np.asarray(r, float), np.asarray(z, float),
                                      dtype=np.float64)
        return ScheduleValue(d3, f, g)


@pytest.mark.slow
def test_calibration_edit_of_the_d3_table_keeps_the_law_consistent(tmp_path):
    """Compile the harness, overwrite the d3 table's bytes in the executable with an edited
    table (as a calibration tool writes memory), and run the C step along a cycle simulated
    in Python on the edited table: C and Python agree, and d3 keeps tracking the edited
    schedule, which it does not when the gradient comes from the (now stale) gradient tables."""
    import dataclasses

    spec = load_spec(PAPER)
    res = export_c(spec, tmp_path, node_values="sampled", max_bytes=8000)
    pkg, t = res.package, res.package.tables
    lo, hi = t.d3_clip
    edited = dataclasses.replace(t, d3=_edited(t.d3, lo, hi))
    exe = compile_harness(tmp_path, pkg, tmp_path, STRICT_FLAGS, "harness")
    blob = exe.read_bytes()
    old, new = t.d3.astype("<f4").tobytes(), edited.d3.astype("<f4").tobytes()
    assert blob.count(old) == 1
    exe.write_bytes(blob.replace(old, new))
    cycle = spec.cycles[0]
    rng = np.random.default_rng(0)  # the analytic twin's scalar path is its vector path
    analytic = _AnalyticGradientTwin(edited)
    for r, z in zip(rng.uniform(t.r.start - 0.5, t.r.stop + 0.5, 200),
                    rng.uniform(t.z.start - 0.5, t.z.stop + 0.5, 200), strict=True):
        want = analytic.evaluate(np.array([r]), np.array([z]))
        assert analytic.evaluate_scalar(r, z) == (want.d3[0], want.d3_dr[0], want.d3_dz[0])
    cols = {n: SERIES_COLUMNS.index(n) for n in SERIES_COLUMNS}
    tracking = {}
    for name, twin in (("law", TableTwinSchedule(edited)),
                       ("analytic", _AnalyticGradientTwin(edited))):
        # slow enough that no joint saturates: the lag then measures the law's consistency
        run = simulate_cycle(spec, cycle, "exact", speed=0.1, schedule=twin)
        series = run.series
        steady = series[:, cols["t_s"]] > 1.0  # after the initial pull-in
        # 99th percentile: both runs share a few-ms spike where the path turns a corner
        tracking[name] = float(np.percentile(np.abs(series[steady, cols["d3_m"]]
                                                    - series[steady, cols["d3_schedule_m"]]), 99))
        if name == "law":
            law_series = series
    assert tracking["law"] < 1e-4 and tracking["law"] < 0.1 * tracking["analytic"], tracking
    ctrl = Controller.from_spec(spec, TableTwinSchedule(edited), "exact")
    lines, expected = [], []
    for row in law_series[::20]:
        q = tuple(float(np.float32(v)) for v in row[cols["theta_slew_rad"]:cols["d3_m"] + 1])
        c = tuple(float(np.float32(v)) for v in row[cols["cmd_r_dot_m_per_s"]:
                                                     cols["cmd_slew_rate_rad_per_s"] + 1])
        couple = int(row[cols["cmd_couple_slew"]])
        lines.append("S " + " ".join(f"{v:.9g}" for v in (*q, *c)) + f" {couple} {ctrl.dt:.9g}")
        step = control_step(ctrl, q, *c, couple_slew=bool(couple))
        expected.append((*step.joint_speed, step.d3_schedule))
    got = np.array([[float(v) for v in row[:6]] for row in run_harness(exe, lines)])
    exp = np.array(expected)
    limits = np.array([max(spec.joints[n].speed_pos, spec.joints[n].speed_neg)
                       for n in JOINT_NAMES])
    assert np.max(np.abs(got[:, :4] - exp[:, :4]) / limits) < STEP_TOL
    np.testing.assert_allclose(got[:, 5], exp[:, 4], atol=1e-5)  # the edited set-point
    # and the unedited binary's set-point differs: the edit took effect
    r, z = forward_planar(spec.geometry, law_series[::20, cols["theta_boom_rad"]],
                          law_series[::20, cols["theta_jib_rad"]], law_series[::20, cols["d3_m"]])
    assert np.max(np.abs(bilinear_lookup(t, r, z)[0] - got[:, 5])) > 0.05


def test_law_gradient_is_the_gradient_of_the_interpolated_d3(paper_spec):
    from boomtool.adapters.export.c_code import ExportOptions, build_tables

    t = build_tables(paper_spec, ExportOptions(max_bytes=3000, node_values="sampled"))
    rng = np.random.default_rng(0)
    r = rng.uniform(t.r.start, t.r.stop, 500)
    z = rng.uniform(t.z.start, t.z.stop, 500)
    h = 1e-6
    d3, f, g, _ = law_lookup(t, r, z, dtype=np.float64)
    fd_r = (law_lookup(t, r + h, z, np.float64)[0] - law_lookup(t, r - h, z, np.float64)[0]) / 2 / h
    fd_z = (law_lookup(t, r, z + h, np.float64)[0] - law_lookup(t, r, z - h, np.float64)[0]) / 2 / h
    # away from cell edges (where the bilinear surface has a kink) the derivatives agree
    tr = (r - t.r.start) / t.r.step
    tz = (z - t.z.start) / t.z.step
    inner = ((np.abs(tr - np.round(tr)) > 1e-3) & (np.abs(tz - np.round(tz)) > 1e-3)
             & (d3 > t.d3_clip[0]) & (d3 < t.d3_clip[1]))
    assert inner.sum() > 100  # many points lie on the plateaus (clipped: gradient 0)
    np.testing.assert_allclose(f[inner], fd_r[inner], atol=1e-6)
    np.testing.assert_allclose(g[inner], fd_z[inner], atol=1e-6)


# ---------------------------------------------------------------- int16 without division


def _code_without_comments(text: str) -> str:
    return re.sub(r"/\*.*?\*/", "", text, flags=re.S)


@pytest.mark.slow  # an int16 export with verification per boom (3-6 s); fast: test_fixed_step
@pytest.mark.parametrize("path", [PAPER, TRUCK], ids=lambda p: p.name)
def test_int16_pow2_spacing_verifies_and_has_no_division(path, tmp_path):
    spec = load_spec(path)
    res = export_c(spec, tmp_path, storage="int16", pow2_spacing=True, verify=True,
                   node_values="sampled")
    assert res.verification.passed, res.text()
    t = res.package.tables
    for axis in (t.r, t.z):
        mm = round(axis.step * 1000)
        assert mm & (mm - 1) == 0
    code = _code_without_comments(res.package.files[f"{res.package.prefix}.c"])
    assert "/" not in code and "%" not in code
    assert ">> " in code


def test_int16_default_spacing_has_no_division(paper_spec):
    from boomtool.adapters.export.c_code import ExportOptions, build_c_package

    pkg = build_c_package(paper_spec, ExportOptions(storage="int16", max_bytes=3000,
                                                    node_values="sampled"))
    code = _code_without_comments(pkg.files[f"{pkg.prefix}.c"])
    assert "/" not in code and "%" not in code


@settings(max_examples=60, deadline=None)
@given(step=st.integers(1, 20000), count=st.integers(4, 400))
@example(step=815, count=65)  # found by hypothesis: a plain multiply-shift cannot be exact
def test_multiply_shift_index_is_exact_or_refused(step, count):
    axis = Axis(-1.234, step / 1000.0, count)
    span = step * (count - 1)
    if span > MAX_SPAN_MM:
        with pytest.raises(ExportError, match=r"65\.535 m"):
            fixed_axis(axis, "r")
        return
    fa = fixed_axis(axis, "r")
    u = np.arange(span + 1)
    i, w = fa.index_weight(u)
    expect_i = np.minimum(u // step, count - 2)
    assert np.array_equal(i, expect_i)
    exact_w = (u - expect_i * step) * 32768.0 / step
    assert np.max(np.abs(w - exact_w)) <= 1.0
    assert np.all((w >= 0) & (w <= 32768))


def test_pow2_spacing_needs_int16(paper_spec, tmp_path):
    with pytest.raises(ExportError, match="--fixed int16"):
        export_c(paper_spec, tmp_path, pow2_spacing=True, **SMALL)


# ---------------------------------------------------------------- valve layer


def test_valve_model_directions_dead_band_and_rated_flow():
    from boomtool.core.hydraulics import joint_displacement
    from boomtool.core.valves import (
        DEAD_BAND_MA,
        FULL_FLOW_MA,
        MIN_FRACTION,
        ValveModel,
        valve_commands,
    )

    spec = load_spec(TRUCK)
    model = ValveModel.from_spec(spec)
    assert ValveModel.from_spec(load_spec(PAPER)) is None  # no hydraulics section
    q = np.array([0.0, 1.2, 1.5, 0.8])
    limits = np.array([[spec.joints[n].speed_pos, spec.joints[n].speed_neg] for n in JOINT_NAMES])
    for i in range(4):
        speeds = np.zeros((5, 4))
        rated_here = valve_commands(spec, model, q, np.eye(4)[i] * limits[i, 0]).fraction[i]
        start = 1.001 * MIN_FRACTION / rated_here * limits[i, 0]  # just above closed
        speeds = np.zeros((6, 4))
        speeds[:, i] = [0.0, 1e-9, 0.5 * limits[i, 0], -0.5 * limits[i, 1], -10.0, start]
        out = valve_commands(spec, model, np.tile(q, (6, 1)), speeds)
        cmd = out.command_ma[:, i]
        assert cmd[0] == 0.0 and cmd[1] == 0.0  # tiny speeds keep the valve closed
        assert cmd[5] == pytest.approx(DEAD_BAND_MA, rel=0.01)  # oil starts: the dead band
        assert DEAD_BAND_MA < cmd[2] < FULL_FLOW_MA
        assert -FULL_FLOW_MA < cmd[3] < -DEAD_BAND_MA
        assert cmd[4] == -FULL_FLOW_MA  # beyond the rated flow: clipped
        np.testing.assert_array_equal(np.delete(out.command_ma, i, axis=1), 0.0)
    # at the position of the largest displacement, the speed limit needs the rated flow
    for i, name in enumerate(JOINT_NAMES):
        j = spec.joints[name]
        grid = np.zeros((401, 4))
        grid[:, i] = np.linspace(j.lower, j.upper, 401)
        pos, _ = joint_displacement(spec, grid)
        best = grid[int(np.argmax(pos[:, i]))]
        speed = np.zeros(4)
        speed[i] = j.speed_pos
        out = valve_commands(spec, model, best, speed)
        assert out.command_ma[i] == pytest.approx(FULL_FLOW_MA, rel=1e-9)
        assert out.flow[i] == pytest.approx(model.rated_pos[i], rel=1e-12)


def test_valve_command_c_matches_python(truck, tmp_path):
    from boomtool.core.valves import ValveModel, valve_commands

    spec, res, out = truck
    prefix = res.package.prefix
    (tmp_path / "valves.c").write_text(f"""#include "{prefix}.h"
#include <stdio.h>
int main(void)
{{
    float q[4];
    float v[4];
    float c[4];
    while (scanf("%f %f %f %f %f %f %f %f", &q[0], &q[1], &q[2], &q[3], &v[0], &v[1], &v[2],
                 &v[3]) == 8) {{
        {prefix}_valve_command(q, v, c);
        printf("%.9g %.9g %.9g %.9g\\n", (double)c[0], (double)c[1], (double)c[2], (double)c[3]);
    }}
    return 0;
}}
""")
    exe = tmp_path / "valves"
    _compile(out, [tmp_path / "valves.c", *_package_sources(out, prefix)], exe,
             flags=STRICT_FLAGS)
    rng = np.random.default_rng(11)
    lower = np.array([spec.joints[n].lower for n in JOINT_NAMES])
    upper = np.array([spec.joints[n].upper for n in JOINT_NAMES])
    limit = np.array([max(spec.joints[n].speed_pos, spec.joints[n].speed_neg)
                      for n in JOINT_NAMES])
    q = rng.uniform(lower, upper, (3000, 4)).astype(np.float32)
    v = (rng.uniform(-1.3, 1.3, (3000, 4)) * limit).astype(np.float32)
    v[::7, 2] = 0.0
    v[5::11, 1] = np.nan
    text = "\n".join(" ".join(f"{x:.9g}" for x in (*a, *b)) for a, b in zip(q, v, strict=True))
    done = subprocess.run([str(exe)], input=text + "\n", capture_output=True, text=True,
                          check=True)
    got = np.array([[float(x) for x in line.split()] for line in done.stdout.splitlines()])
    expected = valve_commands(spec, ValveModel.from_spec(spec), q.astype(float),
                              np.nan_to_num(v.astype(float), nan=0.0)).command_ma
    assert got.shape == expected.shape
    assert np.max(np.abs(got - expected)) < 0.05  # mA (float32 against float64)
    assert np.all(got[5::11, 1] == 0.0)  # NaN speed: no command
    assert np.count_nonzero(got) > 0.8 * got.size


def test_editing_the_urdf_a_spec_names_changes_the_package_hash(tmp_path):
    """Issue 29: the hash covers every input (the YAML and the URDF it names), each listed
    with its own hash in the header and the summary; `sha256sum yaml urdf | sha256sum`."""
    import json

    from click.testing import CliRunner

    from boomtool.app.cli import cli

    for name in ("truck-loader.yaml", "truck-loader.urdf"):
        shutil.copy(BOOMS / name, tmp_path / name)
    spec_file, urdf_file = tmp_path / "truck-loader.yaml", tmp_path / "truck-loader.urdf"

    def export(out: str) -> dict:
        done = CliRunner().invoke(cli, ["export", str(spec_file), "-o", str(tmp_path / out),
                                        "--max-table-bytes", "3000", "--node-values",
                                        "sampled", "--json"])
        assert done.exit_code == 0, done.output
        return json.loads(done.output)

    before = export("a")
    text = urdf_file.read_text()
    jib = '<origin xyz="3.0 0 0" rpy="0 0 0"/>'  # the jib: 3.0 m to the extension's joint
    assert text.count(jib) == 1
    urdf_file.write_text(text.replace(jib, '<origin xyz="3.2 0 0" rpy="0 0 0"/>'))
    after = export("b")
    assert before["spec_sha256"] != after["spec_sha256"]
    files = [(i["file"], i["sha256"]) for i in after["inputs"]]
    assert [f for f, _ in files] == ["truck-loader.yaml", "truck-loader.urdf"]
    assert files[0][1] == hashlib.sha256(spec_file.read_bytes()).hexdigest()  # unchanged
    assert files[1][1] == hashlib.sha256(urdf_file.read_bytes()).hexdigest()
    assert before["inputs"][0] == after["inputs"][0]
    listing = "".join(f"{sha}  {name}\n" for name, sha in files)
    assert after["spec_sha256"] == hashlib.sha256(listing.encode()).hexdigest()
    header = (tmp_path / "b" / "truck_loader.h").read_text()
    assert f"Spec SHA-256: {after['spec_sha256']}" in header
    assert f"{files[1][1]}  truck-loader.urdf" in header
    sha256sum = shutil.which("sha256sum")
    if sha256sum:  # coreutils: the documented pipeline gives the same digest
        listed = subprocess.run([sha256sum, "truck-loader.yaml", "truck-loader.urdf"],
                                cwd=tmp_path, capture_output=True, text=True).stdout
        assert listed == listing


@pytest.mark.slow  # compiles and links the package, reads the ELF (~3 s)
def test_a2l_link_fills_every_address_the_epk_and_the_segments_from_the_elf(truck, tmp_path):
    """Issue 29: after a2ltool --update the EPK and the memory segments stayed 0x0. `boomtool
    a2l-link` fills every object's address (the same as a2ltool's), ADDR_EPK (where the ELF
    holds the EPK string) and the calibration and RAM segments (covering every object)."""
    from click.testing import CliRunner

    from boomtool.adapters.export.a2l_link import elf_symbols
    from boomtool.app.cli import cli

    _spec, res, out = truck
    prefix = res.package.prefix
    elf = tmp_path / "boom.elf"
    _compile(out, [out / "verify" / "harness.c", *_package_sources(out, prefix)], elf,
             flags=("-std=c99", "-O0", "-g"))
    linked = tmp_path / "linked.a2l"
    done = CliRunner().invoke(cli, ["a2l-link", str(out / f"{prefix}.a2l"), "--elf", str(elf),
                                    "-o", str(linked)])
    assert done.exit_code == 0, done.output
    text = linked.read_text()
    assert not re.search(r"\b(MAP|VALUE|CURVE|ECU_ADDRESS|ADDR_EPK) 0x0\b", text)
    symbols = elf_symbols(elf)
    epk_at = int(re.search(r"ADDR_EPK 0x([0-9A-F]+)", text).group(1), 16)
    assert epk_at == symbols[f"{prefix}_epk"][0]
    base, rodata = _section(elf, ".rodata", tmp_path)
    epk = re.search(r'EPK "([^"]+)"', text).group(1)
    assert rodata[epk_at - base:epk_at - base + len(epk)].decode() == epk
    cal = re.search(r"DATA FLASH INTERN 0x([0-9A-F]+) (\d+)", text)
    ram = re.search(r"VARIABLES RAM INTERN 0x([0-9A-F]+) (\d+)", text)
    cal_lo, cal_size = int(cal.group(1), 16), int(cal.group(2))
    ram_lo, ram_size = int(ram.group(1), 16), int(ram.group(2))
    for kind, address in re.findall(r"\b(MAP|VALUE|CURVE|ECU_ADDRESS) 0x([0-9A-F]+)", text):
        at = int(address, 16)
        lo, size = (ram_lo, ram_size) if kind == "ECU_ADDRESS" else (cal_lo, cal_size)
        assert lo <= at < lo + size, (kind, address)
    # the objects' addresses are those a2ltool reads from the ELF's debug information
    a2ltool = console_script("a2ltool")
    theirs = tmp_path / "theirs.a2l"
    subprocess.run([a2ltool, "--elffile", str(elf), "--update", "ADDRESSES", "--output",
                    str(theirs), str(out / f"{prefix}.a2l")], check=True, capture_output=True)
    ours = re.findall(r"\b(?:MAP|VALUE|CURVE|ECU_ADDRESS) (0x[0-9A-Fa-f]+)", text)
    others = re.findall(r"\b(?:MAP|VALUE|CURVE|ECU_ADDRESS) (0x[0-9A-Fa-f]+)",
                        theirs.read_text())
    assert [int(a, 16) for a in ours] == [int(a, 16) for a in others]
    check = subprocess.run([a2ltool, "--check", "--strict", str(linked)], capture_output=True,
                           text=True)
    assert check.returncode == 0, check.stdout + check.stderr
    # without binutils' nm it refuses, and writes nothing
    stripped = CliRunner().invoke(cli, ["a2l-link", str(out / f"{prefix}.a2l"), "--elf",
                                        str(elf), "-o", str(tmp_path / "x.a2l")],
                                  env={"PATH": ""})
    assert stripped.exit_code != 0 and not (tmp_path / "x.a2l").exists()
