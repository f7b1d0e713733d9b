"""The ``boomtool`` command line: thin wrappers that parse options, call the library and turn
library errors into exit codes (0 ok, 1 failed or invalid, 2 usage)."""

from __future__ import annotations

import contextlib
import json
import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from boomtool.adapters.export.options import TARGETS, ExportOptions
from boomtool.core.errors import BoomtoolError, SpecError
from boomtool.core.version import __version__

EXPORT_DEFAULTS = ExportOptions()

if TYPE_CHECKING:
    from boomtool.adapters.report import ReportData, ReportFormat
    from boomtool.core.control import SaturationMode


def _emit_json(data: object) -> None:
    click.echo(json.dumps(data, indent=2, allow_nan=False))


class LibraryError(click.ClickException):
    """A library error shown as ``error: ...`` with exit code 1 (never a traceback)."""

    exit_code = 1

    def format_message(self) -> str:
        return self.message


class BoomtoolGroup(click.Group):
    """Turns library errors raised by any command into :class:`LibraryError`; lists each
    command's whole first sentence in ``--help`` (click would cut it at 45 characters)."""

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        rows = []
        for name in self.list_commands(ctx):
            cmd = self.get_command(ctx, name)
            if cmd is not None and not cmd.hidden:
                rows.append((name, cmd.get_short_help_str(limit=10_000)))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def invoke(self, ctx: click.Context) -> object:
        try:
            return super().invoke(ctx)
        except BoomtoolError as exc:
            raise LibraryError(str(exc)) from None
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise LibraryError(f"{exc.filename or ''}: {exc.strerror or exc}") from None
        except MemoryError:  # a last line of defence: the budgets should refuse such work first
            raise LibraryError("out of memory: the computation is too large for this machine "
                               "(see the limits in docs/spec-format.md)") from None


class FiniteFloat(click.FloatRange):
    """A float option within a range that also refuses NaN and infinity (``--speed nan``)."""

    name = "finite float"

    def convert(self, value, param, ctx):
        import math

        number = click.FLOAT.convert(value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return super().convert(number, param, ctx)


class OutputPath(click.Path):
    """An output file or folder, checked before any computation: not empty (``-o ""`` would
    mean the current folder), not a folder where a file is wanted (or the reverse), inside a
    folder that can be written."""

    def __init__(self, folder: bool = False):
        super().__init__(path_type=Path)
        self.folder = folder

    def convert(self, value, param, ctx):
        if isinstance(value, str) and not value.strip():
            self.fail("must not be empty (give a file or folder name)", param, ctx)
        path = super().convert(value, param, ctx)
        kind = "folder" if self.folder else "file"
        if path.is_symlink() and not path.exists():
            self.fail(f"{path}: is a dangling symbolic link (to {os.readlink(path)}); give a "
                      f"{kind} name or remove the link", param, ctx)
        if path.exists() and path.is_dir() != self.folder:
            self.fail(f"{path}: is {'a file' if self.folder else 'a folder'}; give a {kind} "
                      f"name", param, ctx)
        target = path.resolve()
        parent = target if (self.folder and target.exists()) else target.parent
        while not parent.exists():
            parent = parent.parent
        if not parent.is_dir() or not _can_create_in(parent):
            self.fail(f"{path}: cannot write into {parent}", param, ctx)
        return path


def _can_create_in(folder: Path) -> bool:
    """Whether a file can be created in ``folder``: tried (and removed), since os.access says
    yes to root in /proc or on a read-only mount."""
    import tempfile

    try:
        fd, probe = tempfile.mkstemp(prefix=".boomtool-probe-", dir=folder)
    except OSError:
        return False
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)
    return True


def chain_options(command):
    """Adds ``--base-link``/``--tip-link`` to a command that loads specs: every URDF it reads
    (directly or through a YAML's geometry.urdf) takes its boom chain between these links."""
    import functools

    @functools.wraps(command)
    def wrapper(*args, base_link: str | None, tip_link: str | None, **kwargs):
        from boomtool.adapters.io.loader import chain_selection

        with chain_selection(base_link, tip_link):
            return command(*args, **kwargs)

    wrapper = click.option("--tip-link", metavar="LINK", default=None,
                           help="URDF link where the boom's chain ends (default: found from "
                                "the tree; joints after it are ignored).")(wrapper)
    return click.option("--base-link", metavar="LINK", default=None,
                        help="URDF link where the boom's chain starts, before the slew "
                             "(default: the root link).")(wrapper)


@click.group(cls=BoomtoolGroup, context_settings={"help_option_names": ["-h", "--help"],
                                                  "max_content_width": 100})
@click.version_option(__version__, prog_name="boomtool")
def cli() -> None:
    """Design and tuning of boom-tip control for redundant hydraulic knuckle booms."""


#: How much of the scenario battery check and report run (core/scenarios.py LEVELS).
scenarios_option = click.option(
    "--scenarios", "scenario_level", type=click.Choice(["full", "quick", "none"]),
    default="full", show_default=True,
    help="The scenario battery (docs/scenarios.md): every scenario on every plant, one per "
         "kind on two plants, or none (the motion gates then judge the cycles only).")


