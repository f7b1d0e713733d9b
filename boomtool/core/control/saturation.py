"""Velocity saturation: the largest scale s and the λ that keep every joint in its box (exact,
on-line, least squares), the paper's eqs. 29-38, the pump's half-planes.

Part of :mod:`boomtool.core.control` (see its docstring for the law).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, cast

from boomtool.core.control.boxes import _at_limit, _blocked, _box, reachable_speeds
from boomtool.core.control.constants import (
    _INF,
    AT_LIMIT,
    BRAKING_MARGIN,
    FEASIBLE_EPS,
    NULL_EPS,
    OFF_LINE_WEIGHT,
    ON_LINE_SCALE,
    PARALLEL_EPS,
)
from boomtool.core.control.law import jacobian_rows
from boomtool.core.control.state import StepResult, _new_result, advance_valves, undelivered

if TYPE_CHECKING:
    from boomtool.core.control.controller import Controller
    from boomtool.core.control.state import StepState


def exact_saturation(p: tuple[float, ...], n: tuple[float, ...], lo: tuple[float, ...],
                     hi: tuple[float, ...], lambda_pref: float, s_max: float = 1.0,
                     half_planes: list[tuple[float, float, float]] | None = None,
                     strict: bool = False) -> tuple[float, float]:
    """Largest s ∈ [0, s_max] with some λ such that lo ≤ s·p + λ·n ≤ hi componentwise (and
    α s + β λ ≤ γ for each extra half-plane (α, β, γ) with γ ≥ 0, e.g. the pump flow), then the
    λ nearest ``lambda_pref`` at that s. Requires lo ≤ 0 ≤ hi. Returns (s, λ).

    Every constraint is a lower line λ ≥ a + b·s, an upper line λ ≤ a + b·s, or a bound on s
    alone; feasibility for a given s is max(lower lines) ≤ min(upper lines), i.e. every
    (lower, upper) pair, a linear condition on s. (s, λ) = (0, 0) is always feasible.

    strict: keep the redundancy law first: λ = λ_pref (or the nearest λ feasible at s = 0), and
    the largest s for that λ; the tip slows down rather than the law giving way.
    """
    s, lam, _ = line_saturation(p, n, lo, hi, lambda_pref, 0.0, s_max, half_planes, strict)
    return s, lam


def line_saturation(p: tuple[float, ...], n: tuple[float, ...], lo: tuple[float, ...],  # noqa: C901
                    hi: tuple[float, ...], lambda_pref: float, s_min: float = 0.0,
                    s_max: float = 1.0,
                    half_planes: list[tuple[float, float, float]] | None = None,
                    strict: bool = False) -> tuple[float, float, bool]:
    """:func:`exact_saturation` for boxes that need not contain 0 (the acceleration limits):
    the largest s ∈ [s_min, s_max] with some λ inside the boxes and half-planes, then the λ
    nearest ``lambda_pref``. Returns (s, λ, feasible); when no s in [s_min, s_max] is feasible
    the result is (s_min, 0, False). Each (lower, upper) line pair bounds s from above or from
    below (by the sign of its slope difference), or, when parallel, needs a_lo ≤ a_hi.
    strict requires boxes containing 0 (see :func:`exact_saturation`)."""
    # lines (a, b, 1 + |b|, tag): a joint's lower and upper line have the same b, so that pair
    # is parallel and holds iff lo ≤ hi (a_lo ≤ a_hi then: rounding is monotonic); it is
    # skipped by its equal tags (the joint index), except for an inverted box (tags −3, −4),
    # and the half-planes' lines never pair with themselves (tags −1, −2)
    lower: list[tuple[float, float, float, int]] = []
    upper: list[tuple[float, float, float, int]] = []
    s_best = s_max
    s_low = s_min
    feasible = True
    for i, (pi, ni, lo_i, hi_i) in enumerate(zip(p, n, lo, hi, strict=False)):
        if -NULL_EPS <= ni <= NULL_EPS:
            if pi > 0.0:
                top, bottom = hi_i / pi, lo_i / pi
            elif pi < 0.0:
                top, bottom = lo_i / pi, hi_i / pi
            else:
                if lo_i > 0.0 or hi_i < 0.0:
                    feasible = False
                continue
            if top < s_best:
                s_best = top
            if bottom > s_low:
                s_low = bottom
            continue
        b = -pi / ni
        size = 1.0 + abs(b)
        if lo_i > hi_i:
            tag_lo, tag_hi = -3, -4
        else:
            tag_lo = tag_hi = i
        if ni > 0.0:
            lower.append((lo_i / ni, b, size, tag_lo))
            upper.append((hi_i / ni, b, size, tag_hi))
        else:
            lower.append((hi_i / ni, b, size, tag_lo))
            upper.append((lo_i / ni, b, size, tag_hi))
    for alpha, beta, gamma in half_planes or ():
        if -NULL_EPS <= beta <= NULL_EPS:
            if alpha > 0.0 and gamma / alpha < s_best:
                s_best = gamma / alpha
            elif alpha < 0.0 and gamma / alpha > s_low:
                s_low = gamma / alpha
            elif alpha == 0.0 and gamma < 0.0:
                feasible = False
        else:
            ratio = alpha / beta  # −ratio is −α/β (up to a NaN's sign: only ever compared)
            if beta > 0.0:
                upper.append((gamma / beta, -ratio, 1.0 + abs(ratio), -2))
            else:
                lower.append((gamma / beta, -ratio, 1.0 + abs(ratio), -1))
    if strict:
        lam = lambda_pref
        lam0_lo = max((line[0] for line in lower), default=-math.inf)
        lam0_hi = min((line[0] for line in upper), default=math.inf)
        lam = min(max(lam, lam0_lo), lam0_hi)
        for a, b, _, _ in lower:  # λ ≥ a + b s
            if b > 0.0 and (lam - a) / b < s_best:
                s_best = (lam - a) / b
        for a, b, _, _ in upper:  # λ ≤ a + b s
            if b < 0.0 and (a - lam) / -b < s_best:
                s_best = (a - lam) / -b
        return max(s_best, 0.0), lam, True
    for a_lo, b_lo, m_lo, t_lo in lower:
        for a_hi, b_hi, m_hi, t_hi in upper:
            if t_lo == t_hi:
                continue
            slope = b_lo - b_hi
            tol = PARALLEL_EPS * (m_lo + m_hi - 1.0)
            if slope > tol:
                crossing = (a_hi - a_lo) / slope
                if crossing < s_best:
                    s_best = crossing
            elif slope < -tol:
                crossing = (a_hi - a_lo) / slope
                if crossing > s_low:
                    s_low = crossing
            elif a_lo > a_hi + FEASIBLE_EPS * (1.0 + abs(a_lo) + abs(a_hi)):
                # parallel lines never cross: the pair holds for every s or for none
                feasible = False
    if not feasible or not s_low <= s_best + FEASIBLE_EPS * (1.0 + min(abs(s_best), 1e300)):
        return s_min, 0.0, False
    if s_best < s_low:  # only by rounding
        s_best = s_low
    lam_lo, lam_hi = -math.inf, math.inf
    for a, b, _, _ in lower:
        line = a + b * s_best
        if line > lam_lo:
            lam_lo = line
    for a, b, _, _ in upper:
        line = a + b * s_best
        if line < lam_hi:
            lam_hi = line
    if lam_lo > lam_hi:  # only by rounding at the optimum: the feasible λ is a point
        lam = 0.5 * (lam_lo + lam_hi)
    elif lambda_pref < lam_lo:
        lam = lam_lo
    elif lambda_pref > lam_hi:
        lam = lam_hi
    else:
        lam = lambda_pref
    if not math.isfinite(lam):
        lam = 0.0
    return s_best, lam, True


def box_least_squares(jac: tuple[tuple[float, ...], tuple[float, ...]],
                      target: tuple[float, float], lo: tuple[float, ...],
                      hi: tuple[float, ...]) -> tuple[float, float, float]:
    """argmin ‖J v − target‖² over the box lo ≤ v ≤ hi (three planar joints, J 2×3 as two
    rows): the tip velocity nearest the command that the speed and acceleration bounds allow.

    The objective is convex, so its minimum over the box is on a face (one joint at a bound,
    the other two solving J v = target exactly, a 2×2 system) or, when no face has an exact
    solution inside the box, on an edge (two joints at bounds, the third the 1-D least squares
    clipped to its range, which covers the vertices). Exact solutions end the search."""
    best = (min(max(0.0, lo[0]), hi[0]), min(max(0.0, lo[1]), hi[1]),
            min(max(0.0, lo[2]), hi[2]))
    tr, tz = target
    row_r, row_z = jac
    best_err = math.inf
    for free, i, j in _FREE_AND_OTHERS:
        cr, cz = row_r[free], row_z[free]
        ri, rj, zi, zj = row_r[i], row_r[j], row_z[i], row_z[j]
        lo_i, hi_i, lo_j, hi_j = lo[i], hi[i], lo[j], hi[j]
        norm = cr * cr + cz * cz
        # face: joint `free` at a bound, i and j exact
        det = ri * zj - rj * zi
        if abs(det) > 1e-12:
            for bound in (lo[free], hi[free]):
                rr, rz = tr - cr * bound, tz - cz * bound
                vi = (rr * zj - rj * rz) / det
                vj = (ri * rz - rr * zi) / det
                if lo_i <= vi <= hi_i and lo_j <= vj <= hi_j:
                    out = [0.0, 0.0, 0.0]
                    out[free], out[i], out[j] = bound, vi, vj
                    return (out[0], out[1], out[2])
        # edges: i and j at bounds, `free` by 1-D least squares
        lo_f, hi_f = lo[free], hi[free]
        for bi in (lo_i, hi_i):
            for bj in (lo_j, hi_j):
                rr = tr - ri * bi - rj * bj
                rz = tz - zi * bi - zj * bj
                v = (cr * rr + cz * rz) / norm if norm > 0.0 else 0.0
                if lo_f > v:  # min(max(v, lo_f), hi_f) without the calls
                    v = lo_f
                if hi_f < v:
                    v = hi_f
                er, ez = rr - cr * v, rz - cz * v
                err = er * er + ez * ez
                if err < best_err:
                    best_err = err
                    out = [0.0, 0.0, 0.0]
                    out[free], out[i], out[j] = v, bi, bj
                    best = (out[0], out[1], out[2])
    return best


#: (free joint, the other two) for :func:`box_least_squares`, in its search order
_FREE_AND_OTHERS = ((0, 1, 2), (1, 0, 2), (2, 0, 1))


def pump_half_planes(p: tuple[float, ...], n: tuple[float, ...], disp_pos: Sequence[float],
                     disp_neg: Sequence[float], flow: float,
                     slew_flow_per_scale: float = 0.0) -> list[tuple[float, float, float]]:
    """The pump limit Σ_i flow_i(s p_i + λ n_i) + s·slew_flow_per_scale ≤ flow as half-planes
    in (s, λ): flow_i(v) = max(D⁺_i v, −D⁻_i v), so the sum is at most ``flow`` iff it is for
    every choice of sign per joint (2³ linear constraints). Joints (θ1, θ2, d3).

    Plane ``mask`` takes D⁺_i for the joints whose bit i is set, −D⁻_i for the others, and sums
    the joints in order (α = ((s_flow + c0 p0) + c1 p1) + c2 p2, β alike from 0), the partial
    sums of the first two joints shared between the planes."""
    neg0, neg1, neg2 = -disp_neg[0], -disp_neg[1], -disp_neg[2]
    pos0, pos1, pos2 = disp_pos[0], disp_pos[1], disp_pos[2]
    a_lo, a_hi = slew_flow_per_scale + neg0 * p[0], slew_flow_per_scale + pos0 * p[0]
    b_lo, b_hi = 0.0 + neg0 * n[0], 0.0 + pos0 * n[0]
    a1, a2 = neg1 * p[1], pos1 * p[1]
    b1, b2 = neg1 * n[1], pos1 * n[1]
    alpha = (a_lo + a1, a_hi + a1, a_lo + a2, a_hi + a2)  # by the bits of joints 0 and 1
    beta = (b_lo + b1, b_hi + b1, b_lo + b2, b_hi + b2)
    planes = []
    for c in (neg2, pos2):
        ap, bn = c * p[2], c * n[2]
        planes += [(alpha[0] + ap, beta[0] + bn, flow), (alpha[1] + ap, beta[1] + bn, flow),
                   (alpha[2] + ap, beta[2] + bn, flow), (alpha[3] + ap, beta[3] + bn, flow)]
    return planes


def paper_saturation(jac: tuple[tuple[float, ...], tuple[float, ...]], r_dot: float,
                     z_dot: float, q_cmd: tuple[float, float, float], lo: tuple[float, ...],
                     hi: tuple[float, ...]) -> tuple[tuple[float, float, float], float]:
    """The paper's rule (eqs. 29-38) on the commanded planar joint speeds ``q_cmd``.

    jac: J's two rows in (θ1, θ2, d3) order. Returns (joint speeds, β). The third joint is not
    re-checked after two are saturated (the paper's flaw, kept on purpose). When eq. 34 has no
    solution with 0 ≤ β ≤ 1 (a case the paper does not cover) the step-two speeds are scaled
    down uniformly instead.
    """
    alpha = [_alpha(q_cmd[i], lo[i], hi[i]) for i in range(3)]
    first = max(range(3), key=alpha.__getitem__)
    if alpha[first] <= 1.0:
        return q_cmd, 1.0
    others = [k for k in range(3) if k != first]
    q1 = hi[first] if q_cmd[first] > 0.0 else lo[first]
    # eq. 32: the other two from J q̇ = ẋ with the first at its limit
    j, k = others
    rhs_r = r_dot - jac[0][first] * q1
    rhs_z = z_dot - jac[1][first] * q1
    det = jac[0][j] * jac[1][k] - jac[0][k] * jac[1][j]
    if abs(det) < 1e-12:
        return _uniform(q_cmd, max(alpha)), 1.0 / max(alpha)
    qj = (rhs_r * jac[1][k] - jac[0][k] * rhs_z) / det
    qk = (jac[0][j] * rhs_z - rhs_r * jac[1][j]) / det
    step2 = [0.0, 0.0, 0.0]
    step2[first], step2[j], step2[k] = q1, qj, qk
    alpha2 = {j: _alpha(qj, lo[j], hi[j]), k: _alpha(qk, lo[k], hi[k])}
    second = max(alpha2, key=alpha2.__getitem__)
    if alpha2[second] <= 1.0:
        return (step2[0], step2[1], step2[2]), 1.0
    third = k if second == j else j
    q2 = hi[second] if step2[second] > 0.0 else lo[second]
    # eq. 34: β ẋ = J_first q1 + J_second q2 + J_third q3, unknowns β and q3
    known_r = jac[0][first] * q1 + jac[0][second] * q2
    known_z = jac[1][first] * q1 + jac[1][second] * q2
    det34 = -r_dot * jac[1][third] + jac[0][third] * z_dot
    if abs(det34) > 1e-12:
        beta = (-known_r * jac[1][third] + jac[0][third] * known_z) / det34
        if 0.0 <= beta <= 1.0:
            q3 = (r_dot * known_z - z_dot * known_r) / det34
            out = [0.0, 0.0, 0.0]
            out[first], out[second], out[third] = q1, q2, q3
            return (out[0], out[1], out[2]), beta
    worst = max(_alpha(step2[i], lo[i], hi[i]) for i in range(3))
    return _uniform(tuple(step2), worst), 1.0 / worst


def _alpha(value: float, lo: float, hi: float) -> float:
    """|q̇| over the limit in its direction (eq. 29); inf when that limit is zero."""
    if value > 0.0:
        return value / hi if hi > 0.0 else math.inf
    if value < 0.0:
        return value / lo if lo < 0.0 else math.inf
    return 0.0


def _uniform(q: tuple[float, ...], alpha: float) -> tuple[float, float, float]:
    if not math.isfinite(alpha) or alpha <= 0.0:
        return (0.0, 0.0, 0.0)
    return (q[0] / alpha, q[1] / alpha, q[2] / alpha)


def saturate(ctrl: Controller, q: tuple[float, ...], p: tuple[float, float, float],  # noqa: C901
             n: tuple[float, float, float], lambda_pref: float, r_dot: float, z_dot: float,
             slew_rate: float, couple_slew: bool, singular: bool,
             d3_sched: float, strict: bool = False, state: StepState | None = None,
             ahead: float = BRAKING_MARGIN) -> StepResult:
    """Joint speeds q̇ = s·p + λ·n (p a particular solution for the tip command, n the null
    vector, λ_pref the redundancy law's choice) within the speed boxes, position limits and the
    pump, by ``ctrl.mode``. Shared by the schedule law and the other strategies; pass
    n = (0, 0, 0) to keep q̇ ∥ p (uniform scaling); strict: see :func:`exact_saturation`.

    state: with it, each box is also limited to the previous speed ± a·dt (joints with an
    acceleration limit), the largest feasible s is taken as before (:func:`line_saturation`),
    and when no s ∈ [0, 1] is feasible the planar speeds minimise the tip-velocity error
    ‖J q̇ − ẋ‖² over the boxes (:func:`box_least_squares`; ``deviated``), then shrink towards
    the boxes' smallest speeds if the pump needs it. ``state.speed`` is updated. With a valve
    model the boxes sit at q + ``ahead`` × :func:`undelivered` (q measured: BRAKING_MARGIN;
    q already predicted, as :func:`control_step` passes it: BRAKING_MARGIN − 1)."""
    params = ctrl.box_params
    if state is not None and ctrl.valve_model:  # brake on the predicted positions
        at = [q[i] + ahead * undelivered(ctrl, state, i) for i in range(4)]
        speed_boxes = (_box(params[0], at[0]), _box(params[1], at[1]), _box(params[2], at[2]),
                       _box(params[3], at[3]))
    else:
        speed_boxes = (_box(params[0], q[0]), _box(params[1], q[1]), _box(params[2], q[2]),
                       _box(params[3], q[3]))
    limited = state is not None and ctrl.accel_limited
    reach: list[tuple[int, float, float]] = []  # (joint, reachable lo, hi) this step
    if limited and state is not None:
        boxes = list(speed_boxes)
        prev = state.speed
        window = ctrl.reversal_window
        released = r_dot == 0.0 and z_dot == 0.0 and slew_rate == 0.0  # no reversal ahead
        for i, up, down in ctrl.accel_steps:
            before = prev[i]
            if -window[i] < before < window[i] and up < down and not released:
                down = up  # near zero: the valve's lag carries this slope past it
            r_lo, r_hi = reachable_speeds(before, up, down)
            reach.append((i, r_lo, r_hi))
            # the speed box within reach; if it has moved further than a step allows (rounding,
            # or valves that deliver more than the model says), the reach's nearest side wins:
            # never a step over the acceleration or deceleration limit
            b_lo, b_hi = boxes[i]
            a = r_lo if r_lo > b_lo else b_lo  # max(b_lo, r_lo), min(b_hi, r_hi)
            b = r_hi if r_hi < b_hi else b_hi
            boxes[i] = ((a, b) if a <= b
                        else (r_lo, r_lo) if before > b_hi else (r_hi, r_hi))
        (slew_lo, slew_hi), (lo0, hi0), (lo1, hi1), (lo2, hi2) = boxes
    else:
        (slew_lo, slew_hi), (lo0, hi0), (lo1, hi1), (lo2, hi2) = speed_boxes
    lo = (lo0, lo1, lo2)
    hi = (hi0, hi1, hi2)
    slew_cap, slew_min = 1.0, 0.0
    slew_ok = True
    released = r_dot == 0.0 and z_dot == 0.0 and slew_rate == 0.0
    if couple_slew:
        if slew_rate > 0.0:
            slew_cap = min(1.0, slew_hi / slew_rate)
            slew_min = max(0.0, slew_lo / slew_rate)
        elif slew_rate < 0.0:
            slew_cap = min(1.0, slew_lo / slew_rate)
            slew_min = max(0.0, slew_hi / slew_rate)
        else:
            slew_ok = slew_lo <= 0.0 <= slew_hi
    p0, p1, p2 = p
    n0, n1, n2 = n
    wanted = (p0 + lambda_pref * n0, p1 + lambda_pref * n1, p2 + lambda_pref * n2)
    # min(max(slew_rate, slew_lo), slew_hi) without the calls (the same value, ties included)
    slew_fixed = slew_lo if slew_lo > slew_rate else slew_rate
    if slew_hi < slew_fixed:
        slew_fixed = slew_hi
    planes = None
    pump_limited = False
    deviated = False
    dpos = dneg = None
    flow = slew_term = 0.0
    if ctrl.pump is not None:
        dpos, dneg = ctrl.pump.displacement(q)
        flow = ctrl.pump.flow
        if couple_slew:
            slew_term = dpos[0] * slew_rate if slew_rate > 0.0 else -dneg[0] * slew_rate
        else:  # the slew motor takes its share first; never more than the whole pump
            slew_flow = dpos[0] * slew_fixed if slew_fixed > 0.0 else -dneg[0] * slew_fixed
            if slew_flow > flow:
                slew_fixed *= flow / slew_flow
                slew_flow = flow
                pump_limited = True
            flow -= slew_flow
        planes = pump_half_planes(p, n, dpos[1:], dneg[1:], flow, slew_term)
    planar: list[float]
    if ctrl.mode == "exact":
        if limited:
            scale, lam, ok = line_saturation(p, n, lo, hi, lambda_pref, slew_min, slew_cap,
                                             planes, strict)
            ok = ok and slew_ok
        else:  # exact_saturation
            scale, lam, _ = line_saturation(p, n, lo, hi, lambda_pref, 0.0, slew_cap, planes,
                                            strict)
            ok = True
        if ok:
            # clipped to the boxes: remove rounding excursions of the order of 1e-16
            v0, v1, v2 = scale * p0 + lam * n0, scale * p1 + lam * n1, scale * p2 + lam * n2
            planar = [hi0 if v0 > hi0 else lo0 if v0 < lo0 else v0,
                      hi1 if v1 > hi1 else lo1 if v1 < lo1 else v1,
                      hi2 if v2 > hi2 else lo2 if v2 < lo2 else v2]
            if planes is not None and scale < slew_cap - 1e-12:
                # the pump set the scale if its flow is used up at the solution
                used = scale * slew_term
                assert dpos is not None and dneg is not None  # set with the pump
                for i in range(3):
                    v = planar[i]
                    used += dpos[i + 1] * v if v > 0.0 else -dneg[i + 1] * v
                pump_limited = used >= flow * (1.0 - 1e-9)
    else:
        paper_planar, scale = paper_saturation(jacobian_rows(ctrl, q), r_dot, z_dot, wanted, lo,
                                               hi)
        planar = list(paper_planar)
        if scale > slew_cap:
            cap = max(slew_cap, 0.0)
            planar = [v * cap / scale for v in planar] if scale > 0.0 else planar
            scale = cap
        if ctrl.pump is not None:  # the paper has no pump: scale the result down uniformly
            assert dpos is not None and dneg is not None  # set with the pump
            used = couple_slew * scale * slew_term
            for i in range(3):
                v = planar[i]
                used += dpos[i + 1] * v if v > 0.0 else -dneg[i + 1] * v
            available = max(flow, 0.0)  # nothing left when the slew took the whole pump
            if used > available:
                planar = [v * available / used for v in planar]
                scale *= available / used
                pump_limited = True
        ok = not limited or (all(lo[i] <= planar[i] <= hi[i] for i in range(3)) and slew_ok
                             and (not couple_slew or slew_min <= scale <= slew_cap))
    if not ok and ctrl.mode == "exact" and limited and not released and not couple_slew:
        # no progress along the command is reachable (a reversal, a command cut faster than
        # the joints brake): stay on the line through the tip along the command, the nearest
        # s below 0 (still going the old way, braking) or above 1 (braking to the command)
        scale, lam, ok = line_saturation(p, n, lo, hi, lambda_pref, -ON_LINE_SCALE, 0.0,
                                         planes, strict)
        if not ok:
            minus_p = (-p0, -p1, -p2)  # s' = −s: the pump's half-planes change the s sign
            minus_planes = None if planes is None else [(-a, b, c) for a, b, c in planes]
            scale, lam, ok = line_saturation(minus_p, n, lo, hi, lambda_pref, -ON_LINE_SCALE,
                                             -1.0, minus_planes, strict)
            scale = -scale
        if ok:
            v0, v1, v2 = scale * p0 + lam * n0, scale * p1 + lam * n1, scale * p2 + lam * n2
            planar = [hi0 if v0 > hi0 else lo0 if v0 < lo0 else v0,
                      hi1 if v1 > hi1 else lo1 if v1 < lo1 else v1,
                      hi2 if v2 > hi2 else lo2 if v2 < lo2 else v2]
            scale = 0.0 if scale < 0.0 else 1.0  # the progress reported: none, or all of it
    if not ok:
        if released:  # brake all joints in proportion: the tip stops along its path
            assert state is not None  # only the acceleration-limited step can fail
            prev = state.speed
            steps = max(abs(prev[i]) / (ctrl.decel_limits[i] * ctrl.dt) for i in range(4))
            keep = max(0.0, 1.0 - 1.0 / steps) if steps > 0.0 else 0.0
            planar = [min(max(keep * prev[i + 1], lo[i]), hi[i]) for i in range(3)]
            slew_fixed = min(max(keep * prev[0], slew_lo), slew_hi)
        else:
            if couple_slew:  # the slew leaves the tip command: clipped on its own
                slew_fixed = min(max(slew_rate, slew_lo), slew_hi)
            planar = list(box_least_squares(*_line_rows(jacobian_rows(ctrl, q), r_dot, z_dot),
                                            lo, hi))
        slew_flow = 0.0
        if couple_slew and dpos is not None and dneg is not None:  # not yet taken from the pump
            slew_flow = dpos[0] * slew_fixed if slew_fixed > 0.0 else -dneg[0] * slew_fixed
        planar, pump_limited = _pump_shrink(planar, lo, hi, dpos, dneg, flow, slew_flow)
        deviated = True
        scale = 0.0
    if singular and ctrl.mode == "exact" and not deviated and r_dot * r_dot + z_dot * z_dot > 0.0:
        # P is only approximate in the singular band: measure the tip velocity J q̇ and never
        # move the tip against the command (stop instead, or brake as far as the boxes allow);
        # the scale reported is the progress along the command actually made
        jac = jacobian_rows(ctrl, q)
        along = ((jac[0][0] * planar[0] + jac[0][1] * planar[1] + jac[0][2] * planar[2]) * r_dot
                 + (jac[1][0] * planar[0] + jac[1][1] * planar[1] + jac[1][2] * planar[2])
                 * z_dot) / (r_dot * r_dot + z_dot * z_dot)
        if along < 0.0:
            planar = [min(max(0.0, lo[i]), hi[i]) for i in range(3)]
            deviated = limited and any(v != 0.0 for v in planar)
            along = 0.0
        scale = min(scale, along)
    # Cartesian mode: s·slew_rate is within the slew box but for rounding; clip it there
    if couple_slew and not deviated:
        slew = scale * slew_rate
        slew = slew_lo if slew_lo > slew else slew  # min(max(·, slew_lo), slew_hi)
        if slew_hi < slew:
            slew = slew_hi
    else:
        slew = slew_fixed
    v0, v1, v2 = planar
    speeds = (slew, v0, v1, v2)
    # every value finite (a comparison is False for NaN)
    if not (-_INF < slew < _INF and -_INF < v0 < _INF and -_INF < v1 < _INF
            and -_INF < v2 < _INF and -_INF < scale < _INF):
        speeds, scale, singular = (0.0, 0.0, 0.0, 0.0), 0.0, True
    saturated = (_at_limit(speeds[0], speed_boxes[0]), _at_limit(speeds[1], speed_boxes[1]),
                 _at_limit(speeds[2], speed_boxes[2]), _at_limit(speeds[3], speed_boxes[3]))
    blocked = (_blocked(slew_rate, speed_boxes[0]), _blocked(wanted[0], speed_boxes[1]),
               _blocked(wanted[1], speed_boxes[2]), _blocked(wanted[2], speed_boxes[3]))
    accel_hit = False
    if state is not None:
        if limited:
            prev = state.speed
            for i, reach_lo, reach_hi in reach:
                change = speeds[i] - prev[i]
                if (change >= (reach_hi - prev[i]) * AT_LIMIT
                        or -change >= (prev[i] - reach_lo) * AT_LIMIT):
                    accel_hit = True
                    break
        state.speed[:] = speeds
        if ctrl.valve_model:
            advance_valves(ctrl, state, speeds, ctrl.dt)
    return _new_result(StepResult, (speeds, scale, saturated, blocked, singular, d3_sched,
                                    pump_limited, accel_hit, deviated))


def _line_rows(jac: tuple[tuple[float, ...], tuple[float, ...]], r_dot: float, z_dot: float
               ) -> tuple[tuple[tuple[float, ...], tuple[float, ...]], tuple[float, float]]:
    """The least-squares problem of a command no joint speeds can follow: the tip velocity's
    components along the command u and across it, J q̇ ≈ (|ẋ| u), the across one weighted by
    :data:`OFF_LINE_WEIGHT` (the tip brakes its motion off the line first, then makes what
    progress it can). Returns (rows, target) for :func:`box_least_squares`; the plain rows
    and the command for a zero planar command."""
    speed = math.sqrt(r_dot * r_dot + z_dot * z_dot)
    if speed == 0.0:
        return jac, (r_dot, z_dot)
    ur, uz = r_dot / speed, z_dot / speed
    along = tuple(ur * jac[0][k] + uz * jac[1][k] for k in range(3))
    across = tuple(OFF_LINE_WEIGHT * (uz * jac[0][k] - ur * jac[1][k]) for k in range(3))
    return (along, across), (speed, 0.0)


def _pump_shrink(planar: list[float], lo: tuple[float, ...], hi: tuple[float, ...],
                 dpos: list[float] | None, dneg: list[float] | None, flow: float,
                 slew_term: float) -> tuple[list[float], bool]:
    """``planar`` moved towards each box's smallest speed until the pump can feed it (the
    flow is linear along that segment). Returns (speeds, pump_limited)."""
    if dpos is None:
        return planar, False
    dneg = cast("list[float]", dneg)  # set with dpos (both the pump's, or both None)
    least = [min(max(0.0, lo[i]), hi[i]) for i in range(3)]

    def used(v: list[float]) -> float:
        total = slew_term
        for i in range(3):
            total += dpos[i + 1] * v[i] if v[i] > 0.0 else -dneg[i + 1] * v[i]
        return total

    full, floor = used(planar), used(least)
    if full <= flow:
        return planar, False
    if floor >= flow:  # the pump cannot even feed the slowest speeds the bounds allow
        factor = flow / floor if floor > 0.0 else 0.0
        return [v * factor for v in least], True
    sigma = (flow - floor) / (full - floor)
    return [least[i] + sigma * (planar[i] - least[i]) for i in range(3)], True
