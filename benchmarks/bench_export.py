"""Generated C speed and size: ns per table lookup and per control step at -O2, table bytes,
and the interpolation error against the exact schedule at the default grid.

Run: python benchmarks/bench_export.py [--fixed-step] [--quick]
Targets (issues 5, 13): <= 20 ns per lookup, <= 200 ns per control step, tables <= 8 KiB with
<= 5 mm error; issue 11: <= 200 ns per step with acceleration limits active (the line after
the table). "lookup" times <prefix>_schedule (three tables), "law" <prefix>_schedule_law
(d3 and its cell gradient, what the step uses); int16 rows with "pow2" use --pow2-spacing.
Issue 13: the integer-only step of the int16 variant <= 250 ns, printed next to the float32
step of the same run with the ratio (``--fixed-step``: only those lines).
Exports the paper boom (its own one-circle schedule, and the schedule fitted at a
1 m/s design speed) with the default options (5 mm, 64 KiB cap) and with an 8 KiB cap, float32
and int16, with minimax (default) and sampled d3 node values; compiles a timing loop with -O2
and reports the best of 5 runs. "bound" is the claimed d3 error bound (a priori for sampled
nodes, certified for minimax ones), "achieved" the dense-check error, "design" the seconds the
table design took in Python. --quick (CI, benchmarks/_quick.py): every row at a 1 KiB cap, the
fit on a 30 x 30 map, timing loops of 20,000 calls run once, the integer step on the paper boom
and the realistic truck, the LP spread at 6 x 8 nodes.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)
import numpy as np

from boomtool.adapters.export.c_code import CPackage, ExportOptions, build_c_package
from boomtool.adapters.io.files import write_atomic
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.verify.back_to_back import find_compiler
from boomtool.core.fit import capacity_map, fit_circles
from boomtool.core.spec import BoomSpec

SPEC = Path(__file__).resolve().parent.parent / "booms" / "paper-forwarder.yaml"
#: the table caps of the printed rows [bytes] (--quick: QUICK_CAPS)
CAPS = (64 * 1024, 8 * 1024)
QUICK_CAPS = (1024,)
#: the timing programs' loop sizes and repeats (--quick: the -D options QUICK_DEFINES)
QUICK_DEFINES = ["-DN_CALLS=20000", "-DN_STATES=2000", "-DREPEATS=1"]
LOOP_SIZES = r"""
#ifndef N_CALLS
#define N_CALLS 2000000
#endif
#ifndef N_STATES
#define N_STATES 200000
#endif
#ifndef REPEATS
#define REPEATS 5
#endif
"""

TIMING_FLOAT = LOOP_SIZES + r"""
#define _POSIX_C_SOURCE 199309L
#include "PREFIX.h"
#include <stddef.h>
#include <stdio.h>
#include <time.h>
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec; }
int main(void) {
  const int n = N_CALLS; volatile float sink = 0.0f;
  double best_l = 1e9, best_s = 1e9, best_m = 1e9, best_p = 1e9, best_w = 1e9;
  for (int rep = 0; rep < REPEATS; rep++) {
    double t0 = now();
    for (int i = 0; i < n; i++) {
      PREFIX_schedule_t s; float r = 0.5f + 7.0f * (float)(i % 997) / 997.0f;
      float z = -4.0f + 8.0f * (float)(i % 991) / 991.0f; PREFIX_schedule(r, z, &s);
      sink += s.d3 + s.d3_dr + s.d3_dz; }
    double t1 = now(); if (t1 - t0 < best_l) best_l = t1 - t0;
    t0 = now();
    for (int i = 0; i < n / 10; i++) {
      PREFIX_state_t st = {{0.0f, 0.5f + 1.5f * (float)(i % 89) / 89.0f,
                            0.3f + 2.5f * (float)(i % 97) / 97.0f, 0.7f * (float)(i % 7) / 7.0f}};
      PREFIX_command_t c = {1.0f, -0.5f, 0.0f, 0U, 0.001f}; PREFIX_output_t o;
      PREFIX_control_step(&st, &c, NULL, &o); sink += o.speed[1] + o.scale; }
    t1 = now(); if (t1 - t0 < best_s) best_s = t1 - t0;
    /* with memory: consecutive states differ, so acceleration limits bind (worst case) */
    PREFIX_memory_t mem; PREFIX_memory_init(&mem); t0 = now();
    for (int i = 0; i < n / 10; i++) {
      PREFIX_state_t st = {{0.0f, 0.5f + 1.5f * (float)(i % 89) / 89.0f,
                            0.3f + 2.5f * (float)(i % 97) / 97.0f, 0.7f * (float)(i % 7) / 7.0f}};
      PREFIX_command_t c = {(i % 5 == 0) ? 0.0f : 1.0f, -0.5f, 0.0f, 0U, 0.001f};
      PREFIX_output_t o;
      PREFIX_control_step(&st, &c, &mem, &o); sink += o.speed[1] + o.scale; }
    t1 = now(); if (t1 - t0 < best_m) best_m = t1 - t0;
    /* with memory along a smooth joint path (1 ms apart, as on the ECU), the command switching
     * direction every 500 steps and released every 4th time: the limits bind after each switch */
    PREFIX_memory_init(&mem); t0 = now();
    for (int i = 0; i < n / 10; i++) {
      float u = (float)(i % 20000) / 20000.0f;
      PREFIX_state_t st = {{0.0f, 0.6f + 0.8f * u, 1.2f + 0.9f * u, 0.2f + 0.9f * u}};
      int phase = (i / 500) % 4;
      PREFIX_command_t c = {(phase == 0) ? 0.8f : ((phase == 1) ? -0.5f : 0.0f),
                            (phase == 1) ? 0.6f : ((phase == 2) ? -0.7f : 0.0f), 0.0f, 0U,
                            0.001f};
      PREFIX_output_t o;
      PREFIX_control_step(&st, &c, &mem, &o); sink += o.speed[1] + o.scale; }
    t1 = now(); if (t1 - t0 < best_p) best_p = t1 - t0;
    t0 = now();
    for (int i = 0; i < n; i++) {
      PREFIX_schedule_t s; float r = 0.5f + 7.0f * (float)(i % 997) / 997.0f;
      float z = -4.0f + 8.0f * (float)(i % 991) / 991.0f; PREFIX_schedule_law(r, z, &s);
      sink += s.d3 + s.d3_dr + s.d3_dz; }
    t1 = now(); if (t1 - t0 < best_w) best_w = t1 - t0; }
  printf("%.2f %.2f %.2f %.2f %.2f\n", best_l / n * 1e9, best_s / (n / 10) * 1e9,
         best_m / (n / 10) * 1e9, best_p / (n / 10) * 1e9, best_w / n * 1e9);
  return sink > 1e30f; }
