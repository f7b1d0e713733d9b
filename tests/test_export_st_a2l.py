"""Structured Text and A2L exports: parsed by real parsers (blark for ST, pya2ldb and
``a2ltool --check --strict`` for A2L), table literals equal to the C tables' float32 values,
the ST lookup executed by a small evaluator against the numpy twin, the A2L storage order
proven on a non-square table, determinism and hostile names."""

from __future__ import annotations

import dataclasses
import importlib
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from boomtool.adapters.export import c_code
from boomtool.adapters.export.a2l import a2l_for_c, a2l_for_st, render_a2l
from boomtool.adapters.export.c_code import ExportOptions, build_c_package
from boomtool.adapters.export.st import build_st_package, render_st, st_comment_text
from boomtool.adapters.io.mapping import spec_from_mapping
from boomtool.app.cli import cli
from boomtool.core.tables import (
    FLAG_CLIPPED,
    FLAG_NAN,
    TABLE_NAMES,
    Axis,
    ScheduleTables,
    bilinear_lookup,
)

from .conftest import console_script

ROOT = Path(__file__).resolve().parent.parent
FORWARDER = ROOT / "booms" / "paper-forwarder.yaml"
SMALL = ExportOptions(max_bytes=256)  # a 4 x 5 grid: quick to parse
pytestmark = pytest.mark.usefixtures("st_parse_cache")
HOSTILE_NAMES = ['x*) END_FUNCTION_BLOCK (*', 'q"uote\'s \\ back\nnew */ line /* (* *) //',
                 "(*)(**)**)", "end_if"]


@pytest.fixture(scope="module")
def spec():
    return spec_from_mapping(yaml.safe_load(FORWARDER.read_text()), "p")


@pytest.fixture(scope="module")
def small_st(spec):
    return build_st_package(spec, SMALL)


@pytest.fixture(scope="module")
def small_c(spec):
    return build_c_package(spec, SMALL)


def _renamed(spec, name: str):
    return dataclasses.replace(spec, metadata=dataclasses.replace(spec.metadata, name=name))


def _st_text(pkg) -> str:
    (text,) = pkg.files.values()
    return text


def _st_arrays(text: str) -> dict[str, np.ndarray]:
    """The REAL table constants (``*_TABLE``) of an ST text, as float32."""
    out = {}
    for m in re.finditer(r"(\w+_TABLE) : ARRAY\[0\.\.(\d+)\] OF REAL := \[(.*?)\];", text, re.S):
        values = np.array([np.float32(v) for v in m.group(3).replace("\n", " ").split(",")],
                          dtype=np.float32)
        assert values.size == int(m.group(2)) + 1
        out[m.group(1)] = values
    return out


def _c_arrays(pkg) -> dict[str, np.ndarray]:
    """The table initialisers of the C data file, as float32 (float) or int16 (fixed)."""
    text = pkg.files[f"{pkg.prefix}_data.c"]
    out = {}
    for name in TABLE_NAMES:
        m = re.search(rf"{pkg.prefix}_{name}_table\[\w+\] = \{{(.*?)\}};", text, re.S)
        items = [v.strip() for v in m.group(1).split(",")]
        if pkg.fixed is None:
            out[name] = np.array([np.float32(v.rstrip("f")) for v in items], dtype=np.float32)
        else:
            out[name] = np.array([int(v) for v in items], dtype=np.int16)
    return out


def _bits(values: np.ndarray) -> np.ndarray:
    return np.asarray(values, dtype=np.float32).view(np.uint32)


# ---------------------------------------------------------------- Structured Text


# blark's parse of a whole exported text (lookup and step):
# test_export_st_step.py::test_skeleton_parse_is_blarks_parse_of_the_whole_text


def test_st_tables_equal_c_float32_exactly(small_st, small_c):
    st = _st_arrays(_st_text(small_st))
    c = _c_arrays(small_c)
    assert sorted(st) == sorted(f"{n.upper()}_TABLE" for n in TABLE_NAMES)
    for name in TABLE_NAMES:
        expected = small_st.tables.table(name).astype(np.float32).ravel()  # r-major
        np.testing.assert_array_equal(_bits(st[f"{name.upper()}_TABLE"]), _bits(expected))
        np.testing.assert_array_equal(_bits(st[f"{name.upper()}_TABLE"]), _bits(c[name]))


