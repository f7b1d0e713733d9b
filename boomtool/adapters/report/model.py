"""The report's data: plain frozen dataclasses that the builder fills and the renderers read.

Display strings (tables) are made here once, so the HTML and the PDF show the same figures with
the same rounding. Strings from the spec are kept as they are: each renderer escapes for its
own medium (jinja2 autoescape for HTML, :func:`boomtool.adapters.report.style.plain` for
matplotlib).
"""

from __future__ import annotations

import itertools
import math
import string
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any, Literal

import numpy as np

from boomtool.adapters.io.gate_text import gate_value_text
from boomtool.core.control import SaturationMode
from boomtool.core.fit import CapacityMap, RatioStats
from boomtool.core.gates import GATE_MEANING, GateResult
from boomtool.core.rating import ChartCheck
from boomtool.core.simulate import SATURATION_REPORT_S, CycleResult
from boomtool.core.spec import BoomSpec, ChartPoint, Cycle
from boomtool.core.stroke import StrokeCheck

ReportFormat = Literal["html", "pdf"]
ScheduleSource = Literal["spec", "fitted", "none"]
FORMATS: tuple[str, ...] = ("html", "pdf")
#: The data sheet's figures (keys in :attr:`ReportData.figures`), in the order it shows them.
DATASHEET_FIGURES: tuple[str, ...] = ("datasheet-chart", "datasheet-stability",
                                      "datasheet-pressure")


@dataclass(frozen=True)
class ReportOptions:
    """What to put in a report.

    cycles: cycle names (the spec's or built-in ones); empty: the spec's, else the built-in
    forwarder cycles. mode: velocity saturation. grid: capacity map cells per axis (it also
    sets how many reaches the data sheet's lifted curve has:
    :func:`boomtool.adapters.report.datasheet.curve_reach_count`).
    fit_method: schedule form fitted when the spec has none. dt: simulation step [s].
    now: the report's date (UTC if naive); None: the current time.
    export_summary: the export verification result to show (None: no export made), e.g.
    ``{"passed": True, "max_error_float": 1.4e-6, "tolerance": 1e-5, "files": [...]}``.
    compare: add the strategies compared against the lower bound (:mod:`boomtool.core.compare`;
    it simulates each cycle five times, so it is off by default). scenarios: how much of the
    scenario battery the verdict runs (:data:`boomtool.core.scenario_data.LEVELS`).
    """

    cycles: tuple[str, ...] = ()
    mode: SaturationMode = "exact"
    grid: int = 120
    fit_method: Literal["circles", "table"] = "circles"
    dt: float = 1e-3
    now: datetime | None = None
    export_summary: Mapping[str, Any] | None = None
    compare: bool = False
    scenarios: str = "full"


@dataclass(frozen=True)
class Table:
    """A table of display strings: a title, column headings, rows, an optional note below."""

    title: str
    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    note: str = ""


@dataclass(frozen=True)
class Provenance:
    """Where a report comes from. date is timezone-aware (UTC)."""

    tool_version: str
    spec_file: str
    spec_sha256: str
    date: datetime
    mode: str
    dt_s: float
    grid: int | None
    versions: tuple[tuple[str, str], ...]
    #: True: spec_sha256 is of the spec file's bytes (``sha256sum FILE``), else of its
    #: canonical YAML (a spec not read from a file)
    digest_of_file: bool = False

    @property
    def _digest_how(self) -> str:
        if self.digest_of_file:
            return "of the spec file's bytes: sha256sum FILE gives the same"
        return "of the spec's canonical YAML: it was not read from a file"

    @property
    def date_text(self) -> str:
        return self.date.strftime("%Y-%m-%d %H:%M:%S UTC")

    def table(self) -> Table:
        rows = [("tool", f"boomtool {self.tool_version}"),
                ("spec file", self.spec_file or "(not from a file)"),
                ("spec SHA-256", (f"{self.spec_sha256} ({self._digest_how}; the generated "
                                  f"C, ST and A2L exported from the same file carry the same)")
                 if self.spec_sha256 else "none"),
                ("date", self.date_text),
                ("saturation mode", self.mode),
                ("simulation step", f"{self.dt_s * 1e3:g} ms"),
                ("capacity map", f"{self.grid} × {self.grid} cells" if self.grid else "none")]
        rows += [(f"{name} version", version) for name, version in self.versions]
        return Table("Provenance", ("item", "value"), tuple(rows))


