"""The gates of a boom variant as data: each measured on a loaded spec, with its threshold.

Gates, each with a measured value and a threshold:


====================  ========================================================================
``valid``             the spec loads (every problem listed on failure)
``capacity_mean``     mean capacity ratio of the variant's schedule over the workspace >= threshold
``capacity_p5``       its 5th percentile >= threshold
``capacity_path``     the smallest capacity ratio along each cycle's path >= threshold
``rated_load``        what the actuators lift at each point of the rated load chart / its
                      rated payload >= threshold (:mod:`boomtool.core.rating_gates`, as the
                      four below; each judged only with its data)
``pressure_margin``   1 − the largest actuator pressure / relief along the cycles and scenarios
                      with the rated payload >= threshold
``stroke``            the travel a cylinder needs / what it gives <= threshold
``stability``         least stabilising / tipping moment about the supports >= the spec's margin
``structure``         root bending stress × safety factor / yield <= threshold
``cycles``            every standard cycle completes
``slowdown``          each segment's time / ideal time − 1 <= threshold
``d3_lag``            the largest |d3 − d3_schedule| along the cycles [m] <= threshold
``joint_limits``      no joint speed above its limit, no position outside its limits, at any step
``end_stop_speed``    the achieved speed at which any joint reaches a position limit, as a
                      share of its speed limit, over the cycles and the scenarios, <= threshold
``scenarios``         every scenario of the battery runs on every plant (core/scenarios.py)
``release_distance``  tip travel after a release <= threshold × what the joints' deceleration
                      limits and the valves allow (+ ``RELEASE_FLOOR_M``)
``off_line``          the tip's largest distance from its commanded line (scenarios) or path
                      (cycles) [m] <= threshold
``accel_limits``      every joint has acceleration limits and its achieved acceleration stays
                      within them (relative excess <= threshold)
``chatter``           acceleration sign changes per second while a joint sits on a limit
                      <= threshold
``robust``            end_stop_speed, release_distance, off_line, accel_limits and chatter also
                      hold on the ideal plant and at x0.5 and x1.5 valve lag and delay
``singularity``       the smallest |sin θ2| reached on the cycles >= threshold (the threshold
                      must lie inside the jib's range, else the gate cannot trip: a warning)
``pump_limited``      the share of each cycle's time the shared pump sets the speed <= threshold
``export``            the C export's back-to-back verification passes
``export_tolerance``  the exported d3 tables meet the export's tolerance [mm]
``table_error``       the exported d3 tables' error bound against the schedule [mm] <= threshold
====================  ========================================================================

A spec without a schedule is fitted first (circles); one without lift data fails the capacity
gates (there is nothing to measure). The export gates judge an export's summary, made by the
caller (the core makes no files): ``boomtool check`` (boomtool/app/check.py) makes and verifies
the default C export; the report judges the summary it is given.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from boomtool.core.backend import StepBackend
from boomtool.core.cycles import standard_cycles
from boomtool.core.errors import BoomtoolError
from boomtool.core.fit import CapacityMap
from boomtool.core.gate_result import GateResult as GateResult  # re-exported
from boomtool.core.gate_result import gate as _gate
from boomtool.core.kinematics import elbow_angle
from boomtool.core.motion_gates import _THRESHOLD_KEY, MOTION_THRESHOLDS, motion_gates
from boomtool.core.motion_gates import MOTION_GATES as MOTION_GATES  # re-exported
from boomtool.core.plant import ValveDynamics, controller_spec
from boomtool.core.rating_gates import (
    DEFAULT_RATING_THRESHOLDS,
    RATING_GATES,
    RATING_MEANING,
    rating_gates,
)
from boomtool.core.scenario_data import BatteryResult
from boomtool.core.scenarios import run_battery
from boomtool.core.simulate import CycleResult, simulate_cycle
from boomtool.core.simulate import CycleRun as CycleRun  # re-exported
from boomtool.core.spec import JOINT_NAMES, BoomSpec

#: Makes and verifies an export of a spec at the thresholds: its ``summary()``, or the error text.
Exporter = Callable[[BoomSpec, Mapping[str, float]], Mapping[str, Any] | str]

GATES: tuple[str, ...] = ("valid", "capacity_mean", "capacity_p5", "capacity_path",
                          *RATING_GATES, "cycles",
                          "slowdown", "d3_lag", "joint_limits", "end_stop_speed", "scenarios",
                          "release_distance", "off_line", "accel_limits", "chatter", "robust",
                          "singularity", "pump_limited", "export", "export_tolerance",
                          "table_error")
DEFAULT_THRESHOLDS: dict[str, float] = {
    "capacity_mean": 0.85,       # mean capacity ratio, at least
    "capacity_p5": 0.50,         # 5th percentile of the capacity ratio, at least
    "capacity_path": 0.75,       # smallest capacity ratio along a cycle's path, at least
    "slowdown": 0.25,            # segment time / ideal − 1, at most
    "d3_lag_m": 0.5,             # largest |d3 − d3_schedule| on the cycles [m], at most
    "joint_limits": 1e-6,        # relative excess of a speed or position limit, at most
    "singularity_sin": 0.15,     # smallest |sin θ2| on the cycles, at least (8.6 deg)
    "pump_limited": 0.30,        # share of a cycle's time the pump sets the speed, at most
    "export_tolerance_mm": 5.0,  # d3 tolerance of the export's tables [mm] (their bound within)
    "table_error_mm": 10.0,      # d3 error bound of the exported tables (default export), at most
    **MOTION_THRESHOLDS,
    **DEFAULT_RATING_THRESHOLDS,
}
#: What each gate measures, one line each (reports and docs show it beside the figures).
GATE_MEANING: dict[str, str] = {
    "valid": "the spec loads (number of problems)",
    "capacity_mean": "mean capacity ratio over the workspace (payload with the schedule's d3 "
                     "/ with the best d3), at least",
    "capacity_p5": "5th percentile of that ratio over the workspace, at least",
    "capacity_path": "smallest capacity ratio along each cycle's path, at least",
    "cycles": "every cycle completes (number that failed)",
    "slowdown": "largest segment time / ideal time − 1, at most",
    "d3_lag": "largest |d3 − d3 of the schedule| along the cycles, at most",
    "joint_limits": "largest excess of a speed or position limit (relative), at most",
    "end_stop_speed": "achieved speed at which a joint reaches a position limit / its speed "
                      "limit, cycles and scenarios, at most",
    "scenarios": "every scenario runs on every plant (number that failed)",
    "release_distance": "tip travel after a release / what the joints' deceleration and the "
                        "valves allow, at most",
    "off_line": "tip's largest distance from its commanded line (scenarios) or path "
                "(cycles), at most",
    "accel_limits": "every joint has acceleration limits; achieved acceleration's excess of "
                    "them (relative), at most",
    "chatter": "acceleration sign changes per second while a joint sits on a limit, at most",
    "robust": "the motion gates on the ideal plant and at x0.5 / x1.5 valve lag and delay "
              "(number of failures)",
    "singularity": "smallest |sin θ2| on the cycles (0: jib stretched or folded), at least",
    "pump_limited": "share of a cycle's time the shared pump sets the speed, at most",
    "export": "generated C against the model, back to back (worst / tolerance), at most",
    "export_tolerance": "d3 error of the exported tables, within the export tolerance",
    "table_error": "d3 error bound of the exported tables, at most",
    **RATING_MEANING,
}
#: Threshold keys of earlier versions whose meaning changed, with what replaces them.
RETIRED_THRESHOLDS: dict[str, str] = {
    "singularity": "singularity_sin (the smallest |sin θ2| on the cycles, at least; the "
                   "seconds with the singular flag could never trip)",
}
#: The capacity map check measures on: cells per axis and extension values (as the report).
MAP_GRID = 120
MAP_ND3 = 41
#: Capacity ratio along a path is evaluated every this many simulation steps.
PATH_STRIDE = 25


@dataclass(frozen=True)
class VariantResult:
    """The gates of one variant (a spec file): its name, path, gates, the warnings about
    the gates themselves and the scenario battery's rows (:func:`scenario_rows`); passed
    unless a gate failed (turned-off gates do not count)."""

    variant: str
    path: str
    gates: tuple[GateResult, ...]
    warnings: tuple[str, ...] = ()
    scenarios: tuple[dict[str, Any], ...] = ()
    #: the control step the motion gates judged: ``c`` (the generated C, compiled into the
    #: loop), ``python`` (the reference model), ``-`` (nothing simulated)
    controller: str = "python"

    @property
    def passed(self) -> bool:
        return all(g.passed is not False for g in self.gates)


def apply_enabled(gates: list[GateResult], enabled: Mapping[str, bool]) -> tuple[GateResult, ...]:
    """Gates turned off by a criteria file keep their figures but read "turned off"."""
    return tuple(g if enabled.get(g.gate, True) else
                 GateResult(g.gate, None, g.value, g.threshold, "turned off") for g in gates)



@dataclass(frozen=True)
class Evaluation:
    """The gates of one valid spec (every gate of :data:`GATES` but ``valid``, in order), the
    warnings about the gates themselves, and the spec evaluated (fitted if it had no schedule).
    """

    spec: BoomSpec
    gates: tuple[GateResult, ...]
    warnings: tuple[str, ...]
    battery: BatteryResult | None = None

    def gate(self, name: str) -> GateResult:
        return next(g for g in self.gates if g.gate == name)


def evaluate_spec(spec: BoomSpec, thresholds: Mapping[str, float] | None = None, *,
                  cmap: CapacityMap | None = None, runs: list[CycleRun] | None = None,
                  export_summary: Mapping[str, Any] | str | None = None,
                  export: Exporter | None = None,
                  battery: BatteryResult | None = None,
                  scenarios: str = "full", backend: StepBackend | None = None) -> Evaluation:
    """Every gate of a loaded spec as data: value, threshold, pass/fail, message.

    thresholds: overrides of :data:`DEFAULT_THRESHOLDS`. cmap, runs: a capacity map and the
    standard cycles' simulations already made (else computed: a ``MAP_GRID`` map, exact
    saturation). export_summary: an export's ``summary()`` to judge; without one, ``export``
    makes it (an :data:`Exporter`), and without either the export gates are not run.
    battery: the scenario battery already run (else run: :func:`boomtool.core.scenarios.
    run_battery`, at ``scenarios``: one of :data:`boomtool.core.scenario_data.LEVELS`); the
    cycles are also run on its other plants for ``robust``. backend: the control step judged
    (:mod:`boomtool.core.backend`; default the Python step): cycles and scenarios run it."""
    limits = {**DEFAULT_THRESHOLDS, **(thresholds or {})}
    spec, fit_note, fitted_map = _with_schedule(spec)
    cmap = cmap if cmap is not None else fitted_map
    if cmap is None and spec.lift is not None and spec.schedule is not None:
        from boomtool.core.fit import capacity_map

        cmap = capacity_map(spec, MAP_GRID, MAP_GRID, MAP_ND3)
    if runs is None:
        runs = simulate_runs(spec, backend=backend)
    gates = _capacity_gates(spec, cmap, limits, fit_note)
    gates.insert(2, _capacity_path_gate(spec, runs, limits, fit_note))
    gates += _cycle_gates(spec, runs, limits)
    notes: list[str] = []
    if spec.schedule is not None:
        if battery is None:
            battery = run_battery(spec, level=scenarios, backend=backend)
        plant_runs = {"spec": runs}
        for variant in battery.plants:
            if variant.name != "spec":
                plant_runs[variant.name] = simulate_runs(spec, variant.dynamics, backend)
        gates += motion_gates(spec, battery, plant_runs, limits, notes)
    else:
        gates += [GateResult(g, False, None, limits.get(_THRESHOLD_KEY.get(g, g)),
                             "no schedule to simulate")
                  for g in ("end_stop_speed", "scenarios", *MOTION_GATES[1:], "robust")]
    if export_summary is None and export is not None and spec.schedule is not None:
        export_summary = export(spec, limits)
    gates += export_gates(spec, export_summary, limits)
    gates += rating_gates(spec, runs, battery.on("spec") if battery is not None else (), limits)
    order = {g: i for i, g in enumerate(GATES)}
    gates.sort(key=lambda g: order[g.gate])
    return Evaluation(spec, tuple(gates), tuple(gate_warnings(spec, limits)) + tuple(notes),
                      battery)


def simulate_runs(spec: BoomSpec, dynamics: ValveDynamics | None = None,
                  backend: StepBackend | None = None) -> list[CycleRun]:
    """The standard cycles simulated (exact saturation; on ``dynamics``, default the spec's
    valves; the control step of ``backend``, default Python); failures kept as errors."""
    if spec.schedule is None:
        return []
    runs = []
    for cycle in standard_cycles(spec):
        try:
            runs.append(CycleRun(cycle, simulate_cycle(controller_spec(spec, dynamics), cycle,
                                                       dynamics=dynamics, backend=backend)))
        except BoomtoolError as exc:
            runs.append(CycleRun(cycle, None, str(exc)))
    return runs


def gate_warnings(spec: BoomSpec, thresholds: Mapping[str, float]) -> list[str]:
    """Thresholds that make a gate unable to trip for this boom."""
    jib = spec.joints["jib"]
    floor = min(abs(math.sin(jib.lower)), abs(math.sin(jib.upper)))
    limit = thresholds["singularity_sin"]
    if limit <= floor:
        return [f"singularity: threshold |sin θ2| >= {limit:g} lies outside the jib's range "
                f"({math.degrees(jib.lower):g}..{math.degrees(jib.upper):g} deg, where |sin θ2| "
                f">= {floor:.3f}): the gate cannot trip; raise singularity_sin above {floor:.3f}"]
    return []


def _with_schedule(spec: BoomSpec) -> tuple[BoomSpec, str, CapacityMap | None]:
    if spec.schedule is not None:
        return spec, "", None
    if spec.lift is None:
        return spec, "no schedule and no lift data to fit one", None
    from boomtool.core.fit import default_design_speed, fit

    result = fit(spec, "circles", default_design_speed(spec), grid=MAP_GRID, nd3=MAP_ND3)
    return result.spec, "schedule fitted by check", result.map


def _capacity_gates(spec: BoomSpec, cmap: CapacityMap | None, thresholds: Mapping[str, float],
                    note: str) -> list[GateResult]:
    if spec.lift is None or spec.schedule is None or cmap is None:
        why = note or "no lift data: the capacity ratio cannot be measured"
        return [GateResult(g, False, None, thresholds[g], why)
                for g in ("capacity_mean", "capacity_p5")]
    from boomtool.core.fit import ratio_stats, schedule_capacity_ratio
    from boomtool.core.schedule import make_schedule

    ratios = schedule_capacity_ratio(spec, cmap, make_schedule(spec.schedule))
    stats = ratio_stats(ratios[np.isfinite(ratios)])
    out = []
    for gate, value in (("capacity_mean", stats.mean), ("capacity_p5", stats.p5)):
        limit = thresholds[gate]
        out.append(_gate(gate, value >= limit, value, limit,
                         f"{gate.replace('_', ' ')} {value:.3f} is below the threshold "
                         f"{limit:.3f}"))
    return out


def path_capacity(spec: BoomSpec, run: CycleResult, stride: int = PATH_STRIDE) -> np.ndarray:
    """Capacity ratio (actual d3 against the best extension) along a simulated path, every
    ``stride`` steps and at the last one, shape (n,); NaN where a point holds no payload."""
    from boomtool.core.fit import point_capacity_ratio

    idx = np.unique(np.r_[np.arange(0, len(run.series), stride), len(run.series) - 1])
    return point_capacity_ratio(spec, run.column("r_m")[idx], run.column("z_m")[idx],
                                run.column("d3_m")[idx])


def _capacity_path_gate(spec: BoomSpec, runs: list[CycleRun], thresholds: Mapping[str, float],
                        note: str) -> GateResult:
    limit = thresholds["capacity_path"]
    done = [r for r in runs if r.result is not None]
    if spec.lift is None or not done:
        why = note or ("no lift data: the capacity ratio cannot be measured" if spec.lift is None
                       else "no cycle was simulated")
        return GateResult("capacity_path", False, None, limit, why)
    worst = (math.inf, "")
    for run in done:
        assert run.result is not None
        ratios = path_capacity(spec, run.result)
        value = float(np.nanmin(ratios)) if np.any(np.isfinite(ratios)) else math.inf
        if value < worst[0]:
            worst = (value, run.cycle.name)
    value = worst[0] if math.isfinite(worst[0]) else 1.0
    return _gate("capacity_path", value >= limit, value, limit,
                 f"{worst[1]}: the capacity ratio along the path drops to {value:.3f}, below "
                 f"the threshold {limit:.3f}")


def _lag_hint(spec: BoomSpec) -> str:
    """Why the extension lags, as far as the schedule tells: a two-circle schedule whose bands
    are already wide enough for the extension's speed at the fastest cycle's speed (a fit at
    that design speed) cannot be helped by refitting."""
    from boomtool.core.fit import min_band_width
    from boomtool.core.spec import CircleSchedule

    sched = spec.schedule
    if isinstance(sched, CircleSchedule):
        speed = max(c.speed for c in standard_cycles(spec))
        width = min(sched.upper.rho_max - sched.upper.rho_min,
                    sched.lower.rho_max - sched.lower.rho_min)
        if width >= min_band_width(spec, speed, sched.d3_high - sched.d3_low) * (1.0 - 1e-6):
            return ("the schedule's bands already keep its slope within the extension's speed "
                    "at the cycle speed (it is fitted for it): the lag comes from joints at "
                    "their speed or acceleration limits; a faster extension, gentler ramps or a "
                    "slower cycle reduce it")
    return ("the schedule asks for more than the extension's speed at the cycle speed (refit "
            "with `boomtool fit --design-speed`)")


def end_stop_speeds(spec: BoomSpec, run: CycleResult) -> dict[str, float]:
    """Per joint, the largest speed at which it arrives at a position limit, as a share of its
    speed limit in that direction (0 if it never arrives at one): the speed of the step that
    reaches it or of the step before, whichever is the larger towards the stop (a joint without
    acceleration limits may be cut to the rest of the way in its last step)."""
    q, v = run.series[:, 2:6], run.series[:, 6:10]
    v_before = np.vstack([v[:1], v[:-1]])
    out = {}
    for i, name in enumerate(JOINT_NAMES):
        joint = spec.joints[name]
        at_lower = np.isclose(q[:, i], joint.lower, rtol=0, atol=1e-12)
        at_upper = np.isclose(q[:, i], joint.upper, rtol=0, atol=1e-12)
        lower = at_lower[1:] & ~at_lower[:-1]
        upper = at_upper[1:] & ~at_upper[:-1]
        down = np.maximum(-v[:-1, i], -v_before[:-1, i])[lower] / joint.speed_neg
        up = np.maximum(v[:-1, i], v_before[:-1, i])[upper] / joint.speed_pos
        shares = np.concatenate([down, up])
        out[name] = float(max(np.max(shares), 0.0)) if shares.size else 0.0
    return out


def _cycle_gates(spec: BoomSpec, runs: list[CycleRun],
                 thresholds: Mapping[str, float]) -> list[GateResult]:
    names = ("cycles", "slowdown", "d3_lag", "joint_limits", "singularity", "pump_limited")
    keys = {"d3_lag": "d3_lag_m", "singularity": "singularity_sin"}
    if spec.schedule is None:
        return [GateResult(g, False, None, thresholds.get(keys.get(g, g)),
                           "no schedule to simulate") for g in names]
    failures = [r.error for r in runs if r.result is None]
    slow, excess, lag = (-math.inf, ""), (0.0, ""), (0.0, "")
    sin_min, pump = (math.inf, ""), (0.0, "")
    for item in runs:
        run, cname = item.result, item.cycle.name
        if run is None:
            continue
        for seg in run.segments:
            where = f"{cname} segment {seg.index + 1}"
            ratio = seg.time_s / seg.ideal_time_s - 1.0
            if ratio > slow[0]:
                slow = (ratio, where)
            if seg.max_speed_ratio - 1.0 > excess[0]:
                excess = (seg.max_speed_ratio - 1.0, f"{where} (speed)")
            if seg.max_schedule_error_m > lag[0]:
                lag = (seg.max_schedule_error_m, where)
        q = run.series[:, 2:6]
        for i, name in enumerate(JOINT_NAMES):
            joint = spec.joints[name]
            span = joint.upper - joint.lower
            over = max(float(np.max(q[:, i]) - joint.upper), float(joint.lower - np.min(q[:, i])))
            if over / span > excess[0]:
                excess = (over / span, f"{cname}: {name} position")
        sines = np.abs(np.sin(elbow_angle(spec.geometry, run.column("theta_jib_rad"),
                                          run.column("d3_m"))))
        if sines.min() < sin_min[0]:
            k = int(np.argmin(sines))
            sin_min = (float(sines[k]), f"{cname} at t = {run.column('t_s')[k]:.2f} s (θ2 = "
                                        f"{math.degrees(run.column('theta_jib_rad')[k]):.1f} deg)")
        share = sum(s.pump_limited_s for s in run.segments) / max(run.time_s, 1e-9)
        if share > pump[0]:
            pump = (share, cname)
    t = thresholds
    out = [_gate("cycles", not failures, float(len(failures)), 0.0,
                 f"{len(failures)} of {len(runs)} cycle(s) failed: " + "; ".join(failures))]
    if slow[1]:
        out.append(_gate("slowdown", slow[0] <= t["slowdown"], slow[0], t["slowdown"],
                         f"{slow[1]} is {slow[0]:.1%} slower than its ideal time (threshold "
                         f"{t['slowdown']:.1%})"))
    else:
        out.append(GateResult("slowdown", False, None, t["slowdown"], "no segment completed"))
    out.append(_gate("d3_lag", lag[0] <= t["d3_lag_m"], lag[0], t["d3_lag_m"],
                     f"{lag[1]}: the extension lags its schedule by {lag[0]:.3f} m (threshold "
                     f"{t['d3_lag_m']:g} m): {_lag_hint(spec)}"))
    out.append(_gate("joint_limits", excess[0] <= t["joint_limits"], excess[0],
                     t["joint_limits"], f"{excess[1]}: limit exceeded by "
                     f"{excess[0]:.3g} (threshold {t['joint_limits']:.3g})"))
    if sin_min[1]:
        out.append(_gate("singularity", sin_min[0] >= t["singularity_sin"], sin_min[0],
                         t["singularity_sin"], f"{sin_min[1]}: |sin θ2| = {sin_min[0]:.3f} is "
                         f"below the threshold {t['singularity_sin']:g} (the jib nearly "
                         f"stretched or folded)"))
    else:
        out.append(GateResult("singularity", False, None, t["singularity_sin"],
                              "no cycle was simulated"))
    out.append(_gate("pump_limited", pump[0] <= t["pump_limited"], pump[0], t["pump_limited"],
                     f"{pump[1]}: the pump limits the speed for {pump[0]:.0%} of the cycle's "
                     f"time (threshold {t['pump_limited']:.0%})"))
    return out


def export_gates(spec: BoomSpec, summary: Mapping[str, Any] | str | None,
                 thresholds: Mapping[str, float]) -> list[GateResult]:
    """``export`` (verification passes), ``export_tolerance`` (the tables' d3 error bound within
    the export tolerance, mm) and ``table_error`` (that bound within ``table_error_mm``), from
    an export summary (``ExportResult.summary()``); not run (None) without one."""
    names = ("export", "export_tolerance", "table_error")
    limits = (None, thresholds["export_tolerance_mm"], thresholds["table_error_mm"])
    if spec.schedule is None:
        return [GateResult(g, False, None, t, "no schedule to export")
                for g, t in zip(names, limits, strict=True)]
    if isinstance(summary, str):
        return [GateResult(g, False, None, t, summary) for g, t in zip(names, limits,
                                                                       strict=True)]
    if summary is None:
        return [GateResult(g, None, None, t, "not run: no export made") for g, t in
                zip(names, limits, strict=True)]
    out = []
    verification = summary.get("verification")
    if verification is None:
        out.append(GateResult("export", None, None, None, "not run: the export was not verified"))
    else:
        checks = verification["checks"]
        failed = [c for c in checks if not c["passed"]]
        worst = max((c["worst"] / c["tolerance"] if c["tolerance"] else float(c["worst"] > 0))
                    for c in checks)
        out.append(_gate("export", not failed, worst, 1.0, "verification failed: " + "; ".join(
            f"{c['name']}: {c['worst']:.3g} > {c['tolerance']:.3g}" for c in failed)))
    bound_mm = summary["error_bound_m"] * 1000.0
    worst_mm = max(bound_mm, summary.get("achieved_error_m", 0.0) * 1000.0)
    grid = summary["grid"]
    size = f"grid {grid['r'][2]} x {grid['z'][2]}, {summary['table_bytes']} bytes"
    tol = limits[1]
    out.append(_gate("export_tolerance", worst_mm <= tol, worst_mm, tol,
                     f"the d3 tables' error (bound, or achieved if larger) {worst_mm:.2f} mm "
                     f"({size}) does not meet the export tolerance {tol:g} mm"))
    out.append(_gate("table_error", bound_mm <= limits[2], bound_mm, limits[2],
                     f"d3 table error bound {bound_mm:.2f} mm ({size}) is above the threshold "
                     f"{limits[2]:g} mm"))
    return out