def _st_evaluator(pkg):
    """A Python function (r, z) -> outputs that runs the lookup function block through blark's
    parse tree (boomtool.adapters.verify.st_eval: REAL as numpy float32, the same binary32
    arithmetic). Only the lookup's text is parsed (the step's is much longer:
    test_export_st_step.py)."""
    from boomtool.adapters.verify.st_eval import load_st

    text = render_st(pkg.tables, pkg.prefix, "boom", "0" * 64)
    fb = load_st(text, prefix=pkg.prefix).new(pkg.fb_name)

    def run(r, z):
        fb.v_r, fb.v_z = np.float32(r), np.float32(z)
        fb()
        return fb.v_d3, fb.v_d3_dr, fb.v_d3_dz, fb.v_flags, fb.v_nan_input, fb.v_clipped

    return run


def test_st_lookup_matches_numpy_twin_bit_for_bit(small_st):
    fb = _st_evaluator(small_st)
    t = small_st.tables
    rng = np.random.default_rng(5)
    r = list(rng.uniform(t.r.start - 1, t.r.stop + 1, 400))
    z = list(rng.uniform(t.z.start - 1, t.z.stop + 1, 400))
    edges_r = [t.r.start, t.r.stop, t.r.start + t.r.step, np.nan, np.inf, -np.inf, -1e30, 1e30]
    edges_z = [t.z.start, t.z.stop, np.nan, t.z.stop, -np.inf, np.inf, 1e30, np.nan]
    for er in edges_r:
        for ez in edges_z:
            r.append(er)
            z.append(ez)
    r32, z32 = np.array(r, dtype=np.float32), np.array(z, dtype=np.float32)
    d3, f, g, flags = bilinear_lookup(t, r32, z32, dtype=np.float32)
    with np.errstate(all="ignore"):
        for i in range(r32.size):
            out = fb(r32[i], z32[i])
            assert _bits(out[:3]).tolist() == _bits([d3[i], f[i], g[i]]).tolist(), (r[i], z[i])
            assert out[3] == flags[i]
            assert out[4] == bool(flags[i] & FLAG_NAN)
            assert out[5] == bool(flags[i] & FLAG_CLIPPED)
    corner_d3 = np.clip(np.float32(t.d3[0, 0]), *(np.float32(v) for v in t.d3_clip))
    assert fb(np.float32(np.nan), np.float32(np.nan))[:4] == (
        corner_d3, np.float32(t.d3_dr[0, 0]), np.float32(t.d3_dz[0, 0]), FLAG_NAN)


def test_st_refuses_int16(spec, tmp_path):
    from boomtool.adapters.export.package import export_target
    from boomtool.core.errors import ExportError

    with pytest.raises(ExportError, match="float32"):
        build_st_package(spec, ExportOptions(max_bytes=256, storage="int16"))
    with pytest.raises(ExportError, match="--fixed int16"):
        export_target(spec, tmp_path, target="st", storage="int16", max_bytes=256)


@pytest.mark.slow  # blark parses the first name's text itself (~3.5 s); fast: the C's names
@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_st_hostile_names_give_valid_files(small_st, name):
    """The first name parsed by blark itself; the others through the lookup's skeleton
    (st_eval.parse_text: the comments found by blark's own scanner in the text itself, each
    replaced; one parse for all of them and the lookup tests')."""
    from boomtool.adapters.verify.st_eval import parse_text

    text = render_st(small_st.tables, "x_end_function_block", name, "0" * 64)
    result = parse_text(text, "x_end_function_block", direct=name == HOSTILE_NAMES[1])
    assert result.exception is None, result.exception
    assert len(list(result.tree.find_data("function_block_type_declaration"))) == 1
    assert st_comment_text(name) in text
    assert text.count("END_FUNCTION_BLOCK") == 1 + ("END_FUNCTION_BLOCK" in name)
    for comment in result.comments:  # only whole comments, none opened inside another
        assert comment.count("(*") == comment.count("*)") == 1


