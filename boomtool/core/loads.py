"""The boom's masses as points, and the actuator efforts they need: static and with inertia.

Point masses in the arm's r-z plane (the model of :mod:`boomtool.core.lift`): the boom at
``com`` along its line from the pivot, the jib at ``com`` along its line from the jib joint, the
extension at ``com + d3`` along the jib and ``extension_offset`` along its normal n, and the
hoisted load (tool and payload) at the tip. For a point p(q) the partial derivatives are the
turns of the arm: a vector v in the plane turned by dφ changes by (v_z, −v_r) dφ, so
∂p/∂θ1 = turn(p − pivot) for every point; ∂p/∂θ2 = turn(p − jib joint) for points on the jib
(0 on the boom); ∂p/∂d3 = u(θ1 + θ2) for points that slide out with the extension.

The actuators hold the generalised force τ_j = Σ_k m_k (a_k + g e_z) · ∂p_k/∂q_j [N·m, N]
(d'Alembert: gravity plus the points' accelerations a_k; without accelerations it is
:func:`boomtool.core.lift.gravity_torque`, which a test checks). In 3-D a planar joint moves a
point along (∂r/∂q cos θ0, ∂r/∂q sin θ0, ∂z/∂q).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from boomtool.core.hydraulics import CylinderGeometry
from boomtool.core.kinematics import arm_scalar, arm_vectors
from boomtool.core.lift import actuator_torque_range
from boomtool.core.spec import BoomSpec, Cylinder, Geometry, LiftSpec

#: The point masses in :func:`mass_points`'s order; ``load`` is the hoisted load at the tip.
POINTS: tuple[str, ...] = ("boom", "jib", "extension", "load")


@dataclass(frozen=True)
class MassPoint:
    """One point mass: mass [kg] (for ``load``: 1, per kg), position (r, z) [m] and the
    Jacobian rows ∂r/∂q, ∂z/∂q, each shape (3, ...) over (θ1, θ2, d3)."""

    name: str
    mass: float
    r: np.ndarray
    z: np.ndarray
    dr: np.ndarray
    dz: np.ndarray


def _turn(vr: np.ndarray, vz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return vz, -vr


def mass_points(geometry: Geometry, lift: LiftSpec, theta_boom: np.ndarray,
                theta_jib: np.ndarray, d3: np.ndarray) -> tuple[MassPoint, ...]:
    """The point masses of :data:`POINTS` at configurations (θ1, θ2, d3) [rad, rad, m]
    (broadcast); a link without mass data has mass 0 (its position is still given)."""
    t1 = np.asarray(theta_boom, dtype=float)
    t12 = t1 + np.asarray(theta_jib, dtype=float)
    d3 = np.asarray(d3, dtype=float)
    t1, t12, d3 = np.broadcast_arrays(t1, t12, d3)
    br, bz, wr, wz, s12, c12, _ = arm_vectors(geometry, t1, t12 - t1, d3)
    pr, pz = geometry.pivot_offset, geometry.column_height
    kr, kz = pr + br, pz + bz  # the jib joint
    zero = np.zeros_like(t1)

    def link(name: str) -> tuple[float, float]:
        data = lift.links.get(name)
        return (0.0, 0.0) if data is None else (data.mass, data.com)

    out = []
    m, c = link("boom")
    r, z = pr + c * np.sin(t1), pz + c * np.cos(t1)
    tr, tz = _turn(r - pr, z - pz)
    out.append(MassPoint("boom", m, r, z, np.stack([tr, zero, zero]),
                         np.stack([tz, zero, zero])))
    h = geometry.extension_offset
    for name, along, normal, slides in (("jib", link("jib")[1], 0.0, False),
                                        ("extension", link("extension")[1] + d3, h, True),
                                        ("load", None, None, True)):
        if name == "load":
            r, z = kr + wr, kz + wz
        else:
            r = kr + along * s12 - normal * c12
            z = kz + along * c12 + normal * s12
        t1r, t1z = _turn(r - pr, z - pz)
        t2r, t2z = _turn(r - kr, z - kz)
        sr, sz = (s12, c12) if slides else (zero, zero)
        mass = 1.0 if name == "load" else link(name)[0]
        out.append(MassPoint(name, mass, r, z, np.stack([t1r, t2r, sr]),
                             np.stack([t1z, t2z, sz])))
    return tuple(out)


def static_effort(points: tuple[MassPoint, ...], gravity: float,
                  load_mass: np.ndarray | float) -> np.ndarray:
    """Actuator effort [N·m, N] that holds the points at rest, shape (3, ...): g Σ m ∂z/∂q,
    with ``load_mass`` [kg] (broadcast) at the load point."""
    total = 0.0
    for p in points:
        m = load_mass if p.name == "load" else p.mass
        total = total + gravity * np.asarray(m) * p.dz
    return np.asarray(total)


#: Accelerations are averaged over this window [s]: the oil's compliance spreads a speed step
#: (the ideal plant's, or a late control task's) over at least this long.
ACCEL_WINDOW_S = 0.05


def smoothed_accel(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """d²x/dt² [unit/s²] of samples x at times t (shape (n,)): the speed (``numpy.gradient``)
    differenced over ``ACCEL_WINDOW_S`` centred on each sample (one-sided at the ends)."""
    n = len(t)
    if n < 3:
        return np.zeros_like(x)
    v = np.gradient(x, t)
    half = np.searchsorted(t, t + ACCEL_WINDOW_S / 2.0) - np.arange(n)
    w = max(1, int(np.median(half)))
    hi = np.minimum(np.arange(n) + w, n - 1)
    lo = np.maximum(np.arange(n) - w, 0)
    accel: np.ndarray = (v[hi] - v[lo]) / (t[hi] - t[lo])
    return accel


def effort_along(geometry: Geometry, lift: LiftSpec, t: np.ndarray, q: np.ndarray,
                 load_mass: float, load_factor: float = 1.0) -> np.ndarray:
    """Actuator effort [N·m, N] along a motion, static plus inertial, shape (3, n).

    t: times [s], shape (n,) (increasing); q: joint positions (θ0, θ1, θ2, d3), shape (n, 4).
    The points' accelerations come from their 3-D positions (:func:`smoothed_accel`). The
    hoisted load (``load_mass`` [kg] with the
    tool) counts ``load_factor`` times (the dynamic factor), its weight and its inertia."""
    slew, t1, t2, d3 = (q[:, i] for i in range(4))
    points = mass_points(geometry, lift, t1, t2, d3)
    c0, s0 = np.cos(slew), np.sin(slew)
    lateral = geometry.lateral_offset
    g = lift.gravity
    tau = np.zeros((3, len(t)))
    for p in points:
        m = (load_mass + lift.tool_mass) * load_factor if p.name == "load" else p.mass
        if m == 0.0:
            continue
        x = p.r * c0 - lateral * s0
        y = p.r * s0 + lateral * c0
        acc = [smoothed_accel(t, v) for v in (x, y, p.z)]
        # (a + g e_z) · ∂p/∂q_j with ∂p/∂q_j = (∂r/∂q c0, ∂r/∂q s0, ∂z/∂q)
        horizontal = acc[0] * c0 + acc[1] * s0
        tau += m * (horizontal * p.dr + (acc[2] + g) * p.dz)
    return tau


def utilisation_along(spec: BoomSpec, t: np.ndarray, q: np.ndarray, load_mass: float,
                      load_factor: float = 1.0) -> np.ndarray:
    """How hard the boom, jib and extension actuators work along a motion, shape (3, n) [1]:
    a cylinder's pressure on the side that holds / its relief pressure (piston side when the
    effort pushes, annulus when it pulls), a torque curve's torque / its limit that way, the
    extension's force / its holding force. 1 = at relief. t, q, load_mass, load_factor as
    :func:`effort_along`."""
    assert spec.lift is not None
    lift = spec.lift
    tau = effort_along(spec.geometry, lift, t, q, load_mass, load_factor)
    out = np.empty_like(tau)
    for j, joint in enumerate(("boom", "jib")):
        act = lift.actuators.get(joint)
        theta = q[:, j + 1]
        if isinstance(act, Cylinder):
            geo = CylinderGeometry.of(act)
            _, lever = geo.length_lever(theta)
            with np.errstate(divide="ignore", invalid="ignore"):
                force = tau[j] / lever
            pressure = np.where(force >= 0.0, force / geo.piston, -force / geo.annulus)
            out[j] = pressure / act.relief_pressure
        elif act is None:
            out[j] = 0.0
        else:
            pos, neg = actuator_torque_range(act, theta)
            with np.errstate(divide="ignore", invalid="ignore"):
                out[j] = np.where(tau[j] >= 0.0, tau[j] / pos, -tau[j] / neg)
    out[2] = np.abs(tau[2]) / lift.extension_force
    return out


class LoadHolding:
    """The actuators against a payload in the simulator's plant: a joint whose load needs more
    than its actuator gives at relief cannot move against the load (its load-holding valve
    keeps it where it is, or lets it down under control), so the plant stops it in that
    direction. Static, with the payload [kg] at the tip besides the lift section's tool. Runs
    every plant step: scalar math on constants read once (:meth:`efforts` is
    :func:`boomtool.core.lift.gravity_torque` plus the payload's arm, written out)."""

    def __init__(self, spec: BoomSpec, payload: float):
        lift = spec.lift
        assert lift is not None
        self.geometry = spec.geometry
        self.payload = payload
        g = lift.gravity

        def link(name: str) -> tuple[float, float]:
            data = lift.links.get(name)
            return (0.0, 0.0) if data is None else (g * data.mass, data.com)

        self.boom, self.jib, self.ext = link("boom"), link("jib"), link("extension")
        self.load = g * (lift.tool_mass + payload)
        self.actuators = tuple(lift.actuators.get(j) for j in ("boom", "jib"))
        self.cylinders = tuple(CylinderGeometry.of(a) if isinstance(a, Cylinder) else None
                               for a in self.actuators)
        self.extension_force = lift.extension_force

    @classmethod
    def of(cls, spec: BoomSpec) -> LoadHolding | None:
        """The spec's hanging load (its mass less the lift section's tool), or None without
        one or without lift data."""
        if spec.hanging_load is None or spec.lift is None:
            return None
        return cls(spec, max(spec.hanging_load.mass - spec.lift.tool_mass, 0.0))

    def efforts(self, q: Sequence[float]) -> tuple[float, float, float]:
        """The effort [N·m, N, N] the boom, jib and extension actuators must give to hold the
        boom, its masses and the load at rest at positions q (slew, boom, jib, extension)."""
        geo = self.geometry
        s1, c1, s12, c12, br, _, wr, _, _ = arm_scalar(geo, q[1], q[2], q[3])
        boom_turn = -geo.boom_length * s1 + geo.jib_joint_offset * c1
        jib_turn = -self.jib[1] * s12
        ext_turn = -(self.ext[1] + q[3]) * s12 + geo.extension_offset * c12
        t0 = (self.boom[0] * (-self.boom[1] * s1) + self.jib[0] * (boom_turn + jib_turn)
              + self.ext[0] * (boom_turn + ext_turn) + self.load * (-(br + wr)))
        t1 = self.jib[0] * jib_turn + self.ext[0] * ext_turn + self.load * (-wr)
        t2 = (self.ext[0] + self.load) * c12
        return t0, t1, t2

    def blocked(self, q: Sequence[float]) -> tuple[int, int, int, int]:
        """Per joint (slew, boom, jib, extension): +1 where it cannot move in its positive
        direction, −1 negative, 0 free, at positions q."""
        tau = self.efforts(q)
        out = [0, 0, 0, 0]
        for j in (0, 1):
            act, cyl = self.actuators[j], self.cylinders[j]
            if act is None:
                continue
            if cyl is not None and isinstance(act, Cylinder):
                _, lever = cyl.length_lever(float(q[j + 1]))
                push = act.relief_pressure * cyl.piston
                pull = act.relief_pressure * cyl.annulus
                pos, neg = (push * lever, pull * lever) if lever >= 0.0 else (
                    -pull * lever, -push * lever)
            else:
                ranges = actuator_torque_range(act, np.asarray(q[j + 1], dtype=float))
                pos, neg = float(ranges[0]), float(ranges[1])
            out[j + 1] = 1 if tau[j] > pos else (-1 if tau[j] < -neg else 0)
        force = self.extension_force
        out[3] = 1 if tau[2] > force else (-1 if tau[2] < -force else 0)
        return out[0], out[1], out[2], out[3]
