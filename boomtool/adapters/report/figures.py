"""The report's figures, drawn with matplotlib's object API into a given figure or subfigure.

Each ``draw_*`` function takes a container (a ``Figure`` or a ``SubFigure``: the HTML renderer
passes a figure of its own size, the PDF renderer the body of an A4 page) and the data, and adds
its axes. No pyplot, no global state beyond :func:`boomtool.adapters.report.style.report_style`,
which the renderers wrap around drawing and saving. Angles are shown in degrees, lengths in m, with
the unit in every axis label.

Paper figures: :func:`draw_workspace` is Figs. 5-6 (capacity-optimal d3 and the fitted zones),
:func:`draw_profile` Fig. 7 (the transition d3(ρ)), :func:`draw_cycle_path` Fig. 8 (the task in
the workspace) and :func:`draw_cycle_joints` Figs. 9-14 (joint positions, speeds and
accelerations).

The data sheet (issue 28): :func:`draw_rated_chart` (the rated load chart against what the crane
lifts), :func:`draw_stability` (the support polygon and the stability ratio over the slew) and
:func:`draw_pressures` (the actuators along the cycles with the rated load).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np
from matplotlib.colors import Normalize
from matplotlib.figure import FigureBase
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from boomtool.adapters.report import style
from boomtool.adapters.report.model import (
    ActuatorScale,
    ChartCurve,
    CycleView,
    PressureTrace,
    StabilityView,
    WorkspaceView,
    sector_text,
)
from boomtool.core.fit import CapacityMap, RatioStats
from boomtool.core.kinematics import joint_points, world_scalar, world_xy
from boomtool.core.rating import ChartCheck
from boomtool.core.schedule import smoothstep_cubic
from boomtool.core.simulate import CycleResult
from boomtool.core.spec import BoomSpec, CircleSchedule, JointSpec, ScheduleSpec

#: Time plots show at most this many samples per line (saturation spans use every sample).
MAX_PLOT_POINTS = 2500

_SYMBOL = {"slew": "θ0", "boom": "θ1", "jib": "θ2", "extension": "d3"}


# ------------------------------------------------------------------ helpers

def _workspace_axes(ax, view: WorkspaceView) -> None:
    ax.set_xlim(view.r_axis[0], view.r_axis[-1])
    ax.set_ylim(view.z_axis[0], view.z_axis[-1])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("r, reach from the slew axis [m]")
    ax.set_ylabel("z, height above the slew base [m]")


def _envelope(ax, view: WorkspaceView) -> None:
    ax.contour(view.r_axis, view.z_axis, view.reachable.T.astype(float), levels=[0.5],
               **style.ENVELOPE_LINE)


def _mesh(ax, r_axis: np.ndarray, z_axis: np.ndarray, values: np.ndarray, **kwargs):
    return ax.pcolormesh(r_axis, z_axis, np.ma.masked_invalid(values.T), shading="nearest",
                         rasterized=True, **kwargs)


def _draw_zones(ax, schedule: CircleSchedule, view: WorkspaceView, points: bool = True,
                linewidth: float = 1.4) -> list:
    """The two zones' band edges (ρ_min solid, ρ_max dashed), z = z_c and the points A-D."""
    handles = []
    same = schedule.upper == schedule.lower
    for name, zone, sign in (("upper", schedule.upper, 1.0), ("lower", schedule.lower, -1.0)):
        colour = style.ZONE_COLOURS["upper" if same else name]
        phi = np.linspace(0.0, math.pi, 361) * sign
        for rho, ls in ((zone.rho_min, "-"), (zone.rho_max, "--")):
            ax.plot(zone.r_centre + rho * np.cos(phi), schedule.z_c + rho * np.sin(phi),
                    color=colour, linestyle=ls, linewidth=linewidth)
        if same and name == "lower":
            continue
        label = ("both zones" if same else
                 f"{name} zone ({'z ≥ z_c' if sign > 0 else 'z < z_c'})")
        handles.append(Line2D([], [], color=colour, linewidth=linewidth,
                              label=f"{label}: ρ_min solid, ρ_max dashed"))
    ax.axhline(schedule.z_c, **style.GUIDE_LINE)
    handles.append(Line2D([], [], **style.GUIDE_LINE, label=f"z_c = {schedule.z_c:.2f} m"))
    if not points:
        return handles
    up, lo = schedule.upper, schedule.lower
    marks = [("A", up.r_centre), ("B", lo.r_centre), ("C", up.r_centre + up.rho_min),
             ("D", up.r_centre + up.rho_max)]
    if same:
        marks[0] = ("A = B", up.r_centre)
        del marks[1]
    r_lo, r_hi = view.r_axis[0], view.r_axis[-1]
    for text, r in marks:
        if r_lo <= r <= r_hi:
            ax.plot(r, schedule.z_c, marker="o", markersize=4, color="#212121", zorder=5)
            ax.annotate(text, (r, schedule.z_c), xytext=(3, 4), textcoords="offset points",
                        fontsize=8, fontweight="bold", color="#212121", zorder=5,
                        bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                              "alpha": 0.8})
    return handles


def _legend_below(ax, handles: list, ncols: int = 2) -> None:
    """A legend under the axes (outside the data), which constrained layout makes room for."""
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncols=ncols,
              borderaxespad=0.0, handlelength=2.2)


