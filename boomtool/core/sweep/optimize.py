"""``--optimize``: differential evolution over the varied keys instead of the full grid.

scipy's :func:`~scipy.optimize.differential_evolution` (seeded, so deterministic) proposes a
generation at a time; each generation is evaluated as one batch on the sweep's engine (its
``workers`` map-like hook with ``updating="deferred"``), so the optimiser runs on the same
engine, the same evaluation and the same table as the grid. A range key is continuous between
its ends; a list key is discrete (an integer index into its values). The cost is the first
objective's; a variant without a finite value costs :data:`PENALTY`. A point proposed twice is
evaluated once.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

import numpy as np
from scipy import optimize

from boomtool.core.errors import SweepError
from boomtool.core.sweep.space import Vary

PENALTY = 1e12
#: Values are rounded to this many significant digits (table readability, duplicate detection).
DIGITS = 10


def point_values(varies: Sequence[Vary], x: np.ndarray) -> tuple[tuple[str, float], ...]:
    """The variant values of a DE point (list keys: the nearest index's value)."""
    out = []
    for v, xi in zip(varies, x, strict=True):
        if v.discrete:
            out.append((v.key, v.values[int(np.clip(round(float(xi)), 0, len(v.values) - 1))]))
        else:
            out.append((v.key, float(f"{float(xi):.{DIGITS}g}")))
    return tuple(out)


def optimise(varies: Sequence[Vary],
             evaluate: Callable[[list[tuple[tuple[str, float], ...]]], list[float]],
             seed: int = 0, popsize: int = 5, generations: int = 8) -> tuple[
                 tuple[tuple[str, float], ...], float]:
    """Minimise the cost that ``evaluate`` returns for a batch of variant values; returns the
    best values and their cost. At most max(5, popsize·n)·(generations + 1) evaluations (scipy
    keeps 5 members at least), n the number of keys with more than one value (the others are
    constants)."""
    if not any(len(v.values) > 1 for v in varies):
        raise SweepError("--optimize: vary at least one key over a range or a list")
    free = [v for v in varies if len(v.values) > 1]
    fixed = {v.key: v.values[0] for v in varies if len(v.values) == 1}
    bounds = [((0, len(v.values) - 1) if v.discrete else (v.low, v.high)) for v in free]
    integrality = [v.discrete for v in free]
    seen: dict[tuple[tuple[str, float], ...], float] = {}

    def values(x: np.ndarray) -> tuple[tuple[str, float], ...]:
        chosen = dict(point_values(free, x))
        return tuple((v.key, fixed[v.key] if v.key in fixed else chosen[v.key]) for v in varies)

    def batch(_func: Callable[[np.ndarray], float] | None, xs: Iterable[np.ndarray]
              ) -> list[float]:
        points = [values(np.asarray(x)) for x in xs]
        new = list(dict.fromkeys(p for p in points if p not in seen))
        if new:
            seen.update(zip(new, evaluate(new), strict=True))
        return [seen[p] for p in points]

    def cost(x: np.ndarray) -> float:  # DE evaluates through ``batch``; kept for its API
        return batch(None, [x])[0]

    result = optimize.differential_evolution(
        cost, bounds, seed=seed, popsize=popsize, maxiter=generations, polish=False,
        updating="deferred", workers=batch, integrality=integrality, tol=0.0)
    best = values(result.x)
    return best, seen.get(best, float(result.fun))
