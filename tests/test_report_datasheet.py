"""The report's data-sheet section (issue 28): the requirements judged in kilograms, bar and
tonne-metres, its figures' data against the rating core, the HTML section and the PDF pages.

The figures' data are read from the plans' draw partials (what the figures draw), the tables'
strings against :mod:`boomtool.core.rating` computed again here. The truck loader is built on a
coarse map grid (40) without the scenario battery, once per module.
"""

from __future__ import annotations

import dataclasses
import math
import re
from datetime import datetime, timezone

import numpy as np
import pytest

from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.report import ReportOptions
from boomtool.adapters.report.datasheet import (
    build_datasheet,
    chart_curves,
    chart_table,
    curve_reach_count,
)
from boomtool.adapters.report.html import render_html
from boomtool.adapters.report.model import DATASHEET_FIGURES
from boomtool.adapters.report.pdf import _TableBlock, _Text, page_plan
from boomtool.app.report import build_report
from boomtool.core import rating, stability, stroke
from boomtool.core.rating_gates import RATING_GATES
from boomtool.core.spec import ChartPoint

from .conftest import BOOMS

NOW = datetime(2024, 5, 1, 12, 30, tzinfo=timezone.utc)
OPTIONS = ReportOptions(now=NOW, scenarios="none", grid=40)
TRUCK = BOOMS / "truck-loader.yaml"


@pytest.fixture(scope="module")
def truck_spec():
    return load_spec(TRUCK)


@pytest.fixture(scope="module")
def truck_data(truck_spec):
    return build_report(truck_spec, OPTIONS, spec_file=str(TRUCK))


@pytest.fixture(scope="module")
def truck_checks(truck_data):
    return rating.check_chart(truck_data.spec)


@pytest.fixture(scope="module")
def bare_data(truck_spec):
    """The truck loader without its requirements section."""
    return build_report(dataclasses.replace(truck_spec, requirements=None), OPTIONS)


def _figure(data, key: str):
    return next(f for f in data.figures if f.key == key)


def _text_html(data) -> str:
    """The HTML with every figure drawn empty (the page's text and structure only)."""
    blank = tuple(dataclasses.replace(f, draw=lambda fig: None) for f in data.figures)
    return render_html(dataclasses.replace(data, figures=blank))


# ------------------------------------------------------------------ the tables

def test_chart_table_has_a_row_per_chart_point_with_the_checks_figures(truck_data,
                                                                       truck_checks):
    sheet = truck_data.datasheet
    assert sheet is not None and sheet.judged
    table = sheet.chart_table
    assert table is not None
    assert len(truck_checks) == len(truck_data.spec.requirements.load_chart) == 7
    assert len(table.rows) == len(truck_checks)
    col = {name: i for i, name in enumerate(table.columns)}
    for row, check in zip(table.rows, truck_checks, strict=True):
        assert row[col["reach [m]"]] == f"{check.point.reach:g}"
        assert row[col["sector"]] == "every slew angle"
        assert row[col["rated [kg]"]] == f"{check.rated:.0f}"
        assert row[col["lifted [kg]"]] == f"{check.lifted:.0f}"
        assert row[col["lifted / rated"]] == f"{check.ratio:.2f}"
        assert row[col["set by"]] == check.limit
        assert row[col["tip height [m]"]] == f"{check.height:g}"
        assert row[col["least S/T"]] == f"{check.stability_ratio:.2f}"
        tool = truck_data.spec.lift.tool_mass
        assert float(row[col["rated moment [t·m]"]]) == pytest.approx(
            (check.rated + tool) * check.point.reach / 1e3, abs=0.0051)
    # the figures the section keeps are the core's, not a copy that could drift
    assert [c.lifted for c in sheet.checks] == [c.lifted for c in truck_checks]
    assert [c.limit for c in sheet.checks] == [c.limit for c in truck_checks]
    # the truck loader meets its chart: every point lifts at least its rating
    assert all(c.ratio >= 1.0 for c in truck_checks)
    assert "×1.15" in table.note


