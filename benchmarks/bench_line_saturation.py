"""CPU time of one line_saturation call (the stateful step's 2-D LP), with and without the pump.

Run: python benchmarks/bench_line_saturation.py [BOOM ...] [--quick] (default: every boom in
booms/; --quick, CI's run, benchmarks/_quick.py: the paper boom and the truck loader, one replay)

Records every call the exact simulation of each boom's standard cycles makes, then replays the
calls (best of 3, time.process_time) split by the number of pump half-planes (0 or 8): the
pump's 8 lines give 7 lower x 7 upper line pairs instead of 3 x 3.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

import boomtool.core.control.saturation as saturation  # line_saturation's home (and caller)
from boomtool.adapters.io.loader import load_spec
from boomtool.core.cycles import standard_cycles
from boomtool.core.errors import SimulationError
from boomtool.core.simulate import simulate_cycle

BOOMS = Path(__file__).resolve().parent.parent / "booms"


Call = tuple[tuple[Any, ...], dict[str, Any]]


def recorded_calls(paths: list[Path]) -> list[Call]:
    """The (args, kwargs) of every line_saturation call in the booms' exact simulations."""
    calls: list[Call] = []
    original = saturation.line_saturation

    def record(*args: Any, **kwargs: Any) -> Any:
        calls.append((args, kwargs))
        return original(*args, **kwargs)

    saturation.line_saturation = record
    try:
        for path in paths:
            spec = load_spec(path)
            for cycle in standard_cycles(spec):
                try:
                    simulate_cycle(spec, cycle, "exact")
                except SimulationError:
                    continue
    finally:
        saturation.line_saturation = original
    return calls


def planes(args: tuple[Any, ...], kwargs: dict[str, Any]) -> int:
    half_planes = args[7] if len(args) > 7 else kwargs.get("half_planes")
    return 0 if half_planes is None else len(half_planes)


def main() -> None:
    argv = sys.argv[1:]
    quick = _quick.take_flag(argv)
    every = sorted(BOOMS.glob("*.yaml"))
    paths = [Path(a) for a in argv] or (_quick.booms(every) if quick else every)
    calls = recorded_calls(paths)
    if not calls:
        raise SystemExit("no line_saturation call recorded: has it moved from "
                         f"{saturation.__name__}?")
    print(f"{len(calls)} calls from the standard cycles of {', '.join(p.stem for p in paths)}")
    for count in sorted({planes(a, k) for a, k in calls}):
        subset = [(a, k) for a, k in calls if planes(a, k) == count]
        best = float("inf")
        for _ in range(1 if quick else 3):
            t0 = time.process_time()
            for args, kwargs in subset:
                saturation.line_saturation(*args, **kwargs)
            best = min(best, (time.process_time() - t0) / len(subset))
        print(f"  {count} pump half-planes: {len(subset):6d} calls "
              f"({len(subset) / len(calls):.0%}), {best * 1e6:.2f} us per call")


if __name__ == "__main__":
    main()
