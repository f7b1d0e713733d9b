"""Build a :class:`BoomSpec` from a plain mapping (parsed YAML), collecting every problem.

Three steps as everywhere in boomtool: the caller parses the file, this module walks the mapping
and records each problem with its field path, and only a problem-free mapping is constructed.
Quantities carry their unit in the key (``speed_rad_per_s``, ``lower_deg``,
``relief_pressure_bar``); see :mod:`boomtool.core.units`. The reverse, :func:`spec_to_mapping`,
writes preferred units.

Sections, keys, dimensions, defaults, signs and bounds come from the table in
:mod:`boomtool.core.specformat` (:meth:`Reader.fields`, :func:`section_to_mapping`); what remains
here is structure (nested sections, the two speed and torque forms, list shapes, URDF
fallbacks). Rules relating several fields are in :mod:`boomtool.core.spec_rules`; :func:`report`
turns their issues into problems quoting the file's keys and units.
"""

from __future__ import annotations

import difflib
import math
import unicodedata
from collections.abc import Mapping
from typing import Any

import numpy as np

from boomtool.core import spec_rules, specformat, units
from boomtool.core.errors import NO_VALUE, Problem, SpecError, quoted
from boomtool.core.spec import (
    JOINT_NAMES,
    BoomSpec,
    CircleSchedule,
    CircleZone,
    ControlSpec,
    Cycle,
    Cylinder,
    Displacement,
    Geometry,
    HangingLoad,
    HydraulicsSpec,
    JointSpec,
    LiftSpec,
    LinkMass,
    Metadata,
    TableSchedule,
    TorqueCurve,
)
from boomtool.core.spec_rules import Issue
from boomtool.core.specformat import FORMAT_VERSION, MISSING, Key, Section, dimension

_MISSING = MISSING
#: Most nodes per axis of a table schedule (the fit writes at most 256).
MAX_TABLE_COUNT = 1000
#: Most waypoints per cycle.
MAX_WAYPOINTS = 1000
#: Longest name or text field [characters].
MAX_TEXT = 10_000
#: Bidirectional-text controls (they reorder what a reader sees: "Trojan source").
_BIDI = set("\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")


def text_rule(text: str, multiline: bool = False) -> str | None:
    """Why ``text`` cannot be a name (control characters, lone surrogates, unassigned code
    points, line separators, bidirectional controls, over MAX_TEXT long); None if it can.
    ``multiline`` allows newlines and tabs."""
    if len(text) > MAX_TEXT:
        return f"must be at most {MAX_TEXT} characters long"
    for i, ch in enumerate(text):
        if multiline and ch in "\n\t":
            continue
        kind = unicodedata.category(ch)
        if kind in ("Cc", "Cs", "Cn", "Zl", "Zp") or ch in _BIDI:
            what = {"Cc": "a control character", "Cs": "a lone surrogate"}.get(
                kind, "an invisible or unassigned character")
            return (f"must not contain {what} (U+{ord(ch):04X} at position {i + 1}); names "
                    f"end up in C, HTML, XML and terminals")
    return None


