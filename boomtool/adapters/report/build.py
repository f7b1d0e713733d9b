"""Collect a report's data: fit if needed, capacity maps, simulations, tables, figure plans.

:func:`build_report` is pure (no file or network I/O, the date comes from the options): a spec
and options in, a :class:`ReportData` out. The renderers (:mod:`.html`, :mod:`.pdf`) only lay it
out. Without lift data there are no capacity maps (the report says so); without a schedule the
spec is fitted first (and the report says so); without either, nothing can be simulated.
"""

from __future__ import annotations

import functools
import hashlib
import math
import platform
from collections.abc import Mapping
from datetime import datetime, timezone

import numpy as np

from boomtool.adapters.report import figures
from boomtool.adapters.report.datasheet import build_datasheet
from boomtool.adapters.report.model import (
    CycleView,
    Provenance,
    ReportData,
    ReportFigure,
    ReportOptions,
    ScheduleSource,
    SegmentRow,
    Table,
    WorkspaceView,
    gate_value_text,
)
from boomtool.adapters.report.style import FIGURE_WIDTH_IN
from boomtool.adapters.report.viewer import ViewerRun, viewer_payload
from boomtool.core import units
from boomtool.core.bounds import cycle_points, schedule_free_bound
from boomtool.core.cycles import resolve_cycle, standard_cycles
from boomtool.core.errors import ReportError, SimulationError
from boomtool.core.fit import (
    CapacityMap,
    RatioStats,
    capacity_map,
    default_design_speed,
    fit,
    lifting_moment,
    map_grid,
    ratio_stats,
    schedule_capacity_ratio,
)
from boomtool.core.gates import (
    DEFAULT_THRESHOLDS,
    PATH_STRIDE,
    CycleRun,
    Evaluation,
    evaluate_spec,
    path_capacity,
)
from boomtool.core.hydraulics import joint_displacement, joint_flows
from boomtool.core.kinematics import reachable_mask, workspace_envelope
from boomtool.core.lift import LIFT_JOINTS
from boomtool.core.motion_gates import scenario_rows, worst_scenario
from boomtool.core.schedule import make_schedule
from boomtool.core.simulate import CycleResult, simulate_cycle
from boomtool.core.spec import (
    GEOMETRY_OFFSETS,
    JOINT_NAMES,
    BoomSpec,
    CircleSchedule,
    Cycle,
    Cylinder,
    JointSpec,
    ScheduleSpec,
    TorqueCurve,
)
from boomtool.core.version import __version__

#: Cells per axis of the fine grid used for the workspace outline.
OUTLINE_GRID = 200


def spec_sha256(data: bytes) -> str:
    """SHA-256 of a spec file's bytes (hex)."""
    return hashlib.sha256(data).hexdigest()


def spec_digest(spec: BoomSpec) -> str:
    """The spec's SHA-256 as every boomtool output quotes it: of its canonical YAML (what
    ``boomtool convert`` writes; comments and layout of the file do not count), the same hash
    the generated C, ST and A2L carry (:func:`boomtool.adapters.export.c_code.spec_digest`)."""
    from boomtool.adapters.export.c_code import spec_digest as digest

    return digest(spec)


def _comparison_tables(spec: BoomSpec, views: list[CycleView]) -> tuple[Table, ...]:
    """Per simulated cycle, the strategies against the schedule-free bound."""
    from boomtool.core.compare import CAPACITY_FLOOR, compare_cycle

    tables = []
    for view in views:
        if view.result is None:
            continue
        c = compare_cycle(spec, view.cycle)
        rows = []
        for s in c.strategies:
            if s.failed:
                rows.append((s.name, "failed", "", "", s.failed[:80]))
                continue
            cap = "—" if not np.isfinite(s.min_capacity_ratio) else f"{s.min_capacity_ratio:.3f}"
            rows.append((s.name, f"{s.time_s:.3f}", f"{s.ratio_to_bound:.3f}", cap,
                         f"{np.degrees(s.travel['boom'] + s.travel['jib']):.0f} deg, "
                         f"{s.travel['extension']:.2f} m"))
        floor = ("" if not np.isfinite(c.floor_bound_s) else
                 f"; holding {CAPACITY_FLOOR:.0%} of the optimal capacity: "
                 f"{c.floor_bound_s:.3f} s")
        tables.append(Table(
            f"Strategies on {c.name}", ("strategy", "time [s]", "/ bound", "min capacity ratio",
                                        "travel (boom + jib, extension)"), tuple(rows),
            f"schedule-free lower bound {c.bound_s:.3f} s (ideal {c.ideal_s:.3f} s){floor}."))
    return tuple(tables)


