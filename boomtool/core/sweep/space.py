"""The design space of a sweep: varied spec keys, the variants, derived values, constraints.

A key is a dotted path into the spec file's mapping, with the unit in its last part as the file
spells it (``geometry.boom_length_m``, ``lift.actuators.boom.cylinder.bore_mm``,
``cycles.0.speed_m_per_s``). Values are in that unit. A range ``a:b:n`` is n values from a to b
inclusive (n >= 2; ``a:a:1`` is one value), a list ``v1,v2,...`` is taken as given.

Derived values and constraints are arithmetic expressions over keys and earlier derived names
(``+ - * / ** ()``, numbers, ``min``, ``max``, ``abs``, ``sqrt``; comparisons ``< <= > >=``
in constraints): parsed with :mod:`ast` and evaluated by walking the tree, never ``eval``.
"""

from __future__ import annotations

import ast
import itertools
import math
import operator
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from boomtool.core.errors import SweepError as SweepError  # re-exported


@dataclass(frozen=True)
class Vary:
    """One varied key and its values (in the key's file unit). ``low``/``high``: the range's
    ends for ``--optimize`` (the list's extremes for a list); ``discrete``: a list (the
    optimiser then picks among the values)."""

    key: str
    values: tuple[float, ...]
    discrete: bool

    @property
    def low(self) -> float:
        return min(self.values)

    @property
    def high(self) -> float:
        return max(self.values)