class Reader:
    """Walks a parsed mapping, converting units and recording problems with their paths."""

    def __init__(self, source: str):
        self.source = source
        self.problems: list[Problem] = []

    def problem(self, path: str, value: object, rule: str) -> None:
        self.problems.append(Problem(self.source, path, value, rule))

    def section(self, data: Mapping, key: str, path: str, required: bool = True) -> dict | None:
        """The mapping at ``data[key]``; None (with a problem if required) when absent or wrong."""
        full = _join(path, key)
        if key not in data or data[key] is None:
            if required:
                self.problem(full, NO_VALUE, "is required")
            return None
        value = data[key]
        if not isinstance(value, Mapping):
            self.problem(full, value, f"must be a mapping, not {_type_name(value)}")
            return None
        return dict(value)

    def check_keys(self, data: Mapping, path: str, allowed: set[str] | list[str]) -> None:
        """A problem for every key of ``data`` not in ``allowed`` (typos are errors), with the
        nearest valid key when one is close."""
        for key in data:
            if key not in allowed:
                choices = ", ".join(sorted(allowed))
                near = difflib.get_close_matches(str(key), sorted(allowed), n=1, cutoff=0.6)
                hint = f"did you mean {near[0]}? " if near else ""
                self.problem(_join(path, str(key)), data[key],
                             f"unknown key; {hint}valid keys: {choices}")

    def number(
        self,
        value: object,
        path: str,
        *,
        positive: bool = False,
        nonnegative: bool = False,
    ) -> float | None:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.problem(path, value, f"must be a number, not {_type_name(value)}")
            return None
        if isinstance(value, int) and abs(value) > 10**300:
            self.problem(path, value, "is out of range (more than 10^300)")
            return None
        number = float(value)
        if not math.isfinite(number):
            self.problem(path, value, "must be a finite number (no NaN or infinity)")
            return None
        if positive and number <= 0:
            self.problem(path, value, "must be greater than zero")
            return None
        if nonnegative and number < 0:
            self.problem(path, value, "must not be negative")
            return None
        return number

    def integer(self, data: Mapping, key: str, path: str, minimum: int,
                maximum: int | None = None) -> int | None:
        full = _join(path, key)
        if key not in data:
            self.problem(full, NO_VALUE, "is required")
            return None
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, int):
            self.problem(full, value, "must be an integer")
            return None
        if value < minimum:
            self.problem(full, value, f"must be at least {minimum}")
            return None
        if maximum is not None and value > maximum:
            self.problem(full, value, f"must be at most {maximum}")
            return None
        return value

    def string(self, data: Mapping, key: str, path: str, default: object = _MISSING,
               multiline: bool = False) -> str | None:
        full = _join(path, key)
        if key not in data or data[key] is None:
            if default is _MISSING:
                self.problem(full, NO_VALUE, "is required")
                return None
            return default  # type: ignore[return-value]
        value = data[key]
        if not isinstance(value, str):
            self.problem(full, value, f"must be a string, not {_type_name(value)}")
            return None
        rule = text_rule(value, multiline)
        if rule is not None:
            self.problem(full, value, rule)
            return None
        return value

    def quantity(
        self,
        data: Mapping,
        base: str,
        dimension: str,
        path: str,
        *,
        default: object = _MISSING,
        positive: bool = False,
        nonnegative: bool = False,
        is_list: bool = False,
    ) -> Any:
        """The SI value of quantity ``base`` written as ``base_<unit>``; a list reads
        element-wise. Absent: ``default`` if given (may be None), else a problem. Two spellings
        at once: a problem.
        """
        keys = units.keys_for(base, dimension)
        present = [k for k in keys if k in data]
        if len(present) > 1:
            self.problem(_join(path, present[1]), data[present[1]],
                         f"{base} is given twice ({', '.join(present)}); give it once")
            return None
        if not present:
            if default is _MISSING:
                self.problem(_join(path, f"{base}_{units.PREFERRED[dimension]}"), NO_VALUE,
                             f"is required (a {dimension.replace('_', ' ')}; "
                             f"keys: {', '.join(keys)})")
                return None
            return default
        key = present[0]
        value = data[key]
        full = _join(path, key)
        if isinstance(value, list) != is_list:
            rule = "must be a list of numbers" if is_list else (
                f"must be a number, not {_type_name(value)}")
            self.problem(full, value, rule)
            return None
        if is_list:
            out = []
            for i, item in enumerate(value):
                number = self.number(item, f"{full}[{i}]", positive=positive,
                                     nonnegative=nonnegative)
                if number is None:
                    return None
                out.append(self.si(number, dimension, keys[key], f"{full}[{i}]", item))
                if out[-1] is None:
                    return None
            return out
        number = self.number(value, full, positive=positive, nonnegative=nonnegative)
        return None if number is None else self.si(number, dimension, keys[key], full, value)

    def si(self, number: float, dimension: str, unit: str, path: str,
           written: object) -> float | None:
        """``number`` [unit] in SI, or None with a problem quoting the value as ``written`` if
        it overflows or lies outside :data:`boomtool.core.units.PLAUSIBLE`."""
        value = units.to_si(number, dimension, unit)
        # a nonzero number that underflows to 0 in SI (5e-324 deg/s²) is judged as the
        # smallest nonzero magnitude, not as the 0 that every range admits
        judged = value if value != 0.0 or number == 0.0 else math.ulp(0.0)
        rule = units.plausibility_rule(judged, dimension, unit)
        if rule is not None:
            self.problem(path, written, rule)
            return None
        return value

    def fields(self, section: Section, data: Mapping, path: str, *, kind: str | None = None,
               base: object = None, check: bool = True) -> dict[str, Any]:
        """Every quantity of ``section`` (the table in :mod:`boomtool.core.specformat`) in SI, by
        key name, after checking ``data``'s keys. An absent quantity takes ``base``'s value
        (e.g. from a URDF), else the dataclass default, else None if optional, else it is a
        problem (its value None). Sign rules and upper bounds as the table gives them."""
        if check:
            self.check_keys(data, path, section.file_keys(kind))
        out: dict[str, Any] = {}
        for key in section.quantities():
            out[key.name] = self.field(section, key, data, path, kind=kind, base=base)
        return out

    def field(self, section: Section, key: Key, data: Mapping, path: str, *,
              kind: str | None = None, base: object = None) -> Any:
        """One quantity of ``section`` (see :meth:`fields`)."""
        assert key.dim is not None
        dim = dimension(key.dim, kind)
        default = section.default(key)
        if default is MISSING and key.optional:
            default = None
        elif base is not None and key.field:
            default = getattr(base, key.field)
        value = self.quantity(data, key.name, dim, path, default=default,
                              positive=key.sign == "positive",
                              nonnegative=key.sign == "nonnegative",
                              is_list=key.shape != "number")
        if value is not None and key.below is not None:
            bound, inclusive, rule = key.below
            if value > bound or (value == bound and not inclusive):
                file_key, file_value = written(data, key.name, dim, value)
                self.problem(_join(path, file_key), file_value, rule)
                return None
        return value


