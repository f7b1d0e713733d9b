"""The valve-aware law's figures (issue 27): the motion gates of the realistic truck loader
(benchmarks/realistic.py: ramps on every joint, 80 ms lag, 30 ms delay, 5 % dead band) under the
law that brakes on the measured position (control.braking: measured) and under the default one
(predicted), on the full scenario battery and its four plants, in the same run.

Run: python benchmarks/bench_valve_law.py [--scenarios full|quick]
Prints per gate the value and pass/fail of both laws (about a minute for both, full battery).
The figures docs/control.md, README.md and docs/history.md quote come from here.
"""

from __future__ import annotations

import argparse
import time

from realistic import realistic_truck  # benchmarks/realistic.py (scripts run from benchmarks/)
from revision import ROOT

from boomtool.core.gates import evaluate_spec

GATES = ("end_stop_speed", "release_distance", "off_line", "accel_limits", "chatter", "robust",
         "cycles")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenarios", default="full", choices=("full", "quick"))
    level = parser.parse_args().scenarios
    results = {}
    for braking in ("measured", "predicted"):
        t0 = time.perf_counter()
        results[braking] = evaluate_spec(realistic_truck(ROOT, braking), scenarios=level)
        print(f"{braking}: {time.perf_counter() - t0:.1f} s ({level} battery)")
    print(f"{'gate':<18} {'measured':>22} {'predicted (default)':>22}")
    for gate in GATES:
        cells = []
        for braking in ("measured", "predicted"):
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