@dataclass(frozen=True)
class WorkspaceView:
    """Grids for workspace plots. r_axis (nr,), z_axis (nz,) [m] and reachable (nr, nz): a fine
    grid one cell larger than the workspace, for its outline. map_r, map_z, reachable_map: the
    grid of the maps (the capacity map's when there is lift data); schedule_d3 (same shape) [m],
    the schedule's d3 clipped to the extension's limits, or None without a schedule. reach: the
    largest reach of the workspace [m] (the outline grid runs a little beyond it)."""

    r_axis: np.ndarray
    z_axis: np.ndarray
    reachable: np.ndarray
    map_r: np.ndarray
    map_z: np.ndarray
    reachable_map: np.ndarray
    schedule_d3: np.ndarray | None
    reach: float = math.nan


@dataclass(frozen=True)
class SegmentRow:
    """One segment of a simulated cycle. Times [s]; lower_bound_s: the least time any
    controller within the joint limits could take (None until that bound is computed)."""

    cycle: str
    label: str
    start: tuple[float, float]
    end: tuple[float, float]
    time_s: float
    ideal_time_s: float
    min_scale: float
    saturated_s: dict[str, float]
    lower_bound_s: float | None = None
    pump_limited_s: float = 0.0

    @property
    def slower_pct(self) -> float:
        return 100.0 * (self.time_s / self.ideal_time_s - 1.0)


def _display(value: object) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, Mapping):
        return ", ".join(f"{k} {_display(v)}" for k, v in value.items()) or "none"
    if isinstance(value, list | tuple):
        return ", ".join(_display(v) for v in value) or "none"
    return str(value)


def _flatten(summary: Mapping[str, object], prefix: str = "") -> list[tuple[str, str]]:
    """(item, text) rows of a nested summary; ``passed`` reads PASSED / FAILED."""
    rows = []
    for key, value in summary.items():
        name = f"{prefix}{key}".replace("_", " ")
        if key == "passed":
            rows.append((name, "PASSED" if value else "FAILED"))
        elif isinstance(value, Mapping) and value:
            rows += _flatten(value, f"{prefix}{key} · ")
        else:
            rows.append((name, _display(value)))
    return rows


#: What each export verification check means, by the start of its name.
CHECK_MEANINGS: tuple[tuple[str, str], ...] = (
    ("lookup d3: C vs numpy", "the compiled C table lookup gives the d3 of the tables' Python "
                              "twin"),
    ("lookup d3_dr", "the same for the gradient table ∂d3/∂r"),
    ("lookup d3_dz", "the same for the gradient table ∂d3/∂z"),
    ("lookup flags", "C and Python flag the same inputs as outside the tables"),
    ("lookup d3: C vs exact", "the C lookup stays within the certified error bound of the "
                              "exact schedule"),
    ("lookup gradient: C vs exact", "its gradient stays within the gradient bound of the exact "
                                    "schedule's"),
    ("NaN input", "bad sensor values: NaN is flagged, infinity clipped to the table"),
    ("control step", "the generated control step commands the joint speeds and tip-speed scale "
                     "of the Python controller"),
    ("sanitizer", "no memory error or undefined behaviour in the lookup (ASan and UBSan build)"),
    ("int16", "the integer lookup stays within its stated error of the float one"),
)


def check_meaning(name: str) -> str:
    """What an export verification check means, from its name ('' if unknown)."""
    return next((text for start, text in CHECK_MEANINGS if name.startswith(start)), "")


#: How each gate's value reads: (format, unit) or "percent".
def _percent(value: float) -> str:
    """A signed percentage to 0.1 %, without a "-0.0 %" for a time a step under the ideal."""
    return f"{0.0 if abs(value) < 0.05 else value:+.1f} %"