def written(data: Mapping, base: str, dimension: str, si: float) -> tuple[str, object]:
    """The key and value of quantity ``base`` as the file wrote them (``lower_rad: 2.1``), or,
    when the file does not hold it (it came from a URDF), the preferred key and ``si`` in the
    preferred unit to 12 significant digits."""
    for key in units.keys_for(base, dimension):
        if key in data:
            return key, data[key]
    unit = units.PREFERRED[dimension]
    return f"{base}_{unit}", float(f"{units.from_si(si, dimension):.12g}")


def quantity_keys(base: str, dimension: str) -> set[str]:
    return set(units.keys_for(base, dimension))


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _type_name(value: object) -> str:
    return {
        dict: "a mapping", list: "a list", str: "a string", bool: "a boolean",
        type(None): "empty", int: "an integer", float: "a number",
    }.get(type(value), type(value).__name__)


def report(reader: Reader, path: str, data: Mapping, issues: list[Issue]) -> bool:
    """Record ``issues`` (from :mod:`boomtool.core.spec_rules`) found in the section ``data`` at
    ``path``, quoting quantities as the file wrote them; True if there were any."""
    for issue in issues:
        key, value = issue.key, issue.value
        rule = issue.rule
        if issue.dim is not None:
            refs = {}
            for name, base, si in issue.refs:
                ref_key, ref_value = written(data, base, issue.dim, si)
                refs[name] = f"{ref_value:g} {ref_key.removeprefix(base + '_')}"
            rule = rule.format(**refs)
            key, value = written(data, issue.key, issue.dim, value)  # type: ignore[arg-type]
        full = f"{path}{key}" if key.startswith("[") or not key else _join(path, key)
        reader.problem(full, value, rule)
    return bool(issues)


# ----------------------------------------------------------------------------- joints

_JOINT_KIND = specformat.JOINT_KINDS


def joint_keys(kind: str) -> set[str]:
    """Every key a joint of ``kind`` accepts."""
    return specformat.JOINT.file_keys(kind)


def read_joint(
    reader: Reader, name: str, data: Mapping, path: str, base: JointSpec | None = None
) -> JointSpec | None:
    """One joint; fields absent from ``data`` fall back to ``base`` (e.g. from a URDF)."""
    kind = _JOINT_KIND[name]
    pos = dimension("joint.pos", kind)
    reader.check_keys(data, path, specformat.JOINT.file_keys(kind))
    n_before = len(reader.problems)
    values = reader.fields(specformat.JOINT, data, path, kind=kind, base=base, check=False)
    if base is not None and any(k in data for k in quantity_keys("zero_offset", pos)):
        reader.problem(_join(path, f"zero_offset_{units.PREFERRED[pos]}"),
                       NO_VALUE, "comes from the URDF (its limits are converted with it); "
                                 "change it in the URDF")
    values["reading_sign"] = read_reading_sign(reader, data, path, base)
    if len(reader.problems) > n_before:
        return None
    speed, speed_pos, speed_neg = values.pop("speed"), values["speed_pos"], values["speed_neg"]
    unit = units.PREFERRED[dimension("joint.speed", kind)]
    if speed is not None and (speed_pos is not None or speed_neg is not None):
        reader.problem(_join(path, f"speed_{unit}"), NO_VALUE,
                       "give either speed (both directions) or speed_pos and speed_neg, not both")
        return None
    if speed is not None:
        speed_pos = speed_neg = speed
    if speed_pos is None:
        speed_pos = base.speed_pos if base else None
    if speed_neg is None:
        speed_neg = base.speed_neg if base else None
    if speed_pos is None or speed_neg is None:
        missing = "speed_pos" if speed_pos is None else "speed_neg"
        reader.problem(_join(path, f"{missing}_{unit}"), NO_VALUE,
                       "is required: give speed, or both speed_pos and speed_neg")
        return None
    values.update(speed_pos=speed_pos, speed_neg=speed_neg)
    joint = JointSpec(name=name, kind=kind, **_attrs(specformat.JOINT, values))  # type: ignore
    issues = spec_rules.joint_issues(joint, pos, dimension("joint.accel", kind))
    return None if report(reader, path, data, issues) else joint


def read_reading_sign(reader: Reader, data: Mapping, path: str,
                      base: JointSpec | None) -> int | None:
    """A joint's ``reading_sign``: 1 or -1 (an integer, or a number equal to one); absent: the
    URDF's (``base``), else 1. With a URDF the file may not give it (the URDF's axis sets it)."""
    full = _join(path, "reading_sign")
    if "reading_sign" not in data:
        return base.reading_sign if base is not None else 1
    value = data["reading_sign"]
    if base is not None:
        reader.problem(full, value, "comes from the URDF (the sense of its joint axis); "
                                    "change the axis in the URDF")
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or value not in (1, -1):
        reader.problem(full, value, "must be 1 or -1 (the sense of the joint's reading)")
        return None
    return int(value)


def _attrs(section: Section, values: Mapping[str, Any]) -> dict[str, Any]:
    """Key names -> dataclass attributes (keys not stored as such left out)."""
    return {section.key(name).field: value for name, value in values.items()
            if section.key(name).field}


def check_joint_ranges(reader: Reader, joints: Mapping[str, JointSpec], geometry: Geometry | None,
                       path: str) -> None:
    """Rules that tie joints to the knuckle-boom model (spec_rules.joint_range_issues)."""
    report(reader, path, {}, spec_rules.joint_range_issues(joints, geometry))


