"""The benchmarks' quick mode (issue 30): ``--quick`` runs a script's code paths at the smallest
sizes and repeats that still exercise all of them (seconds, about 20 s at most; the ST scripts,
bound by blark's parse, more) and prints the figures as usual; CI runs every script so
(tests/test_benchmarks_quick.py). A quick run's figures are a smoke test, not a measurement:
quote the default mode's.

Where a script compares this tree with a git revision by default, its quick mode (unless given
a revision) compares this tree with itself (:func:`revision.tree_at`), or leaves the old side
out where it would only rerun the same code in another folder (bench_tune.py): no ``git`` in CI,
whose clone may not hold the revision. Modules the scripts import, not run: realistic.py,
revision.py, _quick.py.
"""

from __future__ import annotations

import argparse
from pathlib import Path

FLAG = "--quick"
HELP = ("CI's smoke run: the same code paths at the smallest sizes and repeats (seconds; the "
        "figures are not a measurement)")
#: the booms of booms/ a quick run takes where the full one takes every boom: the paper boom (no
#: hydraulics) and the truck loader (hydraulics: the pump, valves)
BOOMS = ("paper-forwarder", "truck-loader")


def add_flag(parser: argparse.ArgumentParser) -> None:
    """Add ``--quick`` to a script's argument parser (``args.quick``)."""
    parser.add_argument(FLAG, action="store_true", help=HELP)


def take_flag(argv: list[str]) -> bool:
    """Whether ``argv`` (the arguments of a script that reads ``sys.argv`` itself) holds
    ``--quick``, removed from it."""
    found = FLAG in argv
    while FLAG in argv:
        argv.remove(FLAG)
    return found


def booms(paths: list[Path]) -> list[Path]:
    """The quick run's share of ``paths`` (files in booms/): those of :data:`BOOMS`."""
    return [p for p in paths if p.stem in BOOMS]