def _draw_pose(ax, spec: BoomSpec, theta_boom: float, theta_jib: float, d3: float,
               label: str | None = None) -> list:
    """The boom at one configuration in the slewing plane: column, main boom, jib, extension."""
    g = spec.geometry
    pts = joint_points(g, theta_boom, theta_jib, d3)
    pivot, knuckle = pts["pivot"], pts["jib_joint"]
    root, end, tip = pts["extension_root"], pts["extension_end"], pts["tip"]
    kw = {"solid_capstyle": "round", "zorder": 4}
    base = [(0.0, 0.0)] + ([(pivot[0], 0.0)] if pivot[0] != 0.0 else [])  # column (+ offset)
    arm = [*base, pivot, knuckle, root]
    ax.plot([p[0] for p in arm], [p[1] for p in arm],
            color="#455a64", linewidth=2.6, alpha=0.8, **kw)
    ext = [root, end, tip] if end != tip else [root, tip]  # extension (+ tool point)
    ax.plot([p[0] for p in ext], [p[1] for p in ext],
            color=style.JOINT_COLOURS["extension"], linewidth=1.8, alpha=0.9, **kw)
    ax.plot([pivot[0], knuckle[0]], [pivot[1], knuckle[1]], linestyle="none", marker="o",
            markersize=3.5, color="#263238", zorder=5)
    return [Line2D([], [], color="#455a64", linewidth=2.6, label="boom at the waypoints"),
            Line2D([], [], color=style.JOINT_COLOURS["extension"], linewidth=1.8,
                   label="extension d3")]


