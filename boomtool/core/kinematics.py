"""Forward and inverse kinematics, Jacobians and workspace of the knuckle boom: the one home.

Convention (paper eqs. 10-15, generalised to real cranes' offsets; derived in docs/control.md):
q = (θ1, θ2, d3). In the arm's r-z plane a link at direction φ (from the vertical) has
u(φ) = (sin φ, cos φ) along it and n(φ) = (−cos φ, sin φ) normal to it. With a = pivot_offset,
e1 = jib_joint_offset, L = d2 + d3 + tool_along and h = extension_offset + tool_normal:

    b = d1 u(θ1) + e1 n(θ1)                 (pivot → jib joint)
    w = L u(θ1 + θ2) + h n(θ1 + θ2)         (jib joint → tip)
    (r, z) = (a, d0) + b + w

so with all offsets 0, r = d1 sin θ1 + L sin(θ1 + θ2), z = d0 + d1 cos θ1 + L cos(θ1 + θ2).
In 3-D the arm's plane is ``lateral_offset`` (ℓ) beside the slewing axis, on the side the tip
moves to as θ0 grows: (x, y) = R(θ0)·(r, ℓ).

Vectorised functions broadcast over arrays of configurations or points; the ``*_scalar``
functions are the same formulas in ``math`` for the 1 kHz control step. Angles in rad, lengths
in m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from boomtool.core.spec import Geometry, JointSpec

ArrayLike = np.ndarray | float


def arm_vectors_scalar(geometry: Geometry, theta_boom: float, theta_jib: float,
                       d3: float) -> tuple[float, float, float, float, float, float, float]:
    """(b_r, b_z, w_r, w_z, sin φ2, cos φ2, L) at one configuration [m, 1]: b pivot → jib
    joint, w jib joint → tip, φ2 = θ1 + θ2 the jib's direction, L = d2 + d3 + tool_along."""
    _, _, s12, c12, br, bz, wr, wz, reach = arm_scalar(geometry, theta_boom, theta_jib, d3)
    return br, bz, wr, wz, s12, c12, reach


def arm_scalar(geometry: Geometry, theta_boom: float, theta_jib: float, d3: float
               ) -> tuple[float, float, float, float, float, float, float, float, float]:
    """(sin θ1, cos θ1, sin φ2, cos φ2, b_r, b_z, w_r, w_z, L) at one configuration [1, m]:
    what :func:`arm_vectors_scalar` gives and the boom's trigonometry, for the control step
    (the tip is (a + b_r + w_r, d0 + b_z + w_z), as :func:`tip_scalar`)."""
    s1, c1 = math.sin(theta_boom), math.cos(theta_boom)
    t12 = theta_boom + theta_jib
    s12, c12 = math.sin(t12), math.cos(t12)
    d1, e1 = geometry.boom_length, geometry.jib_joint_offset
    reach = geometry.jib_length + d3 + geometry.tool_along
    h = geometry.extension_offset + geometry.tool_normal
    return (s1, c1, s12, c12, d1 * s1 - e1 * c1, d1 * c1 + e1 * s1, reach * s12 - h * c12,
            reach * c12 + h * s12, reach)


def tip_scalar(geometry: Geometry, theta_boom: float, theta_jib: float,
               d3: float) -> tuple[float, float]:
    """Tip (r, z) [m] in the arm's plane at one configuration: (a, d0) + b + w, written out
    (this runs in every control step)."""
    s1, c1 = math.sin(theta_boom), math.cos(theta_boom)
    t12 = theta_boom + theta_jib
    s12, c12 = math.sin(t12), math.cos(t12)
    d1, e1 = geometry.boom_length, geometry.jib_joint_offset
    reach = geometry.jib_length + d3 + geometry.tool_along
    h = geometry.extension_offset + geometry.tool_normal
    return (geometry.pivot_offset + (d1 * s1 - e1 * c1) + (reach * s12 - h * c12),
            geometry.column_height + (d1 * c1 + e1 * s1) + (reach * c12 + h * s12))