# ----------------------------------------------------------------------------- geometry

def read_geometry(reader: Reader, data: Mapping, path: str,
                  base: Geometry | None = None) -> Geometry | None:
    """The ``geometry`` section (``urdf``, ``base_link``, ``tip_link`` are the loader's)."""
    reader.check_keys(data, path, specformat.GEOMETRY.file_keys())
    n_before = len(reader.problems)
    values = reader.fields(specformat.GEOMETRY, data, path, base=base, check=False)
    if len(reader.problems) > n_before:
        return None
    return Geometry(**_attrs(specformat.GEOMETRY, values))


# ----------------------------------------------------------------------------- lift

def read_lift(reader: Reader, data: Mapping, path: str) -> LiftSpec | None:
    reader.check_keys(data, path, specformat.LIFT.file_keys())
    n_before = len(reader.problems)
    actuators: dict[str, Cylinder | TorqueCurve] = {}
    act = reader.section(data, "actuators", path)
    if act is not None:
        apath = _join(path, "actuators")
        reader.check_keys(act, apath, {"boom", "jib"})
        for name in ("boom", "jib"):
            section = reader.section(act, name, apath)
            if section is not None:
                actuator = read_actuator(reader, section, _join(apath, name))
                if actuator is not None:
                    actuators[name] = actuator
    links: dict[str, LinkMass] = {}
    link_data = reader.section(data, "links", path)
    if link_data is not None:
        lpath = _join(path, "links")
        reader.check_keys(link_data, lpath, {"boom", "jib", "extension"})
        for name in ("boom", "jib", "extension"):
            section = reader.section(link_data, name, lpath)
            if section is None:
                continue
            link = _build(reader, specformat.LINK, section, _join(lpath, name))
            if link is not None:
                links[name] = link
    values = reader.fields(specformat.LIFT, data, path, check=False)
    if len(reader.problems) > n_before:
        return None
    return LiftSpec(actuators=actuators, links=links, **_attrs(specformat.LIFT, values))


def _build(reader: Reader, section: Section, data: Mapping, path: str) -> Any:
    """The dataclass of a section of quantities only, or None if its values had problems."""
    reader.check_keys(data, path, section.file_keys())
    n_before = len(reader.problems)
    values = reader.fields(section, data, path, check=False)
    if len(reader.problems) > n_before:
        return None
    assert section.cls is not None
    return section.cls(**_attrs(section, values))


def read_actuator(reader: Reader, data: Mapping, path: str) -> Cylinder | TorqueCurve | None:
    kinds = [k for k in ("cylinder", "torque_curve") if k in data]
    reader.check_keys(data, path, {"cylinder", "torque_curve"})
    if len(kinds) != 1:
        reader.problem(path, sorted(data), "give exactly one of cylinder or torque_curve")
        return None
    section = reader.section(data, kinds[0], path)
    if section is None:
        return None
    p = _join(path, kinds[0])
    n_before = len(reader.problems)
    if kinds[0] == "cylinder":
        values = reader.fields(specformat.CYLINDER, section, p)
        for name in ("base", "rod_end"):
            point = values[name]
            if point is not None and len(point) != 2:
                reader.problem(_join(p, f"{name}_m"), point, "must be a list [u, v] of two numbers")
        if len(reader.problems) > n_before:
            return None
        values.update(base=tuple(values["base"]), rod_end=tuple(values["rod_end"]))
        cylinder = Cylinder(**values)
        return None if report(reader, p, section, spec_rules.cylinder_issues(cylinder)) \
            else cylinder
    values = reader.fields(specformat.TORQUE_CURVE, section, p)
    both, tpos, tneg = values.pop("torque"), values["torque_pos"], values["torque_neg"]
    if both is not None and (tpos is not None or tneg is not None):
        reader.problem(_join(p, "torque_nm"), NO_VALUE,
                       "give either torque (both directions) or torque_pos and torque_neg, "
                       "not both")
        return None
    if both is not None:
        tpos = tneg = both
    if len(reader.problems) > n_before:
        return None
    if tpos is None or tneg is None:
        reader.problem(_join(p, "torque_nm"), NO_VALUE,
                       "is required: give torque, or both torque_pos and torque_neg")
        return None
    lists = {"position": values["position"], "torque_pos": tpos, "torque_neg": tneg}
    for key, value in lists.items():
        if len(value) < 2:
            reader.problem(_join(p, key), value, "must be a list of at least two numbers")
            return None
    curve = TorqueCurve(**{k: tuple(v) for k, v in lists.items()})
    return None if report(reader, p, section, spec_rules.torque_curve_issues(curve)) else curve


def check_cylinder_levers(reader: Reader, lift: LiftSpec | None,
                          joints: Mapping[str, JointSpec], path: str) -> None:
    """No cylinder passes dead centre inside its joint's range (spec_rules.lever_issues)."""
    if lift is not None:
        report(reader, path, {}, spec_rules.lever_issues(lift, joints))


# ----------------------------------------------------------------------------- schedule

