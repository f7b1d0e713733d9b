"""Tuning reports: the data, the HTML in real headless Chromium, the PDF through pdftoppm.

Chromium (Debian package ``chromium``) and pdftoppm (``poppler-utils``) are required: CI
installs them, and a missing one FAILS these tests with the install command (never a skip).
Chromium is driven through the DevTools protocol over ``--remote-debugging-pipe`` (JSON
messages separated by NUL bytes on file descriptors 3 and 4), with the standard library only.
Set ``BOOMTOOL_REPORT_SHOTS=<dir>`` to keep the screenshots and rendered pages for a look.
"""

from __future__ import annotations

import base64
import contextlib
import copy
import dataclasses
import hashlib
import json
import math
import os
import re
import select
import shutil
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from boomtool.adapters.io.mapping import spec_from_mapping
from boomtool.adapters.report import (
    ReportError,
    ReportOptions,
    format_for_path,
    render,
)
from boomtool.adapters.report.html import render_html, template_dir
from boomtool.adapters.report.pdf import page_plan, render_pdf
from boomtool.app.cli import cli
from boomtool.app.report import build_report
from boomtool.core.errors import SimulationError

from .conftest import BOOMS, PAPER, require_tool

NOW = datetime(2024, 5, 1, 12, 30, tzinfo=timezone.utc)
EVIL = "<script>alert(1)</script>"
SHOTS = os.environ.get("BOOMTOOL_REPORT_SHOTS")


def _tool(name: str, package: str) -> str:
    return require_tool(name, package)


def _spec(mapping: dict, source: str = "<test>"):
    return spec_from_mapping(mapping, source)


@pytest.fixture(scope="module")
def paper_mapping_module() -> dict:
    return yaml.safe_load(PAPER.read_text())


@pytest.fixture(scope="module")
def paper_data(paper_mapping_module):
    options = ReportOptions(now=NOW, scenarios="none")
    return build_report(_spec(paper_mapping_module, str(PAPER)), options,
                        spec_file=str(PAPER), spec_bytes=PAPER.read_bytes())


@pytest.fixture(scope="module")
def paper_html(paper_data) -> str:
    return render_html(paper_data)


@pytest.fixture(scope="module")
def paper_pdf(paper_data) -> bytes:
    return render_pdf(paper_data)


@pytest.fixture(scope="module")
def evil_data(paper_mapping_module):
    mapping = copy.deepcopy(paper_mapping_module)
    mapping["metadata"]["name"] = EVIL
    mapping["metadata"]["notes"] = 'a & b "quoted" <b>bold</b> $x$'
    mapping["cycles"][0]["name"] = "<img src=x onerror=alert(2)>"
    return build_report(_spec(mapping), ReportOptions(now=NOW, scenarios="none"))


def _text_html(data) -> str:
    """``data``'s HTML with every figure drawn empty, for tests of the page's text: titles,
    captions and names go through the template as in a real report, without drawing the
    figures again (paper_html draws them; the evil spec's are drawn by the all-pages PDF test)."""
    blank = tuple(dataclasses.replace(f, draw=lambda fig: None) for f in data.figures)
    return render_html(dataclasses.replace(data, figures=blank))


@pytest.fixture(scope="module")
def evil_html(evil_data) -> str:
    return _text_html(evil_data)


# ------------------------------------------------------------------ the data

def test_report_data_of_the_paper_boom(paper_data):
    d = paper_data
    assert d.schedule_source == "spec"
    assert d.notes == ()
    assert [f.key for f in d.figures] == ["workspace", "profile", "capacity", "cycle-0-path",
                                          "cycle-0-joints", "load-chart", "limiting",
                                          "path-capacity", "datasheet-chart",
                                          "datasheet-stability", "datasheet-pressure"]
    assert [s.label for s in d.segments] == ["A→B", "B→C", "C→A"]
    # the paper's table, exact saturation (see docs/control.md): 4.000 / 4.000 / 5.655 s
    assert [round(s.time_s, 3) for s in d.segments] == [4.0, 4.0, 5.655]
    # the schedule-free lower bound: nothing saturates so badly that length / speed is lost
    assert [round(s.lower_bound_s, 3) for s in d.segments] == [4.0, 4.0, 5.657]
    # one hash: of the spec file's bytes (sha256sum), the one the C exported from it carries
    from boomtool.adapters.export.c_code import ExportOptions, spec_digest

    assert d.provenance.spec_sha256 == hashlib.sha256(PAPER.read_bytes()).hexdigest()
    assert d.provenance.digest_of_file
    assert d.provenance.spec_sha256 == spec_digest(_spec(yaml.safe_load(PAPER.read_text())),
                                                   ExportOptions(spec_bytes=PAPER.read_bytes())
                                                   .spec_bytes)
    assert d.provenance.date == NOW
    assert d.capacity_stats is not None and 0.5 < d.capacity_stats.mean <= 1.0
    table = d.segment_table()
    assert "lower bound [s]" in table.columns
    column = table.columns.index("lower bound [s]")
    assert table.rows[0][column] == "4.000"
    assert table.rows[3][column] == "13.657"  # the cycle's total
    assert "schedule-free" in table.note


