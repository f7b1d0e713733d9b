"""The redundancy law: the particular solution p (J p = I, third row the schedule's gradient)
and the null vector n, with and without offsets; the joystick shaping and the Cartesian mode.

Part of :mod:`boomtool.core.control` (see its docstring for the law).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from boomtool.core.control.constants import SINGULAR_SIN
from boomtool.core.kinematics import arm_scalar, jacobian_rows_scalar

if TYPE_CHECKING:
    from boomtool.core.control.controller import Controller


def jacobian_rows(ctrl: Controller, q: tuple[float, ...]
                  ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The planar Jacobian (eq. 15, with offsets) as two rows in (θ1, θ2, d3) order."""
    return jacobian_rows_scalar(ctrl.geometry, q[1], q[2], q[3])


def planar_law(ctrl: Controller, q: tuple[float, ...], r_dot: float, z_dot: float,
               f: float, g: float) -> tuple[tuple[float, float, float],
                                             tuple[float, float, float], float, bool]:
    """The particular solution p = P·(ṙ, ż) (eqs. 20-27), the unit null vector n of J, and
    n's third component; plus the singular flag. p, n in (θ1, θ2, d3) order.

    P is defined by J P = I and its third row (f, g) (derived in docs/control.md): with J₁₂
    J's first two columns and j3 its third, P's first two rows are J₁₂⁻¹ (I − j3 (f, g)).
    Without offsets (det J₁₂ = −d1·L·s2):
    p11 = (s12 − f)/(d1 s2), p12 = (c12 − g)/(d1 s2),
    p21 = [f (d1 c2 + L) − d1 s1 − L s12]/(d1 L s2),
    p22 = [g (d1 c2 + L) − d1 c1 − L c12]/(d1 L s2),
    p31 = f, p32 = g; with offsets see :func:`_planar_law_offsets`.
    """
    return _planar_law(ctrl, q, arm_scalar(ctrl.geometry, q[1], q[2], q[3]), r_dot, z_dot, f, g)


def _planar_law(ctrl: Controller, q: tuple[float, ...], arm: tuple[float, ...], r_dot: float,
                z_dot: float, f: float, g: float) -> tuple[tuple[float, float, float],
                                                          tuple[float, float, float], float,
                                                          bool]:
    """:func:`planar_law` with the arm's :func:`boomtool.core.kinematics.arm_scalar` at q."""
    if ctrl.has_offsets:
        return _planar_law_offsets(ctrl, q, r_dot, z_dot, f, g, arm)
    t2 = q[2]
    d1 = ctrl.boom_length
    reach = ctrl.jib_length + q[3]
    s1, c1, s12, c12 = arm[0], arm[1], arm[2], arm[3]
    s2, c2 = math.sin(t2), math.cos(t2)
    singular = abs(s2) < SINGULAR_SIN
    if singular:
        s2 = SINGULAR_SIN if s2 >= 0.0 else -SINGULAR_SIN
    den = d1 * s2
    k = d1 * c2 + reach
    p1 = ((s12 - f) * r_dot + (c12 - g) * z_dot) / den
    p2 = ((f * k - d1 * s1 - reach * s12) * r_dot
          + (g * k - d1 * c1 - reach * c12) * z_dot) / (den * reach)
    p3 = f * r_dot + g * z_dot
    # n = row1 × row2 of J, which simplifies to (L, −(d1 c2 + L), −d1 L s2)
    n1, n2, n3 = reach, -k, -d1 * reach * s2
    norm = math.sqrt(n1 * n1 + n2 * n2 + n3 * n3)
    m3 = n3 / norm
    return (p1, p2, p3), (n1 / norm, n2 / norm, m3), m3, singular


def _planar_law_offsets(ctrl: Controller, q: tuple[float, ...], r_dot: float, z_dot: float,
                        f: float, g: float, arm: tuple[float, ...] | None = None
                        ) -> tuple[tuple[float, float, float], tuple[float, float, float],
                                   float, bool]:
    """:func:`planar_law` for a geometry with offsets. With b (pivot → jib joint), w (jib joint
    → tip), u2 the jib's direction and L = w·u2 (kinematics module doc):
    Δ = det J₁₂ = b_r w_z − b_z w_r = −|b| |w| sin ψ2 (ψ2 the effective elbow), k = (b + w)·u2,
    p1 = [(L f − w_r) ṙ + (L g − w_z) ż]/Δ, p2 = [(b_r + w_r − k f) ṙ + (b_z + w_z − k g) ż]/Δ,
    p3 = f ṙ + g ż, n ∝ (L, −k, Δ). The singular band is |sin ψ2| < ``SINGULAR_SIN``. arm:
    :func:`boomtool.core.kinematics.arm_scalar` at q if already made."""
    if arm is None:
        arm = arm_scalar(ctrl.geometry, q[1], q[2], q[3])
    _, _, s12, c12, br, bz, wr, wz, reach = arm
    lengths = math.hypot(br, bz) * math.hypot(wr, wz)
    det = br * wz - bz * wr
    sin_elbow = -det / lengths
    singular = abs(sin_elbow) < SINGULAR_SIN
    if singular:
        det = -lengths * (SINGULAR_SIN if sin_elbow >= 0.0 else -SINGULAR_SIN)
    k = (br + wr) * s12 + (bz + wz) * c12
    p1 = ((reach * f - wr) * r_dot + (reach * g - wz) * z_dot) / det
    p2 = ((br + wr - k * f) * r_dot + (bz + wz - k * g) * z_dot) / det
    p3 = f * r_dot + g * z_dot
    norm = math.sqrt(reach * reach + k * k + det * det)
    m3 = det / norm
    return (p1, p2, p3), (reach / norm, -k / norm, m3), m3, singular


def shape_deflection(value: float, dead_band: float, expo: float) -> float:
    """Joystick deflection in [−1, 1] after the dead band and the response curve: 0 inside
    ±dead_band, else x = (|v| − dead_band)/(1 − dead_band) mapped to (1 − expo)·x + expo·x³,
    with the sign of v; |v| > 1 counts as 1, NaN as 0."""
    if not math.isfinite(value) and not math.isinf(value):
        return 0.0
    mag = min(abs(value), 1.0)
    if mag <= dead_band:
        return 0.0
    x = (mag - dead_band) / (1.0 - dead_band)
    out = (1.0 - expo) * x + expo * x * x * x
    return out if value > 0.0 else -out


def cartesian_to_cylindrical(theta_slew: float, radius: float, x_dot: float, y_dot: float,
                             min_radius: float = 0.05,
                             lateral: float = 0.0) -> tuple[float, float]:
    """(ṙ, θ̇0) from a Cartesian tip command (eqs. 6-7). radius: the tip's r in the arm's plane
    [m]; lateral: the arm plane's offset ℓ from the slewing axis [m]. The tip is at
    R(θ0)·(r, ℓ), so R(−θ0)·(ẋ, ẏ) = (ṙ − ℓ θ̇0, r θ̇0). Near r = 0 (below ``min_radius``
    [m]) θ̇0 is computed at ``min_radius`` to stay bounded."""
    s0, c0 = math.sin(theta_slew), math.cos(theta_slew)
    slew_rate = (-s0 * x_dot + c0 * y_dot) / max(radius, min_radius)
    r_dot = c0 * x_dot + s0 * y_dot + lateral * slew_rate
    return r_dot, slew_rate
