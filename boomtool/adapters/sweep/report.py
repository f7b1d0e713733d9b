"""The sweep report (HTML and PDF): the design space, the outcome counts, the Pareto front,
the trade-off plots and the failures.

Built on the tuning report's machinery: the same plotting style
(:func:`boomtool.adapters.report.style.report_style`), figure plans (:class:`ReportFigure`) rendered
by :func:`boomtool.adapters.report.html.figure_png`, the shared HTML macros and CSS
(``templates/report-macros.html.j2``, ``templates/report_style.css.j2``) and the PDF's text and
table layout (:mod:`boomtool.adapters.report.pdf`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from boomtool.adapters.io.files import write_atomic
from boomtool.adapters.report.model import ReportFigure, Table
from boomtool.adapters.report.style import FIGURE_WIDTH_IN, SEGMENT_COLOURS, plain
from boomtool.adapters.sweep.sweepfile import SweepDefinition
from boomtool.core.sweep.pareto import Objective
from boomtool.core.version import __version__

TEMPLATE = "sweep.html.j2"
MAX_PANELS = 4      # inputs and objectives per axis of the inputs figure
MAX_PAIRS = 6       # objective pairs in the trade-off figure
MAX_FAILURES = 40   # failure rows listed
ALL_COLOUR, FRONT_COLOUR = "#9aa6b2", SEGMENT_COLOURS[1]


@dataclass(frozen=True)
class _Provenance:
    tool_version: str
    date_text: str


@dataclass(frozen=True)
class SweepReportData:
    """What the sweep report shows; tables are display strings, figures are plans."""

    title: str
    summary: Table
    front: Table
    failures: Table
    figures: tuple[ReportFigure, ...]
    provenance: _Provenance


def _fmt(value: object) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "—" if math.isnan(value) else f"{value:.6g}"
    return str(value)


def _values_text(values: Sequence[float]) -> str:
    if len(values) <= 6:
        return ", ".join(f"{v:g}" for v in values)
    return f"{values[0]:g} … {values[-1]:g} ({len(values)} values)"


def build_sweep_report(result, definition: SweepDefinition, spec_path: Path,
                       date_text: str) -> SweepReportData:
    """The report's data from a finished sweep (:class:`boomtool.app.sweep.run.SweepResult`)."""
    rows = list(result.rows)
    counts = {s: result.count(s) for s in ("ok", "failed", "invalid", "excluded")}
    checked = [r for r in rows if r.get("check_passed") is not None]
    summary_rows = [("base spec", str(spec_path)), ("variants", str(len(rows)))]
    summary_rows += [(f"varied: {v.key}", _values_text(v.values)) for v in definition.varies]
    summary_rows += [(f"derived: {d.name}", d.expression.text) for d in definition.derived]
    summary_rows += [("constraint", c.expression.text) for c in definition.constraints]
    summary_rows += [("objectives", "; ".join(o.label for o in definition.objectives)),
                     ("outcome", ", ".join(f"{n} {s}" for s, n in counts.items())),
                     ("check gates passed", f"{sum(bool(r['check_passed']) for r in checked)} "
                                            f"of {len(checked)}" if checked else "not run"),
                     ("Pareto front", f"{len(result.front)} variant(s)"),
                     ("evaluated / reused (--resume)", f"{result.evaluated} / {result.reused}")]
    summary = Table("Sweep", ("item", "value"), tuple(summary_rows))
    front_rows = [r for r in rows if r["variant"] in set(result.front)]
    inputs = [v.key for v in definition.varies]
    objective_cols = [o.column for o in definition.objectives]
    extra = [c for c in ("capacity_mean", "cycle_time_s", "lower_bound_s", "check_passed")
             if c not in objective_cols]
    cols = ["variant", *inputs, *objective_cols, *extra]
    front = Table("Pareto front", tuple(cols),
                  tuple(tuple(_fmt(r.get(c)) for c in cols) for r in front_rows),
                  "Non-dominated variants over the objectives; their specs are in best/.")
    bad = [r for r in rows if r["status"] != "ok"]
    failures = Table("Variants not evaluated to the end", ("variant", "status", "error"),
                     tuple((str(r["variant"]), r["status"], r["error"])
                           for r in bad[:MAX_FAILURES]),
                     f"{len(bad) - MAX_FAILURES} more in the table." if len(bad) > MAX_FAILURES
                     else "")
    ok = [r for r in rows if r["status"] == "ok"]
    figures = _figures(ok, set(result.front), definition)
    name = Path(spec_path).stem
    return SweepReportData(f"Sweep of {name}: {len(rows)} variants", summary, front, failures,
                           figures, _Provenance(__version__, date_text))


def _column(rows: Sequence[Mapping], column: str) -> np.ndarray:
    out = []
    for r in rows:
        v = r.get(column)
        out.append(float(v) if isinstance(v, int | float) and not isinstance(v, bool)
                   else math.nan)
    return np.asarray(out, dtype=float)


