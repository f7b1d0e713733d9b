"""Speed boxes: the speed a joint may have at its position (braking before the limits, the
taper), and the speeds one step can reach from the last (the ramps).

Part of :mod:`boomtool.core.control` (see its docstring for the law).
"""

from __future__ import annotations

import math
from typing import Literal

from boomtool.core.control.constants import AT_LIMIT, CREEP

#: One joint's ``Controller.box_params``: (lower, upper, speed_neg, speed_pos, True,
#: deceleration limit, its step b·dt, braking_reach lo, hi) with an acceleration limit,
#: (lower, upper, speed_neg, speed_pos, False, braking_zone, dt) without.
BoxParams = (tuple[float, float, float, float, Literal[True], float, float, float, float]
             | tuple[float, float, float, float, Literal[False], float, float])


def _box(params: BoxParams, pos: float) -> tuple[float, float]:
    """:func:`speed_box` of one joint at position ``pos`` from its ``Controller.box_params``."""
    if params[4]:
        lower, upper, neg, top, _, accel, step, reach_lo, reach_hi = params
        to_upper = upper - pos
        to_lower = pos - lower
        lo = (-neg if to_lower >= reach_lo
              else -min(neg, braking_speed(to_lower, accel, step)))
        hi = (top if to_upper >= reach_hi
              else min(top, braking_speed(to_upper, accel, step)))
        return lo, hi
    lower, upper, neg, top, _, width, dt = params
    to_upper = upper - pos
    to_lower = pos - lower
    # _taper of both sides, written out (this runs for every joint in every step)
    if to_lower <= 0.0:
        t_lo = 0.0
    elif width <= 0.0 or to_lower >= width:
        t_lo = 1.0
    else:
        t_lo = max(to_lower / width, CREEP)
    if to_upper <= 0.0:
        t_hi = 0.0
    elif width <= 0.0 or to_upper >= width:
        t_hi = 1.0
    else:
        t_hi = max(to_upper / width, CREEP)
    lo, hi = neg * t_lo, top * t_hi
    if to_lower < lo * dt:  # reach: at most to the limit in this period
        lo = to_lower / dt if to_lower > 0.0 else 0.0
    if to_upper < hi * dt:
        hi = to_upper / dt if to_upper > 0.0 else 0.0
    return -lo, hi


def braking_speed(distance: float, accel: float, step: float) -> float:
    """Largest speed [rad/s | m/s] from which a joint ``distance`` from its limit still stops
    before it when each step of the control period dt lowers the speed by at most ``step`` =
    a·dt and moves the joint by dt × its new speed (≈ √(2 a d), slightly below).

    From speed v the joint covers D(v) = dt·Σ_j max(v − j·a·dt, 0), piecewise linear in v with
    D(m·a·dt) = a·dt²·m(m+1)/2; v is D's inverse at ``distance``. Since D(v) = dt·v + D(v − a·dt),
    a joint at its bound can brake by a·dt and be within the next step's bound."""
    if distance <= 0.0:
        return 0.0
    dt = step / accel
    unit = step * dt  # a·dt²
    m = math.floor(0.5 * (math.sqrt(1.0 + 8.0 * distance / unit) - 1.0))
    return (distance / dt + 0.5 * step * m * (m + 1)) / (m + 1)


def _braking_distance(speed: float, step: float, dt: float) -> float:
    """D(v) = dt·Σ_j max(v − j·step, 0): how far a joint at ``speed`` moves while braking."""
    m = math.floor(speed / step)
    return dt * ((m + 1) * speed - 0.5 * step * m * (m + 1))


def reachable_speeds(prev: float, up: float, down: float) -> tuple[float, float]:
    """(lo, hi): the speeds one step can reach from ``prev`` when |speed| may grow by at most
    ``up`` = a·dt and shrink by at most ``down`` = b·dt per step [rad/s | m/s].

    Towards zero the speed falls at b; past zero it grows again at a for the rest of the
    period: from prev ≥ 0 the lowest speed is prev − down if that is ≥ 0, else
    −up·(1 − prev/down) (continuous in prev; prev − up when a = b). Mirrored for prev < 0."""
    if prev >= 0.0:
        lo = prev - down if prev >= down else -up * (1.0 - prev / down)
        return lo, prev + up
    hi = prev + down if -prev >= down else up * (1.0 + prev / down)
    return prev - up, hi


def _blocked(wanted: float, box: tuple[float, float]) -> bool:
    return (wanted > 0.0 and box[1] == 0.0) or (wanted < 0.0 and box[0] == 0.0)


def _at_limit(value: float, box: tuple[float, float]) -> bool:
    lo, hi = box
    return (value > 0.0 and hi > 0.0 and value >= hi * AT_LIMIT) or (
        value < 0.0 and lo < 0.0 and value <= lo * AT_LIMIT)
