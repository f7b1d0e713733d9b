"""The one plotting style of the reports: rc settings, colours and line styles.

Every figure is drawn inside :func:`report_style` (``matplotlib.rc_context``, restored on exit),
so the style never leaks into a caller's own matplotlib use. Nothing here imports pyplot.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

import matplotlib as mpl
from cycler import cycler

#: Figure width on screen and paper [in]; heights vary per figure.
FIGURE_WIDTH_IN = 10.0
#: Resolution of the inline PNGs of the HTML report [dpi].
PNG_DPI = 120
#: An A4 landscape page [in].
A4_LANDSCAPE_IN = (11.69, 8.27)

JOINT_COLOURS: dict[str, str] = {
    "slew": "#6a3d9a",
    "boom": "#1f5fa8",
    "jib": "#2a9d3f",
    "extension": "#e07b00",
}
#: The data sheet's limits (:mod:`boomtool.core.rating`): an actuator in its joint's colour
#: (by the limit name's first word), stability, the roots' bending, out of reach.
RATING_LIMIT_COLOURS: dict[str, str] = {
    **JOINT_COLOURS,
    "stability": "#c2185b",
    "boom structure": "#8d6e63",
    "jib structure": "#3e2723",
    "reach": "#9e9e9e",
}
#: The stability ratio's colour scale (S/T; centred on the spec's margin).
STABILITY_CMAP = "RdYlGn"
ZONE_COLOURS: dict[str, str] = {"upper": "#c2185b", "lower": "#00838f"}
SEGMENT_COLOURS = ("#1f5fa8", "#e07b00", "#2a9d3f", "#c2185b", "#6a3d9a", "#8d6e63")

#: Position and speed limits: always drawn as lines in this style.
LIMIT_LINE: dict[str, Any] = {"color": "#c62828", "linestyle": "--", "linewidth": 1.0,
                              "zorder": 1.5}
#: Secondary reference lines (band edges, the dividing line z = z_c).
GUIDE_LINE: dict[str, Any] = {"color": "#424242", "linestyle": ":", "linewidth": 1.0}
#: Segment boundaries in time plots.
SEGMENT_LINE: dict[str, Any] = {"color": "#9e9e9e", "linestyle": "-", "linewidth": 0.8}
#: Intervals where a joint is at its speed limit.
SATURATED_SPAN: dict[str, Any] = {"color": "#ffb300", "alpha": 0.28, "linewidth": 0}
#: Outline of the reachable workspace.
ENVELOPE_LINE: dict[str, Any] = {"colors": "#212121", "linewidths": 1.2}
#: The schedule's target d3 in the extension plot.
SCHEDULE_LINE: dict[str, Any] = {"color": "#5d4037", "linestyle": "--", "linewidth": 1.1}

D3_CMAP = "viridis"
CAPACITY_CMAP = "cividis"
RATIO_CMAP = "RdYlGn"
#: The capacity-ratio colour scale starts here (lower values show as the lowest colour).
RATIO_VMIN = 0.5

RC: dict[Any, Any] = {  # matplotlib types the keys as a Literal of rc names
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.titleweight": "bold",
    "axes.labelsize": 9.0,
    "axes.grid": True,
    "axes.axisbelow": True,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.prop_cycle": cycler(color=list(SEGMENT_COLOURS)),
    "grid.color": "#e0e0e0",
    "grid.linewidth": 0.6,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "legend.fontsize": 8.0,
    "legend.frameon": False,
    "lines.linewidth": 1.4,
    "figure.facecolor": "white",
    "figure.titlesize": 11.0,
    "figure.titleweight": "bold",
    "savefig.facecolor": "white",
    "image.cmap": D3_CMAP,
    "pdf.fonttype": 42,
    "svg.fonttype": "none",
    "text.usetex": False,
}


@contextlib.contextmanager
def report_style() -> Iterator[None]:
    """The report's rc settings for the duration of the block (figure creation and saving)."""
    with mpl.rc_context(RC):
        yield


def plain(text: str) -> str:
    """``text`` shown literally by matplotlib: escapes ``$`` so no mathtext is parsed."""
    return str(text).replace("$", r"\$")