def test_paper_mode_gives_the_paper_time(paper_mapping_module):
    d = build_report(_spec(paper_mapping_module), ReportOptions(now=NOW, scenarios="none",
                                                                mode="paper"))
    assert round(d.segments[-1].time_s, 2) == 5.77
    assert d.provenance.mode == "paper"


@pytest.mark.slow  # renders every figure of a whole report (~4 s)
def test_unfitted_spec_is_fitted_first_and_says_so(paper_mapping_module):
    mapping = copy.deepcopy(paper_mapping_module)
    del mapping["schedule"]
    d = build_report(_spec(mapping), ReportOptions(now=NOW, scenarios="none"))
    assert d.schedule_source == "fitted"
    assert d.spec.schedule is not None
    assert any("fitted first" in n for n in d.notes)
    assert {"workspace", "profile", "capacity"} <= {f.key for f in d.figures}
    assert len(d.segments) == 3
    assert "fitted first" in _text_html(d)


@pytest.mark.slow  # renders every figure of a whole report (~4 s)
def test_spec_without_lift_data_skips_the_capacity_maps(paper_mapping_module):
    mapping = copy.deepcopy(paper_mapping_module)
    del mapping["lift"]
    d = build_report(_spec(mapping), ReportOptions(now=NOW, scenarios="none"))
    assert d.capacity_stats is None
    assert "capacity" not in {f.key for f in d.figures}
    assert any("no lift data" in n for n in d.notes)
    assert len(d.segments) == 3  # the spec's own schedule still runs
    html = render_html(d)
    assert "No capacity maps: the spec has no lift data" in html
    assert render_pdf(d).startswith(b"%PDF")


def test_spec_without_lift_or_schedule_still_reports():
    from boomtool.adapters.io.loader import load_spec

    spec = load_spec(BOOMS / "truck-loader.urdf")
    d = build_report(spec, ReportOptions(now=NOW, scenarios="none"))
    assert d.schedule_source == "none"
    assert [f.key for f in d.figures] == ["workspace"]
    assert d.segments == ()
    assert all(c.result is None for c in d.cycles)
    assert any("neither a d3 schedule nor lift data" in n for n in d.notes)
    assert "No segment was simulated." in render_html(d)
    plan = page_plan(d)
    # the verdict (two pages: the motion gates made the list longer), two text pages and
    # the workspace
    assert len(plan) == 5 and plan[-1].key == "workspace"
    assert d.verdict is False and {g.gate for g in d.gates if g.passed is False} >= {
        "capacity_mean", "cycles", "export"}


def test_cycle_selection_and_unknown_cycle(paper_mapping_module):
    spec = _spec(paper_mapping_module)
    d = build_report(spec, ReportOptions(now=NOW, scenarios="none", cycles=("forwarder-near",)))
    assert [c.name for c in d.cycles] == ["forwarder-near"]
    assert d.cycles[0].three_d
    assert d.cycles[0].plotted_joints[0] == "slew"
    with pytest.raises(SimulationError, match="no cycle named 'nosuch'"):
        build_report(spec, ReportOptions(now=NOW, scenarios="none", cycles=("nosuch",)))


@pytest.mark.parametrize("options,match", [
    (ReportOptions(mode="fast"), "saturation mode"),  # type: ignore[arg-type]
    (ReportOptions(grid=5), "grid"),
    (ReportOptions(dt=0.0), "time step"),
])
def test_bad_options_raise_report_errors(paper_mapping_module, options, match):
    with pytest.raises(ReportError, match=match):
        build_report(_spec(paper_mapping_module), options)


