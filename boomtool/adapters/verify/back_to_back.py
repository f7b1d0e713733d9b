"""Back-to-back verification of the generated C against the Python model.

Compiles the package with the host C compiler twice (strict warnings as errors, then with
AddressSanitizer and UBSan), runs the generated harness on random and edge points and on whole
simulated cycles, and compares against two references:

- the same algorithm in numpy (:func:`boomtool.core.tables.bilinear_lookup` in float32, or the
  integer twin for int16; and the Python control step driven by the same tables);
- the exact schedule, against the tables' stated d3 error bound (a priori for sampled node
  values, certified for minimax ones; see :mod:`boomtool.core.table_design`).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
import shutil
import subprocess
import tempfile
import warnings
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import numpy as np

from boomtool.adapters.export.c_code import CPackage
from boomtool.adapters.verify.batch import control_steps
from boomtool.core.control import (
    Controller,
    StepState,
    control_step,
    reachable_speeds,
    speed_box,
)
from boomtool.core.cycles import standard_cycles
from boomtool.core.errors import ExportError, SimulationError
from boomtool.core.schedule import Schedule, make_schedule
from boomtool.core.simulate import SERIES_COLUMNS, CycleResult, simulate_cycle
from boomtool.core.spec import JOINT_NAMES, BoomSpec
from boomtool.core.tables import (
    FLAG_CLIPPED,
    FLAG_NAN,
    TABLE_NAMES,
    Axis,
    TableTwinSchedule,
    bilinear_lookup,
    fixed_lookup,
    grid_in_mm,
    in_jump_cell,
)

STRICT_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wconversion", "-Wpedantic", "-Werror", "-O2"]
#: The sanitizer build runs only the 10,000-point lookup check, so it is not optimised: -O0
#: keeps every load and store instrumented and costs about a third of -O1's gcc CPU
#: (`python benchmarks/bench_sanitizer_build.py`); -g and the frame pointer give file:line.
SANITIZE_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-O0", "-g", "-fno-omit-frame-pointer",
                  "-fsanitize=address,undefined", "-fno-sanitize-recover=all"]
#: float C against the float32 numpy twin, relative to 1 + |value|.
FLOAT_TWIN_TOL = 1e-5
#: int16 C against its integer twin [LSB].
FIXED_TWIN_TOL_LSB = 1.5
#: control step C (float32) against the Python step (float64) on the same tables, relative to
#: each joint's speed limit, and for the scale.
STEP_TOL = 2e-3


@dataclass
class Check:
    name: str
    worst: float
    tolerance: float
    unit: str
    count: int

    @property
    def passed(self) -> bool:
        return bool(self.worst <= self.tolerance)

    def line(self) -> str:
        mark = "ok  " if self.passed else "FAIL"
        return (f"{mark} {self.name:<44} worst {self.worst:.3g} {self.unit} "
                f"(tolerance {self.tolerance:.3g}; {self.count} points)")


@dataclass
class VerifyReport:
    """The checks that ran (the verdict: all pass) and ``not_run``: checks that could not run
    here, each with the reason and what to do (they neither pass nor fail the verification)."""

    checks: list[Check] = field(default_factory=list)
    compiler: str = ""
    not_run: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def summary(self) -> dict:
        return {"passed": self.passed, "compiler": self.compiler,
                "checks": [{"name": c.name, "worst": c.worst, "tolerance": c.tolerance,
                            "unit": c.unit, "points": c.count, "passed": c.passed}
                           for c in self.checks],
                "not_run": list(self.not_run)}


def find_compiler() -> str:
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    raise ExportError("no C compiler (cc, gcc or clang) found on PATH; --verify needs one")


#: Executables this process compiled, by :func:`_build_key` (a copy is handed out per call),
#: kept in one temporary folder that is removed when the process ends.
_BUILT: dict[str, Path] = {}
_BUILT_DIR: list[tempfile.TemporaryDirectory] = []


def _build_key(cc: str, flags: list[str], out_dir: Path, sources: list[Path]) -> str:
    """SHA-256 of the compiler, the flags and every source and header the build can read
    (the package folder's and its verify folder's .c and .h files)."""
    digest = hashlib.sha256("\0".join([cc, *flags]).encode())
    files = sorted({*sources, *out_dir.glob("*.h"), *(out_dir / "verify").glob("*.h")})
    for path in files:
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def compile_harness(out_dir: Path, pkg: CPackage, build_dir: Path, flags: list[str],
                    name: str) -> Path:
    """Compile the verification harness with the package's C into ``build_dir/name``. The same
    sources, headers, compiler and flags compiled before in this process give a copy of that
    executable (tests and sweeps verify identical packages many times)."""
    cc = find_compiler()
    sources = [out_dir / "verify" / "harness.c", out_dir / f"{pkg.prefix}.c",
               out_dir / f"{pkg.prefix}_data.c"]
    if f"{pkg.prefix}_step.c" in pkg.files:  # the int16 variant's integer control step
        sources.append(out_dir / f"{pkg.prefix}_step.c")
    exe = build_dir / name
    key = _build_key(cc, flags, out_dir, sources)
    built = _BUILT.get(key)
    if built is not None and built.is_file():
        shutil.copy2(built, exe)
        return exe
    cmd = [cc, *flags, f"-I{out_dir}", *map(str, sources), "-lm", "-o", str(exe)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise ExportError(f"compiling the generated C failed ({' '.join(flags)}):\n"
                          f"{proc.stderr.strip()}")
    if not _BUILT_DIR:
        _BUILT_DIR.append(tempfile.TemporaryDirectory(prefix="boomtool-build-"))
    keep = Path(_BUILT_DIR[0].name) / f"{key[:16]}-{name}"
    shutil.copy2(exe, keep)
    _BUILT[key] = keep
    return exe


def _run_harness_text(exe: Path, text: str) -> str:
    """The harness's stdout for the input ``text`` (ExportError if it fails)."""
    proc = subprocess.run([str(exe)], input=text, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise ExportError(f"the verification harness {exe.name} failed (exit "
                          f"{proc.returncode}):\n{proc.stderr.strip()[-2000:]}")
    return proc.stdout


def run_harness(exe: Path | Callable[[list[str]], list[str]],
                lines: list[str]) -> list[list[str]]:
    """The harness's answers to ``lines``, split into words. exe: the compiled harness, or an
    in-process one called with the lines (:class:`boomtool.adapters.verify.st_eval.StHarness`)."""
    answers = (exe(lines) if callable(exe)
               else _run_harness_text(exe, "\n".join(lines) + "\n").splitlines())
    out = [line.split() for line in answers]
    if len(out) != len(lines):
        raise ExportError(f"the harness answered {len(out)} lines for {len(lines)} inputs")
    return out


def lookup_points(pkg: CPackage, count: int = 10000, seed: int = 0) -> tuple[np.ndarray,
                                                                              np.ndarray]:
    """Random points over the grid and 10 % beyond it, plus corners, nodes, NaN and ±inf."""
    t = pkg.tables
    rng = np.random.default_rng(seed)
    lr, lz = t.r.stop - t.r.start, t.z.stop - t.z.start
    r = rng.uniform(t.r.start - 0.1 * lr, t.r.stop + 0.1 * lr, count)
    z = rng.uniform(t.z.start - 0.1 * lz, t.z.stop + 0.1 * lz, count)
    edges_r = [t.r.start, t.r.stop, t.r.start, t.r.stop, t.r.values[1], t.r.values[-2],
               t.r.start - 1.0, t.r.stop + 1.0, np.nan, np.inf, -np.inf,
               0.5 * (t.r.start + t.r.stop), np.nan, np.inf]
    edges_z = [t.z.start, t.z.start, t.z.stop, t.z.stop, t.z.values[1], t.z.values[-2],
               0.0, 0.0, 0.0, 0.0, 0.0, np.nan, np.nan, -np.inf]
    return np.concatenate([r, edges_r]), np.concatenate([z, edges_z])


def _fmt(x: float) -> str:
    """``x`` for the harness's protocol: 9 significant digits, "nan", "inf" or "-inf" (what
    Python's format gives for them, and what the harness's strtod reads)."""
    return format(float(x), ".9g")


def verify_lookup(exe: Path, spec: BoomSpec, pkg: CPackage) -> list[Check]:
    r, z = lookup_points(pkg)
    checks = []
    assert spec.schedule is not None  # exported specs have one
    exact = make_schedule(spec.schedule)
    t = pkg.tables
    rc = np.clip(np.nan_to_num(r, nan=t.r.start), t.r.start, t.r.stop)
    zc = np.clip(np.nan_to_num(z, nan=t.z.start), t.z.start, t.z.stop)
    ref = exact.evaluate(rc, zc)
    if pkg.fixed is None:
        lines = [f"L {_fmt(a)} {_fmt(b)}" for a, b in zip(r.astype(np.float32), z.astype(
            np.float32), strict=True)]
        out = np.array([[float(v) for v in row] for row in run_harness(exe, lines)])
        twin = bilinear_lookup(t, r.astype(np.float32), z.astype(np.float32))
        for k, name in enumerate(TABLE_NAMES):
            err = np.abs(out[:, k] - twin[k]) / (1.0 + np.abs(twin[k]))
            checks.append(Check(f"lookup {name}: C vs numpy float32 twin", float(err.max()),
                                FLOAT_TWIN_TOL, "rel", len(lines)))
        flags_ok = np.array_equal(out[:, 3].astype(int), twin[3])
        checks.append(Check("lookup flags: C vs numpy twin", 0.0 if flags_ok else 1.0, 0.0,
                            "mismatch", len(lines)))
        values = out[:, :3]
        bound_d3 = max(t.error_bound_m, t.achieved_error_m) * 1.1 + 1e-5
        bound_grad = t.achieved_gradient_error * 1.1 + 1e-4
    else:
        mm = grid_in_mm(t)
        big = 2**31 - 1
        r_mm = np.nan_to_num(np.round(r * 1000.0), nan=0.0, posinf=big, neginf=-big)
        z_mm = np.nan_to_num(np.round(z * 1000.0), nan=0.0, posinf=big, neginf=-big)
        r_mm = np.clip(r_mm, -big, big).astype(np.int64)
        z_mm = np.clip(z_mm, -big, big).astype(np.int64)
        lines = [f"L {a} {b}" for a, b in zip(r_mm, z_mm, strict=True)]
        out = np.array([[int(v) for v in row] for row in run_harness(exe, lines)])
        int_twin, flags = fixed_lookup(t, pkg.fixed, r_mm, z_mm, mm)
        for k, name in enumerate(TABLE_NAMES):
            err = np.abs(out[:, k] - int_twin[name])
            checks.append(Check(f"lookup {name}: int16 C vs integer twin", float(err.max()),
                                FIXED_TWIN_TOL_LSB, "LSB", len(lines)))
        checks.append(Check("lookup flags: C vs integer twin",
                            0.0 if np.array_equal(out[:, 3], flags) else 1.0, 0.0, "mismatch",
                            len(lines)))
        values = np.stack([out[:, k] * pkg.fixed.formats[n].lsb
                           for k, n in enumerate(TABLE_NAMES)], axis=1)
        # the integer grid rounds inputs to mm: compare with the exact schedule at those inputs
        rc = np.clip(r_mm / 1000.0, t.r.start, t.r.stop)
        zc = np.clip(z_mm / 1000.0, t.z.start, t.z.stop)
        ref = exact.evaluate(rc, zc)
        bound_d3 = max(t.error_bound_m, t.achieved_error_m) * 1.1 + pkg.fixed_bounds["d3"]
        bound_grad = t.achieved_gradient_error * 1.1 + max(pkg.fixed_bounds["d3_dr"],
                                                           pkg.fixed_bounds["d3_dz"])
    finite = np.isfinite(r) & np.isfinite(z) & ~in_jump_cell(t, rc, zc)
    checks.append(Check("lookup d3: C vs exact schedule (error bound)",
                        float(np.max(np.abs(values[finite, 0] - ref.d3[finite]))), bound_d3,
                        "m", int(finite.sum())))
    grad_err = max(np.max(np.abs(values[finite, 1] - ref.d3_dr[finite])),
                   np.max(np.abs(values[finite, 2] - ref.d3_dz[finite])))
    checks.append(Check("lookup gradient: C vs exact gradient", float(grad_err), bound_grad, "1",
                        int(finite.sum())))
    inf_rows = np.isinf(r) & ~np.isnan(z)
    inf_ok = np.all((out[inf_rows, 3].astype(int) & FLAG_CLIPPED) != 0)
    if pkg.fixed is None:
        nan_rows = np.isnan(r) | np.isnan(z)
        nan_ok = np.all((out[nan_rows, 3].astype(int) & FLAG_NAN) != 0)
        checks.append(Check("NaN input flagged, inf input clipped",
                            0.0 if (nan_ok and inf_ok) else 1.0, 0.0, "mismatch",
                            int(nan_rows.sum() + inf_rows.sum())))
    else:  # integer inputs have no NaN; out-of-range (the int32 extremes) must clip
        checks.append(Check("int32 extreme inputs clipped", 0.0 if inf_ok else 1.0, 0.0,
                            "mismatch", int(inf_rows.sum())))
    return checks


#: How near a node line of the tables (in cells) a tip may lie for the C's or ST's float32 tip
#: (its own kinematics) to fall in the neighbouring cell of the Python reference's float64 tip.
#: The law's gradient is the bilinear surface's, one per cell, so the two then differ by the
#: gradient's jump across the edge, not by rounding.
EDGE_CELLS = 1e-4
#: The axes to mirror a tip across: r, z, both.
_EDGE_AXES = ((True, False), (False, True), (True, True))


class _NeighbourCell:
    """A table twin (its ``evaluate_scalar``, what the control step reads) that mirrors a tip
    lying within :data:`EDGE_CELLS` of an inner node line of the chosen axes across that line,
    so the lookup takes the cell on the other side; elsewhere the twin itself."""

    def __init__(self, twin: TableTwinSchedule, axes: tuple[bool, bool]):
        self.twin, self.axes = twin, axes

    def evaluate_scalar(self, r: float, z: float) -> tuple[float, float, float]:
        tables = self.twin.tables
        if self.axes[0]:
            r = _mirrored(tables.r, r)
        if self.axes[1]:
            z = _mirrored(tables.z, z)
        return self.twin.evaluate_scalar(r, z)


def _mirrored(axis: Axis, x: float) -> float:
    """``x`` [m] mirrored across the inner node of ``axis`` it lies within EDGE_CELLS of
    (exactly on the node: just below it, as the twin takes the upper cell there); else ``x``."""
    t = (x - axis.start) / axis.step
    if not math.isfinite(t):
        return x
    node = round(t)
    if not 0 < node < axis.count - 1 or abs(t - node) > EDGE_CELLS:
        return x
    mirrored = 2.0 * node - t if t != node else node - 1e-9
    return axis.start + mirrored * axis.step


def _at_a_cell_edge(ctrl: Controller, row: tuple, got: np.ndarray, limits: np.ndarray,
                    state: StepState | None) -> np.ndarray | None:
    """The errors (4 speeds as shares of ``limits``, then the scale) of the harness's answer
    ``got`` (5,) against the Python step in the neighbouring table cell, if the tip of ``row``
    (q0..q3, r_dot, z_dot, slew_rate, couple) lies at a cell edge and that answer is within
    STEP_TOL there; else None. state: the Python step's memory before the row (copied)."""
    twin = ctrl.schedule
    if not isinstance(twin, TableTwinSchedule):
        return None
    for axes in _EDGE_AXES:
        other = dataclasses.replace(ctrl, schedule=cast("Schedule", _NeighbourCell(twin, axes)))
        memory = None if state is None else state.copy()
        res = control_step(other, tuple(row[:4]), row[4], row[5], row[6], bool(row[7]), memory)
        errors = np.append(np.abs(got[:4] - np.array(res.joint_speed)) / limits,
                           abs(got[4] - res.scale))
        if errors.max() <= STEP_TOL:
            return errors
    return None


def _edge_rows(ctrl: Controller, rows: list[tuple], got: np.ndarray, err: np.ndarray,
               scale_err: np.ndarray, limits: np.ndarray,
               states: list[StepState] | None = None) -> np.ndarray:
    """Rows over STEP_TOL whose tip lies at a table cell edge and whose answer is the Python
    step's in the neighbouring cell: their errors (``err`` (N, 4), ``scale_err`` (N,), in
    place) become those against that cell; their indices."""
    over = np.flatnonzero((err.max(axis=1) > STEP_TOL) | (scale_err > STEP_TOL))
    found = []
    for i in over.tolist():
        errors = _at_a_cell_edge(ctrl, rows[i], got[i], limits,
                                 None if states is None else states[i])
        if errors is not None:
            err[i], scale_err[i] = errors[:4], errors[4]
            found.append(i)
    return np.array(found, dtype=int)


def _edge_note(count: int) -> str:
    return (f" ({count} at a table cell edge, compared in the neighbouring cell)" if count
            else "")


def verify_cycles(exe: Path, spec: BoomSpec, pkg: CPackage) -> list[Check]:
    """Run the standard cycles in Python on the exported tables; feed every step's state and
    command to the C control step and compare."""
    twin = cast("Schedule", TableTwinSchedule(pkg.tables))  # a Schedule by its methods
    ctrl = Controller.from_spec(spec, twin, "exact")
    lines: list[str] = []
    states: list[tuple[float, ...]] = []  # (q0..q3, r_dot, z_dot, slew_rate, couple) per line
    cols = {name: SERIES_COLUMNS.index(name) for name in SERIES_COLUMNS}
    runs = standard_runs(spec, ctrl)
    cycles_run = len(runs)
    for run in runs:
        series = run.series
        q = series[:, cols["theta_slew_rad"]:cols["d3_m"] + 1].astype(np.float32).tolist()
        cmd = series[:, cols["cmd_r_dot_m_per_s"]:cols["cmd_couple_slew"] + 1]
        c32 = cmd[:, :3].astype(np.float32).tolist()
        for qi, ci, couple in zip(q, c32, cmd[:, 3].astype(int).tolist(), strict=True):
            states.append((*qi, *ci, couple))
    n_cycle_steps = len(states)
    # random states inside the limits and commands up to 2.5 m/s, both joystick modes: the
    # saturated and pump-limited cases that the cycles may not reach
    rng = np.random.default_rng(1)
    lower = np.array([spec.joints[n].lower for n in JOINT_NAMES])
    upper = np.array([spec.joints[n].upper for n in JOINT_NAMES])
    for k in range(2000):
        qi = rng.uniform(lower, upper).astype(np.float32).tolist()
        heading, speed = rng.uniform(0, 2 * np.pi), rng.uniform(0.0, 2.5)
        ci = np.array([speed * np.cos(heading), speed * np.sin(heading),
                       rng.uniform(-1.0, 1.0)]).astype(np.float32).tolist()
        states.append((*qi, *ci, k % 2))
    dt = _fmt(ctrl.dt)
    lines = ["S " + " ".join(_fmt(v) for v in row[:7]) + f" {row[7]} {dt}" for row in states]
    table = np.array(states)
    speeds, scales = control_steps(ctrl, table[:, :4], table[:, 4], table[:, 5], table[:, 6],
                                   table[:, 7] != 0)
    out = np.array([[float(v) for v in row[:5]] for row in run_harness(exe, lines)])
    exp = np.column_stack([speeds, scales])
    limits = np.array([max(spec.joints[n].speed_pos, spec.joints[n].speed_neg)
                       for n in JOINT_NAMES])
    err = np.abs(out[:, :4] - exp[:, :4]) / limits
    scale_err = np.abs(out[:, 4] - exp[:, 4])
    edges = _edge_rows(ctrl, states, out, err, scale_err, limits)
    at_edge = int(np.sum(edges < n_cycle_steps))
    cyc, rnd = slice(0, n_cycle_steps), slice(n_cycle_steps, None)
    checks = []
    if n_cycle_steps:
        checks += [Check(f"control step, {cycles_run} cycles: speeds C vs Python"
                         f"{_edge_note(at_edge)}",
                         float(err[cyc].max()), STEP_TOL, "of limit", n_cycle_steps),
                   Check(f"control step, {cycles_run} cycles: scale C vs Python",
                         float(scale_err[cyc].max()), STEP_TOL, "", n_cycle_steps)]
    else:
        checks.append(Check("control step on cycles", 1.0, 0.0, "no cycle ran", 0))
    checks.append(Check("control step, 2000 random states: speeds C vs Python"
                        f"{_edge_note(len(edges) - at_edge)}",
                        float(err[rnd].max()), STEP_TOL, "of limit", len(lines) - n_cycle_steps))
    checks.append(Check("control step, 2000 random states: scale C vs Python",
                        float(scale_err[rnd].max()), STEP_TOL, "", len(lines) - n_cycle_steps))
    if ctrl.accel_limited:
        checks += verify_memory(exe, spec, pkg, ctrl, runs)
    return checks


def standard_runs(spec: BoomSpec, ctrl: Controller) -> list[CycleResult]:
    """The standard cycles simulated exactly on ``ctrl``'s schedule and time step, leaving out
    those that fail (the back-to-back checks' Python runs, made once for both)."""
    runs = []
    for cycle in standard_cycles(spec):
        try:
            runs.append(simulate_cycle(spec, cycle, "exact", schedule=ctrl.schedule, dt=ctrl.dt))
        except SimulationError:
            continue
    return runs


def verify_memory(exe: Path, spec: BoomSpec, pkg: CPackage, ctrl: Controller,
                  runs: list[CycleResult] | None = None) -> list[Check]:
    """The step with memory (acceleration limits), back to back along whole cycles and random
    command sequences: the harness keeps one memory (reset at each start) and so does the Python
    step; both see the Python run's states and commands. Also checks the C never changes a speed
    by more than its limit × dt (1e-4 relative slack for float32). runs: the
    :func:`standard_runs` of ``ctrl`` if already made."""
    cols = {name: SERIES_COLUMNS.index(name) for name in SERIES_COLUMNS}
    lines, expected, kinds = [], [], []
    inputs: list[tuple[tuple, StepState]] = []  # per step line: its row, the memory before it
    cycles_run = 0
    dt = _fmt(ctrl.dt)
    for run in standard_runs(spec, ctrl) if runs is None else runs:
        cycles_run += 1
        state = StepState()
        lines.append("R")
        kinds.append(cycles_run)
        series = run.series
        # the float32 values as Python floats, the couple flag as int (harness) and bool
        q = series[:, cols["theta_slew_rad"]:cols["d3_m"] + 1].astype(np.float32).tolist()
        cmd = series[:, cols["cmd_r_dot_m_per_s"]:cols["cmd_couple_slew"] + 1]
        c32 = cmd[:, :3].astype(np.float32).tolist()
        couple = cmd[:, 3]
        tail = [f" {k} {dt}" for k in couple.astype(int).tolist()]
        for qi, c, flag, end in zip(q, c32, (couple != 0).tolist(), tail, strict=True):
            lines.append("M " + " ".join(map(_fmt, (*qi, *c))) + end)
            kinds.append(0)
            inputs.append(((*qi, *c, flag), _copied(state)))
            res = control_step(ctrl, tuple(qi), c[0], c[1], c[2], flag, state)
            expected.append((*res.joint_speed, res.scale))
    _memory_sequences(ctrl, lines, expected, kinds, inputs=inputs)
    answers = run_harness(exe, lines)
    rows, prev = [], np.zeros(4)
    excess = 0.0
    for row, kind in zip(answers, kinds, strict=True):
        if kind:  # a reset: the next step starts from rest
            prev = np.zeros(4)
            continue
        speeds = np.array([float(v) for v in row[:5]])
        rows.append(speeds)
        excess = max(excess, _accel_excess(ctrl, prev, speeds[:4]))
        prev = speeds[:4]
    if not rows:
        return [Check("control step with memory on cycles", 1.0, 0.0, "no cycle ran", 0)]
    out, exp = np.array(rows), np.array(expected)
    limits = np.array([max(spec.joints[n].speed_pos, spec.joints[n].speed_neg)
                       for n in JOINT_NAMES])
    err = np.abs(out[:, :4] - exp[:, :4]) / limits
    scale_err = np.zeros(len(out))  # with memory the speeds are compared (and the scale at
    # an edge row: _at_a_cell_edge)
    edges = _edge_rows(ctrl, [row for row, _ in inputs], out, err, scale_err, limits,
                       [memory for _, memory in inputs])
    n = len(out)
    return [Check(f"step with memory, {cycles_run} cycles + 6 random sequences: speeds C vs "
                  f"Python{_edge_note(len(edges))}",
                  float(err.max()), STEP_TOL, "of limit", n),
            Check("step with memory: C acceleration over its limit",
                  max(excess, 0.0), 1e-4, "rel", n)]


def _accel_excess(ctrl: Controller, prev: np.ndarray, speeds: np.ndarray) -> float:
    """How far one step's speed change goes beyond what the acceleration and deceleration
    limits allow (:func:`boomtool.core.control.reachable_speeds`), relative to the allowed change;
    <= 0 within the limits."""
    worst = -1.0
    for i, up, down in ctrl.accel_steps:
        lo, hi = reachable_speeds(float(prev[i]), up, down)
        v = float(speeds[i])
        worst = max(worst, (v - hi) / (hi - prev[i]), (lo - v) / (prev[i] - lo))
    return worst


def _copied(state: StepState) -> StepState:
    return state.copy()


def _memory_sequences(ctrl: Controller, lines: list[str], expected: list[tuple],
                      kinds: list[int], count: int = 6, length: int = 1500,
                      seed: int = 2, inputs: list | None = None) -> None:
    """Random joystick-like sequences (a new command every ~50 steps, a quarter of them a
    release, both joystick modes) integrated by the Python step; appends harness lines
    ("R", then "M" per step), the expected Python results and the line kinds; and to
    ``inputs``, if given, each step's (q0..q3, r_dot, z_dot, slew_rate, couple) and a copy of
    the Python step's memory before it."""
    rng = np.random.default_rng(seed)
    lower, upper = np.array(ctrl.lower), np.array(ctrl.upper)
    bounds = list(zip(ctrl.lower, ctrl.upper, strict=True))
    dt = ctrl.dt
    for k in range(count):
        state = StepState()
        lines.append("R")
        kinds.append(1)
        q = (lower + rng.uniform(0.1, 0.9, 4) * (upper - lower)).tolist()
        couple = k % 2
        c = (0.0, 0.0, 0.0)
        end = " ".join(map(_fmt, c)) + f" {couple} {_fmt(dt)}"
        for _ in range(length):
            if rng.random() < 0.02:
                if rng.random() < 0.25:
                    rd = zd = slew = 0.0
                else:
                    heading, mag = rng.uniform(0, 2 * np.pi), rng.uniform(0.0, 2.0)
                    rd, zd = mag * np.cos(heading), mag * np.sin(heading)
                    slew = rng.uniform(-0.6, 0.6)
                c = (float(np.float32(rd)), float(np.float32(zd)), float(np.float32(slew)))
                end = " ".join(map(_fmt, c)) + f" {couple} {_fmt(dt)}"
            qv = array("f", q).tolist()  # q in float32 (a C cast, as numpy's astype)
            lines.append("M " + " ".join(map(_fmt, qv)) + " " + end)
            kinds.append(0)
            if inputs is not None:
                inputs.append(((*qv, *c, bool(couple)), _copied(state)))
            res = control_step(ctrl, (qv[0], qv[1], qv[2], qv[3]), c[0], c[1], c[2],
                               bool(couple), state)
            expected.append((*res.joint_speed, res.scale))
            # np.clip(qv + dt·q̇, lower, upper) element by element, with numpy's rule
            # (NaN stays, the bound wins a tie)
            q = []
            for x, v, (lo, hi) in zip(qv, res.joint_speed, bounds, strict=True):
                x = x + dt * v
                x = x if (x > lo or x != x) else lo
                q.append(x if (x < hi or x != x) else hi)


def verify_package(spec: BoomSpec, pkg: CPackage, out_dir: Path,
                   sanitize: bool = True) -> VerifyReport:
    """Compile what is in ``out_dir`` and compare it with the Python model."""
    report = VerifyReport(compiler=find_compiler())
    with tempfile.TemporaryDirectory(prefix="boomtool-verify-") as tmp:
        build = Path(tmp)
        exe = compile_harness(out_dir, pkg, build, STRICT_FLAGS, "harness")
        report.checks.extend(verify_lookup(exe, spec, pkg))
        if pkg.fixed is None:
            report.checks.extend(verify_cycles(exe, spec, pkg))
        elif f"{pkg.prefix}_step.c" in pkg.files:
            report.checks.extend(verify_fixed_step(exe, spec, pkg))
        if sanitize:
            exe_san = compile_harness(out_dir, pkg, build, SANITIZE_FLAGS, "harness_san")
            try:
                checks = verify_lookup(exe_san, spec, pkg)
            except ExportError as exc:
                if not _sanitizer_cannot_start(str(exc)):
                    raise
                report.not_run.append(
                    "sanitizer build (ASan+UBSan): not run: AddressSanitizer cannot reserve its "
                    "shadow memory under this process's address-space limit (ulimit -v, "
                    "prlimit --as); run the verification without that limit to include it")
            else:
                worst = max(c.worst - c.tolerance for c in checks)
                report.checks.append(Check("sanitizer build (ASan+UBSan): lookup checks",
                                           max(worst, 0.0), 0.0, "excess", checks[0].count))
    return report


def _sanitizer_cannot_start(message: str) -> bool:
    """Whether a failed sanitizer run failed because ASan could not map its shadow memory
    (an address-space limit), not because of the code."""
    return "ReserveShadowMemoryRange failed" in message or (
        "AddressSanitizer failed to allocate" in message and "errno: 12" in message)


# ---------------------------------------------------------------- integer control step (int16)


@dataclass
class FixedCases:
    """Harness input for the integer step with the Python reference's answers, one row per
    line (N rows). text: the harness input (:func:`fixed_step_text`); q (N, 4), cmd (N, 3):
    raw Q24 inputs; couple (N,): 0/1; kind (N,): 0 normal, 1 reset ("R"), 2 zero command from
    rest; memory (N,): True for a "Y" line (with the step memory); prev (N, 4): the reference's
    remembered speeds before the row [rad/s, m/s] (memory rows; 0 elsewhere); ref (N, 5): the
    Python step's 4 speeds [rad/s, m/s] and scale (0 on reset rows)."""

    text: str
    q: np.ndarray
    cmd: np.ndarray
    couple: np.ndarray
    kind: np.ndarray
    memory: np.ndarray
    prev: np.ndarray
    ref: np.ndarray
    states: tuple = ()  # per row the reference's whole memory before it (StepState) or None

    def __len__(self) -> int:
        return len(self.kind)

    def case(self, k: int) -> tuple:
        """Row k as (q raw, cmd raw, couple, previous speeds or None, reference, the memory
        before it or None) for :func:`near_boundary` and :func:`_beyond_reach`."""
        prev = self.prev[k].tolist() if self.memory[k] else None
        memory = self.states[k] if self.memory[k] and self.states else None
        return self.q[k], self.cmd[k], int(self.couple[k]), prev, self.ref[k], memory


#: width of one integer field in the harness lines: a space, the sign and 10 digits
_FIELD = 12


@functools.cache
def _five_digits() -> np.ndarray:
    """The ASCII digits of 0..99999, zero-padded to five: (100000, 5) uint8."""
    text = "".join(f"{i:05d}" for i in range(100_000)).encode("ascii")
    return np.frombuffer(text, dtype=np.uint8).reshape(100_000, 5)


def fixed_step_text(letters: np.ndarray, values: np.ndarray) -> str:
    """Harness lines at once: per row its letter (uint8 codes of "X", "Y", "R") and, but on
    "R" rows, its integers (N, m) as fixed-width decimals (sign and 10 digits, which scanf's
    %ld reads as written), one line per row."""
    n, m = values.shape
    mag = np.abs(values)
    if n and int(mag.max()) >= 10**10:
        raise ExportError("a harness input is beyond 10 decimal digits")
    buf = np.full((n, 2 + m * _FIELD), ord(" "), dtype=np.uint8)
    buf[:, 0] = letters
    buf[:, -1] = ord("\n")
    fields = buf[:, 1:-1].reshape(n, m, _FIELD)
    fields[:, :, 1] = np.where(values < 0, ord("-"), ord("+"))
    digits = _five_digits()
    fields[:, :, 2:7] = digits[mag // 100_000]
    fields[:, :, 7:] = digits[mag % 100_000]
    buf[letters == ord("R"), 1:-1] = ord(" ")
    return buf.tobytes().decode("ascii")


def fixed_step_answers(exe: Path, cases: FixedCases) -> np.ndarray:
    """The compiled harness's answers to ``cases.text`` as int64 (N, 9): 4 speeds, scale,
    d3_schedule, saturated, blocked, flags (zeros on reset rows)."""
    out = _run_harness_text(exe, cases.text).replace("ok\n", "0 0 0 0 0 0 0 0 0\n")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            values = np.fromstring(out, dtype=np.int64, sep=" ")
    except (ValueError, DeprecationWarning) as exc:
        raise ExportError(f"the harness {exe.name} answered something not an integer") from exc
    if values.size != 9 * len(cases):
        raise ExportError(f"the harness answered {values.size} values for {len(cases)} inputs "
                          "of 9")
    return values.reshape(len(cases), 9)


def _fx_reference(ctrl: Controller, q: np.ndarray, cmd: np.ndarray, couple: int,
                  state: StepState | None) -> list[float]:
    """The Python step on the raw inputs' exact values: (4 speeds, scale)."""
    from boomtool.adapters.export.fixed_step import LSB

    qv = [float(v) * LSB for v in q]
    qi = (qv[0], qv[1], qv[2], qv[3])
    c = [float(v) * LSB for v in cmd]
    res = control_step(ctrl, qi, c[0], c[1], c[2], bool(couple), state)
    return [*res.joint_speed, res.scale]


def fixed_step_cases(spec: BoomSpec, ctrl: Controller, random_states: int = 2000,
                     sequences: int = 6, length: int = 1500, seed: int = 3,
                     cycles: bool = True) -> FixedCases:
    """Harness rows for the integer step with the Python reference's answers: the standard
    cycles' states and commands (memoryless "X", and with memory "Y" when the spec has
    acceleration limits), random states inside the limits with commands up to 2.5 m/s in both
    joystick modes, random command sequences with memory, and zero commands from rest. The
    memoryless rows' reference is :func:`boomtool.core.control.control_steps` (at once)."""
    from boomtool.adapters.export.fixed_step import LSB, to_raw_array

    letters: list[int] = []
    values: list[np.ndarray] = []
    kinds: list[int] = []
    prevs: list[list[float]] = []
    refs: list[list[float]] = []
    states: list[StepState | None] = []

    def add(kind: str, q, cmd, couple: int, state: StepState | None, tag: int = 0) -> None:
        qr, cr = to_raw_array(q), to_raw_array(cmd)
        letters.append(ord(kind))
        values.append(np.concatenate([qr, cr, [couple]]))
        prevs.append([0.0] * 4 if state is None else list(state.speed))
        states.append(None if state is None else state.copy())
        # memoryless rows: all at once at the end (control_steps)
        refs.append([0.0] * 5 if state is None else _fx_reference(ctrl, qr, cr, couple, state))
        kinds.append(tag)

    def reset() -> StepState:
        letters.append(ord("R"))
        values.append(np.zeros(8, dtype=np.int64))
        prevs.append([0.0] * 4)
        states.append(None)
        refs.append([0.0] * 5)
        kinds.append(1)
        return StepState()

    cols = {name: SERIES_COLUMNS.index(name) for name in SERIES_COLUMNS}
    if cycles:
        for cycle in standard_cycles(spec):
            try:
                run = simulate_cycle(spec, cycle, "exact", schedule=ctrl.schedule, dt=ctrl.dt)
            except SimulationError:
                continue
            series = run.series
            q = series[:, cols["theta_slew_rad"]:cols["d3_m"] + 1]
            cmd = series[:, cols["cmd_r_dot_m_per_s"]:cols["cmd_couple_slew"] + 1]
            state = reset() if ctrl.accel_limited else None
            for i in range(len(series)):
                add("Y" if state is not None else "X", q[i], cmd[i, :3], int(cmd[i, 3]), state)
    rng = np.random.default_rng(seed)
    lower, upper = np.array(ctrl.lower), np.array(ctrl.upper)
    for k in range(random_states):
        q = rng.uniform(lower, upper)
        heading, speed = rng.uniform(0, 2 * np.pi), rng.uniform(0.0, 2.5)
        cmd = np.array([speed * np.cos(heading), speed * np.sin(heading),
                        rng.uniform(-1.0, 1.0)])
        add("X", q, cmd, k % 2, None)
        if k % 10 == 0:
            add("X", q, np.zeros(3), k % 2, None, tag=2)
    if ctrl.accel_limited:
        for k in range(sequences):
            state = reset()
            q = lower + rng.uniform(0.1, 0.9, 4) * (upper - lower)
            cmd = np.zeros(3)
            for _ in range(length):
                if rng.random() < 0.02:
                    if rng.random() < 0.25:
                        cmd = np.zeros(3)
                    else:
                        heading, mag = rng.uniform(0, 2 * np.pi), rng.uniform(0.0, 2.0)
                        cmd = np.array([mag * np.cos(heading), mag * np.sin(heading),
                                        rng.uniform(-0.6, 0.6)])
                add("Y", q, cmd, k % 2, state)
                q = np.clip(q + ctrl.dt * np.array(state.speed), lower, upper)
    raw = np.array(values, dtype=np.int64).reshape(len(values), 8)
    codes = np.array(letters, dtype=np.uint8)
    ref = np.array(refs)
    free = codes == ord("X")
    c = raw[free, 4:7] * LSB
    speeds, scale = control_steps(ctrl, raw[free, :4] * LSB, c[:, 0], c[:, 1], c[:, 2],
                                  raw[free, 7] == 1)
    ref[free] = np.column_stack([speeds, scale])
    return FixedCases(fixed_step_text(codes, raw), raw[:, :4], raw[:, 4:7], raw[:, 7],
                      np.array(kinds), codes == ord("Y"), np.array(prevs), ref, tuple(states))


def near_boundary(ctrl: Controller, case: tuple, tolerance: float, limits: np.ndarray,
                  delta: float = 1e-6) -> bool:
    """True when the Python step's own answer moves by more than ``tolerance`` (fraction of
    the limits) when a position moves by ±delta [rad | m], or a remembered speed by ±tolerance
    of its limit (the error the memory may carry from the previous step): the state is within
    delta of one of the step's decision boundaries (a table cell edge, the singular band's
    edge, an acceleration box's edge, the switch to the least-squares fallback), where no
    small error bound can hold."""
    from boomtool.adapters.export.fixed_step import LSB

    q_raw, c_raw, couple, prev, ref = case[:5]
    memory = case[5] if len(case) > 5 else None  # the valve model's state rides along
    c = [float(v) * LSB for v in c_raw]
    base = tuple(float(v) * LSB for v in q_raw)
    moves = [(i, sign, False) for i in range(4) for sign in (-1.0, 1.0)]
    if prev is not None:  # the memory's previous speeds: the acceleration boxes' edges
        moves += [(i, sign, True) for i in range(4) for sign in (-1.0, 1.0)]
    for i, sign, in_memory in moves:
        moved = [v + (sign * delta if k == i and not in_memory else 0.0)
                 for k, v in enumerate(base)]
        q = (moved[0], moved[1], moved[2], moved[3])
        state = None
        if prev is not None:
            state = memory.copy() if memory is not None else StepState()
            state.speed[:] = [v + (sign * tolerance * limits[k] if k == i and in_memory
                                   else 0.0) for k, v in enumerate(prev)]
        res = control_step(ctrl, q, c[0], c[1], c[2], bool(couple), state)
        if np.max(np.abs(np.array(res.joint_speed) - ref[:4]) / limits) > tolerance:
            return True
    return False


def _beyond_reach(ctrl: Controller, q_raw, prev, prev_ref, speeds, ref_raw,
                  limits: np.ndarray) -> bool:
    """True when some joint's integer speed (raw; speeds, prev: the previous output) left the
    speeds one step can reach from its previous output by more than 2 LSB, by more than the
    Python step's own change did (ref_raw, prev_ref: its speeds in LSB), and is not its speed
    box's side (within the bound of the Python's: where the box moved further than a step
    reaches, its side wins, as in control.saturate). Sequences of 4 (lists or arrays)."""
    from boomtool.adapters.export.fixed_step import LSB, STEP_BOUND

    q: tuple[float, ...] | None = None
    for i, up, down in ctrl.accel_steps:
        lo, hi = reachable_speeds(float(prev[i]) * LSB, up, down)
        excess = max(lo / LSB - speeds[i], speeds[i] - hi / LSB)
        if excess > 2.0 and abs(speeds[i] - prev[i]) > abs(ref_raw[i] - prev_ref[i]) + 2.0:
            q = q or tuple(float(v) * LSB for v in q_raw)
            side = min(speed_box(ctrl, q, i), key=lambda b: abs(b - speeds[i] * LSB))
            if abs(side - speeds[i] * LSB) > STEP_BOUND * limits[i]:
                return True
    return False


def compare_fixed_step(spec: BoomSpec, ctrl: Controller, cases: FixedCases,
                       answers: np.ndarray) -> dict:
    """Figures of the integer step (``answers``: :func:`fixed_step_answers`) against the Python
    reference: worst speed error (fraction of each joint's speed limit) and scale error away
    from decision boundaries, the number of states beyond the bound and how many of those are
    at a boundary, the exact checks. Memoryless figures at once in numpy; a loop only over the
    states beyond the bound and the rows with memory (their reachable speeds)."""
    from boomtool.adapters.export.fixed_step import LSB, STEP_BOUND

    limits = np.array([max(spec.joints[n].speed_pos, spec.joints[n].speed_neg)
                       for n in JOINT_NAMES])
    pos = np.array([np.floor(spec.joints[n].speed_pos / LSB) for n in JOINT_NAMES])
    neg = np.array([np.floor(spec.joints[n].speed_neg / LSB) for n in JOINT_NAMES])
    step = cases.kind != 1
    speeds = answers[:, :4]
    err = np.max(np.abs(speeds * LSB - cases.ref[:, :4]) / limits, axis=1)
    keep = step.copy()  # off the decision boundaries
    beyond = np.flatnonzero(step & (err > STEP_BOUND))
    at_boundary = 0
    for k in beyond.tolist():
        if near_boundary(ctrl, cases.case(k), STEP_BOUND, limits):
            at_boundary += 1
            keep[k] = False
    # with memory: the speed within the reachable speeds from the previous output
    # (control.reachable_speeds: a dt away from zero, b dt towards it; 2 LSB rounding), or no
    # further beyond them than the Python step's own change (its box side wins when the speed
    # box moved further than a dt: states that do not follow the step's own speeds)
    # (pairs of memory rows with no reset between them; Python lists: a loop over rows)
    order = np.flatnonzero(cases.memory | ~step)
    pairs = (cases.memory[order[:-1]] & cases.memory[order[1:]]).nonzero()[0]
    accel_excess = 0
    if len(pairs):
        out, ref_raw = speeds.tolist(), (cases.ref[:, :4] / LSB).tolist()
        for a, b in zip(order[pairs].tolist(), order[pairs + 1].tolist(), strict=True):
            accel_excess += int(_beyond_reach(ctrl, cases.q[b], out[a], ref_raw[a], out[b],
                                              ref_raw[b], limits))
    # the scale of a zero command is arbitrary (0 or 1)
    scaled = keep & np.any(cases.cmd != 0, axis=1)
    scale_err = np.abs(answers[scaled, 4] * LSB - cases.ref[scaled, 4])
    return {"steps": int(step.sum()), "worst": float(err[keep].max(initial=0.0)),
            "worst_scale": float(scale_err.max(initial=0.0)),
            "worst_any": float(err[step].max(initial=0.0)), "beyond": len(beyond),
            "at_boundary": at_boundary,
            "over_limit": int(np.sum(step & np.any((speeds > pos) | (speeds < -neg), axis=1))),
            "nonzero_release": int(np.sum((cases.kind == 2) & np.any(speeds != 0, axis=1))),
            "zero_cases": int(np.sum(cases.kind == 2)), "accel_excess": accel_excess}


def verify_fixed_step(exe: Path, spec: BoomSpec, pkg: CPackage, random_states: int = 2000,
                      cycles: bool = True) -> list[Check]:
    """The integer step back to back with the Python step (no pump, the int16 d3 table),
    along whole cycles and on random states and command sequences; plus its exact properties
    (no speed beyond its limit, zero command from rest gives exactly zero)."""
    from boomtool.adapters.export.fixed_step import reference_controller

    if pkg.fixed is None:
        raise ExportError("the integer control step belongs to the int16 variant")
    ctrl = reference_controller(spec, pkg.tables, pkg.fixed)
    cases = fixed_step_cases(spec, ctrl, random_states, cycles=cycles)
    return fixed_step_checks(compare_fixed_step(spec, ctrl, cases, fixed_step_answers(exe, cases)))


def fixed_step_checks(fig: dict) -> list[Check]:
    """:func:`verify_fixed_step`'s checks from :func:`compare_fixed_step`'s figures."""
    from boomtool.adapters.export.fixed_step import STEP_BOUND

    n = fig["steps"]
    return [Check("integer step vs Python: speeds (off decision boundaries)", fig["worst"],
                  STEP_BOUND, "of limit", n),
            Check("integer step vs Python: scale (off decision boundaries)", fig["worst_scale"],
                  10 * STEP_BOUND, "", n),
            Check("integer step: beyond the bound, not at a decision boundary",
                  float(fig["beyond"] - fig["at_boundary"]), 0.0, "states", n),
            Check("integer step: speed beyond its limit (exact)", float(fig["over_limit"]), 0.0,
                  "states", n),
            Check("integer step: zero command from rest not exactly 0",
                  float(fig["nonzero_release"]), 0.0, "states", fig["zero_cases"]),
            Check("integer step with memory: speed beyond the reachable speeds (or Python's) "
                  "+ 2 LSB",
                  float(fig["accel_excess"]), 0.0, "states", n)]


def random_state_cases(ctrl: Controller, count: int, seed: int) -> FixedCases:
    """:func:`fixed_step_cases`' random memoryless states alone, drawn at once (for large
    counts): states inside the limits, commands up to 2.5 m/s, both joystick modes; the
    Python reference by :func:`boomtool.core.control.control_steps` (control_step's values
    for many states at once)."""
    from boomtool.adapters.export.fixed_step import LSB, to_raw_array

    rng = np.random.default_rng(seed)
    q = to_raw_array(rng.uniform(np.array(ctrl.lower), np.array(ctrl.upper), (count, 4)))
    heading, speed = rng.uniform(0, 2 * np.pi, count), rng.uniform(0.0, 2.5, count)
    cmd = to_raw_array(np.stack([speed * np.cos(heading), speed * np.sin(heading),
                                 rng.uniform(-1.0, 1.0, count)], axis=1))
    couple = np.arange(count, dtype=np.int64) % 2
    c = cmd * LSB
    speeds, scale = control_steps(ctrl, q * LSB, c[:, 0], c[:, 1], c[:, 2], couple == 1)
    ref = np.column_stack([speeds, scale])
    letters = np.full(count, ord("X"), dtype=np.uint8)
    text = fixed_step_text(letters, np.concatenate([q, cmd, couple[:, None]], axis=1))
    return FixedCases(text, q, cmd, couple, np.zeros(count, dtype=np.int64),
                      np.zeros(count, dtype=bool), np.zeros((count, 4)), ref)


def random_state_figures(exe: Path, spec: BoomSpec, pkg: CPackage, count: int = 1_000_000,
                         chunk: int = 100_000, seed: int = 100) -> dict:
    """:func:`compare_fixed_step`'s figures summed over ``count`` random memoryless states
    (:func:`random_state_cases`, in chunks of ``chunk`` with seeds ``seed``, ``seed`` + 1, ...)
    through the compiled integer step: steps, beyond, at_boundary, over_limit; worst (off the
    decision boundaries) and worst_any (of all states), as fractions of each joint's limit."""
    from boomtool.adapters.export.fixed_step import reference_controller

    if pkg.fixed is None:
        raise ExportError("the integer control step belongs to the int16 variant")
    ctrl = reference_controller(spec, pkg.tables, pkg.fixed)
    total = {"steps": 0, "beyond": 0, "at_boundary": 0, "over_limit": 0, "worst": 0.0,
             "worst_any": 0.0}
    for k in range(0, count, chunk):
        cases = random_state_cases(ctrl, min(chunk, count - k), seed=seed + k // chunk)
        fig = compare_fixed_step(spec, ctrl, cases, fixed_step_answers(exe, cases))
        for key in total:
            total[key] = (max(total[key], fig[key]) if key.startswith("worst")
                          else total[key] + fig[key])
    return total