def _cycle_bound(spec: BoomSpec, cycle: Cycle, speed: float) -> float | None:
    """The cycle's schedule-free lower bound [s] as compare and sweep give it (None if there
    is none or it cannot be set up)."""
    from boomtool.core.bounds import cycle_schedule_free_bound
    from boomtool.core.errors import BoundsError

    try:
        bound = cycle_schedule_free_bound(spec, cycle, speed)
    except BoundsError:
        return None
    return bound.time_s if bound.feasible and np.isfinite(bound.time_s) else None


def _segment_bounds(spec: BoomSpec, cycle: Cycle, speed: float) -> list[float | None]:
    """The schedule-free lower bound of each segment [s] (None where it has no finite value)."""
    three_d, points, slews = cycle_points(cycle, spec.geometry)
    out: list[float | None] = []
    for i in range(len(points) - 1):
        bound = schedule_free_bound(spec, points[i], points[i + 1], speed, three_d=three_d,
                                    slew_start=slews[i])
        out.append(bound.time_s if bound.feasible and np.isfinite(bound.time_s) else None)
    return out


def build_report(spec: BoomSpec, options: ReportOptions | None = None, *, spec_file: str = "",
                 spec_bytes: bytes | None = None, cmap: CapacityMap | None = None,
                 simulations: Mapping[str, CycleResult] | None = None,
                 notes: tuple[str, ...] = ()) -> ReportData:
    """The data of a tuning report for ``spec`` (see the module doc). ``spec_file`` (the
    file's name) goes into the provenance with the SHA-256 of ``spec_bytes`` (the file's bytes,
    as the C export hashes them; :func:`spec_digest` of ``spec`` when not read from a file).
    ``cmap`` and ``simulations`` (by cycle name, made with the options' mode and dt): results
    already computed for this spec and its schedule (``boomtool tune`` passes its own).
    notes: sentences the report shows first (e.g. which schedule tune kept and why).

    Raises ReportError for bad options and SimulationError for an unknown cycle name; a cycle
    that fails to simulate is reported in the report, not raised."""
    options = options or ReportOptions()
    _check_options(options)
    now = _utc(options.now) if options.now is not None else datetime.now(timezone.utc)
    cycles = ([resolve_cycle(spec, n) for n in options.cycles] if options.cycles
              else standard_cycles(spec))
    notes_out: list[str] = list(notes)
    used = spec
    source: ScheduleSource = "spec" if spec.schedule is not None else "none"
    if spec.lift is not None:
        if spec.schedule is None:
            result = fit(spec, options.fit_method, default_design_speed(spec),
                         grid=options.grid)
            used, cmap, source = result.spec, result.map, "fitted"
            notes_out.append(
                f"The spec has no d3 schedule: it was fitted first ({options.fit_method} "
                f"method on a {options.grid} × {options.grid} capacity map, as `boomtool fit "
                f"--method {options.fit_method}` does, for the fastest cycle's speed), and "
                f"this report shows that fitted "
                f"schedule. Save it with `boomtool fit SPEC -o tuned.yaml`.")
        elif cmap is None:
            cmap = capacity_map(spec, options.grid, options.grid)
    else:
        notes_out.append("The spec has no lift data, so the capacity maps (the capacity-optimal d3 "
                     "of Fig. 5 and the capacity ratio) cannot be shown.")
        if spec.schedule is None:
            notes_out.append("The spec has neither a d3 schedule nor lift data to fit one, so no "
                         "cycle can be simulated. Add a `lift:` section and run `boomtool fit`.")
    schedule = make_schedule(used.schedule) if used.schedule is not None else None
    view = workspace_view(used, cmap, options.grid)
    stats, ratio = None, None
    if cmap is not None and schedule is not None and np.any(cmap.scored):
        ratio = schedule_capacity_ratio(used, cmap, schedule)
        stats = ratio_stats(ratio[np.isfinite(ratio)])
    views = []
    for cycle in cycles:
        if schedule is None:
            views.append(CycleView(cycle, None, "not simulated: no d3 schedule"))
            continue
        if simulations is not None and cycle.name in simulations:
            given = simulations[cycle.name]
            views.append(CycleView(cycle, given, bound_s=_cycle_bound(used, cycle, given.speed)))
            continue
        try:
            res = simulate_cycle(used, cycle, options.mode, dt=options.dt, schedule=schedule)
        except SimulationError as exc:
            views.append(CycleView(cycle, None, str(exc)))
            notes_out.append(f"Cycle {cycle.name} could not be simulated: {exc}")
            continue
        views.append(CycleView(cycle, res, bound_s=_cycle_bound(used, cycle, res.speed)))
    segments = tuple(
        SegmentRow(cycle=v.name, label=label, start=seg.start, end=seg.end, time_s=seg.time_s,
                   ideal_time_s=seg.ideal_time_s, min_scale=seg.min_scale,
                   saturated_s=dict(seg.saturated_s), lower_bound_s=bound,
                   pump_limited_s=seg.pump_limited_s)
        for v in views if v.result is not None
        for label, seg, bound in zip(v.segment_labels, v.result.segments,
                                     _segment_bounds(used, v.cycle, v.result.speed),
                                     strict=True))
    figs = _figures(used, view, cmap, ratio, stats, views)
    tables = summary_tables(used, source, stats, cmap, views)
    evaluation = _verdict(used, cmap, views, options)
    figs += _crane_figures(used, view, cmap, views)
    scenario_figs, worst_run = _scenario_figures(used, evaluation, options)
    figs += scenario_figs
    datasheet, datasheet_figs = build_datasheet(used, views, evaluation.gates, options.grid)
    figs += datasheet_figs
    viewer_runs = [ViewerRun(f"cycle {v.name}", "cycle", v.result.series)
                   for v in views if v.result is not None]
    if worst_run is not None:
        viewer_runs.append(worst_run)
    digest = spec_sha256(spec_bytes) if spec_bytes is not None else spec_digest(spec)
    warnings = list(evaluation.warnings)
    exported = (options.export_summary or {}).get("spec_sha256")
    if exported and exported != digest:
        warnings.append(f"The export was made from another spec (SHA-256 {exported[:12]}…) "
                        f"than this report's ({digest[:12]}…).")
    provenance = Provenance(
        tool_version=__version__, spec_file=spec_file, spec_sha256=digest,
        digest_of_file=spec_bytes is not None,
        date=now, mode=options.mode, dt_s=options.dt,
        grid=len(cmap.r_axis) if cmap is not None else None, versions=_versions())
    return ReportData(
        title=f"Tuning report: {spec.name}", spec=used, schedule_source=source,
        notes=tuple(notes_out), summary_tables=tables, capacity_stats=stats, figures=figs,
        cycles=tuple(views), segments=segments,
        export_summary=dict(options.export_summary) if options.export_summary is not None
        else None,
        provenance=provenance,
        comparison_tables=_comparison_tables(used, views) if options.compare else (),
        gates=evaluation.gates, warnings=tuple(warnings),
        crane_tables=tuple(utilisation_table(used, v) for v in views if v.result is not None),
        headline=_headline(used, cmap, stats, views, segments, evaluation),
        headline_values=headline_values(used, cmap, stats, views, evaluation),
        capacity_map=cmap, scenario_table=scenario_table(evaluation),
        viewer=viewer_payload(used, viewer_runs) if viewer_runs else None,
        datasheet=datasheet)


