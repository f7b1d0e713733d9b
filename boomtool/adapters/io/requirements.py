"""The spec's ``requirements`` section, read and written (:data:`specformat.REQUIREMENTS`).

Part of the spec reader (:mod:`boomtool.adapters.io.mapping`, which calls
:func:`read_requirements`); the keys, units and defaults come from the section tables.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from boomtool.adapters.io.reader import (
    Reader,
    _attrs,
    _build,
    _join,
    read_points,
    report,
    section_to_mapping,
)
from boomtool.core import spec_rules, specformat
from boomtool.core.errors import NO_VALUE
from boomtool.core.spec import (
    ChartPoint,
    CylindersSpec,
    JointSpec,
    LiftSpec,
    RequirementsSpec,
    StabilitySpec,
    StructureSpec,
)

#: At most this many chart points and support points (a data sheet, not a data dump).
MAX_CHART_POINTS = 200
MAX_SUPPORTS = 64


def read_factor(reader: Reader, data: Mapping, key: str, path: str, default: float) -> float | None:
    """A plain factor key (1 .. 100); absent: ``default``."""
    if key not in data or data[key] is None:
        return default
    full = _join(path, key)
    value = reader.number(data[key], full)
    if value is None:
        return None
    lo, hi = specformat.FACTOR_RANGE
    if not lo <= value <= hi:
        reader.problem(full, data[key], f"must be between {lo:g} and {hi:g}")
        return None
    return value


def read_requirements(reader: Reader, data: Mapping, path: str, lift: LiftSpec | None,
                      joints: Mapping[str, JointSpec]) -> RequirementsSpec | None:
    """The ``requirements`` section, every problem recorded in ``reader``."""
    section = specformat.REQUIREMENTS
    reader.check_keys(data, path, section.file_keys())
    n_before = len(reader.problems)
    values = reader.fields(section, data, path, check=False)
    factor = read_factor(reader, data, "dynamic_factor", path,
                         section.default(section.key("dynamic_factor")))
    chart = _read_chart(reader, data.get("load_chart"), _join(path, "load_chart"), lift,
                        joints.get("slew"))
    stability = None
    stab_data = reader.section(data, "stability", path, required=False)
    if stab_data is not None:
        stability = _read_stability(reader, stab_data, _join(path, "stability"))
    structure = None
    struct_data = reader.section(data, "structure", path, required=False)
    if struct_data is not None:
        structure = _read_parts(reader, struct_data, _join(path, "structure"),
                                specformat.STRUCTURE, specformat.LINK_SECTION)
    cylinders = CylindersSpec()
    cyl_data = reader.section(data, "cylinders", path, required=False)
    if cyl_data is not None:
        cylinders = _read_parts(reader, cyl_data, _join(path, "cylinders"),
                                specformat.CYLINDERS, specformat.CYLINDER_STROKE)
    if len(reader.problems) > n_before:
        return None
    band = values["height_band"]
    req = RequirementsSpec(load_chart=chart, height_band=None if band is None else tuple(band),
                           dynamic_factor=factor, stability=stability,  # type: ignore[arg-type]
                           structure=structure, cylinders=cylinders)
    return None if report(reader, path, data, spec_rules.requirements_issues(req, lift)) else req


def _read_chart(reader: Reader, data: object, path: str, lift: LiftSpec | None,
                slew: JointSpec | None) -> tuple[ChartPoint, ...]:
    if data is None:
        return ()
    if not isinstance(data, list):
        reader.problem(path, data, "must be a list of chart points")
        return ()
    if len(data) > MAX_CHART_POINTS:
        reader.problem(path, f"<{len(data)} points>", f"must have at most {MAX_CHART_POINTS} "
                       "points")
        return ()
    out = []
    for i, item in enumerate(data):
        p = f"{path}[{i}]"
        if not isinstance(item, Mapping):
            reader.problem(p, item, "must be a mapping with reach_m and payload_kg "
                           "(or moment_t_m)")
            continue
        n_before = len(reader.problems)
        values = reader.fields(specformat.CHART_POINT, item, p)
        if len(reader.problems) > n_before:
            continue
        attrs = _attrs(specformat.CHART_POINT, values)
        if attrs["sector"] is not None:
            attrs["sector"] = tuple(attrs["sector"])
        point = ChartPoint(**attrs)
        if not report(reader, p, item, spec_rules.chart_point_issues(
                point, slew, None if lift is None else lift.tool_mass)):
            out.append(point)
    return tuple(out)


def _read_stability(reader: Reader, data: Mapping, path: str) -> StabilitySpec | None:
    section = specformat.STABILITY
    reader.check_keys(data, path, section.file_keys())
    n_before = len(reader.problems)
    values = {k.name: reader.field(section, k, data, path) for k in section.quantities()
              if k.shape != "points"}
    margin = read_factor(reader, data, "margin", path, section.default(section.key("margin")))
    supports = read_points(reader, data, path, "supports", minimum=3, apart=0.0,
                           form="[x, y]", most=MAX_SUPPORTS)
    for name in ("vehicle_com", "slew_axis"):
        point = values[name]
        if point is not None and len(point) != 2:
            key = next((k for k in data if k.startswith(name + "_")), name + "_m")
            reader.problem(_join(path, key), data.get(key, NO_VALUE),
                           "must be a point [x, y] of two numbers")
    if len(reader.problems) > n_before:
        return None
    attrs = _attrs(section, values)
    attrs.update(vehicle_com=tuple(attrs["vehicle_com"]), slew_axis=tuple(attrs["slew_axis"]),
                 supports=supports, margin=margin)
    stab = StabilitySpec(**attrs)
    return None if report(reader, path, data, spec_rules.supports_issues(stab.supports)) \
        else stab


def _read_parts(reader: Reader, data: Mapping, path: str, section: specformat.Section,
                part: specformat.Section) -> Any:
    """``structure`` (boom and jib :class:`LinkSection` s) or ``cylinders`` (boom and jib
    :class:`CylinderStroke` s) with the section's own quantities and factors."""
    reader.check_keys(data, path, section.file_keys())
    n_before = len(reader.problems)
    parts = {}
    for name in ("boom", "jib"):
        item = reader.section(data, name, path, required=False)
        if item is not None:
            built = _build(reader, part, item, _join(path, name))
            if built is not None:
                parts[name] = built
    values = reader.fields(section, data, path, check=False)
    if section is specformat.STRUCTURE:
        factor = read_factor(reader, data, "safety_factor", path,
                             section.default(section.key("safety_factor")))
        if len(reader.problems) > n_before:
            return None
        if not parts:
            reader.problem(path, NO_VALUE, "needs boom or jib (or both): section_modulus and "
                           "yield_strength")
            return None
        return StructureSpec(sections=parts, safety_factor=factor)  # type: ignore[arg-type]
    if len(reader.problems) > n_before:
        return None
    return CylindersSpec(strokes=parts, **_attrs(section, values))


def requirements_to_mapping(req: RequirementsSpec) -> dict[str, Any]:
    """The section in preferred units (defaults written, for a self-explaining file)."""
    out: dict[str, Any] = {"dynamic_factor": req.dynamic_factor}
    if req.load_chart:
        out["load_chart"] = [section_to_mapping(specformat.CHART_POINT, p)
                             for p in req.load_chart]
    out.update(section_to_mapping(specformat.REQUIREMENTS, req))
    if req.stability is not None:
        out["stability"] = section_to_mapping(specformat.STABILITY, req.stability,
                                              plain={"margin": req.stability.margin})
    if req.structure is not None:
        out["structure"] = {
            **{name: section_to_mapping(specformat.LINK_SECTION, sec)
               for name, sec in req.structure.sections.items()},
            "safety_factor": req.structure.safety_factor}
    if req.cylinders != CylindersSpec():
        out["cylinders"] = {
            **{name: section_to_mapping(specformat.CYLINDER_STROKE, st)
               for name, st in req.cylinders.strokes.items()},
            **section_to_mapping(specformat.CYLINDERS, req.cylinders)}
    return out

