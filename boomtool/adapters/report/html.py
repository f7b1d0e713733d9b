"""The HTML report: one self-contained file (figures inline as PNG data URIs, CSS inline, no
script, no external URL), rendered by jinja2 with autoescape from ``templates/report.html.j2``.

A Content-Security-Policy meta tag allows only inline styles and ``data:`` images, so even a
string that escaped escaping could neither run a script nor fetch anything.
"""

from __future__ import annotations

import base64
import io
from dataclasses import dataclass
from pathlib import Path

import jinja2
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from boomtool.adapters import templating
from boomtool.adapters.report.model import ReportData, ReportFigure
from boomtool.adapters.report.style import PNG_DPI, report_style
from boomtool.core.errors import ReportError

TEMPLATE = "report.html.j2"
#: CSS pixels per inch.
CSS_DPI = 96


def template_dir() -> Path:
    """The folder of the report templates (:func:`boomtool.adapters.templating.template_dir`)."""
    folder = templating.template_dir()
    if not (folder / TEMPLATE).is_file():
        raise ReportError(f"report template {TEMPLATE} not found in {folder}")
    return folder


def _environment() -> jinja2.Environment:
    template_dir()
    return templating.environment(autoescape=True)


@dataclass(frozen=True)
class RenderedFigure:
    """A figure as it goes into the page: number, plan, PNG bytes and its display size in CSS
    pixels (96 per inch: the figure's physical size; the PNG has ``PNG_DPI`` per inch)."""

    number: int
    plan: ReportFigure
    png: bytes
    width_px: int
    height_px: int

    @property
    def data_uri(self) -> str:
        return "data:image/png;base64," + base64.b64encode(self.png).decode("ascii")


def figure_png(plan: ReportFigure, dpi: int = PNG_DPI) -> tuple[bytes, int, int]:
    """Draw one figure at its screen size with the Agg canvas: (PNG bytes, display width and
    height [CSS px])."""
    with report_style():
        fig = Figure(figsize=plan.size_in, layout="constrained")
        FigureCanvasAgg(fig)
        plan.draw(fig)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue(), round(plan.size_in[0] * CSS_DPI), round(plan.size_in[1] * CSS_DPI)


def render_html(data: ReportData) -> str:
    """The report as one HTML document."""
    rendered = []
    for number, plan in enumerate(data.figures, start=1):
        png, width, height = figure_png(plan)
        rendered.append(RenderedFigure(number, plan, png, width, height))
    by_key = {f.plan.key: f for f in rendered}
    cycles = [(i, view, by_key.get(f"cycle-{i}-path"), by_key.get(f"cycle-{i}-joints"))
              for i, view in enumerate(data.cycles)]
    template = _environment().get_template(TEMPLATE)
    viewer_js, script_source = "", ""
    if data.viewer is not None:
        from markupsafe import Markup

        from boomtool.adapters.report.viewer import viewer_script

        text, script_source = viewer_script()
        viewer_js = Markup(text)  # our own file, allowed by its hash: not escaped
    return template.render(data=data, spec=data.spec, figures=by_key, cycles=cycles,
                           viewer_js=viewer_js, script_source=script_source,
                           summary={t.title: t for t in data.summary_tables},
                           segment_table=data.segment_table(),
                           export_table=data.export_table(),
                           verdict_table=data.verdict_table(),
                           headline_table=data.headline_table(),
                           comparison_tables=data.comparison_tables,
                           provenance_table=data.provenance.table())
