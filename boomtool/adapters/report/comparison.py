"""Variant against variant: ``boomtool report A.yaml B.yaml -o cmp.html|pdf``.

:func:`build_comparison` puts two reports' data side by side (a new variant B beside the current
product A): the headline figures and every gate with both values and the difference B − A, and
figures with both variants overlaid (load chart, capacity along the cycles, cycle times).
:func:`render_comparison` lays it out as one self-contained HTML page or an A4 PDF, from the
same data.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from boomtool.adapters.report import style
from boomtool.adapters.report.model import (
    ReportData,
    ReportFigure,
    ReportFormat,
    Table,
    gate_value_text,
)
from boomtool.adapters.report.style import FIGURE_WIDTH_IN
from boomtool.core.errors import ReportError
from boomtool.core.gates import PATH_STRIDE, path_capacity

#: Line styles of A (the current product) and B (the new variant) in overlaid figures.
VARIANT_LINES = ({"linestyle": "-"}, {"linestyle": "--"})


@dataclass(frozen=True)
class ComparisonData:
    """Two reports and what the comparison shows: tables of display strings and figures."""

    title: str
    a: ReportData
    b: ReportData
    tables: tuple[Table, ...]
    figures: tuple[ReportFigure, ...]


def _signed(value: float, unit: str) -> str:
    if not math.isfinite(value):
        return "—"
    digits = 1 if unit in ("kg", "t·m") else 3
    return f"{value:+.{digits}f}" + (f" {unit}" if unit else "")


def _plain(value: float, unit: str) -> str:
    if not math.isfinite(value):
        return "—"
    digits = 1 if unit in ("kg", "t·m") else 3
    return f"{value:.{digits}f}" + (f" {unit}" if unit else "")


def headline_table(a: ReportData, b: ReportData) -> Table:
    """Each headline figure of A and B with the difference B − A (and B / A − 1)."""
    va = {k: (v, u) for k, v, u in a.headline_values}
    vb = {k: (v, u) for k, v, u in b.headline_values}
    rows = []
    for key in [k for k, _, _ in a.headline_values] + [k for k, _, _ in b.headline_values
                                                       if k not in va]:
        (x, unit), (y, _) = va.get(key, (math.nan, "")), vb.get(key, (math.nan, ""))
        unit = unit or vb.get(key, (0, ""))[1]
        rel = (f"{y / x - 1.0:+.1%}" if math.isfinite(x) and math.isfinite(y)
               and abs(x) > 1e-6 else "—")
        rows.append((key, _plain(x, unit), _plain(y, unit), _signed(y - x, unit), rel))
    return Table("Headline figures", ("figure", f"A: {a.spec.name}", f"B: {b.spec.name}",
                                      "B − A", "B / A − 1"), tuple(rows),
                 "A cycle one variant does not run shows — for the other.")


def gates_table(a: ReportData, b: ReportData) -> Table:
    """Every gate with both values, the threshold, the difference and both verdicts."""
    ga, gb = {g.gate: g for g in a.gates}, {g.gate: g for g in b.gates}
    rows = []
    for name in ga:
        x, y = ga[name], gb.get(name)
        if y is None:
            continue
        diff = ("—" if x.value is None or y.value is None
                else f"{y.value - x.value:+.3g}")
        mark = {True: "PASS", False: "FAIL", None: "not run"}
        rows.append((name, f"{gate_value_text(name, x.value)} {mark[x.passed]}",
                     f"{gate_value_text(name, y.value)} {mark[y.passed]}", diff,
                     gate_value_text(name, x.threshold, threshold=True)))
    return Table("Gates", ("gate", f"A: {a.spec.name}", f"B: {b.spec.name}", "B − A",
                           "threshold"), tuple(rows),
                 "The gates of `boomtool check` (default thresholds) on each variant's cycles.")


def _draw_load_charts(fig, pair: tuple[ReportData, ReportData]) -> None:
    from boomtool.adapters.report.figures import load_chart_heights

    ax = fig.subplots()
    first = pair[0].capacity_map
    assert first is not None  # drawn only when both variants have capacity maps
    heights = [float(first.z_axis[j]) for j in load_chart_heights(first, 3)]
    for side, data, line in zip("AB", pair, VARIANT_LINES, strict=True):
        cmap = data.capacity_map
        assert cmap is not None
        for k, z in enumerate(heights):
            j = int(np.argmin(np.abs(cmap.z_axis - z)))
            payload = np.where(cmap.scored[:, j], cmap.optimal_capacity[:, j], np.nan)
            ax.plot(cmap.r_axis, payload, color=style.SEGMENT_COLOURS[k], **line,
                    label=f"{side}: {data.spec.name}, z = {cmap.z_axis[j]:.1f} m")
    ax.set_xlabel("r, reach from the slew axis [m]")
    ax.set_ylabel("payload [kg] (best extension)")
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.set_title("Load charts: A solid, B dashed")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncols=2)


def _draw_path_capacity(fig, pair: tuple[ReportData, ReportData]) -> None:
    ax = fig.subplots()
    k = 0
    for side, data, line in zip("AB", pair, VARIANT_LINES, strict=True):
        for view in data.cycles:
            if view.result is None:
                continue
            run = view.result
            idx = np.unique(np.r_[np.arange(0, len(run.series), PATH_STRIDE),
                                  len(run.series) - 1])
            ratio = path_capacity(data.spec, run)
            ax.plot(run.column("t_s")[idx], ratio, **line,
                    color=style.SEGMENT_COLOURS[k % len(style.SEGMENT_COLOURS)],
                    label=f"{side}: {data.spec.name}, {view.name} (min "
                          f"{np.nanmin(ratio):.3f})")
            k += 1
    ax.set_xlabel("t [s]")
    ax.set_ylabel("capacity ratio, actual d3 / best [-]")
    ax.grid(True, alpha=0.3)
    ax.set_title("Capacity along the cycles: A solid, B dashed")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncols=2)


def _draw_cycle_times(fig, pair: tuple[ReportData, ReportData]) -> None:
    ax = fig.subplots()
    labels = []
    for i, data in enumerate(pair):
        rows = [(f"{s.cycle} {s.label}", s.time_s, s.ideal_time_s) for s in data.segments]
        for j, (label, t, _) in enumerate(rows):
            if label not in labels:
                labels.append(label)
            ax.bar(labels.index(label) + (i - 0.5) * 0.38, t, width=0.36,
                   color=style.SEGMENT_COLOURS[i],
                   label=f"{'AB'[i]}: {data.spec.name}" if j == 0 else None)
    ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right")
    ax.set_ylabel("segment time [s]")
    ax.set_title("Segment times")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend()


def build_comparison(a: ReportData, b: ReportData) -> ComparisonData:
    """Variant B beside variant A (see the module doc)."""
    pair = (a, b)
    w = FIGURE_WIDTH_IN
    figs = [ReportFigure("cmp-times", "Segment times", "Each segment's time on A and on B "
                         "(the cycles of each spec; pass --cycle for the same ones).", (w, 4.4),
                         functools.partial(_draw_cycle_times, pair=pair))]
    if a.capacity_map is not None and b.capacity_map is not None:
        figs.append(ReportFigure(
            "cmp-load", "Load charts overlaid", "The largest payload against reach at the "
            "same heights, A solid and B dashed.", (w, 5.0),
            functools.partial(_draw_load_charts, pair=pair)))
        figs.append(ReportFigure(
            "cmp-path", "Capacity along the cycles overlaid", "The capacity ratio along each "
            "cycle of A (solid) and B (dashed).", (w, 4.6),
            functools.partial(_draw_path_capacity, pair=pair)))
    return ComparisonData(f"Variant comparison: {b.spec.name} against {a.spec.name}", a, b,
                          (headline_table(a, b), gates_table(a, b)), tuple(figs))


def render_comparison(data: ComparisonData, fmt: ReportFormat) -> bytes:
    """The comparison as HTML or PDF bytes."""
    if fmt == "html":
        return _html(data).encode("utf-8")
    if fmt == "pdf":
        return _pdf(data)
    raise ReportError(f"unknown report format {fmt!r}; use html or pdf")


def _html(data: ComparisonData) -> str:
    from boomtool.adapters.report.html import RenderedFigure, _environment, figure_png

    rendered = []
    for number, plan in enumerate(data.figures, start=1):
        png, width, height = figure_png(plan)
        rendered.append(RenderedFigure(number, plan, png, width, height))
    template = _environment().get_template("compare.html.j2")
    viewer, viewer_js, script_source = None, "", ""
    if data.a.viewer is not None and data.b.viewer is not None:
        from markupsafe import Markup

        from boomtool.adapters.report.viewer import overlay_payload, viewer_script

        viewer = overlay_payload(data.a.viewer, data.b.viewer)
        text, script_source = viewer_script()
        viewer_js = Markup(text)
    return template.render(data=data, figures=rendered, viewer=viewer, viewer_js=viewer_js,
                           script_source=script_source)


def _pdf(data: ComparisonData) -> bytes:
    from boomtool.adapters.report import pdf as layout

    measure = layout._Measure()
    blocks: list = [layout._Text(measure.wrap(data.title, 16, layout.CONTENT_W, "bold"), 16,
                                 "bold")]
    for side, report in (("A", data.a), ("B", data.b)):
        verdict = {True: "PASS", False: "FAIL", None: "no gates"}[report.verdict]
        blocks.append(layout._Text(
            [f"{side}: {report.spec.name} ({report.provenance.spec_file or 'not from a file'}, "
             f"spec SHA-256 {report.provenance.spec_sha256[:16]}…): verdict {verdict}"], 9,
            colour=layout.MUTED, space_before=0.04))
    blocks += [layout._table_block(t, measure) for t in data.tables]
    available = layout.PAGE_H - layout.MARGIN_TOP - layout.MARGIN_BOTTOM
    pages = layout._flow(blocks, available, split_any=True) + list(data.figures)
    footer = _Footer(data.title, data.a.provenance)
    with style.report_style():
        return layout.write_pages(pages, footer, {
            "Title": data.title, "CreationDate": data.a.provenance.date,
            "ModDate": data.a.provenance.date}, measure)


@dataclass(frozen=True)
class _Footer:
    """What :func:`boomtool.adapters.report.pdf._footer` reads of a report."""

    title: str
    provenance: object
