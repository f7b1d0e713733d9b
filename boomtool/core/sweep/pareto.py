"""Objectives and the Pareto front of a sweep table.

An objective is a numeric column and a sense. Known names carry their sense (cycle time and the
bound down, capacity up); any other column is ``min:COLUMN`` or ``max:COLUMN``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

from boomtool.core.errors import SweepError

#: Objective name -> (column, sense); the column names carry units.
KNOWN_OBJECTIVES: dict[str, tuple[str, str]] = {
    "cycle_time": ("cycle_time_s", "min"),
    "lower_bound": ("lower_bound_s", "min"),
    "bound_ratio": ("bound_ratio", "min"),
    "capacity_mean": ("capacity_mean", "max"),
    "capacity_p5": ("capacity_p5", "max"),
    "capacity_min": ("capacity_min", "max"),
    "reach": ("reach_m", "max"),
    "max_gradient": ("max_gradient", "min"),
}
#: Rows compared at a time in :func:`pareto_front`.
BLOCK = 512


@dataclass(frozen=True)
class Objective:
    """Column ``column`` to minimise (sense "min") or maximise ("max")."""

    column: str
    sense: str

    @property
    def label(self) -> str:
        return f"{self.column} ({'lower' if self.sense == 'min' else 'higher'} is better)"

    def cost(self, value: float) -> float:
        """The value as a cost (lower is better)."""
        return value if self.sense == "min" else -value


def parse_objectives(text: str | Sequence[str]) -> tuple[Objective, ...]:
    """``cycle_time,capacity_p5,max:reach_m`` (or a list of the same) -> objectives."""
    items = text.split(",") if isinstance(text, str) else list(text)
    out = []
    for item in items:
        item = str(item).strip()
        if item in KNOWN_OBJECTIVES:
            out.append(Objective(*KNOWN_OBJECTIVES[item]))
            continue
        if item in (c for c, _ in KNOWN_OBJECTIVES.values()):
            out.append(next(Objective(c, s) for c, s in KNOWN_OBJECTIVES.values() if c == item))
            continue
        sense, sep, column = item.partition(":")
        if sep and sense in ("min", "max") and column.strip():
            out.append(Objective(column.strip(), sense))
            continue
        raise SweepError(f"--objectives: {item!r}: unknown objective; use one of "
                         f"{', '.join(KNOWN_OBJECTIVES)} or min:COLUMN / max:COLUMN")
    if not out:
        raise SweepError("--objectives: name at least one objective")
    for o in out:
        if not o.column.isascii() or not all(part.isidentifier() or part.isdigit()
                                             for part in o.column.split(".")):
            raise SweepError(f"--objectives: {o.sense}:{o.column}: not a column name")
    if len({o.column for o in out}) != len(out):
        raise SweepError("--objectives: an objective is named twice")
    return tuple(out)


def check_objective_columns(objectives: Sequence[Objective], numeric: Sequence[str]) -> None:
    """SweepError unless every objective's column is one of the table's numeric columns
    ``numeric`` (``status``, ``error``, ``__class__`` are not)."""
    for o in objectives:
        if o.column not in numeric:
            raise SweepError(f"--objectives: {o.sense}:{o.column}: not a numeric column of the "
                             f"table; the numeric columns are {', '.join(numeric)}")


def pareto_front(rows: Sequence[Mapping[str, object]], objectives: Sequence[Objective]
                 ) -> list[int]:
    """Positions (into ``rows``) of the non-dominated rows among those with every objective a
    finite number; a row dominates another when it is no worse in each objective and better in
    one. Equal rows are all kept. In the order of ``rows``."""
    candidates, costs = [], []
    for i, row in enumerate(rows):
        values = [row.get(o.column) for o in objectives]
        if all(isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v)
               for v in values):
            candidates.append(i)
            costs.append([o.cost(float(cast(float, v)))
                          for o, v in zip(objectives, values, strict=True)])
    if not candidates:
        return []
    c = np.asarray(costs)
    dominated = np.zeros(len(c), dtype=bool)
    for start in range(0, len(c), BLOCK):  # blocks of rows i: memory len(c)·BLOCK·k
        block = c[None, start:start + BLOCK, :]
        no_worse = np.all(c[:, None, :] <= block, axis=-1)   # [j, i]: j no worse than i
        better = np.any(c[:, None, :] < block, axis=-1)
        dominated[start:start + BLOCK] = np.any(no_worse & better, axis=0)
    return [candidates[k] for k in range(len(candidates)) if not dominated[k]]
