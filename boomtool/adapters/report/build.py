"""Lay out a report's data: tables, figure plans, headline and provenance from what the
application computed (:class:`~boomtool.adapters.report.model.ReportInputs`, made by
:func:`boomtool.app.report.build_report`: the fit, the capacity map, the simulations, the bounds,
the gates, the worst scenario run). :func:`assemble_report` computes nothing of the crane: it
renders what it is given into a :class:`ReportData` that the renderers (:mod:`.html`,
:mod:`.pdf`) lay out.
"""

from __future__ import annotations

import functools
import hashlib
import math
import platform

import numpy as np

from boomtool.adapters.report import figures
from boomtool.adapters.report.datasheet import build_datasheet
from boomtool.adapters.report.model import (
    CycleView,
    Provenance,
    ReportData,
    ReportFigure,
    ReportInputs,
    ReportOptions,
    ScheduleSource,
    SegmentRow,
    Table,
    WorkspaceView,
    WorstScenario,
    gate_value_text,
)
from boomtool.adapters.report.style import FIGURE_WIDTH_IN
from boomtool.adapters.report.viewer import ViewerRun, viewer_payload
from boomtool.core import units
from boomtool.core.errors import ReportError
from boomtool.core.fit import (
    CapacityMap,
    RatioStats,
    lifting_moment,
    map_grid,
)
from boomtool.core.gates import (
    DEFAULT_THRESHOLDS,
    PATH_STRIDE,
    Evaluation,
    path_capacity,
)
from boomtool.core.hydraulics import joint_displacement, joint_flows
from boomtool.core.kinematics import reachable_mask, workspace_envelope
from boomtool.core.lift import LIFT_JOINTS
from boomtool.core.motion_gates import scenario_rows
from boomtool.core.schedule import make_schedule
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


def _comparison_tables(comparisons: tuple) -> tuple[Table, ...]:
    """Per simulated cycle, the strategies against the schedule-free bound
    (:func:`boomtool.core.compare.compare_cycle` results)."""
    from boomtool.core.compare import CAPACITY_FLOOR

    tables = []
    for c in comparisons:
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


def assemble_report(inputs: ReportInputs) -> ReportData:
    """The report's data from what the application computed (see the module doc)."""
    used, options, cmap, views = inputs.spec, inputs.options, inputs.cmap, list(inputs.views)
    stats, ratio, evaluation = inputs.stats, inputs.ratio, inputs.evaluation
    view = workspace_view(used, cmap, options.grid)
    segments = tuple(
        SegmentRow(cycle=v.name, label=label, start=seg.start, end=seg.end, time_s=seg.time_s,
                   ideal_time_s=seg.ideal_time_s, min_scale=seg.min_scale,
                   saturated_s=dict(seg.saturated_s), lower_bound_s=bound,
                   pump_limited_s=seg.pump_limited_s)
        for v in views if v.result is not None
        for label, seg, bound in zip(v.segment_labels, v.result.segments,
                                     inputs.segment_bounds[v.name], strict=True))
    figs = _figures(used, view, cmap, ratio, stats, views)
    tables = summary_tables(used, inputs.source, stats, cmap, views)
    figs += _crane_figures(used, view, cmap, views)
    scenario_figs, worst_run = _scenario_figures(used, inputs.worst)
    figs += scenario_figs
    datasheet, datasheet_figs = build_datasheet(used, views, evaluation.gates, options.grid)
    figs += datasheet_figs
    viewer_runs = [ViewerRun(f"cycle {v.name}", "cycle", v.result.series)
                   for v in views if v.result is not None]
    if worst_run is not None:
        viewer_runs.append(worst_run)
    digest = inputs.digest
    warnings = list(evaluation.warnings)
    exported = (options.export_summary or {}).get("spec_sha256")
    if exported and exported != digest:
        warnings.append(f"The export was made from another spec (SHA-256 {exported[:12]}…) "
                        f"than this report's ({digest[:12]}…).")
    provenance = Provenance(
        tool_version=__version__, spec_file=inputs.spec_file, spec_sha256=digest,
        digest_of_file=inputs.digest_of_file,
        date=inputs.now, mode=options.mode, dt_s=options.dt,
        grid=len(cmap.r_axis) if cmap is not None else None, versions=_versions())
    return ReportData(
        title=f"Tuning report: {inputs.title_name}", spec=used, schedule_source=inputs.source,
        notes=inputs.notes, summary_tables=tables, capacity_stats=stats, figures=figs,
        cycles=tuple(views), segments=segments,
        export_summary=dict(options.export_summary) if options.export_summary is not None
        else None,
        provenance=provenance,
        comparison_tables=_comparison_tables(inputs.comparisons),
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


def _scenario_figures(spec: BoomSpec, found: WorstScenario | None
                      ) -> tuple[tuple[ReportFigure, ...], ViewerRun | None]:
    """The worst scenario run (furthest beyond a motion gate): commanded against achieved tip
    path and joint speeds; and that run for the viewer."""
    if found is None:
        return (), None
    worst, gate, sc, variant, series = found.row, found.gate, found.scenario, found.plant, \
        found.series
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


def check_options(options: ReportOptions) -> None:
    """ReportError for options outside their ranges."""
    if options.mode not in ("exact", "paper"):
        raise ReportError(f"saturation mode {options.mode!r} is unknown; use exact or paper")
    if options.fit_method not in ("circles", "table"):
        raise ReportError(f"fit method {options.fit_method!r} is unknown; use circles or table")
    if not (20 <= options.grid <= 1000):
        raise ReportError(f"capacity map grid {options.grid} must be 20..1000 cells per axis")
    if not (options.dt > 0 and math.isfinite(options.dt)):
        raise ReportError(f"time step {options.dt!r} must be a positive number of seconds")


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