"""

TIMING_FIXED = LOOP_SIZES + r"""
#define _POSIX_C_SOURCE 199309L
#include "PREFIX.h"
#include <stdio.h>
#include <time.h>
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec; }
int main(void) {
  const int n = N_CALLS; volatile int sink = 0; double best = 1e9;
  for (int rep = 0; rep < REPEATS; rep++) {
    double t0 = now();
    for (int i = 0; i < n; i++) {
      PREFIX_schedule_t s; PREFIX_schedule(500 + 7000 * (i % 997) / 997,
                                           -4000 + 8000 * (i % 991) / 991, &s);
      sink += s.d3 + s.d3_dr + s.d3_dz; }
    double t1 = now(); if (t1 - t0 < best) best = t1 - t0; }
  printf("%.2f\n", best / n * 1e9); return sink == 12345; }
"""


TIMING_STEP_PAIR = LOOP_SIZES + r"""
#define _POSIX_C_SOURCE 199309L
#include "flt.h"
#include "fxp_step.h"
#include <stddef.h>
#include <stdio.h>
#include <time.h>
/* CPU time of this thread: the figures do not count time the shared machine gave to others */
static double now(void) { struct timespec t; clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec; }
#define Q(x) ((int32_t)((x) * 16777216.0f))
static void state_at(int i, int smooth, float q[4]) {
  if (smooth) { float u = (float)(i % 20000) / 20000.0f;
    q[0] = 0.0f; q[1] = 0.6f + 0.8f * u; q[2] = 1.2f + 0.9f * u; q[3] = 0.2f + 0.9f * u; }
  else { q[0] = 0.0f; q[1] = 0.5f + 1.5f * (float)(i % 89) / 89.0f;
    q[2] = 0.3f + 2.5f * (float)(i % 97) / 97.0f; q[3] = 0.7f * (float)(i % 7) / 7.0f; } }
