"""The spec reader's tools: a :class:`Reader` that walks a parsed mapping, converts units and
records every problem with its field path, and the writer's :func:`section_to_mapping` (both
driven by the section tables of :mod:`boomtool.core.specformat`). Used by
:mod:`boomtool.adapters.io.mapping` and the section readers beside it.
"""

from __future__ import annotations

import difflib
import math
import unicodedata
from collections.abc import Mapping
from typing import Any

from boomtool.core import units
from boomtool.core.errors import NO_VALUE, Problem, quoted
from boomtool.core.spec_rules import Issue
from boomtool.core.specformat import MISSING, Key, Section, dimension

_MISSING = MISSING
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


def _attrs(section: Section, values: Mapping[str, Any]) -> dict[str, Any]:
    """Key names -> dataclass attributes (keys not stored as such left out)."""
    return {section.key(name).field: value for name, value in values.items()
            if section.key(name).field}


def _build(reader: Reader, section: Section, data: Mapping, path: str) -> Any:
    """The dataclass of a section of quantities only, or None if its values had problems."""
    reader.check_keys(data, path, section.file_keys())
    n_before = len(reader.problems)
    values = reader.fields(section, data, path, check=False)
    if len(reader.problems) > n_before:
        return None
    assert section.cls is not None
    return section.cls(**_attrs(section, values))


def read_points(reader: Reader, item: Mapping, path: str, base: str, *, minimum: int,
                apart: float, form: str, most: int = MAX_WAYPOINTS, split: str = "",
                noun: str = "points") -> tuple[tuple[float, float], ...] | None:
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
                       f"{noun}{hint}")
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
