"""`boomtool tune` on the paper boom (200 × 200 map) and `boomtool report` alone: wall time and
how often the expensive steps run, for an older revision and this tree, in one run.

Run: python benchmarks/bench_tune.py [--old REV] [--skip-old]
REV (default ``5b3060d``, before the report was built once) is extracted with ``git archive``
into a temporary folder and run there in a subprocess, as is this tree: each prints the wall
time, the cycle times and the number of calls to the capacity map, the cycle simulation and the
schedule-free bound. Targets (issue 12): tune <= 20 s, report <= 5 s on a 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from revision import extract  # benchmarks/revision.py (scripts run from benchmarks/)

ROOT = Path(__file__).resolve().parent.parent
TUNE_TARGET_S, REPORT_TARGET_S = 20.0, 5.0

# Runs inside the revision's tree: counts calls by wrapping the functions in every module that
# holds a reference to them, then runs tune and report and prints one JSON line.
PROBE = r"""
import importlib, importlib.util, json, re, sys, tempfile, time
from pathlib import Path
NEW = importlib.util.find_spec("boomtool.core") is not None
def mod(name):  # a module's name in the folder layout -> its name in this tree
    return name if NEW else re.sub(r"^boomtool\.(core|adapters|app)\.", "boomtool.", name)
counts = {"capacity_map": 0, "simulate_cycle": 0, "schedule_free_bound": 0}
homes = {"capacity_map": "boomtool.core.fit", "simulate_cycle": "boomtool.core.simulate",
         "schedule_free_bound": "boomtool.core.bounds"}
users = ["boomtool.core.fit", "boomtool.core.simulate", "boomtool.core.bounds",
         "boomtool.core.gates", "boomtool.app.check", "boomtool.app.pipeline",
         "boomtool.adapters.report.build", "boomtool.core.compare",
         "boomtool.adapters.export.verify", "boomtool.adapters.export.package",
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
write_report = importlib.import_module(mod("boomtool.adapters.report")).write_report
spec = Path("booms/paper-forwarder.yaml")
with tempfile.TemporaryDirectory() as tmp:
    t0 = time.perf_counter()
    res = tune(spec, Path(tmp) / "pkg", grid=200)
    tune_s = time.perf_counter() - t0
    tune_counts = dict(counts)
    cycles = {c["name"]: round(sum(s["time_s"] for s in c["segments"]), 3)
              for c in res.results["simulate"]["cycles"]}
    report = {}
    for fmt in ("html", "pdf"):
        for k in counts:
            counts[k] = 0
        t0 = time.perf_counter()
        write_report(spec, Path(tmp) / f"r.{fmt}", fmt)
        report[fmt] = [time.perf_counter() - t0, dict(counts)]
print(json.dumps({"tune_s": tune_s, "tune_counts": tune_counts, "cycles": cycles,
                  "report": report}))
"""


def probe(root: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(root)}
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=root, env=env, check=True,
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
    parser.add_argument("--old", default="5b3060d", help="revision to compare with")
    parser.add_argument("--skip-old", action="store_true")
    args = parser.parse_args()
    print(f"boomtool tune booms/paper-forwarder.yaml (200 x 200 map), {os.cpu_count()} cores")
    if not args.skip_old:
        with tempfile.TemporaryDirectory() as tmp:
            show(f"old ({args.old})", probe(extract(args.old, Path(tmp) / "src")))
    show("new (this tree)", probe(ROOT))


if __name__ == "__main__":
    main()
