"""The generated steps' single source (boomtool/core/control/step.law, issue 30): the typed
language's checks, and that one change in the law reaches both the C and the Structured Text.
The steps themselves are verified back to back elsewhere (tests/test_export*.py)."""

from __future__ import annotations

import re
import subprocess

import pytest

from boomtool.adapters.export.law_c import print_c
from boomtool.adapters.export.law_print import law_text, wrap
from boomtool.adapters.export.law_st import StPrinter
from boomtool.adapters.export.st import law_constants, st_law, st_real
from boomtool.adapters.export.step_constants import law_options
from boomtool.adapters.io.loader import load_spec
from boomtool.core.control.law_source import parse_law
from boomtool.core.errors import ExportError

from .conftest import BOOMS, require_tool

ALL_ON = dict(
    valve=True, pump=True, offsets=True, lateral=True, dead_band=True, ramp=True, jerk=True
)
ALL_OFF = {k: False for k in ALL_ON}


def _printed(text: str, options: dict[str, bool]) -> tuple[str, str]:
    """(C, ST body and functions) of law ``text``."""
    law = parse_law(text, options)
    c = print_c(law, "b")
    constants = {name: "1.0" for name in law.globals["K"]}
    st = StPrinter(law, "b", constants, st_real, {"q", "speed", "flags", "scale", "dt"})
    functions = "\n".join(
        line for fn in law.functions.values() if fn.pure for line in st.function(fn)
    )
    return c, functions + "\n" + "\n".join(st.body("control_step"))


@pytest.mark.parametrize("options", [ALL_ON, ALL_OFF], ids=["all-on", "all-off"])
def test_the_law_parses_and_classifies_its_functions(options):
    law = parse_law(law_text(), options)
    pure = {f.name for f in law.functions.values() if f.pure}
    assert {"taper", "braking_speed", "decel_of", "reach_lo", "reach_hi"} <= pure
    assert not law.function("control_step").pure and not law.function("exact").pure
    assert ("advance_valves" in law.functions) == options["valve"]
    assert ("pump_shrink" in law.functions) == options["pump"]


def test_one_change_in_the_law_reaches_the_c_and_the_st():
    """The must-show of issue 30: a law change touches one source. A new term in the taper
    (a planned dead-band change of issue 27 would land the same way) appears in both."""
    text = law_text()
    old = "out = max(distance / width, K.creep)"
    assert text.count(old) == 1
    changed = text.replace(old, "out = max(distance / width, 2.5 * K.creep)")
    c_before, st_before = _printed(text, ALL_ON)
    c_after, st_after = _printed(changed, ALL_ON)
    assert "b_maxf(distance / width, 2.5f * b_creep)" in c_after
    assert "b_maxf(distance / width, 2.5f * b_creep)" not in c_before
    assert "MAX(distance / width, 2.5 * 1.0)" in st_after
    assert "MAX(distance / width, 2.5 * 1.0)" not in st_before


def test_a_change_in_the_step_body_reaches_the_inlined_st_and_the_c():
    text = law_text()
    old = "    lambda_pref: f32 = track / n[2]\n"
    assert text.count(old) == 1
    changed = text.replace(old, "    lambda_pref: f32 = 0.5 * track / n[2]\n")
    c, st = _printed(changed, ALL_OFF)
    assert "float lambda_pref = 0.5f * track / n[2];" in c
    assert "lambda_pref := 0.5 * track / n[2];" in st


