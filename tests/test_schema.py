"""The JSON Schema of the spec format: valid, accepts the bundled booms, refuses wrong specs,
and agrees with the reader (boomtool.adapters.io.mapping) key by key, so the two cannot drift
apart."""

from __future__ import annotations

import copy
import dataclasses
import functools
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from boomtool.adapters.io import docs_tables
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.io.mapping import (
    FORMAT_VERSION,
    TOP_KEYS,
    joint_keys,
    spec_from_mapping,
    spec_to_mapping,
)
from boomtool.adapters.schema import JOINT_KINDS, SCHEMA_ID, spec_json_schema
from boomtool.core import specformat, units
from boomtool.core.errors import SpecError
from boomtool.core.spec import GEOMETRY_OFFSETS, ControlSpec, LiftSpec

from .spec_compare import assert_specs_close

jsonschema = pytest.importorskip("jsonschema")

ROOT = Path(__file__).resolve().parent.parent
BOOMS = ROOT / "booms"
YAML_FILES = sorted(p for p in BOOMS.iterdir() if p.suffix in (".yaml", ".yml"))
HARVESTER = BOOMS / "harvester-long-reach.yaml"
PAPER = BOOMS / "paper-forwarder.yaml"
PROBE = "zz_not_a_key"
#: Keys mapping.py's key check lets through but does not read (reported, not fixed): the schema
#: leaves them out. Keyed by schema definition.
KNOWN_UNREAD: dict[str, set[str]] = {}  # keys the reader accepts but does not read


@pytest.fixture(scope="module")
def schema() -> dict:
    return spec_json_schema()


@pytest.fixture(scope="module")
def validator(schema):
    return jsonschema.Draft202012Validator(schema)


def load(path: Path) -> dict:
    """The file's mapping, a fresh copy each time (callers edit it; parsed once per path)."""
    return copy.deepcopy(_parsed(path))


@functools.cache
def _parsed(path: Path) -> dict:
    return yaml.safe_load(path.read_text(encoding="utf-8"))


def table_mapping() -> dict:
    """The harvester with a grid schedule instead of the circles."""
    data = load(HARVESTER)
    data["schedule"] = {"type": "table", "r_start_m": 0.0, "r_stop_m": 10.0, "r_count": 5,
                        "z_start_m": -2.0, "z_stop_m": 4.0, "z_count": 4,
                        "d3_m": [[0.0, 0.4, 0.8, 1.2] for _ in range(5)]}
    return data


def hydraulics_mapping() -> dict:
    """The harvester with a pump: displacements for the slew, jib and extension (the boom's
    comes from its cylinder)."""
    data = load(HARVESTER)
    data["hydraulics"] = {"pump_flow_l_per_min": 120, "displacement": {
        "slew": {"pos_l_per_rad": 0.45, "neg_l_per_rad": 0.4},
        "jib": {"pos_cm3_per_rad": 2500, "neg_cm3_per_rad": 1800},
        "extension": {"pos_l_per_m": 3.12, "neg_l_per_m": 1.86}}}
    return data


def hanging_load_mapping() -> dict:
    """The harvester with a 2.5 m, 800 kg load hanging from its tip."""
    data = load(HARVESTER)
    data["hanging_load"] = {"length_m": 2.5, "mass_kg": 800}
    return data


def requirements_mapping() -> dict:
    """The harvester with every part of a requirements section."""
    data = load(HARVESTER)
    data["requirements"] = {
        "dynamic_factor": 1.2, "height_band_m": [0.0, 2.0],
        "load_chart": [{"reach_m": 5.0, "payload_kg": 900, "sector_deg": [-60, 60]},
                       {"reach_m": 8.0, "moment_t_m": 12.0}],
        "stability": {"vehicle_mass_kg": 15000, "vehicle_com_m": [0.5, 0.0],
                      "supports_m": [[2, 1.4], [-2, 1.4], [-2, -1.4], [2, -1.4]],
                      "slew_axis_m": [0.2, 0.0], "slew_zero_deg": 90, "margin": 1.3},
        "structure": {"boom": {"section_modulus_cm3": 900, "yield_strength_mpa": 700},
                      "jib": {"section_modulus_cm3": 500, "yield_strength_mpa": 690},
                      "safety_factor": 1.6},
        "cylinders": {"boom": {"stroke_mm": 900, "closed_length_mm": 1500},
                      "dead_length_m": 0.2}}
    return data


