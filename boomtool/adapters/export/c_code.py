"""C99 code for the ECU: header, source and data files from a fitted spec (jinja2 templates in
``templates/c``). Deterministic: the same spec and options give the same bytes."""

from __future__ import annotations

import hashlib
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from boomtool.adapters.export.calibration import cal_context
from boomtool.adapters.export.law_c import print_c
from boomtool.adapters.export.law_print import law_text
from boomtool.adapters.export.options import ExportOptions
from boomtool.adapters.export.step_constants import (
    Constant,
    law_options,
    pump_constants,
    step_constants,
)
from boomtool.adapters.templating import render
from boomtool.core import control
from boomtool.core.control.law_source import parse_law
from boomtool.core.errors import ExportError
from boomtool.core.schedule import make_schedule
from boomtool.core.spec import GEOMETRY_OFFSETS, BoomSpec
from boomtool.core.table_design import design_tables, table_domain
from boomtool.core.tables import (
    TABLE_NAMES,
    FixedTables,
    ScheduleTables,
    fixed_axis,
    fixed_error_bound,
    fixed_tables,
    grid_in_mm,
)
from boomtool.core.version import __version__

C_KEYWORDS = {
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else",
    "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long", "register",
    "restrict", "return", "short", "signed", "sizeof", "static", "struct", "switch", "typedef",
    "union", "unsigned", "void", "volatile", "while",
}


@dataclass(frozen=True)
class CPackage:
    """Generated files {name: text} and what they were made from."""

    files: dict[str, str]
    prefix: str
    tables: ScheduleTables
    fixed: FixedTables | None
    spec_sha256: str
    fixed_bounds: dict[str, float] = field(default_factory=dict)
    #: how to reproduce spec_sha256 (for headers); the package's template context
    digest_how: str = ""
    context: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def table_bytes(self) -> int:
        return 3 * self.tables.cells * (2 if self.fixed is not None else 4)


def c_identifier(name: str, limit: int = 24) -> str:
    """A valid, lowercase C identifier derived from any string."""
    ident = re.sub(r"[^a-z0-9_]", "_", name.lower()).strip("_")
    ident = re.sub(r"_+", "_", ident)[:limit].rstrip("_") or "boom"
    if ident[0].isdigit() or ident in C_KEYWORDS:
        ident = "b_" + ident
    return ident


def comment_text(text: str, limit: int = 120) -> str:
    """Any string made safe inside a C block comment: printable ASCII, no comment delimiters,
    no trigraphs (``??/`` is a backslash under -std=c99 and would splice the next line)."""
    safe = "".join(ch if 32 <= ord(ch) < 127 else "_" for ch in text)
    safe = safe.replace("*/", "* /").replace("/*", "/ *").replace("\\", "/")
    return re.sub(r"\?(?=\?)", "? ", safe[:limit])


def c_float(value: float) -> str:
    """A float32 literal that reads back exactly (%.9g) with the f suffix."""
    if not np.isfinite(value):
        raise ExportError(f"cannot export a non-finite number ({value!r})")
    text = f"{float(np.float32(value)):.9g}"
    if not any(ch in text for ch in ".e"):
        text += ".0"
    return text + "f"


def spec_digest(spec: BoomSpec, spec_bytes: bytes | None = None,
                inputs: tuple[tuple[str, bytes], ...] = ()) -> str:
    """The provenance hash. Of several input files (``inputs``: a spec and the URDF it names):
    SHA-256 of their ``sha256sum`` listing ("<hex>  <name>" lines, in order), which
    ``sha256sum spec.yaml boom.urdf | sha256sum`` reproduces; of one file, SHA-256 of its bytes
    (``sha256sum <file>``); for a spec not read from a file, of its canonical YAML."""
    if len(inputs) > 1:
        return hashlib.sha256(input_listing(inputs).encode("utf-8")).hexdigest()
    if inputs:
        return hashlib.sha256(inputs[0][1]).hexdigest()
    if spec_bytes is not None:
        return hashlib.sha256(spec_bytes).hexdigest()
    from boomtool.adapters.io.loader import spec_to_yaml

    return hashlib.sha256(spec_to_yaml(spec).encode("utf-8")).hexdigest()


def input_listing(inputs: tuple[tuple[str, bytes], ...]) -> str:
    """The ``sha256sum`` listing of the input files: "<hex>  <name>\\n" per file."""
    return "".join(f"{hashlib.sha256(data).hexdigest()}  {name}\n" for name, data in inputs)


def input_hashes(options: ExportOptions) -> list[tuple[str, str]]:
    """(sha256, name) of every input file ``options`` names (comment-safe names)."""
    return [(hashlib.sha256(data).hexdigest(), comment_text(name, 80))
            for name, data in options.spec_inputs]


def options_digest(spec: BoomSpec, options: ExportOptions) -> str:
    """:func:`spec_digest` of what ``options`` says the spec was made from."""
    return spec_digest(spec, options.spec_bytes, options.spec_inputs)


