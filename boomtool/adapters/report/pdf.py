"""The PDF report, made with matplotlib's PdfPages (no browser): A4 landscape pages.

Page 1 on: the title, the notes and the verdict; the scenario battery and the data sheet (its
tables and figures); then the summary tables, the segment table, the export verification and
the provenance; then one page per figure. Text and tables are laid out here
(measured with the Agg renderer's font metrics, wrapped to the page), split across pages where
they are long. With a fixed date in the provenance the bytes are the same on every run.
"""

from __future__ import annotations

import io
import textwrap
from dataclasses import dataclass
from typing import Any, Protocol

from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.patches import Rectangle

from boomtool.adapters.report.model import DATASHEET_FIGURES, ReportData, ReportFigure, Table
from boomtool.adapters.report.style import A4_LANDSCAPE_IN, report_style

PAGE_W, PAGE_H = A4_LANDSCAPE_IN
MARGIN_X, MARGIN_TOP, MARGIN_BOTTOM = 0.6, 0.55, 0.6
CONTENT_W = PAGE_W - 2 * MARGIN_X
BODY_SIZE, TABLE_SIZE, SMALL_SIZE = 9.5, 8.0, 7.5
LINE = 1.38  # line height in font sizes
INK, MUTED, RULE, BAND = "#1c2430", "#5b6675", "#c9d1da", "#eef2f6"
CELL_PAD = 0.07  # [in] each side of a cell


class _Measure:
    """Text widths [in] with the Agg renderer's metrics (the same fonts the PDF embeds)."""

    def __init__(self) -> None:
        self._renderer = RendererAgg(10, 10, 72)
        self._cache: dict[tuple[str, float, str], float] = {}

    def width(self, text: str, size: float, weight: str = "normal") -> float:
        key = (text, size, weight)
        if key not in self._cache:
            prop = FontProperties(size=size, weight=weight)
            w, _, _ = self._renderer.get_text_width_height_descent(text, prop, ismath=False)
            self._cache[key] = w / 72.0
        return self._cache[key]

    def wrap(self, text: str, size: float, width_in: float, weight: str = "normal") -> list[str]:
        """Lines of ``text`` no wider than ``width_in`` (a too-long word stays whole)."""
        if self.width(text, size, weight) <= width_in:
            return [text]
        chars = max(8, int(len(text) * width_in / self.width(text, size, weight)))
        while chars > 8:
            lines = textwrap.wrap(text, chars, break_on_hyphens=False) or [""]
            if all(self.width(s, size, weight) <= width_in for s in lines):
                return lines
            chars -= 2
        return textwrap.wrap(text, chars) or [""]


# ------------------------------------------------------------------ flow blocks

@dataclass
class _Text:
    lines: list[str]
    size: float
    weight: str = "normal"
    colour: str = INK
    space_before: float = 0.0
    box: str | None = None  # background colour of a callout

    @property
    def height(self) -> float:
        return self.space_before + len(self.lines) * self.size * LINE / 72.0 + (
            0.08 if self.box else 0.0)


@dataclass
class _TableBlock:
    table: Table
    widths: list[float]
    header: list[list[str]]
    rows: list[list[list[str]]]
    size: float
    kv: bool
    continued: bool = False
    space_before: float = 0.12
    title_size: float = 10.0
    note_lines: list[str] | None = None  # the note wrapped to the page (None: one line)

    def row_height(self, cells: list[list[str]]) -> float:
        return max(len(c) for c in cells) * self.size * LINE / 72.0 + 0.03

    @property
    def title_height(self) -> float:
        return self.title_size * LINE / 72.0 + 0.02

    @property
    def header_height(self) -> float:
        return 0.0 if self.kv else self.row_height(self.header)

    @property
    def note_height(self) -> float:
        if not self.table.note:  # a split table's note goes below its last part
            return 0.0
        return len(self.note_lines or [""]) * SMALL_SIZE * LINE / 72.0 + 0.04

    @property
    def height(self) -> float:
        return (self.space_before + self.title_height + self.header_height
                + sum(self.row_height(r) for r in self.rows) + self.note_height)

    def split(self, available: float) -> tuple[_TableBlock | None, _TableBlock | None]:
        """The rows that fit in ``available`` [in] and the rest (with the header repeated)."""
        used = self.space_before + self.title_height + self.header_height
        n = 0
        for row in self.rows:
            if used + self.row_height(row) > available:
                break
            used += self.row_height(row)
            n += 1
        if n == 0:
            return None, self
        head = _TableBlock(self.table, self.widths, self.header, self.rows[:n], self.size,
                           self.kv, self.continued, self.space_before, self.title_size)
        head.table = Table(self.table.title, self.table.columns, (), "")
        tail = _TableBlock(self.table, self.widths, self.header, self.rows[n:], self.size,
                           self.kv, True, 0.12, self.title_size, self.note_lines)
        return head, tail