def errors(validator, data) -> list[str]:
    return [e.message for e in validator.iter_errors(data)]


# ----------------------------------------------------------------------------- the schema itself

def test_schema_is_valid_draft_2020_12(schema):
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["$id"] == SCHEMA_ID
    assert schema["title"]


def test_schema_is_fresh_and_json_serialisable(schema):
    other = spec_json_schema()
    assert other == schema and other is not schema
    out = subprocess.run([sys.executable, "-m", "boomtool.adapters.schema"], capture_output=True,
                         text=True, check=True, cwd=ROOT)
    assert json.loads(out.stdout) == schema


def test_schema_module_imports_only_the_standard_library():
    code = ("import sys, boomtool.adapters.schema; "
            "bad = [m for m in ('numpy', 'scipy', 'yaml', 'jsonschema') if m in sys.modules]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def _all_properties(node):
    if isinstance(node, dict):
        for key, value in node.get("properties", {}).items():
            yield key, value
        for key, value in node.items():
            if key not in ("if", "then", "else", "not"):  # constraints, not declarations
                yield from _all_properties(value)
    elif isinstance(node, list):
        for value in node:
            yield from _all_properties(value)


def test_every_property_has_a_description(schema):
    missing = [key for key, prop in _all_properties(schema) if "description" not in prop]
    assert not missing


def test_unit_alternatives_come_from_units(schema):
    props = schema["$defs"]["joint_boom"]["properties"]
    for unit in units.DIMENSIONS["angle"]:
        assert f"lower_{unit}" in props
    for unit in units.DIMENSIONS["angular_speed"]:
        assert f"speed_pos_{unit}" in props
    pressure = schema["$defs"]["cylinder"]["properties"]
    assert {f"relief_pressure_{u}" for u in units.DIMENSIONS["pressure"]} <= set(pressure)
    assert "[bar]" in pressure["relief_pressure_bar"]["description"]
    assert schema["$defs"]["schedule"]["properties"]["type"]["enum"] == ["circles", "table"]


# ----------------------------------------------------------------------------- bundled booms

@pytest.mark.parametrize("path", YAML_FILES, ids=lambda p: p.name)
def test_bundled_boom_validates(validator, path):
    assert errors(validator, load(path)) == []


def test_harvester_loads_and_has_both_actuator_kinds():
    spec = spec_from_mapping(load(HARVESTER), str(HARVESTER))
    kinds = {type(a).__name__ for a in spec.lift.actuators.values()}
    assert kinds == {"Cylinder", "TorqueCurve"}
    assert spec.schedule.upper.r_centre != spec.schedule.lower.r_centre
    assert {c.name for c in spec.cycles} == {"fell-near", "fell-far"}
    assert not spec.joints["boom"].symmetric


def test_documented_example_is_valid(validator):
    """The commented example in docs/spec-format.md passes the schema and the reader."""
    text = (ROOT / "docs" / "spec-format.md").read_text(encoding="utf-8")
    section = text.split("## A complete, commented example", 1)[1]
    example = yaml.safe_load(section.split("```yaml", 1)[1].split("```", 1)[0])
    assert errors(validator, example) == []
    spec = spec_from_mapping(example, "docs/spec-format.md")
    assert spec.joints["boom"].speed_pos > spec.joints["boom"].speed_neg


def test_urdf_geometry_makes_lengths_and_joints_optional(validator):
    data = {"metadata": {"name": "x"}, "geometry": {"urdf": "boom.urdf"}}
    assert errors(validator, data) == []
    data["joints"] = {"boom": {"speed_pos_rad_per_s": 0.3, "speed_neg_rad_per_s": 0.2}}
    data["geometry"]["boom_length_m"] = 4.0
    assert errors(validator, data) == []
    no_urdf = {"metadata": {"name": "x"}, "geometry": {"boom_length_m": 4.0},
               "joints": data["joints"]}
    assert errors(validator, no_urdf)


# ----------------------------------------------------------------------------- wrong specs

def _set(path: str, value):
    def mutate(data):
        *parents, last = path.split(".")
        node = data
        for key in parents:
            node = node[int(key)] if isinstance(node, list) else node[key]
        node[last] = value
    return mutate


def _delete(path: str):
    def mutate(data):
        *parents, last = path.split(".")
        node = data
        for key in parents:
            node = node[key]
        del node[last]
    return mutate


def _table_d3_mm(data):
    table = table_mapping()["schedule"]
    table["d3_mm"] = [[v * 1e3 for v in row] for row in table.pop("d3_m")]
    data["schedule"] = table


BAD = {
    "unknown top key": _set("colour", "red"),
    "unknown joint key": _set("joints.boom.lower_degs", 10),
    "string for a number": _set("geometry.boom_length_m", "3.7"),
    "boolean for a number": _set("joints.boom.upper_deg", True),
    "wrong schedule type": _set("schedule.type", "spline"),
    "schedule without type": _delete("schedule.type"),
    "two spellings": _set("joints.jib.lower_rad", 0.1),
    "speed and speed_pos": _set("joints.slew.speed_pos_deg_per_s", 10),
    "missing joint": _delete("joints.extension"),
    "missing limit": _delete("joints.boom.lower_deg"),
    "missing length": _delete("geometry.jib_length_m"),
    "negative length": _set("geometry.boom_length_m", -3.7),
    "zero speed": _set("joints.jib.speed_rad_per_s", 0),
    "jib beyond 180 deg": _set("joints.jib.upper_deg", 190),
    "boom beyond -180 deg": _set("joints.boom.lower_deg", -200),
    "point of three numbers": _set("lift.actuators.boom.cylinder.base_m", [1.0, 2.0, 3.0]),
    "both actuator kinds": _set("lift.actuators.boom.torque_curve",
                                {"position_deg": [0, 90], "torque_nm": [1e5, 1e5]}),
    "missing links": _delete("lift.links"),
    "missing jib actuator": _delete("lift.actuators.jib"),
    "one waypoint": _set("cycles.0.waypoints_m", [[1.5, 1.0]]),
    "scalar slew": _set("cycles.0.slew_deg", 0),
    "blank name": _set("metadata.name", "   "),
    "format version 2": _set("boomtool_spec", 2),
    "negative gain": _set("control.tracking_gain_per_s", -1),
    "table with d3_mm": _table_d3_mm,
}


@pytest.mark.parametrize("name", list(BAD))
def test_wrong_spec_fails_schema_and_reader(validator, paper_mapping, name):
    BAD[name](paper_mapping)
    assert errors(validator, paper_mapping), f"schema accepted: {name}"
    with pytest.raises(SpecError):
        spec_from_mapping(paper_mapping, "bad.yaml")


def _asymmetric_slew(data):
    slew = data["joints"]["slew"]
    del slew["speed_deg_per_s"]
    slew.update(speed_pos_deg_per_s=40, speed_neg_deg_per_s=30)


@pytest.mark.parametrize(("path", "value"), [("joints.boom.lower_deg", [8, 9]),
                                           ("lift.extension_force_n", [1.0, 2.0]),
                                           ("lift.actuators.boom.cylinder.bore_mm", [140, 150])])
def test_schema_refuses_a_list_for_a_scalar(validator, paper_mapping, path, value):
    """The reader reads any quantity given as a list element-wise, and then crashes or builds a
    spec with a list in a scalar field (reported); the schema allows lists only where lists
    belong."""
    _set(path, value)(paper_mapping)
    assert errors(validator, paper_mapping)


GOOD = {
    "empty optional sections": lambda d: d.update(lift=None, control=None, cycles=None),
    "empty optional strings": _set("metadata.notes", None),
    "speed in mm/s": lambda d: d["joints"]["extension"].update(
        speed_mm_per_s=d["joints"]["extension"].pop("speed_m_per_s") * 1e3),
    "speed_pos and speed_neg": _asymmetric_slew,
    "torque in both directions": _set("lift.actuators.jib", {"torque_curve": {
        "position_deg": [0, 90, 180], "torque_knm": [80, 120, 80]}}),
    "lower zone omitted": _delete("schedule.lower"),
    "table schedule": lambda d: d.update(schedule=table_mapping()["schedule"]),
}


@pytest.mark.parametrize("name", list(GOOD))
def test_variants_pass_schema_and_reader(validator, paper_mapping, name):
    GOOD[name](paper_mapping)
    assert errors(validator, paper_mapping) == []
    spec_from_mapping(paper_mapping, "good.yaml")


# ----------------------------------------------------------------------------- drift

def split_key(key: str) -> tuple[str, str, str] | None:
    """(base, dimension, unit) of a quantity key, by the longest unit suffix; None if none."""
    best = None
    for dimension, table in units.DIMENSIONS.items():
        for unit in table:
            if key.endswith(f"_{unit}") and (best is None or len(unit) > len(best[2])):
                best = (key[: -len(unit) - 1], dimension, unit)
    return best


def _node(data, path: tuple):
    for key in path:
        data = data[key]
    return data


#: schema definition -> (base mapping factory, path in the mapping, object in the spec)
SECTIONS = {
    **{f"joint_{name}": (lambda: load(HARVESTER), ("joints", name),
                         lambda s, n=name: s.joints[n]) for name in JOINT_KINDS},
    "geometry": (lambda: load(HARVESTER), ("geometry",), lambda s: s.geometry),
    "lift": (lambda: load(HARVESTER), ("lift",), lambda s: s.lift),
    "cylinder": (lambda: load(HARVESTER), ("lift", "actuators", "boom", "cylinder"),
                 lambda s: s.lift.actuators["boom"]),
    "torque_curve": (lambda: load(HARVESTER), ("lift", "actuators", "jib", "torque_curve"),
                     lambda s: s.lift.actuators["jib"]),
    "link": (lambda: load(HARVESTER), ("lift", "links", "extension"),
             lambda s: s.lift.links["extension"]),
    "schedule_circles": (lambda: load(HARVESTER), ("schedule",), lambda s: s.schedule),
    "circle_zone": (lambda: load(HARVESTER), ("schedule", "lower"), lambda s: s.schedule.lower),
    "schedule_table": (table_mapping, ("schedule",), lambda s: s.schedule),
    "cycle": (lambda: load(HARVESTER), ("cycles", 0), lambda s: s.cycles[0]),
    "control": (lambda: load(HARVESTER), ("control",), lambda s: s.control),
    "metadata": (lambda: load(HARVESTER), ("metadata",), lambda s: s.metadata),
    "hydraulics": (hydraulics_mapping, ("hydraulics",), lambda s: s.hydraulics),
    "hanging_load": (hanging_load_mapping, ("hanging_load",), lambda s: s.hanging_load),
    "requirements": (requirements_mapping, ("requirements",), lambda s: s.requirements),
    "chart_point": (requirements_mapping, ("requirements", "load_chart", 0),
                    lambda s: s.requirements.load_chart[0]),
    "stability": (requirements_mapping, ("requirements", "stability"),
                  lambda s: s.requirements.stability),
    "structure": (requirements_mapping, ("requirements", "structure"),
                  lambda s: s.requirements.structure),
    "link_section": (requirements_mapping, ("requirements", "structure", "jib"),
                     lambda s: s.requirements.structure.sections["jib"]),
    "cylinders": (requirements_mapping, ("requirements", "cylinders"),
                  lambda s: s.requirements.cylinders),
    "cylinder_stroke": (requirements_mapping, ("requirements", "cylinders", "boom"),
                        lambda s: s.requirements.cylinders.strokes["boom"]),
    "displacement_revolute": (hydraulics_mapping, ("hydraulics", "displacement", "jib"),
                              lambda s: s.hydraulics.displacement["jib"]),
    "displacement_prismatic": (hydraulics_mapping, ("hydraulics", "displacement", "extension"),
                               lambda s: s.hydraulics.displacement["extension"]),
}
#: Where a quantity lands in the spec object when its name differs.
ATTRIBUTE = {"accel": "accel_max", "speed": "speed_pos", "torque": "torque_pos", "d3": "values"}
#: Partners that must come together (a half pair falls back to nothing without a URDF).
PAIRS = {"speed_pos": "speed_neg", "speed_neg": "speed_pos",
         "torque_pos": "torque_neg", "torque_neg": "torque_pos", "decel": "accel"}
#: Alternatives that exclude each other.
GROUPS = {"speed": ("speed", "speed_pos", "speed_neg"), "payload": ("payload", "moment"),
          "torque": ("torque", "torque_pos", "torque_neg")}
#: SI sample values for quantities the base mapping does not contain.
#: (A new optional field needs no entry: DEFAULT_SAMPLE fits every sign and bound of the table.)
DEFAULT_SAMPLE = 0.25
SAMPLES = {"gravity": 9.8, "tracking_share": 2.0, "decel": 2.5, "moment": 2.0e4}


def _si_value(section: dict, base: str, dimension: str):
    """SI value of ``base`` in ``section`` (any spelling), or None."""
    for key, value in section.items():
        parsed = split_key(key)
        if parsed and parsed[0] == base and parsed[1] == dimension:
            factor = units.DIMENSIONS[dimension][parsed[2]]
            return (np.asarray(value, dtype=float) * factor).tolist()
    return None


def _drop(section: dict, bases: set[str]) -> None:
    for key in list(section):
        parsed = split_key(key)
        if parsed and parsed[0] in bases:
            del section[key]


def _schema_keys(schema, name: str) -> set[str]:
    return set(schema["$defs"][name]["properties"])


def _quantity_cases(schema):
    for name in SECTIONS:
        for key in sorted(_schema_keys(schema, name)):
            if split_key(key) is not None:
                yield name, key


def _in_unit(value, factor):
    return (np.asarray(value, dtype=float) / factor).tolist()


@pytest.mark.parametrize(("section", "key"), list(_quantity_cases(spec_json_schema())))
def test_every_schema_key_is_read_by_mapping(section, key):
    """Write the section's quantity in this spelling; the reader must take it, in the right
    unit."""
    factory, path, target = SECTIONS[section]
    data = factory()
    node = _node(data, path)
    base, dimension, unit = split_key(key)
    group = next((g for g in GROUPS.values() if base in g), (base,))
    sample = None
    for other in (base, *group):  # a value from the base mapping, preferably the same quantity
        sample = _si_value(node, other, dimension)
        if sample is not None:
            break
    sample = SAMPLES.get(base, DEFAULT_SAMPLE) if sample is None else sample
    _drop(node, set(group))
    if base in PAIRS:  # the quantity it needs is written in the same unit below
        _drop(node, set(next((g for g in GROUPS.values() if PAIRS[base] in g),
                             (PAIRS[base],))))
    factor = units.DIMENSIONS[dimension][unit]
    node[key] = _in_unit(sample, factor)
    if base in PAIRS:
        node[f"{PAIRS[base]}_{unit}"] = _in_unit(sample, factor)
    spec = spec_from_mapping(data, f"{section}:{key}")
    obj = target(spec)
    got = getattr(obj, base if hasattr(obj, base) else ATTRIBUTE.get(base, base), None)
    if base in ("r_start", "r_stop", "z_start", "z_stop"):
        axis = getattr(target(spec), f"{base[0]}_axis")
        got = axis[0] if base.endswith("start") else axis[-1]
    assert np.allclose(np.asarray(got, dtype=float), np.asarray(sample, dtype=float),
                       rtol=1e-12, atol=1e-12), (key, got, sample)


def _mapping_keys(section: str) -> set[str]:
    """The keys mapping.py accepts in a section, from its own "unknown key" message."""
    factory, path, _ = SECTIONS[section]
    data = factory()
    node = _node(data, path)
    node[PROBE] = 1
    where = ".".join(f"[{p}]" if isinstance(p, int) else p for p in path).replace(".[", "[")
    with pytest.raises(SpecError) as info:
        spec_from_mapping(data, "probe")
    rules = [p.rule for p in info.value.problems if p.path == f"{where}.{PROBE}"]
    assert len(rules) == 1, [str(p) for p in info.value.problems]
    return set(rules[0].split("valid keys: ", 1)[1].split(", "))


@pytest.mark.parametrize("section", list(SECTIONS))
def test_schema_and_mapping_accept_the_same_keys(schema, section):
    expected = _mapping_keys(section) - KNOWN_UNREAD.get(section, set())
    assert _schema_keys(schema, section) == expected


def test_joint_keys_match_mapping(schema):
    for name, kind in JOINT_KINDS.items():
        assert _schema_keys(schema, f"joint_{name}") == joint_keys(kind)


def test_top_level_and_nested_key_sets(schema):
    assert set(schema["properties"]) == TOP_KEYS
    lift = schema["$defs"]["lift"]["properties"]
    assert set(lift["actuators"]["properties"]) == {"boom", "jib"}
    assert set(lift["links"]["properties"]) == {"boom", "jib", "extension"}
    assert set(schema["$defs"]["actuator"]["properties"]) == {"cylinder", "torque_curve"}
    assert set(schema["$defs"]["joints"]["properties"]) == set(JOINT_KINDS)


def test_joint_range_bounds_match_the_reader(paper_mapping, validator):
    """The schema's jib/boom bounds sit exactly at the reader's: 180 deg passes, just over fails."""
    jib = paper_mapping["joints"]["jib"]
    jib["upper_deg"] = 180
    assert errors(validator, paper_mapping) == []
    spec_from_mapping(copy.deepcopy(paper_mapping), "edge.yaml")
    del jib["upper_deg"]
    jib["upper_rad"] = math.pi + 1e-9
    assert errors(validator, paper_mapping)
    with pytest.raises(SpecError):
        spec_from_mapping(paper_mapping, "over.yaml")


# ----------------------------------------------------------------------------- round trips

SPEC_FILES = sorted(p for p in BOOMS.iterdir() if p.suffix in (".yaml", ".yml", ".urdf"))


@pytest.mark.parametrize("path", SPEC_FILES, ids=lambda p: p.name)
def test_written_spec_validates_and_reads_back_equal(validator, path):
    """Every bundled boom (YAML or URDF): what the writer writes passes the schema and reads
    back to the same spec, also through YAML text."""
    spec = load_spec(path)
    data = spec_to_mapping(spec)
    assert errors(validator, data) == []
    assert_specs_close(spec_from_mapping(data, "again"), spec)
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    assert_specs_close(spec_from_mapping(yaml.safe_load(text), "again.yaml"), spec)


def _respell(node, draw):
    """``node`` with every quantity key in a unit drawn from its dimension (values converted)."""
    if isinstance(node, list):
        return [_respell(item, draw) for item in node]
    if not isinstance(node, dict):
        return node
    out = {}
    for key, value in node.items():
        parsed = split_key(key) if key != "d3_m" else None
        if parsed is None:
            out[key] = _respell(value, draw)
            continue
        base, dimension, unit = parsed
        new = draw(st.sampled_from(sorted(units.DIMENSIONS[dimension])))
        factor = units.DIMENSIONS[dimension][unit] / units.DIMENSIONS[dimension][new]
        out[f"{base}_{new}"] = (np.asarray(value, dtype=float) * factor).tolist()
    return out


_SMALL = st.one_of(st.just(0.0), st.floats(1e-3, 0.8), st.floats(-0.8, -1e-3))
_RATE = st.floats(0.05, 3.0)


def _zero_or(low: float, high: float):
    """0 or a number in [low, high] (never a denormal, which the reader refuses)."""
    return st.just(0.0) | st.floats(low, high)


@functools.lru_cache(maxsize=1)
def _pumped_harvester():
    return spec_from_mapping(hydraulics_mapping(), "harvester+pump")


@st.composite
def random_specs(draw):
    """The harvester with random offsets, speeds, limits' extras, control, lift scalars and a
    pump (no cycles: their reach depends on the offsets' maths)."""
    from dataclasses import replace

    base = _pumped_harvester()
    geometry = replace(base.geometry, **{k: draw(_SMALL) for k in GEOMETRY_OFFSETS})
    joints = {}
    for name, joint in base.joints.items():
        accel = draw(st.none() | st.floats(0.1, 50.0))
        decel = None if accel is None else draw(st.none() | st.floats(0.1, 80.0))
        span = joint.upper - joint.lower
        joints[name] = replace(
            joint, speed_pos=draw(_RATE), speed_neg=draw(st.just(None) | _RATE) or joint.speed_neg,
            accel_max=accel, decel_max=decel,
            braking_zone=draw(st.just(0.0) | st.floats(1e-3 * span, 0.5 * span)),
            valve_lag=draw(_zero_or(1e-3, 0.5)), valve_dead_band=draw(_zero_or(1e-3, 0.9)),
            valve_delay=draw(_zero_or(1e-3, 0.2)))
    control = ControlSpec(tracking_gain=draw(_zero_or(0.01, 100.0)),
                          tracking_share=draw(_zero_or(0.01, 5.0)),
                          dead_band=draw(_zero_or(1e-3, 0.9)), expo=draw(_zero_or(1e-3, 1.0)),
                          tip_accel=draw(st.none() | st.floats(0.1, 10.0)),
                          tip_jerk=draw(st.none() | st.floats(0.1, 50.0)))
    lift = replace(base.lift, tool_mass=draw(_zero_or(0.1, 2000.0)),
                   gravity=draw(st.floats(9.7, 9.9)))
    pump = replace(base.hydraulics, pump_flow=draw(st.floats(1e-4, 0.01)))
    return replace(base, geometry=geometry, joints=joints, control=control, lift=lift,
                   hydraulics=pump, cycles=()), draw


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_specs())
def test_random_specs_round_trip_in_any_unit(validator, case):
    """Written, a random spec passes the schema and reads back equal; so does the same file with
    every quantity respelled in a random unit of its dimension."""
    spec, draw = case
    data = spec_to_mapping(spec)
    assert errors(validator, data) == []
    assert_specs_close(spec_from_mapping(data, "random.yaml"), spec)
    respelled = _respell(data, draw)
    assert errors(validator, respelled) == []
    assert_specs_close(spec_from_mapping(respelled, "respelled.yaml"), spec, rel=1e-9)


