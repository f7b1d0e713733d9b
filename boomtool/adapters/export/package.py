"""The export as a whole: build the files, write them atomically, verify on request."""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, replace
from pathlib import Path

from boomtool.adapters.export.a2l import a2l_for_c, a2l_for_st
from boomtool.adapters.export.c_code import CPackage, build_c_package
from boomtool.adapters.export.fixed_step import check_supported
from boomtool.adapters.export.fmu import FmuPackage
from boomtool.adapters.export.options import ExportOptions
from boomtool.adapters.export.st import StPackage, build_st_package, parameter_list
from boomtool.adapters.io.files import StagedFolder, write_atomic
from boomtool.adapters.verify.back_to_back import VerifyReport, verify_package
from boomtool.core import budget
from boomtool.core.errors import ExportError
from boomtool.core.spec import BoomSpec


def tables_summary(t, table_bytes: int, tolerance: float, spec_sha256: str) -> dict:
    """The grid, size and error figures every export summary reports."""
    return {
        "grid": {"r": [t.r.start, t.r.step, t.r.count], "z": [t.z.start, t.z.step, t.z.count]},
        "table_bytes": table_bytes,
        "node_values": t.node_values,
        "error_bound_m": t.error_bound_m,
        "a_priori_bound_m": t.a_priori_bound_m,
        "achieved_error_m": t.achieved_error_m,
        "tolerance_met": tolerance_met(t, tolerance),
        "spec_sha256": spec_sha256,
    }


def tolerance_met(t, tolerance: float) -> bool:
    return bool(max(t.error_bound_m, t.achieved_error_m) <= tolerance)


def error_line(t, tolerance: float) -> str:
    """The d3 error line of the export summaries."""
    return (f"  d3 lookup error: bound {t.error_bound_m * 1e3:.2f} mm ({t.node_values} node "
            f"values; a-priori for sampled nodes {t.a_priori_bound_m * 1e3:.2f} mm), achieved "
            f"{t.achieved_error_m * 1e3:.2f} mm (target {tolerance * 1e3:.2f} mm"
            f"{'' if tolerance_met(t, tolerance) else ', NOT met'})")


def written_line(out_dir: Path, summary: dict, verification: VerifyReport | None,
                 what: str) -> str:
    """The first line of an export's text: the files written to ``out_dir`` (or, when the
    verification failed, that nothing was), ``what`` was exported, the grid and table bytes."""
    files, (nr, nz) = len(summary["files"]), (summary["grid"]["r"][2], summary["grid"]["z"][2])
    head = (f"verification FAILED: nothing written to {out_dir} (would be {files} files, "
            if verification is not None and not verification.passed
            else f"wrote {files} files to {out_dir} (")
    return f"{head}{what}, grid {nr} x {nz}, tables {summary['table_bytes']} bytes)"


def with_verification(summary: dict, report: VerifyReport | None) -> dict:
    """An export's summary with its verification's (none without a verification)."""
    if report is not None:
        summary["verification"] = report.summary()
    return summary


def verification_lines(report: VerifyReport | None) -> list[str]:
    """The verification's lines of an export's text: the verdict (and what verified it), each
    check, each check that could not run here; none without a verification."""
    if report is None:
        return []
    return [f"verification ({report.compiler}): {'passed' if report.passed else 'FAILED'}",
            *("  " + c.line() for c in report.checks), *("  " + n for n in report.not_run)]