@cli.command()
@chain_options
@click.argument("specs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--json", "as_json", is_flag=True, help="Print a JSON report for machines.")
def validate(specs: tuple[Path, ...], as_json: bool) -> None:
    """Check boom spec files (YAML or URDF) and print a summary of each valid one."""
    from boomtool.adapters.io.loader import load_spec_notes
    from boomtool.adapters.io.summary import format_summary, spec_summary

    results: list[dict[str, Any]] = []
    for path in specs:
        try:
            spec, notes = load_spec_notes(path)
        except SpecError as exc:
            results.append({"file": str(path), "valid": False,
                            "problems": [str(p) for p in exc.problems]})
            continue
        results.append({"file": str(path), "valid": True,
                        "summary": spec_summary(spec, notes)})
    if as_json:
        _emit_json({"valid": all(r["valid"] for r in results), "files": results})
    else:
        for r in results:
            if r["valid"]:
                click.echo(f"OK   {r['file']}")
                click.echo(format_summary(r["summary"]))
            else:
                click.echo(f"FAIL {r['file']}: {len(r['problems'])} problem(s)")
                for line in r["problems"]:
                    click.echo(f"  {line}")
    if not all(r["valid"] for r in results):
        sys.exit(1)


@cli.command()
def schema() -> None:
    """Print the JSON Schema of the YAML spec format (for editors)."""
    from boomtool.adapters.schema import spec_json_schema

    _emit_json(spec_json_schema())


@cli.command()
@chain_options
@click.argument("spec", type=click.Path(path_type=Path))
@click.option("-o", "--output", type=OutputPath(), required=True,
              help="Output file: .yaml/.yml or .urdf.")
@click.option("--force", is_flag=True, help="Allow OUTPUT to be SPEC itself (its comments are "
                                            "lost).")
def convert(spec: Path, output: Path, force: bool) -> None:
    """Write SPEC in the other format (YAML <-> URDF); URDF keeps geometry and limits only."""
    from boomtool.adapters.io.loader import load_spec, save_spec

    if not force and output.exists() and spec.exists() and os.path.samefile(spec, output):
        raise click.BadParameter(f"{output} is the input SPEC; converting onto it would "
                                 f"overwrite it and its comments (add --force to do so)",
                                 param_hint="-o/--output")

    header = f"converted from {spec.name} by boomtool {__version__}"
    save_spec(load_spec(spec), output, header=header)
    click.echo(f"wrote {output}", err=True)


@cli.command()
@chain_options
@click.argument("spec", type=click.Path(path_type=Path))
@click.option("--cycle", "cycle_names", multiple=True,
              help="Cycle to run (the spec's or a built-in one); repeatable. Default: the spec's "
                   "cycles, or the built-in forwarder cycles.")
@click.option("--speed", type=FiniteFloat(0, 100, min_open=True), default=None,
              help="Commanded tip speed [m/s] (overrides).")
@click.option("--dt", type=FiniteFloat(1e-6, 0.1), default=1e-3, show_default=True,
              help="Time step [s].")
@click.option("--mode", type=click.Choice(["exact", "paper"]), default="exact", show_default=True,
              help="Velocity saturation: exact (largest feasible scale) or the paper's rule.")
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON.")
@click.option("-o", "--output", type=OutputPath(), default=None,
              help="Write the full time series as CSV.")
@click.option("--joystick", type=click.Path(path_type=Path), default=None,
              help="Replay recorded joystick deflections (CSV: t_s and radial, vertical, slew "
                   "or x, y, vertical) instead of the cycles, from the first cycle's start.")
@click.option("--controller", type=click.Choice(["python", "c"]), default="python",
              show_default=True,
              help="The control step in the loop: the Python model, or the generated C step "
                   "(the default export, compiled once and cached; exact saturation only).")
def simulate(spec: Path, cycle_names: tuple[str, ...], speed: float | None, dt: float,
             mode: SaturationMode, as_json: bool, output: Path | None, joystick: Path | None,
             controller: str) -> None:
    """Run the tip-velocity control law on work cycles and report segment times."""
    from boomtool.adapters.io.files import write_atomic
    from boomtool.adapters.io.loader import load_spec
    from boomtool.adapters.io.results import format_cycle_table, series_to_csv, sim_to_json
    from boomtool.core import simulate as sim
    from boomtool.core.cycles import resolve_cycle, standard_cycles

    boom = load_spec(spec)
    cycles = ([resolve_cycle(boom, n) for n in cycle_names] if cycle_names
              else standard_cycles(boom))
    backend = _controller_backend(controller, mode)
    if joystick is not None:
        _simulate_joystick(boom, joystick, cycles[0], speed, dt, mode, as_json, output,
                           backend)
        return
    _check_steps(cycles, speed, dt)
    result = sim.simulate(boom, cycles, mode=mode, speed=speed, dt=dt, backend=backend)
    if output is not None:
        write_atomic(output, series_to_csv(result))
        click.echo(f"wrote {output}", err=True)
    if as_json:
        _emit_json(sim_to_json(result))
    else:
        click.echo(f"{result.boom}: {mode} saturation, dt = {dt * 1e3:g} ms, "
                   f"{controller} control step")
        for cycle in result.cycles:
            click.echo(format_cycle_table(cycle))


