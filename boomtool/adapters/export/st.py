"""IEC 61131-3 Structured Text (CODESYS dialect) for PLC-class crane controllers: the function
block ``<prefix>_schedule`` with the three schedule tables as ``ARRAY OF REAL`` constants and
the bilinear lookup of the C export, and ``<prefix>_step``, the whole control step of the float
C export (templates in ``templates/st``; run back to back by
:mod:`boomtool.adapters.verify.st_eval`),
with the float C's geometry offsets and general P law when the spec has offsets (the paper's
closed forms, byte for byte as before, when it has none); :func:`parameter_list` is the
step's calibratable VAR_INPUTs as CSV. Deterministic: the same spec and options give the
same bytes.

Semantics mirror :mod:`boomtool.core.tables` and the float C: one index search per axis feeds
all three tables; inputs outside the grid are clipped (flag CLIPPED); a NaN input (``x <> x``)
gives cell 0 with weight 0 and the flag NAN; REAL (binary32) arithmetic in the C's order of
operations, so the ST and the C give the same bits on an IEEE 754 target.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from boomtool.adapters.export.c_code import (
    ExportOptions,
    bound_description,
    build_tables,
    c_identifier,
    comment_text,
    digest_how,
    input_hashes,
    options_digest,
)
from boomtool.adapters.export.calibration import CalParam, calibration_params
from boomtool.adapters.export.law_print import law_text
from boomtool.adapters.export.law_st import StPrinter
from boomtool.adapters.export.step_constants import (
    Constant,
    law_options,
    pump_constants,
    step_constants,
)
from boomtool.adapters.templating import render
from boomtool.core.control import Controller, PumpModel
from boomtool.core.control.law_source import parse_law
from boomtool.core.errors import ExportError
from boomtool.core.spec import BoomSpec
from boomtool.core.tables import TABLE_NAMES, FixedTables, ScheduleTables
from boomtool.core.version import __version__

#: Where the regenerate command of the shared provenance header gets extra flags.
_COMMAND_ANCHOR = "boomtool export <spec> -o <dir>"

TABLE_COMMENTS = {"d3": "extension d3 [m]", "d3_dr": "dd3/dr [1], analytic",
                  "d3_dz": "dd3/dz [1], analytic"}


@dataclass(frozen=True)
class StPackage:
    """Generated Structured Text {file name: text} and what it was made from.

    fb_name: the function block's name; prefix: the identifier prefix shared with the C export.
    """

    files: dict[str, str]
    prefix: str
    fb_name: str
    tables: ScheduleTables
    spec_sha256: str
    digest_how: str = ""
    #: the step's function block ("" for a lookup-only text)
    step_name: str = ""
    #: REAL tables only (the verification's lookup checks read this like a C package's)
    fixed: None = None

    @property
    def table_bytes(self) -> int:
        return 3 * self.tables.cells * 4


def st_comment_text(text: str, limit: int = 120) -> str:
    """Any string made safe inside an ST comment ``(* ... *)`` (and a C comment): printable
    ASCII, no comment delimiters of either language (nor ``//``, which some ST tools see as a
    line comment even inside a block comment)."""
    safe = comment_text(text, limit)
    while any(d in safe for d in ("(*", "*)", "//")):
        safe = safe.replace("(*", "( *").replace("*)", "* )").replace("//", "/ /")
    return safe


def st_real(value: float) -> str:
    """A REAL literal that reads back as the same float32 (%.9g), in IEC form: digits, a point
    and digits, then an optional exponent (``1.0E-05``, never ``1e-05``)."""
    if not np.isfinite(value):
        raise ExportError(f"cannot export a non-finite number ({value!r})")
    text = f"{float(np.float32(value)):.9g}"
    mantissa, _, exponent = text.partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    return mantissa + (f"E{exponent}" if exponent else "")


def provenance_comment(file: str, boom_name: str, digest: str, tables: ScheduleTables,
                       fixed: FixedTables | None = None, fixed_bounds: dict | None = None,
                       extra_flags: str = "", delimiters: tuple[str, str] = ("/*", "*/"),
                       digest_how: str = "",
                       inputs: Sequence[tuple[str, str]] = ()) -> str:
    """The C export's provenance header (``templates/c/provenance.j2``) for another file: the
    same fields, the regenerate command with ``extra_flags``, and the comment ``delimiters``
    (``("(*", "*)")`` for Structured Text). Spec strings go through :func:`st_comment_text`,
    safe in both languages. inputs: (sha256, name) of every input file."""
    if fixed is None:
        scaling = "none (IEEE 754 binary32)"
        bound_line = ""
    else:
        scaling = ("int16 Q formats: " + ", ".join(
            f"{n} {fixed.formats[n].name} (LSB {fixed.formats[n].lsb:.3g})" for n in TABLE_NAMES)
            + "; weights Q15; nodes rounded to nearest (ties away from 0), interpolation to "
            "nearest (ties up); no division")
        bounds = fixed_bounds or {}
        bound_line = ("" if not bounds else
                      "\n *              int16 lookup vs float bilinear: d3 <= "
                      f"{bounds['d3'] * 1000:.3g} mm, gradients <= "
                      f"{max(bounds['d3_dr'], bounds['d3_dz']):.3g}")
    text = render("c/provenance.j2", file=file, version=__version__, fixed=fixed is not None,
                  boom_comment=st_comment_text(boom_name), spec_sha256=digest, r=tables.r,
                  z=tables.z, cells=tables.cells, scaling=scaling,
                  bound_m=tables.error_bound_m, bound_kind=bound_description(tables),
                  achieved_m=tables.achieved_error_m, clip_m=tables.d3_clip,
                  jump_count=tables.jump_count, fixed_bound_line=bound_line,
                  digest_how=digest_how,
                  inputs=[(sha, st_comment_text(name)) for sha, name in inputs])
    if extra_flags:
        text = text.replace(_COMMAND_ANCHOR, f"{_COMMAND_ANCHOR} {extra_flags}", 1)
    lines = text.rstrip("\n").split("\n")
    if lines[0].strip() != "/*" or lines[-1].strip() != "*/":
        raise ExportError("templates/c/provenance.j2 is not one /* ... */ comment block")
    inner = lines[1:-1]
    for line in inner:
        if any(d in line for d in ("/*", "*/", "(*", "*)")):
            raise ExportError(f"a comment delimiter in the provenance header: {line!r}")
    open_, close = delimiters
    return "\n".join([open_, *inner, " " + close])


def _rows(values: np.ndarray, per_line: int = 6) -> list[str]:
    flat = [st_real(v) for v in values.ravel()]  # r-major: ravel of (nr, nz)
    lines = []
    for i in range(0, len(flat), per_line):
        last = i + per_line >= len(flat)
        lines.append(", ".join(flat[i:i + per_line]) + ("" if last else ","))
    return lines


def render_st(tables: ScheduleTables, prefix: str, boom_name: str, digest: str,
              digest_how: str = "", inputs: Sequence[tuple[str, str]] = ()) -> str:
    """The ``.st`` text for ``tables`` (float32 values of the float64 samples)."""
    for name in TABLE_NAMES:
        if not np.all(np.isfinite(tables.table(name))):
            raise ExportError(f"{boom_name!r}: the {name} table has non-finite values")
    if tables.r.count < 2 or tables.z.count < 2:
        raise ExportError("a table needs at least 2 nodes along each axis")
    fb_name = f"{prefix}_schedule"
    file = f"{prefix}.st"
    return render(
        "st/schedule.st.j2",
        provenance=provenance_comment(file, boom_name, digest, tables, extra_flags="--target st",
                                      delimiters=("(*", "*)"), digest_how=digest_how,
                                      inputs=inputs),
        fb=fb_name, r=tables.r, z=tables.z, cells=tables.cells,
        r0=st_real(tables.r.start), z0=st_real(tables.z.start),
        inv_hr=st_real(1.0 / tables.r.step), inv_hz=st_real(1.0 / tables.z.step),
        top_r=st_real(tables.r.count - 1), top_z=st_real(tables.z.count - 1),
        d3_min=st_real(tables.d3_clip[0]), d3_max=st_real(tables.d3_clip[1]),
        tables=[{"name": name, "const": f"{name.upper()}_TABLE", "comment": TABLE_COMMENTS[name],
                 "rows": _rows(tables.table(name))} for name in TABLE_NAMES],
    )


def st_literal(value: Constant) -> str | bool:
    """A step constant (:mod:`boomtool.adapters.export.step_constants`) in ST: REAL literals
    (a per-joint tuple as a list), a switch as itself, None as nothing."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return value
    if isinstance(value, tuple):
        return ", ".join(st_real(v) for v in value)
    return st_real(value)


