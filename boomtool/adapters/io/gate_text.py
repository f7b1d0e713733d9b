"""A gate's value and threshold as text, in its unit (the report's verdict table and check's
table print the same)."""

from __future__ import annotations

import math

_GATE_FORMATS: dict[str, tuple[str, str]] = {
    "valid": ("{:.0f}", " problem(s)"), "cycles": ("{:.0f}", " failed"),
    "capacity_mean": ("{:.3f}", ""), "capacity_p5": ("{:.3f}", ""),
    "capacity_path": ("{:.3f}", ""), "slowdown": ("{:.1%}", ""), "d3_lag": ("{:.3f}", " m"),
    "joint_limits": ("{:.3g}", ""), "end_stop_speed": ("{:.0%}", ""),
    "singularity": ("{:.3f}", ""), "pump_limited": ("{:.0%}", ""), "export": ("{:.3g}", ""),
    "export_tolerance": ("{:.2f}", " mm"), "table_error": ("{:.2f}", " mm"),
    "scenarios": ("{:.0f}", " failed"), "release_distance": ("{:.2f}", " x"),
    "off_line": ("{:.3f}", " m"), "accel_limits": ("{:.0%}", " over"),
    "chatter": ("{:.1f}", " /s"), "robust": ("{:.0f}", " failure(s)"),
    "rated_load": ("{:.2f}", " x rated"), "pressure_margin": ("{:.0%}", " of relief"),
    "stroke": ("{:.2f}", " x available"), "stability": ("{:.2f}", " stab./tip."),
    "structure": ("{:.0%}", " of allowed"),
}
#: Gates whose threshold is a least value (the others: a largest).
AT_LEAST = frozenset({"capacity_mean", "capacity_p5", "capacity_path", "singularity",
                      "rated_load", "pressure_margin", "stability"})


def gate_value_text(gate: str, value: float | None, threshold: bool = False) -> str:
    """A gate's value (or threshold, with its direction) for display: '—' when there is none."""
    if value is None or not math.isfinite(value):
        return "—"
    fmt, unit = _GATE_FORMATS.get(gate, ("{:.4g}", ""))
    text = fmt.format(0.0 if abs(value) < 5e-4 and "%" in fmt else value) + unit
    if gate == "singularity":
        text += f" ({math.degrees(math.asin(min(1.0, abs(value)))):.1f} deg)"
    if threshold:
        text = ("≥ " if gate in AT_LEAST else "≤ ") + text
    return text