def jacobian_rows_scalar(geometry: Geometry, theta_boom: float, theta_jib: float,
                         d3: float) -> tuple[tuple[float, float, float],
                                             tuple[float, float, float]]:
    """∂(r, z)/∂(θ1, θ2, d3) at one configuration as two rows: ∂/∂θ1 turns b + w, ∂/∂θ2
    turns w (a vector v turned by dφ changes by (v_z, −v_r) dφ), ∂/∂d3 = u(φ2)."""
    br, bz, wr, wz, s12, c12, _ = arm_vectors_scalar(geometry, theta_boom, theta_jib, d3)
    return ((bz + wz, wz, s12), (-br - wr, -wr, c12))


def world_scalar(geometry: Geometry, theta_slew: float, r: float) -> tuple[float, float]:
    """(x, y) [m] of an arm-plane point at radius r when slewed to θ0: R(θ0)·(r, ℓ)."""
    s0, c0 = math.sin(theta_slew), math.cos(theta_slew)
    w = geometry.lateral_offset
    return r * c0 - w * s0, r * s0 + w * c0


def horizontal_radius(geometry: Geometry, r: float) -> float:
    """The tip's horizontal distance from the slewing axis [m]: √(r² + ℓ²) (r itself for ℓ = 0)."""
    w = geometry.lateral_offset
    return r if w == 0.0 else math.hypot(r, w)


def arm_vectors(geometry: Geometry, theta_boom: ArrayLike, theta_jib: ArrayLike,
                 d3: ArrayLike) -> tuple[np.ndarray, ...]:
    """Vectorised :func:`arm_vectors_scalar`: (b_r, b_z, w_r, w_z, sin φ2, cos φ2, L), inputs
    broadcast."""
    t1 = np.asarray(theta_boom, dtype=float)
    t12 = t1 + np.asarray(theta_jib, dtype=float)
    reach = geometry.jib_length + np.asarray(d3, dtype=float) + geometry.tool_along
    t1, t12, reach = np.broadcast_arrays(t1, t12, reach)
    s1, c1, s12, c12 = np.sin(t1), np.cos(t1), np.sin(t12), np.cos(t12)
    d1, e1 = geometry.boom_length, geometry.jib_joint_offset
    h = geometry.extension_offset + geometry.tool_normal
    return (d1 * s1 - e1 * c1, d1 * c1 + e1 * s1, reach * s12 - h * c12, reach * c12 + h * s12,
            s12, c12, reach)


def elbow_angle(geometry: Geometry, theta_jib: ArrayLike, d3: ArrayLike) -> np.ndarray:
    """The effective elbow ψ2 = θ2 + β1 − β2 [rad] between b (pivot → jib joint) and w (jib
    joint → tip): ψ2 = θ2 without offsets; P is singular where sin ψ2 = 0. Inputs broadcast."""
    along = geometry.jib_length + np.asarray(d3, dtype=float) + geometry.tool_along
    beta1 = math.atan2(geometry.jib_joint_offset, geometry.boom_length)
    beta2 = np.arctan2(geometry.extension_offset + geometry.tool_normal, along)
    psi2: np.ndarray = np.asarray(theta_jib, dtype=float) + beta1 - beta2
    return psi2


