"""The tip ramp's stop limit (issue 27, docs/decisions.md D19): the truck loader with a start
ramp of 0.6 m/s², its stop ramped at the same rate (the law before D19: one ramp for start and
stop) against the stop without a limit of its own (the default), without and with valves on
every joint (80 ms lag, 30 ms delay, 5 % dead band). Prints, per variant, the data-sheet and
motion gates the stop ramp moves (pressure_margin, release_distance, off_line, chatter,
robust) with their values, and the scenario runs that pass.

Run: python benchmarks/bench_stop_ramp.py [--quick]   (full battery: a few minutes; --quick:
the quick battery, a smoke run)
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import _quick

from boomtool.adapters.io.loader import load_spec
from boomtool.core.gates import evaluate_spec
from boomtool.core.motion_gates import scenario_rows
from boomtool.core.spec import BoomSpec

ROOT = Path(__file__).resolve().parent.parent
GATES = ("pressure_margin", "release_distance", "off_line", "chatter", "robust")
TIP_ACCEL = 0.6


def variant(spec: BoomSpec, tip_decel: float | None, valves: bool) -> BoomSpec:
    """``spec`` with the start ramp, the stop limit ``tip_decel`` and, with ``valves``, the
    realistic valves on every joint."""
    control = dataclasses.replace(spec.control, tip_accel=TIP_ACCEL, tip_decel=tip_decel)
    joints = spec.joints
    if valves:
        joints = {n: dataclasses.replace(j, valve_lag=0.08, valve_delay=0.03,
                                         valve_dead_band=0.05) for n, j in joints.items()}
    return dataclasses.replace(spec, control=control, joints=joints)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    _quick.add_flag(parser)
    args = parser.parse_args()
    scenarios = "quick" if args.quick else "full"
    truck = load_spec(ROOT / "booms" / "truck-loader.yaml")
    print(f"truck loader, tip_accel {TIP_ACCEL} m/s^2, scenario battery: {scenarios}")
    for name, decel, valves in (("one ramp (stop at tip_accel)", TIP_ACCEL, False),
                                ("own stop (none: at once)", None, False),
                                ("own stop, 80/30 ms valves, 5 % band", None, True)):
        ev = evaluate_spec(variant(truck, decel, valves), scenarios=scenarios)
        cells = []
        for gate in GATES:
            g = ev.gate(gate)
            mark = "ok" if g.passed else ("--" if g.passed is None else "FAIL")
            value = "" if g.value is None else f" {g.value:.3g}"
            cells.append(f"{gate} {mark}{value}")
        runs = scenario_rows(ev.battery, {}) if ev.battery is not None else []
        passing = sum(1 for r in runs if r["passed"])
        print(f"  {name:38s} " + "; ".join(cells) + f"; runs passing {passing}/{len(runs)}")


if __name__ == "__main__":
    main()