def scenario_table(evaluation: Evaluation) -> Table | None:
    """The battery as a table: per scenario its figures on the spec's plant and, per plant,
    "pass" or the motion gates it fails; None when the battery did not run."""
    battery = evaluation.battery
    if battery is None or not battery.scenarios:
        return None
    rows_by = {(r["scenario"], r["plant"]): r for r in scenario_rows(battery, {})}
    plants = [p.name for p in battery.plants]
    swinging = evaluation.spec.hanging_load is not None
    rows = []
    passed = 0
    for sc in battery.scenarios:
        own = rows_by[(sc.name, "spec")]
        release = ("—" if own["stop_distance_m"] is None else
                   f"{own['stop_distance_m'] * 1e3:.0f} / {own['release_reference_m'] * 1e3:.0f}"
                   f" mm")
        accel = own["accel_ratio"]
        cells = [sc.name, f"{own['end_stop_share']:.0%}"
                 + (" (not reached)" if own["end_stop_reached"] is False else ""),
                 f"{own['off_line_m'] * 1e3:.1f} mm", release,
                 "no limit" if not math.isfinite(accel) else f"{accel:.2f} x",
                 f"{own['chatter_per_s']:.1f} /s"]
        if swinging:
            cells.append("—" if own["residual_sway_m"] is None
                         else f"{own['residual_sway_m'] * 1e3:.0f} mm")
        for plant in plants:
            row = rows_by[(sc.name, plant)]
            passed += row["passed"]
            cells.append("pass" if row["passed"] else
                         ("error" if row["error"] else ", ".join(
                             g.replace("_", " ") for g in row["failed"])))
        rows.append(tuple(cells))
    note = (f"{passed} of {len(battery.measures)} runs pass the motion gates at the default "
            f"thresholds. Figures on the spec's plant: fastest arrival at an end stop (share of "
            f"the speed limit), largest distance from the commanded line, tip travel after the "
            f"release against what the joints' deceleration allows, largest achieved "
            f"acceleration / its limit, sign changes per second on a limit "
            f"(docs/scenarios.md).")
    sway = ("sway",) if swinging else ()
    if swinging:
        note += (" Sway: the hanging load's swing amplitude left once the crane has stopped "
                 "(not a gate).")
    return Table("Scenario battery", ("scenario", "end stop", "off line", "release",
                                      "accel.", "chatter", *sway, *plants), tuple(rows), note)