def forward_planar(
    geometry: Geometry, theta_boom: ArrayLike, theta_jib: ArrayLike, d3: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Tip radius r and height z [m] in the arm's plane; inputs broadcast, outputs their shape."""
    br, bz, wr, wz, _, _, _ = arm_vectors(geometry, theta_boom, theta_jib, d3)
    return geometry.pivot_offset + br + wr, geometry.column_height + bz + wz


def joint_points(geometry: Geometry, theta_boom: float, theta_jib: float,
                 d3: float) -> dict[str, tuple[float, float]]:
    """(r, z) [m] of the pivot, the jib joint, the extension's root (d3 = 0) and end, and the
    tip, at one configuration (for drawings)."""
    br, bz, wr, wz, s12, c12, _ = arm_vectors_scalar(geometry, theta_boom, theta_jib, d3)
    pivot = (geometry.pivot_offset, geometry.column_height)
    knuckle = (pivot[0] + br, pivot[1] + bz)
    e2 = geometry.extension_offset
    n2 = (-c12, s12)

    def on_jib(along: float, normal: float) -> tuple[float, float]:
        return (knuckle[0] + along * s12 + normal * n2[0],
                knuckle[1] + along * c12 + normal * n2[1])

    return {"pivot": pivot, "jib_joint": knuckle,
            "extension_root": on_jib(geometry.jib_length, e2),
            "extension_end": on_jib(geometry.jib_length + d3, e2),
            "tip": (knuckle[0] + wr, knuckle[1] + wz)}


def jib_point_height_gradient(geometry: Geometry, theta_boom: ArrayLike, theta_jib_abs: ArrayLike,
                              along: ArrayLike, normal: float = 0.0
                              ) -> tuple[np.ndarray, np.ndarray]:
    """∂z/∂θ1 and ∂z/∂θ2 [m/rad] of a point fixed in the jib's frame at ``along`` the jib's u
    and ``normal`` its n from the jib joint (z = d0 + d1 c1 + e1 s1 + along c12 + normal s12);
    theta_jib_abs = θ1 + θ2; inputs broadcast. For a point that slides with the extension,
    ∂z/∂d3 = cos(θ1 + θ2)."""
    t1 = np.asarray(theta_boom, dtype=float)
    t12 = np.asarray(theta_jib_abs, dtype=float)
    s12, c12 = np.sin(t12), np.cos(t12)
    jib = -np.asarray(along, dtype=float) * s12 + normal * c12
    boom = -geometry.boom_length * np.sin(t1) + geometry.jib_joint_offset * np.cos(t1)
    return boom + jib, np.broadcast_to(jib, np.broadcast_shapes(jib.shape, boom.shape))


def forward_3d(
    geometry: Geometry,
    theta_slew: ArrayLike,
    theta_boom: ArrayLike,
    theta_jib: ArrayLike,
    d3: ArrayLike,
) -> np.ndarray:
    """Tip position (x, y, z) [m], shape (..., 3); (x, y) = R(θ0)·(r, ℓ)."""
    r, z = forward_planar(geometry, theta_boom, theta_jib, d3)
    r, z, theta_slew = np.broadcast_arrays(r, z, np.asarray(theta_slew, dtype=float))
    x, y = world_xy(geometry, theta_slew, r)
    return np.stack([x, y, z], axis=-1)


def world_xy(geometry: Geometry, theta_slew: ArrayLike, r: ArrayLike) -> tuple[np.ndarray,
                                                                              np.ndarray]:
    """Vectorised :func:`world_scalar`: (x, y) = R(θ0)·(r, ℓ) [m], inputs broadcast."""
    theta_slew, r = np.broadcast_arrays(np.asarray(theta_slew, dtype=float),
                                        np.asarray(r, dtype=float))
    c0, s0 = np.cos(theta_slew), np.sin(theta_slew)
    w = geometry.lateral_offset
    return r * c0 - w * s0, r * s0 + w * c0


def planar_from_world(geometry: Geometry, x: ArrayLike, y: ArrayLike) -> tuple[np.ndarray,
                                                                               np.ndarray]:
    """Inverse of the slew: (r, θ0) with R(θ0)·(r, ℓ) = (x, y); r = √(x² + y² − ℓ²) ≥ 0 (NaN
    inside the circle of radius |ℓ|), θ0 = atan2(y, x) − atan2(ℓ, r) [m, rad]."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    w = geometry.lateral_offset
    if w == 0.0:
        return np.hypot(x, y), np.arctan2(y, x)
    with np.errstate(invalid="ignore"):
        r = np.sqrt(x * x + y * y - w * w)
    return r, np.arctan2(y, x) - np.arctan2(w, r)


def jacobian_planar(
    geometry: Geometry, theta_boom: ArrayLike, theta_jib: ArrayLike, d3: ArrayLike
) -> np.ndarray:
    """∂(r, z)/∂(θ1, θ2, d3) (eq. 15 with offsets, see :func:`jacobian_rows_scalar`),
    shape (..., 2, 3)."""
    br, bz, wr, wz, s12, c12, _ = arm_vectors(geometry, theta_boom, theta_jib, d3)
    jac = np.empty((*br.shape, 2, 3))
    jac[..., 0, 0] = bz + wz
    jac[..., 0, 1] = wz
    jac[..., 0, 2] = s12
    jac[..., 1, 0] = -br - wr
    jac[..., 1, 1] = -wr
    jac[..., 1, 2] = c12
    return jac


def jacobian_3d(
    geometry: Geometry,
    theta_slew: ArrayLike,
    theta_boom: ArrayLike,
    theta_jib: ArrayLike,
    d3: ArrayLike,
) -> np.ndarray:
    """∂(x, y, z)/∂(θ0, θ1, θ2, d3), shape (..., 3, 4); ∂(x, y)/∂θ0 = (−y, x)."""
    r, _ = forward_planar(geometry, theta_boom, theta_jib, d3)
    jp = jacobian_planar(geometry, theta_boom, theta_jib, d3)
    theta_slew = np.asarray(theta_slew, dtype=float)
    shape = np.broadcast_shapes(r.shape, theta_slew.shape)
    r = np.broadcast_to(r, shape)
    c0 = np.broadcast_to(np.cos(theta_slew), shape)
    s0 = np.broadcast_to(np.sin(theta_slew), shape)
    jp = np.broadcast_to(jp, (*shape, 2, 3))
    w = geometry.lateral_offset
    jac = np.zeros((*shape, 3, 4))
    jac[..., 0, 0] = -r * s0 - w * c0
    jac[..., 1, 0] = r * c0 - w * s0
    jac[..., 0, 1:] = c0[..., None] * jp[..., 0, :]
    jac[..., 1, 1:] = s0[..., None] * jp[..., 0, :]
    jac[..., 2, 1:] = jp[..., 1, :]
    return jac


@dataclass(frozen=True)
class InverseResult:
    """Result of :func:`inverse_planar`: joint angles [rad] and a mask of valid points.

    Where ``reachable`` is False the angles are NaN. ``within_limits`` is True where the angles
    also respect the given joint limits (all True when no limits were given).
    """

    theta_boom: np.ndarray
    theta_jib: np.ndarray
    reachable: np.ndarray
    within_limits: np.ndarray

    @property
    def valid(self) -> np.ndarray:
        valid: np.ndarray = self.reachable & self.within_limits
        return valid


def inverse_planar(
    geometry: Geometry,
    r: ArrayLike,
    z: ArrayLike,
    d3: ArrayLike,
    boom: JointSpec | None = None,
    jib: JointSpec | None = None,
) -> InverseResult:
    """Angles (θ1, θ2) that put the tip at (r, z) with extension d3, knuckle-up branch.

    The knuckle-up branch (jib folding down from the boom tip, effective elbow ψ2 = θ2 + β1 − β2
    ∈ [0, π]; ψ2 = θ2 without offsets; docs/control.md) is the only one inside the jib limits of
    a knuckle boom. Points out of reach get NaN and ``reachable`` False; with joint
    specs given, ``within_limits`` tells which solutions respect their position limits.
    """
    r, z, d3 = np.broadcast_arrays(
        np.asarray(r, dtype=float), np.asarray(z, dtype=float), np.asarray(d3, dtype=float)
    )
    # the two effective links: pivot → jib joint (length D1, β1 behind θ1) and jib joint → tip
    # (length R, β2 behind θ1 + θ2); the elbow ψ2 = θ2 + β1 − β2 of the knuckle-up branch ∈ [0, π]
    e1 = geometry.jib_joint_offset
    h = geometry.extension_offset + geometry.tool_normal
    d1 = float(np.hypot(geometry.boom_length, e1))
    along = geometry.jib_length + d3 + geometry.tool_along
    reach = np.hypot(along, h)
    beta1 = math.atan2(e1, geometry.boom_length)
    beta2 = np.arctan2(h, along)
    dr = r - geometry.pivot_offset
    dz = z - geometry.column_height
    dist_sq = dr * dr + dz * dz
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_jib = (dist_sq - d1 * d1 - reach * reach) / (2.0 * d1 * reach)
    reachable = np.isfinite(cos_jib) & (np.abs(cos_jib) <= 1.0 + 1e-12) & (along > 0)
    cos_jib = np.clip(np.where(reachable, cos_jib, np.nan), -1.0, 1.0)
    elbow = np.arccos(cos_jib)
    heading = np.arctan2(dr, dz)
    theta_boom = heading - np.arctan2(reach * np.sin(elbow), d1 + reach * cos_jib) + beta1
    theta_jib = elbow - beta1 + beta2
    theta_boom = np.mod(theta_boom + np.pi, 2.0 * np.pi) - np.pi  # into [-π, π)
    theta_boom = np.where(reachable, theta_boom, np.nan)
    within = np.ones_like(reachable)
    tol = 1e-9
    if boom is not None:
        within &= (theta_boom >= boom.lower - tol) & (theta_boom <= boom.upper + tol)
    if jib is not None:
        within &= (theta_jib >= jib.lower - tol) & (theta_jib <= jib.upper + tol)
    within &= reachable
    return InverseResult(theta_boom, theta_jib, reachable, within)


def reachable_mask(
    geometry: Geometry,
    joints: dict[str, JointSpec],
    r: ArrayLike,
    z: ArrayLike,
    n_d3: int = 21,
) -> np.ndarray:
    """True where some extension d3 in its limits reaches (r, z) within all joint limits.

    Tests ``n_d3`` evenly spaced extensions; shape of broadcast(r, z).
    """
    ext = joints["extension"]
    d3_values = np.linspace(ext.lower, ext.upper, n_d3)
    r = np.asarray(r, dtype=float)[..., None]
    z = np.asarray(z, dtype=float)[..., None]
    sol = inverse_planar(geometry, r, z, d3_values, joints["boom"], joints["jib"])
    reached: np.ndarray = np.any(sol.valid, axis=-1)
    return reached


@dataclass(frozen=True)
class WorkspaceEnvelope:
    """Sampled outline of the reachable (r, z) set: the images of the joint box's faces.

    points: shape (n, 2) [m] of (r, z) on the box boundary images; r_max, z_min, z_max [m];
    lateral: the arm plane's offset ℓ from the slewing axis [m].
    """

    points: np.ndarray
    r_min: float
    r_max: float
    z_min: float
    z_max: float
    lateral: float = 0.0

    @property
    def reach(self) -> float:
        """Largest horizontal distance of the tip from the slewing axis, √(r_max² + ℓ²) [m]."""
        return float(np.hypot(self.r_max, self.lateral))


def workspace_envelope(
    geometry: Geometry, joints: dict[str, JointSpec], n: int = 121
) -> WorkspaceEnvelope:
    """Sample the images of the faces of the joint-limit box (θ1, θ2, d3) in the r-z plane.

    The outer boundary of the workspace lies on these images (the planar map has no interior
    singularity when the jib limits exclude θ2 = 0 and π), so their extremes are the reach and
    height range.
    """
    boom, jib, ext = joints["boom"], joints["jib"], joints["extension"]
    t1 = np.linspace(boom.lower, boom.upper, n)
    t2 = np.linspace(jib.lower, jib.upper, n)
    d3 = np.linspace(ext.lower, ext.upper, max(3, n // 4))
    faces = []
    for d_end in (ext.lower, ext.upper):
        a, b = np.meshgrid(t1, t2, indexing="ij")
        faces.append(forward_planar(geometry, a, b, d_end))
    for t in (boom.lower, boom.upper):
        b, d = np.meshgrid(t2, d3, indexing="ij")
        faces.append(forward_planar(geometry, t, b, d))
    for t in (jib.lower, jib.upper):
        a, d = np.meshgrid(t1, d3, indexing="ij")
        faces.append(forward_planar(geometry, a, t, d))
    points = np.concatenate(
        [np.stack([fr.ravel(), fz.ravel()], axis=-1) for fr, fz in faces], axis=0
    )
    return WorkspaceEnvelope(
        points=points,
        r_min=float(points[:, 0].min()),
        r_max=float(points[:, 0].max()),
        z_min=float(points[:, 1].min()),
        z_max=float(points[:, 1].max()),
        lateral=geometry.lateral_offset,
    )
