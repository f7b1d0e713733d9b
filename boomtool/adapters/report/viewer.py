"""The interactive viewer's data: the crane drawn from its geometry, animated along simulated
runs (cycles, scenarios), with linked plots and event markers (``templates/viewer/``).

The payload is plain JSON embedded in the page: per run a decimated series for display (at most
``MAX_FRAMES`` frames, the last row always kept; the numbers of the report come from the full
series, never from this), the crane's joint points per frame from
:func:`boomtool.core.kinematics.joint_points` (the JavaScript only draws, so the tip it draws is
the series' own), and the events found on the full series: a joint at its speed, acceleration or
position limit, the pump limit, steps off the commanded line.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from boomtool.core.kinematics import joint_points, reachable_mask, world_scalar
from boomtool.core.simulate import SERIES_COLUMNS
from boomtool.core.spec import JOINT_NAMES, BoomSpec, CircleSchedule

#: Frames per run shown (the series is decimated for display only).
MAX_FRAMES = 1200
#: Cells per axis of the workspace shading.
WORKSPACE_CELLS = 72
#: Events shorter than this are still drawn, at least this wide [s].
_COL = {name: i for i, name in enumerate(SERIES_COLUMNS)}
_POINTS = ("pivot", "jib_joint", "extension_root", "extension_end", "tip")


@dataclass(frozen=True)
class ViewerRun:
    """One run to animate: its label, kind (``cycle`` / ``scenario``) and series
    (``SERIES_COLUMNS`` rows)."""

    label: str
    kind: str
    series: np.ndarray
    #: points to mark on the time axis and the crane: {"label", "t", "joint"} (the worst point
    #: of each motion gate on this run)
    marks: tuple[dict, ...] = ()


def frame_index(n: int, frames: int = MAX_FRAMES) -> np.ndarray:
    """Rows shown of a series of ``n`` rows: evenly strided, the last one kept."""
    if n <= 0:
        return np.zeros(0, dtype=int)
    stride = max(1, math.ceil(n / frames))
    idx = np.arange(0, n, stride)
    return idx if idx[-1] == n - 1 else np.append(idx, n - 1)


def _round(values: np.ndarray, digits: int) -> list:
    return np.round(np.asarray(values, dtype=float), digits).tolist()


def _intervals(mask: np.ndarray, t: np.ndarray) -> list[tuple[float, float]]:
    """[t_start, t_end] of each run of True in ``mask`` (t the rows' times)."""
    if not mask.any():
        return []
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(t[a]), float(t[b])) for a, b in zip(starts, ends, strict=True)]


def run_events(spec: BoomSpec, series: np.ndarray) -> list[dict]:
    """The events of a run from its full series: per joint at its speed limit (``speed``), at
    its acceleration limit (``accel``, the step's flag), at a position limit (``stop``); steps
    off the commanded line (``deviated``). Each {kind, joint, t0, t1} [s]."""
    t = series[:, _COL["t_s"]]
    out: list[dict] = []
    for i, name in enumerate(JOINT_NAMES):
        joint = spec.joints[name]
        sat = series[:, _COL[f"sat_{name}"]] > 0.5
        q = series[:, 2 + i]
        span = joint.upper - joint.lower
        near = 1e-9 * max(1.0, abs(span)) if math.isfinite(span) else 0.0
        stop = (q <= joint.lower + near) | (q >= joint.upper - near)
        for kind, mask in (("speed", sat), ("stop", stop)):
            out += [{"kind": kind, "joint": name, "t0": a, "t1": b}
                    for a, b in _intervals(mask, t)]
    for kind, column in (("accel", "accel_limited"), ("deviated", "deviated")):
        out += [{"kind": kind, "joint": "", "t0": a, "t1": b}
                for a, b in _intervals(series[:, _COL[column]] > 0.5, t)]
    return out


