"""What the crane lifts, against what its data sheet promises: rated loads, stability, structure.

The hoisted load is the payload m [kg] and the tool (``lift.tool_mass``) at the tip; the dynamic
factor φ (``requirements.dynamic_factor``) multiplies its weight in every limit. Each limit is
linear in m at a configuration, so the largest payload it admits is
:func:`boomtool.core.lift.joint_capacity` of an effort a + b·m within a range:

- **pressure** (``boom cylinder``, ``jib cylinder``, ``boom actuator`` for a torque curve,
  ``extension``): the actuators at relief pressure hold the effort
  τ = τ_self + φ (m + m_tool) g ∂z_tip/∂q (:mod:`boomtool.core.lift`);
- **stability**: about every edge of the support polygon (the convex hull of the supports), the
  weights' moments split into stabilising S (inside the edge) and tipping T (outside); the crane
  stands while S ≥ margin·T. The load's lever d (its signed distance inside the edge) decides
  on which side φ m g |d| adds;
- **structure** (``boom structure``, ``jib structure``): the bending moment at the link's root
  section M = Σ W_k (r_k − r_s) over the weights outboard of it, |M| ≤ f_y W / SF. The root
  section lies at the station of the link's cylinder rod-end pin (at its joint if the pin sits
  behind it, or for a torque curve); a link's own mass counts when its centre of mass lies
  beyond the section; the next link's cylinder is taken as internal to the outboard part.

A chart point (reach R, payload m_r, slew sector) is evaluated on a grid of tip heights over the
height band, extensions d3 over the joint's range and slew angles over the sector: the payload
at a height and slew angle is the best over d3 (the operator's choice of extension, as the
capacity map's), and the point's figure is the worst over heights and slew angles. Reach is the
tip's radius r in the arm's plane, as the capacity map's.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from boomtool.core.hydraulics import CylinderGeometry
from boomtool.core.kinematics import inverse_planar, workspace_envelope
from boomtool.core.lift import actuator_torque_range, gravity_torque, joint_capacity, tip_load_arm
from boomtool.core.loads import utilisation_along
from boomtool.core.spec import (
    BoomSpec,
    ChartPoint,
    Cylinder,
    RequirementsSpec,
    TorqueCurve,
)
from boomtool.core.stability import stability_moments, stability_payload
from boomtool.core.stroke import stroke_checks
from boomtool.core.structure import root_moments, structure_allowed

#: Limit groups: each gate judges one (rated_load: pressure; stability; structure).
GROUPS: tuple[str, ...] = ("pressure", "stability", "structure")
#: Sampling of a chart point: extensions, the height band's step [m], the sector's step [rad].
CHART_ND3 = 41
HEIGHT_STEP_M = 0.25
#: At most this many heights per chart point (a 20 m band at the step; bounds the work).
MAX_HEIGHTS = 81
SECTOR_STEP_RAD = math.radians(5.0)
#: Suggested cylinder bores are rounded up to this step [m].
BORE_STEP_M = 0.005


@dataclass(frozen=True)
class Limit:
    """One limit at a grid of configurations: its name, group (:data:`GROUPS`) and the largest
    payload it admits [kg] (≥ 0, inf where it does not bind)."""

    name: str
    group: str
    payload: np.ndarray


def actuator_names(spec: BoomSpec) -> tuple[str, str, str]:
    """The pressure limits' names in joint order (boom, jib, extension)."""
    assert spec.lift is not None
    out = []
    for joint in ("boom", "jib"):
        act = spec.lift.actuators.get(joint)
        out.append(f"{joint} {'cylinder' if isinstance(act, Cylinder) else 'actuator'}")
    return out[0], out[1], "extension"


