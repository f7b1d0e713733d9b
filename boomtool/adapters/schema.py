"""JSON Schema (draft 2020-12) of the YAML spec format, for editors and CI checks.

Generated from the table in :mod:`boomtool.core.specformat`, like the reader and writer in
:mod:`boomtool.adapters.io.mapping`: the same sections, keys, "required" and sign rules, upper
bounds and the jib and boom angle ranges. Every quantity is offered in each unit spelling that
:data:`boomtool.core.units.DIMENSIONS` lists (``lower_deg`` or ``lower_rad``), with "give exactly
one" (required) or "at most one" (optional) constraints, so the unit alternatives cannot drift.
Rules that tie fields together with arithmetic (lower < upper, equal band widths, waypoints in
reach, one slew angle per waypoint, ...) are beyond JSON Schema and are left to the reader,
which is the authority; a file valid here can still be refused by ``boomtool``.

Data only: the standard library, :mod:`boomtool.core.specformat` and :mod:`boomtool.core.units`.
``python -m boomtool.adapters.schema`` prints the schema as JSON.
"""

from __future__ import annotations

import json
from itertools import combinations
from typing import Any, NamedTuple

from boomtool.adapters.io.docs_tables import doc_rows
from boomtool.core import specformat
from boomtool.core.specformat import (
    FORMAT_VERSION,
    JOINT_KINDS,
    JOINT_MEANING,
    JOINT_RANGES,
    Key,
    Section,
    dimension,
    unit_keys,
)
from boomtool.core.units import DIMENSIONS

SCHEMA_ID = "https://boomtool.invalid/spec-1.schema.json"
DRAFT = "https://json-schema.org/draft/2020-12/schema"
__all__ = ["FORMAT_VERSION", "JOINT_KINDS", "JOINT_RANGES", "SCHEMA_ID", "spec_json_schema",
           "unit_keys", "unit_label"]
_UNIT_LABELS = {
    "pa": "Pa", "mpa": "MPa", "n": "N", "kn": "kN", "nm": "N·m", "knm": "kN·m", "per_s": "1/s",
    "m3_per_s": "m³/s", "l_per_min": "L/min", "m3_per_rad": "m³/rad", "m3_per_m": "m³/m",
    "cm3_per_rad": "cm³/rad", "cm3_per_m": "cm³/m", "l_per_rad": "L/rad", "l_per_m": "L/m",
    "m_per_s2": "m/s²", "rad_per_s2": "rad/s²",
    "deg_per_s2": "deg/s²", "t_m": "t·m", "kg_m": "kg·m", "m3": "m³", "cm3": "cm³",
    "mm3": "mm³",
}

Schema = dict[str, Any]


def unit_label(unit: str) -> str:
    """A readable unit for a key suffix: ``rad_per_s`` -> ``rad/s``, ``knm`` -> ``kN·m``."""
    return _UNIT_LABELS.get(unit, unit.replace("_per_", "/"))


# ----------------------------------------------------------------------------- building blocks

class Field(NamedTuple):
    """Properties of one field (all spellings of a quantity, or one plain key)."""

    properties: dict[str, Schema]
    required: bool

    @property
    def keys(self) -> list[str]:
        return list(self.properties)


def number(sign: str = "", low: float | None = None, high: float | None = None,
           high_inclusive: bool = True) -> Schema:
    """A number; sign "positive" (> 0) or "nonnegative" (>= 0); optional bounds (low
    inclusive, high inclusive unless ``high_inclusive`` is False)."""
    out: Schema = {"type": "number"}
    if sign == "positive":
        out["exclusiveMinimum"] = 0
    elif sign == "nonnegative":
        out["minimum"] = 0
    if low is not None:
        out["minimum"] = max(low, out.get("minimum", low))
    if high is not None:
        out["maximum" if high_inclusive else "exclusiveMaximum"] = high
    return out


