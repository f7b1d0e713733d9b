"""`boomtool tune` on the paper boom (200 × 200 map) and `boomtool report` alone: wall time and
how often the expensive steps run, for an older revision and this tree, in one run.

Run: python benchmarks/bench_tune.py [--old REV] [--skip-old] [--quick]
REV (default ``5b3060d``, before the report was built once) is extracted with ``git archive``
into a temporary folder and run there in a subprocess, as is this tree: each prints the wall
time, the cycle times and the number of calls to the capacity map, the cycle simulation and the
schedule-free bound. Targets (issue 12): tune <= 20 s, report <= 5 s on a 2-core machine.
--quick (CI, benchmarks/_quick.py): tune on a 40 x 40 map without its PDF, the HTML report alone
(40 x 40, no scenario battery), this tree only (REV only if --old is given: the old run is the
same probe in another folder).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)
from revision import extract  # benchmarks/revision.py

ROOT = Path(__file__).resolve().parent.parent
TUNE_TARGET_S, REPORT_TARGET_S = 20.0, 5.0
GRID, QUICK_GRID = 200, 40

# Runs inside the revision's tree: counts calls by wrapping the functions in every module that
# holds a reference to them, then runs tune (on a GRID x GRID map) and report (in each of FORMATS)
# and prints one JSON line. Arguments: GRID FORMATS (comma-separated) [quick] (quick: tune without
# the PDF, the report on a GRID map without the scenario battery).
PROBE = r"""
import importlib, importlib.util, json, re, sys, tempfile, time
from pathlib import Path
GRID, FORMATS, QUICK = int(sys.argv[1]), sys.argv[2].split(","), sys.argv[3:] == ["quick"]
NEW = importlib.util.find_spec("boomtool.core") is not None
def mod(name):  # a module's name in the folder layout -> its name in this tree
    return name if NEW else re.sub(r"^boomtool\.(core|adapters|app)\.", "boomtool.", name)
counts = {"capacity_map": 0, "simulate_cycle": 0, "schedule_free_bound": 0}
homes = {"capacity_map": "boomtool.core.fit", "simulate_cycle": "boomtool.core.simulate",
         "schedule_free_bound": "boomtool.core.bounds"}
users = ["boomtool.core.fit", "boomtool.core.simulate", "boomtool.core.bounds",
         "boomtool.core.gates", "boomtool.app.check", "boomtool.app.pipeline",
         "boomtool.adapters.report.build", "boomtool.app.report", "boomtool.core.compare",
         "boomtool.adapters.verify.back_to_back", "boomtool.adapters.export.verify",
         "boomtool.adapters.export.package",
         "boomtool.core.strategies"]
for name, home in homes.items():
    real = getattr(importlib.import_module(mod(home)), name)
    def wrapped(*a, _real=real, _name=name, **k):
        counts[_name] += 1
        return _real(*a, **k)
    for user in users:
        try:
            m = importlib.import_module(mod(user))
        except ImportError:
            continue
        if getattr(m, name, None) is real:
            setattr(m, name, wrapped)
tune = importlib.import_module(mod("boomtool.app.pipeline")).tune
reporting = importlib.import_module(mod("boomtool.adapters.report"))
try:  # the report service moved to the application layer (issue 30)
    write_report = importlib.import_module("boomtool.app.report").write_report
except ImportError:
    write_report = reporting.write_report
options = {"options": reporting.ReportOptions(grid=GRID, scenarios="none")} if QUICK else {}
spec = Path("booms/paper-forwarder.yaml")
with tempfile.TemporaryDirectory() as tmp:
    t0 = time.perf_counter()
    res = tune(spec, Path(tmp) / "pkg", grid=GRID, **({"pdf": False} if QUICK else {}))
    tune_s = time.perf_counter() - t0
    tune_counts = dict(counts)
    cycles = {c["name"]: round(sum(s["time_s"] for s in c["segments"]), 3)
              for c in res.results["simulate"]["cycles"]}
    report = {}
    for fmt in FORMATS:
        for k in counts:
            counts[k] = 0
        t0 = time.perf_counter()
        write_report(spec, Path(tmp) / f"r.{fmt}", fmt, **options)
        report[fmt] = [time.perf_counter() - t0, dict(counts)]
print(json.dumps({"tune_s": tune_s, "tune_counts": tune_counts, "cycles": cycles,
                  "report": report}))
"""


def probe(root: Path, quick: bool = False) -> dict:
    env = {**os.environ, "PYTHONPATH": str(root)}
    args = [str(QUICK_GRID), "html", "quick"] if quick else [str(GRID), "html,pdf"]
    out = subprocess.run([sys.executable, "-c", PROBE, *args], cwd=root, env=env, check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def show(label: str, r: dict) -> None:
    c = r["tune_counts"]
    print(f"{label}")
    print(f"  tune   {r['tune_s']:6.2f} s (target {TUNE_TARGET_S:g})  capacity map "
          f"{c['capacity_map']}x, cycle simulations {c['simulate_cycle']}x, bound "
          f"{c['schedule_free_bound']}x; cycles {r['cycles']}")
    for fmt, (seconds, n) in r["report"].items():
        print(f"  report {fmt:<4} {seconds:5.2f} s (target {REPORT_TARGET_S:g})  capacity map "
              f"{n['capacity_map']}x, simulations {n['simulate_cycle']}x, bound "
              f"{n['schedule_free_bound']}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", help="revision to compare with (default 5b3060d; with --quick, "
                                      "none)")
    parser.add_argument("--skip-old", action="store_true")
    _quick.add_flag(parser)
    args = parser.parse_args()
    old = args.old or (None if args.quick else "5b3060d")
    grid = QUICK_GRID if args.quick else GRID
    print(f"boomtool tune booms/paper-forwarder.yaml ({grid} x {grid} map), {os.cpu_count()} "
          f"cores")
    if old is not None and not args.skip_old:
        with tempfile.TemporaryDirectory() as tmp:
            show(f"old ({old})", probe(extract(old, Path(tmp) / "src"), args.quick))
    show("new (this tree)", probe(ROOT, args.quick))


if __name__ == "__main__":
    main()
