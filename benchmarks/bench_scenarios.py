"""The scenario battery's cost (issue 26): per spec, the battery on every plant in one process
(one core), and `boomtool check booms/` now against a revision from before the battery, both
run here in the same session.

Run: python benchmarks/bench_scenarios.py [--against REV] [--skip-check] [--quick]

Per spec (every YAML in booms/, and the truck loader with issue 26's realistic valves: accel/
decel on every joint, 80 ms lag, 30 ms delay, 5 % dead band): the scenarios, the plants, the
battery's wall time (the target: <= 30 s for the truck loader on one core) and the simulated
time it covers. Then `boomtool check booms/` (default: --scenarios full, --jobs 1) of this
tree and of REV (default 395f246, the last commit before the battery) in subprocesses, and
their ratio. --quick (CI, benchmarks/_quick.py): the quick battery on the realistic truck only,
and `check booms/paper-forwarder.yaml --scenarios none --controller python` of this tree
against itself (or REV, if given).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)
from revision import ROOT, tree_at

from boomtool.adapters.io.loader import load_spec
from boomtool.core.scenarios import run_battery
from boomtool.core.spec import BoomSpec

BOOMS = ROOT / "booms"
BASELINE = "395f246"
RAMPS = {"slew": (0.35, 0.5), "boom": (0.5, 0.8), "jib": (0.6, 0.9), "extension": (0.5, 0.8)}


def realistic(spec: BoomSpec) -> BoomSpec:
    """Issue 26's truck: accel/decel limits on every joint, 80 ms lag, 30 ms delay, 5 %."""
    joints = {n: dataclasses.replace(j, accel_max=RAMPS[n][0], decel_max=RAMPS[n][1],
                                     valve_lag=0.08, valve_delay=0.03, valve_dead_band=0.05)
              for n, j in spec.joints.items()}
    return dataclasses.replace(spec, joints=joints, metadata=dataclasses.replace(
        spec.metadata, name=spec.name + " (realistic valves)"))


def battery_costs(quick: bool = False) -> None:
    specs = [] if quick else [load_spec(p) for p in sorted(BOOMS.glob("*.yaml"))]
    specs.append(realistic(load_spec(BOOMS / "truck-loader.yaml")))
    level = "quick" if quick else "full"
    print(f"scenario battery{' (quick)' if quick else ''}, one process (one core):")
    for spec in specs:
        if spec.schedule is None:
            print(f"  {spec.name}: no schedule, no battery")
            continue
        t0 = time.perf_counter()
        result = run_battery(spec, level=level)
        seconds = time.perf_counter() - t0
        simulated = sum(m.duration_s for m in result.measures)
        failing = sum(bool(m.error) for m in result.measures)
        print(f"  {spec.name:<36} {len(result.scenarios):3d} scenarios x "
              f"{len(result.plants)} plants: {seconds:6.1f} s wall for {simulated:6.1f} s "
              f"simulated ({seconds / simulated * 1e3:.2f} ms per simulated s)"
              + (f"; {failing} runs failed" if failing else ""))


def check_time(tree: Path, label: str, args: list[str]) -> float:
    """Wall time of `boomtool check ARGS` run from ``tree`` in a subprocess [s]."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", "from boomtool.app.cli import main; main()",
                           "check", *args], env=env, capture_output=True, text=True,
                          cwd=tree)
    seconds = time.perf_counter() - t0
    print(f"  {label}: {seconds:6.1f} s (exit {done.returncode})")
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", help=f"the revision to compare with (default {BASELINE}; "
                                          f"with --quick, this tree)")
    parser.add_argument("--skip-check", action="store_true", help="only the battery costs")
    _quick.add_flag(parser)
    args = parser.parse_args()
    against = args.against or (None if args.quick else BASELINE)
    battery_costs(args.quick)
    if args.skip_check:
        return
    target = "paper-forwarder.yaml" if args.quick else ""  # "": every spec in booms/
    options = ["--scenarios", "none", "--controller", "python"] if args.quick else []
    check = [str(BOOMS / target), *options]
    print(f"boomtool check {' '.join([f'booms/{target}', *options])} (--jobs 1), this tree "
          f"against", against or "this tree")
    now = check_time(ROOT, "this tree", check)
    with tempfile.TemporaryDirectory(prefix="bench-scenarios-") as tmp:
        before = check_time(tree_at(against, Path(tmp)), against or "this tree", check)
    print(f"  ratio {now / before:.1f} x")


if __name__ == "__main__":
    main()
