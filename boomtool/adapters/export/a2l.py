"""ASAM MCD-2 MC (A2L, ASAP2 1.71) description of the exported schedule tables, so a
calibration tool (CANape, INCA) can show and tune them: one MAP characteristic per table with two
fixed axes, a record layout per storage type and conversion methods from raw to physical values
(templates in ``templates/a2l``). Deterministic: the same spec and options give the same bytes.

Storage order. The tables are stored r-major, ``table[ir * nz + iz]``: z varies fastest. ASAP2
draws a MAP with the X axis across (one column per X point) and the Y axis down (one row per Y
point); ``FNC_VALUES ... ROW_DIR`` stores the values row by row, i.e. all X points of the first Y
point, then of the second: the X index varies fastest, offset(ix, iy) = (iy * nx + ix) * size.
``COLUMN_DIR`` stores column by column: the Y index varies fastest. So we declare

* the first AXIS_DESCR (X) = z with nz points, the second (Y) = r with nr points, and
* ``FNC_VALUES 1 <type> ROW_DIR DIRECT``,

which gives offset(ir, iz) = (ir * nz + iz) * size, the C and ST layout. A calibration tool then
shows each table as the C source prints it: one row per r node, z across.

Axes are ``FIX_AXIS`` with ``FIX_AXIS_PAR_DIST offset distance count``, whose parameters are
integers: the raw axis unit is the millimetre (the grid lies on whole millimetres, see
:func:`boomtool.core.table_design.choose_grid`) and the axis COMPU_METHOD turns raw mm into m.

Conversion direction. A RAT_FUNC maps physical to internal: internal = (a·p² + b·p + c) /
(d·p² + e·p + f). For a Q format with ``frac`` fractional bits, raw = p · 2^frac, so
``COEFFS 0 2^frac 0 0 0 1``; for float tables ``COEFFS 0 1 0 0 0 1`` (identity); for the axes
``COEFFS 0 1000 0 0 0 1`` (raw mm = 1000 · m).

Limits. LOWER_LIMIT/UPPER_LIMIT are the physical range of the table's Q format, ±32767 / 2^frac
(the quantiser never produces −32768), so for int16 they are within the integer range; the float
tables get the same range, so switching storage keeps the limits.

Addresses are placeholders (0x0) with ``SYMBOL_LINK "<symbol>" 0`` so a linker-map or ELF tool
(e.g. ``a2ltool --elffile ... --update``) can fill them in.
"""

from __future__ import annotations

import math

import numpy as np

from boomtool.adapters.export.c_code import CPackage
from boomtool.adapters.export.calibration import cal_segment_bytes
from boomtool.adapters.export.st import StPackage, provenance_comment, st_comment_text
from boomtool.adapters.templating import render
from boomtool.core.errors import ExportError
from boomtool.core.spec import JOINT_NAMES
from boomtool.core.tables import (
    TABLE_NAMES,
    Axis,
    FixedTables,
    QFormat,
    ScheduleTables,
    q_format_for,
)
from boomtool.core.version import __version__

#: ASAP2 data type and record layout name for each storage type.
A2L_TYPES = {"float32": "FLOAT32_IEEE", "int16": "SWORD"}

TABLE_TEXT = {"d3": ("extension d3 of the boom schedule", "m"),
              "d3_dr": ("dd3/dr: gradient of d3 along the reach r (analytic)", "m/m"),
              "d3_dz": ("dd3/dz: gradient of d3 along the height z (analytic)", "m/m")}


def a2l_string(text: str, limit: int = 120) -> str:
    """Any string made safe inside an A2L quoted string and comment: printable ASCII, no quote,
    backslash or comment delimiters."""
    return st_comment_text(text, limit).replace('"', "'")


def a2l_number(value: float) -> str:
    """A number that reads back exactly (shortest repr), integers without a point."""
    value = float(value)
    if not math.isfinite(value):
        raise ExportError(f"cannot describe a non-finite number ({value!r}) in A2L")
    if value == int(value) and abs(value) < 2**53:
        return str(int(value))
    return repr(value)


def _axis_mm(axis: Axis, name: str) -> tuple[int, int]:
    """(start, step) of ``axis`` in whole millimetres; ExportError if it is not on them."""
    start, step = axis.start * 1000.0, axis.step * 1000.0
    start_mm, step_mm = round(start), round(step)
    if abs(start - start_mm) > 1e-6 or abs(step - step_mm) > 1e-6 or step_mm <= 0:
        raise ExportError(f"the {name} axis (start {axis.start!r} m, step {axis.step!r} m) is "
                          f"not on whole millimetres, which FIX_AXIS_PAR_DIST needs")
    return start_mm, step_mm


def _axis_ctx(axis: Axis, name: str) -> dict:
    start_mm, step_mm = _axis_mm(axis, name)
    return {"name": name, "count": axis.count, "offset": start_mm, "distance": step_mm,
            "lower": a2l_number(start_mm / 1000.0),
            "upper": a2l_number((start_mm + step_mm * (axis.count - 1)) / 1000.0)}