def _time_index(n: int) -> np.ndarray:
    stride = max(1, math.ceil(n / MAX_PLOT_POINTS))
    idx = np.arange(0, n, stride)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def true_spans(t: np.ndarray, flag: np.ndarray, dt: float) -> list[tuple[float, float]]:
    """Contiguous intervals [t_start, t_end] [s] where ``flag`` is set (one sample = dt)."""
    on = np.asarray(flag, dtype=bool)
    if on.size == 0:
        return []
    edges = np.diff(np.concatenate([[0], on.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(t[a]), float(t[b]) + dt) for a, b in zip(starts, ends, strict=True)]


def _segment_bounds(cycle: CycleResult) -> list[tuple[float, float]]:
    t = cycle.column("t_s")
    seg = cycle.column("segment").astype(int)
    out = []
    for i in range(len(cycle.segments)):
        sel = np.flatnonzero(seg == i)
        if sel.size:
            out.append((float(t[sel[0]]), float(t[sel[-1]])))
    return out


def _joint_scale(joint: JointSpec) -> tuple[float, str, str]:
    """Display factor and units (position, speed) of a joint."""
    if joint.kind == "revolute":
        return 180.0 / math.pi, "deg", "deg/s"
    return 1.0, "m", "m/s"


# ------------------------------------------------------------------ Figs. 5-6

def draw_workspace(fig: FigureBase, view: WorkspaceView, cmap: CapacityMap | None,
                   schedule: ScheduleSpec | None, extension: JointSpec) -> None:
    """Capacity-optimal d3* over the workspace (Fig. 5) and the schedule with its zones
    (Fig. 6), on one colour scale [m]."""
    panels = (1 if cmap is not None else 0) + (1 if schedule is not None else 0)
    axes = fig.subplots(1, max(panels, 1), squeeze=False)[0]
    norm = Normalize(extension.lower, extension.upper)
    span = extension.upper - extension.lower
    mesh = None
    k = 0
    if cmap is not None:
        ax = axes[k]
        k += 1
        mesh = _mesh(ax, cmap.r_axis, cmap.z_axis, cmap.optimal_d3, cmap=style.D3_CMAP,
                     norm=norm)
        levels = [extension.lower + 0.02 * span, extension.lower + 0.5 * span,
                  extension.upper - 0.02 * span]
        cs = ax.contour(cmap.r_axis, cmap.z_axis, np.nan_to_num(cmap.optimal_d3.T, nan=-1e9),
                        levels=levels, colors=["white", "#212121", "#212121"],
                        linewidths=[1.2, 1.2, 1.2], linestyles=["-", "--", ":"])
        ax.clabel(cs, fmt={levels[0]: "0 %", levels[1]: "50 %", levels[2]: "100 %"},
                  fontsize=7, inline=True)
        _envelope(ax, view)
        _workspace_axes(ax, view)
        ax.set_title("Capacity-optimal extension d3* (Fig. 5)")
        _legend_below(ax, [
            Line2D([], [], color="#9e9e9e", linewidth=1.2, label="d3* = 0 % (fully in)"),
            Line2D([], [], color="#212121", linestyle="--", linewidth=1.2, label="d3* = 50 %"),
            Line2D([], [], color="#212121", linestyle=":", linewidth=1.2,
                   label="d3* = 100 % (fully out)"),
            Line2D([], [], color="#212121", linewidth=1.2, label="workspace boundary")])
    if schedule is not None:
        ax = axes[k]
        assert view.schedule_d3 is not None  # built with the schedule
        values = np.where(view.reachable_map, view.schedule_d3, np.nan)
        mesh = _mesh(ax, view.map_r, view.map_z, values, cmap=style.D3_CMAP, norm=norm)
        handles = []
        if isinstance(schedule, CircleSchedule):
            handles = _draw_zones(ax, schedule, view)
            ax.set_title("Scheduled d3(r, z) with its two-circle zones (Fig. 6)")
        else:
            rr, zz = np.meshgrid(schedule.r_axis, schedule.z_axis, indexing="ij")
            ax.plot(rr.ravel(), zz.ravel(), linestyle="none", marker=".", markersize=1.5,
                    color="#424242")
            handles = [Line2D([], [], linestyle="none", marker=".", color="#424242",
                              label=f"table nodes ({len(schedule.r_axis)} × "
                                    f"{len(schedule.z_axis)})")]
            ax.set_title("Scheduled d3(r, z), look-up table")
        if cmap is not None:
            ax.contour(cmap.r_axis, cmap.z_axis, np.nan_to_num(cmap.optimal_d3.T, nan=-1e9),
                       levels=[extension.lower + 0.5 * span], colors="white",
                       linewidths=1.0, linestyles="--")
            handles.append(Line2D([], [], color="#bdbdbd", linestyle="--", linewidth=1.0,
                                  label="d3* = 50 % (from Fig. 5)"))
        _envelope(ax, view)
        _workspace_axes(ax, view)
        _legend_below(ax, handles, ncols=1 if len(handles) > 2 else 2)
    if mesh is None:
        ax = axes[0]
        ax.contourf(view.r_axis, view.z_axis, view.reachable.T.astype(float), levels=[0.5, 1.5],
                    colors=["#cfd8dc"])
        _envelope(ax, view)
        _workspace_axes(ax, view)
        ax.set_title("Reachable workspace (no schedule, no lift data)")
    else:
        fig.colorbar(mesh, ax=list(axes), label="extension d3 [m]", shrink=0.85, pad=0.02)


# ------------------------------------------------------------------ Fig. 7

def draw_profile(fig: FigureBase, schedule: CircleSchedule, extension: JointSpec,
                 tip_speeds: Sequence[float]) -> None:
    """d3 against ρ across the transition band (eq. 17, Fig. 7) and its slope dd3/dρ [m/m],
    with the slope the extension can follow at each cycle's tip speed."""
    ax_d3, ax_slope = fig.subplots(1, 2)
    zones = [("upper", schedule.upper), ("lower", schedule.lower)]
    if schedule.upper == schedule.lower:
        zones = [("both zones", schedule.upper)]
    span = schedule.d3_high - schedule.d3_low
    rho_end = 1.15 * max(z.rho_max for _, z in zones)
    for name, zone in zones:
        colour = style.ZONE_COLOURS.get(name, style.ZONE_COLOURS["upper"])
        rho = np.linspace(0.0, rho_end, 600)
        q = 0.5 * (zone.rho_max - zone.rho_min)
        h, dh = smoothstep_cubic((rho - 0.5 * (zone.rho_max + zone.rho_min)) / q)
        label = f"{name} zone" if name != "both zones" else name
        ax_d3.plot(rho, schedule.d3_low + span * h, color=colour, label=label)
        ax_slope.plot(rho, span * dh / q, color=colour, label=label)
        for ax in (ax_d3, ax_slope):
            for edge in (zone.rho_min, zone.rho_max):
                ax.axvline(edge, **style.GUIDE_LINE)
        ax_d3.annotate(f"ρ_min {zone.rho_min:.2f}", (zone.rho_min, schedule.d3_low),
                       xytext=(-4, 6), textcoords="offset points", ha="right", fontsize=7)
        ax_d3.annotate(f"ρ_max {zone.rho_max:.2f}", (zone.rho_max, schedule.d3_high),
                       xytext=(4, -12), textcoords="offset points", ha="left", fontsize=7)
    ax_d3.axhline(extension.lower, **style.LIMIT_LINE, label="extension limits")
    ax_d3.axhline(extension.upper, **style.LIMIT_LINE)
    ax_d3.set_xlabel("ρ, distance from the zone centre [m]")
    ax_d3.set_ylabel("d3 [m]")
    ax_d3.set_title("Transition profile d3(ρ) (Fig. 7)")
    ax_d3.legend(loc="upper left")
    slower = min(extension.speed_pos, extension.speed_neg)
    for v in sorted(set(tip_speeds)):
        ax_slope.axhline(slower / v, **style.LIMIT_LINE)
        ax_slope.annotate(f"extension keeps up at {v:g} m/s", (0.0, slower / v),
                          xytext=(2, 3), textcoords="offset points", fontsize=7,
                          color=style.LIMIT_LINE["color"])
    ax_slope.set_xlabel("ρ, distance from the zone centre [m]")
    ax_slope.set_ylabel("slope dd3/dρ [m/m]")
    ax_slope.set_title("Slope of the transition")
    ax_slope.set_ylim(bottom=0.0)
    handles, _ = ax_slope.get_legend_handles_labels()
    handles.append(Line2D([], [], **style.LIMIT_LINE,
                          label="limit: extension speed / tip speed"))
    ax_slope.legend(handles=handles, loc="upper right")
    for ax in (ax_d3, ax_slope):
        ax.set_xlim(0.0, rho_end)


# ------------------------------------------------------------------ capacity ratio

def draw_capacity(fig: FigureBase, view: WorkspaceView, cmap: CapacityMap, ratio: np.ndarray,
                  stats: RatioStats, schedule: ScheduleSpec) -> None:
    """The largest payload with the optimal d3 [kg] and the share of it the schedule keeps."""
    ax_cap, ax_ratio = fig.subplots(1, 2)
    finite = cmap.optimal_capacity[np.isfinite(cmap.optimal_capacity)]
    top = float(np.percentile(finite, 99)) if finite.size else 1.0
    mesh = _mesh(ax_cap, cmap.r_axis, cmap.z_axis, cmap.optimal_capacity,
                 cmap=style.CAPACITY_CMAP, vmin=0.0, vmax=top)
    fig.colorbar(mesh, ax=ax_cap, label="payload capacity [kg]", shrink=0.85, pad=0.02,
                 extend="max")
    _envelope(ax_cap, view)
    _workspace_axes(ax_cap, view)
    ax_cap.set_title("Capacity with the optimal d3*")
    mesh = _mesh(ax_ratio, cmap.r_axis, cmap.z_axis, ratio, cmap=style.RATIO_CMAP,
                 vmin=style.RATIO_VMIN, vmax=1.0)
    fig.colorbar(mesh, ax=ax_ratio, label="capacity ratio, schedule / optimal [-]", shrink=0.85,
                 pad=0.02, extend="min")
    if isinstance(schedule, CircleSchedule):
        _draw_zones(ax_ratio, schedule, view, points=False, linewidth=0.9)
    _envelope(ax_ratio, view)
    _workspace_axes(ax_ratio, view)
    ax_ratio.set_title(f"Capacity ratio of the schedule\nmean {stats.mean:.3f}, "
                       f"5th percentile {stats.p5:.3f}, min {stats.min:.3f}")


# ------------------------------------------------------------------ Fig. 8: the cycle's path

def draw_cycle_path(fig: FigureBase, cycle: CycleView, view: WorkspaceView, spec: BoomSpec) -> None:
    """The tip path in the slewing plane (r, z) over the scheduled d3, with the boom drawn at
    each waypoint, and, for a slewing cycle, the path in plan view (x, y)."""
    result = cycle.simulated
    axes = fig.subplots(1, 2 if cycle.three_d else 1, squeeze=False)[0]
    ax = axes[0]
    ax.contourf(view.r_axis, view.z_axis, view.reachable.T.astype(float), levels=[0.5, 1.5],
                colors=["#eceff1"])
    schedule = spec.schedule
    if schedule is not None and view.schedule_d3 is not None:
        values = np.where(view.reachable_map, view.schedule_d3, np.nan)
        ext = spec.joints["extension"]
        mesh = _mesh(ax, view.map_r, view.map_z, values, cmap=style.D3_CMAP, alpha=0.35,
                     norm=Normalize(ext.lower, ext.upper))
        fig.colorbar(mesh, ax=ax, label="scheduled d3 [m]", shrink=0.8, pad=0.02)
        if isinstance(schedule, CircleSchedule):
            _draw_zones(ax, schedule, view, points=False, linewidth=0.8)
    _envelope(ax, view)
    r, z = result.column("r_m"), result.column("z_m")
    seg = result.column("segment").astype(int)
    starts = [int(np.flatnonzero(seg == i)[0]) for i in range(len(result.segments))
              if np.any(seg == i)] + [len(seg) - 1]
    pose_handles = []
    for k in starts:
        pose_handles = _draw_pose(ax, spec, result.column("theta_boom_rad")[k],
                                  result.column("theta_jib_rad")[k], result.column("d3_m")[k])
    handles = []
    for i, s in enumerate(result.segments):
        sel = seg == i
        colour = style.SEGMENT_COLOURS[i % len(style.SEGMENT_COLOURS)]
        line, = ax.plot(r[sel], z[sel], color=colour, linewidth=2.2, zorder=6,
                        label=f"{cycle.segment_labels[i]}: {s.time_s:.2f} s")
        handles.append(line)
        mid = np.flatnonzero(sel)
        if mid.size > 2:
            k = mid[mid.size // 2]
            ax.annotate("", xy=(r[k + 1], z[k + 1]), xytext=(r[k], z[k]), zorder=6,
                        arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.5,
                                    "mutation_scale": 14})
    for letter, (pr, pz) in cycle.waypoint_marks():
        ax.plot(pr, pz, marker="o", markersize=5, color="#212121", zorder=7)
        ax.annotate(letter, (pr, pz), xytext=(5, 5), textcoords="offset points",
                    fontweight="bold", zorder=7)
    _workspace_axes(ax, view)
    ax.set_title(f"Tip path in the slewing plane at {result.speed:g} m/s (cf. Fig. 8)")
    _legend_below(ax, handles + pose_handles)
    if cycle.three_d:
        ax = axes[1]
        x, y = world_xy(spec.geometry, result.column("theta_slew_rad"), r)
        reach = view.reach
        phi = np.linspace(0, 2 * math.pi, 361)
        ax.plot(reach * np.cos(phi), reach * np.sin(phi), **style.GUIDE_LINE)
        for i in range(len(result.segments)):
            sel = seg == i
            ax.plot(x[sel], y[sel], color=style.SEGMENT_COLOURS[i % len(style.SEGMENT_COLOURS)],
                    linewidth=2.2)
        for letter, (pr, ps) in cycle.waypoint_marks(plan=True):
            px, py = world_scalar(spec.geometry, ps, pr)
            ax.plot(px, py, marker="o", markersize=5, color="#212121", zorder=6)
            ax.annotate(letter, (px, py), xytext=(5, 5), textcoords="offset points",
                        fontweight="bold")
        ax.plot(0, 0, marker="+", markersize=10, color="#212121")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title("Plan view (slew angle from the x axis)")
        _legend_below(ax, [Line2D([], [], **style.GUIDE_LINE,
                                  label=f"largest reach {reach:.2f} m")])


# ------------------------------------------------------------------ Figs. 9-14

def draw_cycle_joints(fig: FigureBase, cycle: CycleView, spec: BoomSpec) -> None:
    """Joint positions (left), speeds (middle) and accelerations (right) against time with
    their limits (the acceleration limit where the spec gives one), the intervals at a speed
    limit shaded; the bottom row is the tip-speed scale, the path error and the steps at an
    acceleration limit."""
    result = cycle.simulated
    joints = cycle.plotted_joints
    rows = len(joints) + 1
    grid = fig.add_gridspec(rows + 1, 3, height_ratios=[1.0] * rows + [0.16])
    first = fig.add_subplot(grid[0, 0])
    axes = np.array([[first if (i, j) == (0, 0) else fig.add_subplot(grid[i, j], sharex=first)
                      for j in range(3)] for i in range(rows)])
    legend_ax = fig.add_subplot(grid[rows, :])
    legend_ax.axis("off")
    t_full = result.column("t_s")
    dt = float(t_full[1] - t_full[0]) if t_full.size > 1 else 1e-3
    idx = _time_index(t_full.size)
    t = t_full[idx]
    bounds = _segment_bounds(result)
    for row, name in enumerate(joints):
        joint = spec.joints[name]
        factor, pos_unit, speed_unit = _joint_scale(joint)
        colour = style.JOINT_COLOURS[name]
        pos_col = "d3_m" if name == "extension" else f"theta_{name}_rad"
        speed_col = f"speed_{name}_{'m' if name == 'extension' else 'rad'}_per_s"
        ax_p, ax_v, ax_a = axes[row]
        ax_p.plot(t, result.column(pos_col)[idx] * factor, color=colour)
        if name == "extension":
            ax_p.plot(t, np.clip(result.column("d3_schedule_m")[idx], joint.lower, joint.upper),
                      **style.SCHEDULE_LINE)
        for value in (joint.lower, joint.upper):
            ax_p.axhline(value * factor, **style.LIMIT_LINE)
        pad = 0.06 * (joint.upper - joint.lower) * factor
        ax_p.set_ylim(joint.lower * factor - pad, joint.upper * factor + pad)
        ax_p.set_ylabel(f"{_SYMBOL[name]} {name} [{pos_unit}]")
        ax_v.plot(t, result.column(speed_col)[idx] * factor, color=colour)
        ax_v.axhline(joint.speed_pos * factor, **style.LIMIT_LINE)
        ax_v.axhline(-joint.speed_neg * factor, **style.LIMIT_LINE)
        vmax = max(joint.speed_pos, joint.speed_neg) * factor
        ax_v.set_ylim(-1.15 * vmax, 1.15 * vmax)
        ax_v.set_ylabel(f"{name} speed [{speed_unit}]")
        accel_col = f"accel_{name}_{'m' if name == 'extension' else 'rad'}_per_s2"
        ax_a.plot(t, result.column(accel_col)[idx] * factor, color=colour)
        if joint.accel_max is not None and joint.decel is not None:
            for value in {joint.accel_max, joint.decel}:  # speeding up, slowing down
                ax_a.axhline(value * factor, **style.LIMIT_LINE)
                ax_a.axhline(-value * factor, **style.LIMIT_LINE)
            top = max(joint.accel_max, joint.decel) * factor
            ax_a.set_ylim(-1.15 * top, 1.15 * top)
        ax_a.set_ylabel(f"accel. [{speed_unit}²]")
        for a, b in true_spans(t_full, result.column(f"sat_{name}"), dt):
            for ax in (ax_p, ax_v):
                ax.axvspan(a, b, **style.SATURATED_SPAN)
    ax_s, ax_e, ax_f = axes[-1]
    ax_s.plot(t, result.column("scale")[idx], color="#37474f")
    ax_s.axhline(1.0, **style.LIMIT_LINE)
    ax_s.set_ylim(-0.05, 1.12)
    ax_s.set_ylabel("tip speed scale s [-]")
    ax_e.plot(t, result.column("path_error_m")[idx] * 1e3, color="#37474f")
    ax_e.set_ylim(bottom=0.0)
    ax_e.set_ylabel("path error [mm]")
    ax_f.step(t, result.column("accel_limited")[idx], where="post", color="#37474f")
    ax_f.set_ylim(-0.05, 1.12)
    ax_f.set_ylabel("accel. limit [0/1]")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    for ax in axes.ravel():
        for a, _ in bounds[1:]:
            ax.axvline(a, **style.SEGMENT_LINE)
        ax.set_xlim(0.0, float(t_full[-1]) if t_full.size else 1.0)
    for col in range(3):
        top = axes[0][col]
        for (a, b), label in zip(bounds, cycle.segment_labels, strict=False):
            top.annotate(label, ((a + b) / 2, 1.0), xycoords=("data", "axes fraction"),
                         xytext=(0, 2), textcoords="offset points", ha="center", va="bottom",
                         fontsize=8, fontweight="bold", color="#616161")
    axes[0][0].set_title("Joint positions\n", loc="left")
    axes[0][1].set_title("Joint speeds\n", loc="left")
    axes[0][2].set_title("Joint accelerations\n", loc="left")
    handles = [Line2D([], [], color="#37474f", label="joint"),
               Line2D([], [], **style.LIMIT_LINE, label="limit (position, speed, accel., s = 1)"),
               Patch(**style.SATURATED_SPAN, label="at its speed limit"),
               Line2D([], [], **style.SEGMENT_LINE, label="segment boundary")]
    if "extension" in joints:
        handles.insert(1, Line2D([], [], **style.SCHEDULE_LINE, label="d3 of the schedule"))
    legend_ax.legend(handles=handles, loc="center", ncols=len(handles), borderaxespad=0.0)
    for ax in axes[:-1].ravel():
        ax.tick_params(labelbottom=False)


def draw_scenario(fig: FigureBase, spec: BoomSpec, scenario, series: np.ndarray) -> None:
    """A scenario run: the tip in (r, z) against the commanded line (left), and per joint the
    commanded and the achieved speed against time with its limits (right)."""
    from boomtool.core.simulate import CMD_SPEED_COLUMNS, SPEED_COLUMNS

    grid = fig.add_gridspec(4, 2, width_ratios=[1.0, 1.3])
    ax = fig.add_subplot(grid[:, 0])
    t = series[:, 0]
    r, z = series[:, 11], series[:, 12]
    ax.plot(r, z, color="#37474f", label="achieved tip")
    d = scenario.direction
    if scenario.mode == "cylindrical" and (d[0] or d[1]):
        span = max(float(np.ptp(r)), float(np.ptp(z)), 0.2)
        u = np.array([d[0], d[1]]) / math.hypot(d[0], d[1])
        line = np.array([-span, span])
        ax.plot(r[0] + line * u[0], z[0] + line * u[1], **style.SCHEDULE_LINE,
                label="commanded line")
    ax.plot([r[0]], [z[0]], "o", color="#37474f")
    ax.set_xlabel("r [m]")
    ax.set_ylabel("z [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("Tip path\n", loc="left")
    v, cmd = series[:, SPEED_COLUMNS], series[:, CMD_SPEED_COLUMNS]
    first = None
    for row, name in enumerate(("slew", "boom", "jib", "extension")):
        axj = fig.add_subplot(grid[row, 1], sharex=first)
        first = first or axj
        joint = spec.joints[name]
        factor, _, speed_unit = _joint_scale(joint)
        colour = style.JOINT_COLOURS[name]
        axj.plot(t, cmd[:, row] * factor, color=colour, lw=0.8, alpha=0.6, label="commanded")
        axj.plot(t, v[:, row] * factor, color=colour, lw=1.6, label="achieved")
        axj.axhline(joint.speed_pos * factor, **style.LIMIT_LINE)
        axj.axhline(-joint.speed_neg * factor, **style.LIMIT_LINE)
        if scenario.release_s is not None:
            axj.axvline(scenario.release_s, **style.SEGMENT_LINE)
        axj.set_ylabel(f"{name} [{speed_unit}]")
        if row < 3:
            axj.tick_params(labelbottom=False)
        else:
            axj.set_xlabel("t [s]")
        if row == 0:
            axj.set_title("Joint speeds: commanded (thin) and achieved\n", loc="left")


# ------------------------------------------------------------------ crane terms

def load_chart_heights(cmap: CapacityMap, count: int = 5) -> list[int]:
    """Indices into ``cmap.z_axis`` of ``count`` heights evenly spread over the rows that hold
    a payload somewhere, rounded to whole metres where the grid allows."""
    rows = np.flatnonzero(np.any(cmap.scored, axis=0))
    if rows.size == 0:
        return []
    lo, hi = cmap.z_axis[rows[0]], cmap.z_axis[rows[-1]]
    wanted = np.unique(np.round(np.linspace(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo), count)))
    return sorted({int(np.argmin(np.abs(cmap.z_axis - z))) for z in wanted})


def draw_load_chart(fig: FigureBase, cmap: CapacityMap, tool_mass: float) -> None:
    """A manufacturer's load chart: the largest payload [kg] against reach at several heights,
    and the gross lifting moment (payload and tool × reach) [t·m]."""
    ax_load, ax_moment = fig.subplots(1, 2)
    for k, j in enumerate(load_chart_heights(cmap)):
        payload = np.where(cmap.scored[:, j], cmap.optimal_capacity[:, j], np.nan)
        colour = style.SEGMENT_COLOURS[k % len(style.SEGMENT_COLOURS)]
        label = f"z = {cmap.z_axis[j]:.1f} m"
        ax_load.plot(cmap.r_axis, payload, color=colour, label=label)
        ax_moment.plot(cmap.r_axis, (payload + tool_mass) * cmap.r_axis / 1000.0, color=colour,
                       label=label)
    ax_load.set_xlabel("r, reach from the slew axis [m]")
    ax_load.set_ylabel("payload [kg] (best extension)")
    ax_load.set_title("Load chart")
    ax_load.set_ylim(bottom=0)
    ax_moment.set_xlabel("r, reach from the slew axis [m]")
    ax_moment.set_ylabel("gross lifting moment [t·m]")
    ax_moment.set_title(f"Gross lifting moment (payload + {tool_mass:.0f} kg tool)")
    ax_moment.set_ylim(bottom=0)
    for ax in (ax_load, ax_moment):
        ax.grid(True, alpha=0.3)
    _legend_below(ax_load, ax_load.get_legend_handles_labels()[0], ncols=3)


def draw_limiting(fig: FigureBase, view: WorkspaceView, cmap: CapacityMap,
                  names: Sequence[str]) -> None:
    """Which actuator sets the payload at each tip position (with the best extension)."""
    from matplotlib.colors import BoundaryNorm, ListedColormap

    ax = fig.subplots()
    colours = [style.JOINT_COLOURS.get(n, "#9e9e9e") for n in names]
    values = np.where(cmap.scored, cmap.limiting, np.nan).astype(float)
    _mesh(ax, cmap.r_axis, cmap.z_axis, values, cmap=ListedColormap(colours),
          norm=BoundaryNorm(np.arange(len(names) + 1) - 0.5, len(names)))
    _envelope(ax, view)
    _workspace_axes(ax, view)
    ax.set_title("The actuator that limits the payload")
    shares = [float(np.mean(cmap.limiting[cmap.scored] == i)) if np.any(cmap.scored) else 0.0
              for i in range(len(names))]
    _legend_below(ax, [Patch(color=c, label=f"{n} ({s:.0%} of the workspace)")
                       for c, n, s in zip(colours, names, shares, strict=True)], ncols=3)


def draw_path_capacity(fig: FigureBase, curves: Sequence[tuple[str, np.ndarray, np.ndarray]],
                       threshold: float) -> None:
    """The capacity ratio along each cycle against time: (cycle name, t [s], ratio)."""
    ax = fig.subplots()
    for k, (name, t, ratio) in enumerate(curves):
        ax.plot(t, ratio, color=style.SEGMENT_COLOURS[k % len(style.SEGMENT_COLOURS)],
                label=f"{name} (min {np.nanmin(ratio):.3f})")
    ax.axhline(threshold, **style.LIMIT_LINE, label=f"gate capacity_path ({threshold:g})")
    ax.set_ylim(min(threshold, *(float(np.nanmin(c[2])) for c in curves)) - 0.05, 1.02)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("capacity ratio, actual d3 / best [-]")
    ax.set_title("Capacity along the cycles")
    ax.grid(True, alpha=0.3)
    _legend_below(ax, ax.get_legend_handles_labels()[0], ncols=3)


# ------------------------------------------------------------------ the data sheet

#: Line styles and rated-point markers of the chart's slew sectors, in the chart's order.
_SECTOR_STYLES: tuple[tuple[Literal["-", "--", ":", "-."], str], ...] = (
    ("-", "s"), ("--", "D"), (":", "^"), ("-.", "v"))


def limit_colour(name: str) -> str:
    """The colour of a data-sheet limit (``style.RATING_LIMIT_COLOURS``: an actuator by its
    joint, the name's first word)."""
    colours = style.RATING_LIMIT_COLOURS
    return colours.get(name) or colours.get(name.split(" ")[0], "#616161")


def draw_rated_chart(fig: FigureBase, checks: Sequence[ChartCheck],
                     curves: Sequence[ChartCurve], tool_mass: float) -> None:
    """The rated load chart (markers) against what the crane lifts (a line per slew sector,
    dots coloured by the limit that sets it): payload [kg] and gross lifting moment
    (payload + tool) × reach [t·m] against reach [m]."""
    ax_load, ax_moment = fig.subplots(1, 2)

    def moment(payload: np.ndarray, reach: np.ndarray) -> np.ndarray:
        return (payload + tool_mass) * reach / 1e3

    sector_handles = []
    for k, curve in enumerate(curves):
        ls, marker = _SECTOR_STYLES[k % len(_SECTOR_STYLES)]
        lifts = np.array([lim != "reach" for lim in curve.limits], dtype=bool)
        lifted = np.where(lifts, curve.lifted, np.nan)
        colours = [limit_colour(lim) for lim, ok in zip(curve.limits, lifts, strict=True) if ok]
        points = [c for c in checks if c.point.sector == curve.sector]
        reach = np.array([c.point.reach for c in points])
        rated = np.array([c.rated for c in points])
        for ax, values, marks in ((ax_load, lifted, rated),
                                  (ax_moment, moment(lifted, curve.reach), moment(rated, reach))):
            ax.plot(curve.reach, values, color="#455a64", linestyle=ls, linewidth=1.2, zorder=2)
            ax.scatter(curve.reach[lifts], values[lifts], c=colours, s=16, zorder=3,
                       edgecolors="none")
            ax.plot(reach, marks, linestyle="none", marker=marker, markersize=6.5,
                    color="#212121", markerfacecolor="white", markeredgewidth=1.4, zorder=4)
        where = sector_text(curve.sector)
        sector_handles += [
            Line2D([], [], color="#455a64", linestyle=ls, linewidth=1.2,
                   label=f"lifted, {where}"),
            Line2D([], [], linestyle="none", marker=marker, color="#212121",
                   markerfacecolor="white", markeredgewidth=1.4, label=f"rated, {where}")]
    limits = dict.fromkeys(lim for c in curves for lim in c.limits if lim != "reach")
    limit_handles = [Line2D([], [], linestyle="none", marker="o", markersize=5,
                            color=limit_colour(lim), label=f"set by {lim}") for lim in limits]
    ax_load.set_ylabel("payload [kg] (without the tool)")
    ax_load.set_title("Rated payload and what the crane lifts")
    ax_moment.set_ylabel("gross lifting moment [t·m]")
    ax_moment.set_title(f"Gross lifting moment (payload + {tool_mass:.0f} kg tool)")
    for ax in (ax_load, ax_moment):
        ax.set_xlabel("r, reach from the slew axis [m]")
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.3)
    _legend_below(ax_load, sector_handles, ncols=2)
    _legend_below(ax_moment, limit_handles, ncols=3)