def _scenario_figures(spec: BoomSpec, evaluation: Evaluation, options: ReportOptions
                      ) -> tuple[tuple[ReportFigure, ...], ViewerRun | None]:
    """The worst scenario run (furthest beyond a motion gate): commanded against achieved tip
    path and joint speeds, rerun for its series; and that run for the viewer."""
    from boomtool.core.scenarios import scenario_series

    battery = evaluation.battery
    found = worst_scenario(battery, {}) if battery is not None else None
    if found is None or battery is None:
        return (), None
    worst, gate = found
    sc = next(s for s in battery.scenarios if s.name == worst.scenario)
    variant = next(p for p in battery.plants if p.name == worst.plant)
    try:
        series = scenario_series(spec, sc, variant, dt=options.dt)
    except SimulationError:
        return (), None
    extremes = {"end_stop_speed": worst.end_stop, "off_line": worst.off_line_m,
                "accel_limits": worst.accel, "chatter": worst.chatter_per_s}
    marks = tuple({"label": name, "t": e.t, "joint": e.joint}
                  for name, e in extremes.items() if e.value > 0.0)
    run = ViewerRun(f"scenario {sc.name} ({variant.name} plant, worst: {gate})", "scenario",
                    series, marks)
    return (ReportFigure(
        "scenario-worst", f"Worst scenario: {sc.name} on the {variant.name} plant "
        f"({gate.replace('_', ' ')})",
        f"Left: the tip in the slewing plane (r, z): the commanded line through the start "
        f"(dashed) and the achieved path. Right: each joint's commanded (thin) and achieved "
        f"speed against time, with its speed limits; the release is the vertical line. "
        f"Plant: {variant.note}.", (FIGURE_WIDTH_IN, 6.4),
        functools.partial(figures.draw_scenario, spec=spec, scenario=sc, series=series)),), run


def _crane_figures(spec: BoomSpec, view: WorkspaceView, cmap: CapacityMap | None,
                   views: list[CycleView]) -> tuple[ReportFigure, ...]:
    """The load chart with the gross lifting moment, the limiting actuator and the capacity
    along the cycles (with lift data only)."""
    if cmap is None or spec.lift is None or not np.any(cmap.scored):
        return ()
    w = FIGURE_WIDTH_IN
    out = [
        ReportFigure("load-chart", "Load chart and gross lifting moment",
                     "Left: the largest payload with the best extension against reach, at "
                     "several heights of the tip, as a manufacturer's load chart gives it. "
                     "Right: the gross lifting moment, payload and tool times reach, in t·m "
                     "(tonne-metres), the figure cranes are rated by.", (w, 4.6),
                     functools.partial(figures.draw_load_chart, cmap=cmap,
                                       tool_mass=spec.lift.tool_mass)),
        ReportFigure("limiting", "The actuator that limits the payload",
                     "At each tip position (with the best extension): the joint whose "
                     "actuator reaches its force or torque first as the payload grows. The "
                     "share of the workspace each one limits is in the legend.", (6.6, 7.0),
                     functools.partial(figures.draw_limiting, view=view, cmap=cmap,
                                       names=LIFT_JOINTS))]
    curves = []
    for v in views:
        if v.result is not None:
            idx = np.unique(np.r_[np.arange(0, len(v.result.series), PATH_STRIDE),
                                  len(v.result.series) - 1])
            curves.append((v.name, v.result.column("t_s")[idx], path_capacity(spec, v.result)))
    if curves:
        out.append(ReportFigure(
            "path-capacity", "Capacity along the cycles",
            "The payload the boom can hold where the tip is, with the extension it actually "
            "has, as a share of the payload with the best extension there, along each cycle "
            "(the capacity_path gate takes its smallest value).", (w, 4.2),
            functools.partial(figures.draw_path_capacity, curves=curves,
                              threshold=DEFAULT_THRESHOLDS["capacity_path"])))
    return tuple(out)