def test_stroke_table_rows_are_the_stroke_checks(truck_data, truck_checks):
    table = truck_data.datasheet.stroke_table
    strokes = stroke.stroke_checks(truck_data.spec)
    forces = rating.pin_forces(truck_data.spec, truck_checks)
    assert [s.joint for s in strokes] == ["boom", "jib"]
    assert [r[0] for r in table.rows] == [s.joint for s in strokes]
    for row, s in zip(table.rows, strokes, strict=True):
        assert row[1:5] == (f"{s.shortest * 1e3:.0f}", f"{s.longest * 1e3:.0f}",
                            f"{s.stroke_needed * 1e3:.0f}", f"{s.ratio:.2f}")
        assert row[5] == "derived: single-stage, dead length 150 mm"  # no stroke data given
        assert row[6] == f"{s.value:.2f}"
        assert row[7] == f"{forces[s.joint] / 1e3:.1f}"
    # the stroke gate's value is the worst row's figure
    gate = next(g for g in truck_data.gates if g.gate == "stroke")
    assert gate.value == pytest.approx(max(s.value for s in strokes))


def test_given_stroke_data_show_in_the_table(truck_spec):
    from boomtool.core.spec import CylindersSpec, CylinderStroke

    req = dataclasses.replace(truck_spec.requirements, load_chart=(), cylinders=CylindersSpec(
        {"boom": CylinderStroke(stroke=0.4, closed_length=1.25)}))
    sheet, figs = build_datasheet(dataclasses.replace(truck_spec, requirements=req), (), (), 40)
    rows = {r[0]: r for r in sheet.stroke_table.rows}
    assert rows["boom"][5] == "stroke 400 mm, closed 1250 mm"
    # closed 1250 mm ≤ the shortest 1290 mm; 1644 mm longest / (1250 + 400) mm
    assert rows["boom"][6] == f"{max(1.25 / 1.2905, 1.6438 / 1.65):.2f}"
    assert rows["jib"][5].startswith("derived")
    assert rows["boom"][7] == "—"  # no chart: no pin force with a rated load
    assert sheet.judged and sheet.chart_table is None and figs == ()
    assert sheet.text.endswith("The requirements hold no load chart, so nothing is drawn "
                               "against one and no pressure or stability is shown.")


# ------------------------------------------------------------------ the figures' data

def test_lifted_curve_passes_through_the_chart_points(truck_data, truck_checks):
    curves = _figure(truck_data, "datasheet-chart").draw.keywords["curves"]
    assert len(curves) == 1 and curves[0].sector is None  # no point has a sector
    curve = curves[0]
    reaches = rating.default_reaches(truck_data.spec, curve_reach_count(OPTIONS.grid))
    assert set(np.round(reaches, 9)) | {c.point.reach for c in truck_checks} == set(
        np.round(curve.reach, 9))
    assert np.all(np.diff(curve.reach) > 0)
    for check in truck_checks:
        k = int(np.flatnonzero(curve.reach == check.point.reach)[0])
        assert curve.lifted[k] == check.lifted and curve.limits[k] == check.limit
    # a reach of the spread: what chart_curve gives there on its own
    k = len(reaches) // 2
    lifted, limits = rating.chart_curve(truck_data.spec, reaches[k:k + 1], None)
    j = int(np.argmin(np.abs(curve.reach - reaches[k])))
    assert curve.lifted[j] == pytest.approx(lifted[0]) and curve.limits[j] == limits[0]
    # beyond the workspace nothing is lifted: the limit there is the reach
    assert curve.limits[-1] == "reach" and curve.lifted[-1] == 0.0


def test_a_curve_per_slew_sector(truck_spec):
    over_the_bed = (-math.pi / 2, math.pi / 2)
    chart = (ChartPoint(4.0, payload=2000.0, sector=over_the_bed), ChartPoint(4.0, 1800.0),
             ChartPoint(6.0, 1500.0, sector=over_the_bed))
    spec = dataclasses.replace(truck_spec, requirements=dataclasses.replace(
        truck_spec.requirements, load_chart=chart))
    checks = rating.check_chart(spec)
    curves = chart_curves(spec, checks, np.array([3.0, 5.0]))
    assert [c.sector for c in curves] == [over_the_bed, None]  # the chart's order
    assert list(curves[0].reach) == [3.0, 4.0, 5.0, 6.0] and list(curves[1].reach) == [3.0,
                                                                                       4.0, 5.0]
    assert curves[0].lifted[1] == checks[0].lifted and curves[1].lifted[1] == checks[1].lifted
    rows = chart_table(spec, checks).rows
    assert [r[1] for r in rows] == ["slew -90..90 deg", "every slew angle", "slew -90..90 deg"]