def draw_stability(fig: FigureBase, view: StabilityView) -> None:
    """Plan view of the support polygon, the vehicle's centre of mass, the slew axis and the
    worst chart point's load over its slew sector coloured by S/T (left); the least S/T
    against the slew angle for every chart point with the margin (right)."""
    from matplotlib import colormaps
    from matplotlib.colors import TwoSlopeNorm

    ax_plan, ax_ratio = fig.subplots(1, 2, width_ratios=[1.0, 1.15])
    corners = view.edges[:, 0]
    ax_plan.fill(corners[:, 0], corners[:, 1], color="#eceff1", zorder=0)
    ring = np.vstack([corners, corners[:1]])
    ax_plan.plot(ring[:, 0], ring[:, 1], color="#455a64", linewidth=1.2, zorder=1)
    a, b = view.edges[view.edge]
    ax_plan.plot([a[0], b[0]], [a[1], b[1]], color=style.LIMIT_LINE["color"], linewidth=2.8,
                 zorder=2)
    sx, sy = np.array(view.supports, dtype=float).T
    ax_plan.plot(sx, sy, linestyle="none", marker="^", markersize=7, color="#263238", zorder=3)
    ax_plan.plot(*view.vehicle_com, marker="o", markersize=9, markerfacecolor="white",
                 markeredgecolor="#212121", markeredgewidth=1.6, zorder=3)
    ax_plan.plot(*view.slew_axis, marker="+", markersize=13, markeredgewidth=1.8,
                 color="#212121", zorder=3)
    worst = view.curves[view.worst]
    margin = view.margin
    norm = TwoSlopeNorm(vmin=min(1.0, 0.8 * margin), vcenter=margin, vmax=2.0 * margin)
    shown = np.clip(worst.ratio, norm.vmin, norm.vmax)
    dots = ax_plan.scatter(worst.x, worst.y, c=shown, cmap=style.STABILITY_CMAP, norm=norm,
                           s=20, zorder=4, edgecolors="none")
    i = int(np.argmin(worst.ratio))
    ax_plan.plot([view.slew_axis[0], worst.x[i]], [view.slew_axis[1], worst.y[i]],
                 **style.GUIDE_LINE)
    ax_plan.plot(worst.x[i], worst.y[i], marker="*", markersize=12, color="#212121", zorder=5)
    fig.colorbar(dots, ax=ax_plan, label="S/T with the rated load [-]", shrink=0.8, pad=0.02,
                 extend="both")
    ax_plan.set_aspect("equal", adjustable="datalim")
    ax_plan.set_xlabel("x, vehicle frame [m]")
    ax_plan.set_ylabel("y, vehicle frame [m]")
    ax_plan.set_title(f"Plan: {worst.point.reach:g} m reach, {worst.rated:.0f} kg")
    _legend_below(ax_plan, [
        Patch(facecolor="#eceff1", edgecolor="#455a64", label="support polygon"),
        Line2D([], [], linestyle="none", marker="^", color="#263238", label="supports"),
        Line2D([], [], linestyle="none", marker="o", markerfacecolor="white",
               markeredgecolor="#212121", label="vehicle's centre of mass"),
        Line2D([], [], linestyle="none", marker="+", markersize=10, color="#212121",
               label="slew axis"),
        Line2D([], [], color=style.LIMIT_LINE["color"], linewidth=2.8, label="edge it tips about"),
        Line2D([], [], linestyle="none", marker="*", markersize=10, color="#212121",
               label=f"least S/T {worst.ratio[i]:.2f}")])
    palette = colormaps["viridis"]
    count = len(view.curves)
    for k, curve in enumerate(view.curves):
        ratio = np.where(np.isfinite(curve.ratio), curve.ratio, np.nan)
        bold = k == view.worst
        ax_ratio.plot(np.degrees(curve.slew), ratio, color=palette(k / max(count - 1, 1) * 0.9),
                      linewidth=2.4 if bold else 1.1, zorder=3 if bold else 2,
                      label=f"{curve.point.reach:g} m, {curve.rated:.0f} kg")
    ax_ratio.axhline(margin, **style.LIMIT_LINE, label=f"margin {margin:g}")
    finite = np.concatenate([c.ratio[np.isfinite(c.ratio)] for c in view.curves])
    top = min(float(finite.max()) if finite.size else 2.0 * margin, 4.0 * margin)
    ax_ratio.set_ylim(0.0, 1.08 * max(top, 1.2 * margin))
    ax_ratio.set_xlabel("slew angle θ0 [deg]")
    ax_ratio.set_ylabel("least S/T over the support edges [-]")
    ax_ratio.set_title("Stability ratio against the slew angle")
    ax_ratio.grid(True, alpha=0.3)
    _legend_below(ax_ratio, ax_ratio.get_legend_handles_labels()[0], ncols=3)