def _scatter(ax, x: np.ndarray, y: np.ndarray, on_front: np.ndarray, xlabel: str,
             ylabel: str, connect: bool) -> None:
    ax.scatter(x[~on_front], y[~on_front], s=12, color=ALL_COLOUR, label="variant",
               linewidths=0)
    ax.scatter(x[on_front], y[on_front], s=22, color=FRONT_COLOUR, label="Pareto front",
               zorder=3, linewidths=0)
    if connect and np.count_nonzero(on_front) > 1:
        order = np.argsort(x[on_front], kind="stable")
        ax.plot(x[on_front][order], y[on_front][order], color=FRONT_COLOUR, linewidth=0.9,
                zorder=2)
    ax.ticklabel_format(useOffset=False)
    ax.set_xlabel(plain(xlabel))
    ax.set_ylabel(plain(ylabel))


def _figures(ok: list[dict], front: set[int], definition: SweepDefinition
             ) -> tuple[ReportFigure, ...]:
    if not ok:
        return ()
    on_front = np.array([r["variant"] in front for r in ok])
    objectives = list(definition.objectives)
    pairs = list(itertools.combinations(objectives, 2))[:MAX_PAIRS]
    figures = []
    if pairs:
        ncols = min(3, len(pairs))
        nrows = math.ceil(len(pairs) / ncols)

        def draw_tradeoffs(fig, pairs: list[tuple[Objective, Objective]] = pairs) -> None:
            axes = fig.subplots(nrows, ncols, squeeze=False)
            for ax, (a, b) in zip(axes.flat, pairs, strict=False):
                _scatter(ax, _column(ok, a.column), _column(ok, b.column), on_front, a.label,
                         b.label, connect=len(objectives) == 2)
            for ax in axes.flat[len(pairs):]:
                ax.set_visible(False)
            axes.flat[0].legend(loc="best")

        figures.append(ReportFigure(
            "tradeoffs", "Trade-offs between the objectives",
            "Each evaluated variant (grey) and the Pareto front (orange) over the objectives; "
            "with two objectives the front is joined in order.",
            (FIGURE_WIDTH_IN, 3.4 * nrows), draw_tradeoffs))
    inputs = [v.key for v in definition.varies][:MAX_PANELS]
    shown = objectives[:MAX_PANELS]

    def draw_inputs(fig) -> None:
        axes = fig.subplots(len(shown), len(inputs), squeeze=False)
        for i, o in enumerate(shown):
            for j, key in enumerate(inputs):
                _scatter(axes[i, j], _column(ok, key), _column(ok, o.column), on_front,
                         key if i == len(shown) - 1 else "", o.column if j == 0 else "",
                         connect=False)
        axes[0, 0].legend(loc="best")

    figures.append(ReportFigure(
        "inputs", "Objectives against each varied input",
        "One panel per varied key (columns) and objective (rows); the Pareto front in orange.",
        (FIGURE_WIDTH_IN, 2.6 * len(shown) + 0.6), draw_inputs))
    return tuple(figures)


# ------------------------------------------------------------------ rendering

def render_sweep_html(data: SweepReportData) -> str:
    from boomtool.adapters import templating
    from boomtool.adapters.report.html import RenderedFigure, figure_png

    rendered = []
    for number, plan in enumerate(data.figures, start=1):
        png, width, height = figure_png(plan)
        rendered.append(RenderedFigure(number, plan, png, width, height))
    return templating.render(TEMPLATE, autoescape=True, data=data, figures=rendered)


def render_sweep_pdf(data: SweepReportData, date) -> bytes:
    """A4 landscape pages: the summary, front and failure tables, then one page per figure."""
    from boomtool.adapters.report import pdf
    from boomtool.adapters.report.style import report_style

    measure = pdf._Measure()
    blocks = [pdf._Text(measure.wrap(data.title, 18, pdf.CONTENT_W, "bold"), 18, "bold"),
              pdf._Text([f"{data.provenance.date_text} · boomtool "
                         f"{data.provenance.tool_version}"], 9, colour=pdf.MUTED),
              pdf._table_block(data.summary, measure, kv=True)]
    for table in (data.front, data.failures):
        if table.rows:
            blocks.append(pdf._table_block(table, measure))
    available = pdf.PAGE_H - pdf.MARGIN_TOP - pdf.MARGIN_BOTTOM
    pages = pdf._flow(blocks, available) + list(data.figures)
    metadata = {"Title": data.title, "Subject": "boomtool design-space sweep",
                "Creator": f"boomtool {data.provenance.tool_version}", "CreationDate": date,
                "ModDate": date}
    with report_style():
        return pdf.write_pages(pages, data, metadata, measure)


def write_sweep_reports(result, definition: SweepDefinition, spec_path: Path,
                        formats: Sequence[str]) -> list[str]:
    """DIR/report.html and/or DIR/report.pdf; returns the names written."""
    from boomtool.adapters.report.make import report_date

    date = report_date()
    data = build_sweep_report(result, definition, spec_path,
                              date.strftime("%Y-%m-%d %H:%M:%S UTC"))
    names = []
    if "html" in formats:
        write_atomic(result.out_dir / "report.html", render_sweep_html(data))
        names.append("report.html")
    if "pdf" in formats:
        write_atomic(result.out_dir / "report.pdf", render_sweep_pdf(data, date))
        names.append("report.pdf")
    return names