def utilisation_table(spec: BoomSpec, view: CycleView) -> Table:
    """Per joint on one simulated cycle: peak and mean speed as a share of the speed limit,
    the time at the limit, and (with a hydraulics section) the share of the pump's flow."""
    run = view.simulated
    speeds = run.series[:, 6:10]
    dt = float(np.median(np.diff(run.column("t_s")))) if len(run.series) > 1 else 0.0
    flow_pos, flow_neg = joint_displacement(spec, run.series[:, 2:6])
    flows = joint_flows(flow_pos, flow_neg, speeds)
    pump = spec.hydraulics.pump_flow if spec.hydraulics is not None else None
    rows = []
    for i, name in enumerate(JOINT_NAMES):
        joint = spec.joints[name]
        limit = np.where(speeds[:, i] >= 0, joint.speed_pos, joint.speed_neg)
        share = np.abs(speeds[:, i]) / limit
        at_limit = sum(s.saturated_s[name] for s in run.segments)
        flow = ("—" if pump is None else
                f"{np.mean(flows[:, i]) / pump:.0%} mean, {np.max(flows[:, i]) / pump:.0%} peak")
        rows.append((name, f"{np.max(share):.0%}", f"{np.mean(share):.0%}",
                     f"{at_limit:.2f} s ({at_limit / run.time_s:.0%})", flow))
    pumped = sum(s.pump_limited_s for s in run.segments)
    if pump is not None:
        total = np.sum(flows, axis=1) / pump
        rows.append(("pump (all joints)", "", "", f"{pumped:.2f} s ({pumped / run.time_s:.0%}) "
                     f"pump-limited", f"{np.mean(total):.0%} mean, {np.max(total):.0%} peak"))
    note = (f"Speed shares against each joint's limit in the direction it moves; dt = "
            f"{dt * 1e3:g} ms. " + ("The pump's flow shares use the joints' oil displacement "
                                   f"(hydraulics, {pump * 6e4:.0f} L/min)." if pump is not None
                                   else "No hydraulics section: no pump."))
    return Table(f"Speed and pump utilisation on {view.name}",
                 ("joint", "peak speed / limit", "mean speed / limit", "at its speed limit",
                  "share of the pump flow"), tuple(rows), note)


def _verdict(spec: BoomSpec, cmap: CapacityMap | None, views: list[CycleView],
             options: ReportOptions) -> Evaluation:
    """The gates of ``boomtool check`` (default thresholds) on this report's map and cycles;
    the export gates only when the options carry an export summary."""
    runs = [CycleRun(v.cycle, v.result, v.error or "") for v in views]
    return evaluate_spec(spec, cmap=cmap, runs=runs, export_summary=options.export_summary,
                         scenarios=options.scenarios)


def headline_values(spec: BoomSpec, cmap: CapacityMap | None, stats: RatioStats | None,
                    views: list[CycleView], evaluation: Evaluation
                    ) -> tuple[tuple[str, float, str], ...]:
    """The headline figures as numbers: (figure, value, unit), NaN where there is none."""
    env = workspace_envelope(spec.geometry, spec.joints)
    rows = [("largest reach", env.reach, "m")]
    rows += [(f"cycle {v.name} time", v.result.time_s if v.result is not None else math.nan,
              "s") for v in views]
    if cmap is not None and spec.lift is not None and np.any(cmap.scored):
        moment, _, _, _ = lifting_moment(spec, cmap)
        rows += [("gross lifting moment", moment, "t·m"),
                 ("largest payload", float(np.max(cmap.optimal_capacity[cmap.scored])), "kg")]
    if stats is not None:
        rows += [("capacity ratio mean", stats.mean, ""), ("capacity ratio p5", stats.p5, "")]
    for g in evaluation.gates:
        if g.gate in ("capacity_path", "d3_lag", "singularity", "pump_limited",
                      "end_stop_speed", "table_error"):
            rows.append((f"gate {g.gate}", math.nan if g.value is None else g.value,
                         {"d3_lag": "m", "table_error": "mm"}.get(g.gate, "")))
    return tuple(rows)


def _headline(spec: BoomSpec, cmap: CapacityMap | None, stats: RatioStats | None,
              views: list[CycleView], segments: tuple[SegmentRow, ...],
              evaluation: Evaluation) -> tuple[tuple[str, str], ...]:
    """(figure, value) rows for the first page."""
    env = workspace_envelope(spec.geometry, spec.joints)
    rows = [("largest reach", f"{env.reach:.2f} m")]
    for v in views:
        if v.result is None:
            rows.append((f"cycle {v.name}", f"not simulated: {v.error}"))
            continue
        ideal = sum(s.ideal_time_s for s in v.result.segments)
        bound = "" if v.bound_s is None else f", lower bound {v.bound_s:.3f} s"
        rows.append((f"cycle {v.name} at {v.cycle.speed:g} m/s",
                     f"{v.result.time_s:.3f} s (ideal {ideal:.3f} s{bound})"))
    if cmap is not None and spec.lift is not None and np.any(cmap.scored):
        moment, payload, r, z = lifting_moment(spec, cmap)
        cap = cmap.optimal_capacity[cmap.scored]
        rows.append(("gross lifting moment (payload and tool × reach)",
                     f"{moment:.1f} t·m ({payload:.0f} kg + {spec.lift.tool_mass:.0f} kg tool "
                     f"at r = {r:.2f} m, z = {z:.2f} m)"))
        rows.append(("payload with the best extension", f"{cap.min():.0f} .. {cap.max():.0f} kg"))
    if stats is not None:
        rows.append(("capacity ratio over the workspace",
                     f"mean {stats.mean:.3f}, 5th percentile {stats.p5:.3f}, min {stats.min:.3f}"))
    for gate, label in (("capacity_path", "smallest capacity ratio along the cycles"),
                        ("d3_lag", "largest extension lag behind the schedule"),
                        ("singularity", "smallest |sin θ2| on the cycles"),
                        ("pump_limited", "largest share of a cycle the pump sets the speed"),
                        ("table_error", "d3 error bound of the exported tables")):
        g = evaluation.gate(gate)
        if g.value is not None:
            rows.append((label, gate_value_text(gate, g.value)))
    return tuple(rows)