#: physical unit -> internal (SI) per physical unit, for the constants' COMPU_METHODs
UNIT_FACTORS = {"deg": math.pi / 180.0, "deg/s": math.pi / 180.0,
                "deg/s^2": math.pi / 180.0, "L/min": 1.0 / 60000.0, "%": 0.01}

#: measurement variables of the float C: (symbol suffix, count, A2L type, unit per element,
#: (lower, upper) physical, text); per-joint units follow the joint order
_JOINT_POS_UNITS = ("deg", "deg", "deg", "m")
_JOINT_SPEED_UNITS = ("deg/s", "deg/s", "deg/s", "m/s")
MEASUREMENTS = (
    ("q", 4, "FLOAT32_IEEE", _JOINT_POS_UNITS, (-1000.0, 1000.0), "input joint position"),
    ("cmd", 3, "FLOAT32_IEEE", ("m/s", "m/s", "deg/s"), (-100.0, 100.0),
     "input command (r_dot, z_dot, slew_rate)"),
    ("speed", 4, "FLOAT32_IEEE", _JOINT_SPEED_UNITS, (-1000.0, 1000.0), "output joint speed"),
    ("scale", 1, "FLOAT32_IEEE", ("1",), (0.0, 1.0), "scale applied to the tip command"),
    ("d3_schedule", 1, "FLOAT32_IEEE", ("m",), (-100.0, 100.0), "d3 set-point of the schedule"),
    ("saturated", 1, "UBYTE", ("1",), (0.0, 255.0), "bit i: joint i at its speed limit"),
    ("blocked", 1, "UBYTE", ("1",), (0.0, 255.0), "bit i: a position limit stopped joint i"),
    ("flags", 1, "UBYTE", ("1",), (0.0, 255.0), "1 NaN, 2 clipped, 4 singular, 8 input invalid"),
)
MEASUREMENT_NAMES = {0: ("slew", "boom", "jib", "extension"), 1: ("r_dot", "z_dot", "slew_rate")}
#: bytes of the measurement variables (RAM segment)
RAM_BYTES = 4 * (4 + 3 + 4 + 1 + 1) + 3


def _compu_name(prefix: str, unit: str) -> str:
    return f"CM_{prefix}_" + "".join(ch if ch.isalnum() else "_" for ch in unit)


def _physical(unit: str, si: float) -> float:
    return si / UNIT_FACTORS.get(unit, 1.0)


def calibration_a2l_context(prefix: str, params, epk: str, cal_bytes: int,
                            measurements: bool, curves=()) -> dict:
    """A2L context of the calibratable constants (one VALUE per element, SYMBOL_LINK with the
    element's byte offset), the valve flow curves (one CURVE per joint and direction, X axis
    the flow fraction in %), the measurement variables, their COMPU_METHODs and the EPK."""
    units: set[str] = set()
    values, meas, curve_ctx = [], [], []
    for c in curves:
        units.update(("mA", "%"))
        points = len(c.rows[0])
        for k, joint in enumerate(JOINT_NAMES):
            curve_ctx.append({"name": f"{prefix}_{c.name}_{joint}", "symbol": f"{prefix}_{c.name}",
                              "offset": 4 * points * k, "compu": _compu_name(prefix, "mA"),
                              "axis_compu": _compu_name(prefix, "%"), "points": points,
                              "distance": 100 // (points - 1),
                              "text": a2l_string(f"{joint}: {c.text}"),
                              "lower": "0", "upper": "2000"})
    for c in params:
        for k in range(c.count):
            unit = c.units[k]
            units.add(unit)
            suffix = f"_{c.element_names[k]}" if c.element_names[k] else ""
            lo, hi = (_physical(unit, v) for v in c.limits[k])
            values.append({"name": f"{prefix}_{c.name}{suffix}", "symbol": f"{prefix}_{c.name}",
                           "offset": 4 * k, "compu": _compu_name(prefix, unit),
                           "text": a2l_string(f"{c.text} [{unit}]"),
                           "lower": a2l_number(lo), "upper": a2l_number(hi)})
    if measurements:
        for name, count, datatype, m_units, (lo, hi), text in MEASUREMENTS:
            size = 4 if datatype == "FLOAT32_IEEE" else 1
            labels = MEASUREMENT_NAMES[0 if count == 4 else 1] if count > 1 else ("",)
            for k in range(count):
                unit = m_units[k]
                units.add(unit)
                suffix = f"_{labels[k]}" if labels[k] else ""
                meas.append({"name": f"{prefix}_m_{name}{suffix}", "symbol": f"{prefix}_m_{name}",
                             "offset": size * k, "datatype": datatype,
                             "compu": _compu_name(prefix, unit), "bit_mask": "",
                             "text": a2l_string(f"{text} [{unit}]"),
                             "lower": a2l_number(lo), "upper": a2l_number(hi)})
            if name == "flags":
                meas.append({"name": f"{prefix}_m_singular", "symbol": f"{prefix}_m_flags",
                             "offset": 0, "datatype": datatype, "compu": _compu_name(prefix, "1"),
                             "bit_mask": "0x4", "text": "singular flag (bit 2 of flags)",
                             "lower": "0", "upper": "1"})
    compu = [{"name": _compu_name(prefix, u), "unit": u,
              "coeff": a2l_number(UNIT_FACTORS.get(u, 1.0)), "format": "%10.6",
              "text": f"internal SI = {a2l_number(UNIT_FACTORS.get(u, 1.0))} * physical [{u}]"}
             for u in sorted(units)]
    return {"values": values, "measurements": meas, "compu": compu, "epk": epk,
            "cal_bytes": cal_bytes, "ram_bytes": RAM_BYTES, "curves": curve_ctx}


