"""Built-in work cycles, available by name for any boom.

``paper-abc`` is the paper's A(1.5, 1.0) → B(5.5, 1.0) → C(5.5, −3.0) → A at 1.0 m/s. The others
are the daily work of forwarder and truck cranes, placed relative to each boom's own reach R and
column height d0, with slewing (3-D segments, the Cartesian joystick mode):

- ``forwarder-near`` / ``forwarder-far``: grip a log on the ground beside the machine (slew 90°,
  r = 0.5 R or 0.85 R, z = −(d0 + 1.2) m), lift it clear of the stakes (z = +1.0 m), slew over the
  load space behind (180°, r = 0.45 R), set it down (z = −0.8 m) and return.
- ``truck-load``: pick a load from the ground beside the truck (90°, r = 0.7 R, z = −1.3 m), lift
  over the side boards (z = +0.8 m), set it on the bed behind the crane (180°, r = 0.45 R,
  z = −0.2 m), return.

A point outside a particular boom's workspace is pulled in along its radius until reachable.
"""

from __future__ import annotations

import math

from boomtool.core.errors import SimulationError
from boomtool.core.kinematics import reachable_mask, workspace_envelope
from boomtool.core.spec import BoomSpec, Cycle

PAPER_ABC = Cycle("paper-abc", ((1.5, 1.0), (5.5, 1.0), (5.5, -3.0), (1.5, 1.0)), 1.0)
BUILTIN_NAMES: tuple[str, ...] = ("paper-abc", "forwarder-near", "forwarder-far", "truck-load")


def builtin_cycle(spec: BoomSpec, name: str) -> Cycle:
    """The built-in cycle ``name`` placed for ``spec``'s workspace."""
    if name == "paper-abc":
        return PAPER_ABC
    reach = workspace_envelope(spec.geometry, spec.joints).r_max
    d0 = spec.geometry.column_height
    half_pi, pi = math.pi / 2, math.pi
    if name in ("forwarder-near", "forwarder-far"):
        grip_r = (0.5 if name.endswith("near") else 0.85) * reach
        ground, clear, bunk = -(d0 + 1.2), 1.0, -0.8
        plan = [(grip_r, ground, half_pi), (grip_r, clear, half_pi),
                (0.45 * reach, clear, pi), (0.45 * reach, bunk, pi), (grip_r, ground, half_pi)]
        speed = 1.0
    elif name == "truck-load":
        grip_r = 0.7 * reach
        plan = [(grip_r, -1.3, half_pi), (grip_r, 0.8, half_pi), (0.45 * reach, 0.8, pi),
                (0.45 * reach, -0.2, pi), (grip_r, -1.3, half_pi)]
        speed = 0.8
    else:
        raise SimulationError(f"unknown cycle {name!r}; built-in cycles: "
                              f"{', '.join(BUILTIN_NAMES)}")
    points, slews = [], []
    for r, z, slew in plan:
        points.append((round(_pull_in(spec, name, r, z), 3), z))
        slews.append(slew)
    return Cycle(name, tuple(points), speed, tuple(slews))


def _pull_in(spec: BoomSpec, name: str, r: float, z: float) -> float:
    for _ in range(60):
        if reachable_mask(spec.geometry, spec.joints, r, z, n_d3=21):
            return r
        r *= 0.97
    raise SimulationError(f"built-in cycle {name}: no reachable point at height {z:g} m "
                          f"for {spec.name}")


def resolve_cycle(spec: BoomSpec, name: str) -> Cycle:
    """A cycle of the spec by name, else a built-in one."""
    for cycle in spec.cycles:
        if cycle.name == name:
            return cycle
    if name in BUILTIN_NAMES:
        return builtin_cycle(spec, name)
    known = dict.fromkeys([c.name for c in spec.cycles] + list(BUILTIN_NAMES))  # once each
    raise SimulationError(f"{spec.name}: no cycle named {name!r}; known: {', '.join(known)}")


def standard_cycles(spec: BoomSpec) -> list[Cycle]:
    """The spec's own cycles, or, if it has none, the built-in forwarder cycles."""
    if spec.cycles:
        return list(spec.cycles)
    return [builtin_cycle(spec, n) for n in ("forwarder-near", "forwarder-far")]