def digest_how(options: ExportOptions) -> str:
    """How to reproduce the provenance hash, for headers."""
    if len(options.spec_inputs) > 1:
        names = " ".join(comment_text(name, 60) for name, _ in options.spec_inputs)
        return f"= sha256sum {names} | sha256sum (every input file)"
    if options.spec_inputs:
        name = comment_text(options.spec_inputs[0][0], 80)
        return f"= sha256sum {name} (the spec file's bytes)"
    if options.spec_bytes is not None and options.spec_file:
        return f"= sha256sum {comment_text(options.spec_file, 80)} (the spec file's bytes)"
    return "of the spec's canonical YAML (the spec was not read from a file)"


def bound_description(tables: ScheduleTables) -> str:
    """How the d3 error bound was obtained, for provenance headers."""
    if tables.node_values == "minimax":
        return ("minimax node values, bound certified on a sub-grid\n *              (sampled "
                f"nodes: a-priori h^2/8 bound {tables.a_priori_bound_m * 1000:.3g} mm)")
    return "sampled node values, a-priori h^2/8 curvature bound"


def build_tables(spec: BoomSpec, options: ExportOptions) -> ScheduleTables:
    if spec.schedule is None:
        raise ExportError(f"{spec.name}: the spec has no d3 schedule to export; run "
                          f"`boomtool fit` first")
    schedule = make_schedule(spec.schedule)
    r_range, z_range = table_domain(spec)
    tables = design_tables(schedule, r_range, z_range, options.tolerance, options.max_bytes,
                           options.storage, options.node_values,
                           pow2=options.pow2_spacing and options.storage == "int16")
    for name in TABLE_NAMES:
        if not np.all(np.isfinite(tables.table(name))):
            raise ExportError(f"{spec.name}: the {name} table has non-finite values")
    return tables


def _rows(values: np.ndarray, fmt, per_line: int = 6) -> list[str]:
    flat = [fmt(v) for v in values.ravel()]  # r-major: ravel of (nr, nz)
    lines = []
    for i in range(0, len(flat), per_line):
        chunk = flat[i:i + per_line]
        last = i + per_line >= len(flat)
        lines.append(", ".join(chunk) + ("" if last else ","))
    return lines


def refuse_offsets(spec: BoomSpec, variant: str) -> None:
    """Raise ExportError if ``spec``'s geometry has an offset: for export variants (``variant``,
    e.g. "int16 control step") whose step has the zero-offset closed
    forms only. The message names the first non-zero geometry field."""
    for name in GEOMETRY_OFFSETS:
        value = getattr(spec.geometry, name)
        if value != 0.0:
            raise ExportError(
                f"{spec.name}: geometry.{name}_m = {value:g} m: the {variant} supports only the "
                f"paper's geometry without offsets (every geometry offset 0); the float32 C "
                f"export handles offsets")