def _physical_limits(name: str, values: np.ndarray, clip: tuple[float, float]
                     ) -> tuple[float, float]:
    """A float table's calibration limits in its physical unit: d3 [m] within the schedule's
    clip range (the extension's) and the values it holds; a gradient [1] within ±1.25 × its
    largest magnitude (2 significant digits, up), at least ±0.01."""
    if name == "d3":
        return (min(float(clip[0]), float(values.min())), max(float(clip[1]),
                                                               float(values.max())))
    top = max(1.25 * float(np.max(np.abs(values))), 0.01)
    digits = 10.0 ** (math.floor(math.log10(top)) - 1)
    top = math.ceil(top / digits) * digits
    return -top, top


def render_a2l(tables: ScheduleTables, prefix: str, boom_name: str, digest: str,
               symbols: dict[str, str], fixed: FixedTables | None = None,
               fixed_bounds: dict | None = None, extra_flags: str = "--a2l",
               calibration: dict | None = None, digest_how: str = "") -> str:
    """The A2L text for ``tables``; ``symbols`` maps each table name to the symbol its
    SYMBOL_LINK names; ``fixed`` selects the int16 description (else float32); calibration:
    :func:`calibration_a2l_context` (constants, measurements, EPK and memory segments)."""
    storage = "float32" if fixed is None else "int16"
    file = f"{prefix}.a2l"
    characteristics = []
    for name in TABLE_NAMES:
        values = tables.table(name)
        if not np.all(np.isfinite(values)):
            raise ExportError(f"{boom_name!r}: the {name} table has non-finite values")
        fmt: QFormat = q_format_for(values) if fixed is None else fixed.formats[name]
        limit = 32767 / fmt.scale
        lower, upper = -limit, limit
        if fixed is None:  # physical limits: what the table holds and, for d3, its clip range
            lower, upper = _physical_limits(name, values, tables.d3_clip)
        text, unit = TABLE_TEXT[name]
        characteristics.append({
            "name": f"{prefix}_{name}_table", "symbol": a2l_string(symbols[name], 200),
            "text": text, "unit": unit, "compu": f"CM_{prefix}_{name}",
            "coeff": a2l_number(1.0 if fixed is None else fmt.scale),
            "q": "" if fixed is None else f", {fmt.name}",
            "lower": a2l_number(lower), "upper": a2l_number(upper),
            "read_only": name != "d3"})
    return render(
        "a2l/schedule.a2l.j2",
        provenance=provenance_comment(file, boom_name, digest, tables, fixed, fixed_bounds,
                                      extra_flags=extra_flags, digest_how=digest_how),
        version=__version__, p=prefix, boom=a2l_string(boom_name), storage=storage,
        datatype=A2L_TYPES[storage], layout=f"RL_{prefix}_{A2L_TYPES[storage]}_ROW_DIR",
        x_axis=_axis_ctx(tables.z, "z"), y_axis=_axis_ctx(tables.r, "r"),
        characteristics=characteristics,
        **(calibration or {"values": [], "measurements": [], "compu": [], "epk": "",
                           "curves": []}),
    )


def a2l_for_c(boom_name: str, pkg: CPackage) -> str:
    """The A2L for a C package: SYMBOL_LINKs name the C tables ``<prefix>_<table>_table``."""
    symbols = {name: f"{pkg.prefix}_{name}_table" for name in TABLE_NAMES}
    ctx = pkg.context
    entry = 4 if pkg.fixed is None else 2
    params = ctx.get("cal_params", [])
    curves = ctx.get("cal_curves", [])
    cal = calibration_a2l_context(
        pkg.prefix, params, ctx.get("epk", ""),
        cal_segment_bytes(pkg.tables, params, entry, ctx.get("epk_len", 0), curves),
        measurements=pkg.fixed is None, curves=curves) if ctx else None
    return render_a2l(pkg.tables, pkg.prefix, boom_name, pkg.spec_sha256, symbols, pkg.fixed,
                      pkg.fixed_bounds, extra_flags="--a2l", calibration=cal,
                      digest_how=pkg.digest_how)


def a2l_for_st(boom_name: str, pkg: StPackage) -> str:
    """The A2L for the Structured Text: SYMBOL_LINKs name ``<fb>.<TABLE>`` (the constants of
    the function block; prefix the instance path of the application when linking)."""
    symbols = {name: f"{pkg.fb_name}.{name.upper()}_TABLE" for name in TABLE_NAMES}
    return render_a2l(pkg.tables, pkg.prefix, boom_name, pkg.spec_sha256, symbols,
                      extra_flags="--target st --a2l", digest_how=pkg.digest_how)
