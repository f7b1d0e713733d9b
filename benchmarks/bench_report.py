"""Report speed: `boomtool report` of the paper forwarder to HTML and to PDF, end to end.

Run: python benchmarks/bench_report.py [--quick]
Prints the wall time of write_report (load, capacity map on a 120 × 120 grid, simulation,
figures, rendering, atomic write) for each format: the first run in this process (matplotlib's
font cache warm, its first-draw costs included) and the best of three. Target (issue 6): ≤ 5 s
per report on a 2-core machine. --quick (CI, benchmarks/_quick.py): one report per format, on a
40 x 40 map and without the scenario battery.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

from boomtool.adapters.report import ReportOptions
from boomtool.app.report import write_report

SPEC = Path(__file__).resolve().parent.parent / "booms" / "paper-forwarder.yaml"
TARGET_S = 5.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _quick.add_flag(parser)
    quick = parser.parse_args().quick
    now = datetime(2024, 1, 1, tzinfo=timezone.utc)
    options = (ReportOptions(now=now, grid=40, scenarios="none") if quick
               else ReportOptions(now=now))
    runs = 1 if quick else 3
    print(f"boomtool report {SPEC.name} (target <= {TARGET_S:g} s per report)")
    with tempfile.TemporaryDirectory() as tmp:
        for fmt in ("html", "pdf"):
            out = Path(tmp) / f"report.{fmt}"
            times = []
            for _ in range(runs):
                t0 = time.perf_counter()
                write_report(SPEC, out, fmt, options)
                times.append(time.perf_counter() - t0)
            best = min(times) if times else math.nan
            verdict = "ok" if max(times) <= TARGET_S else "OVER TARGET"
            print(f"  {fmt:<4} first {times[0]:5.2f} s   best of {runs} {best:5.2f} s   "
                  f"{out.stat().st_size / 1024:7.0f} KiB   {verdict}")


if __name__ == "__main__":
    main()