def _number(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise SweepError(f"{where}: {text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise SweepError(f"{where}: {text.strip()!r}: must be finite")
    return value


def parse_vary(text: str) -> Vary:
    """``KEY=a:b:n`` (n values from a to b) or ``KEY=v1,v2,...`` -> :class:`Vary`."""
    key, sep, spec = text.partition("=")
    key = key.strip()
    where = f"--vary {text!r}"
    if not sep or not key or not spec.strip():
        raise SweepError(f"{where}: must be KEY=a:b:n or KEY=v1,v2,...")
    return vary_from_values(key, spec, where)


def vary_from_values(key: str, spec: object, where: str) -> Vary:
    """A :class:`Vary` from ``"a:b:n"``, ``"v1,v2"``, a list of numbers or
    ``{from: a, to: b, count: n}`` (the sweep file's spellings)."""
    check_key(key, where)
    if isinstance(spec, Mapping):
        unknown = set(spec) - {"from", "to", "count"}
        if unknown or len(spec) != 3:
            raise SweepError(f"{where}: a range is {{from: a, to: b, count: n}}")
        spec = f"{spec['from']}:{spec['to']}:{spec['count']}"
    if isinstance(spec, bool):
        raise SweepError(f"{where}: {spec!r} is not a number")
    if isinstance(spec, int | float):
        spec = repr(float(spec))
    if isinstance(spec, list | tuple):
        if not spec or any(isinstance(v, bool) or not isinstance(v, int | float) for v in spec):
            raise SweepError(f"{where}: a list must hold numbers")
        spec = ",".join(repr(float(v)) for v in spec)
    if not isinstance(spec, str):
        raise SweepError(f"{where}: must be a:b:n, a list of numbers or {{from, to, count}}")
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise SweepError(f"{where}: a range is a:b:n (start, stop, count)")
        a, b = _number(parts[0], where), _number(parts[1], where)
        try:
            n = int(parts[2])
        except ValueError:
            raise SweepError(f"{where}: count {parts[2].strip()!r} must be a whole number"
                             ) from None
        if n < 1 or (n == 1 and a != b):
            raise SweepError(f"{where}: count {n}: must be >= 2 (1 only when a == b)")
        if n > MAX_VALUES_PER_KEY:
            raise SweepError(f"{where}: count {n}: at most {MAX_VALUES_PER_KEY:,} values per "
                             f"key")
        values = (a,) if n == 1 else tuple(_round(a + (b - a) * i / (n - 1)) for i in range(n))
        return Vary(key, values, discrete=False)
    if spec.count(",") >= MAX_VALUES_PER_KEY:
        raise SweepError(f"{where}: {spec.count(',') + 1} values: at most "
                         f"{MAX_VALUES_PER_KEY:,} values per key")
    values = tuple(_number(v, where) for v in spec.split(","))
    if len(set(values)) != len(values):
        raise SweepError(f"{where}: the list repeats a value")
    return Vary(key, values, discrete=True)


#: Values one varied key may take (a range's count, a list's length), checked before they are
#: made: a 10^9 count would fill the memory first.
MAX_VALUES_PER_KEY = 10_000


def _round(value: float) -> float:
    """Grid values to 12 significant digits, so 3.4 + 0.1·k prints as 3.5, not 3.5000000001."""
    return float(f"{value:.12g}")


def check_key(key: str, where: str) -> None:
    if not key.isascii():
        raise SweepError(f"{where}: {key!r}: {_first_non_ascii(key)}: spec keys are ASCII")
    parts = key.split(".")
    if not all(p.strip() == p and p for p in parts):
        raise SweepError(f"{where}: {key!r} is not a dotted spec key such as "
                         f"geometry.boom_length_m")


@dataclass(frozen=True)
class Variant:
    """One point of the design space: ``index`` (0-based, the grid order or the optimiser's
    evaluation order) and the varied values by key (file units)."""

    index: int
    values: tuple[tuple[str, float], ...]

    def as_dict(self) -> dict[str, float]:
        return dict(self.values)


def grid_variants(varies: Sequence[Vary]) -> list[Variant]:
    """The full grid (the last key fastest), in a fixed order: variant i is always the same."""
    keys = [v.key for v in varies]
    if len(set(keys)) != len(keys):
        raise SweepError(f"--vary: {next(k for k in keys if keys.count(k) > 1)} is varied twice")
    combos = itertools.product(*(v.values for v in varies))
    return [Variant(i, tuple(zip(keys, combo, strict=True))) for i, combo in enumerate(combos)]


# ------------------------------------------------------------------ expressions

_BINARY: dict[type, Callable[[float, float], float]] = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
    ast.Div: operator.truediv, ast.Pow: operator.pow}
_COMPARE: dict[type, Callable[[float, float], bool]] = {
    ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge}
_FUNCTIONS: dict[str, Callable[..., float]] = {"min": min, "max": max, "abs": abs,
                                              "sqrt": math.sqrt}


@dataclass(frozen=True)
class Expression:
    """A parsed arithmetic expression (or, for constraints, one comparison) over names."""

    text: str
    tree: ast.AST
    names: tuple[str, ...]
    is_comparison: bool

    def evaluate(self, lookup: Callable[[str], float]) -> float | bool:
        return _eval(self.tree, lookup, self.text)


#: Longest expression text [characters]: deeper trees are refused before parsing (Python's
#: parser recurses per operator: 10^5 terms raise RecursionError).
MAX_EXPRESSION_CHARS = 1000


def _first_non_ascii(text: str) -> str:
    char = next(c for c in text if not c.isascii())
    return f"the character {char!r} (U+{ord(char):04X}) is not ASCII"


def parse_expression(text: str, where: str, comparison: bool) -> Expression:
    """Parse and check ``text``: only numbers, dotted names, arithmetic, the functions above
    and (``comparison``) one chain of < <= > >=. List indices: write ``cycles[0].speed_m_per_s``
    for the key ``cycles.0.speed_m_per_s``."""
    if not isinstance(text, str) or not text.strip():
        raise SweepError(f"{where}: must be an expression such as "
                         f"geometry.boom_length_m + geometry.jib_length_m")
    if len(text) > MAX_EXPRESSION_CHARS:
        raise SweepError(f"{where}: the expression has {len(text)} characters; at most "
                         f"{MAX_EXPRESSION_CHARS}")
    if not text.isascii():  # Python would fold a fullwidth letter into its ASCII twin
        raise SweepError(f"{where}: {text!r}: {_first_non_ascii(text)}: spec keys, names and "
                         f"numbers are ASCII")
    try:
        tree = ast.parse(text.strip(), mode="eval").body
    except SyntaxError as exc:
        raise SweepError(f"{where}: {text!r}: not an expression ({exc.msg})") from None
    except (RecursionError, MemoryError):
        raise SweepError(f"{where}: the expression is nested too deeply") from None
    names: list[str] = []
    _check(tree, names, text, where, top=True, comparison=comparison)
    return Expression(text.strip(), tree, tuple(dict.fromkeys(names)),
                      isinstance(tree, ast.Compare))


def _name(node: ast.AST) -> str | None:
    if isinstance(node, ast.Subscript):
        inner = _name(node.value)
        index = node.slice
        if inner is None or not (isinstance(index, ast.Constant) and isinstance(index.value, int)
                                 and not isinstance(index.value, bool)):
            return None
        return f"{inner}.{index.value}"
    if isinstance(node, ast.Attribute):
        inner = _name(node.value)
        return None if inner is None else f"{inner}.{node.attr}"
    if isinstance(node, ast.Name):
        return node.id
    return None


def _quoted(text: str, limit: int = 80) -> str:
    """``text`` quoted, cut to ``limit`` characters with an ellipsis (an error quotes it)."""
    return repr(text) if len(text) <= limit else repr(text[:limit]) + "..."


def _check(node: ast.AST, names: list[str], text: str, where: str, top: bool,
           comparison: bool) -> None:
    bad = f"{where}: {_quoted(text)}"
    if isinstance(node, ast.Compare):
        if not (top and comparison):
            raise SweepError(f"{bad}: a comparison is allowed only as a constraint's whole "
                             f"expression")
        if not all(type(op) in _COMPARE for op in node.ops):
            raise SweepError(f"{bad}: use < <= > >= only")
        for child in (node.left, *node.comparators):
            _check(child, names, text, where, False, comparison)
        return
    if top and comparison:
        raise SweepError(f"{bad}: a constraint must compare, e.g. reach_m <= 9.0")
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise SweepError(f"{bad}: {node.value!r} is not a number")
        if isinstance(node.value, int) and abs(node.value) > 10**300:
            raise SweepError(f"{bad}: an integer of {len(str(abs(node.value)))} digits is out "
                             f"of range (at most 10^300)")
        if not math.isfinite(float(node.value)):
            raise SweepError(f"{bad}: {node.value!r} is not a finite number")
        return
    name = _name(node)
    if name is not None:
        if name in _FUNCTIONS:
            raise SweepError(f"{bad}: {name} is a function; call it, e.g. {name}(a, b)")
        names.append(name)
        return
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        _check(node.left, names, text, where, False, comparison)
        _check(node.right, names, text, where, False, comparison)
        return
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        _check(node.operand, names, text, where, False, comparison)
        return
    if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
            and node.func.id in _FUNCTIONS and not node.keywords and node.args):
        for arg in node.args:
            _check(arg, names, text, where, False, comparison)
        return
    raise SweepError(f"{bad}: only numbers, spec keys, + - * / ** ( ) and "
                     f"{', '.join(_FUNCTIONS)} are allowed")