def _upper_envelope(values: np.ndarray) -> np.ndarray:
    """Indices of at most ``MAX_PLOT_POINTS`` samples of ``values`` (shape (n,)) that keep
    its peaks: the largest of each run of consecutive samples."""
    n = values.size
    stride = max(1, math.ceil(n / MAX_PLOT_POINTS))
    if stride == 1:
        return np.arange(n)
    rows = math.ceil(n / stride)
    padded = np.full(rows * stride, -np.inf)
    padded[:n] = np.nan_to_num(values, nan=-np.inf)
    return np.arange(rows) * stride + np.argmax(padded.reshape(rows, stride), axis=1)


def draw_pressures(fig: FigureBase, traces: Sequence[PressureTrace],
                   scales: Sequence[ActuatorScale]) -> None:
    """Per actuator (a row each) its pressure [bar] or share of its limit [%] against time
    along each cycle with the rated load, the relief (limit) line, faint outside the chart's
    band, each cycle's peak inside it marked."""
    grid = fig.add_gridspec(len(scales) + 1, 1, height_ratios=[1.0] * len(scales) + [0.22])
    first = fig.add_subplot(grid[0, 0])
    axes = [first] + [fig.add_subplot(grid[j, 0], sharex=first) for j in range(1, len(scales))]
    legend_ax = fig.add_subplot(grid[len(scales), 0])
    legend_ax.axis("off")
    for j, (ax, scale) in enumerate(zip(axes, scales, strict=True)):
        for k, trace in enumerate(traces):
            colour = style.SEGMENT_COLOURS[k % len(style.SEGMENT_COLOURS)]
            value = trace.utilisation[j] * scale.factor
            idx = _upper_envelope(value)
            t, shown = trace.t[idx], value[idx]
            ax.plot(t, shown, color=colour, linewidth=0.8, alpha=0.3)
            ax.plot(t, np.where(trace.inside[idx], shown, np.nan), color=colour, linewidth=1.4)
            peak = int(np.argmax(np.where(trace.inside, value, -np.inf)))
            ax.plot(trace.t[peak], value[peak], marker="o", markersize=5, color=colour,
                    zorder=5)
            ax.annotate(f"{value[peak]:.0f} {scale.unit}", (trace.t[peak], value[peak]),
                        xytext=(4, 3), textcoords="offset points", fontsize=7, color=colour)
        ax.axhline(scale.factor, **style.LIMIT_LINE)
        ax.set_ylim(bottom=0.0)
        ax.set_ylabel("pressure [bar]" if scale.unit == "bar" else "share of its limit [%]")
        ax.set_title(f"{scale.name}: {'relief' if scale.unit == 'bar' else 'limit'} "
                     f"{scale.factor:.0f} {scale.unit}", loc="left")
        ax.grid(True, alpha=0.3)
        if ax is not axes[-1]:
            ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel("t [s]")
    handles = [Line2D([], [], color=style.SEGMENT_COLOURS[k % len(style.SEGMENT_COLOURS)],
                      linewidth=1.4, label=f"{trace.cycle} with {trace.payload:.0f} kg")
               for k, trace in enumerate(traces)]
    handles += [Line2D([], [], color="#607d8b", linewidth=0.8, alpha=0.4,
                       label="outside the chart's reach and height band (not judged)"),
                Line2D([], [], **style.LIMIT_LINE, label="relief pressure / limit")]
    legend_ax.legend(handles=handles, loc="center", ncols=2, borderaxespad=0.0)
