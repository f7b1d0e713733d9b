"""The tuning report as an application service: compute what a report shows (a fit when the
spec has no schedule, the capacity map, the cycles' simulations and schedule-free bounds, the
gates, the worst scenario run, the strategy comparison) and hand it to the report adapter
(:func:`boomtool.adapters.report.build.assemble_report`), which only lays it out. ``boomtool
report`` (:func:`write_report`), ``boomtool tune`` and the public API call :func:`build_report`.
"""

from __future__ import annotations

from collections.abc import Mapping
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from boomtool.adapters.io.files import write_atomic
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.report.build import assemble_report, check_options, spec_digest
from boomtool.adapters.report.make import format_for_path, render, report_date
from boomtool.adapters.report.model import (
    CycleView,
    ReportData,
    ReportFormat,
    ReportInputs,
    ReportOptions,
    ScheduleSource,
    WorstScenario,
)
from boomtool.core.bounds import cycle_points, schedule_free_bound
from boomtool.core.cycles import resolve_cycle, standard_cycles
from boomtool.core.errors import BoundsError, ReportError, SimulationError
from boomtool.core.fit import (
    CapacityMap,
    capacity_map,
    default_design_speed,
    fit,
    ratio_stats,
    schedule_capacity_ratio,
)
from boomtool.core.gates import CycleRun, Evaluation, evaluate_spec
from boomtool.core.motion_gates import worst_scenario
from boomtool.core.schedule import make_schedule
from boomtool.core.simulate import CycleResult, simulate_cycle
from boomtool.core.spec import BoomSpec, Cycle


def build_report(spec: BoomSpec, options: ReportOptions | None = None, *, spec_file: str = "",
                 spec_bytes: bytes | None = None, cmap: CapacityMap | None = None,
                 simulations: Mapping[str, CycleResult] | None = None,
                 notes: tuple[str, ...] = ()) -> ReportData:
    """The data of a tuning report for ``spec``: computed here, laid out by the adapter.
    ``spec_file`` (the file's name) goes into the provenance with the SHA-256 of
    ``spec_bytes`` (the file's bytes, as the C export hashes them; the spec's canonical digest
    when not read from a file). ``cmap`` and ``simulations`` (by cycle name, made with the
    options' mode and dt): results already computed for this spec and its schedule
    (``boomtool tune`` passes its own). notes: sentences the report shows first.

    Raises ReportError for bad options and SimulationError for an unknown cycle name; a cycle
    that fails to simulate is reported in the report, not raised."""
    options = options or ReportOptions()
    check_options(options)
    now = _utc(options.now) if options.now is not None else datetime.now(timezone.utc)
    cycles = ([resolve_cycle(spec, n) for n in options.cycles] if options.cycles
              else standard_cycles(spec))
    notes_out = list(notes)
    used, cmap, source = _schedule_and_map(spec, options, cmap, notes_out)
    schedule = make_schedule(used.schedule) if used.schedule is not None else None
    ratio, stats = None, None
    if cmap is not None and schedule is not None and np.any(cmap.scored):
        ratio = schedule_capacity_ratio(used, cmap, schedule)
        stats = ratio_stats(ratio[np.isfinite(ratio)])
    views = []
    for cycle in cycles:
        if schedule is None:
            views.append(CycleView(cycle, None, "not simulated: no d3 schedule"))
            continue
        result = None if simulations is None else simulations.get(cycle.name)
        if result is None:
            try:
                result = simulate_cycle(used, cycle, options.mode, dt=options.dt,
                                        schedule=schedule)
            except SimulationError as exc:
                views.append(CycleView(cycle, None, str(exc)))
                notes_out.append(f"Cycle {cycle.name} could not be simulated: {exc}")
                continue
        views.append(CycleView(cycle, result, bound_s=_cycle_bound(used, cycle, result.speed)))
    evaluation = evaluate_spec(used, cmap=cmap,
                               runs=[CycleRun(v.cycle, v.result, v.error or "") for v in views],
                               export_summary=options.export_summary,
                               scenarios=options.scenarios)
    comparisons: tuple = ()
    if options.compare:
        from boomtool.core.compare import compare_cycle

        comparisons = tuple(compare_cycle(used, v.cycle) for v in views if v.result is not None)
    inputs = ReportInputs(
        spec=used, title_name=spec.name, options=options, source=source,
        notes=tuple(notes_out), cmap=cmap, ratio=ratio, stats=stats, views=tuple(views),
        segment_bounds={v.name: _segment_bounds(used, v.cycle, v.result.speed)
                        for v in views if v.result is not None},
        evaluation=evaluation, worst=_worst_run(used, evaluation, options),
        comparisons=comparisons, spec_file=spec_file,
        digest=_sha256(spec_bytes) if spec_bytes is not None else spec_digest(spec),
        digest_of_file=spec_bytes is not None, now=now)
    return assemble_report(inputs)


def report_data(spec_path: str | Path, options: ReportOptions | None = None,
                spec_name: str | None = None) -> ReportData:
    """Load the spec at ``spec_path`` and build its report's data (the date resolved);
    ``spec_name``: the spec file as the report names it (default ``spec_path``)."""
    spec_path = Path(spec_path)
    spec = load_spec(spec_path)
    try:
        spec_bytes = spec_path.read_bytes()
    except OSError as exc:
        raise ReportError(f"{spec_path}: cannot read: {exc.strerror}") from None
    options = options or ReportOptions()
    options = ReportOptions(**{**options.__dict__, "now": report_date(options.now)})
    return build_report(spec, options, spec_file=spec_name or str(spec_path),
                        spec_bytes=spec_bytes)