def test_stability_view_matches_the_checks(truck_data, truck_checks):
    view = _figure(truck_data, "datasheet-stability").draw.keywords["view"]
    stab = truck_data.spec.requirements.stability
    assert len(view.curves) == len(truck_checks)
    for curve, check in zip(view.curves, truck_checks, strict=True):
        # the least over the slew angles is the check's ratio, on the same grid
        assert float(np.min(curve.ratio)) == pytest.approx(check.stability_ratio, rel=1e-12)
        assert curve.rated == check.rated
        # the load on its circle about the slew axis (the truck loader has no lateral offset)
        radius = np.hypot(curve.x - stab.slew_axis[0], curve.y - stab.slew_axis[1])
        assert np.allclose(radius, check.point.reach)
    worst = min(range(len(truck_checks)), key=lambda i: truck_checks[i].stability_ratio)
    assert view.worst == worst
    assert view.edge == truck_checks[worst].stability_where[2]
    # the slew angle of the least ratio is where the check found it
    curve = view.curves[worst]
    assert curve.slew[int(np.argmin(curve.ratio))] == pytest.approx(
        truck_checks[worst].stability_where[1])
    assert np.array_equal(view.edges, stability.support_edges(stab))
    gate = next(g for g in truck_data.gates if g.gate == "stability")
    assert gate.value == pytest.approx(float(np.min(curve.ratio)))


def test_pressures_carry_run_loads_payload_and_peak(truck_data):
    plan = _figure(truck_data, "datasheet-pressure")
    traces, scales = plan.draw.keywords["traces"], plan.draw.keywords["scales"]
    spec = truck_data.spec
    assert [s.name for s in scales] == ["boom cylinder", "jib cylinder",
                                        "extension (holding force)"]
    assert [s.factor for s in scales] == [300.0, 300.0, 100.0]  # 300 bar relief
    runs = {v.name: v.result for v in truck_data.cycles if v.result is not None}
    assert [t.cycle for t in traces] == list(runs)
    worst = -math.inf
    for trace in traces:
        s = runs[trace.cycle].series
        r, z = s[:, 11], s[:, 12]
        inside = rating.chart_envelope(spec, r, z)
        assert np.array_equal(trace.inside, inside)
        # the smallest rated payload over the reaches the cycle visits inside the band
        assert trace.payload == float(np.min(rating.rated_along(spec, r[inside])))
        load = rating.run_load(spec, s[:, 0], s[:, 2:6], r, z)
        assert load.payload == trace.payload
        peak = np.where(trace.inside, trace.utilisation, -np.inf)
        assert float(peak.max()) == pytest.approx(load.use, rel=1e-12)
        assert np.unravel_index(int(np.argmax(peak)), peak.shape) == (load.joint, load.row)
        worst = max(worst, load.use)
    gate = next(g for g in truck_data.gates if g.gate == "pressure_margin")
    assert gate.value == pytest.approx(1.0 - worst)


def test_datasheet_figures_draw(truck_data):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from boomtool.adapters.report.style import report_style

    with report_style():
        for key in DATASHEET_FIGURES:
            plan = _figure(truck_data, key)
            fig = Figure(figsize=plan.size_in, layout="constrained")
            FigureCanvasAgg(fig)
            plan.draw(fig)
            texts = [t.get_text() for ax in fig.axes for t in ax.texts]
            if key == "datasheet-pressure":
                traces = plan.draw.keywords["traces"]
                boom = traces[0].utilisation[0] * 300.0
                peak = float(np.max(np.where(traces[0].inside, boom, -np.inf)))
                assert f"{peak:.0f} bar" in texts
                relief = [line for line in fig.axes[0].get_lines()
                          if list(line.get_ydata()) == [300.0, 300.0]]
                assert relief  # the relief line
            if key == "datasheet-stability":
                labels = [t.get_text() for ax in fig.axes if ax.get_legend() is not None
                          for t in ax.get_legend().get_texts()]
                assert "margin 1.25" in labels
            fig.canvas.draw()