def _shaped(item: Schema, shape: str) -> Schema:
    if shape == "number":
        return item
    if shape == "list":
        return {"type": "array", "minItems": 2, "items": item}
    pair = {"type": "array", "minItems": 2, "maxItems": 2, "items": item}
    if shape == "point":
        return pair
    if shape == "points":
        return {"type": "array", "minItems": 2, "items": pair}
    raise ValueError(shape)


_SHAPE_NOTE = {
    "number": "",
    "list": " A list of at least two numbers.",
    "point": " A point [u, v].",
    "points": " A list of at least two points.",
}


def quantity(base: str, dimension: str, meaning: str, *, required: bool = True,
             sign: str = "", shape: str = "number",
             si_range: tuple[float | None, float | None] | None = None,
             high_inclusive: bool = True) -> Field:
    """All spellings ``base_<unit>`` of one quantity, each with its unit in the description.

    si_range: bounds in SI (None = open), converted into each unit's bounds.
    """
    keys = unit_keys(base, dimension)
    props: dict[str, Schema] = {}
    for key, unit in keys.items():
        low = high = None
        if si_range is not None:
            factor = DIMENSIONS[dimension][unit]
            low = None if si_range[0] is None else si_range[0] / factor
            high = None if si_range[1] is None else si_range[1] / factor
        others = [k for k in keys if k != key]
        alt = f" Alternatives: {', '.join(others)}; give only one." if others else ""
        rule = {"positive": " Must be > 0.", "nonnegative": " Must be >= 0."}.get(sign, "")
        props[key] = {
            "description": f"{meaning} [{unit_label(unit)}].{_SHAPE_NOTE[shape]}{rule}"
                           f"{'' if required else ' Optional.'}{alt}",
            **_shaped(number(sign, low, high, high_inclusive), shape),
        }
    return Field(props, required)


def plain(key: str, schema: Schema, description: str, *, required: bool = True) -> Field:
    return Field({key: {"description": description, **schema}}, required)


def exactly_one(keys: list[str]) -> Schema:
    if len(keys) == 1:
        return {"required": keys}
    return {"oneOf": [{"required": [k]} for k in keys]}


def any_of(keys: list[str]) -> Schema:
    return {"anyOf": [{"required": [k]} for k in keys]}


def at_most_one(keys: list[str]) -> list[Schema]:
    if len(keys) < 2:
        return []
    return [{"not": {"anyOf": [{"required": [a, b]} for a, b in combinations(keys, 2)]}}]


def obj(description: str, fields: list[Field], *, constraints: list[Schema] | None = None,
        strict: bool = True) -> Schema:
    """An object of these fields: no other keys; required fields exactly once, others at most."""
    props: dict[str, Schema] = {}
    all_of: list[Schema] = []
    required: list[str] = []
    for field in fields:
        props.update(field.properties)
        if field.required and len(field.keys) == 1:
            required.append(field.keys[0])
        elif field.required:
            all_of.append(exactly_one(field.keys))
        else:
            all_of.extend(at_most_one(field.keys))
    out: Schema = {"type": "object", "description": description, "properties": props}
    if strict:
        out["additionalProperties"] = False
    if required:
        out["required"] = required
    all_of.extend(constraints or [])
    if all_of:
        out["allOf"] = all_of
    return out


def ref(name: str) -> Schema:
    return {"$ref": f"#/$defs/{name}"}


def nullable(schema: Schema, description: str) -> Schema:
    """``schema`` or null (the reader takes an empty value as an absent optional section)."""
    return {"description": description, "anyOf": [schema, {"type": "null"}]}


def optional_string(description: str) -> Schema:
    return {"type": ["string", "null"], "description": description + " Optional."}


# ----------------------------------------------------------------------------- from the table

def _sentence(text: str) -> str:
    """Capitalised, unless it starts with a symbol (``k in ...``, ``d0, ...``)."""
    return text[:1].upper() + text[1:] if text[1:2].isalpha() else text