def test_st_from_hostile_spec_name(spec):
    from boomtool.adapters.verify.st_eval import parse_text

    pkg = build_st_package(_renamed(spec, HOSTILE_NAMES[0]), SMALL)
    assert pkg.fb_name == "x_end_function_block_schedule"
    text = _st_text(pkg)
    # the name reaches only the header comment, before the step (whose parse is slow and
    # covered by test_export_st_step.py): parse the header and the lookup (its skeleton)
    head, step = text.split("\nFUNCTION x_end_function_block_finite : BOOL\n")
    assert parse_text(head, pkg.prefix).exception is None
    assert "FUNCTION_BLOCK x_end_function_block_step\n" in step


# ---------------------------------------------------------------- A2L

A2LTOOL = console_script("a2ltool") if Path(console_script("a2ltool")).exists() else None


def _a2ltool_check(path: Path) -> subprocess.CompletedProcess:
    # a test dependency (pip install -e '.[test]'): missing means a broken set-up, not a skip
    assert A2LTOOL is not None, "a2ltool is not on PATH: pip install -e '.[test]'"
    return subprocess.run([A2LTOOL, "--check", "--strict", str(path)], capture_output=True,
                          text=True, timeout=60)


@pytest.mark.parametrize("storage", ["float32", "int16", "st"])
def test_a2l_passes_a2ltool_strict_check(spec, tmp_path, storage):
    if storage == "st":
        text = a2l_for_st(spec.name, build_st_package(spec, SMALL))
    else:
        text = a2l_for_c(spec.name, build_c_package(spec, ExportOptions(max_bytes=256,
                                                                        storage=storage)))
    path = tmp_path / "t.a2l"
    path.write_text(text)
    done = _a2ltool_check(path)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "No problems found" in done.stdout + done.stderr
    # the check is not vacuous: a dangling record layout reference fails it
    path.write_text(text.replace(" 0 CM_paper_forwarder_d3 ", " 0 CM_missing ", 1))
    assert _a2ltool_check(path).returncode != 0


@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_a2l_hostile_names_give_valid_files(spec, tmp_path, name):
    pkg = build_c_package(_renamed(spec, name), SMALL)
    path = tmp_path / "t.a2l"
    path.write_text(a2l_for_c(name, pkg))
    done = _a2ltool_check(path)
    assert done.returncode == 0, done.stdout + done.stderr


def _index_tables(nr: int, nz: int) -> ScheduleTables:
    """A non-square grid whose values encode their indices: value(ir, iz) = 10 ir + iz."""
    r, z = Axis(0.5, 0.25, nr), Axis(-1.0, 0.5, nz)
    values = 10.0 * np.arange(nr)[:, None] + np.arange(nz)[None, :]
    return ScheduleTables(r, z, values, values + 100.0, values + 200.0, 0.0, 0.0, 0.0)


def _raw_to_phys(coeffs, raw: float) -> float:
    """Invert a linear RAT_FUNC (internal = (b p + c) / f, a = d = e = 0): p = (f raw - c) / b."""
    assert coeffs.a == coeffs.d == coeffs.e == 0
    return (coeffs.f * raw - coeffs.c) / coeffs.b


