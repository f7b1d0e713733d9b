"""A git revision's tree, for the benchmarks that compare this tree with an older one."""

from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def extract(rev: str, into: Path) -> Path:
    """Write the files of revision ``rev`` of this repository into the folder ``into`` (made
    if missing; ``git archive`` piped into ``tar``) and return ``into``."""
    into.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return into


def tree_at(rev: str | None, into: Path) -> Path:
    """The tree of revision ``rev`` (:func:`extract` into ``into``), or this tree (ROOT, no git)
    when ``rev`` is None: the quick mode's stand-in for a revision (benchmarks/_quick.py)."""
    return ROOT if rev is None else extract(rev, into)