SUMMARY = {
    "files": ["paper_forwarder.c"], "grid": {"r": [0.0, 0.155, 55], "z": [-5.055, 0.152, 99]},
    "table_bytes": 65340, "error_bound_m": 0.00738, "achieved_error_m": 0.00587,
    "tolerance_met": False, "spec_sha256": "0" * 64,
    "verification": {"passed": True, "compiler": "cc", "checks": [
        {"name": "lookup d3: C vs numpy float32 twin", "worst": 2.3e-9, "tolerance": 1e-5,
         "unit": "rel", "points": 10014, "passed": True},
        {"name": "sanitizer build (ASan+UBSan): lookup checks", "worst": 0.0, "tolerance": 0.0,
         "unit": "excess", "points": 10014, "passed": True}]}}


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_export_verification_is_a_table_of_checks(paper_mapping_module, paper_html):
    assert "no export made" in paper_html
    d = build_report(_spec(paper_mapping_module),
                     ReportOptions(now=NOW, scenarios="none",
                                   cycles=("paper-abc",), export_summary=SUMMARY))
    table = d.export_table()
    assert table.columns == ("check", "what it means", "worst / tolerance", "result")
    assert table.rows[0] == ("lookup d3: C vs numpy float32 twin",
                             "the compiled C table lookup gives the d3 of the tables' Python "
                             "twin", "2.3e-09 / 1e-05 rel", "PASS")
    assert table.rows[1][1].startswith("no memory error or undefined behaviour")
    assert table.rows[2][0] == "tables within the export tolerance"
    assert table.rows[2][2:] == ("7.38 / 5 mm", "FAIL")  # the run-on dump said "no" here
    html = _text_html(d)
    assert "no export made" not in html
    assert "back-to-back verification passed" in html and "tables NOT within tolerance" in html
    # the export's gates in the verdict, with the figures of check
    gates = {g.gate: g for g in d.gates}
    assert gates["export"].passed is True
    assert gates["export_tolerance"].passed is False and gates["export_tolerance"].value == 7.38
    assert d.verdict is False
    # an export made from another spec is a warning
    assert any("The export was made from another spec" in w for w in d.warnings)
    failed = {**SUMMARY, "verification": {**SUMMARY["verification"], "passed": False}}
    failed["verification"]["checks"] = [{**SUMMARY["verification"]["checks"][0],
                                         "passed": False, "worst": 1.0}]
    d = build_report(_spec(paper_mapping_module),
                     ReportOptions(now=NOW, scenarios="none",
                                   cycles=("paper-abc",), export_summary=failed))
    assert d.export_passed is False and "verification failed" in _text_html(d)
    assert d.export_table().rows[0][3] == "FAIL"


def test_verdict_is_the_data_of_check(paper_data):
    from boomtool.core import gates as core_gates

    assert [g.gate for g in paper_data.gates] == list(core_gates.GATES[1:])
    same = core_gates.evaluate_spec(_spec(yaml.safe_load(PAPER.read_text())), scenarios="none")
    assert paper_data.gates == same.gates  # values, thresholds, verdicts, messages
    table = paper_data.verdict_table()
    rows = {r[0]: r for r in table.rows}
    assert rows["singularity"][1:4] == ("PASS", "0.264 (15.3 deg)", "≥ 0.150 (8.6 deg)")
    assert rows["d3_lag"][1:4] == ("PASS", "0.348 m", "≤ 0.500 m")
    assert rows["export"][1] == "not run" and rows["export"][5] == "not run: no export made"
    # the paper's boom has no acceleration limits: a crane ECU must ramp, so it fails
    assert rows["accel_limits"][1] == "FAIL"
    assert paper_data.verdict is False
    headline = dict(paper_data.headline)
    assert headline["largest reach"] == "8.34 m"
    assert headline["cycle paper-abc at 1 m/s"] == ("13.655 s (ideal 13.657 s, lower bound "
                                                    "13.657 s)")
    assert headline["gross lifting moment (payload and tool × reach)"].endswith("z = 0.33 m)")