def read_schedule(reader: Reader, data: Mapping, path: str,
                  joints: Mapping[str, JointSpec]) -> CircleSchedule | TableSchedule | None:
    kind = data.get("type")
    if kind not in ("circles", "table"):
        reader.problem(_join(path, "type"), kind if "type" in data else NO_VALUE,
                       "must be one of: circles, table")
        return None
    ext = joints.get("extension")
    if kind == "circles":
        return _read_circles(reader, data, path, ext)
    return _read_table(reader, data, path, ext)


def _zone(reader: Reader, data: Mapping, path: str) -> CircleZone | None:
    zone = _build(reader, specformat.CIRCLE_ZONE, data, path)
    return None if zone is None or report(reader, path, data, spec_rules.zone_issues(zone)) \
        else zone


def _read_circles(reader: Reader, data: Mapping, path: str,
                  ext: JointSpec | None) -> CircleSchedule | None:
    reader.check_keys(data, path, specformat.SCHEDULE_CIRCLES.file_keys())
    n_before = len(reader.problems)
    values = reader.fields(specformat.SCHEDULE_CIRCLES, data, path, check=False)
    upper_data = reader.section(data, "upper", path)
    upper = _zone(reader, upper_data, _join(path, "upper")) if upper_data is not None else None
    lower_data = reader.section(data, "lower", path, required=False)
    lower = upper
    if lower_data is not None:
        lower = _zone(reader, lower_data, _join(path, "lower"))
    # Without a valid extension joint (already reported) the defaults are unknown: no new problem.
    for key, limit in (("d3_low", "lower"), ("d3_high", "upper")):
        if values[key] is None and ext is not None:
            values[key] = getattr(ext, limit)
    if len(reader.problems) > n_before or upper is None or lower is None \
            or values["d3_low"] is None or values["d3_high"] is None:
        return None
    schedule = CircleSchedule(upper=upper, lower=lower, **values)
    return None if report(reader, path, data, spec_rules.circles_issues(schedule, ext)) \
        else schedule


def _read_table(reader: Reader, data: Mapping, path: str,
                ext: JointSpec | None) -> TableSchedule | None:
    reader.check_keys(data, path, specformat.SCHEDULE_TABLE.file_keys())
    n_before = len(reader.problems)
    axes: dict[str, tuple[float, float, int]] = {}
    for axis in ("r", "z"):
        start = reader.field(specformat.SCHEDULE_TABLE,
                             specformat.SCHEDULE_TABLE.key(f"{axis}_start"), data, path)
        stop = reader.field(specformat.SCHEDULE_TABLE,
                            specformat.SCHEDULE_TABLE.key(f"{axis}_stop"), data, path)
        count = reader.integer(data, f"{axis}_count", path, minimum=4,
                               maximum=MAX_TABLE_COUNT)
        if start is not None and stop is not None and stop <= start:
            reader.problem(_join(path, f"{axis}_stop_m"), stop,
                           f"must be greater than {axis}_start ({start:g} m)")
        axes[axis] = (start, stop, count or 0)  # count None: a problem, returned below
    values = data.get("d3_m")
    if len(reader.problems) > n_before:
        return None
    r_axis = np.linspace(*axes["r"])
    z_axis = np.linspace(*axes["z"])
    vpath = _join(path, "d3_m")
    shape_ok = (isinstance(values, list) and len(values) == len(r_axis)
                and all(isinstance(row, list) and len(row) == len(z_axis) for row in values))
    if not shape_ok:
        reader.problem(vpath, NO_VALUE if values is None else f"<{_type_name(values)}>",
                       f"must be a list of r_count={len(r_axis)} rows of "
                       f"z_count={len(z_axis)} numbers")
        return None
    assert isinstance(values, list)
    rows = [tuple(reader.number(item, f"{vpath}[{i}][{j}]") for j, item in enumerate(row))
            for i, row in enumerate(values)]
    if len(reader.problems) > n_before:
        return None
    schedule = TableSchedule(r_axis=tuple(float(x) for x in r_axis),
                             z_axis=tuple(float(x) for x in z_axis),
                             values=rows)  # type: ignore[arg-type]
    return None if report(reader, path, data, spec_rules.table_issues(schedule, ext)) \
        else schedule


# ----------------------------------------------------------------------------- cycles

def read_cycles(reader: Reader, data: object, path: str) -> tuple[Cycle, ...]:
    if not isinstance(data, list):
        reader.problem(path, data, "must be a list of cycles")
        return ()
    cycles: list[tuple[int, Cycle]] = []
    for i, item in enumerate(data):
        p = f"{path}[{i}]"
        if not isinstance(item, Mapping):
            reader.problem(p, item, "must be a mapping with name, speed_m_per_s and waypoints_m")
            continue
        reader.check_keys(item, p, specformat.CYCLE.file_keys())
        n_before = len(reader.problems)
        name = reader.string(item, "name", p)
        speed = reader.field(specformat.CYCLE, specformat.CYCLE.key("speed"), item, p)
        points = _read_points(reader, item, p)
        slew = reader.field(specformat.CYCLE, specformat.CYCLE.key("slew"), item, p)
        if len(reader.problems) > n_before:
            continue
        cycles.append((i, Cycle(name=name, waypoints=points, speed=speed,  # type: ignore[arg-type]
                                slew=tuple(slew) if slew is not None else None)))
    issues = spec_rules.cycle_issues(tuple(c for _, c in cycles), [i for i, _ in cycles])
    report(reader, path, {}, issues)
    bad = {issue.key.split("]")[0] + "]" for issue in issues}
    valid = tuple(c for i, c in cycles if f"[{i}]" not in bad)
    time_issue = spec_rules.cycles_time_issue(valid)
    if time_issue is not None:
        reader.problem(path, quoted(f"<{time_issue.value:.4g} s of cycle time>"),
                       time_issue.rule)
    return valid


