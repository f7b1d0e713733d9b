"""The scenario battery's data: what a scenario is, the plants it runs on, what it measures,
and the battery's settings (:mod:`boomtool.core.scenarios` generates and runs it,
:mod:`boomtool.core.measures` measures a run)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from boomtool.core.plant import ValveDynamics
from boomtool.core.replay import JoystickTrace, TaskTiming

#: How much of the battery runs: ``full`` (every scenario on every plant, the default),
#: ``quick`` (the first scenario of each kind, on the spec's plant and the slowest valves) or
#: ``none`` (no scenario; the motion gates judge the cycles on the spec's plant only).
LEVELS: tuple[str, ...] = ("full", "quick", "none")
#: Kinds of scenario, in the battery's order.
KINDS: tuple[str, ...] = ("release", "reversal", "end_stop", "boundary", "creep", "line",
                          "timing")
#: Full deflection is held this long before a release [s] (less where the workspace is short).
HOLD_S = 1.5
#: After the release the run goes on until the valves are empty, at most this long [s].
SETTLE_S = 4.0
#: Creep deflection: this much above the joystick dead band [share of full deflection].
CREEP_ABOVE_DEAD_BAND = 0.02
#: The late task: ±30 % period jitter and one 20 ms stall (issue 26).
LATE_TASK = TaskTiming(jitter=0.30, stalls=((0.8, 0.020),), seed=26, substeps=10)
#: A joint "sits on a limit" within this share of its travel of it (chatter is counted there).
AT_LIMIT_SHARE = 0.005
#: Accelerations below this share of the joint's limit are not counted as sign changes.
CHATTER_FLOOR = 0.05
#: Factors on valve lag and delay of the robustness runs.
ROBUST_FACTORS: tuple[float, ...] = (0.5, 1.5)
#: End-stop pushes: the joint should reach its stop after this long at full deflection [s].
END_STOP_TIME_S = (0.6, 3.0)


@dataclass(frozen=True)
class Scenario:
    """One operator situation: a joystick trace in ``mode`` (deflections raw, before the dead
    band; columns of ``JOYSTICK_MODES[mode]``) from tip (r, z) = ``start`` [m] at slew angle
    ``slew`` [rad], full deflection = ``speed`` [m/s]; ``release_s``: the time the stick is
    let go for good [s] (None: held to the end); joint/side: the end stop an ``end_stop``
    scenario pushes into; timing: a late control task (None: on time)."""

    name: str
    kind: str
    mode: str
    start: tuple[float, float]
    slew: float
    trace: JoystickTrace = field(repr=False)
    speed: float
    release_s: float | None
    joint: str | None = None
    side: str | None = None
    timing: TaskTiming | None = None

    @property
    def direction(self) -> np.ndarray:
        """The first nonzero raw deflection (all of a scenario's phases share its line)."""
        for row in self.trace.deflection:
            if np.any(row != 0.0):
                return np.asarray(row, dtype=float)
        return np.zeros(3)


@dataclass(frozen=True)
class PlantVariant:
    """A plant the battery runs on: its name (``spec``, ``ideal``, ``lag x0.5``, ``lag x1.5``),
    the valves and how they were made (for the gate messages)."""

    name: str
    dynamics: ValveDynamics
    note: str = ""


@dataclass(frozen=True)
class Extreme:
    """A worst case: value, the joint ('' for the tip) and the time it happened [s]; ``part``:
    a share of the value where a measure splits it (the static part of an actuator load)."""

    value: float
    joint: str = ""
    t: float = 0.0
    part: float | None = None


@dataclass(frozen=True)
class ScenarioMeasures:
    """What one scenario did on one plant, from achieved motion (SI; shares are of the joint's
    speed limit in the direction of travel; None where the scenario does not measure it).

    stop_distance_m / stop_time_s: tip arc length and time from the release until the joints
    stop; release_reference_m: the arc the joints' deceleration limits and the valves allow
    from the same state; end_stop: the fastest arrival at a position limit (share);
    end_stop_reached: for an end-stop push, whether its joint reached its stop; off_line_m:
    largest distance of the tip from the commanded line ((r, z) plane in the cylindrical mode,
    the world in the Cartesian); overshoot_m: travel past the end of the integrated command
    along the line; over_speed: tip speed above the commanded speed [m/s]; accel: the largest
    achieved |acceleration| / the joint's limit (inf without a limit), steps into an end stop
    left out; max_accel / max_jerk per joint [rad/s², m/s² | rad/s³, m/s³]; chatter_per_s:
    acceleration sign changes per second while a joint sits on a limit; stuck_s: time the tip
    moved at under 5 % of a nonzero command; min_radius_m: the tip's smallest distance from the
    slewing axis; residual_sway_m: with a hanging load, the amplitude of its swing once the
    crane has stopped (:mod:`boomtool.core.sway`); actuator_load: with a rated load chart, the
    hardest-working actuator inside the chart's reach and height band, carrying the rated
    payload for the run's reach there (pressure / relief, :func:`boomtool.core.rating.run_load`;
    None without a chart or outside it); error: why the run failed ('' if it ran)."""

    scenario: str
    kind: str
    plant: str
    duration_s: float = 0.0
    stop_distance_m: float | None = None
    stop_time_s: float | None = None
    release_reference_m: float | None = None
    end_stop: Extreme = Extreme(0.0)
    end_stop_reached: bool | None = None
    off_line_m: Extreme = Extreme(0.0)
    overshoot_m: float = 0.0
    over_speed: float = 0.0
    accel: Extreme = Extreme(0.0)
    max_accel: dict[str, float] = field(default_factory=dict)
    max_jerk: dict[str, float] = field(default_factory=dict)
    chatter_per_s: Extreme = Extreme(0.0)
    stuck_s: float = 0.0
    min_radius_m: float = math.inf
    residual_sway_m: float | None = None
    actuator_load: Extreme | None = None
    error: str = ""


@dataclass(frozen=True)
class BatteryResult:
    """Every scenario on every plant: the scenarios, the plants, and the measures, one per
    (scenario, plant) in scenario-major order."""

    scenarios: tuple[Scenario, ...]
    plants: tuple[PlantVariant, ...]
    measures: tuple[ScenarioMeasures, ...]

    def on(self, plant: str) -> list[ScenarioMeasures]:
        return [m for m in self.measures if m.plant == plant]