def _table_block(table: Table, measure: _Measure, kv: bool = False) -> _TableBlock:
    """Column widths from the text, the widest column wrapped, the font shrunk if needed."""
    size = TABLE_SIZE
    columns = list(table.columns)
    rows = [list(r) for r in table.rows]
    while True:
        natural = []
        for j, col in enumerate(columns):
            cells = [r[j] for r in rows] + ([] if kv else [col])
            natural.append(max(measure.width(c, size, "bold" if c == col and not kv else
                                             "normal") for c in cells) + 2 * CELL_PAD)
        if kv:
            natural[0] = min(natural[0], 0.36 * CONTENT_W)
        total = sum(natural)
        if total <= CONTENT_W or size <= 6.0:
            break
        widest = max(range(len(natural)), key=natural.__getitem__)
        rest = total - natural[widest]
        if CONTENT_W - rest >= 1.2:  # wrap the widest column instead of shrinking the font
            natural[widest] = CONTENT_W - rest
            break
        size -= 0.5
    if kv:
        natural[-1] = CONTENT_W - sum(natural[:-1])
    widths = natural

    def cell(text: str, j: int, weight: str = "normal") -> list[str]:
        return measure.wrap(text, size, widths[j] - 2 * CELL_PAD, weight)

    header = [cell(c, j, "bold") for j, c in enumerate(columns)]
    body = [[cell(c, j) for j, c in enumerate(r)] for r in rows]
    notes = measure.wrap(table.note, SMALL_SIZE, CONTENT_W) if table.note else None
    return _TableBlock(table, widths, header, body, size, kv, note_lines=notes)


def _flow(blocks: list, available: float, split_any: bool = False) -> list[list]:
    """Blocks onto pages of height ``available`` [in], tables split by rows (long ones, or any
    with ``split_any``)."""
    pages: list[list] = [[]]
    used = 0.0
    queue = list(blocks)
    while queue:
        block = queue.pop(0)
        if used + block.height <= available:
            pages[-1].append(block)
            used += block.height
            continue
        if isinstance(block, _TableBlock) and (block.height > 0.5 * available
                                               or not pages[-1] or split_any):
            head, tail = block.split(available - used)
            if head is not None:
                pages[-1].append(head)
                queue.insert(0, tail)
                pages.append([])
                used = 0.0
                continue
        if not pages[-1]:  # taller than a page on its own: place it anyway
            pages[-1].append(block)
            pages.append([])
            used = 0.0
            continue
        pages.append([])
        used = 0.0
        queue.insert(0, block)
    return [p for p in pages if p]


# ------------------------------------------------------------------ drawing

def _fig_xy(x_in: float, y_in: float) -> tuple[float, float]:
    """Inches from the top-left corner to figure fractions."""
    return x_in / PAGE_W, 1.0 - y_in / PAGE_H


def _text(page: Figure, x: float, y: float, s: str, size: float, **kw) -> None:
    fx, fy = _fig_xy(x, y)
    page.text(fx, fy, s, fontsize=size, va="top", ha=kw.pop("ha", "left"), parse_math=False,
              color=kw.pop("color", INK), **kw)


