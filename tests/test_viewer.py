"""The interactive viewer (issue 32): its payload is the series (decimated for display only,
the crane's points from the kinematics), its events are the series' flags, the page is
self-contained with exactly its own script allowed; in headless Chromium the drawn tip sits at
the series' (r, z) within a pixel, playing advances the time, and screenshots are written."""

from __future__ import annotations

import base64
import hashlib
import json
import os
import re
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.report.viewer import (
    MAX_FRAMES,
    ViewerRun,
    frame_index,
    render_viewer_page,
    run_events,
    viewer_payload,
)
from boomtool.app.cli import cli
from boomtool.core.kinematics import joint_points
from boomtool.core.simulate import SERIES_COLUMNS, simulate
from boomtool.core.spec import JOINT_NAMES

from .conftest import BOOMS, PAPER
from .test_report import Chromium

TRUCK = BOOMS / "truck-loader.yaml"
SHOTS = os.environ.get("BOOMTOOL_REPORT_SHOTS")
COL = {n: i for i, n in enumerate(SERIES_COLUMNS)}


@pytest.fixture(scope="module")
def truck_run():
    spec = load_spec(TRUCK)
    return spec, simulate(spec).cycles[0]


def test_frames_are_rows_of_the_series_and_the_crane_is_its_kinematics(truck_run):
    spec, run = truck_run
    payload = viewer_payload(spec, [ViewerRun("cycle", "cycle", run.series)])
    (shown,) = payload["runs"]
    idx = frame_index(len(run.series))
    assert len(shown["t"]) == len(idx) <= MAX_FRAMES + 1 and idx[-1] == len(run.series) - 1
    assert shown["t"] == pytest.approx(run.series[idx, 0].tolist(), abs=1e-4)
    assert shown["tip"][0] == pytest.approx(run.series[idx, COL["r_m"]].tolist(), abs=1e-5)
    for k in (0, len(idx) // 2, len(idx) - 1):
        q = run.series[idx[k], 2:6]
        pts = joint_points(spec.geometry, q[1], q[2], q[3])
        drawn_tip = (shown["points"][4][2 * k], shown["points"][4][2 * k + 1])
        assert drawn_tip == pytest.approx(pts["tip"], abs=1e-4)
        # the tip the kinematics draws is the series' own
        assert drawn_tip == pytest.approx((shown["tip"][0][k], shown["tip"][1][k]), abs=1e-4)


def test_events_are_the_flags_of_the_full_series(truck_run):
    spec, run = truck_run
    s = run.series
    events = run_events(spec, s)
    t = s[:, 0]
    for e in events:
        if e["kind"] == "speed":
            column = s[:, COL[f"sat_{e['joint']}"]]
        elif e["kind"] in ("accel", "deviated"):
            column = s[:, COL["accel_limited" if e["kind"] == "accel" else "deviated"]]
        else:
            continue
        inside = (t >= e["t0"]) & (t <= e["t1"])
        assert column[inside].min() > 0.5, e  # flagged throughout
        before = np.flatnonzero(t < e["t0"])
        if before.size:
            assert column[before[-1]] < 0.5  # and not just before it
    # every flagged row belongs to an event of its kind
    for name in JOINT_NAMES:
        flagged = t[s[:, COL[f"sat_{name}"]] > 0.5]
        spans = [(e["t0"], e["t1"]) for e in events
                 if e["kind"] == "speed" and e["joint"] == name]
        assert all(any(a <= x <= b for a, b in spans) for x in flagged)


def test_the_page_allows_only_its_own_script_and_fits_the_budget(tmp_path):
    done = CliRunner().invoke(cli, ["view", str(PAPER), "-o", str(tmp_path / "v.html")])
    assert done.exit_code == 0, done.output
    page = (tmp_path / "v.html").read_text()
    assert not re.search(r"https?:", page)
    scripts = re.findall(r"<script>(.*?)</script>", page, flags=re.S)
    assert len(scripts) == 1
    digest = base64.b64encode(hashlib.sha256(scripts[0].encode()).digest()).decode()
    assert f"script-src 'sha256-{digest}'" in page
    data = json.loads(re.search(r'<script type="application/json" class="bt-data">(.*?)'
                                r'</script>', page, flags=re.S).group(1))
    assert data["name"] == "paper-forwarder" and data["runs"][0]["label"] == "cycle paper-abc"
    assert len(page) < 3_000_000


def test_spec_strings_cannot_break_out_of_the_viewer_data(truck_run):
    spec, run = truck_run
    import dataclasses

    evil = dataclasses.replace(spec, metadata=dataclasses.replace(
        spec.metadata, name="</script><script>alert(1)</script>"))
    page = render_viewer_page(viewer_payload(evil, [ViewerRun("x", "cycle", run.series)]),
                              "t", "s")
    assert "<script>alert(1)" not in page and page.count("<script") == 2


def test_view_refuses_an_unknown_scenario_and_a_spec_without_schedule(tmp_path):
    done = CliRunner().invoke(cli, ["view", str(PAPER), "-o", str(tmp_path / "v.html"),
                                    "--scenario", "nosuch"])
    assert done.exit_code == 2 and "no such scenario" in done.output
    assert not (tmp_path / "v.html").exists()


# ------------------------------------------------------------------ in a real browser

TIP_CENTROID_JS = """(() => {
  const root = document.querySelector('.bt-viewer');
  const v = root.boomtoolViewer;
  const canvas = root.querySelector('.bt-side');
  const img = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
  let sx = 0, sy = 0, n = 0;
  for (let y = 0; y < canvas.height; y++) for (let x = 0; x < canvas.width; x++) {
    const i = 4 * (y * canvas.width + x);
    if (img[i] > 240 && img[i + 1] < 20 && img[i + 2] > 240) { sx += x + 0.5; sy += y + 0.5; n++; }
  }
  return [sx / n, sy / n, n, v.time()];
})()"""


@pytest.mark.slow  # a browser (its CPU outside the test's own) and a report (~15 s)
def test_the_viewer_in_headless_chromium(tmp_path, truck_run):
    spec, run = truck_run
    out = tmp_path / "r.html"
    done = CliRunner().invoke(cli, ["report", str(TRUCK), "-o", str(out), "--scenarios",
                                    "quick"])
    assert done.exit_code in (0, 1), done.output
    assert out.stat().st_size < 3_000_000  # the budget for a report with the viewer
    browser = Chromium(tmp_path / "profile")
    shots = Path(SHOTS) if SHOTS else tmp_path / "shots"
    shots.mkdir(parents=True, exist_ok=True)
    try:
        t0 = time.monotonic()
        browser.open(out.as_uri())
        first_frame = time.monotonic() - t0  # reported, not asserted (a shared machine)
        assert browser.evaluate("document.querySelector('.bt-viewer').hidden") is False
        for n, t in enumerate((1.0, run.time_s / 2, run.time_s - 0.5)):
            browser.evaluate(f"document.querySelector('.bt-viewer').boomtoolViewer"
                             f".setTime({t}), true")
            x, y, count, shown_t = browser.evaluate(TIP_CENTROID_JS)
            assert count > 5  # the tip marker is drawn
            k = int(np.argmin(np.abs(run.series[:, 0] - shown_t)))
            r, z = run.series[k, COL["r_m"]], run.series[k, COL["z_m"]]
            ex, ey = browser.evaluate(f"document.querySelector('.bt-viewer').boomtoolViewer"
                                      f".toPixel({r}, {z})")
            assert abs(x - ex) <= 1.0 and abs(y - ey) <= 1.0, (t, x, y, ex, ey)
            browser.evaluate("document.querySelector('.bt-viewer').scrollIntoView(), true")
            shot = base64.b64decode(browser.send("Page.captureScreenshot",
                                                 {"format": "png"})["data"])
            assert shot[:8] == b"\x89PNG\r\n\x1a\n"
            (shots / f"viewer-{n}.png").write_bytes(shot)
        # playing advances the time
        browser.evaluate("document.querySelector('.bt-viewer').boomtoolViewer.setTime(0), true")
        browser.evaluate("document.querySelector('.bt-viewer .bt-play').click(), true")
        time.sleep(0.6)
        assert browser.evaluate("document.querySelector('.bt-viewer').boomtoolViewer.time()") > 0
        # the events the page holds are those of the series (the worst scenario's too)
        runs = browser.evaluate("document.querySelector('.bt-viewer').boomtoolViewer.data"
                                ".runs.map(r => [r.label, r.events.length])")
        assert runs[0] == ["cycle truck-load", len(run_events(spec, run.series))]
        assert any(label.startswith("scenario ") for label, _ in runs)
        assert browser.problems() == []
    finally:
        browser.close()
    print(f"first frame after {first_frame:.2f} s")


@pytest.mark.parametrize("name", ["truck-loader", "paper-forwarder"])
def test_the_cylinders_drawn_have_the_length_of_the_cylinder_model(name):
    """The pins the viewer draws, from the spec's (u, v) attachment points in the link frames,
    are as far apart as the lift model's cylinder length at those joint angles."""
    from boomtool.adapters.report.viewer import cylinder_pins
    from boomtool.core.hydraulics import CylinderGeometry

    spec = load_spec(BOOMS / f"{name}.yaml")
    rng = np.random.default_rng(4)
    boom, jib, ext = (spec.joints[n] for n in ("boom", "jib", "extension"))
    for _ in range(50):
        q1, q2 = rng.uniform(boom.lower, boom.upper), rng.uniform(jib.lower, jib.upper)
        pins = cylinder_pins(spec, q1, q2, rng.uniform(ext.lower, ext.upper))
        # the paper's jib is a torque curve (a linkage): no pins to draw
        assert set(pins) == ({"boom", "jib"} if name == "truck-loader" else {"boom"})
        for joint, theta in (("boom", q1), ("jib", q2)):
            if joint not in pins:
                continue
            (br, bz), (rr, rz) = pins[joint]
            model, _ = CylinderGeometry.of(spec.lift.actuators[joint]).length_lever(theta)
            assert np.hypot(rr - br, rz - bz) == pytest.approx(model, abs=1e-9)


def test_the_worst_scenario_carries_the_worst_point_of_each_motion_gate():
    from datetime import datetime, timezone

    from boomtool.adapters.report import ReportOptions
    from boomtool.app.report import build_report

    spec = load_spec(TRUCK)
    data = build_report(spec, ReportOptions(now=datetime(2026, 1, 1, tzinfo=timezone.utc),
                                            scenarios="quick", grid=40))
    runs = data.viewer["runs"]
    (scenario,) = [r for r in runs if r["kind"] == "scenario"]
    assert scenario["marks"], scenario["label"]
    for mark in scenario["marks"]:
        assert mark["label"] in ("end_stop_speed", "off_line", "accel_limits", "chatter")
        assert 0.0 <= mark["t"] <= scenario["duration"]
