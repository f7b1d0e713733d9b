"""CPU time of compare's bounds: the chained schedule-free bound of each bundled boom's cycles,
free and under the look-ahead's capacity floor, and the whole compare without strategies.

Run: python benchmarks/bench_compare.py [--quick]
Prints per boom and cycle the bound [s] and the CPU seconds of this process for each figure
(``time.process_time``; the machine is shared, so compare runs made back to back). --quick (CI,
benchmarks/_quick.py): the paper boom and the truck loader only.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

from boomtool.adapters.io.loader import load_spec
from boomtool.core import bounds
from boomtool.core.compare import CAPACITY_FLOOR, capacity_fn, compare_cycle

BOOMS = Path(__file__).resolve().parent.parent / "booms"
T = TypeVar("T")


def cpu(fn: Callable[..., T], *args: Any, **kwargs: Any) -> tuple[T, float]:
    t0 = time.process_time()
    out = fn(*args, **kwargs)
    return out, time.process_time() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _quick.add_flag(parser)
    quick = parser.parse_args().quick
    paths = sorted(BOOMS.glob("*.yaml"))
    print(f"{'boom':28s} {'cycle':12s} {'free [s]':>9s} {'cpu':>6s} {'floored [s]':>11s} "
          f"{'cpu':>6s} {'compare cpu':>11s}")
    totals = [0.0, 0.0, 0.0]
    for path in _quick.booms(paths) if quick else paths:
        spec = load_spec(path)
        if spec.schedule is None or spec.lift is None:
            continue
        for cycle in spec.cycles:
            start = bounds.simulator_start_d3(spec, cycle)
            free, t_free = cpu(bounds.cycle_schedule_free_bound, spec, cycle, start_d3=start)
            floored, t_floor = cpu(bounds.cycle_schedule_free_bound, spec, cycle,
                                   start_d3=start, capacity_floor=CAPACITY_FLOOR,
                                   capacity_fn=capacity_fn(spec))
            _, t_cmp = cpu(compare_cycle, spec, cycle, strategies=())
            for i, t in enumerate((t_free, t_floor, t_cmp)):
                totals[i] += t
            print(f"{path.stem:28s} {cycle.name:12s} {free.time_s:9.3f} {t_free:6.2f} "
                  f"{floored.time_s:11.3f} {t_floor:6.2f} {t_cmp:11.2f}")
    print(f"{'total CPU [s]':28s} {'':12s} {'':9s} {totals[0]:6.2f} {'':11s} {totals[1]:6.2f} "
          f"{totals[2]:11.2f}")


if __name__ == "__main__":
    main()