@pytest.mark.parametrize("storage", ["float32", "int16"])
def test_a2l_storage_order_on_non_square_table(spec, tmp_path, monkeypatch, storage):
    """Write the C data and the A2L of a 5 x 3 table with value 10 ir + iz, read the A2L back
    with pya2ldb, and address every element through the A2L alone: the axes' fixed points give
    (r, z) and so (ir, iz); the record layout's index mode gives the byte offset. Reading the C
    data's memory image there must give 10 ir + iz.

    ASAP2 index modes, as interpreted here (ASAM MCD-2 MC, RECORD_LAYOUT / FNC_VALUES): a MAP
    is drawn with the X axis across (a column per X point) and the Y axis down (a row per Y
    point). ROW_DIR stores row after row: X varies fastest, offset = iy * nx + ix. COLUMN_DIR
    stores column after column: Y varies fastest, offset = ix * ny + iy."""
    pya2l = importlib.import_module("pya2l")
    from pya2l.api.inspect import Characteristic, asam_type_size

    nr, nz = 5, 3
    tables = _index_tables(nr, nz)
    monkeypatch.setattr(c_code, "build_tables", lambda spec, options: tables)
    pkg = build_c_package(spec, ExportOptions(storage=storage))
    memory = _c_arrays(pkg)  # the C initialisers in declaration order = memory order
    path = tmp_path / "order.a2l"
    path.write_text(a2l_for_c(spec.name, pkg))
    session = pya2l.import_a2l(str(path), in_memory=True, progress_bar=False,
                               loglevel="ERROR")
    grid_r, grid_z = list(tables.r.values), list(tables.z.values)
    for name in TABLE_NAMES:
        ch = Characteristic(session, f"{pkg.prefix}_{name}_table")
        assert ch.type == "MAP"
        assert ch.symbolLink.symbolLink == f"{pkg.prefix}_{name}_table"  # the C symbol
        fnc = ch.deposit.fncValues
        size = asam_type_size(fnc.data_type)
        image = memory[name].astype("<f4" if storage == "float32" else "<i2")
        assert image.nbytes == nr * nz * size
        x_axis, y_axis = ch.axisDescriptions
        counts = []
        points = []
        for axis in (x_axis, y_axis):
            assert axis.attribute == "FIX_AXIS"
            par = axis.fixAxisParDist
            assert par.numberapo == axis.maxAxisPoints
            coeffs = axis.compuMethod.coeffs
            points.append([_raw_to_phys(coeffs, par.offset + i * par.distance)
                           for i in range(par.numberapo)])
            counts.append(par.numberapo)
        nx, ny = counts
        assert nx != ny and {nx, ny} == {nr, nz}
        assert fnc.indexMode in ("ROW_DIR", "COLUMN_DIR")
        fastest = nx if fnc.indexMode == "ROW_DIR" else ny
        assert fastest == nz  # the axis with nz points varies fastest, as z does in the C
        checked = 0
        for ix, x in enumerate(points[0]):
            for iy, y in enumerate(points[1]):
                offset = iy * nx + ix if fnc.indexMode == "ROW_DIR" else ix * ny + iy
                ir = grid_r.index(pytest.approx(y, abs=1e-9))
                iz = grid_z.index(pytest.approx(x, abs=1e-9))
                raw = np.frombuffer(image.tobytes(), dtype=image.dtype, count=1,
                                    offset=offset * size)[0]
                phys = _raw_to_phys(ch.compuMethod.coeffs, float(raw))
                assert phys == tables.table(name)[ir, iz]
                assert offset == ir * nz + iz
                checked += 1
        assert checked == nr * nz


def test_a2l_int16_conversion_direction_and_limits(spec):
    pkg = build_c_package(spec, ExportOptions(max_bytes=256, storage="int16"))
    text = a2l_for_c(spec.name, pkg)
    raw = _c_arrays(pkg)
    for name in TABLE_NAMES:
        fmt = pkg.fixed.formats[name]
        block = re.search(rf"/begin COMPU_METHOD CM_{pkg.prefix}_{name}\n.*?/end COMPU_METHOD",
                          text, re.S).group(0)
        assert f"COEFFS 0 {int(fmt.scale)} 0 0 0 1" in block  # internal = 2^frac * physical
        # physical = raw / 2^frac reproduces the table within half an LSB
        np.testing.assert_allclose(raw[name] / fmt.scale, pkg.tables.table(name).ravel(),
                                   atol=fmt.lsb / 2 + 1e-12)
        m = re.search(rf"MAP 0x0 \S+ 0 CM_{pkg.prefix}_{name} (\S+) (\S+)", text)
        lower, upper = float(m.group(1)) * fmt.scale, float(m.group(2)) * fmt.scale
        assert -32768 <= lower < upper <= 32767
        assert lower == -32767 and upper == 32767


# ---------------------------------------------------------------- determinism and CLI


def test_outputs_are_deterministic(spec):
    for build in (lambda: _st_text(build_st_package(spec, SMALL)),
                  lambda: a2l_for_st(spec.name, build_st_package(spec, SMALL)),
                  lambda: a2l_for_c(spec.name, build_c_package(spec, SMALL)),
                  lambda: a2l_for_c(spec.name, build_c_package(
                      spec, ExportOptions(max_bytes=256, storage="int16")))):
        first, second = build(), build()
        assert first.encode() == second.encode()


