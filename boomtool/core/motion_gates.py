"""The gates judged on the motion the crane makes (:data:`MOTION_GATES`, ``scenarios``,
``robust``): the worst case per gate and plant over the scenario battery and the cycles,
with where it happened, and the battery's rows per scenario and plant
(:mod:`boomtool.core.gates` runs them among the others)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from boomtool.core.gate_result import GateResult
from boomtool.core.gate_result import gate as _gate
from boomtool.core.measures import motion_figures
from boomtool.core.scenario_data import BatteryResult, Extreme, ScenarioMeasures
from boomtool.core.simulate import CycleRun
from boomtool.core.spec import JOINT_NAMES, BoomSpec

if TYPE_CHECKING:
    from boomtool.core.control import Controller

#: The gates judged on achieved motion, per plant (``robust`` repeats them on the others).
MOTION_GATES: tuple[str, ...] = ("end_stop_speed", "release_distance", "off_line",
                                 "accel_limits", "chatter")
#: Tip travel after a release within this much is never judged against its reference [m].
RELEASE_FLOOR_M = 0.01


#: The motion gates' default thresholds (in :data:`boomtool.core.gates.DEFAULT_THRESHOLDS`).
MOTION_THRESHOLDS: dict[str, float] = {
    "end_stop_speed": 0.10,      # achieved speed reaching a position limit / its limit, at most
    "release_distance": 1.25,    # tip travel after a release / what decelerations allow, at most
    "off_line_m": 0.025,         # tip's distance from its commanded line or path [m], at most
    "accel_limits": 0.02,        # achieved acceleration's relative excess of its limit, at most
    "chatter_per_s": 2.0,        # acceleration sign changes per second on a limit, at most
}
#: Threshold key of each motion gate.
_THRESHOLD_KEY = {"end_stop_speed": "end_stop_speed", "release_distance": "release_distance",
                  "off_line": "off_line_m", "accel_limits": "accel_limits",
                  "chatter": "chatter_per_s"}


@dataclass
class _Worst:
    """The cases of one motion gate on one plant: every (value, where) seen, and the worst."""

    value: float = 0.0
    where: str = ""
    cases: list[tuple[float, str]] = field(default_factory=list)

    def see(self, value: float, where: str) -> None:
        self.cases.append((value, where))
        if value > self.value or not self.where:
            self.value, self.where = value, where

    def others(self, limit: float, count: int = 2) -> list[tuple[float, str]]:
        """The next worst cases above ``limit`` (the worst scenario and the worst cycle
        first, when the worst case is the other kind), at most ``count``."""
        over = sorted((c for c in self.cases if c[0] > limit and c[1] != self.where),
                      key=lambda c: -c[0])
        chosen: list[tuple[float, str]] = []
        for kind in ("scenario ", "cycle "):
            if not self.where.startswith(kind):
                chosen += [c for c in over if c[1].startswith(kind)][:1]
        chosen += [c for c in over if c not in chosen]
        return chosen[:count]


def _where(source: str, extreme: Extreme) -> str:
    joint = f"{extreme.joint} " if extreme.joint else "tip "
    return f"{source}: {joint}at t = {extreme.t:.2f} s"


def _plant_worst(spec: BoomSpec, battery: BatteryResult, plant: str, runs: list[CycleRun],
                 ctrl: Controller) -> dict[str, _Worst]:
    """Per motion gate the worst value on one plant, over its scenarios and cycles; the
    measure of each gate as its threshold reads it (release: (travel − floor) / reference,
    accel: achieved / limit − 1)."""
    worst = {g: _Worst() for g in MOTION_GATES}
    for m in battery.on(plant):
        for gate, (value, where) in _measure_values(m).items():
            worst[gate].see(value, where)
    for item in runs:
        if item.result is None:
            continue
        fig = motion_figures(item.result.series, ctrl)
        source = f"cycle {item.cycle.name} ({plant} plant)"
        worst["end_stop_speed"].see(fig.end_stop.value, _where(source, fig.end_stop))
        worst["accel_limits"].see(fig.accel.value - 1.0, _where(source, fig.accel))
        worst["chatter"].see(fig.chatter.value, _where(source, fig.chatter))
        for seg in item.result.segments:
            worst["off_line"].see(seg.max_path_error_m,
                                  f"{source}: tip on segment {seg.index + 1}")
    return worst


def _measure_values(m: ScenarioMeasures) -> dict[str, tuple[float, str]]:
    """Per motion gate the value of one scenario run as its threshold reads it, and where
    (empty for a run that failed)."""
    if m.error:
        return {}
    source = f"scenario {m.scenario} ({m.plant} plant)"
    out = {"end_stop_speed": (m.end_stop.value, _where(source, m.end_stop)),
           "off_line": (m.off_line_m.value, _where(source, m.off_line_m)),
           "accel_limits": (m.accel.value - 1.0, _where(source, m.accel)),
           "chatter": (m.chatter_per_s.value, _where(source, m.chatter_per_s))}
    if m.stop_distance_m is not None and m.release_reference_m is not None:
        excess = max(m.stop_distance_m - RELEASE_FLOOR_M, 0.0)
        ratio = (excess / m.release_reference_m if m.release_reference_m > 0
                 else (math.inf if excess > 0 else 0.0))
        out["release_distance"] = (
            ratio, f"{source}: the tip travels {m.stop_distance_m * 1e3:.0f} mm after the "
                   f"release, the joints' deceleration allows {m.release_reference_m * 1e3:.0f}"
                   f" mm")
    return out


def worst_scenario(battery: BatteryResult, thresholds: Mapping[str, float]
                   ) -> tuple[ScenarioMeasures, str] | None:
    """The scenario run furthest beyond a motion gate's threshold (value / threshold; the
    acceleration as achieved / allowed) and that gate; None if every run is within them."""
    limits = {**MOTION_THRESHOLDS, **thresholds}
    best: tuple[float, ScenarioMeasures, str] | None = None
    for m in battery.measures:
        for gate, (value, _) in _measure_values(m).items():
            limit = limits[_THRESHOLD_KEY[gate]]
            if value <= limit:
                continue
            score = ((value + 1.0) / (limit + 1.0) if gate == "accel_limits"
                     else value / limit if limit > 0 else math.inf)
            if gate == "accel_limits" and not math.isfinite(value):
                score = 1.0  # a joint without a limit: shown only when nothing else fails
            if best is None or score > best[0]:
                best = (score, m, gate)
    return None if best is None else (best[1], best[2])


def scenario_rows(battery: BatteryResult, thresholds: Mapping[str, float]
                  ) -> tuple[dict[str, Any], ...]:
    """One plain row per scenario run (JSON-ready: SI figures, None where not measured): its
    measures, the motion gates it fails (``failed``) and ``passed``."""
    limits = {**MOTION_THRESHOLDS, **thresholds}
    rows = []
    for m in battery.measures:
        values = _measure_values(m)
        failed = [g for g, (v, _) in values.items() if v > limits[_THRESHOLD_KEY[g]]]
        rows.append({
            "scenario": m.scenario, "kind": m.kind, "plant": m.plant,
            "passed": not failed and not m.error, "failed": failed, "error": m.error or None,
            "duration_s": m.duration_s,
            "end_stop_share": m.end_stop.value, "end_stop_joint": m.end_stop.joint or None,
            "end_stop_t_s": m.end_stop.t, "end_stop_reached": m.end_stop_reached,
            "stop_distance_m": m.stop_distance_m, "stop_time_s": m.stop_time_s,
            "release_reference_m": m.release_reference_m,
            "off_line_m": m.off_line_m.value, "off_line_t_s": m.off_line_m.t,
            "overshoot_m": m.overshoot_m, "over_speed_m_per_s": m.over_speed,
            "accel_ratio": m.accel.value, "accel_joint": m.accel.joint or None,
            "accel_t_s": m.accel.t, "max_accel": dict(m.max_accel),
            "max_jerk": dict(m.max_jerk), "chatter_per_s": m.chatter_per_s.value,
            "chatter_joint": m.chatter_per_s.joint or None, "stuck_s": m.stuck_s,
            "min_radius_m": m.min_radius_m, "residual_sway_m": m.residual_sway_m,
            # the rated payload's actuator load (pressure / relief; None without a chart)
            "actuator_load": None if m.actuator_load is None else m.actuator_load.value,
            "actuator_load_joint": None if m.actuator_load is None else m.actuator_load.joint,
            "actuator_load_static": None if m.actuator_load is None else m.actuator_load.part})
    return tuple(rows)


def _figure(gate: str, value: float) -> str:
    """A motion gate's value as its messages give it."""
    return {"end_stop_speed": f"{value:.0%}", "release_distance": f"{value:.2f} x",
            "off_line": f"{value * 1e3:.1f} mm", "accel_limits": f"{value + 1.0:.2f} x",
            "chatter": f"{value:.1f} /s"}[gate]