def _controller_backend(controller: str, mode: str):
    """The StepBackend of ``--controller`` (None: the Python step); usage error without a C
    compiler for ``c``, or with the paper's saturation (the C step saturates exactly)."""
    if controller == "python":
        return None
    from boomtool.adapters import sil

    if mode != "exact":
        raise click.BadParameter("the C step saturates exactly: use --mode exact",
                                 param_hint="--controller c")

    if not sil.available():
        raise click.BadParameter("no C compiler (cc, gcc or clang) on PATH",
                                 param_hint="--controller c")
    return sil.CBackend()


def _simulate_joystick(boom, trace_path: Path, cycle, speed: float | None, dt: float,
                       mode: SaturationMode, as_json: bool, output: Path | None,
                       backend=None) -> None:
    """``simulate --joystick``: the trace replayed from the cycle's first waypoint."""
    from boomtool.adapters.io.files import write_atomic
    from boomtool.adapters.io.joystick import read_joystick
    from boomtool.adapters.io.results import format_cycle_table, series_to_csv, sim_to_json
    from boomtool.core.errors import BudgetError
    from boomtool.core.replay import replay_joystick
    from boomtool.core.simulate import SimResult

    trace = read_joystick(trace_path)
    slew = cycle.slew[0] if cycle.slew else 0.0
    try:
        res = replay_joystick(boom, trace, cycle.waypoints[0], speed or cycle.speed, mode, dt,
                              slew, backend=backend)
    except BudgetError as exc:
        raise BudgetError(f"{trace_path}: t_s: {exc}", what=exc.what, value=exc.value,
                          limit=exc.limit) from None
    result = SimResult(boom.name, mode, dt, (res.run,))
    if output is not None:
        write_atomic(output, series_to_csv(result))
        click.echo(f"wrote {output}", err=True)
    if as_json:
        data = sim_to_json(result)
        data["release_drift_m"] = round(res.release_drift_m, 9)
        _emit_json(data)
    else:
        click.echo(f"{boom.name}: {trace_path.name} replayed ({trace.mode} joystick), {mode} "
                   f"saturation, dt = {dt * 1e3:g} ms")
        click.echo(format_cycle_table(res.run))
        click.echo(f"  tip travel after release (braking, drift): "
                   f"{res.release_drift_m * 1e3:.3f} mm")


@cli.command()
@chain_options
@click.argument("spec", type=click.Path(path_type=Path))
@click.option("--method", type=click.Choice(["circles", "table"]), default="circles",
              show_default=True, help="Schedule form: the paper's two-circle zones or a table.")
@click.option("--design-speed", default=None, metavar="V|none",
              help="Tip speed [m/s] at which the schedule must not ask the extension for more "
                   "than its speed limit. Default: the fastest cycle speed in the spec (its "
                   "own cycles, else the built-in ones at 1 m/s); 'none' for no such bound.")
@click.option("--grid", type=click.IntRange(20, 1000), default=200, show_default=True,
              help="Capacity map resolution (cells per axis).")
@click.option("--table-size", type=(click.IntRange(4, 256), click.IntRange(4, 256)),
              default=(25, 25), show_default=True, help="Table nodes along r and z.")
@click.option("--tradeoff", default="", help="Comma-separated design speeds [m/s]: also fit "
                                             "circles for each and print capacity against speed.")
@click.option("-o", "--output", type=OutputPath(), default=None,
              help="Write the spec with the fitted schedule (YAML).")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def fit(spec: Path, method: str, design_speed: str | None, grid: int,
        table_size: tuple[int, int], tradeoff: str, output: Path | None, as_json: bool) -> None:
    """Fit the d3 schedule that maximises lifting capacity over the workspace."""
    from boomtool.adapters.io.loader import save_spec
    from boomtool.adapters.io.results import fit_to_json
    from boomtool.core import fit as fitting

    boom = _load_for_fit(spec)
    speed = _design_speed(design_speed, boom)
    assert not isinstance(speed, str)  # "auto" only without a boom
    speeds = _parse_speeds(tradeoff)
    _check_fit(grid, 1 + len(speeds))
    with _progress("capacity map") as progress:
        result = fitting.fit(boom, method, speed, grid=grid, table_size=table_size,
                             tradeoff_speeds=speeds, progress=progress)
    if output is not None:
        save_spec(result.spec, output, header=f"{boom.name}: d3 schedule fitted by boomtool "
                                              f"{__version__} (method {method})")
        click.echo(f"wrote {output}", err=True)
    stats = result.capacity_ratio
    if as_json:
        _emit_json(fit_to_json(boom.name, method, result))
        return
    click.echo(f"{boom.name}: {method} schedule fitted on a {grid}x{grid} map")
    click.echo(f"  capacity ratio  mean {stats.mean:.3f}  p5 {stats.p5:.3f}  min {stats.min:.3f}")
    if result.paper_capacity_ratio is not None:
        old = result.paper_capacity_ratio
        click.echo(f"  (the spec's own circles: mean {old.mean:.3f}  p5 {old.p5:.3f}  "
                   f"min {old.min:.3f})")
    click.echo(f"  largest schedule gradient {result.max_gradient:.3f} m/m")
    if speed is None:
        click.echo("  design speed: none (the slope is not limited by the extension's speed)")
    else:
        ext = boom.joints["extension"]
        click.echo(f"  extension speed needed at {speed:g} m/s: "
                   f"{result.extension_speed_needed:.3f} m/s (limit "
                   f"{min(ext.speed_pos, ext.speed_neg):.3f})")
    if result.table_error_m is not None:
        click.echo(f"  largest distance from the capacity-optimal range: "
                   f"{result.table_error_m:.3f} m")
    for point in result.tradeoff:
        click.echo(f"  design speed {point.design_speed:5.2f} m/s: mean capacity ratio "
                   f"{point.capacity_ratio_mean:.3f}, gradient {point.max_gradient:.3f} m/m")