def _read_points(reader: Reader, item: Mapping,
                 path: str) -> tuple[tuple[float, float], ...] | None:
    return read_points(reader, item, path, "waypoints", minimum=2, apart=1e-3, form="[r, z]",
                       split="split the cycle")


def read_points(reader: Reader, item: Mapping, path: str, base: str, *, minimum: int,
                apart: float, form: str, most: int = MAX_WAYPOINTS,
                split: str = "") -> tuple[tuple[float, float], ...] | None:
    """The list of points ``base_<length unit>`` in SI: at least ``minimum``, at most
    ``most``, consecutive ones at least ``apart`` [m] apart; None with a problem."""
    keys = units.keys_for(base, "length")
    present = [k for k in keys if k in item]
    if len(present) != 1:
        reader.problem(_join(path, f"{base}_m"), NO_VALUE,
                       f"is required: a list of at least {minimum} {form} points")
        return None
    key = present[0]
    raw = item[key]
    full = _join(path, key)
    if not isinstance(raw, list) or len(raw) < minimum:
        reader.problem(full, raw, f"must be a list of at least {minimum} {form} points")
        return None
    if len(raw) > most:
        hint = f" ({split})" if split else ""
        reader.problem(full, quoted(f"<{len(raw)} points>"), f"must have at most {most} "
                       f"points{hint}")
        return None
    points = []
    for i, pt in enumerate(raw):
        if not isinstance(pt, list) or len(pt) != 2:
            reader.problem(f"{full}[{i}]", pt, f"must be a point {form}")
            return None
        xy = []
        for j in (0, 1):
            v = reader.number(pt[j], f"{full}[{i}][{j}]")
            v = None if v is None else reader.si(v, "length", keys[key], f"{full}[{i}][{j}]",
                                                 pt[j])
            if v is None:
                return None
            xy.append(v)
        points.append((xy[0], xy[1]))
    for i in range(1, len(points)):
        if math.dist(points[i - 1], points[i]) < apart:
            reader.problem(f"{full}[{i}]", list(points[i]),
                           f"consecutive points must be at least {apart * 1e3:g} mm apart")
            return None
    return tuple(points)


def check_cycles_reachable(reader: Reader, spec_geometry: Geometry,
                           joints: Mapping[str, JointSpec], cycles: tuple[Cycle, ...],
                           path: str) -> None:
    """Slew angles and waypoints within reach (spec_rules.reach_issues)."""
    report(reader, path, {}, spec_rules.reach_issues(spec_geometry, joints, cycles))


# ----------------------------------------------------------------------------- whole spec

def read_control(reader: Reader, data: Mapping, path: str) -> ControlSpec:
    """The ``control`` section; absent fields keep ControlSpec's defaults."""
    values = reader.fields(specformat.CONTROL, data, path)
    braking = data.get("braking", "predicted")
    if braking not in specformat.BRAKING:
        reader.problem(_join(path, "braking"), braking,
                       f"must be one of {', '.join(specformat.BRAKING)}")
        braking = "predicted"
    return ControlSpec(braking=braking,
                       **{k: v for k, v in _attrs(specformat.CONTROL, values).items()
                          if v is not None or specformat.CONTROL.default(
                              specformat.CONTROL.key(k)) is None})


def control_to_mapping(control: ControlSpec) -> dict[str, Any]:
    """The ``control`` section in preferred units (unset ramps left out)."""
    return section_to_mapping(specformat.CONTROL, control, plain={"braking": control.braking})


TOP_KEYS = specformat.TOP.file_keys()


def read_hydraulics(reader: Reader, data: Mapping, path: str,
                    lift: LiftSpec | None, lift_failed: bool = False) -> HydraulicsSpec | None:
    """Pump flow and per-joint displacements; boom and jib may come from their cylinders.
    ``lift_failed``: the lift section had problems (already reported), so a missing boom or
    jib displacement is not reported as well (its cylinder may be what failed)."""
    reader.check_keys(data, path, specformat.HYDRAULICS.file_keys())
    n_before = len(reader.problems)
    values = reader.fields(specformat.HYDRAULICS, data, path, check=False)
    disp: dict[str, Displacement] = {}
    section = reader.section(data, "displacement", path, required=False) or {}
    dpath = _join(path, "displacement")
    reader.check_keys(section, dpath, set(JOINT_NAMES))
    for name in JOINT_NAMES:
        item = reader.section(section, name, dpath, required=False)
        if item is None:
            continue
        p = _join(dpath, name)
        values_d = reader.fields(specformat.DISPLACEMENT, item, p, kind=_JOINT_KIND[name])
        if values_d["pos"] is not None and values_d["neg"] is not None:
            disp[name] = Displacement(**values_d)
    hydraulics = HydraulicsSpec(pump_flow=values["pump_flow"], displacement=disp)
    report(reader, path, data, spec_rules.hydraulics_issues(hydraulics, lift, lift_failed))
    if len(reader.problems) > n_before:
        return None
    return hydraulics


