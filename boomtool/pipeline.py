"""``boomtool tune``: spec to ECU package in one go (fit, simulate, export with verification,
report), writing everything into one directory.

DIR/tuned.yaml      the spec with the fitted schedule
DIR/c/              the C package (and its A2L), verified back to back
DIR/report.html     the tuning report (and report.pdf)
DIR/results.json    {"fit": <fit --json>, "simulate": <simulate --json>, "export": <summary>}

Everything is built in a staging folder next to DIR and moved into DIR only when complete and
the export verified (:class:`boomtool.io.files.StagedFolder`): a failed, interrupted or killed
run leaves DIR as it was. Only files boomtool wrote there before are replaced (or removed when
this run no longer writes them); any other file in DIR is left alone.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

from boomtool import __version__
from boomtool.cycles import standard_cycles
from boomtool.errors import BoomtoolError
from boomtool.export.package import export_c
from boomtool.fit import fit
from boomtool.io.files import StagedFolder, write_atomic
from boomtool.io.loader import load_spec, save_spec
from boomtool.io.results import fit_to_json, sim_to_json
from boomtool.simulate import simulate

Log = Callable[[str], None]
BUNDLED_SPEC = "paper-forwarder.yaml"


def bundled_spec_path() -> Path:
    """The paper forwarder shipped with boomtool (wheel: boomtool/booms; editable: booms/)."""
    packaged = Path(str(resources.files("boomtool"))) / "booms" / BUNDLED_SPEC
    if packaged.is_file():
        return packaged
    return Path(__file__).resolve().parent.parent / "booms" / BUNDLED_SPEC


@dataclass(frozen=True)
class TuneResult:
    out_dir: Path
    files: tuple[str, ...]
    verified: bool
    results: dict


def tune(spec_path: Path | None, out_dir: Path, method: str = "circles",
         design_speed: float | None = None, grid: int = 200, log: Log = lambda _: None,
         pdf: bool = True) -> TuneResult:
    """Fit, simulate, export (verified) and report; returns what was written (nothing if the
    verification failed: ``verified`` is False and ``files`` empty)."""
    spec_path = Path(spec_path) if spec_path is not None else bundled_spec_path()
    out_dir = Path(out_dir)
    with StagedFolder(out_dir) as stage:
        result = _tune_into(spec_path, stage.path, method, design_speed, grid, log, pdf,
                            shown=out_dir)
        if not result.verified:
            return replace(result, out_dir=out_dir, files=())
        return replace(result, out_dir=out_dir, files=tuple(stage.commit()))


def _tune_into(spec_path: Path, out_dir: Path, method: str, design_speed: float | None,
               grid: int, log: Log, pdf: bool, shown: Path) -> TuneResult:
    """The steps of :func:`tune`, writing into ``out_dir`` (the staging folder); the report
    names the tuned spec at its final place in ``shown``."""
    from boomtool.report import ReportOptions, write_report

    log(f"[1/5] loading {spec_path}")
    spec = load_spec(spec_path)
    if spec.lift is None:
        raise BoomtoolError(f"{spec_path}: lift: is required to tune (the fit needs cylinders "
                            f"or torque curves, the extension force and link masses)")
    log(f"[2/5] fitting the d3 schedule ({method}, {grid}x{grid} capacity map)")
    fitted = fit(spec, method, design_speed, grid=grid)
    tuned = fitted.spec
    tuned_path = out_dir / "tuned.yaml"
    save_spec(tuned, tuned_path, header=f"{spec.name}: tuned by boomtool {__version__} from "
                                        f"{spec_path.name} (schedule fitted: {method})")
    log(f"      capacity ratio mean {fitted.capacity_ratio.mean:.3f}, "
        f"p5 {fitted.capacity_ratio.p5:.3f}")
    log("[3/5] simulating the standard cycles (exact saturation)")
    sim = simulate(tuned, standard_cycles(tuned))
    for cycle in sim.cycles:
        log(f"      {cycle.name}: {cycle.time_s:.3f} s "
            f"(ideal {sum(s.ideal_time_s for s in cycle.segments):.3f} s)")
    log("[4/5] exporting C and verifying it back to back")
    exported = export_c(tuned, out_dir / "c", verify=True, a2l=True, staged=False)
    summary = exported.summary()
    log(f"      verification {'passed' if exported.verification.passed else 'FAILED'}")
    log("[5/5] writing the report")
    options = ReportOptions(export_summary=summary)
    shown_spec = str(shown / "tuned.yaml")
    write_report(tuned_path, out_dir / "report.html", "html", options, spec_name=shown_spec)
    if pdf:
        write_report(tuned_path, out_dir / "report.pdf", "pdf", options, spec_name=shown_spec)
    results = {"fit": fit_to_json(spec.name, method, fitted), "simulate": sim_to_json(sim),
               "export": summary}
    write_atomic(out_dir / "results.json", json.dumps(results, indent=2, allow_nan=False) + "\n")
    return TuneResult(out_dir, (), exported.verification.passed, results)