@pytest.mark.parametrize(
    "bad, message",
    [
        ("def f(x) -> f32:\n    return x\n", "parameter x has no type"),
        ("def f(x: f64) -> f32:\n    return x\n", "unknown type 'f64'"),
        ("def f(x: f32) -> f32:\n    return y\n", "unknown name 'y'"),
        ("def f(x: f32) -> f32:\n    return nope(x)\n", "no function 'nope'"),
        (
            "def f(x: f32) -> f32:\n    if OPT.warp:\n        x = 1.0\n    return x\n",
            "unknown switch OPT.warp",
        ),
        ("x = 1\n", "line 1: only classes and functions"),
        ("def f(x: f32) -> f32:\n    return sqrt(x, x)\n", "sqrt takes 1 arguments"),
        ("def f(x: f32) -> f32\n", "line 1"),
    ],
)
def test_what_is_outside_the_language_is_refused_naming_the_line(bad, message):
    with pytest.raises(ExportError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_law(bad, ALL_OFF)


def test_a_law_name_that_st_cannot_take_is_refused():
    """ST names are case-insensitive and share the block with its interface."""
    text = law_text().replace(
        "    rd: f32 = cmd.r_dot\n", "    Q: f32 = cmd.r_dot\n    rd: f32 = Q\n"
    )
    with pytest.raises(ExportError, match="'Q' is taken"):
        _printed(text, ALL_OFF)


def test_long_lines_break_at_the_shallowest_operator():
    line = "    x = " + " + ".join(f"(a{k} * b{k})" for k in range(14)) + ";"
    lines = wrap(line, (" + ",))
    assert len(lines) > 1 and all(len(w) <= 100 for w in lines)
    assert "".join(w.strip() + " " for w in lines).split() == line.split()


@pytest.mark.parametrize("boom", ["truck-loader", "truck-loader-offset", "paper-forwarder"])
def test_every_constant_the_st_uses_is_declared_once(boom):
    spec = load_spec(BOOMS / f"{boom}.yaml")
    from boomtool.adapters.export.c_code import build_tables
    from boomtool.adapters.export.options import ExportOptions

    tables = build_tables(spec, ExportOptions())
    pieces = st_law(spec, tables, "b")
    declared = re.findall(r"^ +(\w+) : ", pieces["constants"], re.M)
    assert len(declared) == len(set(declared))
    law = parse_law(law_text(), law_options(spec, tables))
    constants = law_constants(spec, tables)
    assert set(declared) <= {name.upper() for name in law.globals["K"] if name in constants}


def test_the_printed_c_compiles_without_warnings(tmp_path):
    """The law's C for every switch at once (pump, valves, offsets, lateral, ramp, jerk, dead
    band) compiles cleanly with -Wall -Wextra -Wconversion against a stub header."""
    gcc = require_tool("gcc", "gcc")
    law = parse_law(law_text(), ALL_ON)
    stub = """#include <math.h>
#include <stddef.h>
#include <stdint.h>
typedef struct { float q[4]; } b_state_t;
typedef struct { float r_dot; float z_dot; float slew_rate; uint8_t couple_slew; float dt; }
    b_command_t;
typedef struct { float speed[4]; float tip[3]; float tip_rate[3]; float pipe[4];
    float valve[4]; } b_memory_t;
typedef struct { float speed[4]; float scale; float d3_schedule; uint8_t saturated;
    uint8_t blocked; uint8_t flags; } b_output_t;
typedef struct { float d3; float d3_dr; float d3_dz; uint8_t flags; } b_schedule_t;
#define B_STEP_SINGULAR 4U
#define B_STEP_INPUT_INVALID 8U
#define B_STEP_ACCEL_LIMITED 16U
#define B_STEP_DEVIATED 32U
void b_schedule_law(float r, float z, b_schedule_t *out);
void b_memory_init(b_memory_t *mem);
void b_valve_speed(const float speed[4], float valve[4]);
void b_control_step(const b_state_t *state, const b_command_t *cmd, b_memory_t *mem,
                    b_output_t *out);
"""
    names = [*law.globals["K"], *law.globals["cal"]]
    decls = []
    for name in names:
        kind = law.globals["K"].get(name) or law.globals["cal"][name]
        ctype = {"f32": "float", "u32": "uint8_t"}[kind.scalar]
        dims = "".join(f"[{d}]" for d in kind.dims)
        decls.append(f"static const {ctype} b_{name}{dims};")
    helpers = """static float b_minf(float a, float b) { return (a < b) ? a : b; }
static float b_maxf(float a, float b) { return (a >= b) ? a : b; }
static float b_clampf(float v, float lo, float hi)
{ float out = (v < lo) ? lo : v; return (out > hi) ? hi : out; }
static uint8_t b_bit(uint32_t i) { return (uint8_t)(1U << i); }
"""
    source = tmp_path / "law.c"
    source.write_text(stub + "\n".join(decls) + "\n" + helpers + print_c(law, "b"))
    done = subprocess.run(
        [
            gcc,
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Wconversion",
            "-Wshadow",
            "-Werror",
            "-c",
            str(source),
            "-o",
            str(tmp_path / "law.o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