#: The step's calibratable VAR_INPUTs in declaration order (names of
#: :func:`boomtool.adapters.export.calibration.calibration_params`; pump_flow only with hydraulics,
#: the valve model's only with valve data, tip_accel / tip_jerk only with a tip ramp).
ST_CALIBRATABLES = ("lower", "upper", "speed_pos", "speed_neg", "accel", "decel", "braking",
                    "gain", "share", "pump_flow", "valve_lag", "valve_delay", "valve_dead_band",
                    "tip_accel", "tip_decel", "tip_jerk")

#: SI unit (what the ST holds) of each display unit of a calibratable (the A2L's unit).
_SI_UNITS = {"deg": "rad", "deg/s": "rad/s", "deg/s^2": "rad/s^2", "L/min": "m^3/s"}


def st_calibratables(spec: BoomSpec) -> list[CalParam]:
    """The calibratables the ST step declares as VAR_INPUT, in declaration order: the float
    C's (same values and limits, SI; ``units`` are the A2L's display units)."""
    model = PumpModel.from_spec(spec)
    params = {p.name: p for p in calibration_params(spec, None if model is None else model.flow)}
    return [params[name] for name in ST_CALIBRATABLES if name in params]


def parameter_list(spec: BoomSpec, pkg: StPackage) -> str:
    """``<prefix>_parameters.csv``: one row per calibratable VAR_INPUT element of the step
    (``variable`` as written on the instance, e.g. ``speed_pos[1]``), with its joint, SI unit,
    default (the ST's REAL literal), range (the A2L's limits of the C's same constant) and
    description; ``#`` lines first: provenance and how to use it. Deterministic."""
    out = [f"# {pkg.prefix}_parameters.csv: the calibratable VAR_INPUTs of FUNCTION_BLOCK "
           f"{pkg.step_name} in {pkg.prefix}.st",
           f"# boomtool {__version__}; boom {st_comment_text(spec.name)}; spec sha256 "
           f"{pkg.spec_sha256}",
           "# SI units, as the ST holds them; default = the spec's value (the VAR_INPUT's "
           "initial value); min..max = the range a calibration may use",
           "# write them on the step instance (e.g. crane.speed_pos[1] := 0.3), see "
           "docs/export.md, Structured Text",
           "variable,joint,unit,default,min,max,description"]
    for param in st_calibratables(spec):
        for k, value in enumerate(param.values):
            name = param.name if param.scalar else f"{param.name}[{k}]"
            joint = "" if param.scalar else param.element_names[k]
            unit = _SI_UNITS.get(param.units[k], param.units[k])
            lo, hi = param.limits[k]
            text = comment_text(param.text).replace('"', "'")
            out.append(f'{name},{joint},{unit},{st_real(value)},{st_real(lo)},{st_real(hi)},'
                       f'"{text}"')
    return "\n".join(out) + "\n"