@dataclass(frozen=True)
class ExportResult:
    package: CPackage
    out_dir: Path
    verification: VerifyReport | None
    tolerance: float

    def summary(self) -> dict:
        t = self.package.tables
        out = {
            "boom": self.package.prefix,
            "files": sorted(self.package.files),
            "storage": "int16" if self.package.fixed is not None else "float32",
            **tables_summary(t, self.package.table_bytes, self.tolerance,
                             self.package.spec_sha256),
            "discontinuous_cells": t.jump_count,
            "inputs": [{"file": name, "sha256": sha}
                       for sha, name in self.package.context.get("inputs", [])],
        }
        if self.package.fixed is not None:
            out["q_formats"] = {n: f.name for n, f in self.package.fixed.formats.items()}
            out["fixed_error_bound"] = self.package.fixed_bounds
        return with_verification(out, self.verification)

    def text(self) -> str:
        s = self.summary()
        t = self.package.tables
        lines = [written_line(self.out_dir, s, self.verification, s["storage"]),
                 error_line(t, self.tolerance)]
        if t.jump_count:
            lines.append(f"  the schedule itself is discontinuous in {t.jump_count} table cells "
                         f"(two-circle zones meeting left of their centres): no bound holds there")
        if self.package.fixed is not None:
            b = self.package.fixed_bounds
            lines.append(f"  int16: {', '.join(f'{n} {q}' for n, q in s['q_formats'].items())}; "
                         f"lookup error vs float: d3 <= {b['d3'] * 1e3:.3f} mm, gradients <= "
                         f"{max(b['d3_dr'], b['d3_dz']):.2g}")
            if f"{self.package.prefix}_step.c" in self.package.files:
                from boomtool.adapters.export.fixed_step import STEP_BOUND

                pump = self.package.context.get("pump_left_out", False)
                lines.append(f"  integer-only control step {self.package.prefix}_step.c (Q7.24, "
                             f"within {STEP_BOUND:.0e} of each speed limit of the Python step)"
                             + ("; the pump flow limit is NOT applied by it" if pump else ""))
        lines += verification_lines(self.verification)
        return "\n".join(lines)


