"""The numpy twin of :func:`boomtool.core.control.step.control_step` for memoryless rows
(:func:`control_steps`): the verification's reference for many states at once (the back-to-back
checks of :mod:`boomtool.adapters.verify.back_to_back`), bit for bit the reference step's
values (tests/test_control.py). It lives with the verification, not in the core: it is a copy of
the law kept for speed, which a compiled step can replace.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from boomtool.core.control.constants import (
    CREEP,
    FEASIBLE_EPS,
    MIN_REACH,
    NULL_EPS,
    PARALLEL_EPS,
    SINGULAR_SIN,
)
from boomtool.core.control.step import control_step
from boomtool.core.hydraulics import CylinderGeometry
from boomtool.core.schedule import Schedule

if TYPE_CHECKING:
    from boomtool.core.control.controller import Controller, PumpModel


def control_steps(ctrl: Controller, q: np.ndarray, r_dot: np.ndarray, z_dot: np.ndarray,
                  slew_rate: np.ndarray, couple_slew: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Memoryless :func:`control_step` for N states at once: q (N, 4), commands and couple_slew
    (N,) → (joint speeds (N, 4), scales (N,)), equal bit for bit to calling control_step per
    row (tests/test_control.py proves it; the same IEEE operations in the same order, the
    trigonometry from :mod:`math`).

    numpy carries the common case (exact saturation, with or without the pump, off the
    singular band, every null-vector component beyond ``NULL_EPS``); the other rows, and every
    row in paper mode, are handed to control_step itself."""
    q = np.asarray(q, dtype=float)
    rd, zd, sr = (np.asarray(v, dtype=float) for v in (r_dot, z_dot, slew_rate))
    couple = np.asarray(couple_slew, dtype=bool)
    count = len(q)
    speeds, scale = np.zeros((count, 4)), np.zeros(count)
    window = np.array(ctrl.sensor_window)  # (4, 2)
    with np.errstate(invalid="ignore"):
        faulty = ~np.all((q >= window[:, 0]) & (q <= window[:, 1]), axis=1)
    if ctrl.mode == "exact":
        with np.errstate(all="ignore"):  # rows left to control_step may divide by zero
            slow = _batch_rows(ctrl, q, rd, zd, sr, couple, speeds, scale)
    else:
        slow = np.arange(count)
    if faulty.any():  # a position sensor beyond its joint's range: the step stops
        speeds[faulty] = 0.0  # (rows left to control_step stop there too)
        scale[faulty] = 0.0
    for k in slow.tolist():
        qk = q[k].tolist()
        res = control_step(ctrl, (qk[0], qk[1], qk[2], qk[3]), float(rd[k]), float(zd[k]),
                           float(sr[k]), bool(couple[k]))
        speeds[k] = res.joint_speed
        scale[k] = res.scale
    return speeds, scale


def _math(fn: Callable[..., float], *arrays: np.ndarray) -> np.ndarray:
    """``fn`` of :mod:`math` element by element (the scalar step's exact values)."""
    return np.fromiter(map(fn, *(a.tolist() for a in arrays)), float, len(arrays[0]))


