"""Work estimates made before a computation allocates, so that no input (a 1e-6 s time step, a
1e-300 m/s speed, a 0.01 mm table tolerance under a 64 MiB cap) makes boomtool run for minutes
or exhaust memory: it is refused up front with the estimate in the message.

Limits (documented in docs/spec-format.md and docs/export.md):

- a simulation runs at most :data:`MAX_SIM_STEPS` steps of ideal time (path length / speed / dt,
  summed over the cycles run; a segment may take up to 10x its ideal time before the simulator
  abandons it). About 35-70 µs and 0.8 kB of series per step: 500,000 steps is 20-35 s, 0.4 GB.
- a spec's cycles take at most :data:`MAX_CYCLES_TIME_S` of ideal time together (real work
  cycles take 10-60 s), so every command that simulates them stays within the step limit at the
  default 1 ms step.
- a fit works on at most :data:`MAX_FIT_CELLS` capacity-map cells summed over the schedules it
  fits (``--grid`` squared, times one plus the ``--tradeoff`` speeds; each trade-off speed is a
  fit of its own): a 200 x 200 circle fit took 5-7 s on a quiet 2-core machine (docs/history.md) and
  about three times that on a loaded one; time grows with the cells.
- an export's tables hold at most :data:`MAX_TABLE_NODES` nodes each (the default 64 KiB float32
  cap holds 5,461): the jump-cell scan and the minimax LP work on about 150 sub-samples per node.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable

from boomtool.core.errors import BudgetError
from boomtool.core.spec import Cycle

MAX_SIM_STEPS = 500_000
MAX_CYCLES_TIME_S = 300.0
MAX_TABLE_NODES = 20_000
MAX_FIT_CELLS = 120_000


def _point(rz: tuple[float, float], slew: float) -> tuple[float, float, float]:
    return (rz[0] * math.cos(slew), rz[0] * math.sin(slew), rz[1])


def path_length(cycle: Cycle) -> float:
    """Length of the tip's straight segments [m] (3-D chords when the cycle slews)."""
    slews = cycle.slew or (0.0,) * len(cycle.waypoints)
    pts = [_point(p, s) for p, s in zip(cycle.waypoints, slews, strict=True)]
    return sum(math.dist(a, b) for a, b in itertools.pairwise(pts))


def ideal_time(cycle: Cycle, speed: float | None = None) -> float:
    """The cycle's time at its speed (or ``speed``) [s] with no saturation."""
    return path_length(cycle) / (cycle.speed if speed is None else speed)


def simulation_steps(cycles: Iterable[Cycle], speed: float | None, dt: float) -> float:
    """Estimated steps [1] of a simulation of ``cycles`` (ideal time / dt)."""
    return sum(ideal_time(c, speed) for c in cycles) / dt


def check_simulation(cycles: Iterable[Cycle], speed: float | None, dt: float) -> None:
    """BudgetError if simulating ``cycles`` would take more than MAX_SIM_STEPS steps."""
    cycles = list(cycles)
    steps = simulation_steps(cycles, speed, dt)
    if not steps <= MAX_SIM_STEPS:
        seconds = sum(ideal_time(c, speed) for c in cycles)
        raise BudgetError(f"the simulation would take about {steps:.3g} steps ({seconds:.4g} s "
                          f"of cycle time at a {dt:g} s step); the limit is {MAX_SIM_STEPS:,} "
                          f"steps: use a larger time step or a higher speed",
                          what="simulation_steps", value=steps, limit=MAX_SIM_STEPS)


def check_replay(duration: float, tick: float) -> None:
    """BudgetError if replaying a joystick trace of ``duration`` [s] at plant ticks of ``tick``
    [s] would take more than MAX_SIM_STEPS steps (the cycles' limit, before any work)."""
    steps = duration / tick if tick > 0.0 else math.inf
    if not steps <= MAX_SIM_STEPS:
        raise BudgetError(f"the joystick trace lasts {duration:.4g} s: replaying it at a "
                          f"{tick:g} s step would take about {steps:.3g} steps; the limit is "
                          f"{MAX_SIM_STEPS:,} steps: shorten the trace or use a larger time step",
                          what="simulation_steps", value=steps, limit=MAX_SIM_STEPS)


def table_nodes_needed(curv: tuple[float, float], r_span: float, z_span: float,
                       tolerance: float, ratio: float) -> float:
    """Fewest nodes per table [1] whose a-priori bound, scaled by ``ratio`` (the minimax
    certified/a-priori ratio, 1 for sampled nodes), meets ``tolerance`` [m]: minimising
    nr·nz under h_r²·c_r/8 + h_z²·c_z/8 ≤ tolerance/ratio puts half of it on each axis."""
    share = tolerance / ratio / 2.0
    nr = 1.0 + r_span * math.sqrt(max(curv[0], 0.0) / (8.0 * share))
    nz = 1.0 + z_span * math.sqrt(max(curv[1], 0.0) / (8.0 * share))
    return max(nr, 4.0) * max(nz, 4.0)


def check_table_nodes(nodes: float, tolerance: float, max_bytes: int) -> None:
    """BudgetError if tables of ``nodes`` nodes are beyond MAX_TABLE_NODES."""
    if not nodes <= MAX_TABLE_NODES:
        raise BudgetError(f"tables for a {tolerance * 1e3:g} mm tolerance within {max_bytes} "
                          f"bytes would need about {nodes:.3g} nodes each; the limit is "
                          f"{MAX_TABLE_NODES:,} nodes: raise --tolerance-mm or lower "
                          f"--max-table-bytes", what="table_nodes", value=nodes,
                          limit=MAX_TABLE_NODES)


def check_fit(grid: int, fits: int) -> None:
    """BudgetError if ``fits`` schedule fits on a ``grid`` x ``grid`` map exceed MAX_FIT_CELLS."""
    cells = grid * grid * fits
    if cells > MAX_FIT_CELLS:
        raise BudgetError(f"{fits} fit(s) on a {grid} x {grid} capacity map are {cells:,} cells; "
                          f"the limit is {MAX_FIT_CELLS:,}: use a smaller --grid or fewer "
                          f"--tradeoff speeds", what="fit_cells", value=cells,
                          limit=MAX_FIT_CELLS)