def _motion_message(gate: str, worst: _Worst, limit: float) -> str:
    """The worst case's sentence, then the next worst cases (another kind first)."""
    others = worst.others(limit)
    also = ("; also " + "; ".join(f"{where}: {_figure(gate, value)}" for value, where in others)
            if others else "")
    return _worst_sentence(gate, worst, limit) + also


def _worst_sentence(gate: str, worst: _Worst, limit: float) -> str:
    value = worst.value
    if gate == "end_stop_speed":
        return (f"{worst.where} reaches its position limit at {value:.0%} of its speed limit "
                f"(threshold {limit:.0%})")
    if gate == "release_distance":
        return (f"{worst.where}: {value:.2f} x what the deceleration allows (threshold "
                f"{limit:g} x, {RELEASE_FLOOR_M * 1e3:g} mm free)")
    if gate == "off_line":
        return (f"{worst.where}: {value * 1e3:.1f} mm from the commanded line (threshold "
                f"{limit * 1e3:g} mm)")
    if gate == "accel_limits":
        return (f"{worst.where}: achieved acceleration {value + 1.0:.2f} x its limit "
                f"(threshold {1.0 + limit:.2f} x)")
    return (f"{worst.where}: {value:.1f} acceleration sign changes per second on a limit "
            f"(threshold {limit:g} /s)")