def build_c_package(spec: BoomSpec, options: ExportOptions | None = None) -> CPackage:
    """Generate the C files for ``spec`` (which must carry a schedule)."""
    options = options or ExportOptions()
    if options.storage not in ("float32", "int16"):
        raise ExportError(f"unknown storage {options.storage!r}; use float32 or int16")
    if options.pow2_spacing and options.storage != "int16":
        raise ExportError("--pow2-spacing applies to the integer lookup: use it with "
                          "--fixed int16")
    tables = build_tables(spec, options)
    prefix = c_identifier(options.prefix or spec.name)
    digest = options_digest(spec, options)
    fixed = fixed_tables(tables) if options.storage == "int16" else None
    header = f"{prefix}.h"
    common = {
        "version": __version__, "boom_comment": comment_text(spec.name),
        "spec_sha256": digest, "digest_how": digest_how(options),
        "inputs": input_hashes(options),
        "r": tables.r, "z": tables.z, "cells": tables.cells,
        "bound_m": tables.error_bound_m, "bound_kind": bound_description(tables),
        "achieved_m": tables.achieved_error_m, "jump_count": tables.jump_count,
        "clip_m": tables.d3_clip,
        "p": prefix, "P": prefix.upper(), "header": header, "guard": f"{prefix.upper()}_H",
        "fixed": fixed is not None,
        **package_context(spec, tables, prefix, digest, fixed is not None),
    }
    bounds: dict[str, float] = {}
    if fixed is None:
        common["ctype"] = "float"
        model = control.ControllerConstants.from_spec(spec)
        common["valve_model"] = model.valve_model  # the memory's valve state (boom.h)
        common["valve_dead_band"] = any(model.valve_dead_band)
        common["scaling"] = "none (IEEE 754 binary32)"
        common["fixed_bound_line"] = ""
        fmt_value: Callable[[Any], str] = c_float
        table_values = {name: tables.table(name) for name in TABLE_NAMES}
        common["d3_clip"] = tuple(c_float(v) for v in tables.d3_clip)
    else:
        bounds = fixed_error_bound(tables, fixed)
        common["ctype"] = "int16_t"
        common["valve_model"] = common["valve_dead_band"] = False  # refused (check_supported)
        common["formats"] = fixed.formats
        common["scaling"] = ("int16 Q formats: " + ", ".join(
            f"{n} {fixed.formats[n].name} (LSB {fixed.formats[n].lsb:.3g})" for n in TABLE_NAMES)
            + "; weights Q15; nodes rounded to nearest (ties away from 0), interpolation to "
            "nearest (ties up); no division")
        common["fixed_bound_line"] = (
            "\n *              int16 lookup vs float bilinear: d3 <= "
            f"{bounds['d3'] * 1000:.3g} mm, gradients <= "
            f"{max(bounds['d3_dr'], bounds['d3_dz']):.3g}")
        fmt_value = str
        table_values = {name: fixed.raw[name] for name in TABLE_NAMES}
        common["d3_clip"] = tuple(str(v) for v in fixed.d3_clip_raw)
    comments = {"d3": "extension d3 [m]", "d3_dr": "dd3/dr [1], analytic",
                "d3_dz": "dd3/dz [1], analytic"}
    table_ctx = [{"name": name, "comment": comments[name] + (
        f", {fixed.formats[name].name}" if fixed is not None else ""),
        "rows": _rows(table_values[name], fmt_value)} for name in TABLE_NAMES]
    files = {
        header: render("c/boom.h.j2", file=header, **common),
        f"{prefix}_data.c": render("c/boom_data.c.j2", file=f"{prefix}_data.c",
                                   tables=table_ctx, **common),
    }
    if fixed is None:
        files[f"{prefix}.c"] = render("c/boom.c.j2", file=f"{prefix}.c",
                                      c=c_constants(spec, tables), pump=c_pump(spec),
                                      law=c_law(spec, tables, prefix), **common)
    else:
        axes = {"r": fixed_axis(tables.r, "r"), "z": fixed_axis(tables.z, "z")}
        pow2 = all(a.shift is not None for a in axes.values())
        if options.pow2_spacing and not pow2:
            raise ExportError("--pow2-spacing: the grid's steps are not powers of two mm")
        files[f"{prefix}.c"] = render("c/boom_fixed.c.j2", file=f"{prefix}.c",
                                      mm=grid_in_mm(tables), ax=axes,
                                      pow2=options.pow2_spacing, **common)
        files.update(fixed_step_files(spec, tables, fixed, options.pow2_spacing, common))
        common["fx_step"] = True
        common["pump_left_out"] = spec.hydraulics is not None
    harness = render("c/harness.c.j2", **common)
    files["verify/harness.c"] = harness
    return CPackage(files, prefix, tables, fixed, digest, bounds, common["digest_how"], common)


def fixed_step_files(spec: BoomSpec, tables: ScheduleTables, fixed: FixedTables, pow2: bool,
                     common: dict) -> dict[str, str]:
    """``<prefix>_step.h`` and ``<prefix>_step.c``: the integer-only control step
    (:mod:`boomtool.adapters.export.fixed_step`); ExportError for what it does not implement."""
    from boomtool.adapters.export.fixed_step import step_context

    fx = step_context(spec, tables, fixed, pow2)
    p = common["p"]
    return {f"{p}_step.h": render("c/boom_fixed_step.h.j2", file=f"{p}_step.h", **common, **fx),
            f"{p}_step.c": render("c/boom_fixed_step.c.j2", file=f"{p}_step.c", **common, **fx)}


def package_context(spec: BoomSpec, tables: ScheduleTables, prefix: str, digest: str,
                    fixed: bool) -> dict:
    """Template context of the conventions, the calibratable constants and the EPK."""
    model = control.PumpModel.from_spec(spec)
    return cal_context(spec, tables, prefix, digest, __version__, c_float, fixed,
                       None if model is None else model.flow)


def c_literal(value: Constant) -> str | bool:
    """A step constant (:mod:`boomtool.adapters.export.step_constants`) in C: float32
    literals (a per-joint tuple as a list), a switch as itself, None as nothing."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return value
    if isinstance(value, tuple):
        return ", ".join(c_float(v) for v in value)
    return c_float(value)


def c_constants(spec: BoomSpec, tables: ScheduleTables) -> dict[str, str | bool]:
    """The step's constants as C literals, for ``templates/c/boom.c.j2``."""
    return {key: c_literal(v) for key, v in step_constants(spec, tables).items()}


def c_law(spec: BoomSpec, tables: ScheduleTables, prefix: str) -> str:
    """The law's functions for ``spec`` as C (boomtool/core/control/step.law)."""
    law = parse_law(law_text(), law_options(spec, tables))
    return print_c(law, prefix).rstrip("\n")


def c_pump(spec: BoomSpec) -> dict | None:
    """The pump model's constants for the C (None without hydraulics)."""
    pump = pump_constants(spec)
    if pump is None:
        return None
    return {"flow": c_float(pump.flow), "types": ", ".join(f"{k}U" for k in pump.kinds),
            "data": [", ".join(c_float(v) for v in row) for row in pump.rows]}
