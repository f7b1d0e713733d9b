"""Stability of the crane on its supports: the moments of its weights about the support
polygon's edges, stabilising (inside the edge) and tipping (outside), and the largest payload
with stabilising ≥ margin × tipping about every edge (:mod:`boomtool.core.rating`'s
``stability`` limit). Vehicle frame (x, y) [m], :class:`boomtool.core.spec.StabilitySpec`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from boomtool.core.lift import joint_capacity
from boomtool.core.loads import mass_points
from boomtool.core.spec import BoomSpec, StabilitySpec


def support_edges(stab: StabilitySpec) -> np.ndarray:
    """The support polygon's edges, counter-clockwise, shape (k, 2, 2) [m]: the convex hull
    of the supports (Andrew's monotone chain; collinear points dropped)."""
    pts = sorted(set(stab.supports))

    def half(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
        hull: list[tuple[float, float]] = []
        for p in points:
            while len(hull) >= 2 and _cross(hull[-2], hull[-1], p) <= 0.0:
                hull.pop()
            hull.append(p)
        return hull

    lower, upper = half(pts), half(pts[::-1])
    hull = lower[:-1] + upper[:-1]
    return np.array([(hull[i], hull[(i + 1) % len(hull)]) for i in range(len(hull))], float)


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


@dataclass(frozen=True)
class StabilityMoments:
    """About each support edge (first axis, k) at each configuration and slew angle:
    stabilising and tipping moments of everything but the payload, S0, T0 [N·m], and the
    payload's lever d [m] (its distance inside the edge; negative outside)."""

    stabilising: np.ndarray
    tipping: np.ndarray
    load_lever: np.ndarray

    def ratio(self, payload_weight: np.ndarray | float) -> np.ndarray:
        """S/T about each edge with a payload of this weight [N] (times the dynamic factor)
        added (inf where nothing tips)."""
        w = payload_weight * self.load_lever
        s = self.stabilising + np.maximum(w, 0.0)
        t = self.tipping + np.maximum(-w, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(t > 0.0, s / np.where(t > 0.0, t, 1.0), np.inf)


def stability_moments(spec: BoomSpec, stab: StabilitySpec, factor: float, t1: np.ndarray,
                      t2: np.ndarray, d3: np.ndarray, slew: np.ndarray) -> StabilityMoments:
    """:class:`StabilityMoments` at configurations and slew angles θ0 [rad] (broadcast); the
    tool counts ``factor`` times, the vehicle at its centre of mass."""
    assert spec.lift is not None
    g = spec.lift.gravity
    t1, t2, d3, slew = np.broadcast_arrays(*(np.asarray(a, float) for a in (t1, t2, d3, slew)))
    heading = stab.slew_zero + slew
    ch, sh = np.cos(heading), np.sin(heading)
    ax, ay = stab.slew_axis
    lateral = spec.geometry.lateral_offset
    edges = support_edges(stab)
    start = edges[:, 0]
    along = edges[:, 1] - start
    inward = np.stack([-along[:, 1], along[:, 0]], axis=-1) / np.hypot(*along.T)[:, None]
    shape = (len(edges),) + (1,) * t1.ndim

    def lever(x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        arm: np.ndarray = ((x - start[:, 0].reshape(shape)) * inward[:, 0].reshape(shape)
                           + (y - start[:, 1].reshape(shape)) * inward[:, 1].reshape(shape))
        return arm

    def plan(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return ax + r * ch - lateral * sh, ay + r * sh + lateral * ch

    vx, vy = stab.vehicle_com
    moments = [stab.vehicle_mass * g * lever(vx, vy) + np.zeros((len(edges), *t1.shape))]
    load_lever = None
    for p in mass_points(spec.geometry, spec.lift, t1, t2, d3):
        d = lever(*plan(p.r))
        if p.name == "load":
            load_lever = d
            moments.append(factor * spec.lift.tool_mass * g * d)
        elif p.mass:
            moments.append(p.mass * g * d)
    stacked = np.stack(moments)
    assert load_lever is not None
    return StabilityMoments(np.maximum(stacked, 0.0).sum(axis=0),
                            np.maximum(-stacked, 0.0).sum(axis=0), load_lever)


def stability_payload(m: StabilityMoments, margin: float, factor: float,
                      gravity: float) -> np.ndarray:
    """The largest payload [kg] with S ≥ margin·T about every edge (0 where the crane is not
    stable even without one), the configurations' shape."""
    a = margin * m.tipping - m.stabilising
    d = m.load_lever
    b = factor * gravity * np.where(d < 0.0, -margin * d, -d)
    payload: np.ndarray = joint_capacity(a, b, np.zeros_like(a),
                                         np.full_like(a, np.inf)).min(axis=0)
    return payload
