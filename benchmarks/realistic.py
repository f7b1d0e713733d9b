"""The realistic truck loader the valve-aware law is measured on (issue 27): booms/truck-loader.yaml
with acceleration/deceleration limits on every joint, 80 ms valve lag, 30 ms delay, 5 % dead band
(as tests/test_scenarios.py::ramped). Shared by the benchmarks (run from benchmarks/)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Literal

from boomtool.adapters.io.loader import load_spec
from boomtool.core.spec import BoomSpec

#: (acceleration, deceleration) per joint [rad/s², m/s²].
RAMPS = {"slew": (0.35, 0.5), "boom": (0.5, 0.8), "jib": (0.6, 0.9), "extension": (0.5, 0.8)}
#: the law's braking (boomtool.core.spec.ControlSpec.braking)
Braking = Literal["predicted", "measured"]


def realistic_truck(root: Path, braking: Braking = "predicted") -> BoomSpec:
    """The truck loader with ramps and valves; ``braking``: the law's (control.braking)."""
    spec = load_spec(root / "booms" / "truck-loader.yaml")
    joints = {n: dataclasses.replace(j, accel_max=RAMPS[n][0], decel_max=RAMPS[n][1],
                                     valve_lag=0.08, valve_delay=0.03, valve_dead_band=0.05)
              for n, j in spec.joints.items()}
    return dataclasses.replace(spec, joints=joints, control=dataclasses.replace(
        spec.control, braking=braking), metadata=dataclasses.replace(
        spec.metadata, name="truck-loader-valves"))
