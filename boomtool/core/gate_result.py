"""One gate's result: the value it measured, its threshold, pass/fail and the message."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GateResult:
    """One gate: passed (None when turned off), measured value and threshold (None where a gate
    is pass/fail only), and a message naming both on failure."""

    gate: str
    passed: bool | None
    value: float | None
    threshold: float | None
    message: str = ""


def gate(name: str, ok: bool, value: float | None, threshold: float | None,
         message: str) -> GateResult:
    """A judged gate: the message is kept only when it failed."""
    return GateResult(name, bool(ok), value, threshold, "" if ok else message)


def not_judged(name: str, threshold: float | None, why: str) -> GateResult:
    """A gate that could not be judged (passed None): the verdict names it."""
    return GateResult(name, None, None, threshold, f"not judged: {why}")
