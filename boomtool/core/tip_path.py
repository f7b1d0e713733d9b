"""The tip path an operator commanded, and how far the achieved tip strays from it.

With a joystick there is no planned path: the operator commands a tip velocity. The path the
operator asked for is the integrated command, p_cmd(t) = p_0 + ∫ v_cmd dt, a polyline through
the commanded points; for a constant deflection it is a straight line. The path error of a tip
point is its distance to that polyline: a tip that lags along the line has no path error, one
that leaves it has. The polyline's first piece is extended backwards and its last forwards
(where the command went on the tip would have gone on), so running past the end of a stroke
along its line counts as overshoot, not path error. In the cylindrical mode the path lives in
the slewing plane (r, z) (the slew is commanded on its own); in the Cartesian mode in the world
frame (x, y, z). Pure: numpy, SI units.
"""

from __future__ import annotations

import numpy as np

#: The tip is compared with the command of the last this many seconds (and a little ahead) [s]:
#: a tip lags its command by the plant's lag and the ramps, never by more.
LOOK_BACK_S = 5.0
LOOK_AHEAD_S = 0.5
#: Vertices of the commanded polyline every this many seconds (and at every change) [s].
VERTEX_S = 0.01


def commanded_path(t: np.ndarray, velocity: np.ndarray, start: np.ndarray) -> np.ndarray:
    """The integrated command: points p_k, shape (n, d), p_0 = start and p_(k+1) = p_k + (t_(k+1)
    − t_k) v_k for commanded velocities v, shape (n, d) [m/s], held over each step of t [s]."""
    dt = np.diff(t, append=t[-1])
    steps = velocity * dt[:, None]
    points: np.ndarray = start[None, :] + np.vstack([np.zeros((1, steps.shape[1])),
                                                     np.cumsum(steps[:-1], axis=0)])
    return points


def path_error(t: np.ndarray, tip: np.ndarray, commanded: np.ndarray) -> np.ndarray:
    """Distance of each tip point, shape (n, d), to the commanded polyline near its time (the
    vertices from ``LOOK_BACK_S`` before to ``LOOK_AHEAD_S`` after), shape (n,) [m]; both
    sampled at times t [s], shape (n,). The polyline's ends are extended along their pieces."""
    n = len(t)
    if n == 0:
        return np.zeros(0)
    keep = _vertices(t, commanded)
    verts = commanded[keep]
    vt = t[keep]
    m = len(verts)
    if m == 1:
        distance: np.ndarray = np.linalg.norm(tip - verts[0], axis=1)
        return distance
    a, b = verts[:-1], verts[1:]
    seg = b - a
    length2 = np.einsum("ij,ij->i", seg, seg)
    # the first and last pieces of nonzero length extend to infinity outwards
    moving = np.flatnonzero(length2 > 0.0)
    lo_t = np.zeros(m - 1)
    hi_t = np.ones(m - 1)
    if moving.size:
        lo_t[moving[0]] = -np.inf
        hi_t[moving[-1]] = np.inf
    first = np.searchsorted(vt, t - LOOK_BACK_S, side="left") - 1
    last = np.searchsorted(vt, t + LOOK_AHEAD_S, side="right")
    first = np.clip(first, 0, m - 2)
    last = np.clip(last, first + 1, m - 1)
    out = np.full(n, np.inf)
    width = int(np.max(last - first))
    for offset in range(width):
        j = first + offset
        valid = j < last
        j = np.minimum(j, m - 2)
        d = tip - a[j]
        with np.errstate(invalid="ignore", divide="ignore"):
            u = np.where(length2[j] > 0.0, np.einsum("ij,ij->i", d, seg[j]) / length2[j], 0.0)
        u = np.clip(u, lo_t[j], hi_t[j])
        u = np.where(length2[j] > 0.0, u, 0.0)
        dist = np.linalg.norm(d - u[:, None] * seg[j], axis=1)
        out = np.where(valid & (dist < out), dist, out)
    return out


def _vertices(t: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Indices of the polyline's vertices: every ``VERTEX_S``, the ends, and every point where
    the commanded direction changes."""
    n = len(t)
    step = np.diff(points, axis=0)
    change = np.zeros(n, dtype=bool)
    if n > 2:
        cross = np.abs(step[1:] - step[:-1]).max(axis=1) > 1e-12
        change[1:-1] = cross
    tick = np.floor(t / VERTEX_S)
    change[1:] |= tick[1:] != tick[:-1]
    change[0] = change[-1] = True
    return np.flatnonzero(change)
