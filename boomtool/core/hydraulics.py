"""Cylinder geometry and the oil flow of the boom's actuators (one home for both).

Cylinder. Base point P_b fixed in the parent link, rod end P_r fixed in the child (link frames
of :class:`boomtool.core.spec.Cylinder`); a = |P_b|, b = |P_r|, γ = θ + γ0 with γ0 = α_r − α_b the
angle between the points at θ = 0 (α: the points' angles in their frames). Length
ℓ(θ) = √(a² + b² − 2ab cos γ) (law of cosines) and lever arm dℓ/dθ = ab sin γ / ℓ. The lift
(:mod:`boomtool.core.lift`: torque = force × lever), the valves, the flow limit of the bounds and
the control step's pump model all use :class:`CylinderGeometry`.

Displacement. A joint moving at q̇_i takes flow D_i⁺ q̇_i when q̇_i > 0 and D_i⁻ |q̇_i| when
q̇_i < 0, with D the displacement [m³/rad or m³/m]. For a cylinder-driven joint the cylinder
length changes at ℓ̇ = (dℓ/dθ) θ̇, taking oil on the piston side when it extends and on the
annulus side when it retracts, so D⁺ = A_piston·|dℓ/dθ| if dℓ/dθ ≥ 0 else A_annulus·|dℓ/dθ|,
and D⁻ the other one. Displacements given in the spec's ``hydraulics.displacement`` take
precedence. The pump limit is Σ_i flow_i ≤ Q: the maximum of linear functions of q̇, i.e. 2⁴
linear half-spaces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from boomtool.core.spec import JOINT_NAMES, BoomSpec, Cylinder


@dataclass(frozen=True)
class CylinderGeometry:
    """A cylinder reduced to what its length and oil take need: a, b [m], γ0 [rad] (module
    docstring) and the piston and annulus areas [m²]."""

    a: float
    b: float
    gamma0: float
    piston: float
    annulus: float

    @classmethod
    def of(cls, cyl: Cylinder) -> CylinderGeometry:
        piston = math.pi / 4.0 * cyl.bore**2
        return cls(math.hypot(*cyl.base), math.hypot(*cyl.rod_end),
                   math.atan2(cyl.rod_end[1], cyl.rod_end[0])
                   - math.atan2(cyl.base[1], cyl.base[0]),
                   piston, piston - math.pi / 4.0 * cyl.rod**2)

    def length_lever(self, theta: Any) -> tuple[Any, Any]:
        """Length ℓ [m] and lever arm dℓ/dθ [m] at the relative joint angle θ [rad]: floats for
        a float θ (math, for the control loop), arrays of θ's shape for an array."""
        xp: Any = np if isinstance(theta, np.ndarray) else math
        a, b = self.a, self.b
        gamma = theta + self.gamma0
        # abs: rounding must not take a zero-length cylinder below 0 (math.sqrt would raise)
        length = xp.sqrt(abs(a * a + b * b - 2.0 * a * b * xp.cos(gamma)))
        # ℓ = 0 only where a = b and sin γ = 0: the lever is 0 there, and dividing by 1 keeps it
        return length, a * b * xp.sin(gamma) / (length + (length == 0.0))

    def displacement_scalar(self, theta: float) -> tuple[float, float]:
        """:meth:`displacement` at a float θ [rad] with math only (the control step's twin of
        :meth:`length_lever` and :meth:`displacement`: the same operations) [m³/rad]."""
        a, b = self.a, self.b
        gamma = theta + self.gamma0
        length = math.sqrt(abs(a * a + b * b - 2.0 * a * b * math.cos(gamma)))
        lever = a * b * math.sin(gamma) / (length + (length == 0.0))
        mag = abs(lever)
        big, small = self.piston * mag, self.annulus * mag
        return (big, small) if lever >= 0.0 else (small, big)

    def displacement(self, theta: Any) -> tuple[Any, Any]:
        """(D⁺, D⁻) ≥ 0 [m³/rad] at θ [rad]: piston area × |lever| in the direction that
        extends the cylinder, annulus area × |lever| in the other (float or array, as θ)."""
        _, lever = self.length_lever(theta)
        mag = abs(lever)
        big, small = self.piston * mag, self.annulus * mag
        if isinstance(lever, np.ndarray):
            extends = lever >= 0.0
            return np.where(extends, big, small), np.where(extends, small, big)
        return (big, small) if lever >= 0.0 else (small, big)


@dataclass(frozen=True)
class FixedDisplacement:
    """A displacement that does not depend on the joint position (given in the spec, or 0 for
    a joint with no known actuator) [m³/rad | m³/m]."""

    pos: float
    neg: float

    def displacement(self, theta: Any) -> tuple[float, float]:
        return self.pos, self.neg

    def displacement_scalar(self, theta: float) -> tuple[float, float]:
        return self.pos, self.neg


JointActuator = CylinderGeometry | FixedDisplacement


def joint_actuators(spec: BoomSpec) -> tuple[JointActuator, ...] | None:
    """Per joint (joint order) what sets its displacement: the spec's given displacement, else
    its cylinder, else zero; None when the spec has no hydraulics section."""
    if spec.hydraulics is None:
        return None
    given = spec.hydraulics.displacement
    actuators = spec.lift.actuators if spec.lift is not None else {}
    out: list[JointActuator] = []
    for name in JOINT_NAMES:
        act = actuators.get(name)
        if name in given:
            out.append(FixedDisplacement(given[name].pos, given[name].neg))
        elif isinstance(act, Cylinder):
            out.append(CylinderGeometry.of(act))
        else:
            out.append(FixedDisplacement(0.0, 0.0))
    return tuple(out)


def joint_displacement(spec: BoomSpec, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(D⁺, D⁻) ≥ 0 per joint at configurations q (..., 4) in joint order, shape (..., 4) each
    [m³/rad, m³/m]; zeros for a joint with no known displacement (no hydraulics section)."""
    q = np.asarray(q, dtype=float)
    pos = np.zeros(q.shape)
    neg = np.zeros(q.shape)
    models = joint_actuators(spec)
    for i, model in enumerate(models or ()):
        pos[..., i], neg[..., i] = model.displacement(q[..., i])
    return pos, neg


def joint_flows(disp_pos: np.ndarray, disp_neg: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    """Each joint's oil flow [m³/s] at joint speeds q̇ (..., 4): the displacement of the
    direction of motion times |q̇|; shape (..., 4)."""
    qdot = np.asarray(qdot, dtype=float)
    flows: np.ndarray = np.where(qdot >= 0, disp_pos * qdot, -disp_neg * qdot)
    return flows


def joint_flow(disp_pos: np.ndarray, disp_neg: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    """Total oil flow [m³/s] of joint speeds q̇ (..., 4): the sum of :func:`joint_flows`."""
    total: np.ndarray = np.sum(joint_flows(disp_pos, disp_neg, qdot), axis=-1)
    return total
