"""Shared fixtures: the bundled booms and a loader of the paper spec as a mutable mapping."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
BOOMS = ROOT / "booms"
PAPER = BOOMS / "paper-forwarder.yaml"
BOOM_FILES = sorted(p for p in BOOMS.iterdir() if p.suffix in (".yaml", ".yml", ".urdf"))


@pytest.fixture(scope="session")
def paper_mapping_master() -> dict:
    return yaml.safe_load(PAPER.read_text())


@pytest.fixture
def paper_mapping(paper_mapping_master: dict) -> dict:
    """A fresh deep copy of the paper spec's mapping, for tests that break one field."""
    return copy.deepcopy(paper_mapping_master)


@pytest.fixture(scope="session")
def paper_spec():
    from boomtool.io.mapping import spec_from_mapping

    return spec_from_mapping(yaml.safe_load(PAPER.read_text()), str(PAPER))


def console_script(name: str) -> str:
    """Path of an installed console script next to the running interpreter (not from PATH)."""
    import shutil
    import sys

    beside = Path(sys.executable).parent / name
    if beside.exists():
        return str(beside)
    found = shutil.which(name)
    return found if found else name