def _default_note(section: Section, key: Key, kind: str | None) -> str:
    """"; default X" for an optional key (from the dataclass, or the table's docs text)."""
    if section.required(key):
        return ""
    row = doc_rows(Section(section.name, "", (key,), section.cls), (kind,))[0]
    text = row[2].removeprefix("no").strip(" ()")
    return f"; default {text}" if text and not text.startswith("one of") else ""


def key_field(section: Section, key: Key, *, kind: str | None = None, joint: str = "",
              schema: Schema | None = None, required: bool | None = None) -> Field:
    """The schema field of one key of the table; ``schema`` replaces a plain key's own."""
    need = section.required(key) if required is None else required
    meaning = (_sentence(key.meaning) + (f"; {key.rule}" if key.rule else "")
               + _default_note(section, key, kind))
    if key.dim is None:
        body = schema if schema is not None else dict(key.schema or {})
        if body.get("type") == ["string", "null"]:
            return Field({key.name: optional_string(_sentence(key.meaning) + ".")}, False)
        return plain(key.name, body, meaning + ".", required=need)
    low: float | None = None
    high: float | None = None
    inclusive = True
    if key.below is not None:
        high, inclusive = key.below[0], key.below[1]
    if joint in JOINT_RANGES and key.name in ("lower", "upper"):
        low, high = JOINT_RANGES[joint]
    return quantity(key.name, dimension(key.dim, kind), meaning, required=need, sign=key.sign,
                    shape=key.shape, high_inclusive=inclusive,
                    si_range=None if low is None and high is None else (low, high))


def table_fields(section: Section, *, kind: str | None = None, joint: str = "",
                 schemas: dict[str, Schema] | None = None, optional: bool = False) -> list[Field]:
    """Every key of ``section``; ``schemas``: schemas of plain keys (refs to definitions);
    ``optional``: every key optional (the form that overrides a URDF)."""
    schemas = schemas or {}
    return [key_field(section, key, kind=kind, joint=joint, schema=schemas.get(key.name),
                      required=False if optional else None) for key in section.keys]


def _fields(section: Section, **kw: Any) -> dict[str, Field]:
    return {key.name: f for key, f in zip(section.keys, table_fields(section, **kw), strict=True)}


# ----------------------------------------------------------------------------- sections

def joint(name: str) -> Schema:
    """A joint with every key optional (the form that may override a URDF joint)."""
    fields = _fields(specformat.JOINT, kind=JOINT_KINDS[name], joint=name, optional=True)
    s, p, n = (any_of(fields[k].keys) for k in ("speed", "speed_pos", "speed_neg"))
    not_both = {"not": {"allOf": [s, {"anyOf": [p, n]}]}}
    return obj(f"Joint {name}: {JOINT_MEANING[name]}. Give speed, or speed_pos and speed_neg, "
               "not both.", list(fields.values()), constraints=[not_both])


def joint_complete(name: str) -> Schema:
    """A joint without a URDF underneath: limits and speeds required."""
    fields = _fields(specformat.JOINT, kind=JOINT_KINDS[name], joint=name)
    s, p, n = (any_of(fields[k].keys) for k in ("speed", "speed_pos", "speed_neg"))
    return {"allOf": [ref(f"joint_{name}"), exactly_one(fields["lower"].keys),
                      exactly_one(fields["upper"].keys), {"anyOf": [s, {"allOf": [p, n]}]}]}


def _lengths() -> list[Field]:
    return [f for key, f in _fields(specformat.GEOMETRY).items()
            if specformat.GEOMETRY.required(specformat.GEOMETRY.key(key))]


def geometry() -> Schema:
    return obj(specformat.GEOMETRY.meaning, table_fields(specformat.GEOMETRY, optional=True))


def geometry_complete() -> Schema:
    return {"allOf": [ref("geometry"), *(exactly_one(f.keys) for f in _lengths())]}


def joints(complete: bool) -> Schema:
    suffix = "_complete" if complete else ""
    return obj("The four joints. All four, each with limits and speeds, are required unless "
               "geometry.urdf is given; then each is optional and overrides the URDF's joint.",
               [plain(name, ref(f"joint_{name}{suffix}"), f"Joint {name}: {JOINT_MEANING[name]}.",
                      required=complete) for name in JOINT_KINDS])


