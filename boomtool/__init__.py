"""boomtool: design and tuning of boom-tip control for redundant hydraulic knuckle booms.

The public Python API (:mod:`boomtool.app.api`, docs/api.md) is importable from here and
loaded on first use, so ``import boomtool`` and the command line stay fast:

    >>> import boomtool
    >>> spec = boomtool.load_spec("booms/paper-forwarder.yaml")
    >>> spec.name
    'paper-forwarder'
"""

from __future__ import annotations

from typing import Any

from boomtool.core.version import __version__

#: The names of :mod:`boomtool.app.api` this package exposes.
API = ("load_spec", "fit", "simulate", "evaluate", "check", "export", "rate",
       "BoomSpec", "FitResult", "SimResult", "CycleResult", "Evaluation", "GateResult",
       "VariantResult", "ChartCheck", "BoomtoolError")

__all__ = ["__version__", *API]


def __getattr__(name: str) -> Any:
    if name in API:
        from boomtool.app import api

        return getattr(api, name)
    raise AttributeError(f"module 'boomtool' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
