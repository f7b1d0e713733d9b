"""Schedule tables for the ECU: their data model, error bounds, fixed-point formats, and the
numpy twins of the generated lookup code (the grid and node values are chosen in
:mod:`boomtool.core.table_design`).

Layout: three tables on one evenly spaced (r, z) grid, d3 [m] and its gradient f = ∂d3/∂r,
g = ∂d3/∂z [1], each stored r-major: ``table[ir * nz + iz]`` (z varies fastest). The gradient
tables are sampled from the schedule's analytic gradient, not differentiated from the d3 table.

Lookup semantics (the C mirrors them): one index search (prelookup) per (r, z) feeds all three
tables; inputs are clipped to the grid; a NaN input gives cell 0 with weight 0 (the table's
corner value) and raises the NaN flag; ±inf clip to the nearest edge. The interpolated d3 is
clipped to ``d3_clip``, a range that holds the schedule (a no-op for sampled node values; for
minimax node values it can only move d3 closer to the schedule).

Error bound of bilinear interpolation of a C² function on a cell: h_r²/8·max|∂²/∂r²| +
h_z²/8·max|∂²/∂z²| (plus a mixed term that vanishes at the nodes and is covered by measuring the
achieved error on a dense sample, which we also report).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from boomtool.core.schedule import Schedule

if TYPE_CHECKING:
    from boomtool.core.schedule import ScheduleValue

#: Bytes per table entry for each storage type.
ENTRY_BYTES = {"float32": 4, "int16": 2}
TABLE_NAMES: tuple[str, ...] = ("d3", "d3_dr", "d3_dz")

FLAG_NAN = 1
FLAG_CLIPPED = 2

#: The float type the numpy twins of the lookups compute in (np.float32 as the C, or np.float64).
FloatType = type[np.float32] | type[np.float64]


@dataclass(frozen=True)
class Axis:
    """Evenly spaced axis: ``start + i * step`` for i in 0..count-1 [m]."""

    start: float
    step: float
    count: int

    @property
    def stop(self) -> float:
        return self.start + self.step * (self.count - 1)

    @property
    def values(self) -> np.ndarray:
        return self.start + self.step * np.arange(self.count)


@dataclass(frozen=True)
class QFormat:
    """Signed 16-bit fixed point with ``frac_bits`` fractional bits: value = raw / 2**frac_bits,
    rounded to nearest (ties away from zero)."""

    frac_bits: int

    @property
    def scale(self) -> float:
        return float(2**self.frac_bits)

    @property
    def lsb(self) -> float:
        return 1.0 / self.scale

    @property
    def name(self) -> str:
        return f"Q{15 - self.frac_bits}.{self.frac_bits}"

    def quantise(self, values: np.ndarray) -> np.ndarray:
        raw = np.sign(values) * np.floor(np.abs(values) * self.scale + 0.5)
        quantised: np.ndarray = np.clip(raw, -32767, 32767).astype(np.int16)
        return quantised


def q_format_for(values: np.ndarray, headroom: float = 1.0) -> QFormat:
    """The finest Q format whose range holds max|values|·headroom (|raw| ≤ 32767)."""
    peak = float(np.max(np.abs(values))) * headroom
    frac = 15
    while frac > 0 and peak * 2**frac > 32767:
        frac -= 1
    return QFormat(frac)


@dataclass(frozen=True)
class ScheduleTables:
    """Tables (float64 values, shape (nr, nz)) and their error figures.

    a_priori_bound_m: the h²/8 curvature bound of bilinear interpolation of sampled values at
    this grid [m]; error_bound_m: the bound claimed for the d3 lookup against the exact schedule
    (the a-priori bound for sampled nodes, the certified one for minimax nodes, see
    :mod:`boomtool.core.table_design`) [m]; achieved_error_m: the largest |lookup − schedule|
    measured on a dense off-node sample (float64) [m]; achieved_gradient_error: the same for f
    and g [1]. jump_cells: (nr − 1, nz − 1) bool, the cells across which the schedule itself
    jumps (two-circle zones with different centres meet discontinuously left of their
    centres); no interpolation bound holds there, so the errors above and the verification's
    comparison with the exact schedule leave them out. node_values: ``sampled`` or
    ``minimax``; d3_range: (min, max) [m] the lookup clips d3 to, a range that holds the
    schedule everywhere on the grid (None: the d3 table's own range).
    """

    r: Axis
    z: Axis
    d3: np.ndarray
    d3_dr: np.ndarray
    d3_dz: np.ndarray
    a_priori_bound_m: float
    achieved_error_m: float
    achieved_gradient_error: float
    jump_cells: np.ndarray | None = None
    node_values: str = "sampled"
    d3_range: tuple[float, float] | None = None
    certified_bound_m: float | None = None

    @property
    def jump_count(self) -> int:
        return 0 if self.jump_cells is None else int(self.jump_cells.sum())

    @property
    def error_bound_m(self) -> float:
        return self.a_priori_bound_m if self.certified_bound_m is None else self.certified_bound_m

    @property
    def d3_clip(self) -> tuple[float, float]:
        if self.d3_range is not None:
            return self.d3_range
        return float(np.min(self.d3)), float(np.max(self.d3))

    def table(self, name: str) -> np.ndarray:
        return {"d3": self.d3, "d3_dr": self.d3_dr, "d3_dz": self.d3_dz}[name]

    @property
    def cells(self) -> int:
        return self.r.count * self.z.count


def curvature(schedule: Schedule, r_range: tuple[float, float], z_range: tuple[float, float],
              samples: int = 400) -> tuple[float, float]:
    """max|∂²d3/∂r²| and max|∂²d3/∂z²| [1/m] from central differences of the analytic gradient."""
    r = np.linspace(*r_range, samples)
    z = np.linspace(*z_range, samples)
    rr, zz = np.meshgrid(r, z, indexing="ij")
    v = schedule.evaluate(rr, zz)
    f_rr = np.abs(np.diff(v.d3_dr, axis=0)) / (r[1] - r[0])
    f_zz = np.abs(np.diff(v.d3_dz, axis=1)) / (z[1] - z[0])
    return float(f_rr.max()), float(f_zz.max())


def a_priori_bound(curv: tuple[float, float], hr: float, hz: float) -> float:
    return hr * hr / 8.0 * curv[0] + hz * hz / 8.0 * curv[1]


def find_jump_cells(schedule: Schedule, r: Axis, z: Axis, sub: int = 12) -> np.ndarray:
    """Cells where d3 changes between neighbouring sub-samples by more than its gradient can
    explain (a factor 1.5 over max|∇d3|·spacing + 0.5 mm): a discontinuity of the schedule."""
    rs = np.linspace(r.start, r.stop, (r.count - 1) * sub + 1)
    zs = np.linspace(z.start, z.stop, (z.count - 1) * sub + 1)
    rr, zz = np.meshgrid(rs, zs, indexing="ij")
    v = schedule.evaluate(rr, zz)
    grad = np.hypot(v.d3_dr, v.d3_dz)
    jumps = np.zeros((r.count - 1, z.count - 1), dtype=bool)
    for axis, h in ((0, rs[1] - rs[0]), (1, zs[1] - zs[0])):
        step = np.abs(np.diff(v.d3, axis=axis))
        g = np.maximum(grad[:-1, :] if axis == 0 else grad[:, :-1],
                       grad[1:, :] if axis == 0 else grad[:, 1:])
        bad = step > 1.5 * g * h + 5e-4
        ii, jj = np.nonzero(bad)
        jumps[np.minimum(ii // sub, r.count - 2), np.minimum(jj // sub, z.count - 2)] = True
    return jumps


def _cells_touching(axis: Axis, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The (one or two) cell indices whose closed interval holds x: two on a node line."""
    t = (np.clip(np.asarray(x, dtype=float), axis.start, axis.stop) - axis.start) / axis.step
    k = np.rint(t)
    on_node = np.abs(t - k) < 1e-9
    inside = np.clip(np.floor(t), 0, axis.count - 2)
    lo = np.where(on_node, np.clip(k - 1, 0, axis.count - 2), inside).astype(np.int64)
    hi = np.where(on_node, np.clip(k, 0, axis.count - 2), inside).astype(np.int64)
    return lo, hi


def in_jump_cell(tables: ScheduleTables, r: np.ndarray, z: np.ndarray) -> np.ndarray:
    """True for points all of whose table cells (a point on a cell edge belongs to each cell it
    bounds) hold a schedule jump or neighbour one."""
    if tables.jump_cells is None or not tables.jump_cells.any():
        return np.zeros(np.shape(r), dtype=bool)
    from scipy.ndimage import binary_dilation

    near = binary_dilation(tables.jump_cells, iterations=1)
    r_lo, r_hi = _cells_touching(tables.r, r)
    z_lo, z_hi = _cells_touching(tables.z, z)
    all_near: np.ndarray = (near[r_lo, z_lo] & near[r_lo, z_hi] & near[r_hi, z_lo]
                            & near[r_hi, z_hi])
    return all_near


def prelookup(axis: Axis, x: np.ndarray, dtype: FloatType = np.float32
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index, weight and flags of the index search along one axis, as the C computes them.

    x → t = (x − start)·(1/step) in ``dtype``; NaN → (0, 0, NAN); t clipped to [0, count − 1];
    i = floor(t) limited to count − 2; w = t − i.
    """
    x = np.asarray(x)
    nan = np.isnan(x)
    start = dtype(axis.start)
    inv = dtype(1.0 / axis.step)
    with np.errstate(invalid="ignore", over="ignore"):
        t = (np.where(nan, start, x).astype(dtype) - start) * inv
    top = dtype(axis.count - 1)
    clipped = (t < 0) | (t > top)
    t = np.clip(t, dtype(0), top)
    i = np.minimum(np.floor(t).astype(np.int64), axis.count - 2)
    w = (t - i.astype(dtype)).astype(dtype)
    flags = np.where(nan, FLAG_NAN, np.where(clipped, FLAG_CLIPPED, 0))
    w = np.where(nan, dtype(0), w)
    i = np.where(nan, 0, i)
    return i, w, flags


def bilinear_lookup(tables: ScheduleTables, r: np.ndarray, z: np.ndarray,
                    dtype: FloatType = np.float32
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(d3, f, g, flags) by one prelookup feeding three bilinear interpolations, in ``dtype``
    arithmetic with the C's order of operations: v0 = a + wz·(b − a) along z, then along r."""
    ir, wr, fr = prelookup(tables.r, r, dtype)
    iz, wz, fz = prelookup(tables.z, z, dtype)
    out = []
    for name in TABLE_NAMES:
        t = tables.table(name).astype(dtype)
        a, b = t[ir, iz], t[ir, iz + 1]
        c, d = t[ir + 1, iz], t[ir + 1, iz + 1]
        v0 = a + wz * (b - a)
        v1 = c + wz * (d - c)
        out.append((v0 + wr * (v1 - v0)).astype(dtype))
    lo, hi = (dtype(v) for v in tables.d3_clip)
    d3 = np.minimum(np.maximum(out[0], lo), hi).astype(dtype)
    return d3, out[1], out[2], (fr | fz)


def law_lookup(tables: ScheduleTables, r: np.ndarray, z: np.ndarray,
               dtype: FloatType = np.float32
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(d3, f, g, flags) as the control step's schedule (C ``<prefix>_schedule_law``): d3 as
    :func:`bilinear_lookup` gives it, and (f, g) the gradient of that bilinear d3 surface itself
    from the cell's four nodes, f = (v1 − v0)/h_r, g = ((b − a) + w_r((d − c) − (b − a)))/h_z,
    zero where the d3 clip is active. Only the d3 table is read, so an edited d3 table keeps the
    law consistent (the gradient the step uses is the gradient of the d3 it tracks)."""
    ir, wr, fr = prelookup(tables.r, r, dtype)
    iz, wz, fz = prelookup(tables.z, z, dtype)
    t = tables.d3.astype(dtype)
    a, b = t[ir, iz], t[ir, iz + 1]
    c, d = t[ir + 1, iz], t[ir + 1, iz + 1]
    v0 = a + wz * (b - a)
    v1 = c + wz * (d - c)
    d3 = (v0 + wr * (v1 - v0)).astype(dtype)
    f = ((v1 - v0) * dtype(1.0 / tables.r.step)).astype(dtype)
    g = (((b - a) + wr * ((d - c) - (b - a))) * dtype(1.0 / tables.z.step)).astype(dtype)
    lo, hi = (dtype(v) for v in tables.d3_clip)
    clipped = (d3 < lo) | (d3 > hi)
    d3 = np.minimum(np.maximum(d3, lo), hi).astype(dtype)
    f = np.where(clipped, dtype(0), f).astype(dtype)
    g = np.where(clipped, dtype(0), g).astype(dtype)
    return d3, f, g, (fr | fz)


@dataclass(frozen=True)
class FixedTables:
    """int16 versions of the three tables with their Q formats; the weight format is Q15."""

    raw: dict[str, np.ndarray]
    formats: dict[str, QFormat]
    d3_clip_raw: tuple[int, int]


def fixed_tables(tables: ScheduleTables) -> FixedTables:
    """int16 tables; each Q format holds both its table and (for d3) the clip range."""
    raw, formats = {}, {}
    clip = np.array(tables.d3_clip)
    for name in TABLE_NAMES:
        values = tables.table(name)
        fmt = q_format_for(np.append(values, clip) if name == "d3" else values)
        formats[name] = fmt
        raw[name] = fmt.quantise(values)
    lo, hi = (int(v) for v in formats["d3"].quantise(clip))
    return FixedTables(raw, formats, (lo, hi))


WEIGHT_ONE = 32768  # Q15 weight of 1.0
#: Largest span of an int16 grid axis [mm]: keeps every product of the integer lookup in 32 bits.
MAX_SPAN_MM = 65535


def round_q15(num: np.ndarray) -> np.ndarray:
    """round(num / 2^15), ties towards +inf, as the C's ``round_q15`` (an unsigned shift of the
    offset value): floor((num + 2^14) / 2^15)."""
    return (np.asarray(num, dtype=np.int64) + (1 << 14)) >> 15


@dataclass(frozen=True)
class FixedAxis:
    """Constants of the division-free integer index search along one axis (mm).

    i = (u·mul) >> s with mul = floor(2^s / step), s = 16 > log2(span), is floor(u / step) or
    one less (u·mul < 2^32 because the span is below 2^16): one correction (if the remainder
    e = u − i·step reaches step, i + 1) makes it exact, which :func:`fixed_axis` checks for
    every u. Weight of the remainder: (e·wmul + 2^15) >> 16, wmul = round(2^31 / step). With a
    power-of-two step 2^shift: i = u >> shift, weight e << (15 − shift) (shift is None
    otherwise)."""

    name: str
    start: int
    step: int
    count: int
    span: int
    s: int
    mul: int
    wmul: int
    shift: int | None

    def index_weight(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        u = np.asarray(u, dtype=np.int64)
        if self.shift is not None:
            i = np.minimum(u >> self.shift, self.count - 2)
            return i, (u - (i << self.shift)) << (15 - self.shift)
        i = (u * self.mul) >> self.s
        i = np.where(u - i * self.step >= self.step, i + 1, i)
        i = np.minimum(i, self.count - 2)
        e = u - i * self.step
        return i, (e * self.wmul + (1 << 15)) >> 16


def fixed_axis(axis: Axis, name: str) -> FixedAxis:
    """The integer index-search constants for ``axis`` (on whole mm); ExportError if the axis
    spans more than :data:`MAX_SPAN_MM` or the multiply-shift is not exact for every u."""
    from boomtool.core.errors import ExportError

    start, step = round(axis.start * 1000.0), round(axis.step * 1000.0)
    span = step * (axis.count - 1)
    if span > MAX_SPAN_MM or step < 1:
        raise ExportError(f"the int16 lookup's {name} axis spans {span / 1000.0:.3f} m (step "
                          f"{step} mm); the integer arithmetic needs at most "
                          f"{MAX_SPAN_MM / 1000.0:.3f} m per axis")
    if abs(start) + span >= 2**31 - 1:
        raise ExportError(f"the int16 lookup's {name} axis starts at {start} mm, out of int32")
    shift = step.bit_length() - 1 if step & (step - 1) == 0 and step <= WEIGHT_ONE else None
    s = 16
    mul = (1 << s) // step
    wmul = ((1 << 31) + step // 2) // step
    out = FixedAxis(name, start, step, axis.count, span, s, mul, wmul, shift)
    u = np.arange(span + 1, dtype=np.int64)
    i, _ = out.index_weight(u)
    if (np.any(i != np.minimum(u // step, axis.count - 2)) or int(span) * mul >= 2**32
            or step * wmul >= 2**32):
        raise ExportError(f"no exact 32-bit multiply-shift index search for the {name} axis "
                          f"(step {step} mm, span {span} mm)")
    return out


def fixed_prelookup(axis: Axis, x_mm: np.ndarray, step_mm: int, start_mm: int,
                    name: str = "grid") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integer index search (the C's twin): input in mm (int32), cell index and Q15 weight."""
    fa = fixed_axis(axis, name)
    assert (fa.step, fa.start) == (step_mm, start_mm)
    x = np.asarray(x_mm, dtype=np.int64)
    u = x - start_mm
    clipped = (u < 0) | (u > fa.span)
    u = np.clip(u, 0, fa.span)
    i, w = fa.index_weight(u)
    return i, w, np.where(clipped, FLAG_CLIPPED, 0)


def fixed_lookup(tables: ScheduleTables, fixed: FixedTables, r_mm: np.ndarray, z_mm: np.ndarray,
                 grid_mm: tuple[int, int, int, int]) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Raw int16 outputs of the fixed-point lookup (the C's integer twin) and the flags.

    grid_mm = (r_start_mm, r_step_mm, z_start_mm, z_step_mm)."""
    ir, wr, fr = fixed_prelookup(tables.r, r_mm, grid_mm[1], grid_mm[0], "r")
    iz, wz, fz = fixed_prelookup(tables.z, z_mm, grid_mm[3], grid_mm[2], "z")
    out = {}
    for name in TABLE_NAMES:
        t = fixed.raw[name].astype(np.int64)
        a, b = t[ir, iz], t[ir, iz + 1]
        c, d = t[ir + 1, iz], t[ir + 1, iz + 1]
        v0 = a + round_q15((b - a) * wz)
        v1 = c + round_q15((d - c) * wz)
        out[name] = v0 + round_q15((v1 - v0) * wr)
    lo, hi = fixed.d3_clip_raw
    out["d3"] = np.clip(out["d3"], lo, hi)
    return out, fr | fz


def fixed_error_bound(tables: ScheduleTables, fixed: FixedTables) -> dict[str, float]:
    """A-priori error of the int16 lookup against the float tables' bilinear value, per table:
    quantisation of the nodes (½ LSB) + three rounded shifts (3 × ½ LSB) + the weight's
    error (1 LSB of Q15: rounding plus the multiply-shift's, times the largest neighbour
    difference, twice)."""
    out = {}
    for name in TABLE_NAMES:
        fmt = fixed.formats[name]
        raw = fixed.raw[name].astype(np.int64)
        diff = max(int(np.max(np.abs(np.diff(raw, axis=0)))),
                   int(np.max(np.abs(np.diff(raw, axis=1)))), 1)
        lsb = fmt.lsb
        out[name] = lsb * (0.5 + 1.5) + 2 * (1.0 / WEIGHT_ONE) * diff * lsb
    return out


def grid_in_mm(tables: ScheduleTables) -> tuple[int, int, int, int]:
    """The grid in integer millimetres (r_start, r_step, z_start, z_step) for the fixed-point
    variant; exact because :func:`boomtool.core.table_design.mm_axis` puts the axes on whole
    millimetres."""
    return (round(tables.r.start * 1000.0), round(tables.r.step * 1000.0),
            round(tables.z.start * 1000.0), round(tables.z.step * 1000.0))


class TableTwinSchedule:
    """The exported tables as a :class:`boomtool.core.schedule.Schedule` (float64): the numpy twin
    of the ECU step's schedule (:func:`law_lookup`: d3 from the d3 table, the gradient of that
    surface), used to drive the Python side of back-to-back tests."""

    def __init__(self, tables: ScheduleTables):
        self.tables = tables
        #: the d3 table as nested lists of Python floats, for the scalar path
        self._d3 = tables.d3.astype(np.float64).tolist()
        self._inv_r = 1.0 / tables.r.step
        self._inv_z = 1.0 / tables.z.step
        self._clip = (float(tables.d3_clip[0]), float(tables.d3_clip[1]))

    def evaluate(self, r: np.ndarray, z: np.ndarray) -> ScheduleValue:
        from boomtool.core.schedule import ScheduleValue

        d3, f, g, _ = law_lookup(self.tables, np.asarray(r, dtype=float),
                                 np.asarray(z, dtype=float), dtype=np.float64)
        return ScheduleValue(d3, f, g)

    def evaluate_scalar(self, r: float, z: float) -> tuple[float, float, float]:
        """(d3 [m], f, g) for one point: :func:`law_lookup` in float64 with Python floats (the
        same IEEE operations in the same order, so equal values; about 20x faster than the
        numpy path for a single point, which the control loop calls every step)."""
        ir, wr = _prelookup_scalar(self.tables.r, self._inv_r, r)
        iz, wz = _prelookup_scalar(self.tables.z, self._inv_z, z)
        row, row1 = self._d3[ir], self._d3[ir + 1]
        a, b, c, d = row[iz], row[iz + 1], row1[iz], row1[iz + 1]
        v0 = a + wz * (b - a)
        v1 = c + wz * (d - c)
        d3 = v0 + wr * (v1 - v0)
        lo, hi = self._clip
        if d3 < lo or d3 > hi:
            return min(max(d3, lo), hi), 0.0, 0.0
        return d3, (v1 - v0) * self._inv_r, ((b - a) + wr * ((d - c) - (b - a))) * self._inv_z


def _prelookup_scalar(axis: Axis, inv: float, x: float) -> tuple[int, float]:
    """(i, w) of :func:`prelookup` in float64 for one value (NaN → (0, 0))."""
    if math.isnan(x):
        return 0, 0.0
    count = axis.count
    # min(max(t, 0.0), count − 1) and min(floor(t), count − 2) without the calls (the same
    # values, ties and signed zeros included)
    t = (x - axis.start) * inv
    if t < 0.0:
        t = 0.0
    if count - 1 < t:
        t = float(count - 1)
    i = math.floor(t)
    if count - 2 < i:
        i = count - 2
    return i, t - i
