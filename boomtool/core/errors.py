"""The one exception tree of boomtool.

Every user-facing error names the file, the field path, the bad value and the rule it broke.
"""

from __future__ import annotations

import reprlib
import unicodedata
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Problem:
    """One thing wrong with an input: where, what value, which rule.

    source: file name (or "<string>"); path: dotted field path such as ``joints.jib.speed``.
    """

    source: str
    path: str
    value: object
    rule: str

    def __str__(self) -> str:
        source, path = printable(self.source), printable(self.path)
        where = f"{source}: {path}" if path else source
        if self.value is _NO_VALUE:
            return f"{where}: {self.rule}"
        return f"{where}: {_short(self.value)}: {self.rule}"


class _NoValue:
    def __repr__(self) -> str:
        return "<no value>"


_NO_VALUE = _NoValue()
NO_VALUE: object = _NO_VALUE


class _ShortRepr(reprlib.Repr):
    """A repr that stops early: a few items per container, a few levels, short strings, so a
    value that aliases expand to 10⁹ items (or a 10⁴⁰⁰ integer) is never formatted in full."""

    def __init__(self) -> None:
        super().__init__()
        self.maxlevel, self.maxdict, self.maxlist, self.maxtuple = 3, 4, 6, 6
        self.maxset = self.maxfrozenset = self.maxdeque = self.maxarray = 6
        self.maxstring, self.maxother, self.maxlong = 70, 70, 40

    def repr_float(self, value: float, level: int) -> str:
        # 15 significant digits: what a user wrote (118), not the conversion's 118.00000000000001
        return repr(float(f"{value:.15g}"))


_SHORT = _ShortRepr()


def _short(value: object, limit: int = 60) -> str:
    text = value if isinstance(value, _Quoted) else _SHORT.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class _Quoted(str):
    """Text shown as the value as it is (already formatted, e.g. ``'<a mapping>'``)."""


def quoted(text: str) -> object:
    """A problem value shown verbatim (no repr quotes)."""
    return _Quoted(printable(text))


def printable(text: str, limit: int = 200) -> str:
    """``text`` safe for a terminal: control characters, lone surrogates and other invisible
    characters as escapes (``\\x1b``, ``\\ud800``), at most ``limit`` characters."""
    text = str(text)
    if len(text) > limit:
        text = text[: limit - 3] + "..."
    if text.isprintable():
        return text
    out = []
    for ch in text:
        if ch.isprintable() and unicodedata.category(ch) != "Cs":
            out.append(ch)
        else:
            out.append(repr(ch)[1:-1] if ch != "'" else ch)
    return "".join(out)


class BoomtoolError(Exception):
    """Base of every error that boomtool reports to a user (exit code 1).

    Structured fields, for callers that act on an error rather than print it: ``what``, the
    input, option or quantity at fault ("" if none is singled out), and ``value``, its value
    (:data:`NO_VALUE` if none). The message says the same for a person."""

    def __init__(self, message: str = "", *, what: str = "", value: object = _NO_VALUE):
        super().__init__(message)
        self.what = what
        self.value = value

    def __reduce__(self) -> tuple[Callable[..., BoomtoolError],
                                  tuple[type[BoomtoolError], tuple[Any, ...], dict[str, Any]]]:
        # rebuilt without calling __init__, so subclasses' fields survive a process pool
        return _rebuild, (type(self), self.args, self.__dict__)


def _rebuild(cls: type[BoomtoolError], args: tuple[Any, ...], state: dict[str, Any]
             ) -> BoomtoolError:
    error = cls.__new__(cls)
    error.args = args
    error.__dict__.update(state)
    return error


class SpecError(BoomtoolError):
    """A spec (YAML or URDF) broke one or more rules; carries every problem found."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class KinematicsError(BoomtoolError):
    """A tip position or configuration outside what the boom can do."""


class SimulationError(BoomtoolError):
    """A cycle could not be completed (unreachable point, stuck at a limit)."""


class ExportError(BoomtoolError):
    """Code generation or its back-to-back verification failed."""


class BoundsError(BoomtoolError):
    """A bound could not be set up (bad segment, speed or grid; unsupported hydraulics)."""


class BudgetError(BoomtoolError):
    """A computation refused before it starts because its estimated work exceeds a limit:
    ``what`` names the work (``simulation_steps``, ``table_nodes``, ``fit_cells``), ``value`` is
    the estimate and ``limit`` the limit, in the same unit."""

    def __init__(self, message: str, *, what: str = "", value: object = _NO_VALUE,
                 limit: float | None = None):
        super().__init__(message, what=what, value=value)
        self.limit = limit


class TuneError(BoomtoolError):
    """tune --strict: the fitted schedule is worse than the spec's own on its cycles
    (``fitted_s``, ``own_s``: their total cycle times [s])."""

    def __init__(self, message: str, *, fitted_s: float, own_s: float):
        super().__init__(message, what="schedule", value=fitted_s)
        self.fitted_s = fitted_s
        self.own_s = own_s


class CriteriaError(BoomtoolError):
    """A criteria file that breaks its rules."""


class ReportError(BoomtoolError):
    """A report could not be made (unknown format, unknown cycle, bad option)."""


class SweepError(BoomtoolError):
    """A sweep definition that breaks its rules (a bad --vary, expression or sweep file)."""


class EngineError(BoomtoolError):
    """The engine could not run (no scheduler at the address, Dask missing, a bad --scheduler)."""
