"""The valve-aware law's figures (issue 27): the motion gates of the realistic truck loader
(benchmarks/realistic.py: ramps on every joint, 80 ms lag, 30 ms delay, 5 % dead band) under the
law that brakes on the measured position (control.braking: measured) and under the default one
(predicted), on the full scenario battery and its four plants, in the same run.

Run: python benchmarks/bench_valve_law.py [--scenarios full|quick|none] [--quick]
Prints per gate the value and pass/fail of both laws (about a minute for both, full battery).
The figures docs/control.md, README.md and docs/history.md quote come from here. --quick (CI,
benchmarks/_quick.py): --scenarios none unless given (the motion gates judge the cycles only),
and the capacity gates on a 30 x 30 map.
"""

from __future__ import annotations

import argparse
import time

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)
from realistic import Braking, realistic_truck  # benchmarks/realistic.py
from revision import ROOT

from boomtool.core.fit import capacity_map
from boomtool.core.gates import MAP_ND3, evaluate_spec

GATES = ("end_stop_speed", "release_distance", "off_line", "accel_limits", "chatter", "robust",
         "cycles")
LAWS: tuple[Braking, ...] = ("measured", "predicted")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenarios", choices=("full", "quick", "none"),
                        help="default: full (with --quick: none)")
    _quick.add_flag(parser)
    args = parser.parse_args()
    level = args.scenarios or ("none" if args.quick else "full")
    results = {}
    for braking in LAWS:
        t0 = time.perf_counter()
        spec = realistic_truck(ROOT, braking)
        cmap = capacity_map(spec, 30, 30, MAP_ND3) if args.quick else None  # None: the gates'
        results[braking] = evaluate_spec(spec, scenarios=level, cmap=cmap)
        print(f"{braking}: {time.perf_counter() - t0:.1f} s ({level} battery)")
    print(f"{'gate':<18} {'measured':>22} {'predicted (default)':>22}")
    for gate in GATES:
        cells = []
        for braking in LAWS:
            g = results[braking].gate(gate)
            value = "-" if g.value is None else f"{g.value:.4g}"
            cells.append(f"{value} {'pass' if g.passed else 'FAIL'}")
        print(f"{gate:<18} {cells[0]:>22} {cells[1]:>22}")
    for gate in GATES:
        g = results["predicted"].gate(gate)
        if g.passed is False:
            print(f"  predicted {gate}: {g.message[:300]}")


if __name__ == "__main__":
    main()