def motion_gates(spec: BoomSpec, battery: BatteryResult, plant_runs: Mapping[str, list[CycleRun]],
                 thresholds: Mapping[str, float], notes: list[str]) -> list[GateResult]:
    """The gates judged on achieved motion (:data:`MOTION_GATES` on the spec's plant, over
    the scenario battery and the cycles), ``scenarios`` (every run ran) and ``robust`` (the
    motion gates on every other plant of the battery). Appends to ``notes`` what the battery
    could not exercise (an end stop no push reached)."""
    from boomtool.core.control import Controller

    ctrl = Controller.from_spec(spec)  # the spec's schedule (evaluate_spec ensures one)
    failed = [m for m in battery.measures if m.error]
    out = []
    per_plant = {p.name: _plant_worst(spec, battery, p.name, list(plant_runs.get(p.name, [])),
                                      ctrl) for p in battery.plants}
    missing = [n for n, a in zip(JOINT_NAMES, ctrl.accel, strict=True) if not math.isfinite(a)]
    for gate in MOTION_GATES:
        limit = thresholds[_THRESHOLD_KEY[gate]]
        worst = per_plant["spec"][gate]
        if gate == "accel_limits" and missing:
            out.append(GateResult(gate, False, math.inf, limit,
                                  f"{', '.join(missing)}: no acceleration limit (a crane ECU "
                                  f"must ramp every joint: give accel_* and decel_* in the "
                                  f"spec)"))
            continue
        out.append(_gate(gate, worst.value <= limit, worst.value, limit,
                         _motion_message(gate, worst, limit)))
    if not battery.scenarios:
        out.insert(1, GateResult("scenarios", None, None, 0.0,
                                 "not run: the scenario battery was left out (--scenarios none)"))
    else:
        out.insert(1, _gate("scenarios", not failed, float(len(failed)), 0.0,
                            f"{len(failed)} of {len(battery.measures)} scenario run(s) failed: "
                            + "; ".join(f"{m.scenario} ({m.plant} plant): {m.error}"
                                        for m in failed[:3])))
    problems = []
    for variant in battery.plants:
        if variant.name == "spec":
            continue
        for gate in MOTION_GATES:
            limit = thresholds[_THRESHOLD_KEY[gate]]
            worst = per_plant[variant.name][gate]
            if gate == "accel_limits" and missing:
                continue  # failed on the spec's plant already
            if worst.value > limit:
                problems.append(f"{gate}: " + _motion_message(gate, worst, limit))
        for item in plant_runs.get(variant.name, []):
            if item.result is None:
                problems.append(f"cycles: {item.cycle.name} fails on the {variant.name} "
                                f"plant: {item.error}")
    plants = ", ".join(f"{v.name} ({v.note})" for v in battery.plants if v.name != "spec")
    if len(battery.plants) < 2:
        out.append(GateResult("robust", None, None, 0.0,
                              "not run: no other plant (--scenarios none)"))
    else:
        hint = ""
        if problems and not ctrl.valve_model:  # what would let the law brake ahead of them
            hint = (" (the law brakes on the measured position: control.braking is measured)"
                    if spec.control.braking == "measured" else
                    " (the law has no valve model: give the joints' valve_lag_s and "
                    "valve_delay_s so that it brakes ahead of them, docs/control.md)")
        out.append(_gate("robust", not problems, float(len(problems)), 0.0,
                         f"{len(problems)} failure(s) on the other plants [{plants}]{hint}: "
                         + "; ".join(problems[:4]) + ("; ..." if len(problems) > 4 else "")))
    for m in battery.on("spec"):
        if m.end_stop_reached is False:
            sc = next(s for s in battery.scenarios if s.name == m.scenario)
            notes.append(f"scenario {m.scenario}: the {sc.joint} did not reach its {sc.side} "
                         f"stop (the push found no line that drives it there first); that "
                         f"stop's arrival speed is not measured")
    return out