def bounded_options(spec: BoomSpec, options: ExportOptions) -> ExportOptions:
    """``options`` with ``max_bytes`` limited to what :data:`boomtool.core.budget.MAX_TABLE_NODES`
    nodes per table take; BudgetError (before any table is allocated) if even the optimistic
    estimate of the nodes the tolerance needs within ``max_bytes`` is beyond that limit."""
    from boomtool.core.schedule import make_schedule
    from boomtool.core.table_design import table_domain
    from boomtool.core.tables import ENTRY_BYTES, curvature

    tolerance, max_bytes = options.tolerance, options.max_bytes
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise ExportError(f"the table tolerance must be a positive number of metres, not "
                          f"{tolerance!r}")
    entry = 3 * ENTRY_BYTES.get(options.storage, 4)
    if spec.schedule is None:
        return options
    r_range, z_range = table_domain(spec)
    curv = curvature(make_schedule(spec.schedule), r_range, z_range)
    ratio = 0.25 if options.node_values == "minimax" else 1.0  # lowest certified/a-priori
    needed = budget.table_nodes_needed(curv, r_range[1] - r_range[0], z_range[1] - z_range[0],
                                       tolerance, ratio)
    budget.check_table_nodes(min(needed, max_bytes // entry), tolerance, max_bytes)
    return replace(options, max_bytes=min(max_bytes, budget.MAX_TABLE_NODES * entry))


def export_options(options: ExportOptions | None, fields: dict) -> ExportOptions:
    """``options`` (default :class:`ExportOptions`) with the given fields replaced."""
    return replace(options or ExportOptions(), **fields)


def export_c(spec: BoomSpec, out_dir: Path, options: ExportOptions | None = None, *,
             staged: bool = True, **fields) -> ExportResult:
    """Write the C package for ``spec`` (and ``<prefix>.a2l`` if ``options.a2l``) to
    ``out_dir``, verified first if ``options.verify``: built in a staging folder and moved into
    place only when complete and (if asked) verified, replacing only what boomtool wrote there
    before (:class:`boomtool.adapters.io.files.StagedFolder`); a failed verification moves nothing.
    ``staged=False`` writes straight into ``out_dir`` (a caller's own staging folder).
    ``fields``: :class:`ExportOptions` fields replacing those of ``options``."""
    options = bounded_options(spec, export_options(options, fields))
    pkg = build_c_package(spec, options)
    if options.a2l:
        name = f"{pkg.prefix}.a2l"
        pkg = replace(pkg, files={**pkg.files, name: a2l_for_c(spec.name, pkg)})
    out_dir = Path(out_dir)
    if not staged:
        write_files(out_dir, pkg.files)
        report = verify_package(spec, pkg, out_dir) if options.verify else None
        return ExportResult(pkg, out_dir, report, options.tolerance)
    with StagedFolder(out_dir) as stage:
        write_files(stage.path, pkg.files)
        report = verify_package(spec, pkg, stage.path) if options.verify else None
        if report is None or report.passed:
            stage.commit()
    return ExportResult(pkg, out_dir, report, options.tolerance)


def write_files(folder: Path, files: dict[str, str]) -> None:
    """Write ``files`` ({relative path: text}) into ``folder``, each atomically."""
    for name, text in sorted(files.items()):
        write_atomic(Path(folder) / name, text)


# ---------------------------------------------------------------- Structured Text and A2L


@dataclass(frozen=True)
class StExportResult:
    """What :func:`export_st` wrote; the same summary/text interface as :class:`ExportResult`
    (``verification``: the ST run back to back,
    :func:`boomtool.adapters.verify.st_eval.verify_st_package`, when asked)."""

    package: StPackage
    out_dir: Path
    tolerance: float
    files: tuple[str, ...]
    verification: VerifyReport | None = None

    def summary(self) -> dict:
        t = self.package.tables
        out = {
            "boom": self.package.prefix,
            "target": "st",
            "function_block": self.package.fb_name,
            "step_function_block": self.package.step_name,
            "files": sorted(self.files),
            "storage": "float32",
            **tables_summary(t, self.package.table_bytes, self.tolerance,
                             self.package.spec_sha256),
        }
        return with_verification(out, self.verification)

    def text(self) -> str:
        s = self.summary()
        lines = [written_line(self.out_dir, s, self.verification,
                              f"Structured Text, function blocks {self.package.fb_name} and "
                              f"{self.package.step_name}"),
                 error_line(self.package.tables, self.tolerance)]
        lines += verification_lines(self.verification)
        return "\n".join(lines)


def export_st(spec: BoomSpec, out_dir: Path, options: ExportOptions | None = None,
              **fields) -> StExportResult:
    """Write ``<prefix>.st`` (IEC 61131-3: the lookup and the control step function blocks)
    for ``spec`` to ``out_dir``, ``<prefix>_parameters.csv`` (the step's calibratable
    VAR_INPUTs: :func:`boomtool.adapters.export.st.parameter_list`), and ``<prefix>.a2l`` describing
    its tables if
    ``options.a2l``; ``options.verify``: run the ST back to back first (needs blark) and move
    nothing if it fails; ``fields`` as for :func:`export_c`."""
    options = bounded_options(spec, export_options(options, fields))
    pkg = build_st_package(spec, options)
    files = dict(pkg.files)
    files[f"{pkg.prefix}_parameters.csv"] = parameter_list(spec, pkg)  # the calibratables
    if options.a2l:
        files[f"{pkg.prefix}.a2l"] = a2l_for_st(spec.name, pkg)
    out_dir = Path(out_dir)
    report = None
    with StagedFolder(out_dir) as stage:
        write_files(stage.path, files)
        if options.verify:
            from boomtool.adapters.verify.st_eval import verify_st_package

            report = verify_st_package(spec, pkg, stage.path)
        if report is None or report.passed:
            stage.commit()
    return StExportResult(pkg, out_dir, options.tolerance, tuple(sorted(files)), report)


def export_target(spec: BoomSpec, out_dir: Path, options: ExportOptions | None = None,
                  **fields) -> ExportResult | StExportResult | FmuExportResult:
    """The ``export`` command: C (optionally verified) or Structured Text, plus the A2L, by
    ``options.target``; ``fields`` as for :func:`export_c`."""
    options = export_options(options, fields)
    # refusals that depend only on the spec and the options, before any work
    if options.target == "c" and options.storage == "int16":
        check_supported(spec)
    if options.target == "st":
        if options.storage != "float32":
            raise ExportError(f"--target st writes REAL (float32) tables; --fixed "
                              f"{options.storage} is only available for --target c")
        return export_st(spec, out_dir, options)
    if options.target == "fmu":
        if options.storage != "float32":
            raise ExportError(f"--target fmu wraps the float C step; --fixed "
                              f"{options.storage} is only available for --target c")
        if options.a2l:
            raise ExportError("--a2l describes the C or ST package; --target fmu carries its "
                              "units and parameters in its modelDescription.xml")
        return export_fmu(spec, out_dir, options)
    if options.target != "c":
        raise ExportError(f"unknown export target {options.target!r}; use c, st or fmu")
    return export_c(spec, out_dir, options)


@dataclass(frozen=True)
class FmuExportResult:
    """What :func:`export_fmu` wrote (the same summary/text interface as :class:`ExportResult`;
    ``verification``: fmpy's validation and its simulation against the Python step)."""

    fmu: FmuPackage
    out_dir: Path
    tolerance: float
    verification: VerifyReport | None = None

    @property
    def package(self) -> CPackage:
        return self.fmu.c_package

    def summary(self) -> dict:
        pkg = self.fmu.c_package
        out = {
            "boom": pkg.prefix, "target": "fmu", "fmi_version": "2.0",
            "fmi_type": "CoSimulation", "guid": self.fmu.guid, "files": [self.fmu.file_name],
            "fmu_sha256": hashlib.sha256(self.fmu.data).hexdigest(),
            "period_s": self.fmu.period, "tip_speed_m_per_s": self.fmu.tip_speed,
            "slew_speed_rad_per_s": self.fmu.slew_speed, "storage": "float32",
            **tables_summary(pkg.tables, pkg.table_bytes, self.tolerance, pkg.spec_sha256),
            "inputs": [{"file": name, "sha256": sha}
                       for sha, name in pkg.context.get("inputs", [])],
        }
        return with_verification(out, self.verification)

    def text(self) -> str:
        s = self.summary()
        lines = [written_line(self.out_dir, s, self.verification,
                              f"FMI 2.0 co-simulation FMU {self.fmu.file_name}, period "
                              f"{self.fmu.period * 1e3:g} ms"),
                 error_line(self.fmu.c_package.tables, self.tolerance)]
        lines += verification_lines(self.verification)
        return "\n".join(lines)


def export_fmu(spec: BoomSpec, out_dir: Path, options: ExportOptions | None = None,
               **fields) -> FmuExportResult:
    """Write ``<prefix>.fmu`` (:mod:`boomtool.adapters.export.fmu`) for ``spec`` to ``out_dir``;
    ``options.verify``: first check it with fmpy (validation; its simulation of three of the
    scenario battery's joystick traces against the Python step on the same tables) and write
    nothing if that fails."""
    from boomtool.adapters.export.fmu import build_fmu, verify_fmu, write_fmu

    options = bounded_options(spec, export_options(options, fields))
    fmu = build_fmu(spec, options)
    out_dir = Path(out_dir)
    report = None
    with StagedFolder(out_dir) as stage:
        path = write_fmu(fmu, stage.path)
        if options.verify:
            report = VerifyReport(compiler="fmpy")
            report.checks.extend(verify_fmu(spec, fmu, path, battery_traces(spec)))
        if report is None or report.passed:
            stage.commit()
    return FmuExportResult(fmu, out_dir, options.tolerance, report)


def battery_traces(spec: BoomSpec, kinds: tuple[str, ...] = ("line", "release", "end_stop")
                   ) -> list[tuple]:
    """The first cylindrical joystick trace of each of ``kinds`` in the scenario battery, as
    (name, trace, start (r, z), slew) for :func:`boomtool.adapters.export.fmu.verify_fmu`."""
    from boomtool.core.scenarios import battery

    out = []
    for kind in kinds:
        for sc in battery(spec):
            if sc.kind == kind and sc.trace.mode == "cylindrical" and sc.timing is None:
                out.append((sc.name, sc.trace, sc.start, sc.slew))
                break
    return out