def test_render_a2l_refuses_axes_off_millimetres():
    from boomtool.core.errors import ExportError

    t = _index_tables(4, 4)
    t = dataclasses.replace(t, z=Axis(0.0001, 0.5, 4))
    with pytest.raises(ExportError, match="millimetres"):
        render_a2l(t, "b", "b", "0" * 64, {n: n for n in TABLE_NAMES})


def test_cli_export_st_and_a2l(tmp_path):
    runner = CliRunner()
    out = tmp_path / "st"
    done = runner.invoke(cli, ["export", str(FORWARDER), "-o", str(out), "--target", "st",
                               "--a2l", "--max-table-bytes", "256"])
    assert done.exit_code == 0, done.output
    assert sorted(p.name for p in out.iterdir()) == [".boomtool-manifest.json",
                                                     "paper_forwarder.a2l",
                                                     "paper_forwarder.st",
                                                     "paper_forwarder_parameters.csv"]
    assert "SYMBOL_LINK \"paper_forwarder_schedule.D3_TABLE\" 0" in (
        out / "paper_forwarder.a2l").read_text()
    done = runner.invoke(cli, ["export", str(FORWARDER), "-o", str(tmp_path / "c"), "--a2l",
                               "--max-table-bytes", "256", "--json"])
    assert done.exit_code == 0, done.output
    assert "paper_forwarder.a2l" in done.output
    assert (tmp_path / "c" / "paper_forwarder.a2l").is_file()
    done = runner.invoke(cli, ["export", str(FORWARDER), "-o", str(tmp_path / "x"), "--target",
                               "st", "--fixed", "int16"])
    assert done.exit_code == 1
    assert "--target c" in done.output


def test_float_maps_carry_physical_limits(spec, small_c):
    """Issue 29: the float A2L's d3 map had ±1.99994 m while the extension runs 0 .. 1.4 m:
    its limits are now the schedule's clip range (and what the table holds), the gradients'
    about their largest magnitude."""
    text = a2l_for_c(spec.name, small_c)
    limits = {m.group(1): (float(m.group(2)), float(m.group(3))) for m in re.finditer(
        r"MAP 0x0 \S+ 0 CM_paper_forwarder_(d3\w*) (\S+) (\S+)", text)}
    tables = small_c.tables
    lo, hi = limits["d3"]
    assert lo == pytest.approx(min(tables.d3_clip[0], float(tables.d3.min())), abs=1e-6)
    assert hi == pytest.approx(max(tables.d3_clip[1], float(tables.d3.max())), abs=1e-6)
    assert (lo, hi) != (-1.99993896484375, 1.99993896484375)  # not the Q format's range
    for name in ("d3_dr", "d3_dz"):
        values = tables.table(name)
        g_lo, g_hi = limits[name]
        # 1.25 x, then up to 2 significant digits (at most 10 % more)
        assert g_lo == -g_hi and np.max(np.abs(values)) <= g_hi <= 1.25 * 1.1 * np.max(
            np.abs(values)) + 0.01


def test_a2l_link_refuses_an_image_without_an_objects_symbol(spec, small_c):
    """A half-addressed A2L would let a calibration tool write to 0x0: a missing symbol is
    an error naming the object (the full link against a real ELF: test_ecu_package)."""
    from boomtool.adapters.export.a2l_link import a2l_prefix, link_a2l
    from boomtool.core.errors import ExportError

    text = a2l_for_c(spec.name, small_c)
    prefix = a2l_prefix(text)
    names = set(re.findall(r'SYMBOL_LINK "([^"]+)"', text)) | {f"{prefix}_epk"}
    symbols = {name: (0x1000 + 0x100 * i, 0x40) for i, name in enumerate(sorted(names))}
    linked = link_a2l(text, symbols, prefix)
    assert "ADDR_EPK 0x0" not in linked and " MAP 0x0 " not in linked
    del symbols[f"{prefix}_d3_table"]
    with pytest.raises(ExportError, match=f"{prefix}_d3_table"):
        link_a2l(text, symbols, prefix)
