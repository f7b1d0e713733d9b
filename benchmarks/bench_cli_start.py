"""Start-up cost of the command line: wall time of short boomtool commands, and what they import.

Run: python benchmarks/bench_cli_start.py [--revision REV] [--quick]

Each command runs 5 times in a fresh interpreter; printed: the median wall time, and which of
the heavy modules (tests/test_architecture.HEAVY_ON_DEMAND) the command imported. With
``--revision REV`` the same commands also run on the files of REV, interleaved run by run, so
the two columns see the same machine load. --quick (CI, benchmarks/_quick.py): each command
once.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT / "benchmarks"), str(ROOT)]
import _quick  # noqa: E402
from revision import extract  # noqa: E402

from tests.test_architecture import heavy_import_probe  # noqa: E402  (the test's probe)

COMMANDS = {
    "validate": ["validate", "booms/paper-forwarder.yaml"],
    "simulate, cycle paper-abc": ["simulate", "booms/paper-forwarder.yaml", "--cycle",
                                  "paper-abc"],
}
def run_once(tree: Path, args: list[str]) -> tuple[float, list[str]]:
    """(wall seconds, heavy modules imported) of ``boomtool args`` run in ``tree``."""
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", heavy_import_probe(args)], cwd=tree,
                          capture_output=True, text=True, env={"PYTHONPATH": str(tree)})
    wall = time.perf_counter() - t0
    code, heavy = json.loads(done.stdout.strip().splitlines()[-1])
    if code:
        raise SystemExit(f"boomtool {' '.join(args)} failed in {tree}:\n{done.stderr}")
    return wall, heavy


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--revision")
    _quick.add_flag(parser)
    options = parser.parse_args()
    runs = 1 if options.quick else 5
    with tempfile.TemporaryDirectory() as tmp:
        trees = {"this tree": ROOT}
        if options.revision:
            trees[options.revision] = extract(options.revision, Path(tmp) / "rev")
        for name, args in COMMANDS.items():
            walls: dict[str, list[float]] = {t: [] for t in trees}
            heavy: dict[str, list[str]] = {}
            for _ in range(runs):
                for label, tree in trees.items():
                    wall, heavy[label] = run_once(tree, args)
                    walls[label].append(wall)
            cells = "   ".join(f"{label}: {statistics.median(w):5.2f} s, heavy imports "
                               f"{heavy[label] or 'none'}" for label, w in walls.items())
            print(f"{name:30s} {cells}")


if __name__ == "__main__":
    main()
