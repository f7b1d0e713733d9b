"""Valve command ranges along each boom's work cycles (issue 13's valve layer).

Run: python benchmarks/valve_ranges.py [--quick]   (--quick, CI's run, benchmarks/_quick.py: the
paper boom and the truck loader only)
For every spec in booms/ with hydraulics and a schedule: simulate each cycle (exact
saturation, the simulator's ideal actuators: joint speeds as commanded), put every step's joint
positions and speeds through :func:`boomtool.core.valves.valve_commands` with the generic flow
curves, and print per joint the command range [mA] (negative: the negative direction's
solenoid), the largest flow fraction of the rated flow, the largest cylinder speed and the share
of the cycle time the valve is open. The paper boom has no hydraulics section, so no valve layer.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)
import numpy as np

from boomtool.adapters.io.loader import load_spec
from boomtool.core.cycles import standard_cycles
from boomtool.core.simulate import SERIES_COLUMNS, simulate_cycle
from boomtool.core.spec import JOINT_NAMES
from boomtool.core.valves import DEAD_BAND_MA, FULL_FLOW_MA, ValveModel, valve_commands

BOOMS = Path(__file__).resolve().parent.parent / "booms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _quick.add_flag(parser)
    quick = parser.parse_args().quick
    paths = sorted(BOOMS.glob("*.yaml"))
    cols = {n: SERIES_COLUMNS.index(n) for n in SERIES_COLUMNS}
    print(f"valve layer: generic curves, dead band {DEAD_BAND_MA:.0f} mA, rated flow at "
          f"{FULL_FLOW_MA:.0f} mA")
    for path in _quick.booms(paths) if quick else paths:
        spec = load_spec(path)
        model = ValveModel.from_spec(spec)
        if model is None or spec.hydraulics is None or spec.schedule is None:
            print(f"{path.name}: no hydraulics section, no valve layer")
            continue
        rated = ", ".join(f"{n} {p * 6e4:.1f}/{m * 6e4:.1f}" for n, p, m in
                          zip(JOINT_NAMES, model.rated_pos, model.rated_neg, strict=True))
        print(f"{path.name}: rated flow +/- [L/min]: {rated}; pump "
              f"{spec.hydraulics.pump_flow * 6e4:.0f} L/min")
        for cycle in standard_cycles(spec):
            series = simulate_cycle(spec, cycle, "exact").series
            q = series[:, cols["theta_slew_rad"]:cols["d3_m"] + 1]
            qdot = series[:, cols["speed_slew_rad_per_s"]:cols["speed_extension_m_per_s"] + 1]
            out = valve_commands(spec, model, q, qdot)
            print(f"  cycle {cycle.name} ({series[-1, cols['t_s']]:.2f} s), total flow max "
                  f"{out.flow.sum(axis=1).max() * 6e4:.1f} L/min")
            for i, name in enumerate(JOINT_NAMES):
                cmd = out.command_ma[:, i]
                cyl = np.nanmax(np.abs(out.cylinder_speed[:, i])) if not np.all(
                    np.isnan(out.cylinder_speed[:, i])) else float("nan")
                print(f"    {name:<10} command {cmd.min():7.1f} .. {cmd.max():6.1f} mA, "
                      f"flow fraction max {out.fraction[:, i].max():.3f}, cylinder speed max "
                      f"{cyl * 1e3:6.1f} mm/s, open {np.mean(cmd != 0.0) * 100:5.1f} % of the "
                      f"time")


if __name__ == "__main__":
    main()