def step_context(spec: BoomSpec, tables: ScheduleTables) -> dict:
    """The step template's constants: the float C export's
    (:func:`boomtool.adapters.export.step_constants.step_constants` and
    :func:`~boomtool.adapters.export.step_constants.pump_constants`) and the calibratables of
    :func:`st_calibratables`, so both steps use the same binary32 values, as REAL literals."""
    c = {key: st_literal(value) for key, value in step_constants(spec, tables).items()}
    c["dt"] = st_real(Controller.dt)  # the default control period
    for param in st_calibratables(spec):
        c[param.name] = ", ".join(st_real(v) for v in param.values)
    model = pump_constants(spec)
    pump = None if model is None else {
        "types": ", ".join(str(k) for k in model.kinds),
        "data": [", ".join(st_real(v) for v in row) for row in model.rows]}
    return {"c": c, "pump": pump}


#: The step block's own names (its interface and memory), which no law variable may take.
_BLOCK_NAMES = {"q", "r_dot", "z_dot", "slew_rate", "couple_slew", "dt", "use_memory", "reset",
                *ST_CALIBRATABLES, "speed", "scale", "d3_schedule", "flags", "saturated",
                "blocked", "valve", "mem_speed", "mem_tip", "mem_tip_rate", "mem_pipe",
                "mem_valve", "memory", "sched", "BIG", "BITS", "FLAG_SINGULAR",
                "FLAG_INPUT_INVALID", "FLAG_ACCEL_LIMITED", "FLAG_DEVIATED"}