# ----------------------------------------------------------------------------- the table

#: Dataclass fields that no key of their section holds directly.
STRUCTURAL = {"joint": {"name", "kind"}, "schedule_table": {"r_axis", "z_axis", "type"},
              "schedule_circles": {"type"}, "structure": {"sections"},
              "cylinders": {"strokes"}}


@pytest.mark.parametrize("name", [n for n, s in specformat.SECTIONS.items() if s.cls])
def test_every_dataclass_field_is_in_the_table(name):
    """A field added to spec.py without its key in specformat fails here."""
    section = specformat.SECTIONS[name]
    fields = {f.name for f in dataclasses.fields(section.cls)}
    keyed = {k.field for k in section.keys if k.field}
    assert keyed <= fields, keyed - fields
    assert fields - keyed == STRUCTURAL.get(name, set())


def test_defaults_come_from_the_dataclasses(schema):
    lift = specformat.LIFT
    assert lift.default(lift.key("gravity")) == LiftSpec.__dataclass_fields__["gravity"].default
    gravity = schema["$defs"]["lift"]["properties"]["gravity_m_per_s2"]["description"]
    assert "default 9.81" in gravity
    gain = schema["$defs"]["control"]["properties"]["tracking_gain_per_s"]["description"]
    assert f"default {ControlSpec().tracking_gain:g}" in gain
    assert FORMAT_VERSION == specformat.FORMAT_VERSION == schema["properties"][
        "boomtool_spec"]["const"]


