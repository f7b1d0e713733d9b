"""The Structured Text control step (issue 13): the generated function block ``<p>_step`` parsed
with blark and run by boomtool.adapters.verify.st_eval (REAL as numpy float32) back to back against
the Python step on the same tables; the interpreter's subset and its refusals; the CLI's
``export --target st --verify`` on every boom in booms/."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from boomtool.adapters.export.c_code import ExportOptions
from boomtool.adapters.export.st import build_st_package
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.verify import st_eval
from boomtool.adapters.verify.back_to_back import (
    STEP_TOL,
    _accel_excess,
    _memory_sequences,
    verify_cycles,
    verify_lookup,
)
from boomtool.adapters.verify.st_eval import load_st, serve
from boomtool.app.cli import cli
from boomtool.core.control import Controller, control_step
from boomtool.core.errors import ExportError
from boomtool.core.spec import JOINT_NAMES
from boomtool.core.tables import TableTwinSchedule

ROOT = Path(__file__).resolve().parent.parent
BOOMS = sorted((ROOT / "booms").glob("*.yaml"))
ACCEL = ROOT / "booms" / "paper-forwarder-accel.yaml"
SMALL = ExportOptions(max_bytes=256, node_values="sampled")  # 4 x 5 tables: quick to build
#: the default table size: its text has the skeleton of the CLI's exports of the paper booms
#: (one blark parse for both: st_eval.parse_text)
SAMPLED = ExportOptions(node_values="sampled")
FLAG_INPUT_INVALID = 8
FLAG_DEVIATED = 32

pytestmark = pytest.mark.usefixtures("st_parse_cache")


@pytest.fixture(scope="module")
def accel_spec():
    """The paper boom with acceleration limits, and deceleration limits on the boom (faster
    than its acceleration) and the extension (slower), so both sides of the reachable speeds
    are exercised."""
    spec = load_spec(ACCEL)
    joints = dict(spec.joints)
    joints["boom"] = dataclasses.replace(joints["boom"], decel_max=3.0)
    joints["extension"] = dataclasses.replace(joints["extension"], decel_max=0.6)
    return dataclasses.replace(spec, joints=joints)


@pytest.fixture(scope="module")
def accel_st(accel_spec):
    """(package, compiled program, Python controller on the same tables); default table
    size, so the parse is the skeleton's of every paper boom's export."""
    pkg = build_st_package(accel_spec, SAMPLED)
    (text,) = pkg.files.values()
    program = load_st(text, prefix=pkg.prefix)
    ctrl = Controller.from_spec(accel_spec, TableTwinSchedule(pkg.tables), "exact")
    return pkg, program, ctrl


def _run(program, prefix: str, lines: list[str]) -> np.ndarray:
    out: list[str] = []
    serve(program, prefix, lines, out.append)
    rows = [row.split() for row in out]
    assert len(rows) == len(lines)
    return np.array([[float(v) for v in row] for row in rows if row != ["ok"]])


def _limits(spec) -> np.ndarray:
    return np.array([max(spec.joints[n].speed_pos, spec.joints[n].speed_neg)
                     for n in JOINT_NAMES])


def _line(kind: str, q, cmd, couple: int, dt: float) -> str:
    return f"{kind} " + " ".join(f"{float(v):.9g}" for v in (*q, *cmd)) + f" {couple} {dt:.9g}"


@pytest.mark.slow  # the accel boom's ST step: one blark parse (~12 s CPU) per session
def test_step_parses_with_state_in_the_instance(accel_st, accel_spec):
    pkg, program, _ = accel_st
    assert program.parsed.exception is None
    blocks = sorted(k for k in program.namespace if k.startswith("FB_"))
    assert blocks == ["FB_paper_forwarder_accel_schedule", "FB_paper_forwarder_accel_step"]
    fb = program.new(pkg.step_name)
    # the memory lives in the instance; calibratables are inputs holding the spec's values
    assert [float(v) for v in fb.v_mem_speed] == [0.0] * 4
    for key, attr in (("speed_pos", "v_speed_pos"), ("speed_neg", "v_speed_neg"),
                      ("lower", "v_lower"), ("upper", "v_upper")):
        expected = [np.float32(getattr(accel_spec.joints[n], key)) for n in JOINT_NAMES]
        assert getattr(fb, attr) == expected
    assert fb.v_accel == [np.float32(accel_spec.joints[n].accel_max) for n in JOINT_NAMES]
    assert fb.v_decel == [np.float32(v) for v in (0.0, 3.0, 0.0, 0.6)]
    (text,) = pkg.files.values()
    assert "ATAN2" not in text and "LREAL" not in text


@pytest.mark.slow  # the accel boom's ST step: one blark parse (~12 s CPU) per session
def test_step_back_to_back_random_states_and_sequences(accel_st, accel_spec):
    """Memoryless random states (both joystick modes) and random command sequences with memory
    (acceleration limits active): ST speeds within STEP_TOL of each limit of the Python step,
    and no ST speed change over accel x dt (1e-4 relative slack for float32)."""
    pkg, program, ctrl = accel_st
    rng = np.random.default_rng(11)
    lower, upper = np.array(ctrl.lower), np.array(ctrl.upper)
    lines, expected = [], []
    for k in range(300):
        q = tuple(float(v) for v in rng.uniform(lower, upper).astype(np.float32))
        heading, speed = rng.uniform(0, 2 * np.pi), rng.uniform(0.0, 2.5)
        cmd = tuple(float(np.float32(v)) for v in (speed * np.cos(heading),
                                                   speed * np.sin(heading),
                                                   rng.uniform(-1.0, 1.0)))
        lines.append(_line("S", q, cmd, k % 2, ctrl.dt))
        res = control_step(ctrl, q, *cmd, couple_slew=bool(k % 2))
        expected.append((*res.joint_speed, res.scale))
    kinds: list[int] = []
    _memory_sequences(ctrl, lines, expected, kinds, count=2, length=400)
    out = _run(program, pkg.prefix, lines)
    exp = np.array(expected)
    err = np.abs(out[:, :4] - exp[:, :4]) / _limits(accel_spec)
    assert err[:300].max() <= STEP_TOL
    assert err[300:].max() <= STEP_TOL
    steps = out[300:, :4]
    for s in (0, 400):  # each sequence starts at rest
        seq = np.vstack([np.zeros(4), steps[s:s + 400]])
        assert max(_accel_excess(ctrl, seq[k], seq[k + 1]) for k in range(400)) <= 1e-4
    assert np.any((out[300:, 8].astype(int) & FLAG_DEVIATED) != 0)  # the fallback ran


@pytest.mark.slow  # the accel boom's ST step: one blark parse (~12 s CPU) per session
def test_zero_command_gives_exactly_zero_speeds(accel_st):
    """Stop on release in the ST: zero command, any state, memoryless or from rest: every
    speed exactly 0 (not merely small)."""
    pkg, program, ctrl = accel_st
    rng = np.random.default_rng(3)
    lower, upper = np.array(ctrl.lower), np.array(ctrl.upper)
    lines = []
    for k in range(200):
        q = rng.uniform(lower, upper).astype(np.float32)
        lines += ["R", _line("M" if k % 2 else "S", q, (0.0, 0.0, 0.0), k % 2, ctrl.dt)]
    out = _run(program, pkg.prefix, lines)
    assert out.shape == (200, 9)
    assert np.all(out[:, :4] == 0.0)


@pytest.mark.slow  # the accel boom's ST step: one blark parse (~12 s CPU) per session
def test_calibrated_speed_limit_is_obeyed(accel_st, accel_spec):
    """A calibratable written on the instance takes effect: halve every speed limit and the ST
    equals the Python step of a controller with halved limits."""
    pkg, program, ctrl = accel_st
    fb = program.new(pkg.step_name)
    fb.v_speed_pos = [np.float32(v / 2) for v in ctrl.speed_pos]
    fb.v_speed_neg = [np.float32(v / 2) for v in ctrl.speed_neg]
    half = dataclasses.replace(ctrl, speed_pos=tuple(np.float32(v / 2) for v in ctrl.speed_pos),
                               speed_neg=tuple(np.float32(v / 2) for v in ctrl.speed_neg))
    rng = np.random.default_rng(4)
    with np.errstate(all="ignore"):
        for _ in range(50):
            q = [np.float32(v) for v in rng.uniform(ctrl.lower, ctrl.upper)]
            fb.v_q = q
            fb.v_r_dot, fb.v_z_dot, fb.v_slew_rate = np.float32(2.0), np.float32(-1.0), \
                np.float32(0.5)
            fb.v_use_memory = False
            fb()
            res = control_step(half, tuple(float(v) for v in q), 2.0, -1.0, 0.5)
            got = np.array([float(v) for v in fb.v_speed])
            assert np.all(got <= np.array(half.speed_pos) * (1 + 1e-6))
            assert np.all(got >= -np.array(half.speed_neg) * (1 + 1e-6))
            np.testing.assert_allclose(got, res.joint_speed, atol=STEP_TOL * _limits(
                accel_spec).max() / 2)


@pytest.mark.slow  # the accel boom's ST step: one blark parse (~12 s CPU) per session
def test_invalid_inputs_stop_with_a_flag(accel_st):
    pkg, program, ctrl = accel_st
    good = (0.1, 0.5, 1.0, 0.5)
    lines = [_line("M", good, (1.0, 0.0, 0.0), 0, ctrl.dt),
             _line("M", (0.1, float("nan"), 1.0, 0.5), (1.0, 0.0, 0.0), 0, ctrl.dt),
             _line("S", good, (float("inf"), 0.0, 0.0), 0, ctrl.dt),
             _line("S", good, (1.0, 0.0, 0.0), 0, 0.0),
             _line("S", (0.1, 0.5, 1.0, -ctrl.jib_length), (1.0, 0.0, 0.0), 0, ctrl.dt)]
    out = _run(program, pkg.prefix, lines)
    assert np.any(out[0, :4] != 0.0) and out[0, 8] != FLAG_INPUT_INVALID
    for row in out[1:]:
        assert np.all(row[:5] == 0.0) and int(row[8]) == FLAG_INPUT_INVALID


# ---------------------------------------------------------------- the interpreter itself


def _fb(body: str, decls: str = "x : REAL; y : REAL; i : DINT;") -> object:
    text = f"FUNCTION_BLOCK t\nVAR\n{decls}\nEND_VAR\n{body}\nEND_FUNCTION_BLOCK\n"
    return load_st(text).new("t")


def test_real_is_binary32_arithmetic():
    fb = _fb("x := 0.1 + 0.2;\ny := SQRT(2.0) * 3.0 - 1.0E-07 / 3.0;")
    fb()
    assert fb.v_x == np.float32(0.1) + np.float32(0.2) and isinstance(fb.v_x, np.float32)
    assert fb.v_y == np.sqrt(np.float32(2.0)) * np.float32(3.0) - np.float32(1e-7) / \
        np.float32(3.0)
    assert float(fb.v_x) != 0.1 + 0.2  # float64 would differ


@pytest.fixture(scope="module")
def arithmetic_fb():
    return _fb("x := (a + b) * c / d - SQRT(ABS(a)) + LIMIT(-b, c, b) + MIN(a, d);",
               "x : REAL; a : REAL; b : REAL; c : REAL; d : REAL;")


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(width=32, allow_nan=False, allow_infinity=False,
                          min_value=-1e6, max_value=1e6), min_size=4, max_size=4))
def test_arithmetic_equals_numpy_float32(arithmetic_fb, values):
    """Each REAL operation rounds to binary32 as numpy float32 does (one rounding per
    operation, in the parse tree's order)."""
    a, b, c, d = (np.float32(v) for v in values)
    fb = arithmetic_fb
    fb.v_a, fb.v_b, fb.v_c, fb.v_d = a, b, c, d
    with np.errstate(all="ignore"):
        fb()
        lim = -b if c < -b else c
        lim = b if lim > b else lim
        expected = (a + b) * c / d - np.sqrt(abs(a)) + lim + (a if a < d else d)
    assert np.array_equal(np.array([fb.v_x]), np.array([expected]), equal_nan=True)
    assert isinstance(fb.v_x, np.float32)


def test_integer_division_and_loops():
    fb = _fb("FOR i := 0 TO 4 DO\n    x := x + DINT_TO_REAL(i);\nEND_FOR;\n"
             "i := (-7) / 2;\nIF i = -3 THEN\n    y := 1.0;\nELSIF i = -4 THEN\n"
             "    y := 2.0;\nELSE\n    y := 3.0;\nEND_IF;")
    fb()
    assert fb.v_x == np.float32(10.0) and fb.v_i == -3 and fb.v_y == np.float32(1.0)


@pytest.mark.parametrize("body, decls, message", [
    ("WHILE x < 1.0 DO\n    x := x + 1.0;\nEND_WHILE;", "x : REAL;", "WhileStatement"),
    ("x := ATAN2(1.0, 2.0);", "x : REAL;", "unknown function"),
    ("x := i;", "x : REAL; i : DINT;", "DINT assigned to REAL"),
    ("x := x + i;", "x : REAL; i : DINT;", "mixes REAL and DINT"),
    ("x := 1.0;", "x : REAL; X : REAL;", "case-insensitive"),
    ("y := z;", "y : REAL;", "'z' is not declared"),
])
def test_outside_the_subset_is_refused(body, decls, message):
    with pytest.raises(ExportError, match=message):
        _fb(body, decls)


def test_array_bounds_are_checked():
    fb = _fb("i := 4;\nx := a[i];", "x : REAL; i : DINT; a : ARRAY[0..3] OF REAL;")
    with pytest.raises(ExportError, match="index 4 outside"):
        fb()


def test_syntax_errors_are_reported():
    with pytest.raises(ExportError, match="blark cannot parse"):
        load_st("FUNCTION_BLOCK t\nVAR\nx : REAL;\nEND_VAR\nx := ;\nEND_FUNCTION_BLOCK\n")


# ---------------------------------------------------------------- one parse per skeleton


def _tiny(prefix: str, value: float, note: str) -> str:
    return (f"(* {note} *)\nFUNCTION_BLOCK {prefix}_t\nVAR\nx : REAL;\ni : DINT;\n"
            f"a : ARRAY[0..1] OF REAL := [{value}, 2.5];\nEND_VAR\n"
            f"x := x + a[0] * {value};\ni := {round(value * 10)};\nEND_FUNCTION_BLOCK\n")


def test_texts_of_one_template_share_one_parse(monkeypatch, st_parse_cache):
    """Texts that differ in numbers, comments and the identifier prefix share a skeleton: the
    second needs no blark parse (a broken parser is not reached; this process's trees
    forgotten: the tree comes from the cache folder) and runs with its own numbers and names;
    the parse is blark's of the text itself."""
    load_st(_tiny("sk_one", 1.5, "first"), prefix="sk_one")
    for prefix, value, note in (("sk_one", 1.5, "first"), ("other_boom", 0.25, "2")):
        text = _tiny(prefix, value, note)  # (the transformation to blark's tree is in place)
        assert st_eval.parse_text(text, prefix).tree == st_eval.parse_text(text, direct=True).tree

    def no_parse(text):
        raise AssertionError("parsed again")

    monkeypatch.setattr(st_eval, "_parse_source", no_parse)
    monkeypatch.setattr(st_eval, "_TREES", type(st_eval._TREES)())
    assert list(st_parse_cache.glob("*.tree.pickle"))
    second = load_st(_tiny("other_boom", 0.25, "second (* nested *) 12"), prefix="other_boom")
    fb = second.new("other_boom_t")
    fb()
    assert (fb.v_x, fb.v_i) == (np.float32(0.25) * np.float32(0.25), 2)
    with pytest.raises(AssertionError, match="parsed again"):  # another template
        load_st(_tiny("sk_one", 1.5, "first").replace("x := x +", "x := x -"), prefix="sk_one")


def test_a_damaged_or_unwritable_parse_cache_is_only_a_miss(monkeypatch, tmp_path):
    """A cache file that is not a pickled tree is parsed again and rewritten; a cache
    "folder" that is a file loses only the cache: the parse is blark's either way, no
    traceback."""
    text = _tiny("sk_cache", 0.5, "cache")
    direct = st_eval.parse_text(text, direct=True).tree

    def parse(folder: Path):
        monkeypatch.setenv(st_eval.PARSE_CACHE_ENV, str(folder))
        monkeypatch.setattr(st_eval, "_TREES", type(st_eval._TREES)())
        return st_eval.parse_text(text, "sk_cache").tree

    assert parse(tmp_path / "cache") == direct
    (entry,) = (tmp_path / "cache").glob("*.tree.pickle")
    entry.write_text("garbage\n")
    assert parse(tmp_path / "cache") == direct
    assert entry.read_bytes() != b"garbage\n"  # rewritten with the tree
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    assert parse(blocker) == direct
    assert blocker.read_text() == "x"


def test_a_keyword_made_by_the_prefix_is_refused(monkeypatch):
    """The prefix "end" makes the identifier END_IF, a keyword: its skeleton (the prefix
    replaced) parses, but the token's characters fail blark's IDENTIFIER pattern, so blark
    parses the text itself, and refuses it."""
    text = "FUNCTION_BLOCK end_if\nVAR\nx : REAL;\nEND_VAR\nx := 1.0;\nEND_FUNCTION_BLOCK\n"
    import blark.util

    comments, processed = blark.util.find_and_clean_comments(text)
    skel = st_eval.skeleton(processed, comments, "end")
    assert "stpfx_if" in skel.text and st_eval._skeleton_tree(skel) is not None
    parsed: list[str] = []
    direct = st_eval._parse_source
    monkeypatch.setattr(st_eval, "_parse_source", lambda t: parsed.append(t) or direct(t))
    with pytest.raises(ExportError, match="blark cannot parse"):
        load_st(text, prefix="end")
    assert parsed == [text]


@pytest.mark.slow
def test_skeleton_parse_is_blarks_parse_of_the_whole_text(accel_st):
    """blark parses a whole exported text (the paper boom with acceleration and deceleration
    limits: lookup and step) itself: no error, the two function blocks, and the same tree,
    token for token, as through the skeleton, so the same compiled program, constant for
    constant (bits)."""
    pkg, program, _ = accel_st
    small, big = st_eval.shrink_arrays(pkg.files[f"{pkg.prefix}.st"])
    direct = st_eval.parse_text(small, direct=True)
    assert direct.exception is None
    blocks = list(direct.tree.find_data("function_block_type_declaration"))
    assert [str(b.children[2]) for b in blocks] == [pkg.fb_name, pkg.step_name] == [
        "paper_forwarder_accel_schedule", "paper_forwarder_accel_step"]
    through = st_eval.parse_text(small, pkg.prefix)  # the skeleton's (program's) parse
    assert through.tree == direct.tree
    assert [(t.type, str(t)) for t in through.tree.scan_values(lambda v: v is not None)] == \
        [(t.type, str(t)) for t in direct.tree.scan_values(lambda v: v is not None)]
    compiled = st_eval._Compiler(direct.transform(), big)
    assert compiled.python() == program.source

    def bits(value):
        return [np.float32(v).tobytes() if isinstance(v, np.float32) else v for v in (
            value if isinstance(value, list) else [value])]

    assert {k: bits(v) for k, v in compiled.consts.items()} == \
        {k: bits(program.namespace[k]) for k in compiled.consts}


class _Both:
    """A harness running the fast and the plain code of one text on fresh instances and
    asserting the same answer lines (StHarness's interface)."""

    name = "fast and plain"

    def __init__(self, text: str, prefix: str):
        self.text, self.prefix, self.lines = text, prefix, 0

    def __call__(self, lines: list[str]) -> list[str]:
        answers = []
        for fast in (True, False):
            out: list[str] = []
            serve(load_st(self.text, fast=fast, prefix=self.prefix), self.prefix, lines,
                  out.append)
            answers.append(out)
        assert answers[0] == answers[1]
        self.lines += len(lines)
        return "".join(answers[0]).splitlines()


@pytest.mark.slow
def test_fast_code_gives_the_plain_translations_bits_on_the_verify_cases(accel_st, accel_spec):
    """The compiler's fast code and its plain translation answer the verification's every
    case alike, character for character (9 significant digits: float32 exactly): the 10,014
    lookups, the standard cycles, 2,000 random states and the step with memory along the
    cycles and 6 random command sequences (acceleration and deceleration limits)."""
    pkg, _, _ = accel_st
    both = _Both(pkg.files[f"{pkg.prefix}.st"], pkg.prefix)
    checks = verify_lookup(both, accel_spec, pkg) + verify_cycles(both, accel_spec, pkg)
    assert any("step with memory" in c.name for c in checks)
    assert all(c.passed for c in checks if "ST vs" in c.name or "C vs" in c.name), [
        c.line() for c in checks]
    assert both.lines > 10014 + 2000 + 6 * 1500


# ---------------------------------------------------------------- whole exports (slow)


#: the booms whose ST has no offsets: the offset truck loader's ST verifies with every feature
#: of the step at once (decel, tip ramp, pump, offsets: one blark parse) in
#: test_export_st_offsets.py's test_every_feature_of_the_st_step_verifies_back_to_back
NO_OFFSET_BOOMS = [p for p in BOOMS if p.stem != "truck-loader-offset"]


@pytest.mark.slow
@pytest.mark.parametrize("boom", NO_OFFSET_BOOMS, ids=[p.stem for p in NO_OFFSET_BOOMS])
def test_export_st_verify_every_boom(boom, tmp_path):
    """`boomtool export --target st --verify`: the written ST, run back to back with the C
    export's checks (10,000 lookups; the standard cycles and 2,000 random states; with
    acceleration limits the step with memory too), passes on every boom (the offset truck
    loader: see NO_OFFSET_BOOMS). Default table size
    (sampled nodes, to skip the LP): with 4 x 5 tables the harvester's cycles miss the step
    tolerance by rounding at cell edges, in the C exactly as in the ST (0.00288 of the limit)."""
    done = CliRunner().invoke(cli, ["export", str(boom), "-o", str(tmp_path / "st"),
                                    "--target", "st", "--verify", "--node-values", "sampled",
                                    "--json"])
    assert done.exit_code == 0, done.output
    summary = json.loads(done.output)
    checks = summary["verification"]["checks"]
    for c in checks:  # the figures (pytest -s shows them)
        print(f"{boom.stem}: {c['name']}: worst {c['worst']:.3g} {c['unit']} "
              f"(tolerance {c['tolerance']:.3g}; {c['points']} points)")
    assert summary["verification"]["passed"] and all(c["passed"] for c in checks)
    names = [c["name"] for c in checks]
    assert any("cycles: speeds ST vs Python" in n for n in names), names
    assert any("random states: speeds ST vs Python" in n for n in names), names
    if load_spec(boom).joints["boom"].accel_max is not None:
        assert any("step with memory" in n for n in names), names
    assert (tmp_path / "st" / f"{summary['boom']}.st").is_file()