static void command_at(int i, int smooth, float c[2]) {
  int phase = (i / 500) % 4;
  if (!smooth) { c[0] = 1.0f; c[1] = -0.5f; return; }
  c[0] = (phase == 0) ? 0.8f : ((phase == 1) ? -0.5f : 0.0f);
  c[1] = (phase == 1) ? 0.6f : ((phase == 2) ? -0.7f : 0.0f); }
int main(void) {
  const int n = N_STATES; volatile double sink = 0.0; double best[4] = {1e9, 1e9, 1e9, 1e9};
  static float qs[N_STATES][4]; static float cs[N_STATES][2];
  static fxp_fx_state_t fs[N_STATES]; static fxp_fx_command_t fc[N_STATES];
  for (int rep = 0; rep < REPEATS; rep++) {
    for (int smooth = 0; smooth < 2; smooth++) {
      for (int i = 0; i < n; i++) { state_at(i, smooth, qs[i]); command_at(i, smooth, cs[i]);
        for (int k = 0; k < 4; k++) { fs[i].q[k] = Q(qs[i][k]); }
        fc[i].r_dot = Q(cs[i][0]); fc[i].z_dot = Q(cs[i][1]); fc[i].slew_rate = 0;
        fc[i].couple_slew = 0U; }
      flt_memory_t mem; flt_memory_init(&mem); double t0 = now();
      for (int i = 0; i < n; i++) {
        flt_state_t st = {{qs[i][0], qs[i][1], qs[i][2], qs[i][3]}};
        flt_command_t c = {cs[i][0], cs[i][1], 0.0f, 0U, 0.001f}; flt_output_t o;
        flt_control_step(&st, &c, smooth ? &mem : NULL, &o); sink += o.speed[1]; }
      double t1 = now(); if (t1 - t0 < best[2 * smooth]) best[2 * smooth] = t1 - t0;
      fxp_fx_memory_t fm; fxp_fx_memory_init(&fm); t0 = now();
      for (int i = 0; i < n; i++) { fxp_fx_output_t o;
        fxp_fx_control_step(&fs[i], &fc[i], smooth ? &fm : NULL, &o); sink += o.speed[1]; }
      t1 = now(); if (t1 - t0 < best[2 * smooth + 1]) best[2 * smooth + 1] = t1 - t0; } }
  printf("%.2f %.2f %.2f %.2f\n", best[0] / n * 1e9, best[1] / n * 1e9, best[2] / n * 1e9,
         best[3] / n * 1e9);
  return sink == 12345.0; }