def _check_options(options: ReportOptions) -> None:
    if options.mode not in ("exact", "paper"):
        raise ReportError(f"saturation mode {options.mode!r} is unknown; use exact or paper")
    if options.fit_method not in ("circles", "table"):
        raise ReportError(f"fit method {options.fit_method!r} is unknown; use circles or table")
    if not (20 <= options.grid <= 1000):
        raise ReportError(f"capacity map grid {options.grid} must be 20..1000 cells per axis")
    if not (options.dt > 0 and math.isfinite(options.dt)):
        raise ReportError(f"time step {options.dt!r} must be a positive number of seconds")


def _utc(moment: datetime) -> datetime:
    if moment.tzinfo is None:
        return moment.replace(tzinfo=timezone.utc)
    return moment.astimezone(timezone.utc)


def _versions() -> tuple[tuple[str, str], ...]:
    import matplotlib
    import scipy

    return (("Python", platform.python_version()), ("numpy", np.__version__),
            ("scipy", scipy.__version__), ("matplotlib", matplotlib.__version__))


# ------------------------------------------------------------------ workspace grids

def workspace_view(spec: BoomSpec, cmap: CapacityMap | None, grid: int) -> WorkspaceView:
    """The outline grid (one cell beyond the workspace) and the map grid with the schedule."""
    env = workspace_envelope(spec.geometry, spec.joints)
    r0 = max(env.r_min, 0.0)
    pad = 0.02 * max(env.r_max - r0, env.z_max - env.z_min)
    r_axis = np.linspace(r0 - (pad if env.r_min > 0 else 0.0), env.r_max + pad, OUTLINE_GRID)
    z_axis = np.linspace(env.z_min - pad, env.z_max + pad, OUTLINE_GRID)
    rr, zz = np.meshgrid(r_axis, z_axis, indexing="ij")
    reachable = reachable_mask(spec.geometry, spec.joints, rr, zz)
    if cmap is not None:
        map_r, map_z = cmap.r_axis, cmap.z_axis
        reachable_map = np.isfinite(cmap.optimal_capacity)
    else:
        map_r, map_z = map_grid(spec, grid, grid)
        mr, mz = np.meshgrid(map_r, map_z, indexing="ij")
        reachable_map = reachable_mask(spec.geometry, spec.joints, mr, mz)
    schedule_d3 = None
    if spec.schedule is not None:
        ext = spec.joints["extension"]
        mr, mz = np.meshgrid(map_r, map_z, indexing="ij")
        schedule_d3 = np.clip(make_schedule(spec.schedule).evaluate(mr, mz).d3, ext.lower,
                              ext.upper)
    return WorkspaceView(r_axis, z_axis, reachable, np.asarray(map_r), np.asarray(map_z),
                         reachable_map, schedule_d3, env.reach)


# ------------------------------------------------------------------ figure plans