# ------------------------------------------------------------------ the HTML and the PDF

def test_html_has_the_datasheet_section(truck_data):
    html = _text_html(truck_data)
    assert '<section id="datasheet">\n<h2>Data sheet</h2>' in html
    assert '<a href="#datasheet">Data sheet</a>' in html
    assert html.index('id="verdict"') < html.index('id="datasheet"') < html.index('id="summary"')
    section = html[html.index('id="datasheet"'):html.index('id="summary"')]
    for key in DATASHEET_FIGURES:
        assert f'id="fig-{key}"' in section
    assert "Rated load chart judged" in section and "Cylinder strokes" in section
    assert "dynamic factor φ = 1.15" in section
    for gate in RATING_GATES:
        assert gate in section


def test_pdf_plan_has_the_datasheet_pages_after_the_verdict(truck_data):
    plan = page_plan(truck_data)
    keys = [getattr(p, "key", None) for p in plan]
    first = keys.index(DATASHEET_FIGURES[0])
    assert keys[first:first + 3] == list(DATASHEET_FIGURES)  # its figures together
    text = plan[first - 1]  # its text page right before them
    assert isinstance(text, list)
    titles = [b.table.title for b in text if isinstance(b, _TableBlock)]
    assert titles == ["Rated load chart judged", "Cylinder strokes"]
    assert isinstance(text[0], _Text) and text[0].lines == ["Data sheet"]
    # the verdict first, the summary and the other figures after
    assert "Verdict" in [b.table.title for b in plan[0] if isinstance(b, _TableBlock)]
    assert keys.index("workspace") > first + 2
    assert sum(k in DATASHEET_FIGURES for k in keys) == 3


# ------------------------------------------------------------------ without requirements

def test_a_spec_without_requirements_says_so_in_one_sentence(bare_data):
    sheet = bare_data.datasheet
    assert sheet is not None and not sheet.judged
    assert sheet.text.startswith("The spec has no requirements section, so nothing of its "
                                 "data sheet")
    assert len(re.findall(r"[.;!?](\s|$)", sheet.text)) == 2  # one sentence (and a ";")
    assert sheet.text.endswith(".") and sheet.chart_table is None
    # the stroke gate still runs on the cylinders, so the section keeps its table
    assert [r[0] for r in sheet.stroke_table.rows] == ["boom", "jib"]
    assert not {f.key for f in bare_data.figures} & set(DATASHEET_FIGURES)
    gates = {g.gate: g for g in bare_data.gates}
    assert gates["rated_load"].passed is None and gates["stability"].passed is None
    assert gates["stroke"].passed is True
    html = _text_html(bare_data)
    section = html[html.index('id="datasheet"'):html.index('id="summary"')]
    assert "<h2>Data sheet</h2>" in section and sheet.text.replace("'", "&#39;") in section
    # the PDF closes the verdict with it rather than giving it a page of its own
    plan = page_plan(bare_data)
    verdict_pages = plan[:next(i for i, p in enumerate(plan)
                               if any(isinstance(b, _TableBlock) and b.table.title == "Boom"
                                      for b in p))]
    lines = [" ".join(b.lines) for page in verdict_pages for b in page if isinstance(b, _Text)]
    assert "Data sheet" in lines and " ".join(sheet.text.split()) in lines


def test_not_judged_sentences(truck_spec):
    no_lift = dataclasses.replace(truck_spec, lift=None)
    sheet, figs = build_datasheet(no_lift, (), (), 40)
    assert not sheet.judged and figs == () and sheet.tables == ()
    assert sheet.text == ("The spec has a requirements section but no lift data, so nothing "
                          "of the data sheet could be judged.")
    neither = dataclasses.replace(no_lift, requirements=None)
    assert build_datasheet(neither, (), (), 40)[0].text == (
        "The spec has no requirements section, so nothing of the data sheet was judged.")


def test_curve_reach_count():
    assert curve_reach_count(120) == 20  # the report's default grid
    assert curve_reach_count(40) == 12 and curve_reach_count(20) == 12
    assert curve_reach_count(1000) == 40