def test_crane_terms(paper_data):
    from boomtool.adapters.report.figures import load_chart_heights
    from boomtool.core.fit import lifting_moment

    (util,) = paper_data.crane_tables
    assert util.title == "Speed and pump utilisation on paper-abc"
    rows = {r[0]: r for r in util.rows}
    assert set(rows) == {"slew", "boom", "jib", "extension"}  # no hydraulics: no pump row
    assert rows["slew"][1] == "0%" and rows["extension"][1] == "100%"  # it saturates
    assert rows["extension"][4] == "—"
    # the gross lifting moment is (payload + tool) x reach at the best cell of the map
    from boomtool.adapters.io.loader import load_spec
    from boomtool.core.fit import capacity_map

    spec = load_spec(PAPER)
    cmap = capacity_map(spec, 40, 40)
    moment, payload, r, _ = lifting_moment(spec, cmap)
    assert moment == pytest.approx((payload + 180.0) * r / 1000.0)
    cap = (np.where(cmap.scored, cmap.optimal_capacity, 0) + 180.0) * cmap.r_axis[:, None]
    assert moment == pytest.approx(cap.max() / 1000.0)
    heights = load_chart_heights(cmap)
    assert 3 <= len(heights) <= 5 and heights == sorted(heights)


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_pump_utilisation_on_the_truck_loader():
    from boomtool.adapters.io.loader import load_spec

    d = build_report(load_spec(BOOMS / "truck-loader.yaml"),
                     ReportOptions(now=NOW, scenarios="none", grid=40))
    (util,) = d.crane_tables
    pump = util.rows[-1]
    assert pump[0] == "pump (all joints)" and pump[3].endswith("pump-limited")
    assert pump[4].endswith("100% peak")  # it runs at the pump's flow when pump-limited
    assert "60 L/min" in util.note


@pytest.mark.slow  # a whole harvester report (~3 s)
def test_reach_label_is_the_workspace_reach():
    # the plan view labelled the padded plot grid's edge (11.22 m) as the largest reach
    from boomtool.adapters.io.loader import load_spec
    from boomtool.core.kinematics import workspace_envelope

    spec = load_spec(BOOMS / "harvester-long-reach.yaml")
    d = build_report(spec, ReportOptions(now=NOW, scenarios="none", grid=40))
    env = workspace_envelope(spec.geometry, spec.joints)
    assert dict(d.headline)["largest reach"] == "10.84 m" == f"{env.r_max:.2f} m"
    from matplotlib.figure import Figure

    plan = next(f for f in d.figures if f.key == "cycle-0-path")
    fig = Figure(figsize=plan.size_in)
    plan.draw(fig)
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() is not None
              for t in ax.get_legend().get_texts()]
    assert "largest reach 10.84 m" in labels


def test_pdf_notes_are_wrapped_to_the_page(paper_data):
    from boomtool.adapters.report.pdf import CONTENT_W, SMALL_SIZE, _Measure, _TableBlock

    measure = _Measure()
    blocks = [b for page in page_plan(paper_data) if isinstance(page, list) for b in page]
    noted = [b for b in blocks if isinstance(b, _TableBlock) and b.table.note]
    assert any(b.table.title == "Segment times" for b in noted)
    for block in noted:
        assert block.note_lines and " ".join(block.note_lines) == " ".join(
            block.table.note.split())
        assert all(measure.width(line, SMALL_SIZE) <= CONTENT_W for line in block.note_lines)
    segment = next(b for b in noted if b.table.title == "Segment times")
    assert len(segment.note_lines) >= 2  # it ran off the page on one line


def test_templates_are_found():
    assert (template_dir() / "report.html.j2").is_file()


# ------------------------------------------------------------------ the HTML

def test_html_is_self_contained(paper_html, paper_data):
    assert paper_html.startswith("<!DOCTYPE html>")
    assert not re.search(r"https?:", paper_html)
    assert not re.search(r"""\b(src|href)=(?!["']?(data:|#))""", paper_html)
    # the only scripts: the viewer's data (JSON, not run) and its code, allowed by its hash
    assert paper_html.count("<script") == 2 and paper_html.count('class="bt-data"') == 1
    assert paper_html.count('<img src="data:image/png;base64,') == len(paper_data.figures)
    assert "default-src 'none'" in paper_html  # the CSP that blocks any fetch or other script
    assert "script-src &#39;sha256-" in paper_html
    assert "@media print" in paper_html


def test_spec_strings_are_escaped_in_html(evil_html):
    html = evil_html
    assert EVIL not in html
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "<b>bold</b>" not in html and "&lt;b&gt;bold&lt;/b&gt;" in html
    assert "<img src=x" not in html
    assert html.count("<script") == 2  # the viewer's own two; none from the spec's strings


@pytest.mark.parametrize("figures", [pytest.param(False, id="text-pages"),
                                     pytest.param(True, id="all-pages", marks=pytest.mark.slow)])