def _figures(spec: BoomSpec, view: WorkspaceView, cmap: CapacityMap | None,
             ratio: np.ndarray | None, stats: RatioStats | None,
             views: list[CycleView]) -> tuple[ReportFigure, ...]:
    ext = spec.joints["extension"]
    w = FIGURE_WIDTH_IN
    out = []
    if cmap is not None:
        caption = ("Left: the extension d3* that gives the largest payload at each tip position "
                   "(where the optimum is flat, the admissible d3 nearest a smooth field); the "
                   "lines bound the regions where d3* is fully in (0 %) and fully out (100 %). "
                   "Right: the d3 the schedule commands, with its zones: each band runs from "
                   "ρ_min (d3 inside) to ρ_max (d3 outside) about its centre on z = z_c.")
    elif spec.schedule is not None:
        caption = ("The d3 the schedule commands over the workspace, with its zones. Without "
                   "lift data the capacity-optimal d3 (Fig. 5) cannot be computed.")
    else:
        caption = "The reachable workspace within the joint limits."
    panels = (cmap is not None) + (spec.schedule is not None)
    title = {2: "Workspace, capacity-optimal d3 and the schedule's zones",
             1: "Workspace and the schedule's zones" if spec.schedule is not None
             else "Workspace and capacity-optimal d3", 0: "Workspace"}[panels]
    out.append(ReportFigure(
        "workspace", title, caption, (w, 7.2) if panels == 2 else (6.6, 7.0),
        functools.partial(figures.draw_workspace, view=view, cmap=cmap,
                                    schedule=spec.schedule, extension=ext), "Figs. 5-6"))
    if isinstance(spec.schedule, CircleSchedule):
        speeds = tuple(v.cycle.speed for v in views) or (1.0,)
        out.append(ReportFigure(
            "profile", "Transition profile", "d3 across a zone's band (eq. 17) and its slope. "
            "At tip speed V the extension keeps up with the schedule where the slope is below "
            "its speed limit divided by V (red lines).", (w, 3.8),
            functools.partial(figures.draw_profile, schedule=spec.schedule, extension=ext,
                              tip_speeds=speeds), "Fig. 7"))
    if cmap is not None and ratio is not None and stats is not None and spec.schedule:
        out.append(ReportFigure(
            "capacity", "Capacity ratio of the schedule",
            "Left: the largest payload with the capacity-optimal d3*. Right: the payload with "
            "the schedule's d3 as a share of that (1 = optimal); cells that hold no payload "
            "are blank.", (w, 7.2),
            functools.partial(figures.draw_capacity, view=view, cmap=cmap, ratio=ratio,
                              stats=stats, schedule=spec.schedule)))
    for i, v in enumerate(views):
        if v.result is None:
            continue
        out.append(ReportFigure(
            f"cycle-{i}-path", f"Cycle {v.name}: tip path",
            "The tip's path along the straight segments between the waypoints, over the "
            "scheduled d3, with the boom drawn at each waypoint (extension in orange)."
            + (" Right: the same path seen from above." if v.three_d else ""),
            (w, 6.4) if v.three_d else (6.6, 7.0),
            functools.partial(figures.draw_cycle_path, cycle=v, view=view, spec=spec),
            "Fig. 8"))
        rows = len(v.plotted_joints) + 1
        out.append(ReportFigure(
            f"cycle-{i}-joints", f"Cycle {v.name}: joint positions, speeds and accelerations",
            "Positions, speeds and accelerations of the joints against time, with their limits "
            "(dashed red; the acceleration limit where the spec gives one, else none is "
            "applied) and the intervals where a joint is at its speed limit (shaded). Bottom: "
            "the scale s applied to the commanded tip speed (1 = full speed), the tip's "
            "distance from the straight path and the steps at an acceleration limit.",
            (w, 1.55 * rows + 1.5),
            functools.partial(figures.draw_cycle_joints, cycle=v, spec=spec), "Figs. 9-14"))
    return tuple(out)


# ------------------------------------------------------------------ summary tables

def _num(value: float, unit: str, digits: int = 3) -> str:
    return f"{value:.{digits}f} {unit}"


def _accel_text(joint: JointSpec, fmt) -> str:
    """The acceleration limit, and the deceleration limit after a slash where it differs."""
    if joint.accel_max is None:
        return ""
    if joint.decel_max is None or joint.decel_max == joint.accel_max:
        return fmt(joint.accel_max)
    return f"{fmt(joint.accel_max)} / {fmt(joint.decel_max)} down"


def _joint_row(joint: JointSpec) -> tuple[str, ...]:
    if joint.kind == "revolute":
        def pos(v: float) -> str:
            return _num(units.deg(v), "deg", 1)

        def spd(v: float) -> str:
            return _num(units.deg(v), "deg/s", 1)
        accel = _accel_text(joint, lambda v: _num(units.deg(v), "deg/s²", 1))
    else:
        def pos(v: float) -> str:
            return _num(v, "m")

        def spd(v: float) -> str:
            return _num(v, "m/s")
        accel = _accel_text(joint, lambda v: _num(v, "m/s²"))
    symbol = {"slew": "θ0", "boom": "θ1", "jib": "θ2", "extension": "d3"}[joint.name]
    return (f"{joint.name} ({symbol})", pos(joint.lower), pos(joint.upper), spd(joint.speed_pos),
            spd(joint.speed_neg), pos(joint.braking_zone) if joint.braking_zone else "none",
            accel or "none")


def _actuator_text(actuator: Cylinder | TorqueCurve) -> str:
    if isinstance(actuator, Cylinder):
        return (f"cylinder, bore {actuator.bore * 1e3:.0f} mm, rod {actuator.rod * 1e3:.0f} mm, "
                f"relief {actuator.relief_pressure / 1e5:.0f} bar")
    lo, hi = units.deg(actuator.position[0]), units.deg(actuator.position[-1])
    return (f"torque curve, {len(actuator.position)} points over {lo:.0f}..{hi:.0f} deg, "
            f"{min(actuator.torque_pos) / 1e3:.1f}..{max(actuator.torque_pos) / 1e3:.1f} kN·m "
            f"positive, {min(actuator.torque_neg) / 1e3:.1f}.."
            f"{max(actuator.torque_neg) / 1e3:.1f} kN·m negative")