def _min(x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
    """Python's min(x, y) element by element: y where y < x, else x."""
    return np.where(y < x, y, x)


def _max(x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
    """Python's max(x, y) element by element: y where y > x, else x."""
    return np.where(y > x, y, x)


def _speed_boxes(ctrl: Controller, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """:func:`speed_box` of every joint for N states (N, 4): per joint (lo, hi), (N,) each."""
    out = []
    for i in range(4):
        pos = q[:, i]
        to_upper = ctrl.upper[i] - pos
        to_lower = pos - ctrl.lower[i]
        if ctrl.accel[i] < math.inf:
            accel = ctrl.decel_limits[i]
            step = accel * ctrl.dt
            reach_lo, reach_hi = ctrl.braking_reach[i]
            lo = np.where(to_lower >= reach_lo, -ctrl.speed_neg[i],
                          -_min(ctrl.speed_neg[i], _braking_speeds(to_lower, accel, step)))
            hi = np.where(to_upper >= reach_hi, ctrl.speed_pos[i],
                          _min(ctrl.speed_pos[i], _braking_speeds(to_upper, accel, step)))
        else:
            width = ctrl.braking_zone[i]
            # at most to the limit in one period (see _box)
            lo = -_min(ctrl.speed_neg[i] * _tapers(to_lower, width),
                       np.maximum(to_lower, 0.0) / ctrl.dt)
            hi = _min(ctrl.speed_pos[i] * _tapers(to_upper, width),
                      np.maximum(to_upper, 0.0) / ctrl.dt)
        out.append((lo, hi))
    return out


def _braking_speeds(distance: np.ndarray, accel: float, step: float) -> np.ndarray:
    """:func:`braking_speed` element by element."""
    dt = step / accel
    unit = step * dt
    d = np.maximum(distance, 0.0)
    m = np.floor(0.5 * (np.sqrt(1.0 + 8.0 * d / unit) - 1.0))
    return np.where(distance <= 0.0, 0.0, (d / dt + 0.5 * step * m * (m + 1.0)) / (m + 1.0))


def _tapers(distance: np.ndarray, width: float) -> np.ndarray:
    """The taper of :func:`_box` (no acceleration limit) element by element."""
    if width <= 0.0:
        return np.where(distance <= 0.0, 0.0, 1.0)
    inside = _max(distance / width, CREEP)
    return np.where(distance <= 0.0, 0.0, np.where(distance >= width, 1.0, inside))


def _batch_rows(ctrl: Controller, q: np.ndarray, rd: np.ndarray, zd: np.ndarray,
                sr: np.ndarray, couple: np.ndarray, speeds: np.ndarray,
                scale: np.ndarray) -> np.ndarray:
    """:func:`control_steps`' numpy path (exact mode, no memory): fills ``speeds``
    and ``scale`` in place and returns the indices of the rows it leaves to control_step."""
    geo = ctrl.geometry
    t1, t2, d3 = q[:, 1], q[:, 2], q[:, 3]
    fallback = ~(ctrl.jib_length + d3 >= MIN_REACH)
    fallback |= ~np.isfinite(q[:, 0] + q[:, 1] + t2 + d3 + rd + zd + sr)  # control_step's test
    s1, c1 = _math(math.sin, t1), _math(math.cos, t1)
    t12 = t1 + t2
    s12, c12 = _math(math.sin, t12), _math(math.cos, t12)
    # the tip (kinematics.tip_scalar) and its horizontal radius
    d1, e1 = geo.boom_length, geo.jib_joint_offset
    along = geo.jib_length + d3 + geo.tool_along
    h = geo.extension_offset + geo.tool_normal
    br, bz = d1 * s1 - e1 * c1, d1 * c1 + e1 * s1
    wr, wz = along * s12 - h * c12, along * c12 + h * s12
    r = geo.pivot_offset + br + wr
    z = geo.column_height + bz + wz
    radius = r if geo.lateral_offset == 0.0 else _math(math.hypot, r,
                                                        np.full(len(r), geo.lateral_offset))
    d3_sched, f, g = _schedule_rows(ctrl.schedule, r, z)
    # the planar law (planar_law, _planar_law_offsets)
    if ctrl.has_offsets:
        lengths = _math(math.hypot, br, bz) * _math(math.hypot, wr, wz)
        det = br * wz - bz * wr
        fallback |= np.abs(-det / lengths) < SINGULAR_SIN
        k = (br + wr) * s12 + (bz + wz) * c12
        p = ((along * f - wr) * rd + (along * g - wz) * zd) / det, \
            ((br + wr - k * f) * rd + (bz + wz - k * g) * zd) / det, f * rd + g * zd
        norm = np.sqrt(along * along + k * k + det * det)
        n = (along / norm, -k / norm, det / norm)
    else:
        reach = ctrl.jib_length + d3
        s2, c2 = _math(math.sin, t2), _math(math.cos, t2)
        fallback |= np.abs(s2) < SINGULAR_SIN
        den = d1 * s2
        k = d1 * c2 + reach
        p = (((s12 - f) * rd + (c12 - g) * zd) / den,
             ((f * k - d1 * s1 - reach * s12) * rd + (g * k - d1 * c1 - reach * c12) * zd)
             / (den * reach), f * rd + g * zd)
        n1, n2, n3 = reach, -k, -d1 * reach * s2
        norm = np.sqrt(n1 * n1 + n2 * n2 + n3 * n3)
        n = (n1 / norm, n2 / norm, n3 / norm)
    tangential = radius * sr
    cap = ctrl.tracking_share * np.sqrt(rd * rd + zd * zd + tangential * tangential)
    track = ctrl.tracking_gain * (d3_sched - d3)
    track = np.where(track > cap, cap, np.where(track < -cap, -cap, track))
    lambda_pref = track / n[2]
    # saturate: the speed boxes, the slew's cap on the scale, exact saturation
    boxes = _speed_boxes(ctrl, q)
    slew_lo, slew_hi = boxes[0]
    lo = [boxes[i + 1][0] for i in range(3)]
    hi = [boxes[i + 1][1] for i in range(3)]
    up = np.where(sr > 0.0, slew_hi / sr, slew_lo / sr)
    slew_cap = np.where(couple & (sr != 0.0), _min(1.0, up), 1.0)
    for i in range(3):
        fallback |= (n[i] >= -NULL_EPS) & (n[i] <= NULL_EPS)
    slew_fixed = _min(_max(sr, slew_lo), slew_hi)
    planes = None
    if ctrl.pump is not None:
        slew_fixed, planes = _pump_rows(ctrl.pump, q, p, n, sr, couple, slew_fixed)
    s, lam = _exact_rows(p, n, lo, hi, lambda_pref, slew_cap, planes)
    planar = []
    for i in range(3):
        v = s * p[i] + lam * n[i]
        planar.append(np.where(v > hi[i], hi[i], np.where(v < lo[i], lo[i], v)))
    slew = np.where(couple, _min(_max(s * sr, slew_lo), slew_hi), slew_fixed)
    out = np.stack([slew, *planar], axis=1)
    finite = np.all(np.isfinite(out), axis=1) & np.isfinite(s)
    speeds[:] = np.where(finite[:, None], out, 0.0)
    scale[:] = np.where(finite, s, 0.0)
    return np.flatnonzero(fallback)


def _displacements(pump: PumpModel, q: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """:meth:`PumpModel.displacement` for N states (N, 4): (D⁺, D⁻) per joint, (N,) each, with
    :meth:`CylinderGeometry.length_lever`'s operations (its trigonometry from :mod:`math`)."""
    pos, neg = [], []
    for i, model in enumerate(pump.joints):
        if not isinstance(model, CylinderGeometry):
            big, small = model.displacement(0.0)
            pos.append(np.full(len(q), big))
            neg.append(np.full(len(q), small))
            continue
        a, b = model.a, model.b
        gamma = q[:, i] + model.gamma0
        length = np.sqrt(np.abs(a * a + b * b - 2.0 * a * b * _math(math.cos, gamma)))
        lever = a * b * _math(math.sin, gamma) / (length + (length == 0.0))
        mag = np.abs(lever)
        big, small = model.piston * mag, model.annulus * mag
        extends = lever >= 0.0
        pos.append(np.where(extends, big, small))
        neg.append(np.where(extends, small, big))
    return pos, neg


#: a half-plane α s + β λ ≤ γ for N rows: (α, β, γ), (N,) each
_Plane = tuple[np.ndarray, np.ndarray, np.ndarray]
#: a 3-vector (p or n of the planar law) for N rows: its components, (N,) each
_Rows3 = tuple[np.ndarray, np.ndarray, np.ndarray]


def _pump_rows(pump: PumpModel, q: np.ndarray, p: _Rows3, n: _Rows3, sr: np.ndarray,
               couple: np.ndarray, slew_fixed: np.ndarray) -> tuple[np.ndarray, list[_Plane]]:
    """:func:`saturate`'s pump for N memoryless rows: the slew's share (the cylindrical slew
    cut to the whole pump) and :func:`pump_half_planes`. Returns (the cylindrical slew speed
    [rad/s] (N,), the 8 half-planes (α, β, γ), (N,) each)."""
    dpos, dneg = _displacements(pump, q)
    flow = pump.flow
    slew_term = np.where(couple, np.where(sr > 0.0, dpos[0] * sr, -dneg[0] * sr), 0.0)
    slew_flow = np.where(slew_fixed > 0.0, dpos[0] * slew_fixed, -dneg[0] * slew_fixed)
    over = ~couple & (slew_flow > flow)
    slew_fixed = np.where(over, slew_fixed * (flow / slew_flow), slew_fixed)
    gamma = np.where(couple, flow, np.where(over, flow - flow, flow - slew_flow))
    # pump_half_planes, element by element
    neg0, neg1, neg2 = -dneg[1], -dneg[2], -dneg[3]
    pos0, pos1, pos2 = dpos[1], dpos[2], dpos[3]
    a_lo, a_hi = slew_term + neg0 * p[0], slew_term + pos0 * p[0]
    b_lo, b_hi = 0.0 + neg0 * n[0], 0.0 + pos0 * n[0]
    a1, a2 = neg1 * p[1], pos1 * p[1]
    b1, b2 = neg1 * n[1], pos1 * n[1]
    alpha = (a_lo + a1, a_hi + a1, a_lo + a2, a_hi + a2)
    beta = (b_lo + b1, b_hi + b1, b_lo + b2, b_hi + b2)
    planes: list[_Plane] = []
    for c in (neg2, pos2):
        ap, bn = c * p[2], c * n[2]
        planes += [(alpha[k] + ap, beta[k] + bn, gamma) for k in range(4)]
    return slew_fixed, planes


def _schedule_rows(schedule: Schedule, r: np.ndarray, z: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(d3, f, g) of ``schedule.evaluate_scalar`` at N points: the table twin's numpy lookup
    (the same operations), any other schedule point by point."""
    from boomtool.core.tables import TableTwinSchedule

    if isinstance(schedule, TableTwinSchedule):
        value = schedule.evaluate(r, z)
        return value.d3, value.d3_dr, value.d3_dz
    rows = np.array([schedule.evaluate_scalar(a, b) for a, b in zip(r.tolist(), z.tolist(),
                                                                     strict=True)])
    return rows[:, 0], rows[:, 1], rows[:, 2]


def _exact_rows(p: _Rows3, n: _Rows3, lo: list[np.ndarray], hi: list[np.ndarray],
                lambda_pref: np.ndarray, s_max: np.ndarray,
                half_planes: list[_Plane] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`exact_saturation` (not strict) element by element, for null components beyond
    NULL_EPS: (s, λ), (N,) each. half_planes: (α, β, γ), (N,) each, as exact_saturation's;
    each row's lines in the scalar's order (a line a row does not have is masked out)."""
    count = len(s_max)
    # (a, b, 1 + |b|, the rows that have the line: a mask, or None for every row) per line
    lower: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]] = []
    upper: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]] = []
    for i in range(3):
        b = -p[i] / n[i]
        size = 1.0 + np.abs(b)
        positive = n[i] > 0.0
        lower.append((np.where(positive, lo[i], hi[i]) / n[i], b, size, None))
        upper.append((np.where(positive, hi[i], lo[i]) / n[i], b, size, None))
    s_best, s_low = s_max, np.zeros(count)
    feasible = np.ones(count, dtype=bool)
    for alpha, beta, gamma in half_planes or ():
        null = (beta >= -NULL_EPS) & (beta <= NULL_EPS)
        ratio = gamma / alpha
        s_best = np.where(null & (alpha > 0.0) & (ratio < s_best), ratio, s_best)
        s_low = np.where(null & (alpha < 0.0) & (ratio > s_low), ratio, s_low)
        feasible &= ~(null & (alpha == 0.0) & (gamma < 0.0))
        b = -alpha / beta
        line = (gamma / beta, b, 1.0 + np.abs(alpha / beta))
        upper.append((*line, ~null & (beta > 0.0)))
        lower.append((*line, ~null & ~(beta > 0.0)))
    for k, (a_lo, b_lo, m_lo, in_lo) in enumerate(lower):
        for j, (a_hi, b_hi, m_hi, in_hi) in enumerate(upper):
            if k == j and k >= 3:  # a half-plane is a lower or an upper line, never both
                continue
            slope = b_lo - b_hi
            tol = PARALLEL_EPS * (m_lo + m_hi - 1.0)
            crossing = (a_hi - a_lo) / slope
            above, below = slope > tol, slope < -tol
            parallel_ok = (above | below
                           | ~(a_lo > a_hi + FEASIBLE_EPS * (1.0 + np.abs(a_lo) + np.abs(a_hi))))
            pair = _both(in_lo, in_hi)
            if pair is not None:
                above, below, parallel_ok = above & pair, below & pair, parallel_ok | ~pair
            s_best = np.where(above & (crossing < s_best), crossing, s_best)
            s_low = np.where(below & (crossing > s_low), crossing, s_low)
            feasible &= parallel_ok
    ok = feasible & (s_low <= s_best + FEASIBLE_EPS * (1.0 + _min(np.abs(s_best), 1e300)))
    s_best = np.where(s_best < s_low, s_low, s_best)
    lam_lo = np.full(count, -math.inf)
    lam_hi = np.full(count, math.inf)
    for a, b, _, mask in lower:
        line = a + b * s_best
        better = line > lam_lo
        lam_lo = np.where(better if mask is None else better & mask, line, lam_lo)
    for a, b, _, mask in upper:
        line = a + b * s_best
        better = line < lam_hi
        lam_hi = np.where(better if mask is None else better & mask, line, lam_hi)
    lam = np.where(lam_lo > lam_hi, 0.5 * (lam_lo + lam_hi),
                   np.where(lambda_pref < lam_lo, lam_lo,
                            np.where(lambda_pref > lam_hi, lam_hi, lambda_pref)))
    lam = np.where(np.isfinite(lam), lam, 0.0)
    return np.where(ok, s_best, 0.0), np.where(ok, lam, 0.0)


def _both(x: np.ndarray | None, y: np.ndarray | None) -> np.ndarray | None:
    """x & y for optional masks (None: every row)."""
    if x is None:
        return y
    return x if y is None else x & y
