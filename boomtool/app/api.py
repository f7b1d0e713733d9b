"""boomtool's public Python API: what the commands do, for scripts, notebooks and your own CI.

Import it from the package root (``import boomtool``; the names load on first use). The
examples run as doctests in the test suite (from the repository's root, for its ``booms/``).

Spec to verdict in a few lines:

    >>> import boomtool
    >>> spec = boomtool.load_spec("booms/truck-loader.yaml")
    >>> [round(c.lifted) >= round(c.rated) for c in boomtool.rate(spec)]
    [True, True, True, True, True, True, True]
    >>> run = boomtool.simulate(spec).cycles[0]
    >>> run.name, round(run.time_s, 1)
    ('truck-load', 19.9)

Every error a user can cause is a :class:`BoomtoolError` (a spec's every problem listed, with
the file, the field, the value and the rule); the command line turns them into exit codes.
SI units throughout (m, rad, s, N, N·m, Pa, kg).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from boomtool.core.errors import BoomtoolError
from boomtool.core.fit import FitResult
from boomtool.core.gate_result import GateResult
from boomtool.core.gates import Evaluation, VariantResult, evaluate_spec
from boomtool.core.rating import ChartCheck, check_chart
from boomtool.core.simulate import CycleResult, SimResult
from boomtool.core.spec import BoomSpec

__all__ = ["BoomSpec", "BoomtoolError", "ChartCheck", "CycleResult", "Evaluation", "FitResult",
           "GateResult", "SimResult", "VariantResult", "check", "evaluate", "export", "fit",
           "load_spec", "rate", "simulate"]


def load_spec(path: str | Path) -> BoomSpec:
    """The spec in a YAML or URDF file, validated (:class:`boomtool.core.errors.SpecError`
    lists every problem).

    >>> load_spec("booms/paper-forwarder.yaml").joints["extension"].upper
    1.4
    """
    from boomtool.adapters.io.loader import load_spec as load

    return load(path)


def fit(spec: BoomSpec, method: str = "circles", design_speed: float | None = None,
        grid: int = 200) -> FitResult:
    """The capacity map and a fitted d3 schedule: ``circles`` (the paper's two-circle zones)
    or ``table``; ``result.spec`` is the spec with it. ``design_speed`` [m/s]: the tip speed
    the schedule must allow (default: the fastest standard cycle's); ``grid``: map cells per
    axis.

    >>> result = fit(load_spec("booms/paper-forwarder.yaml"), grid=40)
    >>> result.spec.schedule.type, result.capacity_ratio.mean > 0.8
    ('circles', True)
    """
    from boomtool.core.fit import default_design_speed
    from boomtool.core.fit import fit as fit_schedule

    speed = design_speed if design_speed is not None else default_design_speed(spec)
    return fit_schedule(spec, method, speed, grid=grid)


def simulate(spec: BoomSpec, cycles: Sequence[str] | None = None,
             controller: str = "python") -> SimResult:
    """The spec's work cycles (or those named) under boom-tip control on the spec's plant
    (valves, limits, slewing); ``controller``: ``python`` (the reference step) or ``c`` (the
    generated C step compiled into the loop; needs a C compiler).

    >>> result = simulate(load_spec("booms/paper-forwarder.yaml"))
    >>> [round(s.time_s, 3) for s in result.cycles[0].segments]
    [4.0, 4.0, 5.655]
    """
    from boomtool.core.simulate import simulate as run

    chosen = None if cycles is None else [spec.cycle(name) for name in cycles]
    return run(spec, chosen, backend=_backend(controller))


def evaluate(spec: BoomSpec, scenarios: str = "full", controller: str = "python"
             ) -> Evaluation:
    """Every gate of ``boomtool check`` on a loaded spec, but the export's (see
    :func:`check`): capacity, data sheet, cycles, the scenario battery at ``scenarios``
    (``full``, ``quick`` or ``none``) judged on achieved motion. ``evaluation.gate(name)``.

    >>> ev = evaluate(load_spec("booms/truck-loader.yaml"), scenarios="none")
    >>> ev.gate("rated_load").passed, ev.gate("stroke").passed
    (True, True)
    """
    return evaluate_spec(spec, scenarios=scenarios, backend=_backend(controller))


def check(paths: Sequence[str | Path], criteria: str | Path | None = None, jobs: int = 1,
          scenarios: str = "full", controller: str = "auto") -> list[VariantResult]:
    """``boomtool check`` on spec files or folders: every gate with the export verified,
    thresholds from a ``criteria`` file; one :class:`VariantResult` per spec (``.passed``,
    ``.gates``). A spec that does not load is a failing result, not an exception."""
    import dataclasses

    from boomtool.adapters.io.yaml_spec import read_yaml
    from boomtool.app import check as gating

    options = (gating.Criteria() if criteria is None else
               gating.criteria_from_mapping(read_yaml(Path(criteria)), str(criteria)))
    options = dataclasses.replace(options, scenarios=scenarios, controller=controller)
    return gating.run_checks(gating.spec_paths([str(p) for p in paths]), options, jobs)


def export(spec: BoomSpec, out_dir: str | Path, target: str = "c", verify: bool = False,
           storage: str = "float32", a2l: bool = False):
    """Write the ECU package (``c``: C99 tables and step; ``st``: IEC 61131-3 Structured
    Text; ``fmu``: an FMI 2.0 co-simulation FMU) to ``out_dir``, ``verify``: compiled and
    checked back to back against the Python model first (nothing is written if it fails);
    ``storage``: ``float32`` or ``int16`` (C only). Returns the export's result
    (``.summary()``). Byte-identical files for the same spec.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as out:
    ...     result = export(load_spec("booms/paper-forwarder.yaml"), out)
    ...     sorted(result.summary()["files"])[:2]
    ['paper_forwarder.c', 'paper_forwarder.h']
    """
    from boomtool.adapters.export.options import ExportOptions
    from boomtool.adapters.export.package import export_target

    options = ExportOptions(target=target, verify=verify, storage=storage, a2l=a2l)
    return export_target(spec, Path(out_dir), options)


def rate(spec: BoomSpec) -> tuple[ChartCheck, ...]:
    """The spec's rated load chart judged (``requirements.load_chart``; docs/datasheet.md):
    per point what the crane lifts [kg] under every limit, the limit that sets it, where.

    >>> point = rate(load_spec("booms/truck-loader.yaml"))[-1]
    >>> point.point.reach, point.rated, point.limit
    (8.0, 1100.0, 'jib cylinder')
    """
    return check_chart(spec)


def _backend(controller: str):
    """The control step judged: ``python`` (None: the reference) or ``c``."""
    if controller == "python":
        return None
    if controller == "c":
        from boomtool.adapters import sil

        if not sil.available():
            raise BoomtoolError("controller 'c' needs a C compiler (cc, gcc or clang) on PATH")
        return sil.CBackend()
    raise BoomtoolError(f"unknown controller {controller!r}; use python or c")