def write_report(spec_path: str | Path, output: str | Path, fmt: ReportFormat | None = None,
                 options: ReportOptions | None = None,
                 spec_name: str | None = None) -> ReportData:
    """Report on the spec at ``spec_path`` into ``output`` (format from ``fmt`` or the
    extension); returns the report's data. ``spec_name``: the spec file as the report names it
    (default ``spec_path``; tune reads it from its staging folder but names its final path)."""
    output = Path(output)
    fmt = fmt or format_for_path(output)
    if fmt is None:
        raise ReportError(f"{output}: unknown report format; use .html or .pdf, or --format")
    data = report_data(spec_path, options, spec_name)
    write_atomic(output, render(data, fmt))
    return data


def _schedule_and_map(spec: BoomSpec, options: ReportOptions, cmap: CapacityMap | None,
                      notes: list[str]) -> tuple[BoomSpec, CapacityMap | None, ScheduleSource]:
    """The spec to report on (fitted first without a schedule), its capacity map and where its
    schedule came from; the notes say what was done or could not be."""
    source: ScheduleSource = "spec" if spec.schedule is not None else "none"
    if spec.lift is None:
        notes.append("The spec has no lift data, so the capacity maps (the capacity-optimal d3 "
                     "of Fig. 5 and the capacity ratio) cannot be shown.")
        if spec.schedule is None:
            notes.append("The spec has neither a d3 schedule nor lift data to fit one, so no "
                         "cycle can be simulated. Add a `lift:` section and run `boomtool fit`.")
        return spec, cmap, source
    if spec.schedule is None:
        result = fit(spec, options.fit_method, default_design_speed(spec), grid=options.grid)
        notes.append(
            f"The spec has no d3 schedule: it was fitted first ({options.fit_method} "
            f"method on a {options.grid} × {options.grid} capacity map, as `boomtool fit "
            f"--method {options.fit_method}` does, for the fastest cycle's speed), and "
            f"this report shows that fitted "
            f"schedule. Save it with `boomtool fit SPEC -o tuned.yaml`.")
        return result.spec, result.map, "fitted"
    return spec, cmap if cmap is not None else capacity_map(spec, options.grid, options.grid), \
        source


def _cycle_bound(spec: BoomSpec, cycle: Cycle, speed: float) -> float | None:
    """The cycle's schedule-free lower bound [s] as compare and sweep give it (None if there
    is none or it cannot be set up)."""
    from boomtool.core.bounds import cycle_schedule_free_bound

    try:
        bound = cycle_schedule_free_bound(spec, cycle, speed)
    except BoundsError:
        return None
    return bound.time_s if bound.feasible and np.isfinite(bound.time_s) else None


def _segment_bounds(spec: BoomSpec, cycle: Cycle, speed: float) -> tuple[float | None, ...]:
    """The schedule-free lower bound of each segment [s] (None where it has no finite value)."""
    three_d, points, slews = cycle_points(cycle, spec.geometry)
    out: list[float | None] = []
    for i in range(len(points) - 1):
        bound = schedule_free_bound(spec, points[i], points[i + 1], speed, three_d=three_d,
                                    slew_start=slews[i])
        out.append(bound.time_s if bound.feasible and np.isfinite(bound.time_s) else None)
    return tuple(out)


def _worst_run(spec: BoomSpec, evaluation: Evaluation,
               options: ReportOptions) -> WorstScenario | None:
    """The battery run furthest beyond a motion gate, re-run for its series (None without a
    battery, without a run beyond a gate, or when it cannot be re-run)."""
    from boomtool.core.scenarios import scenario_series

    battery = evaluation.battery
    found = worst_scenario(battery, {}) if battery is not None else None
    if found is None or battery is None:
        return None
    worst, gate = found
    sc = next(s for s in battery.scenarios if s.name == worst.scenario)
    plant = next(p for p in battery.plants if p.name == worst.plant)
    try:
        series = scenario_series(spec, sc, plant, dt=options.dt)
    except SimulationError:
        return None
    return WorstScenario(sc, plant, gate, worst, series)


def _sha256(data: bytes) -> str:
    import hashlib

    return hashlib.sha256(data).hexdigest()


def _utc(moment: datetime) -> datetime:
    if moment.tzinfo is None:
        return moment.replace(tzinfo=timezone.utc)
    return moment.astimezone(timezone.utc)


def write_comparison(a_path: str | Path, b_path: str | Path, output: str | Path,
                     fmt: ReportFormat | None = None,
                     options: ReportOptions | None = None) -> tuple[ReportData, ReportData]:
    """Variant B (``b_path``) beside variant A (``a_path``) into ``output``
    (:mod:`boomtool.adapters.report.comparison`); returns both reports' data."""
    from boomtool.adapters.report.comparison import build_comparison, render_comparison

    output = Path(output)
    fmt = fmt or format_for_path(output)
    if fmt is None:
        raise ReportError(f"{output}: unknown report format; use .html or .pdf, or --format")
    options = options or ReportOptions()
    options = ReportOptions(**{**options.__dict__, "now": report_date(options.now)})
    a, b = report_data(a_path, options), report_data(b_path, options)
    write_atomic(output, render_comparison(build_comparison(a, b), fmt))
    return a, b