def test_spec_strings_in_pdf_are_plain_text(evil_data, figures):
    # the fast lane renders the text pages (notes, names, footers); the slow lane every page
    data = evil_data if figures else dataclasses.replace(evil_data, figures=())
    assert render_pdf(data).startswith(b"%PDF")  # "$x$" is not parsed as mathtext


# ------------------------------------------------------------------ the PDF

@pytest.mark.slow  # the whole paper PDF (~4.5 s) and poppler; fast lane: the text pages
def test_pdf_renders_with_the_expected_pages(paper_data, paper_pdf, tmp_path):
    pdftoppm = _tool("pdftoppm", "poppler-utils")
    path = tmp_path / "report.pdf"
    path.write_bytes(paper_pdf)
    subprocess.run([pdftoppm, "-r", "40", "-png", str(path), str(tmp_path / "page")],
                   check=True, capture_output=True, timeout=120)
    pages = sorted(tmp_path.glob("page-*.png"))
    # the verdict (one or two pages, by how long the gate list is), the data sheet's text
    # page, 2 text pages (summary; segment times, export, provenance) and 11 figures (3 of
    # them the data sheet's): every page planned is rendered
    plan = page_plan(paper_data)
    assert sum(not isinstance(page, list) for page in plan) == 11
    assert 15 <= len(plan) <= 16 and len(pages) == len(plan)
    first = subprocess.run([_tool("pdftotext", "poppler-utils"), "-f", "1", "-l", "1",
                            str(path), "-"], capture_output=True, text=True, check=True).stdout
    # the paper's boom has no acceleration limits: accel_limits fails it
    assert paper_data.verdict is False and "Verdict: FAIL" in first and "Headline figures" in first
    for gate in ("capacity_path", "d3_lag", "end_stop_speed", "singularity", "pump_limited",
                 "accel_limits"):
        assert gate in first
    for page in pages:
        assert page.stat().st_size > 1000
        assert page.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    if SHOTS:
        Path(SHOTS).mkdir(parents=True, exist_ok=True)
        for page in pages:
            shutil.copy(page, Path(SHOTS) / f"pdf-{page.name}")




# ------------------------------------------------------------------ headless Chromium