def cylinder() -> Schema:
    return obj(specformat.CYLINDER.meaning, table_fields(specformat.CYLINDER))


def torque_curve() -> Schema:
    fields = _fields(specformat.TORQUE_CURVE)
    t, p, n = (any_of(fields[k].keys) for k in ("torque", "torque_pos", "torque_neg"))
    return obj(specformat.TORQUE_CURVE.meaning, list(fields.values()),
               constraints=[{"anyOf": [t, {"allOf": [p, n]}]}])


def actuator() -> Schema:
    return obj("Actuator of a revolute joint: exactly one of cylinder or torque_curve.", [
        plain("cylinder", ref("cylinder"), "A hydraulic cylinder.", required=False),
        plain("torque_curve", ref("torque_curve"), "A tabulated torque curve.", required=False),
    ], constraints=[exactly_one(["cylinder", "torque_curve"])])


def link() -> Schema:
    return obj(specformat.LINK.meaning, table_fields(specformat.LINK))


def lift() -> Schema:
    actuators = obj("Actuators of the boom and jib joints (both required).", [
        plain(name, ref("actuator"), f"Actuator of the {name} joint.")
        for name in ("boom", "jib")])
    links = obj("Masses of the boom, jib and extension (all three required).", [
        plain(name, ref("link"), f"Mass and centre of mass of the {name}.")
        for name in ("boom", "jib", "extension")])
    return obj(specformat.LIFT.meaning, table_fields(
        specformat.LIFT, schemas={"actuators": actuators, "links": links}))


def circle_zone() -> Schema:
    return obj(specformat.CIRCLE_ZONE.meaning, table_fields(specformat.CIRCLE_ZONE))


def schedule_circles() -> Schema:
    zone = ref("circle_zone")
    return obj(specformat.SCHEDULE_CIRCLES.meaning, table_fields(
        specformat.SCHEDULE_CIRCLES,
        schemas={"upper": zone, "lower": nullable(zone, "Zone used for z < z_c.")}))


def schedule_table() -> Schema:
    # d3_m is a plain key: the reader reads the values in m only.
    return obj(specformat.SCHEDULE_TABLE.meaning, table_fields(specformat.SCHEDULE_TABLE))


def schedule() -> Schema:
    kinds = ("circles", "table")
    return {
        "type": "object",
        "description": "The d3 schedule: d3 as a function of the tip position (r, z).",
        "required": ["type"],
        "properties": {"type": {"enum": list(kinds), "description": "Schedule kind: circles "
                                "(two-circle zones) or table (grid)."}},
        "allOf": [{"if": {"properties": {"type": {"const": k}}, "required": ["type"]},
                   "then": ref(f"schedule_{k}")} for k in kinds],
    }


def cycle() -> Schema:
    return obj(specformat.CYCLE.meaning, table_fields(specformat.CYCLE))


def control() -> Schema:
    return obj(specformat.CONTROL.meaning, table_fields(specformat.CONTROL))


def displacement(kind: str) -> Schema:
    return obj(f"Oil volume of a {kind} joint's actuator per unit motion, each direction.",
               table_fields(specformat.DISPLACEMENT, kind=kind))


def hydraulics() -> Schema:
    disp = obj("Per-joint displacements; boom and jib may instead come from their cylinders "
               "in lift.actuators.", [
        plain(name, ref(f"displacement_{kind}"), f"Displacement of the {name} actuator.",
              required=False) for name, kind in JOINT_KINDS.items()])
    return obj(specformat.HYDRAULICS.meaning,
               table_fields(specformat.HYDRAULICS, schemas={"displacement": disp}))


def hanging_load() -> Schema:
    return obj(specformat.HANGING_LOAD.meaning, table_fields(specformat.HANGING_LOAD))