def _schedule_rows(schedule: ScheduleSpec | None, source: ScheduleSource) -> list[tuple]:
    origin = {"spec": "from the spec", "fitted": "fitted for this report",
              "none": "none"}[source]
    if schedule is None:
        return [("schedule", "none")]
    if isinstance(schedule, CircleSchedule):
        rows = [("schedule", f"two-circle zones, {origin}"),
                ("dividing line z_c", _num(schedule.z_c, "m"))]
        for name, zone in (("upper zone (z ≥ z_c)", schedule.upper),
                           ("lower zone (z < z_c)", schedule.lower)):
            rows.append((name, f"centre r = {zone.r_centre:.3f} m, ρ_min {zone.rho_min:.3f} m, "
                               f"ρ_max {zone.rho_max:.3f} m"))
        rows += [("d3 inside ρ_min", _num(schedule.d3_low, "m")),
                 ("d3 outside ρ_max", _num(schedule.d3_high, "m"))]
        return rows
    values = np.asarray(schedule.values)
    return [("schedule", f"look-up table, {origin}"),
            ("grid", f"{len(schedule.r_axis)} × {len(schedule.z_axis)} nodes"),
            ("r range", f"{schedule.r_axis[0]:.3f} .. {schedule.r_axis[-1]:.3f} m"),
            ("z range", f"{schedule.z_axis[0]:.3f} .. {schedule.z_axis[-1]:.3f} m"),
            ("d3 range", f"{values.min():.3f} .. {values.max():.3f} m")]


def _cycle_text(cycle: Cycle) -> str:
    kind = "slewing (3-D)" if cycle.slew is not None else "planar"
    return f"{len(cycle.waypoints) - 1} segments at {cycle.speed:g} m/s, {kind}"


def summary_tables(spec: BoomSpec, source: ScheduleSource, stats: RatioStats | None,
                   cmap: CapacityMap | None, views: list[CycleView]) -> tuple[Table, ...]:
    """Boom, joints, lift data and schedule tables of display strings."""
    env = workspace_envelope(spec.geometry, spec.joints)
    meta, g = spec.metadata, spec.geometry
    boom_rows = [("name", meta.name)]
    boom_rows += [(k, v) for k, v in (("manufacturer", meta.manufacturer),
                                      ("variant", meta.variant), ("notes", meta.notes)) if v]
    boom_rows += [("column height d0", _num(g.column_height, "m")),
                  ("main boom length d1", _num(g.boom_length, "m")),
                  ("jib length d2 (to the extension's zero)", _num(g.jib_length, "m")),
                  *[(name.replace("_", " "), _num(getattr(g, name), "m"))
                    for name in GEOMETRY_OFFSETS if getattr(g, name) != 0.0],
                  ("reach", _num(env.reach, "m", 2)),
                  ("height range", f"{env.z_min:.2f} .. {env.z_max:.2f} m"),
                  ("d3 tracking gain", f"{spec.control.tracking_gain:g} 1/s")]
    hydraulics = getattr(spec, "hydraulics", None)
    if hydraulics is not None:
        boom_rows.append(("pump flow (shared by all functions)",
                          f"{hydraulics.pump_flow * 6e4:.0f} L/min"))
    boom_rows += [(f"cycle {v.name}", _cycle_text(v.cycle)) for v in views]
    tables = [Table("Boom", ("item", "value"), tuple(boom_rows)),
              Table("Joints", ("joint", "lower", "upper", "speed +", "speed −", "braking zone",
                               "acceleration"),
                    tuple(_joint_row(spec.joints[n]) for n in JOINT_NAMES))]
    lift = spec.lift
    if lift is None:
        tables.append(Table("Lift data", ("item", "value"), (("lift data", "none"),),
                            "No lift data: the capacity maps are not shown."))
    else:
        rows = [(f"{name} actuator", _actuator_text(lift.actuators[name]))
                for name in ("boom", "jib") if name in lift.actuators]
        rows.append(("extension holding force", f"{lift.extension_force / 1e3:.1f} kN"))
        rows += [(f"{name} mass", f"{link.mass:.0f} kg, centre {link.com:.2f} m from its joint")
                 for name, link in lift.links.items()]
        rows.append(("tool mass (rotator, grapple)", f"{lift.tool_mass:.0f} kg"))
        tables.append(Table("Lift data", ("item", "value"), tuple(rows)))
    rows = _schedule_rows(spec.schedule, source)
    if stats is not None and cmap is not None:
        cap = cmap.optimal_capacity[cmap.scored]
        rows += [("capacity ratio (schedule / optimal)",
                  f"mean {stats.mean:.3f}, 5th percentile {stats.p5:.3f}, min {stats.min:.3f}"),
                 ("optimal capacity over the workspace",
                  f"{cap.min():.0f} .. {cap.max():.0f} kg")]
    tables.append(Table("Schedule", ("item", "value"), tuple(rows)))
    return tuple(tables)
