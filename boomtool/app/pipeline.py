"""``boomtool tune``: spec to ECU package in one go (fit, simulate, export with verification,
report), writing everything into one directory.

DIR/tuned.yaml      the spec with the fitted schedule
DIR/c/              the C package (and its A2L), verified back to back
DIR/report.html     the tuning report (and report.pdf)
DIR/results.json    {"fit": <fit --json>, "simulate": <simulate --json>, "export": <summary>,
                    "schedules": the fitted and the spec's own schedule on the cycles, which
                    was kept and why, "verdict": {"passed", "failed_gates"} of the report's
                    gates (those of ``boomtool check`` at its default thresholds)}

When the spec has a schedule, both are simulated on the spec's cycles and the faster kept: a
fit never silently replaces a faster schedule with a slower one (``strict``: fail instead).

Everything is built in a staging folder next to DIR and moved into DIR only when complete and
the export verified (:class:`boomtool.adapters.io.files.StagedFolder`): a failed, interrupted or
killed run leaves DIR as it was. Only files boomtool wrote there before are replaced (or removed
when this run no longer writes them); any other file in DIR is left alone.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

import numpy as np

from boomtool.adapters.export.options import ExportOptions
from boomtool.adapters.export.package import export_c
from boomtool.adapters.io.files import StagedFolder, write_atomic
from boomtool.adapters.io.loader import load_spec, save_spec
from boomtool.adapters.io.results import fit_to_json, sim_to_json
from boomtool.core.cycles import standard_cycles
from boomtool.core.errors import BoomtoolError, TuneError
from boomtool.core.fit import (
    CapacityMap,
    RatioStats,
    default_design_speed,
    fit,
    ratio_stats,
    schedule_capacity_ratio,
)
from boomtool.core.schedule import make_schedule
from boomtool.core.simulate import CycleResult, SimResult, simulate_cycle
from boomtool.core.spec import BoomSpec
from boomtool.core.version import __version__

Log = Callable[[str], None]
BUNDLED_SPEC = "paper-forwarder.yaml"


def bundled_spec_path() -> Path:
    """The paper forwarder shipped with boomtool (wheel: boomtool/booms; editable: booms/)."""
    packaged = Path(str(resources.files("boomtool"))) / "booms" / BUNDLED_SPEC
    if packaged.is_file():
        return packaged
    return Path(__file__).resolve().parents[2] / "booms" / BUNDLED_SPEC


@dataclass(frozen=True)
class TuneResult:
    out_dir: Path
    files: tuple[str, ...]
    verified: bool
    results: dict


#: --design-speed default: the fastest cycle speed of the spec.
AUTO = "auto"


@dataclass(frozen=True)
class ScheduleRun:
    """A schedule simulated on the spec's standard cycles: the spec carrying it, the cycle
    results by name, their total time [s] and the capacity ratio over the map."""

    label: str
    spec: BoomSpec
    cycles: dict[str, CycleResult]
    capacity: RatioStats

    @property
    def total_s(self) -> float:
        return sum(c.time_s for c in self.cycles.values())

    def to_json(self) -> dict:
        return {"cycles_s": {n: round(c.time_s, 6) for n, c in self.cycles.items()},
                "total_s": round(self.total_s, 6),
                "capacity_ratio": {"mean": round(self.capacity.mean, 6),
                                   "p5": round(self.capacity.p5, 6)}}


def _run_schedule(label: str, spec: BoomSpec, cmap: CapacityMap) -> ScheduleRun:
    assert spec.schedule is not None  # the spec's own or the fitted one
    schedule = make_schedule(spec.schedule)
    ratios = schedule_capacity_ratio(spec, cmap, schedule)
    return ScheduleRun(label, spec, {c.name: simulate_cycle(spec, c, schedule=schedule)
                                     for c in standard_cycles(spec)},
                       ratio_stats(ratios[np.isfinite(ratios)]))


def choose_schedule(own: ScheduleRun | None, fitted: ScheduleRun) -> tuple[ScheduleRun, str]:
    """The better of the spec's own schedule and the fitted one on the spec's cycles: the
    fitted unless it is slower in total (then the spec's, which the fit must not silently
    replace). Returns the choice and a sentence saying why."""
    if own is None:
        return fitted, "the spec had no schedule: the fitted one is used"
    diff = fitted.total_s - own.total_s
    if diff > 0:
        return own, (f"the fitted schedule is slower on the spec's cycles ({fitted.total_s:.3f} "
                     f"s vs {own.total_s:.3f} s, +{diff:.3f} s): the spec's own schedule is "
                     f"kept")
    return fitted, (f"the fitted schedule is as fast or faster on the spec's cycles "
                    f"({fitted.total_s:.3f} s vs {own.total_s:.3f} s) and holds capacity ratio "
                    f"mean {fitted.capacity.mean:.3f} (the spec's own {own.capacity.mean:.3f}): "
                    f"it replaces the spec's")


def _render_reports(data, out_dir: Path, pdf: bool) -> None:
    """report.html, and report.pdf rendered at the same time in a second process (the two
    renderers share nothing but the data, and drawing the figures is most of the time)."""
    from boomtool.adapters.report import render

    if not pdf:
        write_atomic(out_dir / "report.html", render(data, "html"))
        return
    with ProcessPoolExecutor(max_workers=1) as pool:
        future = pool.submit(render, data, "pdf")
        write_atomic(out_dir / "report.html", render(data, "html"))
        write_atomic(out_dir / "report.pdf", future.result())


def tune(spec_path: Path | None, out_dir: Path, method: str = "circles",
         design_speed: float | str | None = AUTO, grid: int = 200, log: Log = lambda _: None,
         pdf: bool = True, strict: bool = False) -> TuneResult:
    """Fit, simulate (the fitted and the spec's own schedule, keeping the better), export
    (verified) and report; returns what was written (nothing if the verification failed:
    ``verified`` is False and ``files`` empty).

    design_speed: tip speed [m/s] the schedule must suit, None for no bound, ``AUTO`` (default)
    for the spec's fastest cycle. strict: raise :class:`TuneError` rather than keep the spec's
    schedule when the fitted one is slower on the cycles."""
    spec_path = Path(spec_path) if spec_path is not None else bundled_spec_path()
    out_dir = Path(out_dir)
    with StagedFolder(out_dir) as stage:
        result = _tune_into(spec_path, stage.path, method, design_speed, grid, log, pdf,
                            strict, shown=out_dir)
        if not result.verified:
            return replace(result, out_dir=out_dir, files=())
        return replace(result, out_dir=out_dir, files=tuple(stage.commit()))


def _tune_into(spec_path: Path, out_dir: Path, method: str, design_speed: float | str | None,
               grid: int, log: Log, pdf: bool, strict: bool, shown: Path) -> TuneResult:
    """The steps of :func:`tune`, writing into ``out_dir`` (the staging folder); the report
    names the tuned spec at its final place in ``shown``."""
    from boomtool.adapters.report import ReportOptions
    from boomtool.adapters.report.make import report_date
    from boomtool.app.report import build_report

    log(f"[1/5] loading {spec_path}")
    spec = load_spec(spec_path)
    if spec.lift is None:
        raise BoomtoolError(f"{spec_path}: lift: is required to tune (the fit needs cylinders "
                            f"or torque curves, the extension force and link masses)")
    if design_speed == AUTO:
        design_speed = default_design_speed(spec)
    assert not isinstance(design_speed, str)  # AUTO is the only text
    speed_text = "none" if design_speed is None else f"{design_speed:g} m/s"
    log(f"[2/5] fitting the d3 schedule ({method}, {grid}x{grid} capacity map, design speed "
        f"{speed_text})")
    fitted = fit(spec, method, design_speed, grid=grid)
    log(f"      capacity ratio mean {fitted.capacity_ratio.mean:.3f}, "
        f"p5 {fitted.capacity_ratio.p5:.3f}")
    log("[3/5] simulating the standard cycles (exact saturation)")
    new = _run_schedule("fitted", fitted.spec, fitted.map)
    own = _run_schedule("spec", spec, fitted.map) if spec.schedule is not None else None
    for run in (own, new):
        if run is not None:
            times = ", ".join(f"{n} {c.time_s:.3f} s" for n, c in run.cycles.items())
            log(f"      {run.label + ' schedule:':<17} {times}; capacity ratio mean "
                f"{run.capacity.mean:.3f}, p5 {run.capacity.p5:.3f}")
    chosen, why = choose_schedule(own, new)
    if strict and chosen is not new and own is not None:  # (own is the chosen one)
        raise TuneError(f"{spec_path}: the fitted schedule (design speed {speed_text}) is "
                        f"slower on the spec's cycles than the spec's own ({new.total_s:.3f} s "
                        f"vs {own.total_s:.3f} s); --strict does not replace a faster schedule "
                        f"with a slower one. Fit for the cycles' speed (--design-speed) or keep "
                        f"the spec's schedule", fitted_s=new.total_s, own_s=own.total_s)
    log(f"      {why}")
    tuned = chosen.spec
    tuned_path = out_dir / "tuned.yaml"
    origin = (f"schedule fitted: {method}, design speed {speed_text}" if chosen is new
              else "the spec's own schedule kept: the fitted one was slower on its cycles")
    save_spec(tuned, tuned_path, header=f"{spec.name}: tuned by boomtool {__version__} from "
                                        f"{spec_path.name} ({origin})")
    log("[4/5] exporting C and verifying it back to back")
    exported = export_c(tuned, out_dir / "c", ExportOptions(
        verify=True, a2l=True, spec_bytes=tuned_path.read_bytes(), spec_file="tuned.yaml"),
        staged=False)
    summary = exported.summary()
    verified = exported.verification is not None and exported.verification.passed
    log(f"      verification {'passed' if verified else 'FAILED'}")
    log("[5/5] writing the report")
    options = ReportOptions(export_summary=summary, now=report_date(None), grid=grid)
    data = build_report(tuned, options, spec_file=str(shown / "tuned.yaml"),
                        spec_bytes=tuned_path.read_bytes(), cmap=fitted.map,
                        simulations=chosen.cycles, notes=(why,))
    _render_reports(data, out_dir, pdf)
    failed = [g.gate for g in data.gates if g.passed is False]
    verdict = {True: "PASS", False: "FAIL", None: "no gates"}[data.verdict]
    log(f"      verdict (the gates of `boomtool check`, default thresholds): {verdict}"
        + (f"; failed: {', '.join(failed)}" if failed else f" ({len(data.gates)} gates)"))
    sim = SimResult(spec.name, "exact", 1e-3, tuple(chosen.cycles.values()))
    results = {"fit": fit_to_json(spec.name, method, fitted), "simulate": sim_to_json(sim),
               "export": summary,
               "schedules": {"design_speed_m_per_s": design_speed,
                             "fitted": new.to_json(),
                             "spec": own.to_json() if own is not None else None,
                             "kept": "fitted" if chosen is new else "spec", "why": why},
               "verdict": {"passed": data.verdict, "failed_gates": failed}}
    write_atomic(out_dir / "results.json", json.dumps(results, indent=2, allow_nan=False) + "\n")
    return TuneResult(out_dir, (), verified, results)
