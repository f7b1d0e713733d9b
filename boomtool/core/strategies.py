"""Redundancy-resolution strategies compared on the same cycles (:mod:`boomtool.core.compare`).

All of them write the joint speeds as q̇ = s·p + λ·n (p a particular solution for the tip
command, n the null vector of J) and share the saturation, limits and pump of
:func:`boomtool.core.control.saturate`; they differ in p and in the λ they prefer:

- ``schedule-paper`` / ``schedule-exact``: the paper's maximum-lift schedule (control_step) with
  the paper's or the exact saturation.
- ``pseudo-inverse``: eqs. 2-3, p = J⁺ẋ (minimum joint-speed norm), λ_pref = 0; the exact
  saturation may still use the null space where a joint limit or speed limit leaves no other
  way (plain uniform scaling of J⁺ẋ stalls as soon as the extension reaches a stop, since J⁺ẋ
  keeps asking it to move); d3 goes wherever the pseudo-inverse takes it.
- ``capacity-gradient``: eq. 4 with the null-space motion along the gradient of the log of the
  lifting capacity: p = J⁺ẋ, λ_pref = k_c · n·∇_q ln C(q) (finite differences of
  :func:`boomtool.core.lift.capacity`), exact saturation.
- ``look-ahead``: for automated cycles. The extension follows a trajectory d3_ref(s) along each
  segment chosen in advance (the schedule-free bound's, under a capacity floor): it acts as a
  schedule whose gradient is d3_ref'(s)·t̂ along the path, with the tracking term pulling d3
  to d3_ref(s), with the exact saturation (d3 may lag its trajectory when the extension is at
  its limit), or ``look-ahead-strict``: when the extension cannot keep up the tip slows down
  instead of d3 leaving its trajectory, which keeps the capacity near the floor.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from boomtool.core.control import Controller, StepResult, jacobian_rows, planar_law, saturate
from boomtool.core.kinematics import planar_from_world, tip_scalar
from boomtool.core.lift import capacity
from boomtool.core.spec import BoomSpec

if TYPE_CHECKING:
    from boomtool.core.simulate import Strategy

#: Gain of the capacity-gradient null-space motion [1/s per unit of ln C].
CAPACITY_GAIN = 2.0


def _tip(ctrl: Controller, q: tuple[float, ...]) -> tuple[float, float]:
    return tip_scalar(ctrl.geometry, q[1], q[2], q[3])


def _pinv_and_null(ctrl: Controller, q: tuple[float, ...], r_dot: float,
                   z_dot: float) -> tuple[tuple[float, float, float], tuple[float, float, float],
                                          bool]:
    """p = J⁺ẋ (Moore-Penrose, eq. 3) and the unit null vector n."""
    _, n, _, singular = planar_law(ctrl, q, r_dot, z_dot, 0.0, 0.0)
    jac = np.array(jacobian_rows(ctrl, q))
    p = np.linalg.pinv(jac) @ np.array([r_dot, z_dot])
    return (float(p[0]), float(p[1]), float(p[2])), n, singular


class PseudoInverseStrategy:
    name = "pseudo-inverse"

    def __init__(self, ctrl: Controller):
        self.ctrl = ctrl

    def begin_segment(self, index: int, a: tuple[float, float, float],
                      b: tuple[float, float, float]) -> None:
        return None

    def step(self, q: tuple[float, ...], r_dot: float, z_dot: float, slew_rate: float,
             couple_slew: bool, along: float) -> StepResult:
        p, n, singular = _pinv_and_null(self.ctrl, q, r_dot, z_dot)
        r, z = _tip(self.ctrl, q)
        d3_sched = self.ctrl.schedule.evaluate_scalar(r, z)[0]
        return saturate(self.ctrl, q, p, n, 0.0, r_dot, z_dot, slew_rate, couple_slew,
                        singular, d3_sched)


class CapacityGradientStrategy:
    name = "capacity-gradient"

    def __init__(self, ctrl: Controller, spec: BoomSpec, gain: float = CAPACITY_GAIN):
        if spec.lift is None:
            raise ValueError("the capacity-gradient strategy needs lift data")
        self.ctrl, self.spec, self.gain = ctrl, spec, gain
        self.lift = spec.lift

    def begin_segment(self, index: int, a: tuple[float, float, float],
                      b: tuple[float, float, float]) -> None:
        return None

    def _log_capacity(self, q: np.ndarray) -> np.ndarray:
        c = capacity(self.spec.geometry, self.lift, q[:, 1], q[:, 2], q[:, 3]).payload
        log_capacity: np.ndarray = np.log(np.maximum(c, 1.0))
        return log_capacity

    def step(self, q: tuple[float, ...], r_dot: float, z_dot: float, slew_rate: float,
             couple_slew: bool, along: float) -> StepResult:
        p, n, singular = _pinv_and_null(self.ctrl, q, r_dot, z_dot)
        eps = 1e-4
        probe = np.tile(np.asarray(q, dtype=float), (6, 1))
        for i in range(3):
            probe[2 * i, i + 1] += eps
            probe[2 * i + 1, i + 1] -= eps
        values = self._log_capacity(probe)
        grad = (values[0::2] - values[1::2]) / (2 * eps)
        lambda_pref = self.gain * float(np.dot(grad, n))
        r, z = _tip(self.ctrl, q)
        d3_sched = self.ctrl.schedule.evaluate_scalar(r, z)[0]
        return saturate(self.ctrl, q, p, n, lambda_pref, r_dot, z_dot, slew_rate, couple_slew,
                        singular, d3_sched)


class LookAheadStrategy:
    """Follows per-segment extension trajectories d3_ref(s) given as (s, d3) samples."""

    def __init__(self, ctrl: Controller, trajectories: list[tuple[np.ndarray, np.ndarray]],
                 strict: bool = False):
        self.ctrl = ctrl
        self.trajectories = trajectories
        self.strict = strict
        self.name = "look-ahead-strict" if strict else "look-ahead"
        empty = np.zeros(1)  # set per segment by begin_segment
        self._s, self._d3, self._slope = empty, empty, empty
        self._dir = (1.0, 0.0)

    def begin_segment(self, index: int, a: tuple[float, float, float],
                      b: tuple[float, float, float]) -> None:
        s, d3 = self.trajectories[index]
        self._s, self._d3 = np.asarray(s, dtype=float), np.asarray(d3, dtype=float)
        self._slope = np.gradient(self._d3, self._s)
        # planar direction of the segment in (r, z); 3-D segments use the radial component
        geo = self.ctrl.geometry
        ra = float(planar_from_world(geo, a[0], a[1])[0])
        rb = float(planar_from_world(geo, b[0], b[1])[0])
        dr, dz = rb - ra, b[2] - a[2]
        length = math.hypot(dr, dz) or 1.0
        self._dir = (dr / length, dz / length)
        self._planar_share = length / (math.dist(a, b) or 1.0)

    def step(self, q: tuple[float, ...], r_dot: float, z_dot: float, slew_rate: float,
             couple_slew: bool, along: float) -> StepResult:
        s = min(max(along, self._s[0]), self._s[-1])
        d3_ref = float(np.interp(s, self._s, self._d3))
        slope = float(np.interp(s, self._s, self._slope))
        # dd3/ds along the 3-D path, as a gradient in the (r, z) plane: per metre of planar
        # motion the path advances 1/planar_share metres
        k = slope / self._planar_share if self._planar_share > 1e-9 else 0.0
        f, g = k * self._dir[0], k * self._dir[1]
        p, n, n3, singular = planar_law(self.ctrl, q, r_dot, z_dot, f, g)
        lambda_pref = self.ctrl.tracking_gain * (d3_ref - q[3]) / n3
        return saturate(self.ctrl, q, p, n, lambda_pref, r_dot, z_dot, slew_rate, couple_slew,
                        singular, d3_ref, strict=self.strict)


def factory(name: str, spec: BoomSpec,
            trajectories: list[tuple[np.ndarray, np.ndarray]] | None = None
            ) -> Callable[[Controller], Strategy]:
    """A strategy factory for :func:`boomtool.core.simulate.simulate_cycle` by name."""
    if name == "pseudo-inverse":
        return PseudoInverseStrategy
    if name == "capacity-gradient":
        return lambda ctrl: CapacityGradientStrategy(ctrl, spec)
    if name in ("look-ahead", "look-ahead-strict"):
        if trajectories is None:
            raise ValueError("the look-ahead strategy needs d3 trajectories")
        strict = name == "look-ahead-strict"
        return lambda ctrl: LookAheadStrategy(ctrl, trajectories, strict)
    raise ValueError(f"unknown strategy {name!r}")