class Chromium:
    """Headless Chromium driven by the DevTools protocol over a pipe (fds 3 and 4)."""

    def __init__(self, profile: Path):
        exe = _tool("chromium", "chromium")
        to_chrome_r, self._to_chrome = os.pipe()
        self._from_chrome, from_chrome_w = os.pipe()

        def fds() -> None:  # in the child: its fd 3 reads commands, fd 4 writes replies
            a, b = os.dup(to_chrome_r), os.dup(from_chrome_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.proc = subprocess.Popen(
            [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", "--hide-scrollbars", "--remote-debugging-pipe",
             f"--user-data-dir={profile}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            preexec_fn=fds, close_fds=False)
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self._buffer = b""
        self._next_id = 0
        self.events: list[dict] = []
        self.session: str | None = None

    def _read(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._from_chrome], [], [], left)[0]:
                raise TimeoutError("no answer from chromium")
            chunk = os.read(self._from_chrome, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed the pipe")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def send(self, method: str, params: dict | None = None, timeout: float = 60.0,
             browser: bool = False) -> dict:
        self._next_id += 1
        msg = {"id": self._next_id, "method": method, "params": params or {}}
        if self.session and not browser:
            msg["sessionId"] = self.session
        os.write(self._to_chrome, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self._read(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]
            self.events.append(reply)

    def wait_for(self, method: str, timeout: float = 60.0) -> dict:
        deadline = time.monotonic() + timeout
        for i, event in enumerate(self.events):
            if event.get("method") == method:
                return self.events.pop(i)
        while True:
            event = self._read(deadline)
            if event.get("method") == method:
                return event
            self.events.append(event)

    def open(self, url: str) -> None:
        target = self.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = self.send("Target.attachToTarget",
                                 {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.send(f"{domain}.enable")
        self.send("Emulation.setDeviceMetricsOverride",
                  {"width": 1280, "height": 2400, "deviceScaleFactor": 1, "mobile": False})
        self.send("Page.navigate", {"url": url})
        self.wait_for("Page.loadEventFired")

    def evaluate(self, expression: str):
        result = self.send("Runtime.evaluate", {"expression": expression,
                                                "returnByValue": True, "awaitPromise": True})
        if "exceptionDetails" in result:
            raise RuntimeError(f"page script failed: {result['exceptionDetails']}")
        return result["result"]["value"]

    def problems(self) -> list[str]:
        """Console errors, uncaught exceptions, dialogs, and requests other than file:/data:."""
        out = []
        for e in self.events:
            method, params = e.get("method"), e.get("params", {})
            if method == "Runtime.exceptionThrown":
                out.append(f"exception: {params['exceptionDetails'].get('text')}")
            elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error",
                                                                                 "assert"):
                out.append(f"console.{params['type']}: {params.get('args')}")
            elif method == "Log.entryAdded" and params["entry"]["level"] == "error":
                out.append(f"log: {params['entry'].get('text')} {params['entry'].get('url')}")
            elif method == "Page.javascriptDialogOpening":
                out.append(f"dialog: {params.get('message')}")
            elif method == "Network.requestWillBeSent":
                url = params["request"]["url"]
                if not url.startswith(("file:", "data:")):
                    out.append(f"request: {url}")
        return out

    def close(self) -> None:
        with contextlib.suppress(RuntimeError, TimeoutError, OSError):
            self.send("Browser.close", browser=True, timeout=10)
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._to_chrome)
        os.close(self._from_chrome)


@pytest.fixture
def chromium(tmp_path):
    browser = Chromium(tmp_path / "profile")
    yield browser
    browser.close()


IMAGES_JS = """Promise.all(Array.from(document.images).map(img => img.decode().then(
    () => [img.naturalWidth, img.naturalHeight, img.getBoundingClientRect().width],
    () => [0, 0, 0])))"""


@pytest.mark.slow  # a browser (CPU outside the test's own); fast lane: the HTML checks above
def test_html_in_headless_chromium(paper_html, paper_data, tmp_path, chromium):
    page = tmp_path / "report.html"
    page.write_text(paper_html, encoding="utf-8")
    chromium.open(page.as_uri())
    images = chromium.evaluate(IMAGES_JS)
    assert len(images) == len(paper_data.figures)
    for width, height, shown in images:
        assert width > 0 and height > 0 and shown > 0
    assert chromium.evaluate("document.title") == "Tuning report: paper-forwarder"
    # fine on a laptop screen: nothing wider than the 1280 px window
    assert chromium.evaluate("document.documentElement.scrollWidth") <= 1280
    shot = base64.b64decode(chromium.send("Page.captureScreenshot", {"format": "png"})["data"])
    assert shot[:8] == b"\x89PNG\r\n\x1a\n" and len(shot) > 20_000
    # and when printed: every figure fits the page width
    chromium.send("Emulation.setEmulatedMedia", {"media": "print"})
    fits = chromium.evaluate("Array.from(document.images).every(i => "
                             "i.getBoundingClientRect().right <= "
                             "document.documentElement.clientWidth + 1)")
    assert fits
    printed = base64.b64decode(chromium.send("Page.printToPDF", {"paperWidth": 8.27,
                                                                  "paperHeight": 11.69})["data"])
    assert printed.startswith(b"%PDF")
    assert chromium.problems() == []
    if SHOTS:
        Path(SHOTS).mkdir(parents=True, exist_ok=True)
        (Path(SHOTS) / "html.png").write_bytes(shot)
        (Path(SHOTS) / "html-printed.pdf").write_bytes(printed)


@pytest.mark.slow  # a browser; fast lane: test_spec_strings_are_escaped_in_html
def test_escaped_name_shows_as_text_in_chromium(evil_data, evil_html, tmp_path, chromium):
    page = tmp_path / "evil.html"
    page.write_text(evil_html, encoding="utf-8")
    chromium.open(page.as_uri())
    assert chromium.evaluate("document.querySelector('h1').textContent") == (
        f"Tuning report: {EVIL}")
    # the viewer's two scripts only (data and code), both inside its section
    assert chromium.evaluate("document.scripts.length") == 2
    assert chromium.evaluate("Array.from(document.scripts).every(s => "
                             "s.closest('.bt-viewer') !== null)")
    assert chromium.evaluate("document.images.length") == len(evil_data.figures)
    assert chromium.problems() == []


# ------------------------------------------------------------------ the command

@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


def _check_cli_reports(runs: list[tuple[int, str]], html: Path, pdf: Path) -> None:
    """The two `boomtool report` runs of :func:`_cli_report_args` (exit code, output) and
    their files."""
    (code, output), (pdf_code, pdf_output) = runs
    assert code == 0, output
    assert f"wrote {html}" in output
    assert "2024-05-01 12:30:00 UTC" in html.read_text(encoding="utf-8")
    assert pdf_code == 0, pdf_output
    assert pdf.read_bytes().startswith(b"%PDF")


def _cli_report_args(tmp_path: Path) -> tuple[list[list[str]], Path, Path]:
    """The paper boom's HTML report (one cycle) and its PDF (the defaults), by CLI."""
    html, pdf = tmp_path / "out" / "report.html", tmp_path / "report.bin"
    return ([["report", str(PAPER), "-o", str(html), "--cycle", "paper-abc"],
             ["report", str(PAPER), "-o", str(pdf), "--format", "pdf"]], html, pdf)


def test_cli_report_pdf_of_a_boom_without_a_schedule(runner, tmp_path, monkeypatch):
    """`boomtool report --format pdf` of the URDF boom (no schedule: 4 pages) into a file
    without the extension; the paper boom's reports by the CLI are made by
    test_cli_report_in_a_fresh_interpreter_never_loads_pyplot."""
    monkeypatch.setenv("SOURCE_DATE_EPOCH", str(int(NOW.timestamp())))
    pdf = tmp_path / "out" / "report.bin"
    result = runner.invoke(cli, ["report", str(BOOMS / "truck-loader.urdf"), "-o", str(pdf),
                                 "--format", "pdf"])
    assert result.exit_code == 0, result.output
    assert f"wrote {pdf}" in result.output
    data = pdf.read_bytes()
    assert data.startswith(b"%PDF") and b"%%EOF" in data[-32:]  # a whole file


#: Runs `boomtool report` (CliRunner) for each argument list in argv[1] (JSON) and prints the
#: exit codes and outputs, and whether matplotlib.pyplot was ever imported, as JSON.
_FRESH_REPORT = """import json, sys
from click.testing import CliRunner
from boomtool.app.cli import cli
runs = [(r.exit_code, r.output) for r in (CliRunner().invoke(cli, a)
                                          for a in json.loads(sys.argv[1]))]
print(json.dumps({"runs": runs, "pyplot": "matplotlib.pyplot" in sys.modules}))
"""


@pytest.mark.slow  # two whole reports of the paper boom (HTML, PDF) in a new interpreter
def test_cli_report_in_a_fresh_interpreter_never_loads_pyplot(tmp_path, paper_mapping_module):
    """The paper boom's HTML and PDF reports by the CLI, in an interpreter that imported
    nothing else: the files are written, the report modules never load pyplot (only the
    object-oriented Figure API, which keeps no global state between reports), and the PDF is
    byte for byte this process's render of the same report (deterministic for a fixed date,
    across processes)."""
    commands, html, pdf = _cli_report_args(tmp_path)
    env = {**os.environ, "SOURCE_DATE_EPOCH": str(int(NOW.timestamp()))}
    done = subprocess.run([sys.executable, "-c", _FRESH_REPORT, json.dumps(commands)],
                          capture_output=True, text=True, check=True, env=env)
    answer = json.loads(done.stdout)
    _check_cli_reports([tuple(r) for r in answer["runs"]], html, pdf)
    assert answer["pyplot"] is False
    # the defaults: the full scenario battery (paper_data leaves it out, for speed)
    paper_pdf = render_pdf(build_report(_spec(paper_mapping_module, str(PAPER)),
                                        ReportOptions(now=NOW), spec_file=str(PAPER),
                                        spec_bytes=PAPER.read_bytes()))
    assert pdf.read_bytes() == paper_pdf
    assert b"D:20240501123000Z" in paper_pdf  # CreationDate from the provenance


def test_cli_report_errors(runner, tmp_path):
    result = runner.invoke(cli, ["report", str(PAPER), "-o", str(tmp_path / "r.txt")])
    assert result.exit_code == 2
    assert "unknown extension" in result.output
    result = runner.invoke(cli, ["report", str(PAPER), "-o", str(tmp_path / "r.html"),
                                 "--cycle", "nosuch"])
    assert result.exit_code == 2  # a usage error
    assert "no cycle named 'nosuch'" in result.output and "Traceback" not in result.output
    result = runner.invoke(cli, ["report", str(tmp_path / "missing.yaml"), "-o",
                                 str(tmp_path / "r.html")])
    assert result.exit_code == 1 and "file not found" in result.output
    assert not (tmp_path / "r.html").exists()


def test_format_for_path():
    assert format_for_path("a/b.HTML") == "html"
    assert format_for_path("r.htm") == "html"
    assert format_for_path("r.pdf") == "pdf"
    assert format_for_path("r.docx") is None
    with pytest.raises(ReportError, match="unknown report format"):
        render(None, "docx")  # type: ignore[arg-type]


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_variant_against_variant(runner, tmp_path):
    # B: the paper boom with a stronger extension holding force and a slower jib
    text = PAPER.read_text().replace("name: paper-forwarder", "name: paper-b").replace(
        "extension_force_n: 16000", "extension_force_n: 24000").replace(
        "speed_rad_per_s: 1.23", "speed_rad_per_s: 0.9")
    b = tmp_path / "b.yaml"
    b.write_text(text)
    for fmt in ("html", "pdf"):
        out = tmp_path / f"cmp.{fmt}"
        result = runner.invoke(cli, ["report", str(PAPER), str(b), "-o", str(out)])
        assert result.exit_code == 0, result.output
        assert out.stat().st_size > 10_000
    html = (tmp_path / "cmp.html").read_text()
    assert "Variant comparison: paper-b against paper-forwarder" in html
    assert html.count('<img src="data:image/png;base64,') == 3
    assert not re.search(r"https?:", html)
    # the viewer with both cranes: B's drawn dashed over A's on the runs both have
    assert html.count("<script") == 2 and "script-src &#39;sha256-" in html
    data = json.loads(re.search(r'<script type="application/json" class="bt-data">(.*?)'
                                r'</script>', html, flags=re.S).group(1))
    assert data["ghost_name"] == "paper-b" and data["runs"][0]["ghost"]["name"] == "paper-b"
    from boomtool.adapters.report.comparison import build_comparison
    from boomtool.app.report import report_data

    options = ReportOptions(now=NOW, scenarios="none", grid=40)
    cmp = build_comparison(report_data(PAPER, options), report_data(b, options))
    headline, gates = cmp.tables
    rows = {r[0]: r for r in headline.rows}
    assert rows["largest reach"][3] == "+0.000 m"  # same geometry
    a_time, b_time = (float(rows["cycle paper-abc time"][k].split()[0]) for k in (1, 2))
    assert b_time > a_time  # the slower jib costs time
    assert rows["cycle paper-abc time"][3] == f"{b_time - a_time:+.3f} s"
    assert float(rows["largest payload"][3].split()[0]) > 0  # the stronger extension lifts more
    assert [r[0] for r in gates.rows] == [g.gate for g in cmp.a.gates]
    result = runner.invoke(cli, ["report", str(PAPER), str(b), str(b), "-o",
                                 str(tmp_path / "x.html")])
    assert result.exit_code == 2 and "give one spec, or two" in result.output


def test_cycle_figure_shows_accelerations_with_their_limits():
    """Issue 11: the acceleration plots next to the speed plots, with the spec's limit."""
    from matplotlib.figure import Figure

    from boomtool.adapters.io.loader import load_spec
    from boomtool.adapters.report import ReportOptions
    from boomtool.app.report import build_report

    spec = load_spec(BOOMS / "paper-forwarder-accel.yaml")
    data = build_report(spec, ReportOptions(now=NOW, scenarios="none"))
    plan = next(f for f in data.figures if f.key == "cycle-0-joints")
    fig = Figure(figsize=plan.size_in)
    plan.draw(fig)
    titles = [ax.get_title(loc="left").strip() for ax in fig.axes]
    assert "Joint accelerations" in titles
    jib_limit = math.degrees(spec.joints["jib"].accel_max)
    accel_axes = [ax for ax in fig.axes if ax.get_ylabel().startswith("accel.")]
    assert len(accel_axes) == 4  # one per joint
    levels = {round(abs(line.get_ydata()[0]), 6) for ax in accel_axes for line in ax.lines
              if len(line.get_ydata()) == 2}
    assert round(jib_limit, 6) in levels


def test_the_verdict_names_the_gates_it_did_not_run(paper_data, paper_html):
    """Issue 31: the report showed 3 failures where check showed 4 (the export gates read "not
    run" without a word next to the verdict); now the gates not run are named beside it."""
    assert set(paper_data.not_run) >= {"export", "export_tolerance", "table_error"}
    text = paper_data.verdict_text()
    assert text.startswith("FAIL (") and "export_tolerance" in text and "boomtool check" in text
    assert "gate(s) not run: " in paper_html and "export_tolerance" in paper_html