@cli.command()
@chain_options
@click.argument("spec", type=click.Path(path_type=Path))
@click.option("-o", "--output", type=OutputPath(folder=True), required=True,
              help="Output directory.")
@click.option("--verify", is_flag=True, default=EXPORT_DEFAULTS.verify,
              help="Compile the C (--target st: run the ST with blark) and compare it with the "
                   "Python model back to back; exit 1 if a tolerance breaks.")
@click.option("--fixed", type=click.Choice(["int16"]), default=None,
              help="Tables in int16 Q formats with an integer lookup (instead of float32), "
                   "and an integer-only control step (<prefix>_step.c).")
@click.option("--tolerance-mm", type=FiniteFloat(0.01, 1000),
              default=EXPORT_DEFAULTS.tolerance * 1000.0,
              show_default=True, help="Target d3 interpolation error of the tables [mm].")
@click.option("--max-table-bytes", type=click.IntRange(256, 2**26),
              default=EXPORT_DEFAULTS.max_bytes,
              show_default=True, help="Size cap of the three tables together [bytes].")
@click.option("--prefix", default=None, help="C identifier prefix (default: from the boom name).")
@click.option("--json", "as_json", is_flag=True, help="Print the export summary as JSON.")
@click.option("--target", type=click.Choice(TARGETS), default=EXPORT_DEFAULTS.target,
              show_default=True,
              help="c: C99 for the ECU; st: IEC 61131-3 Structured Text (CODESYS): the "
                   "tables, the lookup and the control step as function blocks, and "
                   "<prefix>_parameters.csv (the step's calibratable inputs).")
@click.option("--a2l", "a2l", is_flag=True, default=EXPORT_DEFAULTS.a2l,
              help="Also write <prefix>.a2l (ASAM MCD-2 MC) describing the tables as MAPs.")
@click.option("--node-values", type=click.Choice(["minimax", "sampled"]),
              default=EXPORT_DEFAULTS.node_values,
              show_default=True,
              help="d3 table nodes: minimax-fitted (about half the interpolation error for "
                   "the same bytes) or sampled from the schedule.")
@click.option("--pow2-spacing", is_flag=True, default=EXPORT_DEFAULTS.pow2_spacing,
              help="With --fixed int16: axis steps of a power of two millimetres, so the "
                   "integer index search is a shift.")
def export(spec: Path, output: Path, verify: bool, fixed: str | None, tolerance_mm: float,
           max_table_bytes: int, prefix: str | None, as_json: bool, target: str,
           a2l: bool, node_values: str, pow2_spacing: bool) -> None:
    """Generate C for the ECU (tables, lookup, control step) from a fitted spec."""
    from boomtool.adapters.export.package import export_target
    from boomtool.adapters.io.loader import load_spec, spec_inputs
    from boomtool.core.errors import BudgetError

    boom = load_spec(spec)
    try:
        options = ExportOptions(
            tolerance=tolerance_mm / 1000.0, max_bytes=max_table_bytes,
            storage=fixed or EXPORT_DEFAULTS.storage, prefix=prefix, node_values=node_values,
            spec_bytes=spec.read_bytes(), spec_file=spec.name, spec_inputs=spec_inputs(spec),
            pow2_spacing=pow2_spacing,
            target=target, a2l=a2l, verify=verify)
        result = export_target(boom, output, options)
    except BudgetError as exc:
        raise click.UsageError(f"--tolerance-mm/--max-table-bytes: {exc}") from None
    if as_json:
        _emit_json(result.summary())
    else:
        click.echo(result.text())
    if result.verification is not None and not result.verification.passed:
        sys.exit(1)


@cli.command()
@chain_options
@click.argument("specs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("-o", "--output", type=OutputPath(), required=True,
              help="Report file: .html (one self-contained page) or .pdf.")
@click.option("--format", "fmt", type=click.Choice(["html", "pdf"]), default=None,
              help="Output format; default from the output file's extension.")
@click.option("--cycle", "cycle_names", multiple=True,
              help="Cycle to report (the spec's or a built-in one); repeatable. Default: the "
                   "spec's cycles, or the built-in forwarder cycles.")
@click.option("--mode", type=click.Choice(["exact", "paper"]), default="exact", show_default=True,
              help="Velocity saturation: exact (largest feasible scale) or the paper's rule.")
@click.option("--compare", is_flag=True, help="Add the strategies compared against the lower "
                                              "bound (slower: five simulations per cycle).")
