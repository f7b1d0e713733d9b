"""Extension schedules d3(r, z): the paper's two-circle zones and a smooth look-up table.

Every schedule answers value and gradient in one call: ``evaluate(r, z) -> ScheduleValue`` with
d3 [m] and (f, g) = (∂d3/∂r, ∂d3/∂z) [m/m], vectorised over arrays of the same shape, plus a
scalar ``evaluate_scalar`` for the control loop.

Two-circle zones (paper eqs. 16-22, eq. 22 corrected, see docs): in the zone i picked by the side
of z = z_c, ρ = |(r, z) − (r_i, z_c)|, t = (ρ − p)/q with p, q the band's centre and half-width,
h(t) = ½ (1 + 3t/2 − t³/2) for |t| ≤ 1 (0 below, 1 above), d3 = d3_low + (d3_high − d3_low) h,
dh/dρ = 3/(4q) (1 − t²), f = Δ dh/dρ (r − r_i)/ρ, g = Δ dh/dρ (z − z_c)/ρ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from boomtool.core.spec import CircleSchedule, CircleZone, ScheduleSpec, TableSchedule


@dataclass(frozen=True)
class ScheduleValue:
    """d3 [m] and its gradient f = ∂d3/∂r, g = ∂d3/∂z [1]; arrays of the input's shape."""

    d3: np.ndarray
    d3_dr: np.ndarray
    d3_dz: np.ndarray


def smoothstep_cubic(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """h(t) = ½(1 + 3t/2 − t³/2) on [−1, 1] clipped outside, and dh/dt (0 outside)."""
    t = np.asarray(t, dtype=float)
    inside = np.abs(t) < 1.0
    tc = np.clip(t, -1.0, 1.0)
    h = 0.5 * (1.0 + 1.5 * tc - 0.5 * tc**3)
    dh = np.where(inside, 0.75 * (1.0 - tc * tc), 0.0)
    return h, dh


class CircleZonesSchedule:
    """The paper's two-circle zones with the cubic transition of eq. 17."""

    def __init__(self, spec: CircleSchedule):
        self.spec = spec
        self._zones = (spec.upper, spec.lower)
        self._span = spec.d3_high - spec.d3_low

    def value_range(self) -> tuple[float, float]:
        """(min, max) of d3 over the whole plane [m]: the cubic stays between its ends."""
        return min(self.spec.d3_low, self.spec.d3_high), max(self.spec.d3_low, self.spec.d3_high)

    def zone_for(self, z: float) -> CircleZone:
        return self.spec.upper if z >= self.spec.z_c else self.spec.lower

    def evaluate(self, r: np.ndarray, z: np.ndarray) -> ScheduleValue:
        r, z = np.broadcast_arrays(np.asarray(r, dtype=float), np.asarray(z, dtype=float))
        upper = z >= self.spec.z_c
        rc = np.where(upper, self.spec.upper.r_centre, self.spec.lower.r_centre)
        lo = np.where(upper, self.spec.upper.rho_min, self.spec.lower.rho_min)
        hi = np.where(upper, self.spec.upper.rho_max, self.spec.lower.rho_max)
        dr, dz = r - rc, z - self.spec.z_c
        rho = np.hypot(dr, dz)
        p, q = 0.5 * (hi + lo), 0.5 * (hi - lo)
        h, dh_dt = smoothstep_cubic((rho - p) / q)
        d3 = self.spec.d3_low + self._span * h
        slope = self._span * dh_dt / q  # dd3/dρ
        with np.errstate(invalid="ignore", divide="ignore"):
            f = np.where(rho > 0, slope * dr / rho, 0.0)
            g = np.where(rho > 0, slope * dz / rho, 0.0)
        return ScheduleValue(d3, f, g)

    def evaluate_scalar(self, r: float, z: float) -> tuple[float, float, float]:
        """(d3, f, g) for one point, with math only (the control loop's fast path)."""
        s = self.spec
        zone = s.upper if z >= s.z_c else s.lower
        dr, dz = r - zone.r_centre, z - s.z_c
        rho = math.hypot(dr, dz)
        q = 0.5 * (zone.rho_max - zone.rho_min)
        t = (rho - 0.5 * (zone.rho_max + zone.rho_min)) / q
        if t <= -1.0:
            return s.d3_low, 0.0, 0.0
        if t >= 1.0:
            return s.d3_high, 0.0, 0.0
        d3 = s.d3_low + self._span * 0.5 * (1.0 + 1.5 * t - 0.5 * t * t * t)
        slope = self._span * 0.75 * (1.0 - t * t) / q
        if rho <= 0.0:
            return d3, 0.0, 0.0
        return d3, slope * dr / rho, slope * dz / rho


class TableLookupSchedule:
    """d3 on a regular (r, z) grid, interpolated by a bicubic spline (C² inside the grid), so the
    gradient the control law uses is continuous. Inputs outside the grid are clipped to it."""

    def __init__(self, spec: TableSchedule):
        self.spec = spec
        self.r_axis = np.asarray(spec.r_axis, dtype=float)
        self.z_axis = np.asarray(spec.z_axis, dtype=float)
        values = np.asarray(spec.values, dtype=float)
        from scipy.interpolate import RectBivariateSpline  # where used: bench_cli_start.py

        self._spline = RectBivariateSpline(self.r_axis, self.z_axis, values, kx=3, ky=3, s=0)

    def value_range(self) -> None:
        """Not known in closed form (a bicubic spline may overshoot its nodes)."""
        return None

    def _clip(self, r: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rc = np.clip(r, self.r_axis[0], self.r_axis[-1])
        zc = np.clip(z, self.z_axis[0], self.z_axis[-1])
        return rc, zc, (rc != r) | (zc != z)

    def evaluate(self, r: np.ndarray, z: np.ndarray) -> ScheduleValue:
        r, z = np.broadcast_arrays(np.asarray(r, dtype=float), np.asarray(z, dtype=float))
        rc, zc, outside = self._clip(r, z)
        d3 = self._spline.ev(rc, zc)
        f = np.where(outside & (rc != r), 0.0, self._spline.ev(rc, zc, dx=1))
        g = np.where(outside & (zc != z), 0.0, self._spline.ev(rc, zc, dy=1))
        return ScheduleValue(d3, f, g)

    def evaluate_scalar(self, r: float, z: float) -> tuple[float, float, float]:
        v = self.evaluate(np.array(r), np.array(z))
        return float(v.d3), float(v.d3_dr), float(v.d3_dz)


Schedule = CircleZonesSchedule | TableLookupSchedule


def make_schedule(spec: ScheduleSpec) -> Schedule:
    """The evaluator of a schedule spec."""
    if isinstance(spec, CircleSchedule):
        return CircleZonesSchedule(spec)
    return TableLookupSchedule(spec)