def requirements() -> Schema:
    """The ``requirements`` section and its parts (:data:`specformat.REQUIREMENTS`)."""
    chart = {"type": "array", "items": ref("chart_point")}
    parts = {"load_chart": chart, "stability": ref("stability"),
             "structure": ref("structure"), "cylinders": ref("cylinders")}
    return obj(specformat.REQUIREMENTS.meaning,
               table_fields(specformat.REQUIREMENTS, schemas=parts))


def chart_point() -> Schema:
    section = specformat.CHART_POINT
    fields = table_fields(section)
    one = [k for f in fields for k in f.keys if k.startswith(("payload_", "moment_"))]
    return obj(section.meaning, fields, constraints=[exactly_one(one)])


def _parts(section: specformat.Section, part: str) -> Schema:
    return obj(section.meaning, table_fields(section, schemas={
        name: ref(part) for name in ("boom", "jib")}))


def metadata() -> Schema:
    return obj(specformat.METADATA.meaning, table_fields(specformat.METADATA))


def definitions() -> dict[str, Schema]:
    defs: dict[str, Schema] = {
        "metadata": metadata(),
        "geometry": geometry(),
        "geometry_complete": geometry_complete(),
        "joints": joints(complete=False),
        "joints_complete": joints(complete=True),
    }
    for name in JOINT_KINDS:
        defs[f"joint_{name}"] = joint(name)
        defs[f"joint_{name}_complete"] = joint_complete(name)
    defs.update({
        "lift": lift(), "actuator": actuator(), "cylinder": cylinder(),
        "torque_curve": torque_curve(), "link": link(), "schedule": schedule(),
        "schedule_circles": schedule_circles(), "schedule_table": schedule_table(),
        "circle_zone": circle_zone(), "cycle": cycle(), "control": control(),
        "hydraulics": hydraulics(), "hanging_load": hanging_load(),
        "requirements": requirements(), "chart_point": chart_point(),
        "stability": obj(specformat.STABILITY.meaning, table_fields(specformat.STABILITY)),
        "structure": _parts(specformat.STRUCTURE, "link_section"),
        "link_section": obj(specformat.LINK_SECTION.meaning,
                            table_fields(specformat.LINK_SECTION)),
        "cylinders": _parts(specformat.CYLINDERS, "cylinder_stroke"),
        "cylinder_stroke": obj(specformat.CYLINDER_STROKE.meaning,
                               table_fields(specformat.CYLINDER_STROKE)),
        "displacement_revolute": displacement("revolute"),
        "displacement_prismatic": displacement("prismatic"),
    })
    return defs


def spec_json_schema() -> dict:
    """The JSON Schema of a boomtool YAML spec (format version 1); a fresh dict on every call."""
    sections = {name: nullable(ref(name), _sentence(specformat.TOP.key(name).meaning) + ".")
                for name in ("lift", "schedule", "control", "hydraulics", "hanging_load",
                             "requirements")}
    sections.update(
        metadata=ref("metadata"), geometry=ref("geometry"),
        joints=nullable(ref("joints"), "The four joints."),
        cycles={"type": ["array", "null"], "items": ref("cycle")})
    top = obj("A boomtool spec: a 4-DOF hydraulic knuckle boom (slew, boom, jib, extension). "
              "Quantities carry their unit in the key (lower_deg, speed_rad_per_s, ...).",
              table_fields(specformat.TOP, schemas=sections))
    # Without geometry.urdf there is nothing underneath: lengths, all joints and their limits.
    top["if"] = {"properties": {"geometry": {"type": "object", "required": ["urdf"]}},
                 "required": ["geometry"]}
    top["else"] = {"required": ["joints"],
                   "properties": {"geometry": ref("geometry_complete"),
                                  "joints": ref("joints_complete")}}
    return {
        "$schema": DRAFT,
        "$id": SCHEMA_ID,
        "title": f"boomtool spec, format version {FORMAT_VERSION}",
        **top,
        "$defs": definitions(),
    }


if __name__ == "__main__":
    print(json.dumps(spec_json_schema(), indent=2, ensure_ascii=False))
