"""The faster stateful control step gives the same numbers, bit for bit: line_saturation and
speed_box against the straightforward code they replaced (kept here as the reference), the
pump's scalar displacement against the general one, the simulation loop's direct call against
the strategy path, the series builder against np.array, and verify's step sequences against
their numpy form. (benchmarks/sim_digest.py and bench_control.py --identical-to compare whole
runs against an older revision.)"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.verify import back_to_back as verify
from boomtool.core import simulate as sim
from boomtool.core.control import (
    FEASIBLE_EPS,
    NULL_EPS,
    PARALLEL_EPS,
    Controller,
    StepState,
    braking_speed,
    control_step,
    line_saturation,
    speed_box,
)
from boomtool.core.hydraulics import CylinderGeometry
from boomtool.core.schedule import make_schedule

from .conftest import BOOMS


def _line_saturation_reference(p, n, lo, hi, lambda_pref, s_min=0.0, s_max=1.0,  # noqa: C901
                               half_planes=None, strict=False):
    """line_saturation as it was: every (lower, upper) pair in order."""
    lower, upper = [], []
    s_best, s_low, feasible = s_max, s_min, True
    for i in range(len(p)):
        pi, ni = p[i], n[i]
        if -NULL_EPS <= ni <= NULL_EPS:
            if pi > 0.0:
                top, bottom = hi[i] / pi, lo[i] / pi
            elif pi < 0.0:
                top, bottom = lo[i] / pi, hi[i] / pi
            else:
                if lo[i] > 0.0 or hi[i] < 0.0:
                    feasible = False
                continue
            if top < s_best:
                s_best = top
            if bottom > s_low:
                s_low = bottom
            continue
        b = -pi / ni
        size = 1.0 + abs(b)
        if ni > 0.0:
            lower.append((lo[i] / ni, b, size))
            upper.append((hi[i] / ni, b, size))
        else:
            lower.append((hi[i] / ni, b, size))
            upper.append((lo[i] / ni, b, size))
    for alpha, beta, gamma in half_planes or ():
        if -NULL_EPS <= beta <= NULL_EPS:
            if alpha > 0.0 and gamma / alpha < s_best:
                s_best = gamma / alpha
            elif alpha < 0.0 and gamma / alpha > s_low:
                s_low = gamma / alpha
            elif alpha == 0.0 and gamma < 0.0:
                feasible = False
        elif beta > 0.0:
            upper.append((gamma / beta, -alpha / beta, 1.0 + abs(alpha / beta)))
        else:
            lower.append((gamma / beta, -alpha / beta, 1.0 + abs(alpha / beta)))
    if strict:
        lam0_lo = max((a for a, _, _ in lower), default=-math.inf)
        lam0_hi = min((a for a, _, _ in upper), default=math.inf)
        lam = min(max(lambda_pref, lam0_lo), lam0_hi)
        for a, b, _ in lower:
            if b > 0.0 and (lam - a) / b < s_best:
                s_best = (lam - a) / b
        for a, b, _ in upper:
            if b < 0.0 and (a - lam) / -b < s_best:
                s_best = (a - lam) / -b
        return max(s_best, 0.0), lam, True
    for a_lo, b_lo, m_lo in lower:
        for a_hi, b_hi, m_hi in upper:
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
                feasible = False
    if not feasible or not s_low <= s_best + FEASIBLE_EPS * (1.0 + min(abs(s_best), 1e300)):
        return s_min, 0.0, False
    if s_best < s_low:
        s_best = s_low
    lam_lo, lam_hi = -math.inf, math.inf
    for a, b, _ in lower:
        line = a + b * s_best
        if line > lam_lo:
            lam_lo = line
    for a, b, _ in upper:
        line = a + b * s_best
        if line < lam_hi:
            lam_hi = line
    if lam_lo > lam_hi:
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


def _value(rng, scale: float) -> float:
    """A random value, often a special one (±0, an exact repeat, a null-vector-sized one)."""
    pick = rng.integers(0, 8)
    if pick == 0:
        return 0.0
    if pick == 1:
        return -0.0
    if pick == 2:
        return float(rng.choice([0.5, -0.5, 1.0, -1.0]))
    if pick == 3:
        return float(rng.uniform(-1.0, 1.0) * NULL_EPS)
    return float(rng.uniform(-scale, scale))


def _bits(values) -> list[str]:
    return [float(v).hex() if isinstance(v, float) else repr(v) for v in values]


def test_line_saturation_is_the_ordered_pair_loop():
    """Boxes containing 0, blocked sides (±0), inverted boxes, null components, half-planes,
    strict, s_min > 0: the same (s, λ, feasible) as every pair in order, bit for bit."""
    rng = np.random.default_rng(7)
    for k in range(8000):
        p = tuple(_value(rng, 2.0) for _ in range(3))
        n = tuple(_value(rng, 1.0) for _ in range(3))
        lo, hi = [], []
        for _ in range(3):
            a, b = -abs(_value(rng, 1.0)), abs(_value(rng, 1.0))
            if rng.random() < 0.15:  # an acceleration box off 0, sometimes inverted
                a, b = sorted(rng.uniform(-1.0, 1.0, 2).tolist(), reverse=rng.random() < 0.3)
            lo.append(a)
            hi.append(b)
        planes = None
        if k % 3 == 0:
            planes = [(_value(rng, 1.0), _value(rng, 1.0), abs(_value(rng, 1.0)))
                      for _ in range(int(rng.integers(1, 9)))]
        s_min = 0.0 if k % 4 else float(rng.uniform(0.0, 0.5))
        s_max = 1.0 if k % 5 else float(rng.choice([0.0, 0.3, 1.0]))
        strict = k % 11 == 0
        args = (p, n, tuple(lo), tuple(hi), _value(rng, 1.0), s_min, s_max, planes, strict)
        assert _bits(line_saturation(*args)) == _bits(_line_saturation_reference(*args)), args


def _speed_box_reference(ctrl, q, index):
    """speed_box written out."""
    pos = q[index]
    to_upper = ctrl.upper[index] - pos
    to_lower = pos - ctrl.lower[index]

    def taper(distance, width):
        if distance <= 0.0:
            return 0.0
        if width <= 0.0 or distance >= width:
            return 1.0
        return max(distance / width, 0.02)

    if ctrl.accel[index] < math.inf:
        accel = ctrl.decel_limits[index]
        step = accel * ctrl.dt
        reach_lo, reach_hi = ctrl.braking_reach[index]
        lo = (-ctrl.speed_neg[index] if to_lower >= reach_lo
              else -min(ctrl.speed_neg[index], braking_speed(to_lower, accel, step)))
        hi = (ctrl.speed_pos[index] if to_upper >= reach_hi
              else min(ctrl.speed_pos[index], braking_speed(to_upper, accel, step)))
        return lo, hi
    width = ctrl.braking_zone[index]
    # the braking zone, never more than reaches the limit in one period (session 12)
    lo = ctrl.speed_neg[index] * taper(to_lower, width)
    hi = ctrl.speed_pos[index] * taper(to_upper, width)
    if to_lower < lo * ctrl.dt:
        lo = to_lower / ctrl.dt if to_lower > 0.0 else 0.0
    if to_upper < hi * ctrl.dt:
        hi = to_upper / ctrl.dt if to_upper > 0.0 else 0.0
    return -lo, hi


@pytest.mark.parametrize("name", ["paper-forwarder", "paper-forwarder-accel"])
def test_speed_box_is_the_formula(name):
    spec = load_spec(BOOMS / f"{name}.yaml")
    ctrl = Controller.from_spec(spec, make_schedule(spec.schedule))
    ctrl = dataclasses.replace(ctrl, braking_zone=(0.0, 0.2, 0.3, 0.1))  # 0: no zone
    rng = np.random.default_rng(3)
    for _ in range(800):
        q = [float(rng.choice([lo, hi, lo + rng.uniform(0, 0.3), hi - rng.uniform(0, 0.3),
                               rng.uniform(lo - 0.1, hi + 0.1)]))
             for lo, hi in zip(ctrl.lower, ctrl.upper, strict=True)]
        for i in range(4):
            assert _bits(speed_box(ctrl, q, i)) == _bits(_speed_box_reference(ctrl, q, i))


def test_scalar_displacement_is_the_general_one():
    rng = np.random.default_rng(5)
    cylinders = [CylinderGeometry(0.8, 1.1, 0.3, 0.01, 0.006),
                 CylinderGeometry(1.0, 1.0, 0.0, 0.02, 0.01)]  # ℓ = 0 at γ = 0
    for cyl in cylinders:
        for theta in [0.0, -0.0, math.pi, *rng.uniform(-4.0, 4.0, 500).tolist()]:
            assert _bits(cyl.displacement_scalar(theta)) == _bits(cyl.displacement(theta))


class _Wrapped(sim.ScheduleStrategy):
    """The schedule law through the Strategy interface (not called directly by the loop)."""


@pytest.mark.parametrize("name", ["paper-forwarder-accel", "truck-loader-offset"])
def test_direct_step_is_the_strategy_step(name):
    """The loop's direct control_step call and series builder give what the method call and
    np.array gave (a planar cycle with the speed profile; a 3-D one with the pump)."""
    spec = load_spec(BOOMS / f"{name}.yaml")
    cycle = spec.cycles[0]
    cycle = dataclasses.replace(cycle, waypoints=cycle.waypoints[:2],
                                slew=None if cycle.slew is None else cycle.slew[:2])
    direct = sim.simulate_cycle(spec, cycle, speed=1.5)
    wrapped = sim.simulate_cycle(spec, cycle, speed=1.5, strategy=_Wrapped)
    assert direct.series.tobytes() == wrapped.series.tobytes()
    assert repr(direct.segments) == repr(wrapped.segments)


def test_series_is_np_array():
    rows = [(0.5, 1, -0.0, True, False, 3), (1e-300, 0, math.inf, False, True, -2)]
    built = sim._series(rows)
    assert built.tobytes() == np.array(rows, dtype=float).tobytes()
    assert sim._series([]).shape == np.array([], dtype=float).shape


def test_memory_sequences_are_the_numpy_loop():
    """verify._memory_sequences without per-step numpy: the lines and step results of the
    numpy loop it replaced (float32 states, np.clip)."""
    spec = load_spec(BOOMS / "paper-forwarder-accel.yaml")
    ctrl = Controller.from_spec(spec, make_schedule(spec.schedule))
    lines: list[str] = []
    expected: list[tuple] = []
    kinds: list[int] = []
    verify._memory_sequences(ctrl, lines, expected, kinds, count=2, length=600, seed=4)
    ref_lines, ref_expected = [], []
    rng = np.random.default_rng(4)
    lower, upper = np.array(ctrl.lower), np.array(ctrl.upper)
    for k in range(2):
        state = StepState()
        ref_lines.append("R")
        q = lower + rng.uniform(0.1, 0.9, 4) * (upper - lower)
        rd = zd = slew = 0.0
        for _ in range(600):
            if rng.random() < 0.02:
                if rng.random() < 0.25:
                    rd = zd = slew = 0.0
                else:
                    heading, mag = rng.uniform(0, 2 * np.pi), rng.uniform(0.0, 2.0)
                    rd, zd = mag * np.cos(heading), mag * np.sin(heading)
                    slew = rng.uniform(-0.6, 0.6)
            qi = tuple(float(v) for v in q.astype(np.float32))
            c = tuple(float(np.float32(v)) for v in (rd, zd, slew))
            ref_lines.append("M " + " ".join(verify._fmt(v) for v in (*qi, *c))
                             + f" {k % 2} {verify._fmt(ctrl.dt)}")
            res = control_step(ctrl, qi, c[0], c[1], c[2], bool(k % 2), state)
            ref_expected.append((*res.joint_speed, res.scale))
            q = np.clip(np.array(qi) + ctrl.dt * np.array(res.joint_speed), lower, upper)
    assert lines == ref_lines
    assert [_bits(e) for e in expected] == [_bits(e) for e in ref_expected]
    assert kinds == [1] + [0] * 600 + [1] + [0] * 600