def _frame(phi: float, origin: tuple[float, float], uv: tuple[float, float]
           ) -> tuple[float, float]:
    """A point given as (u, v) in a link frame at direction angle ``phi`` (from the vertical;
    u = (sin φ, cos φ), v = (cos φ, −sin φ): :class:`boomtool.core.spec.Cylinder`) from
    ``origin``, in (r, z) [m]."""
    s, c = math.sin(phi), math.cos(phi)
    return (origin[0] + uv[0] * s + uv[1] * c, origin[1] + uv[0] * c - uv[1] * s)


def cylinder_pins(spec: BoomSpec, theta_boom: float, theta_jib: float, d3: float
                  ) -> dict[str, tuple[tuple[float, float], tuple[float, float]]]:
    """(base pin, rod pin) in (r, z) [m] of the boom's and the jib's cylinders where the lift
    data gives them: the boom's base in the column's frame and its rod in the boom's from the
    boom joint, the jib's base in the boom's and its rod in the jib's from the jib joint."""
    from boomtool.core.spec import Cylinder

    if spec.lift is None:
        return {}
    pts = joint_points(spec.geometry, theta_boom, theta_jib, d3)
    frames = {"boom": (0.0, theta_boom, pts["pivot"]),
              "jib": (theta_boom, theta_boom + theta_jib, pts["jib_joint"])}
    out = {}
    for name, (parent, child, origin) in frames.items():
        cyl = spec.lift.actuators.get(name)
        if isinstance(cyl, Cylinder):
            out[name] = (_frame(parent, origin, cyl.base), _frame(child, origin, cyl.rod_end))
    return out


def _run_payload(spec: BoomSpec, run: ViewerRun) -> dict:
    s = run.series
    idx = frame_index(len(s))
    g = spec.geometry
    points: list[list[float]] = [[] for _ in _POINTS]
    plan: list[float] = []
    cylinders: dict[str, list[float]] = {}
    for k in idx:
        q0, q1, q2, q3 = (float(v) for v in s[k, 2:6])
        pts = joint_points(g, q1, q2, q3)
        for j, name in enumerate(_POINTS):
            points[j] += [round(pts[name][0], 5), round(pts[name][1], 5)]
        for name, (base, rod) in cylinder_pins(spec, q1, q2, q3).items():
            cylinders.setdefault(name, []).extend(round(v, 5) for v in (*base, *rod))
        x, y = world_scalar(g, q0, pts["tip"][0])
        plan += [round(float(x), 5), round(float(y), 5)]
    limits = np.array([max(spec.joints[n].speed_pos, spec.joints[n].speed_neg)
                       for n in JOINT_NAMES])
    speed = s[idx][:, [_COL[f"speed_{n}_{u}"] for n, u in _SPEED_UNITS]] / limits
    cmd = s[idx][:, [_COL[f"cmd_speed_{n}_{u}"] for n, u in _SPEED_UNITS]] / limits
    sat = np.zeros(len(idx), dtype=int)
    for i, name in enumerate(JOINT_NAMES):
        sat |= (s[idx, _COL[f"sat_{name}"]] > 0.5).astype(int) << i
    return {
        "label": run.label, "kind": run.kind,
        "t": _round(s[idx, _COL["t_s"]], 4),
        "points": points, "plan": plan, "cylinders": cylinders,
        "tip": [_round(s[idx, _COL["r_m"]], 5), _round(s[idx, _COL["z_m"]], 5)],
        "speed": [_round(speed[:, i], 4) for i in range(4)],
        "cmd": [_round(cmd[:, i], 4) for i in range(4)],
        "scale": _round(s[idx, _COL["scale"]], 4),
        "sat": sat.tolist(),
        "deviated": (s[idx, _COL["deviated"]] > 0.5).astype(int).tolist(),
        "events": run_events(spec, s),
        "marks": [dict(m) for m in run.marks],
        "duration": float(s[-1, _COL["t_s"]]) if len(s) else 0.0,
    }