def _rect(page: Figure, x: float, y: float, w: float, h: float, colour: str) -> None:
    fx, fy = _fig_xy(x, y + h)
    page.add_artist(Rectangle((fx, fy), w / PAGE_W, h / PAGE_H, transform=page.transFigure,
                              facecolor=colour, edgecolor="none", zorder=0))


def _hline(page: Figure, x: float, y: float, w: float, colour: str = RULE,
           lw: float = 0.6) -> None:
    fx0, fy = _fig_xy(x, y)
    fx1, _ = _fig_xy(x + w, y)
    page.add_artist(_line(page, (fx0, fx1), (fy, fy), colour, lw))


def _line(page: Figure, xs, ys, colour: str, lw: float):
    from matplotlib.lines import Line2D

    return Line2D(xs, ys, transform=page.transFigure, color=colour, linewidth=lw)


def _draw_text_block(page: Figure, block: _Text, y: float) -> float:
    y += block.space_before
    step = block.size * LINE / 72.0
    if block.box:
        _rect(page, MARGIN_X, y - 0.02, CONTENT_W, len(block.lines) * step + 0.06, block.box)
    for line in block.lines:
        _text(page, MARGIN_X + (0.08 if block.box else 0.0), y + 0.02 if block.box else y,
              line, block.size, weight=block.weight, color=block.colour)
        y += step
    return y + (0.08 if block.box else 0.0)


def _draw_table(page: Figure, block: _TableBlock, y: float) -> float:
    y += block.space_before
    title = block.table.title + (" (continued)" if block.continued else "")
    _text(page, MARGIN_X, y, title, block.title_size, weight="bold")
    y += block.title_height
    width = sum(block.widths)
    step = block.size * LINE / 72.0

    def row(cells: list[list[str]], top: float, weight: str, colours: list[str]) -> float:
        h = block.row_height(cells)
        x = MARGIN_X
        for j, lines in enumerate(cells):
            for k, line in enumerate(lines):
                _text(page, x + CELL_PAD, top + 0.015 + k * step, line, block.size,
                      weight=weight, color=colours[j])
            x += block.widths[j]
        return top + h

    if not block.kv:
        _rect(page, MARGIN_X, y, width, block.header_height, BAND)
        y = row(block.header, y, "bold", [INK] * len(block.widths))
        _hline(page, MARGIN_X, y, width, "#9aa6b2", 0.9)
    colours = [MUTED] + [INK] * (len(block.widths) - 1) if block.kv else [INK] * len(
        block.widths)
    for cells in block.rows:
        bold = not block.kv and len(cells) > 1 and cells[1] == ["total"]
        y = row(cells, y, "bold" if bold else "normal", colours)
        _hline(page, MARGIN_X, y, width)
    if block.table.note:
        for k, line in enumerate(block.note_lines or [block.table.note]):
            _text(page, MARGIN_X, y + 0.03 + k * SMALL_SIZE * LINE / 72.0, line, SMALL_SIZE,
                  color=MUTED)
        y += block.note_height
    return y


class _FooterData(Protocol):
    """What the page footer reads of a report (ReportData, a comparison's or a sweep's)."""

    @property
    def title(self) -> str: ...

    @property
    def provenance(self) -> Any: ...


def _footer(page: Figure, data: _FooterData, number: int, total: int) -> None:
    y = PAGE_H - MARGIN_BOTTOM + 0.25
    _hline(page, MARGIN_X, y - 0.06, CONTENT_W, RULE, 0.5)
    _text(page, MARGIN_X, y, f"{data.title} · boomtool {data.provenance.tool_version} · "
          f"{data.provenance.date_text}", SMALL_SIZE, color=MUTED)
    _text(page, PAGE_W - MARGIN_X, y, f"page {number} of {total}", SMALL_SIZE, color=MUTED,
          ha="right")


def _para(measure: _Measure, text: str, size: float = BODY_SIZE, **kw) -> _Text:
    """A paragraph wrapped to the page."""
    return _Text(measure.wrap(text, size, CONTENT_W - 0.2), size, **kw)


