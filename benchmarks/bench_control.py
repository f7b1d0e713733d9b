"""Control step and paper-cycle speed, against a naive step in the same run.

Run: python benchmarks/bench_control.py [--identical-to REV] [--quick]
Prints µs per control step (exact and paper saturation) and for a naive step
(np.linalg.pinv of the 2×3 Jacobian plus clipping each joint to its limit), and the wall time of
the whole paper cycle A→B→C→A at dt = 1 ms. Targets (issue 3): ≤ 10 µs per step, ≤ 0.3 s per
cycle on a 2-core machine; issue 11: ≤ 12 µs per step with acceleration limits active
("accel, random": the paper boom with limits, the state carried across random states so the
limits bind, every 5th command a release, mostly the least-squares fallback; "accel, cycle":
that boom's paper cycle replayed step by step; issue 14: "exact, offsets" is the general P law
of an offset geometry; "control_steps": verify.batch.control_steps, the memoryless step for many
states at once in numpy, per state, on 10^5 random states; issue 15: "control_steps, pump": the
same with the pump, on the offset truck loader). Best of several repeats, to damp a
shared machine's noise.

--identical-to REV (a git revision): instead, run random command sequences through the step
(with memory: acceleration limits, the pump, the least-squares fallback, the tip ramp; both
saturation modes; four booms) and 200,000 direct box_least_squares calls (zero columns, rank
one, point boxes) with this tree's code and with REV's (``git archive``, a subprocess), and
print whether every output is the same bit for bit: the proof for a speedup that should not
change a number. benchmarks/sim_digest.py proves the same for whole simulations.

--quick (CI, benchmarks/_quick.py): a few hundred calls per figure, one repeat, 1,000 states in
the batches; with --identical-to, 2 sequences of 100 steps and 2,000 box_least_squares calls.
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
import tempfile
import time
import timeit
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)
import numpy as np
from revision import extract  # benchmarks/revision.py

from boomtool.adapters.io.loader import load_spec
from boomtool.core.control import Controller, StepState, control_step
from boomtool.core.kinematics import jacobian_planar
from boomtool.core.schedule import make_schedule
from boomtool.core.simulate import SERIES_COLUMNS, simulate

if TYPE_CHECKING:  # (a name older trees lack: step_outputs imports this module there)
    from boomtool.core.control import SaturationMode

ROOT = Path(__file__).resolve().parent.parent
SPEC = ROOT / "booms" / "paper-forwarder.yaml"
MODES: tuple[SaturationMode, ...] = ("exact", "paper")


def naive_step(spec, q, r_dot, z_dot):
    """A pseudo-inverse step with per-joint clipping: the baseline a first attempt would write."""
    jac = jacobian_planar(spec.geometry, q[1], q[2], q[3])
    qdot = np.linalg.pinv(jac) @ np.array([r_dot, z_dot])
    limits = np.array([spec.joints[n].speed_pos for n in ("boom", "jib", "extension")])
    return np.clip(qdot, -limits, limits)


def main(quick: bool = False) -> None:
    number, repeat = (200, 1) if quick else (20000, 5)

    def per_call_us(fn: Callable[[], object]) -> float:
        return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6

    spec = load_spec(SPEC)
    assert spec.schedule is not None  # (every bundled boom has one)
    schedule = make_schedule(spec.schedule)
    rng = np.random.default_rng(1)
    states = [(0.0, rng.uniform(0.3, 2.0), rng.uniform(0.3, 2.8), rng.uniform(0, 1.4))
              for _ in range(64)]
    cmds = [(math.cos(a), math.sin(a)) for a in rng.uniform(0, 2 * math.pi, 64)]
    idx = iter(range(10**9))

    def pick():
        i = next(idx) & 63
        return states[i], cmds[i]

    print(f"control step on {spec.name} (64 random states and commands, best of {repeat})")
    results: dict[str, float] = {}
    for mode in MODES:
        ctrl = Controller.from_spec(spec, schedule, mode)

        def run(ctrl=ctrl):
            q, c = pick()
            control_step(ctrl, q, c[0], c[1])

        results[mode] = per_call_us(run)

    def run_naive():
        q, c = pick()
        naive_step(spec, q, c[0], c[1])

    results["naive pinv+clip"] = per_call_us(run_naive)
    # the general P law of an offset geometry (issue 14): the paper boom with the offsets of
    # booms/truck-loader-offset.yaml, same states and commands
    offsets = dict(pivot_offset=0.3, lateral_offset=0.25, jib_joint_offset=0.1,
                   extension_offset=0.15, tool_along=0.2, tool_normal=0.0)
    ctrl_offsets = Controller.from_spec(
        dataclasses.replace(spec, geometry=dataclasses.replace(spec.geometry, **offsets)),
        schedule, "exact")

    def run_offsets():
        q, c = pick()
        control_step(ctrl_offsets, q, c[0], c[1])

    results["exact, offsets"] = per_call_us(run_offsets)
    # many memoryless states at once (numpy; equal to control_step bit for bit)
    # (not in older trees, where step_outputs imports this module: --identical-to)
    from boomtool.adapters.verify.batch import control_steps

    exact = Controller.from_spec(spec, schedule, "exact")
    count = 1000 if quick else 100_000
    lo, hi = np.array(exact.lower), np.array(exact.upper)
    q_many = rng.uniform(lo, hi, (count, 4))
    heading = rng.uniform(0, 2 * math.pi, count)
    batch = (q_many, np.cos(heading), np.sin(heading), rng.uniform(-0.5, 0.5, count),
             np.arange(count) % 2 == 1)
    batch_repeat = 1 if quick else 3
    results["control_steps"] = min(timeit.repeat(lambda: control_steps(exact, *batch), number=1,
                                                 repeat=batch_repeat)) / count * 1e6
    # ... with the pump (issue 15): the offset truck loader, 20,000 random states, tip commands
    # up to 2.5 m/s and slew rates up to 1 rad/s, so that the pump binds on most rows
    truck = load_spec(SPEC.parent / "truck-loader-offset.yaml")
    assert truck.schedule is not None
    pumped = Controller.from_spec(truck, make_schedule(truck.schedule), "exact")
    count = 1000 if quick else 20_000
    lo, hi = np.array(pumped.lower), np.array(pumped.upper)
    cmd = rng.uniform(-2.5, 2.5, (count, 3))
    pump_batch = (rng.uniform(lo, hi, (count, 4)), cmd[:, 0], cmd[:, 1], cmd[:, 2] / 2.5,
                  np.arange(count) % 2 == 1)
    results["control_steps, pump"] = min(timeit.repeat(lambda: control_steps(pumped, *pump_batch),
                                                       number=1, repeat=batch_repeat)) / count * 1e6
    bound = np.mean([control_step(pumped, tuple(q.tolist()), float(rd), float(zd), float(sr),
                                  bool(couple)).pump_limited
                     for q, rd, zd, sr, couple in zip(*(a[:2000] for a in pump_batch),
                                                      strict=True)])
    # the step with acceleration limits active (issue 11): the paper boom with limits, one
    # StepState carried from call to call across the random states, every 5th command released
    accel_spec = load_spec(SPEC.parent / "paper-forwarder-accel.yaml")
    assert accel_spec.schedule is not None
    ctrl = Controller.from_spec(accel_spec, make_schedule(accel_spec.schedule), "exact")
    state = StepState()
    calls = iter(range(10**9))

    def run_accel():
        q, c = pick()
        if next(calls) % 5 == 0:
            control_step(ctrl, q, 0.0, 0.0, 0.0, False, state)
        else:
            control_step(ctrl, q, c[0], c[1], 0.0, False, state)

    results["accel, random"] = per_call_us(run_accel)
    # ... with the valve model active (issue 27): the realistic truck (lag, delay, dead band),
    # the same pattern of random states and releases
    from realistic import realistic_truck  # benchmarks/realistic.py

    valves = realistic_truck(ROOT)
    assert valves.schedule is not None
    ctrl_valves = Controller.from_spec(valves, make_schedule(valves.schedule), "exact")
    valve_state = StepState()
    truck_states = [tuple(float(v) for v in rng.uniform(ctrl_valves.lower, ctrl_valves.upper))
                    for _ in range(64)]

    def run_valves():
        k = next(calls)
        q, c = truck_states[k & 63], cmds[k & 63]
        if k % 5 == 0:
            control_step(ctrl_valves, q, 0.0, 0.0, 0.0, False, valve_state)
        else:
            control_step(ctrl_valves, q, 0.5 * c[0], 0.5 * c[1], 0.0, False, valve_state)

    results["valves, random"] = per_call_us(run_valves)
    # ... and along the simulated paper cycle of that boom, the states and commands replayed in
    # order with one state (the limits bind at every start, stop and corner)
    cycle_run = simulate(accel_spec).cycles[0]
    col = SERIES_COLUMNS.index
    seq = [(tuple(float(v) for v in row[col("theta_slew_rad"):col("d3_m") + 1]),
            float(row[col("cmd_r_dot_m_per_s")]), float(row[col("cmd_z_dot_m_per_s")]))
           for row in cycle_run.series]
    share = float(np.mean(cycle_run.column("accel_limited")))
    cycle_state = StepState()
    pos = iter(range(10**9))

    def run_cycle():
        q, rd, zd = seq[next(pos) % len(seq)]
        control_step(ctrl, q, rd, zd, 0.0, False, cycle_state)

    def run_cycle_memoryless():
        q, rd, zd = seq[next(pos) % len(seq)]
        control_step(ctrl, q, rd, zd, 0.0, False)

    results["cycle, no state"] = per_call_us(run_cycle_memoryless)
    results["accel, cycle"] = per_call_us(run_cycle)
    print(f"  (accel, random: the state carried across random states, every 5th command a "
          f"release; accel, cycle: the paper cycle replayed, {share:.0%} of its steps at an "
          f"acceleration limit; cycle, no state: the same steps without acceleration limits; "
          f"control_steps, pump: the pump binds on {bound:.0%} of the rows; valves, random: "
          f"the truck with ramps and its valve model (issue 27, target <= 12 us))")
    for name, us in results.items():
        base = results["cycle, no state"] if name == "accel, cycle" else results["exact"]
        print(f"  {name:<19} {us:7.2f} us/step   ({us / results['naive pinv+clip']:.2f} x naive, "
              f"{us / base:.2f} x {'no state' if name == 'accel, cycle' else 'exact'})")
    runs = 1 if quick else 3
    print(f"paper cycle A-B-C-A at dt = 1 ms, end to end (best of {runs})")
    for mode in MODES:
        best = math.inf
        for _ in range(runs):
            t0 = time.perf_counter()
            res = simulate(spec, mode=mode)
            best = min(best, time.perf_counter() - t0)
        steps = len(res.cycles[0].series)
        print(f"  {mode:<6} {best:6.3f} s for {steps} steps ({best / steps * 1e6:.1f} us/step "
              f"with integration and logging)")


def step_outputs(out: str, quick: bool = False) -> None:
    """Save the outputs :func:`identical_to` compares to ``out`` (.npz): per boom and mode the
    results of 8 random command sequences of 1,500 steps with memory, and box_least_squares
    (``quick``: 2 sequences of 100 steps, 2,000 calls)."""
    from boomtool.core.control import box_least_squares

    sequences, steps, calls = (2, 100, 2000) if quick else (8, 1500, 200_000)
    arrays: dict[str, np.ndarray] = {}
    # (boom, acceleration limits, deceleration limits, tip ramp (tip_accel, tip_jerk)); None:
    # the spec's
    cases = [("truck-loader.yaml", (0.8, 1.5, 2.0, 1.0), (1.6, 3.0, 1.0, 2.0), None),
             ("harvester-long-reach.yaml", (0.8, 1.5, 2.0, 1.0), None, None),
             ("truck-loader-offset.yaml", None, None, None),
             ("paper-forwarder-accel.yaml", None, None, None),
             ("paper-forwarder-accel.yaml", None, None, (3.0, 30.0)),
             ("truck-loader.yaml", (0.8, 1.5, 2.0, 1.0), None, (2.0, math.inf))]
    for name, accel, decel, ramp in cases:
        spec = load_spec(ROOT / "booms" / name)
        assert spec.schedule is not None
        for mode in MODES:
            ctrl = Controller.from_spec(spec, make_schedule(spec.schedule), mode)
            if accel is not None:
                ctrl = dataclasses.replace(ctrl, accel=accel,
                                           decel=(math.inf,) * 4 if decel is None else decel)
            if ramp is not None:
                ctrl = dataclasses.replace(ctrl, tip_accel=ramp[0], tip_jerk=ramp[1])
            rng = np.random.default_rng(1)
            rows = []
            for k in range(sequences):
                state = StepState()
                q = [lo + rng.uniform(0.05, 0.95) * (hi - lo)
                     for lo, hi in zip(ctrl.lower, ctrl.upper, strict=True)]
                rd = zd = slew = 0.0
                for _ in range(steps):
                    if rng.random() < 0.03:
                        heading, mag = rng.uniform(0, 2 * math.pi), rng.uniform(0, 2.5)
                        rd, zd = ((mag * math.cos(heading), mag * math.sin(heading))
                                  if rng.random() >= 0.25 else (0.0, 0.0))
                        slew = rng.uniform(-0.8, 0.8) if rd or zd else 0.0
                    res = control_step(ctrl, tuple(q), rd, zd, slew, bool(k % 2), state)
                    rows.append([*res.joint_speed, res.scale, res.pump_limited, res.deviated,
                                 res.accel_limited, *res.saturated, *res.blocked,
                                 res.singular, res.d3_schedule])
                    q = [min(max(q[i] + 1e-3 * res.joint_speed[i], ctrl.lower[i]),
                             ctrl.upper[i]) for i in range(4)]
            key = f"{name} {mode}" + ("" if ramp is None else f" ramp {ramp[0]:g}, {ramp[1]:g}")
            arrays[key] = np.array(rows, dtype=float)
    rng = np.random.default_rng(3)
    boxes = []
    for k in range(calls):
        jac = rng.uniform(-3, 3, (2, 3))
        if k % 7 == 0:
            jac[:, rng.integers(0, 3)] = 0.0
        if k % 11 == 0:
            jac[1] = jac[0] * rng.uniform(-2, 2)
        centre, width = rng.uniform(-1, 1, 3), rng.uniform(0, 0.5, 3)
        if k % 5 == 0:
            width[rng.integers(0, 3)] = 0.0
        target = rng.uniform(-2, 2, 2) if k % 13 else np.zeros(2)
        boxes.append(box_least_squares((tuple(jac[0].tolist()), tuple(jac[1].tolist())),
                                       tuple(target.tolist()), tuple((centre - width).tolist()),
                                       tuple((centre + width).tolist())))
    arrays["box_least_squares"] = np.array(boxes)
    np.savez(out, allow_pickle=False, **arrays)  # (np.load's default: no pickles)


def identical_to(rev: str, quick: bool = False) -> None:
    """Print, per boom and mode, whether this tree's step gives REV's outputs bit for bit."""
    with tempfile.TemporaryDirectory() as tmp:
        old = extract(rev, Path(tmp) / "old")
        files: dict[str, Path] = {}
        for label, tree in (("this tree", ROOT), (rev, old)):
            files[label] = Path(tmp) / f"{len(files)}.npz"
            code = (f"import sys; sys.path.insert(0, {str(tree)!r}); "
                    f"sys.path.insert(1, {str(ROOT / 'benchmarks')!r}); "
                    f"import bench_control; "
                    f"bench_control.step_outputs({str(files[label])!r}, quick={quick})")
            env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
            subprocess.run([sys.executable, "-c", code], check=True, cwd=tree, env=env)
        new, ref = np.load(files["this tree"]), np.load(files[rev])
        print(f"control step outputs of this tree against {rev} (bit for bit)")
        for key in ref.files:
            same = np.array_equal(new[key].view(np.int64), ref[key].view(np.int64))
            print(f"  {key:<46} {len(ref[key]):>7} rows  {'identical' if same else 'DIFFERENT'}")


if __name__ == "__main__":
    quick = _quick.take_flag(sys.argv)
    if "--identical-to" in sys.argv:
        identical_to(sys.argv[sys.argv.index("--identical-to") + 1], quick)
    else:
        main(quick)