_SPEED_UNITS = (("slew", "rad_per_s"), ("boom", "rad_per_s"), ("jib", "rad_per_s"),
                ("extension", "m_per_s"))


def _workspace(spec: BoomSpec) -> dict:
    """The reachable (r, z) cells as rows of 0/1 characters over a box that holds them."""
    from boomtool.core.kinematics import workspace_envelope

    env = workspace_envelope(spec.geometry, spec.joints)
    pad_r = 0.05 * (env.r_max - env.r_min)
    pad_z = 0.05 * (env.z_max - env.z_min)
    r = np.linspace(min(env.r_min, 0.0) - pad_r, env.r_max + pad_r, WORKSPACE_CELLS)
    z = np.linspace(min(env.z_min, 0.0) - pad_z, env.z_max + pad_z, WORKSPACE_CELLS)
    rr, zz = np.meshgrid(r, z, indexing="ij")
    mask = reachable_mask(spec.geometry, spec.joints, rr, zz)
    rows = ["".join("1" if v else "0" for v in mask[:, j]) for j in range(len(z))]
    return {"r": [float(r[0]), float(r[-1])], "z": [float(z[0]), float(z[-1])],
            "rows": rows, "reach": float(env.r_max)}


def _zones(spec: BoomSpec) -> list[dict]:
    """The two-circle schedule's zone circles (centre, radii, the half above or below z_c)."""
    sched = spec.schedule
    if not isinstance(sched, CircleSchedule):
        return []
    return [{"r": zone.r_centre, "z": sched.z_c, "rho_min": zone.rho_min,
             "rho_max": zone.rho_max, "half": half}
            for zone, half in ((sched.upper, "upper"), (sched.lower, "lower"))]


def viewer_payload(spec: BoomSpec, runs: Sequence[ViewerRun]) -> dict:
    """The JSON the viewer reads: the crane, its workspace and schedule zones, and each run."""
    return {
        "name": spec.name,
        "joints": list(JOINT_NAMES),
        "column": [spec.geometry.pivot_offset, spec.geometry.column_height],
        "workspace": _workspace(spec),
        "zones": _zones(spec),
        "runs": [_run_payload(spec, r) for r in runs if len(r.series)],
    }


def viewer_script() -> tuple[str, str]:
    """The viewer's script (``templates/viewer/viewer.js``) and its CSP source
    (``'sha256-...'``): the page allows exactly this inline script and no other."""
    import base64
    import hashlib

    from boomtool.adapters.templating import template_dir

    text = (template_dir() / "viewer" / "viewer.js").read_text(encoding="utf-8")
    if "</script" in text.lower():
        raise ValueError("templates/viewer/viewer.js must not contain '</script'")
    digest = base64.b64encode(hashlib.sha256(text.encode("utf-8")).digest()).decode()
    return text, f"'sha256-{digest}'"


def render_viewer_page(payload: dict, title: str, subtitle: str) -> str:
    """The viewer alone as one self-contained HTML page (``boomtool view``)."""
    from markupsafe import Markup

    from boomtool.adapters.templating import render
    from boomtool.core.version import __version__

    text, source = viewer_script()
    return render("viewer/page.html.j2", autoescape=True, viewer=payload, viewer_id="viewer",
                  viewer_js=Markup(text), script_source=Markup(source), title=title,
                  subtitle=subtitle, version=__version__)


def overlay_payload(a: dict, b: dict) -> dict:
    """A's payload with B's crane as a ghost on each run both have (by label): the viewer
    draws both cranes, B's dashed (``report A B``)."""
    by_label = {run["label"]: run for run in b["runs"]}
    runs = []
    for run in a["runs"]:
        other = by_label.get(run["label"])
        if other is not None:
            run = {**run, "ghost": {"name": b["name"], "t": other["t"],
                                    "points": other["points"], "tip": other["tip"],
                                    "plan": other["plan"]}}
        runs.append(run)
    return {**a, "runs": runs, "ghost_name": b["name"]}
