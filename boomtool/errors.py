"""The one exception tree of boomtool.

Every user-facing error names the file, the field path, the bad value and the rule it broke.
"""

from __future__ import annotations

import reprlib
import unicodedata
from dataclasses import dataclass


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
    """Base of every error that boomtool reports to a user (exit code 1)."""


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