def _datasheet_blocks(data: ReportData, measure: _Measure) -> list:
    """The data-sheet section's text: its heading, the paragraph on its gates (or the sentence
    that nothing was judged) and its tables."""
    sheet = data.datasheet
    if sheet is None:
        return []
    blocks: list[_Text | _TableBlock] = [
        _Text(["Data sheet"], 14, "bold", space_before=0.2 if not sheet.judged else 0.0),
        _para(measure, sheet.text, colour=INK if sheet.judged else MUTED, space_before=0.04)]
    blocks += [_table_block(t, measure) for t in sheet.tables]
    return blocks


def _text_blocks(data: ReportData, measure: _Measure) -> tuple[list, list]:
    """(blocks of the verdict part, blocks of the summary and results part)."""
    def para(text: str, size: float = BODY_SIZE, **kw) -> _Text:
        return _para(measure, text, size, **kw)

    meta = data.spec.metadata
    head: list[_Text | _TableBlock] = [_Text(measure.wrap(data.title, 18, CONTENT_W, "bold"),
                                             18, "bold")]
    sub = " · ".join(v for v in (meta.manufacturer, meta.variant) if v)
    if sub:
        head.append(para(sub, 10.5, colour=MUTED))
    source = {"spec": "schedule from the spec", "fitted": "schedule fitted for this report",
              "none": "no schedule"}[data.schedule_source]
    head.append(para(f"{data.provenance.date_text} · {source} · {data.provenance.mode} "
                     f"saturation", 9, colour=MUTED, space_before=0.04))
    verdict = {True: "PASS", False: "FAIL", None: "no gates"}[data.verdict]
    head.append(_Text([f"Verdict: {verdict}"], 14, "bold",
                      colour={"PASS": "#1b7f3b", "FAIL": "#b3261e"}.get(verdict, INK),
                      space_before=0.12))
    if data.not_run and data.verdict is not None:
        head.append(para(data.verdict_text().split(" (", 1)[1].rstrip(")").capitalize() + ".",
                         9, colour=MUTED))
    for note in (*data.warnings, *data.notes):
        head.append(para(note, 9, box="#fff3d6", space_before=0.1))
    if data.gates:
        head.append(_table_block(data.verdict_table(), measure))
    head.append(_table_block(data.headline_table(), measure, kv=True))
    tables = {t.title: t for t in data.summary_tables}
    summary = [_table_block(tables["Boom"], measure, kv=True),
               _table_block(tables["Joints"], measure),
               _table_block(tables["Lift data"], measure, kv=True),
               _table_block(tables["Schedule"], measure, kv=True)]
    results: list = []
    segment_table = data.segment_table()
    if segment_table.rows:
        results.append(_table_block(segment_table, measure))
    else:
        results.append(para("Segment times: no segment was simulated.", weight="bold"))
    for table in (*data.crane_tables, *data.comparison_tables):
        results.append(_table_block(table, measure))
    export = data.export_table()
    if export is None:
        results.append(_Text(["Export verification"], 10.0, "bold", space_before=0.2))
        results.append(para("No export made.", colour=MUTED))
    else:
        verified = {True: "back-to-back verification passed",
                    False: "back-to-back verification FAILED", None: "not verified"}[
                        data.export_passed]
        tolerance = {True: "tables within tolerance", False: "tables NOT within tolerance",
                     None: ""}[(data.export_summary or {}).get("tolerance_met")]
        title = f"{export.title} ({'; '.join(t for t in (verified, tolerance) if t)})"
        results.append(_table_block(Table(title, export.columns, export.rows, export.note),
                                    measure))
    results.append(_table_block(data.provenance.table(), measure, kv=True))
    return head, summary + results