def actuator_efforts(spec: BoomSpec, factor: float, t1: np.ndarray, t2: np.ndarray,
                     d3: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(a, b), each shape (3, ...): the actuators' effort a + b·m [N·m, N] holding payload m
    with the hoisted load's weight times ``factor``."""
    assert spec.lift is not None
    lift = spec.lift
    arm = tip_load_arm(spec.geometry, lift, t1, t2, d3)
    self_load = gravity_torque(spec.geometry, dataclasses.replace(lift, tool_mass=0.0),
                               t1, t2, d3)
    return self_load + factor * lift.tool_mass * arm, factor * arm


def actuator_ranges(spec: BoomSpec, t1: np.ndarray,
                    t2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(τ_pos, τ_neg) ≥ 0, each shape (3, ...): what the boom, jib and extension actuators
    exert at relief pressure [N·m, N] (inf without an actuator)."""
    assert spec.lift is not None
    pos = np.empty((3, *np.shape(t1)))
    neg = np.empty_like(pos)
    for j, (joint, theta) in enumerate((("boom", t1), ("jib", t2))):
        act = spec.lift.actuators.get(joint)
        if act is None:
            pos[j] = neg[j] = np.inf
        else:
            pos[j], neg[j] = actuator_torque_range(act, theta)
    pos[2] = neg[2] = spec.lift.extension_force
    return pos, neg


# ------------------------------------------------------------------ limits together

def limits(spec: BoomSpec, t1: np.ndarray, t2: np.ndarray, d3: np.ndarray,
           slew: np.ndarray) -> tuple[Limit, ...]:
    """Every limit the spec has data for, at configurations and slew angles (broadcast)."""
    assert spec.lift is not None
    req = spec.requirements or RequirementsSpec()
    phi = req.dynamic_factor
    t1, t2, d3, slew = np.broadcast_arrays(*(np.asarray(a, float) for a in (t1, t2, d3, slew)))
    a, b = actuator_efforts(spec, phi, t1, t2, d3)
    pos, neg = actuator_ranges(spec, t1, t2)
    per_joint = joint_capacity(a, b, pos, neg)
    out = [Limit(name, "pressure", per_joint[j]) for j, name in enumerate(actuator_names(spec))]
    if req.stability is not None:
        moments = stability_moments(spec, req.stability, phi, t1, t2, d3, slew)
        out.append(Limit("stability", "stability", stability_payload(
            moments, req.stability.margin, phi, spec.lift.gravity)))
    if req.structure is not None:
        for link in req.structure.sections:
            m0, bl = root_moments(spec, link, phi, t1, t2, d3)
            allowed = np.full_like(m0, structure_allowed(spec, link))
            out.append(Limit(f"{link} structure", "structure",
                             joint_capacity(m0, bl, allowed, allowed)))
    return tuple(out)


def rated_payload(point: ChartPoint, tool_mass: float) -> float:
    """The payload [kg] a chart point promises (from its moment: moment / reach − tool)."""
    if point.payload is not None:
        return point.payload
    assert point.moment is not None
    return max(point.moment / point.reach - tool_mass, 0.0)


def heights(spec: BoomSpec) -> np.ndarray:
    """The tip heights a chart point is judged at [m]: the height band every
    ``HEIGHT_STEP_M`` (both ends included; at most ``MAX_HEIGHTS``, spread evenly, for a band
    far taller than any crane), or the boom pivot's height."""
    req = spec.requirements
    if req is None or req.height_band is None:
        return np.array([spec.geometry.column_height])
    lo, hi = req.height_band
    count = max(2, math.ceil((hi - lo) / HEIGHT_STEP_M - 1e-9) + 1)
    return np.linspace(lo, hi, min(count, MAX_HEIGHTS))


def slew_angles(spec: BoomSpec, sector: tuple[float, float] | None) -> np.ndarray:
    """The slew angles a chart point is judged at [rad]: over its sector (else the slew's
    range, at most one turn) every ``SECTOR_STEP_RAD``; one angle when stability is not
    judged (nothing else depends on the slew)."""
    req = spec.requirements
    slew = spec.joints["slew"]
    lo, hi = sector if sector is not None else (max(slew.lower, -math.pi),
                                                min(slew.upper, math.pi))
    if req is None or req.stability is None:
        return np.array([lo])
    return np.linspace(lo, hi, max(2, math.ceil((hi - lo) / SECTOR_STEP_RAD - 1e-9) + 1))


@dataclass(frozen=True)
class PointGrid:
    """A chart point's grid: heights (nz,), extensions (nd,), slew angles (na,) and the
    configurations there, shape (nz, nd, na); ``valid`` where the tip reaches (R, z) within
    the joint limits."""

    reach: float
    z: np.ndarray
    d3: np.ndarray
    slew: np.ndarray
    theta_boom: np.ndarray
    theta_jib: np.ndarray
    valid: np.ndarray

    @property
    def d3_grid(self) -> np.ndarray:
        return np.broadcast_to(self.d3[None, :, None], self.valid.shape)

    @property
    def slew_grid(self) -> np.ndarray:
        return np.broadcast_to(self.slew[None, None, :], self.valid.shape)


def point_grid(spec: BoomSpec, reach: float, sector: tuple[float, float] | None,
               slews: bool = True) -> PointGrid:
    """The grid a chart point at ``reach`` [m] is judged on; ``slews`` False: one slew angle
    (for what does not depend on it: the actuators, the structure)."""
    ext = spec.joints["extension"]
    z = heights(spec)
    d3 = np.linspace(ext.lower, ext.upper, CHART_ND3)
    slew = slew_angles(spec, sector) if slews else slew_angles(spec, sector)[:1]
    zz, dd, _ = np.meshgrid(z, d3, slew, indexing="ij")
    sol = inverse_planar(spec.geometry, np.full_like(zz, reach), zz, dd, spec.joints["boom"],
                         spec.joints["jib"])
    valid = sol.valid
    return PointGrid(reach, z, d3, slew, np.where(valid, sol.theta_boom, 0.0),
                     np.where(valid, sol.theta_jib, 0.0), valid)


def _best_worst(values: np.ndarray, valid: np.ndarray
                ) -> tuple[np.ndarray, float, tuple[np.intp, ...]]:
    """Best over d3 (axis 1) where valid (0 where no d3 reaches), then the worst over height
    and slew: (best per (z, slew), the worst value, its (z, slew) index)."""
    best = np.max(np.where(valid, values, -np.inf), axis=1)
    best = np.where(np.isfinite(best) | (best > 0), best, 0.0)
    idx = np.unravel_index(int(np.argmin(best)), best.shape)
    return best, float(best[idx]), idx


@dataclass(frozen=True)
class ChartCheck:
    """One chart point judged: the payload it promises, what the crane lifts there [kg] under
    every limit together and per group and per limit alone (the worst over the height band and
    the sector, each with the best extension), the limit that sets it, where (tip height [m],
    slew angle [rad]); with the rated payload: the least stability ratio S/T (None without
    stability data), each structure's largest utilisation σ·SF/f_y and each root's bending
    moment [N·m] (with or without section data; the best extension, the worst height)."""

    point: ChartPoint
    rated: float
    lifted: float
    limit: str
    height: float
    slew: float
    groups: dict[str, float]
    per_limit: dict[str, float]
    stability_ratio: float | None
    stability_where: tuple[float, float, int] | None
    utilisation: dict[str, float]
    bending: dict[str, float] = dataclasses.field(default_factory=dict)
    #: the tip heights of the band the point cannot be reached at within the joint limits [m]
    unreachable: tuple[float, ...] = ()

    @property
    def ratio(self) -> float:
        """lifted / rated (inf for a rated payload of 0)."""
        return self.lifted / self.rated if self.rated > 0 else math.inf

    def group_ratio(self, group: str) -> float:
        value = self.groups.get(group, math.inf)
        return value / self.rated if self.rated > 0 else math.inf


def _lifted(grid: PointGrid, all_limits: tuple[Limit, ...]
            ) -> tuple[np.ndarray, float, str, tuple[np.intp, ...]]:
    """Every limit together on a grid: (the payloads stacked by limit, what the crane lifts
    (best d3, worst height and slew), the limit that sets it, its (z, slew) index)."""
    stack = np.stack([lim.payload for lim in all_limits])
    together = stack.min(axis=0)
    _, lifted, (iz, ia) = _best_worst(together, grid.valid)
    row = np.where(grid.valid[iz, :, ia], together[iz, :, ia], -np.inf)
    id3 = int(np.argmax(row))
    setter = all_limits[int(np.argmin(stack[:, iz, id3, ia]))].name \
        if grid.valid[iz, id3, ia] else "reach"
    return stack, lifted, setter, (iz, ia)


def lifted_at(spec: BoomSpec, reach: float, sector: tuple[float, float] | None
              ) -> tuple[float, str]:
    """What the crane lifts [kg] at ``reach`` [m] in a sector under every limit, and the limit
    that sets it (``reach`` where out of reach): :func:`check_point`'s figure alone."""
    grid = point_grid(spec, reach, sector)
    _, lifted, setter, _ = _lifted(grid, limits(spec, grid.theta_boom, grid.theta_jib,
                                                grid.d3_grid, grid.slew_grid))
    return lifted, setter


def check_point(spec: BoomSpec, point: ChartPoint) -> ChartCheck:
    """A chart point judged on its grid (module docstring)."""
    assert spec.lift is not None
    req = spec.requirements or RequirementsSpec()
    grid = point_grid(spec, point.reach, point.sector)
    all_limits = limits(spec, grid.theta_boom, grid.theta_jib, grid.d3_grid, grid.slew_grid)
    rated = rated_payload(point, spec.lift.tool_mass)
    _, lifted, setter, (iz, ia) = _lifted(grid, all_limits)
    groups = {}
    for group in GROUPS:
        members = [lim.payload for lim in all_limits if lim.group == group]
        if members:
            groups[group] = _best_worst(np.min(members, axis=0), grid.valid)[1]
    per_limit = {lim.name: _best_worst(lim.payload, grid.valid)[1] for lim in all_limits}
    ratio = where = None
    phi = req.dynamic_factor
    if req.stability is not None:
        moments = stability_moments(spec, req.stability, phi, grid.theta_boom, grid.theta_jib,
                                    grid.d3_grid, grid.slew_grid)
        per_edge = moments.ratio(phi * rated * spec.lift.gravity)
        edge_min = per_edge.min(axis=0)
        _, ratio, (jz, ja) = _best_worst(edge_min, grid.valid)
        jd = int(np.argmax(np.where(grid.valid[jz, :, ja], edge_min[jz, :, ja], -np.inf)))
        where = (float(grid.z[jz]), float(grid.slew[ja]), int(np.argmin(per_edge[:, jz, jd, ja])))
    utilisation: dict[str, float] = {}
    bending: dict[str, float] = {}
    sections = req.structure.sections if req.structure is not None else {}
    for link in ("boom", "jib"):
        m0, b = root_moments(spec, link, phi, grid.theta_boom, grid.theta_jib, grid.d3_grid)
        moment = np.abs(m0 + b * rated)
        bending[link] = -_best_worst(-moment, grid.valid)[1]
        if link in sections:
            u = moment / structure_allowed(spec, link)
            utilisation[link] = -_best_worst(-u, grid.valid)[1]
    missing = tuple(float(z) for z, ok in zip(grid.z, np.any(grid.valid[:, :, 0], axis=1),
                                              strict=True) if not ok)
    return ChartCheck(point, rated, lifted, setter, float(grid.z[iz]), float(grid.slew[ia]),
                      groups, per_limit, ratio, where, utilisation, bending, missing)


def check_chart(spec: BoomSpec) -> tuple[ChartCheck, ...]:
    """Every point of the spec's rated load chart judged (none without requirements)."""
    if spec.requirements is None or spec.lift is None:
        return ()
    return tuple(check_point(spec, p) for p in spec.requirements.load_chart)


def chart_curve(spec: BoomSpec, reaches: np.ndarray, sector: tuple[float, float] | None
                ) -> tuple[np.ndarray, list[str]]:
    """What the crane lifts [kg] at each reach [m] in a sector (every limit together, as
    :func:`check_point`), and the limit that sets each (``reach`` where out of reach)."""
    pairs = [lifted_at(spec, float(reach), sector) for reach in reaches]
    return np.array([p[0] for p in pairs]), [p[1] for p in pairs]


def default_reaches(spec: BoomSpec, count: int = 40) -> np.ndarray:
    """Reaches [m] spread over the workspace for a load chart drawing."""
    env = workspace_envelope(spec.geometry, spec.joints)
    return np.linspace(max(env.r_min, 0.5), env.r_max, count)


# ------------------------------------------------------------------ what would fix it

def actuator_fix(spec: BoomSpec, point: ChartPoint, joint: int) -> str:
    """What the pressure limit ``joint`` (0 boom, 1 jib, 2 extension) needs for the point's
    rated payload at every height of the band: a bore [mm], a torque or a force."""
    assert spec.lift is not None
    req = spec.requirements or RequirementsSpec()
    grid = point_grid(spec, point.reach, None, slews=False)
    rated = rated_payload(point, spec.lift.tool_mass)
    a, b = actuator_efforts(spec, req.dynamic_factor, grid.theta_boom, grid.theta_jib,
                            grid.d3_grid)
    efforts = np.stack([a[joint], a[joint] + b[joint] * rated])  # m = 0 and m = rated
    name = actuator_names(spec)[joint]
    where = f"meets the chart at {point.reach:g} m"
    if not np.all(np.any(grid.valid, axis=1)):
        return (f"no {name} meets the chart at {point.reach:g} m: the tip cannot reach it at "
                f"every height of the band")
    act = spec.lift.actuators.get(("boom", "jib")[joint]) if joint < 2 else None
    if isinstance(act, Cylinder):
        theta = grid.theta_boom if joint == 0 else grid.theta_jib
        _, lever = CylinderGeometry.of(act).length_lever(theta)
        with np.errstate(divide="ignore", invalid="ignore"):
            force = efforts / lever
        p = act.relief_pressure
        piston = np.maximum(force, 0.0).max(axis=0) / p
        annulus = np.maximum(-force, 0.0).max(axis=0) / p
        bore = np.maximum(np.sqrt(4.0 * piston / math.pi),
                          np.sqrt(4.0 * annulus / math.pi + act.rod**2 * (annulus > 0)))
        need = _needed(bore, grid.valid)
        need = math.ceil(need / BORE_STEP_M - 1e-9) * BORE_STEP_M
        return f"{name} bore ≥ {need * 1e3:.0f} mm (now {act.bore * 1e3:.0f} mm) {where}"
    if isinstance(act, TorqueCurve):
        need = _needed(np.abs(efforts).max(axis=0), grid.valid)
        return f"{name} torque ≥ {need / 1e3:.1f} kN·m {where}"
    need = _needed(np.abs(efforts).max(axis=0), grid.valid)
    return (f"extension force ≥ {need / 1e3:.1f} kN (now {spec.lift.extension_force / 1e3:.1f}"
            f" kN) {where}")


def _needed(values: np.ndarray, valid: np.ndarray) -> float:
    """The least over extensions, the largest over heights and slews, of a requirement (inf
    where some height has no reachable extension)."""
    best = np.min(np.where(valid, values, np.inf), axis=1)
    return float(np.max(best))


def pin_forces(spec: BoomSpec, checks: tuple[ChartCheck, ...]) -> dict[str, float]:
    """The largest cylinder (pin) force [N] per cylinder joint with each chart point's rated
    payload: at each height the extension that needs the least force of that cylinder (each
    cylinder on its own), the largest over the band's heights that the tip reaches (slew
    angles do not change it)."""
    assert spec.lift is not None
    req = spec.requirements or RequirementsSpec()
    out: dict[str, float] = {}
    for check in checks:
        grid = point_grid(spec, check.point.reach, None, slews=False)
        reached = np.any(grid.valid, axis=1)
        a, b = actuator_efforts(spec, req.dynamic_factor, grid.theta_boom, grid.theta_jib,
                                grid.d3_grid)
        for j, joint in enumerate(("boom", "jib")):
            act = spec.lift.actuators.get(joint)
            if not isinstance(act, Cylinder):
                continue
            theta = grid.theta_boom if j == 0 else grid.theta_jib
            _, lever = CylinderGeometry.of(act).length_lever(theta)
            with np.errstate(divide="ignore", invalid="ignore"):
                force = np.abs((a[j] + b[j] * check.rated) / lever)
            least = np.min(np.where(grid.valid, force, np.inf), axis=1)[reached]
            if least.size:
                out[joint] = max(out.get(joint, 0.0), float(np.max(least)))
    return out


def chart_envelope(spec: BoomSpec, r: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Where the rated load chart speaks [bool, r's shape]: reach within its points' and the
    tip height within its band (the pivot's height ± ``HEIGHT_STEP_M`` without one)."""
    req = spec.requirements
    if req is None or not req.load_chart:
        return np.zeros(np.shape(r), dtype=bool)
    reaches = [p.reach for p in req.load_chart]
    lo, hi = (req.height_band if req.height_band is not None else
              (spec.geometry.column_height - HEIGHT_STEP_M,
               spec.geometry.column_height + HEIGHT_STEP_M))
    return (r >= min(reaches)) & (r <= max(reaches)) & (z >= lo) & (z <= hi)


def rated_along(spec: BoomSpec, reach: np.ndarray | float) -> np.ndarray:
    """The chart's rated payload [kg] at ``reach`` [m] (linear between points, the smallest
    where points share a reach, held beyond the ends); 0 without a chart."""
    req = spec.requirements
    if req is None or not req.load_chart or spec.lift is None:
        return np.zeros(np.shape(reach))
    by_reach: dict[float, float] = {}
    for p in req.load_chart:
        m = rated_payload(p, spec.lift.tool_mass)
        by_reach[p.reach] = min(m, by_reach.get(p.reach, math.inf))
    reaches = sorted(by_reach)
    return np.asarray(np.interp(reach, reaches, [by_reach[r] for r in reaches]))


@dataclass(frozen=True)
class RunLoad:
    """The hardest-working actuator of a run (:func:`run_load`): its utilisation [1] (1 = at
    relief), the joint (index into boom, jib, extension), the row of the series, the part its
    weight alone takes there (static, same positions at rest) and the payload carried [kg]."""

    use: float
    joint: int
    row: int
    static: float
    payload: float


def run_load(spec: BoomSpec, t: np.ndarray, q: np.ndarray, r: np.ndarray,
             z: np.ndarray) -> RunLoad | None:
    """The hardest-working actuator along a run inside the chart's envelope
    (:func:`chart_envelope`), carrying the largest payload the chart rates at every reach the
    run has there (weight and inertia ×dynamic factor), or None where the run never enters the
    envelope (or there is no chart)."""
    req = spec.requirements
    inside = chart_envelope(spec, r, z)
    if req is None or spec.lift is None or not np.any(inside):
        return None
    payload = float(np.min(rated_along(spec, r[inside])))
    u = np.where(inside, utilisation_along(spec, t, q, payload, req.dynamic_factor), -np.inf)
    j, k = np.unravel_index(int(np.argmax(u)), u.shape)
    rest = utilisation_along(spec, np.array([0.0, 1.0, 2.0]), np.repeat(q[k:k + 1], 3, axis=0),
                             payload, req.dynamic_factor)
    return RunLoad(float(u[j, k]), int(j), int(k), float(rest[j, 1]), payload)


def run_structure(spec: BoomSpec, q: np.ndarray, r: np.ndarray,
                  z: np.ndarray) -> dict[str, tuple[float, int]]:
    """Per structure link: the largest root bending utilisation σ·SF/f_y along a run inside
    the chart's envelope with the payload :func:`run_load` carries (static, ×dynamic factor),
    and its row; empty without structure data or outside the envelope."""
    req = spec.requirements
    inside = chart_envelope(spec, r, z)
    if req is None or req.structure is None or spec.lift is None or not np.any(inside):
        return {}
    payload = float(np.min(rated_along(spec, r[inside])))
    out = {}
    for link in req.structure.sections:
        m0, b = root_moments(spec, link, req.dynamic_factor, q[:, 1], q[:, 2], q[:, 3])
        u = np.where(inside, np.abs(m0 + b * payload) / structure_allowed(spec, link), -np.inf)
        k = int(np.argmax(u))
        out[link] = (float(u[k]), k)
    return out


# ------------------------------------------------------------------ figures for a sweep

def payload_column(reach: float) -> str:
    """The sweep column of what the crane lifts at a chart reach [m]: ``payload_7_5m``."""
    return "payload_" + f"{reach:g}".replace(".", "_").replace("-", "m") + "m"


#: The data-sheet figures every sweep row has (NaN where the spec lacks their data).
DATASHEET_COLUMNS: tuple[str, ...] = ("gross_moment_t_m", "stability_ratio", "pressure_margin",
                                      "stroke_ratio", "stroke_needed_m")


def datasheet_columns(spec: BoomSpec) -> tuple[str, ...]:
    """The payload columns of the spec's chart reaches, then :data:`DATASHEET_COLUMNS`."""
    req = spec.requirements
    reaches = sorted({p.reach for p in req.load_chart}) if req is not None else []
    return (*(payload_column(r) for r in reaches), *DATASHEET_COLUMNS)


def datasheet_figures(spec: BoomSpec, runs: Sequence[np.ndarray]) -> dict[str, float]:
    """A variant's data-sheet figures: what it lifts at each chart reach [kg] (every limit,
    the smallest over points sharing a reach), the largest gross lifting moment at the chart
    points [t·m], the least stability ratio with the rated loads, 1 − the largest actuator
    utilisation along ``runs`` (simulation series, :func:`run_load`), the largest stroke
    figure and the longest stroke a cylinder needs [m]."""
    out = dict.fromkeys(datasheet_columns(spec), math.nan)
    if spec.lift is None:
        return out
    checks = check_chart(spec)
    for c in checks:
        key = payload_column(c.point.reach)
        out[key] = c.lifted if math.isnan(out[key]) else min(out[key], c.lifted)
    if checks:
        out["gross_moment_t_m"] = max((c.lifted + spec.lift.tool_mass) * c.point.reach / 1e3
                                      for c in checks if math.isfinite(c.lifted))
        ratios = [c.stability_ratio for c in checks if c.stability_ratio is not None]
        if ratios:
            out["stability_ratio"] = min(ratios)
    loads = [run_load(spec, s[:, 0], s[:, 2:6], s[:, 11], s[:, 12]) for s in runs]
    used = [load.use for load in loads if load is not None]
    if used:
        out["pressure_margin"] = 1.0 - max(used)
    strokes = stroke_checks(spec)
    if strokes:
        out["stroke_ratio"] = max(s.value for s in strokes)
        out["stroke_needed_m"] = max(s.stroke_needed for s in strokes)
    return out