@scenarios_option
def report(specs: tuple[Path, ...], output: Path, fmt: ReportFormat | None,
           cycle_names: tuple[str, ...], mode: SaturationMode, compare: bool,
           scenario_level: str) -> None:
    """Write a tuning report (HTML or PDF): the verdict first, then the paper's figures; fits
    SPEC first if it has no schedule. With two specs (A B), a comparison of variant B against
    A: headline figures and gates side by side with the differences, figures overlaid."""
    from boomtool.adapters.report import ReportOptions, format_for_path
    from boomtool.app.report import write_comparison, write_report

    if len(specs) > 2:
        raise click.BadParameter("give one spec, or two (A B) to compare", param_hint="SPECS")
    fmt = fmt or format_for_path(output)
    if fmt is None:
        raise click.BadParameter(f"{output.name}: unknown extension; use .html or .pdf, or "
                                 f"--format", param_hint="-o/--output")
    for spec in specs:
        _check_cycle_names(spec, cycle_names)
    options = ReportOptions(cycles=cycle_names, mode=mode, compare=compare,
                            scenarios=scenario_level)
    made: tuple[ReportData, ...]
    if len(specs) == 2:
        made = write_comparison(specs[0], specs[1], output, fmt, options)
    else:
        made = (write_report(specs[0], output, fmt, options),)
    for data in made:
        for note in (*data.warnings, *data.notes):
            click.echo(f"note: {data.spec.name}: {note}", err=True)
    click.echo(f"wrote {output}", err=True)


@cli.command()
@chain_options
@click.argument("spec", type=click.Path(path_type=Path), required=False)
@click.option("-o", "--output", type=OutputPath(folder=True), required=True,
              help="Output directory for the tuned spec, C package, reports and results.")
@click.option("--method", type=click.Choice(["circles", "table"]), default="circles",
              show_default=True, help="Schedule form to fit.")
@click.option("--design-speed", default=None, metavar="V|none",
              help="Tip speed [m/s] the schedule must suit without saturating the extension. "
                   "Default: the fastest cycle speed in the spec; 'none' for no such bound.")
@click.option("--grid", type=click.IntRange(20, 1000), default=200, show_default=True,
              help="Capacity map resolution (cells per axis).")
@click.option("--strict", is_flag=True,
              help="Fail (exit 1) when the fitted schedule is slower on the spec's cycles than "
                   "the spec's own, instead of keeping the spec's.")
def tune(spec: Path | None, output: Path, method: str, design_speed: str | None,
         grid: int, strict: bool) -> None:
    """Fit, simulate, export (verified) and report in one go; SPEC defaults to the bundled
    paper forwarder. When SPEC has a schedule, the fitted one replaces it only if it is as
    fast on SPEC's cycles."""
    from boomtool.app.pipeline import tune as run_tune

    _check_fit(grid, 1)
    result = run_tune(spec, output, method=method, design_speed=_design_speed(design_speed),
                      grid=grid, log=lambda line: click.echo(line, err=True), strict=strict)
    if not result.verified:
        checks = result.results["export"].get("verification", {})
        click.echo(f"error: the export verification failed; nothing was written to {output}\n"
                   + json.dumps(checks, indent=2), err=True)
        sys.exit(1)
    click.echo(f"wrote {len(result.files)} files to {output}:")
    for name in result.files:
        click.echo(f"  {name}")


@cli.command()
@click.argument("specs", nargs=-1, required=True)
@click.option("--criteria", type=click.Path(path_type=Path), default=None,
              help="YAML thresholds: defaults: {...}, variants: {name: {..., gates: {...}}}.")
@click.option("--junit", type=OutputPath(), default=None,
              help="Write JUnit XML (a testsuite per variant, a testcase per gate).")
@click.option("--jobs", type=click.IntRange(1, 64), default=1, show_default=True,
              help="Variants checked in parallel processes.")
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Check the variants on a Dask cluster (tcp://host:8786) or a LocalCluster "
                   "(local:N) instead of --jobs processes.")
@scenarios_option
@click.option("--controller", type=click.Choice(["auto", "c", "python"]), default="auto",
              show_default=True,
              help="The control step the motion gates judge: the generated C step compiled "
                   "into the loop (c), the Python model (python), or auto: c where a C "
                   "compiler is found and the export builds, else python with a warning.")
def check(specs: tuple[str, ...], criteria: Path | None, junit: Path | None, jobs: int,
          as_json: bool, scheduler: str | None, scenario_level: str, controller: str) -> None:
    """Gate boom variants for CI: valid spec, capacity (workspace and along the cycles),
    cycles, slowdown, d3 lag, limits, the motion the crane makes in the scenario battery and
    on the cycles (end-stop speed, release distance, off-line, accelerations, chatter, on
    every plant), singularity, pump, export and its tolerance. A directory means every spec
    in it. Exit 0 if all pass, 1 if not, 2 for usage errors (a criteria file included)."""
    import dataclasses

    from boomtool.adapters.io import check_results
    from boomtool.adapters.io.files import write_atomic
    from boomtool.adapters.io.yaml_spec import read_yaml
    from boomtool.app import check as gating

    rules = gating.Criteria()
    paths = gating.spec_paths(list(specs))
    if not paths:
        raise click.BadParameter("no spec files found", param_hint="SPECS")
    if criteria is not None:
        try:
            rules = gating.criteria_from_mapping(read_yaml(criteria), str(criteria))
            gating.check_variant_names(rules, gating.variant_names(paths), str(criteria))
        except gating.CriteriaError as exc:  # a criteria file is part of the command: usage
            raise click.BadParameter(str(exc), param_hint="--criteria") from None
    if controller == "c":
        from boomtool.adapters import sil

        if not sil.available():
            raise click.BadParameter("no C compiler (cc, gcc or clang) on PATH",
                                     param_hint="--controller c")
    rules = dataclasses.replace(rules, scenarios=scenario_level, controller=controller)
    if scheduler is None:
        results = gating.run_checks(paths, rules, jobs)
    else:
        results = _on_scheduler(scheduler, gating.check_variant, [(p, rules) for p in paths])
    if junit is not None:
        write_atomic(junit, check_results.to_junit(results))
    if as_json:
        _emit_json(check_results.to_json(results))
    else:
        click.echo(check_results.format_table(results))
    if not all(r.passed for r in results):
        sys.exit(1)


