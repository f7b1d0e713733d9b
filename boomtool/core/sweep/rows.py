"""The sweep table's rows: the figure columns every evaluated variant has."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

#: Figures every evaluated row has (NaN where not reached), in table order.
FIGURE_COLUMNS: tuple[str, ...] = (
    "reach_m", "design_speed_m_per_s", "capacity_mean", "capacity_p5", "capacity_min",
    "max_gradient", "cycle_time_s", "lower_bound_s", "bound_ratio", "check_passed")


def table_row(row: Mapping[str, Any]) -> dict[str, Any]:
    """The row without its private fields (timing, spec text)."""
    return {k: v for k, v in row.items() if not k.startswith("_")}