"""


def time_step_pair(spec: BoomSpec, defines: list[str]) -> list[float]:
    """ns of thread CPU time per control step, float32 step and integer step of the same spec
    linked into one program, on the same states (memoryless on jumping states; with memory
    along a smooth path with the command switching every 500 steps); best of 5 at -O2.
    Returns [float, integer, float with memory, integer with memory]. ``defines``: -D options
    of the loop sizes (LOOP_SIZES)."""
    flt = build_c_package(spec, ExportOptions(node_values="sampled", prefix="flt"))
    fxp = build_c_package(spec, ExportOptions(storage="int16", node_values="sampled",
                                              prefix="fxp"))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for name, text in {**flt.files, **fxp.files}.items():
            write_atomic(out / name, text)
        write_atomic(out / "timing.c", TIMING_STEP_PAIR)
        exe = out / "timing"
        sources = [out / f"{p}{part}.c" for p, parts in (("flt", ("", "_data")),
                                                         ("fxp", ("", "_data", "_step")))
                   for part in parts]
        subprocess.run([find_compiler(), "-std=c99", "-O2", *defines, f"-I{out}",
                        str(out / "timing.c"), *map(str, sources), "-lm", "-o", str(exe)],
                       check=True)
        return [float(v) for v in subprocess.run([str(exe)], capture_output=True, text=True,
                                                 check=True).stdout.split()]


def fixed_step(quick: bool = False) -> None:
    """The integer-only control step (int16 variant) against the float32 step: both linked into
    one program, same states, thread CPU time (issue 13: <= 250 ns; float <= 200 ns)."""
    print(f"integer control step vs float32 step (-O2, best of {1 if quick else 5}, thread CPU "
          f"time; memoryless | with memory along a smooth path); target <= 250 ns")
    from realistic import realistic_truck  # benchmarks/realistic.py

    names = ("paper-forwarder.yaml", "paper-forwarder-accel.yaml", "truck-loader.yaml",
             "truck-loader-offset.yaml")
    specs = [load_spec(SPEC.parent / name) for name in names[:1 if quick else None]]
    for spec in [*specs, realistic_truck(SPEC.parent.parent)]:  # the last: the valve model
        t = time_step_pair(spec, QUICK_DEFINES if quick else [])
        print(f"  {spec.name:<24} float32 {t[0]:6.1f} | {t[2]:6.1f} ns   integer "
              f"{t[1]:6.1f} | {t[3]:6.1f} ns   ratio {t[1] / t[0]:.2f} | {t[3] / t[2]:.2f}   "
              f"{'met' if max(t[1], t[3]) <= 250.0 else 'NOT met'}")


def time_package(pkg: CPackage, fixed: bool, defines: list[str]) -> list[float]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for name, text in pkg.files.items():
            write_atomic(out / name, text)
        src = (TIMING_FIXED if fixed else TIMING_FLOAT).replace("PREFIX", pkg.prefix)
        write_atomic(out / "timing.c", src)
        exe = out / "timing"
        subprocess.run([find_compiler(), "-std=c99", "-O2", *defines, f"-I{out}",
                        str(out / "timing.c"), str(out / f"{pkg.prefix}.c"),
                        str(out / f"{pkg.prefix}_data.c"), "-lm", "-o", str(exe)], check=True)
        return [float(v) for v in subprocess.run([str(exe)], capture_output=True, text=True,
                                                 check=True).stdout.split()]


def main() -> None:
    quick = _quick.take_flag(sys.argv)
    if "--fixed-step" in sys.argv:  # only the integer step's line
        fixed_step(quick)
        return
    defines = QUICK_DEFINES if quick else []
    spec = load_spec(SPEC)
    cmap = capacity_map(spec, 30, 30, 9) if quick else capacity_map(spec, 120, 120, 29)
    fitted = dataclasses.replace(spec, schedule=fit_circles(spec, cmap, design_speed=1.0))
    print(f"paper boom: generated C at -O2 (best of {1 if quick else 5})")
    print(f"  {'schedule':<18} {'storage':<8} {'nodes':<8} {'cap':>6} {'grid':>9} {'bytes':>6} "
          f"{'bound':>8} {'a-priori':>9} {'achieved':>9} {'design':>7} {'lookup':>8} {'step':>8}"
          f" {'law':>8}  target")
    rows = [(label, boom, storage, cap, nodes, False)
            for label, boom in (("paper one-circle", spec), ("fitted at 1 m/s", fitted))
            for storage in ("float32", "int16") for cap in (QUICK_CAPS if quick else CAPS)
            for nodes in ("minimax", "sampled")]
    rows += [("fitted at 1 m/s", fitted, "int16", cap, "minimax", True)
             for cap in (QUICK_CAPS if quick else CAPS)]
    for label, boom, storage, cap, nodes, pow2 in rows:
        t0 = time.perf_counter()
        pkg = build_c_package(boom, ExportOptions(storage=storage, max_bytes=cap,
                                                  node_values=nodes,
                                                  pow2_spacing=pow2))
        design = time.perf_counter() - t0
        t = pkg.tables
        times = time_package(pkg, storage == "int16", defines)
        step = f"{times[1]:6.1f}ns" if len(times) > 1 else "     -  "
        law = f"{times[4]:6.1f}ns" if len(times) > 4 else "     -  "
        met = pkg.table_bytes <= 8 * 1024 and t.error_bound_m <= 0.005
        kind = f"{storage}{' pow2' if pow2 else ''}"
        print(f"  {label:<18} {kind:<8} {nodes:<8} {cap:>6} "
              f"{t.r.count:>4}x{t.z.count:<4} {pkg.table_bytes:>6} "
              f"{t.error_bound_m * 1e3:6.2f}mm {t.a_priori_bound_m * 1e3:7.2f}mm "
              f"{t.achieved_error_m * 1e3:7.2f}mm "
              f"{design:6.1f}s {times[0]:6.1f}ns {step} {law}  "
              f"{'met' if met else '-'}")

    accel_step(quick)
    fixed_step(quick)
    solver_spread(spec, (6, 8) if quick else (20, 34))


def accel_step(quick: bool = False) -> None:
    """The control step of the paper boom with acceleration limits (booms/
    paper-forwarder-accel.yaml): memoryless (as the table above) and with memory, every 5th
    command a release, in the same run; target <= 200 ns with the limits active."""
    spec = load_spec(SPEC.parent / "paper-forwarder-accel.yaml")
    pkg = build_c_package(spec, ExportOptions(node_values="sampled"))
    times = time_package(pkg, False, QUICK_DEFINES if quick else [])
    print(f"control step with acceleration limits ({spec.name}, -O2, best of "
          f"{1 if quick else 5}): memoryless "
          f"{times[1]:.1f} ns; with memory along a smooth path {times[3]:.1f} ns "
          f"({times[3] / times[1]:.2f} x), on jumping states (worst case, mostly the "
          f"least-squares fallback) {times[2]:.1f} ns ({times[2] / times[1]:.2f} x)")


def solver_spread(spec: BoomSpec, nodes: tuple[int, int]) -> None:
    """How degenerate the minimax LP is: node values from interior point and simplex, after
    stage 1 alone and with the tie-breaking stage 2, on the paper schedule at ``nodes`` (20 x 34
    by default)."""
    from boomtool.core import table_design
    from boomtool.core.schedule import make_schedule
    from boomtool.core.table_design import mm_axis, table_domain, tabulate

    assert spec.schedule is not None
    schedule = make_schedule(spec.schedule)
    (r0, r1), (z0, z1) = table_domain(spec)
    nr, nz = nodes
    r, z = mm_axis(r0, (r1 - r0) / (nr - 1), nr), mm_axis(z0, (z1 - z0) / (nz - 1), nz)
    samples = tabulate(schedule, r, z, "sampled").d3
    print(f"minimax LP on the paper schedule, {nr} x {nz} nodes: interior point vs simplex")
    for unique, label in ((False, "stage 1 only"), (True, "with stage 2")):
        fits = {}
        for method in ("highs-ipm", "highs-ds"):
            table_design._LP_METHOD = method
            fits[method] = tabulate(schedule, r, z, "minimax", unique=unique)
        table_design._LP_METHOD = "highs-ipm"
        diff = np.abs(fits["highs-ipm"].d3 - fits["highs-ds"].d3)
        moved = int(np.sum(np.abs(fits["highs-ipm"].d3 - samples) > 1e-6))
        print(f"  {label:<13} nodes moved from their samples {moved:>4} of {samples.size}; "
              f"solvers differ in {int(np.sum(diff > 1e-6)):>3} nodes, by up to "
              f"{diff.max() * 1e3:6.2f} mm; bound {fits['highs-ipm'].error_bound_m * 1e3:.2f} mm")


if __name__ == "__main__":
    main()