def test_docs_key_tables_are_generated():
    """docs/spec-format.md holds every generated table, up to date (regenerate with
    ``python -m boomtool.adapters.io.docs_tables``)."""
    text = (ROOT / "docs" / "spec-format.md").read_text(encoding="utf-8")
    assert set(docs_tables.blocks(text)) == set(docs_tables.docs_tables())
    assert docs_tables.update(text) == text, "run: python -m boomtool.adapters.io.docs_tables"
    units_table = docs_tables.units_table()
    for dimension in units.DIMENSIONS:
        assert f"| {dimension.replace('_', ' ')} |" in units_table


def test_docs_check_command_reports_a_stale_file(tmp_path):
    stale = tmp_path / "spec-format.md"
    stale.write_text("x\n<!-- BEGIN generated: control -->\nold\n<!-- END generated: control -->\n")
    check = [sys.executable, "-m", "boomtool.adapters.io.docs_tables", "--check", str(stale)]
    assert subprocess.run(check, cwd=ROOT, capture_output=True).returncode == 1
    subprocess.run([*check[:3], str(stale)], cwd=ROOT, check=True, capture_output=True)
    assert subprocess.run(check, cwd=ROOT, capture_output=True).returncode == 0
    assert "tracking_gain_<gain>" in stale.read_text()