def read_metadata(reader: Reader, data: Mapping, path: str) -> Metadata | None:
    """The ``metadata`` section: a name that is not blank, optional strings."""
    reader.check_keys(data, path, specformat.METADATA.file_keys())
    name = reader.string(data, "name", path)
    if name is not None and not name.strip():
        reader.problem(_join(path, "name"), name, "must not be empty")
    defaults = {k.name: specformat.METADATA.default(k) for k in specformat.METADATA.keys}
    fields = {k: reader.string(data, k, path, default=defaults[k], multiline=k == "notes")
              for k in ("manufacturer", "variant", "notes")}
    if name is not None and all(v is not None for v in fields.values()):
        return Metadata(name=name, **fields)  # type: ignore[arg-type]
    return None


def spec_from_mapping(
    data: object,
    source: str,
    base_geometry: Geometry | None = None,
    base_joints: Mapping[str, JointSpec] | None = None,
    extra_problems: list[Problem] | None = None,
) -> BoomSpec:
    """Build a spec from parsed YAML; raises :class:`SpecError` listing every problem.

    base_geometry / base_joints come from a URDF that the YAML points to (``geometry.urdf``);
    YAML fields override and extend them.
    """
    reader = Reader(source)
    reader.problems.extend(extra_problems or [])
    if not isinstance(data, Mapping):
        reader.problem("", data if not isinstance(data, str | list) else f"<{_type_name(data)}>",
                       "a spec must be a mapping with metadata, geometry and joints")
        raise SpecError(reader.problems)
    reader.check_keys(data, "", TOP_KEYS)
    version = data.get("boomtool_spec", FORMAT_VERSION)
    if isinstance(version, bool) or version != FORMAT_VERSION:
        reader.problem("boomtool_spec", version, f"unsupported format version; this boomtool "
                                                 f"reads version {FORMAT_VERSION}")
    meta = reader.section(data, "metadata", "")
    metadata = None if meta is None else read_metadata(reader, meta, "metadata")
    geo = reader.section(data, "geometry", "", required=base_geometry is None)
    geometry = base_geometry
    if geo is not None:
        geometry = read_geometry(reader, geo, "geometry", base=base_geometry)
    joint_data = reader.section(data, "joints", "", required=base_joints is None) or {}
    reader.check_keys(joint_data, "joints", set(JOINT_NAMES))
    joints: dict[str, JointSpec] = {}
    for name in JOINT_NAMES:
        base = (base_joints or {}).get(name)
        section = reader.section(joint_data, name, "joints", required=base is None)
        if section is None:
            if base is not None and joint_data.get(name) is None:
                joints[name] = base
            continue
        joint = read_joint(reader, name, section, f"joints.{name}", base=base)
        if joint is not None:
            joints[name] = joint
    check_joint_ranges(reader, joints, geometry, "joints")
    lift = None
    lift_data = reader.section(data, "lift", "", required=False)
    if lift_data is not None:
        lift = read_lift(reader, lift_data, "lift")
        check_cylinder_levers(reader, lift, joints, "lift")
    schedule = None
    sched_data = reader.section(data, "schedule", "", required=False)
    if sched_data is not None:
        schedule = read_schedule(reader, sched_data, "schedule", joints)
    cycles: tuple[Cycle, ...] = ()
    if data.get("cycles") is not None:
        cycles = read_cycles(reader, data["cycles"], "cycles")
    control = ControlSpec()
    control_data = reader.section(data, "control", "", required=False)
    if control_data is not None:
        control = read_control(reader, control_data, "control")
    hydraulics = None
    hyd_data = reader.section(data, "hydraulics", "", required=False)
    if hyd_data is not None:
        hydraulics = read_hydraulics(reader, hyd_data, "hydraulics", lift,
                                     lift_failed=lift_data is not None and lift is None)
    hanging = None
    hanging_data = reader.section(data, "hanging_load", "", required=False)
    if hanging_data is not None:
        values = reader.fields(specformat.HANGING_LOAD, hanging_data, "hanging_load")
        if all(v is not None for v in values.values()):
            hanging = HangingLoad(**_attrs(specformat.HANGING_LOAD, values))
    requirements = None
    req_data = reader.section(data, "requirements", "", required=False)
    if req_data is not None:
        from boomtool.adapters.io.requirements import read_requirements

        requirements = read_requirements(reader, req_data, "requirements", lift, joints)
    if geometry is not None and len(joints) == len(JOINT_NAMES) and cycles:
        check_cycles_reachable(reader, geometry, joints, cycles, "cycles")
    if reader.problems:
        raise SpecError(reader.problems)
    assert metadata is not None and geometry is not None
    return BoomSpec(metadata=metadata, geometry=geometry, joints=joints, lift=lift,
                    schedule=schedule, cycles=cycles, control=control, hydraulics=hydraulics,
                    hanging_load=hanging, requirements=requirements)


# ----------------------------------------------------------------------------- writing