@cli.command("a2l-link")
@click.argument("a2l", type=click.Path(path_type=Path, exists=True, dir_okay=False))
@click.option("--elf", "elf", type=click.Path(path_type=Path, exists=True, dir_okay=False),
              required=True, help="The linked ECU image (ELF) holding the package.")
@click.option("-o", "--output", type=OutputPath(), required=True,
              help="The A2L to write with the addresses.")
def a2l_link(a2l: Path, elf: Path, output: Path) -> None:
    """Fill an exported A2L's addresses (every CHARACTERISTIC and MEASUREMENT, ADDR_EPK, the
    calibration and RAM memory segments) from the linked ELF's symbols (needs nm)."""
    from boomtool.adapters.export.a2l_link import a2l_prefix, elf_symbols, link_a2l
    from boomtool.adapters.io.files import read_text, write_atomic

    text = read_text(a2l)
    linked = link_a2l(text, elf_symbols(elf), a2l_prefix(text))
    write_atomic(output, linked)
    click.echo(f"wrote {output}: addresses from {elf}")


@cli.command()
@chain_options
@click.argument("spec", type=click.Path(path_type=Path))
@click.option("-o", "--output", type=OutputPath(), required=True,
              help="The viewer page to write (HTML, self-contained).")
@click.option("--cycle", "cycle_names", multiple=True,
              help="Cycle to show (the spec's or a built-in one); repeatable. Default: the "
                   "standard cycles.")
@click.option("--scenario", "scenario_names", multiple=True,
              help="Scenario of the battery to show, on the spec's plant (docs/scenarios.md); "
                   "repeatable.")
@click.option("--controller", type=click.Choice(["python", "c"]), default="python",
              show_default=True, help="The control step in the loop (as for simulate).")
def view(spec: Path, output: Path, cycle_names: tuple[str, ...],
         scenario_names: tuple[str, ...], controller: str) -> None:
    """The crane animated along its cycles and chosen scenarios, with linked plots and events:
    one self-contained HTML page (the viewer of the HTML report)."""
    from boomtool.adapters.io.files import write_atomic
    from boomtool.adapters.io.loader import load_spec
    from boomtool.adapters.report.viewer import ViewerRun, render_viewer_page, viewer_payload
    from boomtool.core import simulate as sim
    from boomtool.core.cycles import resolve_cycle, standard_cycles
    from boomtool.core.scenarios import battery, plant_variants, scenario_series

    boom = load_spec(spec)
    if boom.schedule is None:
        raise click.UsageError(f"{spec}: the spec has no d3 schedule; run `boomtool fit` first")
    backend = _controller_backend(controller, "exact")
    cycles = ([resolve_cycle(boom, n) for n in cycle_names] if cycle_names
              else standard_cycles(boom))
    _check_steps(cycles, None, 1e-3)
    runs = [ViewerRun(f"cycle {r.name}", "cycle", r.series)
            for r in sim.simulate(boom, cycles, backend=backend).cycles]
    if scenario_names:
        known = {sc.name: sc for sc in battery(boom)}
        missing = [n for n in scenario_names if n not in known]
        if missing:
            raise click.BadParameter(f"{missing[0]!r}: no such scenario; the battery has "
                                     f"{', '.join(known)}", param_hint="--scenario")
        plant = plant_variants(boom)[0]
        runs += [ViewerRun(f"scenario {n} (spec plant)", "scenario",
                           scenario_series(boom, known[n], plant, backend=backend))
                 for n in scenario_names]
    page = render_viewer_page(viewer_payload(boom, runs), f"{boom.name}: the crane moving",
                              f"{len(runs)} run(s), {controller} control step in the loop")
    write_atomic(output, page)
    click.echo(f"wrote {output} ({len(runs)} run(s), {len(page) / 1e6:.2f} MB)")


@cli.command()
@chain_options
@click.argument("spec", type=click.Path(path_type=Path))
@click.option("--cycle", "cycle_names", multiple=True,
              help="Cycle (the spec's or a built-in one); repeatable. Default: the standard ones.")
@click.option("--speed", type=FiniteFloat(0, 100, min_open=True), default=None,
              help="Commanded tip speed [m/s].")
