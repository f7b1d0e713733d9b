"""Issue 30: the public Python API (boomtool.app.api, exposed lazily by the package root): its
docstring examples run as doctests, and ``import boomtool`` stays light."""

from __future__ import annotations

import doctest
import os
import subprocess
import sys
from pathlib import Path

import pytest

import boomtool
from boomtool.app import api

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("module", [boomtool, api], ids=["boomtool", "boomtool.app.api"])
def test_the_api_examples_run(module, monkeypatch):
    monkeypatch.chdir(ROOT)  # the examples read booms/
    failures, tried = doctest.testmod(module, optionflags=doctest.ELLIPSIS, verbose=False)
    assert tried >= (2 if module is boomtool else 10) and failures == 0


def test_the_package_exposes_every_api_name_and_nothing_else():
    assert set(boomtool.API) == set(api.__all__)
    for name in boomtool.API:
        assert getattr(boomtool, name) is getattr(api, name)
    with pytest.raises(AttributeError, match="no attribute 'load_specs'"):
        boomtool.load_specs  # noqa: B018 (the attribute access is the test)


def test_import_boomtool_loads_neither_numpy_nor_the_api():
    code = ("import sys, boomtool; print(boomtool.__version__); "
            "bad = [m for m in ('numpy', 'boomtool.app.api', 'boomtool.core.control') "
            "if m in sys.modules]; assert not bad, bad")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, check=True)
    assert out.stdout.strip() == boomtool.__version__


def test_api_errors_are_boomtool_errors():
    with pytest.raises(boomtool.BoomtoolError, match="unknown controller"):
        api.simulate(api.load_spec(ROOT / "booms" / "paper-forwarder.yaml"), controller="rust")
    with pytest.raises(boomtool.BoomtoolError):
        api.load_spec(ROOT / "booms" / "no-such-boom.yaml")
