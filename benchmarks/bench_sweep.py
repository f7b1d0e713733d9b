"""`boomtool sweep` speed: variants per minute per core on a 100-variant paper-boom sweep, the
speed-up from 1 to 2 Dask workers (LocalCluster, one thread each), and where a variant's time
goes (seconds per stage inside the workers, summed over the variants: wall time, so a loaded
machine inflates it; and the cache hits).

The sweep: boom length 3.4..4.0 m (10 values) x boom cylinder bore 100..145 mm (10 values) of
booms/paper-forwarder.yaml: 100 fits (each geometry and bore is its own capacity map), 10
geometries for the lower bound (the cache shares it between bores).

Run: python benchmarks/bench_sweep.py [--skip check] [--skip bound] [--variants 100]
     [--workers 1,2] [--quick]
--quick (CI, benchmarks/_quick.py): --variants 2 unless given, fits on a 40 x 40 map, and
--skip check unless stages are skipped (the check of one variant is bench_check.py's figure).

The machine is shared: the figures are wall times under whatever load there is; rerun before
quoting them.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import tempfile
import time
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

from boomtool.adapters.sweep import sweepfile
from boomtool.adapters.sweep.engines import DaskEngine
from boomtool.app.sweep import run

PAPER = Path(__file__).resolve().parent.parent / "booms" / "paper-forwarder.yaml"


def definition(variants: int) -> sweepfile.SweepDefinition:
    """About ``variants`` variants: boom lengths x bores (a side of one value: its first)."""
    side = max(1, round(math.sqrt(variants)))
    other = max(1, variants // side)
    length = f"3.4:{4.0 if side > 1 else 3.4}:{side}"  # a range of one value needs a == b
    bore = f"100:{145 if other > 1 else 100}:{other}"
    return sweepfile.merge(None, (f"geometry.boom_length_m={length}",
                                  f"lift.actuators.boom.cylinder.bore_mm={bore}"),
                           "cycle_time,capacity_p5")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", type=int, help="default 100 (with --quick: 2)")
    parser.add_argument("--skip", action="append", default=[], choices=run.STAGES)
    parser.add_argument("--workers", default="1,2")
    _quick.add_flag(parser)
    args = parser.parse_args()
    skip = args.skip or (["check"] if args.quick else [])
    stages = tuple(s for s in run.STAGES if s not in skip)
    d = definition(args.variants or (2 if args.quick else 100))
    options = run.SweepOptions(stages=stages, report=())
    if args.quick:
        options = dataclasses.replace(options, grid=40)
    n = math.prod(len(v.values) for v in d.varies)
    print(f"sweep of {PAPER.name}: {n} variants, stages fit, simulate"
          f"{''.join(', ' + s for s in stages)}")
    tables: dict[int, bytes] = {}
    walls: dict[int, float] = {}
    for workers in (int(w) for w in args.workers.split(",")):
        engine = DaskEngine(f"local:{workers}")
        try:
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                result = run.run_sweep(PAPER, d, Path(tmp), engine, options)
                walls[workers] = time.perf_counter() - t0
                tables[workers] = (Path(tmp) / "table.csv").read_bytes()
                timings = (Path(tmp) / "timings.json").read_text()
        finally:
            engine.close()
        per_core = n / (walls[workers] / 60.0) / workers
        print(f"  {workers} Dask worker(s): {walls[workers]:7.1f} s wall, "
              f"{n / walls[workers] * 60:6.1f} variants/min, {per_core:6.1f} per core; "
              f"ok {result.count('ok')}, failed {result.count('failed')}, invalid "
              f"{result.count('invalid')}")
        stage = result.stage_seconds
        total = sum(stage.values())
        print("    worker seconds per variant by stage: " + ", ".join(
            f"{k} {v / n:.2f} s ({v / total:.0%})" for k, v in stage.items()))
        cpu = json.loads(timings)["worker_cpu_s"]
        print(f"    CPU the workers got: {cpu:.1f} s = {cpu / walls[workers]:.2f} cores busy "
              f"on average ({cpu / n:.2f} CPU s per variant; os.getloadavg "
              f"{os.getloadavg()[0]:.1f} at the end)")
        print(f"    timings.json: {' '.join(timings.split())}")
    if 1 in walls and 2 in walls:
        print(f"  speed-up 1 -> 2 workers: {walls[1] / walls[2]:.2f} x (goal >= 1.8); "
              f"identical tables: {tables[1] == tables[2]}")


if __name__ == "__main__":
    main()