@click.option("--json", "as_json", is_flag=True, help="Print the comparison as JSON.")
def compare(spec: Path, cycle_names: tuple[str, ...], speed: float | None,
            as_json: bool) -> None:
    """Compare redundancy strategies on the cycles against the schedule-free lower bound:
    time, ratio to the bound, smallest capacity ratio along the path, joint travel."""
    from boomtool.adapters.io.loader import load_spec
    from boomtool.adapters.io.results import comparison_to_json, format_comparison
    from boomtool.core.compare import compare_cycle
    from boomtool.core.cycles import resolve_cycle, standard_cycles

    boom = load_spec(spec)
    cycles = ([resolve_cycle(boom, n) for n in cycle_names] if cycle_names
              else standard_cycles(boom))
    _check_steps(cycles, speed, 1e-3)
    results = [compare_cycle(boom, c, speed=speed) for c in cycles]
    if as_json:
        _emit_json(comparison_to_json(boom.name, results))
    else:
        click.echo(f"{boom.name}: strategies against the schedule-free lower bound")
        for r in results:
            click.echo(format_comparison(r))


def _check_cycle_names(path: Path, names: tuple[str, ...]) -> None:
    """--cycle names the spec or the built-ins know, else a usage error (exit 2)."""
    from boomtool.adapters.io.loader import load_spec
    from boomtool.core.cycles import resolve_cycle
    from boomtool.core.errors import SimulationError

    if not names:
        return
    boom = load_spec(path)
    for name in names:
        try:
            resolve_cycle(boom, name)
        except SimulationError as exc:
            raise click.BadParameter(str(exc), param_hint="--cycle") from None


def _check_fit(grid: int, fits: int) -> None:
    """A usage error (exit 2) if --grid/--tradeoff would make the fit too long."""
    from boomtool.core.budget import check_fit
    from boomtool.core.errors import BudgetError

    try:
        check_fit(grid, fits)
    except BudgetError as exc:
        raise click.UsageError(f"--grid/--tradeoff: {exc}") from None


def _check_steps(cycles, speed: float | None, dt: float) -> None:
    """A usage error (exit 2) if --speed/--dt would make the simulation too long."""
    from boomtool.core.budget import check_simulation
    from boomtool.core.errors import BudgetError

    try:
        check_simulation(cycles, speed, dt)
    except BudgetError as exc:
        raise click.UsageError(f"--dt/--speed: {exc}") from None


@cli.command()
@click.argument("spec", type=click.Path(path_type=Path))
@click.option("--vary", "vary", multiple=True, metavar="KEY=a:b:n|v1,v2",
              help="A numeric spec key by its path (unit as in the file) over a range of n "
                   "values or a list; repeatable (the grid is every combination).")
@click.option("--file", "sweep_file", type=click.Path(path_type=Path), default=None,
              help="Sweep YAML: vary:, derived: values, constraints:, objectives:.")
@click.option("-o", "--output", type=click.Path(path_type=Path), required=True,
              help="Output directory (table, front, best specs, report, journal).")
@click.option("--objectives", default=None,
              help="Comma-separated: cycle_time, capacity_mean, capacity_p5, capacity_min, "
                   "lower_bound, bound_ratio, reach, max_gradient, or min:COL / max:COL. "
                   "Default: the file's, else cycle_time,capacity_p5.")
@click.option("--resume", is_flag=True, help="Reuse the variants already done in DIR.")
@click.option("--optimize", is_flag=True, help="Differential evolution over the varied keys "
                                               "(ranges continuous, lists discrete) for the "
                                               "first objective, instead of the grid.")
@click.option("--generations", type=click.IntRange(1, 1000), default=8, show_default=True,
              help="--optimize: generations after the first.")
@click.option("--popsize", type=click.IntRange(2, 100), default=5, show_default=True,
              help="--optimize: population per varied key.")
@click.option("--seed", type=int, default=0, show_default=True, help="--optimize: seed.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run on a Dask cluster (tcp://host:8786) or a LocalCluster (local:N); "
                   "default: a process pool here.")
@click.option("--jobs", type=click.IntRange(1, 256), default=None,
              help="Processes of the default pool (default: the CPU count).")
@click.option("--grid", type=click.IntRange(20, 1000), default=120, show_default=True,
              help="Capacity map cells per axis for the fit.")
@click.option("--skip", type=click.Choice(["bound", "check"]), multiple=True,
              help="Leave out a stage: the lower bound, or check's gates (the C export is "
                   "most of a variant's time).")
@click.option("--criteria", type=click.Path(path_type=Path), default=None,
              help="check thresholds (YAML, as for boomtool check).")
@click.option("--best", type=click.IntRange(0, 10000), default=5, show_default=True,
              help="Write the specs of this many Pareto-front variants to DIR/best/.")
@click.option("--report", "report_formats", default="html,pdf", show_default=True,
              help="Report formats to write (html, pdf; empty for none).")
@click.option("--max-variants", type=click.IntRange(1, 10**9), default=10_000,
              show_default=True,
              help="Refuse a sweep that would evaluate more variants (the grid's size, or "
                   "--optimize's population x generations), before any work.")