def law_constants(spec: BoomSpec, tables: ScheduleTables) -> dict[str, str]:
    """The ST initial value of every constant of the law (``K.name``)."""
    values = step_constants(spec, tables)
    out = {name: st_real(float(value)) for name, value in values.items()
           if isinstance(value, float) and not isinstance(value, bool)}
    lateral = values["lateral"]
    out["lateral_offset"] = st_real(float(lateral)) if isinstance(lateral, float) else "0.0"
    model = pump_constants(spec)
    if model is not None:
        out["disp_type"] = "[" + ", ".join(str(k) for k in model.kinds) + "]"
        out["disp_data"] = "[" + ", ".join(st_real(v) for row in model.rows for v in row) + "]"
    return out


def st_law(spec: BoomSpec, tables: ScheduleTables, prefix: str) -> dict[str, str]:
    """The law (boomtool/core/control/step.law) printed for the ST block: its pure FUNCTIONs,
    the block's body, the memory reset and the dead-band jump, and the VAR and VAR CONSTANT
    lines they need."""
    options = law_options(spec, tables)
    law = parse_law(law_text(), options)
    printer = StPrinter(law, prefix, law_constants(spec, tables), st_real, _BLOCK_NAMES)
    functions = "\n\n".join("\n".join(printer.function(fn)) for fn in law.functions.values()
                             if fn.pure)
    body = printer.body("control_step")
    memory_init = printer.call("memory_init(mem)", 1)
    valve_speed = printer.call("valve_speed(out.speed, out.valve)", 0) \
        if options["dead_band"] else []
    return {"functions": functions, "body": "\n".join(body),
            "memory_init": "\n".join(memory_init), "valve_speed": "\n".join(valve_speed),
            "locals": "\n".join(printer.declarations()),
            "constants": "\n".join(printer.constant_declarations())}


def render_step(spec: BoomSpec, tables: ScheduleTables, prefix: str) -> str:
    """The function block ``<prefix>_step`` (and its helper FUNCTIONs) for ``spec``: the
    zero-offset closed forms, or with geometry offsets the general law of the float C."""
    return render("st/step.st.j2", p=prefix, fb=f"{prefix}_step",
                  law=st_law(spec, tables, prefix), **step_context(spec, tables))


def build_st_package(spec: BoomSpec, options: ExportOptions | None = None) -> StPackage:
    """Generate the Structured Text for ``spec`` (which must carry a schedule): the lookup and
    the control step in one ``<prefix>.st``; float32 only."""
    options = options or ExportOptions()
    if options.storage != "float32":
        raise ExportError(f"Structured Text tables are REAL (float32); storage "
                          f"{options.storage!r} is only available for the C export")
    tables = build_tables(spec, options)
    prefix = c_identifier(options.prefix or spec.name)
    digest = options_digest(spec, options)
    how = digest_how(options)
    text = render_st(tables, prefix, spec.name, digest, how,
                     [(sha, name) for sha, name in input_hashes(options)]) + "\n" + render_step(
        spec, tables, prefix)
    return StPackage({f"{prefix}.st": text}, prefix, f"{prefix}_schedule", tables, digest, how,
                     step_name=f"{prefix}_step")