def _q(value: float, dimension: str, unit: str | None = None) -> float:
    """SI value in the file unit (default: preferred), to 15 significant digits (stable files)."""
    return float(f"{units.from_si(value, dimension, unit):.15g}")


def _q_nested(value: Any, dimension: str, unit: str) -> Any:
    """:func:`_q` of a number or, element-wise, of (nested) tuples as lists."""
    if isinstance(value, tuple | list):
        return [_q_nested(v, dimension, unit) for v in value]
    return _q(value, dimension, unit)


def section_to_mapping(section: Section, obj: object, kind: str | None = None,
                       values: Mapping[str, Any] | None = None,
                       plain: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The quantities of ``obj`` (a dataclass of ``section``) in the file format, in the
    table's key order: each in the key's writing unit, lists element-wise; None left out, and
    values equal to the dataclass default too unless the section writes defaults. ``values``
    overrides quantities by key name; ``plain``: the plain keys' written values, in place."""
    out: dict[str, Any] = {}
    for key in section.keys:
        if key.dim is None:
            if plain is not None and key.name in plain:
                out[key.name] = plain[key.name]
            continue
        if values is not None and key.name in values:
            value = values[key.name]
        elif key.field:
            value = getattr(obj, key.field)
        else:
            continue
        default = section.default(key)
        if value is None or (not section.write_defaults and default is not MISSING
                             and value == default):
            continue
        dim = dimension(key.dim, kind)
        unit = key.unit or units.PREFERRED[dim]
        out[f"{key.name}_{unit}"] = _q_nested(value, dim, unit)
    return out


def joint_to_mapping(joint: JointSpec) -> dict:
    speeds = ({"speed": joint.speed_pos, "speed_pos": None, "speed_neg": None}
              if joint.symmetric else {})
    sign = {"reading_sign": joint.reading_sign} if joint.reading_sign != 1 else {}
    return section_to_mapping(specformat.JOINT, joint, joint.kind, speeds, plain=sign)


def schedule_to_mapping(schedule: CircleSchedule | TableSchedule) -> dict:
    if isinstance(schedule, CircleSchedule):
        return section_to_mapping(specformat.SCHEDULE_CIRCLES, schedule, plain={
            "type": "circles",
            "upper": section_to_mapping(specformat.CIRCLE_ZONE, schedule.upper),
            "lower": section_to_mapping(specformat.CIRCLE_ZONE, schedule.lower)})
    axes = {"r": schedule.r_axis, "z": schedule.z_axis}
    return {"type": "table",
            **{k: v for axis, nodes in axes.items() for k, v in (
                (f"{axis}_start_m", _q(nodes[0], "length")),
                (f"{axis}_stop_m", _q(nodes[-1], "length")), (f"{axis}_count", len(nodes)))},
            "d3_m": [[_q(v, "length") for v in row] for row in schedule.values]}


def lift_to_mapping(lift: LiftSpec) -> dict:
    actuators: dict[str, Any] = {}
    for name, act in lift.actuators.items():
        if isinstance(act, Cylinder):
            actuators[name] = {"cylinder": section_to_mapping(specformat.CYLINDER, act)}
        else:
            actuators[name] = {"torque_curve": section_to_mapping(specformat.TORQUE_CURVE, act)}
    links = {name: section_to_mapping(specformat.LINK, link) for name, link in lift.links.items()}
    return section_to_mapping(specformat.LIFT, lift,
                              plain={"actuators": actuators, "links": links})


def spec_to_mapping(spec: BoomSpec) -> dict:
    """The spec as a plain mapping in the file format (preferred units), ready for YAML."""
    meta = {"name": spec.metadata.name}
    for key in ("manufacturer", "variant", "notes"):
        if getattr(spec.metadata, key):
            meta[key] = getattr(spec.metadata, key)
    out: dict[str, Any] = {
        "boomtool_spec": FORMAT_VERSION,
        "metadata": meta,
        "geometry": section_to_mapping(specformat.GEOMETRY, spec.geometry),
        "joints": {name: joint_to_mapping(spec.joints[name]) for name in JOINT_NAMES},
        "control": control_to_mapping(spec.control),
    }
    if spec.lift is not None:
        out["lift"] = lift_to_mapping(spec.lift)
    if spec.schedule is not None:
        out["schedule"] = schedule_to_mapping(spec.schedule)
    if spec.hydraulics is not None:
        disp = {name: section_to_mapping(specformat.DISPLACEMENT,
                                         spec.hydraulics.displacement[name], _JOINT_KIND[name])
                for name in JOINT_NAMES if name in spec.hydraulics.displacement}
        out["hydraulics"] = section_to_mapping(specformat.HYDRAULICS, spec.hydraulics,
                                               plain={"displacement": disp} if disp else {})
    if spec.cycles:
        out["cycles"] = [section_to_mapping(specformat.CYCLE, c, plain={"name": c.name})
                         for c in spec.cycles]
    if spec.hanging_load is not None:
        out["hanging_load"] = section_to_mapping(specformat.HANGING_LOAD, spec.hanging_load)
    if spec.requirements is not None:
        from boomtool.adapters.io.requirements import requirements_to_mapping

        out["requirements"] = requirements_to_mapping(spec.requirements)
    return out