def page_plan(data: ReportData) -> list:
    """The pages of the PDF in order: each a list of text blocks or a :class:`ReportFigure`.
    The verdict (gates, headline figures, warnings) starts the first page; the scenario
    battery's table and its worst run follow on pages of their own, then the data sheet's
    text and tables and its figures (where nothing of it was judged, its one sentence closes
    the verdict instead); then the spec's summary."""
    measure = _Measure()
    verdict, rest = _text_blocks(data, measure)
    available = PAGE_H - MARGIN_TOP - MARGIN_BOTTOM
    scenarios: list = []
    if data.scenario_table is not None:
        scenarios = _flow([_table_block(data.scenario_table, measure)], available,
                          split_any=True)
    sheet = _datasheet_blocks(data, measure)
    sheet_pages: list = []
    if data.datasheet is not None and data.datasheet.judged:
        sheet_pages = _flow(sheet, available, split_any=True)
    else:
        verdict += sheet
    worst = [f for f in data.figures if f.key == "scenario-worst"]
    sheet_figures = [f for f in data.figures if f.key in DATASHEET_FIGURES]
    others = [f for f in data.figures
              if f.key != "scenario-worst" and f.key not in DATASHEET_FIGURES]
    return (_flow(verdict, available, split_any=True) + scenarios + worst + sheet_pages
            + sheet_figures + _flow(rest, available) + others)


def _figure_page(page: Figure, plan: ReportFigure, number: int, measure: _Measure) -> None:
    title = f"Figure {number}. {plan.title}" + (f" (paper: {plan.paper})" if plan.paper else "")
    _text(page, MARGIN_X, MARGIN_TOP - 0.12, title, 11.0, weight="bold")
    lines = measure.wrap(plan.caption, SMALL_SIZE + 0.5, CONTENT_W)
    cap_h = len(lines) * (SMALL_SIZE + 0.5) * LINE / 72.0
    top = MARGIN_TOP + 0.22
    bottom = MARGIN_BOTTOM + 0.12 + cap_h
    avail_h = PAGE_H - top - bottom
    scale = min(CONTENT_W / plan.size_in[0], avail_h / plan.size_in[1])
    y = top + plan.size_in[1] * scale + 0.12
    for line in lines:
        _text(page, MARGIN_X, y, line, SMALL_SIZE + 0.5, color=MUTED)
        y += (SMALL_SIZE + 0.5) * LINE / 72.0
    # the figure at its own aspect ratio, as large as the page allows, centred at the top
    avail_h = PAGE_H - top - bottom
    scale = min(CONTENT_W / plan.size_in[0], avail_h / plan.size_in[1])
    width, height = plan.size_in[0] * scale, plan.size_in[1] * scale
    left = MARGIN_X + 0.5 * (CONTENT_W - width)
    page.set_layout_engine(ConstrainedLayoutEngine(
        rect=(left / PAGE_W, (PAGE_H - top - height) / PAGE_H, width / PAGE_W,
              height / PAGE_H)))
    plan.draw(page)


def write_pages(pages: list, footer, metadata: dict, measure: _Measure) -> bytes:
    """PDF bytes of ``pages`` (each a list of text and table blocks or a :class:`ReportFigure`,
    as :func:`page_plan` gives them) on A4 landscape pages, figures numbered in order, each
    page with the footer of ``footer`` (what :func:`_footer` reads: title and provenance).
    Call inside :func:`boomtool.adapters.report.style.report_style`."""
    buf = io.BytesIO()
    figure_number = 0
    with PdfPages(buf, metadata=metadata) as pdf:
        for number, content in enumerate(pages, start=1):
            page = Figure(figsize=A4_LANDSCAPE_IN)
            if isinstance(content, ReportFigure):
                figure_number += 1
                _figure_page(page, content, figure_number, measure)
            else:
                y = MARGIN_TOP
                for block in content:
                    y = (_draw_table(page, block, y) if isinstance(block, _TableBlock)
                         else _draw_text_block(page, block, y))
            _footer(page, footer, number, len(pages))
            pdf.savefig(page)
    return buf.getvalue()


def render_pdf(data: ReportData) -> bytes:
    """The report as PDF bytes (deterministic for a fixed provenance date)."""
    measure = _Measure()
    with report_style():
        pages = page_plan(data)
        metadata = {"Title": data.title, "Subject": "boom-tip control tuning report",
                    "Creator": f"boomtool {data.provenance.tool_version}",
                    "CreationDate": data.provenance.date, "ModDate": data.provenance.date}
        return write_pages(pages, data, metadata, measure)
