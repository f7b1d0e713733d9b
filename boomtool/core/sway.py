"""A load hanging below the tip: how it swings as the tip moves, and the sway left after a stop.

The load is a spherical pendulum of length L from the tip (:class:`boomtool.core.spec.
HangingLoad`), small angles: its horizontal offset u = (u_x, u_y) from below the tip [m]
follows ü = −(g + z̈)/L · u − a_h, where a_h is the tip's horizontal acceleration and z̈ its
vertical one (a tip accelerating upwards stiffens the pendulum). The tip's acceleration is held
over each step, in which the motion is solved exactly: with ω² = (g + z̈)/L and the particular
offset u_p = −a_h/ω², u(t) = u_p + (u_0 − u_p) cos ωt + (u̇_0/ω) sin ωt. The mass does not
enter the swing (it sets the force on the crane, not modelled here). Pure: numpy, SI units.
"""

from __future__ import annotations

import math

import numpy as np

#: Standard gravity [m/s²].
GRAVITY = 9.80665


def swing(t: np.ndarray, tip: np.ndarray, length: float,
          gravity: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """The load's horizontal offset and its rate along a tip path: t [s], shape (n,); tip
    (x, y, z) [m], shape (n, 3), sampled at t; the load hangs at rest below the first point.
    Returns (u, u̇), shapes (n, 2) [m, m/s]. The tip's acceleration in step k is its second
    difference around k (0 at the ends)."""
    n = len(t)
    u = np.zeros((n, 2))
    rate = np.zeros((n, 2))
    if n < 3:
        return u, rate
    dt = np.diff(t)
    vel = np.diff(tip, axis=0) / dt[:, None]
    acc = np.zeros((n, 3))
    acc[1:-1] = np.diff(vel, axis=0) / (0.5 * (dt[1:] + dt[:-1]))[:, None]
    x, y, vx, vy = 0.0, 0.0, 0.0, 0.0
    for k in range(n - 1):
        w2 = max(gravity + acc[k, 2], 1e-6) / length
        w = math.sqrt(w2)
        c, s = math.cos(w * dt[k]), math.sin(w * dt[k])
        px, py = -acc[k, 0] / w2, -acc[k, 1] / w2
        x, vx = px + (x - px) * c + vx / w * s, -(x - px) * w * s + vx * c
        y, vy = py + (y - py) * c + vy / w * s, -(y - py) * w * s + vy * c
        u[k + 1] = x, y
        rate[k + 1] = vx, vy
    return u, rate


def sway_amplitude(offset: np.ndarray, rate: np.ndarray, length: float,
                   gravity: float = GRAVITY) -> float:
    """The amplitude [m] of the free swing from offset u and rate u̇ (each shape (2,)) below
    a tip at rest: the semi-major axis of the ellipse u(t) = A cos ωt + B sin ωt, A = u,
    B = u̇/ω, i.e. the square root of the largest eigenvalue of A Aᵀ + B Bᵀ."""
    w = math.sqrt(gravity / length)
    a = np.asarray(offset, dtype=float)
    b = np.asarray(rate, dtype=float) / w
    m = np.outer(a, a) + np.outer(b, b)
    return float(math.sqrt(max(np.linalg.eigvalsh(m)[-1], 0.0)))


def residual_sway(t: np.ndarray, tip: np.ndarray, length: float,
                  gravity: float = GRAVITY) -> float:
    """The sway amplitude [m] left at the end of a tip path (the tip at rest there): the load
    swung along the path by :func:`swing`, then :func:`sway_amplitude` of its last state."""
    u, rate = swing(t, tip, length, gravity)
    return sway_amplitude(u[-1], rate[-1], length, gravity)
