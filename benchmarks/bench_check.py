"""`boomtool check` over all of booms/ with --jobs 1 and --jobs 2 (wall time, same results).

Run: python benchmarks/bench_check.py [--scenarios full|quick|none] [--controller auto|c|python]
    [--quick]
(--scenarios quick for a short run; the default is what `check` does). --quick (CI,
benchmarks/_quick.py): only the two paper booms, --scenarios none unless given.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

from boomtool.adapters.io import check_results
from boomtool.app import check as gating

BOOMS = Path(__file__).resolve().parent.parent / "booms"
#: --quick: two variants, so that --jobs 2 still runs two processes
QUICK_BOOMS = ("paper-forwarder.yaml", "paper-forwarder-accel.yaml")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenarios", choices=("full", "quick", "none"),
                        help="default: full (with --quick: none)")
    parser.add_argument("--controller", default="auto", choices=gating.CONTROLLERS)
    _quick.add_flag(parser)
    args = parser.parse_args()
    if args.scenarios is None:
        args.scenarios = "none" if args.quick else "full"
    rules = dataclasses.replace(gating.Criteria(), scenarios=args.scenarios,
                                controller=args.controller)
    paths = gating.spec_paths([str(BOOMS / name) for name in QUICK_BOOMS] if args.quick
                              else [str(BOOMS)])
    times: dict[int, float] = {}
    results: dict[int, list[gating.VariantResult]] = {}
    for jobs in (1, 2):
        t0 = time.perf_counter()
        results[jobs] = gating.run_checks(paths, rules, jobs=jobs)
        times[jobs] = time.perf_counter() - t0
    same = check_results.to_json(results[1]) == check_results.to_json(results[2])
    print(f"boomtool check on {len(paths)} variants in booms/ (--scenarios {args.scenarios}, "
          f"--controller {args.controller})")
    for jobs, seconds in times.items():
        print(f"  --jobs {jobs}: {seconds:6.1f} s")
    print(f"  speed-up {times[1] / times[2]:.2f} x; identical results: {same}")
    print(check_results.format_table(results[1]))


if __name__ == "__main__":
    main()