def _eval(node: ast.AST, lookup: Callable[[str], float], text: str) -> float | bool:
    """The value of ``node``: every intermediate result a finite real number (SweepError
    naming the expression otherwise: inf, NaN, or a complex power such as (-8) ** (1/3))."""
    value = _eval_node(node, lookup, text)
    if isinstance(value, bool):
        return value
    if not isinstance(value, int | float):
        raise SweepError(f"{text!r}: {ast.unparse(node)} is not a real number ({value!r})")
    if not math.isfinite(value):
        raise SweepError(f"{text!r}: {ast.unparse(node)} is not finite ({value!r})")
    return value


def _eval_node(node: ast.AST, lookup: Callable[[str], float], text: str) -> float | bool:
    if isinstance(node, ast.Compare):
        left = _eval(node.left, lookup, text)
        for op, right_node in zip(node.ops, node.comparators, strict=True):
            right = _eval(right_node, lookup, text)
            if not _COMPARE[type(op)](left, right):
                return False
            left = right
        return True
    if isinstance(node, ast.Constant):
        assert isinstance(node.value, int | float)  # _check admits numbers only
        return float(node.value)
    name = _name(node)
    if name is not None:
        return float(lookup(name))
    if isinstance(node, ast.BinOp):
        try:
            return _BINARY[type(node.op)](_eval(node.left, lookup, text),
                                          _eval(node.right, lookup, text))
        except (ZeroDivisionError, OverflowError) as exc:
            raise SweepError(f"{text!r}: {exc}") from None
    if isinstance(node, ast.UnaryOp):
        value = _eval(node.operand, lookup, text)
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.Call):
        assert isinstance(node.func, ast.Name)  # _check admits calls of named functions only
        try:
            return float(_FUNCTIONS[node.func.id](*(_eval(a, lookup, text) for a in node.args)))
        except (ValueError, TypeError) as exc:
            raise SweepError(f"{text!r}: {node.func.id}: {exc}") from None
    raise SweepError(f"{text!r}: cannot evaluate")  # unreachable after _check


@dataclass(frozen=True)
class Derived:
    """A named derived value (a table column), e.g. ``reach_m``."""

    name: str
    expression: Expression


@dataclass(frozen=True)
class Constraint:
    """A constraint on a variant; a variant that breaks it is recorded as excluded."""

    expression: Expression


def derived_values(derived: Sequence[Derived], lookup: Callable[[str], float]
                   ) -> dict[str, float]:
    """Each derived value in order (a later one may use an earlier one's name)."""
    out: dict[str, float] = {}

    def look(name: str) -> float:
        return out[name] if name in out else lookup(name)

    for d in derived:
        try:
            out[d.name] = float(d.expression.evaluate(look))
        except SweepError as exc:
            raise SweepError(f"derived.{d.name}: {exc}") from None
    return out


def broken_constraints(constraints: Sequence[Constraint], lookup: Callable[[str], float]
                       ) -> list[str]:
    """The texts of the constraints that the variant breaks (empty: it is admissible)."""
    broken = []
    for i, c in enumerate(constraints):
        try:
            if not c.expression.evaluate(lookup):
                broken.append(c.expression.text)
        except SweepError as exc:
            raise SweepError(f"constraints[{i}]: {exc}") from None
    return broken