def waypoint_letters(cycle: Cycle) -> tuple[str, ...]:
    """A letter per waypoint, the same letter for a point visited again (A, B, C, A)."""
    letters: list[str] = []
    seen: dict[tuple, str] = {}
    alphabet = string.ascii_uppercase
    slews = cycle.slew or (0.0,) * len(cycle.waypoints)
    for point, slew in zip(cycle.waypoints, slews, strict=True):
        key = (round(point[0], 6), round(point[1], 6), round(slew, 6))
        if key not in seen:
            n = len(seen)
            seen[key] = alphabet[n % 26] + (str(n // 26) if n >= 26 else "")
        letters.append(seen[key])
    return tuple(letters)


@dataclass(frozen=True)
class CycleView:
    """A cycle as the report shows it: its definition, its simulation (None with ``error``
    set when it could not be simulated) and the labels of its waypoints and segments."""

    cycle: Cycle
    result: CycleResult | None
    error: str | None = None
    #: the cycle's schedule-free lower bound [s] from the simulator's start, d3 continuous
    #: across the waypoints (boomtool.core.bounds.cycle_schedule_free_bound: the figure compare
    #: and sweep show); None where there is none
    bound_s: float | None = None

    @property
    def name(self) -> str:
        return self.cycle.name

    @property
    def simulated(self) -> CycleResult:
        """The simulation; ValueError for a cycle that was not simulated."""
        if self.result is None:
            raise ValueError(f"cycle {self.name} was not simulated: {self.error}")
        return self.result

    @property
    def three_d(self) -> bool:
        return self.cycle.slew is not None

    @property
    def letters(self) -> tuple[str, ...]:
        return waypoint_letters(self.cycle)

    @property
    def segment_labels(self) -> tuple[str, ...]:
        ls = self.letters
        return tuple(f"{a}→{b}" for a, b in itertools.pairwise(ls))

    def waypoint_marks(self, plan: bool = False) -> list[tuple[str, tuple[float, float]]]:
        """(letter, (r, z)) per distinct waypoint, or (letter, (r, slew [rad])) with plan."""
        out, seen = [], set()
        slews = self.cycle.slew or (0.0,) * len(self.cycle.waypoints)
        for letter, point, slew in zip(self.letters, self.cycle.waypoints, slews, strict=True):
            if letter not in seen:
                seen.add(letter)
                out.append((letter, (point[0], slew) if plan else point))
        return out

    @property
    def plotted_joints(self) -> tuple[str, ...]:
        """The joints shown against time: the slew only when the cycle slews."""
        return ("slew", "boom", "jib", "extension") if self.three_d else ("boom", "jib",
                                                                           "extension")


def sector_text(sector: tuple[float, float] | None) -> str:
    """A chart point's slew sector [rad] for display: ``slew from..to deg``, or ``every slew
    angle`` (None)."""
    if sector is None:
        return "every slew angle"
    return f"slew {math.degrees(sector[0]):g}..{math.degrees(sector[1]):g} deg"


@dataclass(frozen=True)
class ChartCurve:
    """What the crane lifts against reach in one slew sector (:func:`boomtool.core.rating.
    chart_curve`): reach (n,) [m], lifted payload (n,) [kg], the limit that sets each (``reach``
    where a tip height of the band is out of reach); sector (from, to) [rad], None: every slew
    angle."""

    sector: tuple[float, float] | None
    reach: np.ndarray
    lifted: np.ndarray
    limits: tuple[str, ...]


@dataclass(frozen=True)
class StabilityCurve:
    """One chart point's least stability ratio S/T against the slew angle, with its rated
    payload (the worst tip height of the band, the best extension; min over the support
    edges): slew (na,) [rad], ratio (na,) [1] (inf where nothing tips), and the load's plan
    position in the vehicle frame x, y (na,) [m]."""

    point: ChartPoint
    rated: float
    slew: np.ndarray
    ratio: np.ndarray
    x: np.ndarray
    y: np.ndarray


@dataclass(frozen=True)
class StabilityView:
    """The stability diagram's data in the vehicle frame [m]: the support polygon's edges
    (k, 2, 2) counter-clockwise, the supports, the vehicle's centre of mass, the slew axis,
    the margin [1]; per chart point its :class:`StabilityCurve`; ``worst``: the index of the
    point with the least ratio, ``edge``: the support edge it tips about."""

    edges: np.ndarray
    supports: tuple[tuple[float, float], ...]
    vehicle_com: tuple[float, float]
    slew_axis: tuple[float, float]
    margin: float
    curves: tuple[StabilityCurve, ...]
    worst: int
    edge: int


@dataclass(frozen=True)
class PressureTrace:
    """An actuator's load along one simulated cycle, carrying the payload
    :func:`boomtool.core.rating.run_load` uses (``payload`` [kg], ×dynamic factor): t (n,) [s],
    utilisation (3, n) [1] of the boom, jib and extension actuators (1 = at relief), and
    ``inside`` (n,): where the tip is inside the chart's reach and height band (the only part
    the pressure_margin gate judges)."""

    cycle: str
    payload: float
    t: np.ndarray
    utilisation: np.ndarray
    inside: np.ndarray


@dataclass(frozen=True)
class ActuatorScale:
    """How an actuator's utilisation shows: its name, the display unit (``bar`` for a cylinder,
    ``%`` of its limit otherwise) and the factor from utilisation to it (relief [bar], or
    100); the limit line is at ``factor``."""

    name: str
    unit: str
    factor: float


@dataclass(frozen=True)
class DataSheet:
    """The report's data-sheet section (the requirements judged, issue 28). judged: False when
    the spec has no requirements (or no lift data); ``text`` is then the one sentence that says
    so, else the paragraph on the five data-sheet gates and the dynamic factor. The tables:
    the chart points judged and the cylinders' strokes (None without their data); the figures
    are in :attr:`ReportData.figures` (keys ``datasheet-*``)."""

    judged: bool
    text: str
    chart_table: Table | None = None
    stroke_table: Table | None = None
    checks: tuple[ChartCheck, ...] = field(default=(), repr=False, compare=False)
    strokes: tuple[StrokeCheck, ...] = field(default=(), repr=False, compare=False)

    @property
    def tables(self) -> tuple[Table, ...]:
        return tuple(t for t in (self.chart_table, self.stroke_table) if t is not None)


@dataclass(frozen=True)
class ReportFigure:
    """A figure of the report: ``draw(container)`` adds its axes to a matplotlib Figure or
    SubFigure. size_in: (width, height) on screen [in]. paper: the paper's figure numbers."""

    key: str
    title: str
    caption: str
    size_in: tuple[float, float]
    draw: Callable[[object], None] = field(repr=False, compare=False)
    paper: str = ""


@dataclass(frozen=True)
class ReportData:
    """Everything a report shows (computed by :func:`boomtool.app.report.build_report`)."""

    title: str
    spec: BoomSpec
    schedule_source: ScheduleSource
    notes: tuple[str, ...]
    summary_tables: tuple[Table, ...]
    capacity_stats: RatioStats | None
    figures: tuple[ReportFigure, ...]
    cycles: tuple[CycleView, ...]
    segments: tuple[SegmentRow, ...]
    export_summary: Mapping[str, Any] | None
    provenance: Provenance
    comparison_tables: tuple[Table, ...] = ()
    gates: tuple[GateResult, ...] = ()
    warnings: tuple[str, ...] = ()
    headline: tuple[tuple[str, str], ...] = ()
    crane_tables: tuple[Table, ...] = ()
    #: (figure, value, unit) of the headline as numbers, for comparing variants.
    headline_values: tuple[tuple[str, float, str], ...] = ()
    capacity_map: CapacityMap | None = field(default=None, repr=False, compare=False)
    #: The scenario battery per scenario and plant (None: not run), after the verdict.
    scenario_table: Table | None = None
    #: The interactive viewer's payload (:mod:`boomtool.adapters.report.viewer`), None without
    #: a simulated run.
    viewer: dict | None = field(default=None, repr=False, compare=False)
    #: The data-sheet section (None only for data made before it existed, e.g. by hand).
    datasheet: DataSheet | None = None

    @property
    def not_run(self) -> tuple[str, ...]:
        """The gates that did not run (no export made, no battery): the verdict does not cover
        them, and the report says so next to it (``boomtool check`` runs every gate)."""
        return tuple(g.gate for g in self.gates if g.passed is None)

    def verdict_text(self) -> str:
        """PASS / FAIL / no gates, with the gates not run named (a PASS covers only what ran)."""
        text = {True: "PASS", False: "FAIL", None: "no gates"}[self.verdict]
        if self.not_run and self.verdict is not None:
            text += (f" ({len(self.not_run)} gate(s) not run: {', '.join(self.not_run)}; "
                     f"boomtool check runs them)")
        return text

    @property
    def verdict(self) -> bool | None:
        """True when every gate that ran passed, False when one failed, None without gates."""
        if not self.gates:
            return None
        return all(g.passed is not False for g in self.gates)

    def verdict_table(self) -> Table:
        """Every gate: PASS / FAIL / not run, the measured value, the threshold, what it checks
        (the figures of ``boomtool check``)."""
        rows = []
        for g in self.gates:
            result = {True: "PASS", False: "FAIL", None: "not run"}[g.passed]
            rows.append((g.gate, result, gate_value_text(g.gate, g.value),
                         gate_value_text(g.gate, g.threshold, threshold=True),
                         GATE_MEANING.get(g.gate, ""), g.message if g.passed is not True else ""))
        mode = ("" if self.provenance.mode == "exact" else
                f" Simulated with the {self.provenance.mode} saturation rule, not the exact one "
                f"check uses.")
        return Table("Verdict", ("gate", "result", "value", "threshold", "checks", "detail"),
                     tuple(rows), "The gates of `boomtool check` with its default thresholds, "
                     "on the cycles and capacity map of this report. Controller judged: the "
                     "Python model of the control step (`boomtool check` judges the generated "
                     "C step in the loop where a C compiler is found)." + mode)

    def headline_table(self) -> Table:
        return Table("Headline figures", ("figure", "value"), self.headline)

    @property
    def has_lift(self) -> bool:
        return self.spec.lift is not None

    def segment_table(self) -> Table:
        """Segment times against the ideal (path length / speed) and the lower bound."""
        rows = []
        for s in self.segments:
            sat = ", ".join([f"{j} {v:.2f}" for j, v in s.saturated_s.items()
                             if v > SATURATION_REPORT_S]
                            + ([f"pump {s.pump_limited_s:.2f}"]
                               if s.pump_limited_s > SATURATION_REPORT_S else []))
            rows.append((s.cycle, s.label, f"({s.start[0]:.2f}, {s.start[1]:.2f})",
                         f"({s.end[0]:.2f}, {s.end[1]:.2f})", f"{s.time_s:.3f}",
                         f"{s.ideal_time_s:.3f}",
                         "—" if s.lower_bound_s is None else f"{s.lower_bound_s:.3f}",
                         _percent(s.slower_pct), f"{s.min_scale:.3f}", sat or "none"))
        for c in self.cycles:
            if c.result is not None:
                ideal = sum(s.ideal_time_s for s in c.result.segments)
                total_bound = "—" if c.bound_s is None else f"{c.bound_s:.3f}"
                rows.append((c.name, "total", "", "", f"{c.result.time_s:.3f}", f"{ideal:.3f}",
                             total_bound, _percent(100.0 * (c.result.time_s / ideal - 1.0)), "",
                             ""))
        note = ("ideal: path length / commanded tip speed. Lower bound: the least time any "
                "extension trajectory allows within the joint speed limits (and the pump), at "
                "the commanded tip speed (boomtool.core.bounds, schedule-free): per segment "
                "from any extension at its start, per cycle from the simulator's start with "
                "the extension continuous across the waypoints (the figure compare and sweep "
                "give; at least the segments' sum); — where none exists. "
                "At speed limit: seconds each joint (or the shared pump) sets the speed.")
        return Table("Segment times", ("cycle", "segment", "from (r, z) [m]", "to (r, z) [m]",
                                       "time [s]", "ideal [s]", "lower bound [s]", "slower",
                                       "min scale", "at speed limit [s]"), tuple(rows), note)

    def export_table(self) -> Table | None:
        """The export verification as a table: each check, what it means, the worst value
        against its tolerance, pass or fail; then the tables' tolerance. None without an
        export."""
        summary = self.export_summary
        if summary is None:
            return None
        rows = []
        verification = summary.get("verification")
        for c in (verification or {}).get("checks", ()):
            unit = f" {c['unit']}" if c.get("unit") else ""
            rows.append((c["name"], check_meaning(c["name"]),
                         f"{c['worst']:.3g} / {c['tolerance']:.3g}{unit}",
                         "PASS" if c["passed"] else "FAIL"))
        if "error_bound_m" in summary:
            grid = summary.get("grid", {})
            size = (f"{grid['r'][2]} × {grid['z'][2]} nodes, " if "r" in grid else "") + (
                f"{summary.get('table_bytes', '?')} bytes")
            worst = max(summary["error_bound_m"], summary.get("achieved_error_m", 0.0))
            tol = summary.get("tolerance_m", 0.005)
            rows.append(("tables within the export tolerance",
                         f"the d3 tables ({size}) are within the tolerance of the exact "
                         f"schedule everywhere (certified bound, or the achieved error if larger)",
                         f"{worst * 1e3:.2f} / {tol * 1e3:g} mm",
                         "PASS" if summary.get("tolerance_met", worst <= tol) else "FAIL"))
        note = ("worst / tolerance: the largest deviation found and what the check allows. "
                + ("" if verification is not None else "The export was not verified. "))
        return Table("Export verification", ("check", "what it means", "worst / tolerance",
                                             "result"), tuple(rows), note.strip())

    @property
    def export_passed(self) -> bool | None:
        """The verdict: ``passed`` at the top or under ``verification``; None if absent."""
        summary = self.export_summary
        if summary is None:
            return None
        if "passed" in summary:
            return bool(summary["passed"])
        nested = summary.get("verification")
        if isinstance(nested, Mapping) and "passed" in nested:
            return bool(nested["passed"])
        return None


@dataclass(frozen=True)
class WorstScenario:
    """The battery run furthest beyond a motion gate, re-run for its series (the report's
    worst-scenario figure and the viewer): the scenario and plant (their battery objects),
    the gate it is worst on, its row of figures and its series (simulate's columns)."""

    scenario: Any
    plant: Any
    gate: str
    row: Any
    series: np.ndarray


@dataclass(frozen=True)
class ReportInputs:
    """Everything a report shows, computed by the application (:mod:`boomtool.app.report`):
    the report adapter only lays it out. spec: the spec reported on (fitted first when it had
    no schedule; ``title_name`` is the given spec's name); cmap: its capacity map (None without
    lift data); ratio, stats: the schedule's capacity ratio over the map and its statistics;
    views: the cycles with their simulations and schedule-free bounds, ``segment_bounds`` per
    cycle name; evaluation: the gates; worst: the worst scenario run; comparisons: the
    strategy comparison per simulated cycle (``options.compare``)."""

    spec: BoomSpec
    title_name: str
    options: ReportOptions
    source: ScheduleSource
    notes: tuple[str, ...]
    cmap: CapacityMap | None
    ratio: np.ndarray | None
    stats: RatioStats | None
    views: tuple[CycleView, ...]
    segment_bounds: Mapping[str, tuple[float | None, ...]]
    evaluation: Any
    worst: WorstScenario | None
    comparisons: tuple[Any, ...]
    spec_file: str
    digest: str
    digest_of_file: bool
    now: datetime