def sweep(spec: Path, vary: tuple[str, ...], sweep_file: Path | None, output: Path,
          objectives: str | None, resume: bool, optimize: bool, generations: int, popsize: int,
          seed: int, scheduler: str | None, jobs: int | None, grid: int, skip: tuple[str, ...],
          criteria: Path | None, best: int, report_formats: str, max_variants: int) -> None:
    """Evaluate boom variants over a design space: validate, fit, simulate, lower bound and
    check gates per variant; a Parquet/CSV table, the Pareto front, the best specs, a report."""
    from boomtool.adapters.io.yaml_spec import read_yaml
    from boomtool.adapters.sweep import engines, sweepfile
    from boomtool.app import check as gating
    from boomtool.app.sweep import run
    from boomtool.core.errors import SweepError

    formats = tuple(f.strip() for f in report_formats.split(",") if f.strip())
    if any(f not in ("html", "pdf") for f in formats):
        raise click.BadParameter(f"{report_formats!r}: use html, pdf or both",
                                 param_hint="--report")
    try:
        definition = sweepfile.merge(
            sweepfile.read_sweep_file(sweep_file) if sweep_file else None, vary, objectives)
    except SweepError as exc:
        raise click.UsageError(str(exc)) from None
    rules = None
    if criteria is not None:
        rules = gating.criteria_from_mapping(read_yaml(criteria), str(criteria))
    options = run.SweepOptions(grid=grid, stages=tuple(s for s in run.STAGES if s not in skip),
                               criteria=rules, resume=resume, optimize=optimize, seed=seed,
                               popsize=popsize, generations=generations, best=best,
                               report=formats, max_variants=max_variants)
    log = lambda line: click.echo(line, err=True)  # noqa: E731
    engine = engines.make_engine(scheduler, jobs or os.cpu_count() or 1, log)
    try:
        with _progress("variants") as progress:
            result = run.run_sweep(spec, definition, output, engine, options, log,
                                   progress or (lambda _d, _t: None))
    except SweepError as exc:
        raise click.UsageError(str(exc)) from None
    finally:
        engine.close()
    counts = ", ".join(f"{result.count(s)} {s}" for s in ("ok", "failed", "invalid", "excluded"))
    click.echo(f"{len(result.rows)} variants ({counts}; {result.reused} reused) in "
               f"{result.seconds:.1f} s; Pareto front: {len(result.front)} variant(s)")
    click.echo(f"wrote {len(result.files)} files to {output}:")
    for name in result.files:
        click.echo(f"  {name}")


def _on_scheduler(scheduler: str, fn, args: list[tuple]) -> list:
    from boomtool.adapters.sweep.engines import DaskEngine

    engine = DaskEngine(scheduler, log=lambda line: click.echo(line, err=True))
    try:
        with _progress("variants") as progress:
            return engine.map(fn, args, progress or (lambda _d, _t: None))
    finally:
        engine.close()


def _load_for_fit(path: Path):
    from boomtool.adapters.io.loader import load_spec

    boom = load_spec(path)
    if boom.lift is None:
        raise LibraryError(f"{path}: lift: is required to fit a schedule (cylinders or torque "
                           f"curves, extension force, link masses)")
    return boom


def _design_speed(text: str | None, boom=None) -> float | str | None:
    """--design-speed: a tip speed in m/s, 'none', or (not given) the spec's fastest cycle
    (``boom``'s, else the pipeline's "auto")."""
    from boomtool.app.pipeline import AUTO
    from boomtool.core.fit import default_design_speed

    if text is None:
        return default_design_speed(boom) if boom is not None else AUTO
    if text.strip().lower() == "none":
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (0 < value < 100):
        raise click.BadParameter(f"{text!r}: must be a tip speed in m/s, 0 < V < 100, or none",
                                 param_hint="--design-speed")
    return value


def _parse_speeds(text: str) -> tuple[float, ...]:
    if not text.strip():
        return ()
    try:
        speeds = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise click.BadParameter(f"{text!r} is not a comma-separated list of speeds in m/s",
                                 param_hint="--tradeoff") from None
    if not all(0 < v < 100 for v in speeds):
        raise click.BadParameter("speeds must be in m/s, 0 < V < 100", param_hint="--tradeoff")
    return speeds


class _progress:
    """A progress bar on stderr when it is a terminal; a no-op callback otherwise."""

    def __init__(self, label: str):
        self.label = label
        self.bar: Any = None

    def __enter__(self):
        if not sys.stderr.isatty():
            return None
        self.bar = click.progressbar(length=1, label=self.label, file=sys.stderr)
        self.bar.__enter__()

        def update(done: int, total: int) -> None:
            self.bar.length = total
            self.bar.update(done - self.bar.pos)

        return update

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.__exit__(*exc)


def _terminate(signum: int, _frame: object) -> None:
    """SIGTERM/SIGHUP as an exception, so staging and temporary folders are cleaned up on the
    way out (as for Ctrl-C); exit status 128 + signal number, as the shell reports it."""
    raise SystemExit(128 + signum)


def main() -> None:
    """Console-script entry point. Temporary files of this run (compiler builds, check's
    exports, the compilers' own temporaries) go into one private folder in the system temp
    folder, removed on the way out whatever the way (also Ctrl-C, SIGTERM, SIGHUP, and children
    killed hard)."""
    import shutil
    import signal
    import tempfile

    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _terminate)
    run_tmp = tempfile.mkdtemp(prefix="boomtool-run-")
    os.environ["TMPDIR"] = tempfile.tempdir = run_tmp
    try:
        cli()
    except BrokenPipeError:  # output piped into e.g. `head`: stop quietly, as Unix tools do
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        sys.exit(1)
    finally:
        shutil.rmtree(run_tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
