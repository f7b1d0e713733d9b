"""A whole sweep: variants (grid or ``--optimize``), the engine, the table, the Pareto front,
the best specs and the report.

DIR/table.parquet, DIR/table.csv   one row per variant (:mod:`boomtool.adapters.sweep.table`)
DIR/front.csv                      the Pareto front's rows over the objectives
DIR/best/<name>.yaml               the front's specs with their fitted schedules (up to --best)
DIR/report.html, DIR/report.pdf    the sweep report with the trade-off plots
DIR/rows.jsonl                     the journal --resume reads
DIR/timings.json                   where the time went (per stage; not deterministic)
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from boomtool.adapters.sweep.sweepfile import SweepDefinition
from boomtool.adapters.sweep.table import Journal, columns, csv_text, write_table
from boomtool.app.sweep.evaluate import STAGES, SweepContext, evaluate_variant, spec_value
from boomtool.core.sweep.pareto import Objective, pareto_front
from boomtool.core.sweep.space import (
    SweepError,
    Variant,
    broken_constraints,
    derived_values,
    grid_variants,
)
from boomtool.core.version import __version__

Log = Callable[[str], None]
Progress = Callable[[int, int], None]
#: Default budget of variants a sweep evaluates (``--max-variants`` raises it): a variant's fit,
#: cycles, bound and check take 2-20 s of CPU, so 10,000 are a day's work on 2 cores.
MAX_VARIANTS = 10_000


@dataclass(frozen=True)
class SweepOptions:
    """How to run: fit grid, stages (``bound``, ``check``), check criteria, --resume,
    --optimize (seed, popsize, generations), how many best specs to write, report formats."""

    grid: int = 120
    stages: tuple[str, ...] = STAGES
    criteria: object = None
    resume: bool = False
    optimize: bool = False
    seed: int = 0
    popsize: int = 5
    generations: int = 8
    best: int = 5
    report: tuple[str, ...] = ("html", "pdf")
    max_variants: int = MAX_VARIANTS


@dataclass(frozen=True)
class SweepResult:
    out_dir: Path
    rows: tuple[dict, ...]
    columns: tuple[str, ...]
    front: tuple[int, ...]
    files: tuple[str, ...]
    reused: int
    evaluated: int
    seconds: float
    stage_seconds: dict

    def count(self, status: str) -> int:
        return sum(r["status"] == status for r in self.rows)


def load_base(spec_path: Path) -> SweepContext:
    """The base spec's mapping (and its URDF geometry), validated once up front."""
    from boomtool.adapters.io import urdf
    from boomtool.adapters.io.loader import YAML_SUFFIXES, load_spec
    from boomtool.adapters.io.yaml_spec import read_yaml

    spec_path = Path(spec_path)
    if spec_path.suffix.lower() not in YAML_SUFFIXES:
        raise SweepError(f"{spec_path}: a sweep starts from a YAML spec (with lift: data), "
                         f"not {spec_path.suffix or 'a file without extension'}")
    load_spec(spec_path)  # SpecError (exit 1) for an invalid base spec
    data: Any = read_yaml(spec_path)  # a mapping: load_spec accepted it
    base_geometry = base_joints = None
    ref = data.get("geometry", {}).get("urdf") if isinstance(data.get("geometry"), dict) else None
    if isinstance(ref, str):
        boom = urdf.read_urdf(spec_path.parent / ref if not Path(ref).is_absolute() else
                              Path(ref))
        base_geometry, base_joints = boom.geometry, boom.joints
    return SweepContext(data, str(spec_path), base_geometry, base_joints)


def variant_key(ctx: SweepContext, values: Sequence[tuple[str, float]]) -> str:
    """A hash of everything that decides a variant's row (base spec, URDF base, grid, stages,
    criteria, values, boomtool version): --resume reuses a journal row only on a match."""
    payload = json.dumps([ctx.mapping, repr(ctx.base_geometry), repr(ctx.base_joints),
                          ctx.grid, ctx.nd3, list(ctx.stages), repr(ctx.criteria),
                          [list(v) for v in values], __version__], sort_keys=True, default=str)
    return hashlib.sha256(payload.encode()).hexdigest()[:24]


def _lookup(ctx: SweepContext, values: Mapping[str, float]) -> Callable[[str], float]:
    def look(name: str) -> float:
        if name in values:
            return values[name]
        try:
            return spec_value(ctx.mapping, name)
        except SweepError as exc:
            raise SweepError(f"{exc} (in a derived value or constraint)") from None
    return look


def _failed_row(variant: Variant, derived: Mapping[str, float], error: str,
                status: str = "failed") -> dict:
    """A row with no figures: ``status`` and ``error`` say why."""
    from boomtool.app.sweep.evaluate import FIGURE_COLUMNS

    row = {"variant": variant.index, **variant.as_dict(), **derived, "status": status,
           "error": error}
    row.update(dict.fromkeys(FIGURE_COLUMNS, math.nan))
    row["check_passed"] = None
    row["_timing"], row["_spec_yaml"] = {}, ""
    return row


class _Runner:
    """Evaluates batches of variants with the journal: reuse, constraints, the engine."""

    def __init__(self, ctx: SweepContext, definition: SweepDefinition, engine, journal: Journal,
                 reuse: dict[str, dict], progress: Progress):
        self.ctx, self.definition, self.engine = ctx, definition, engine
        self.journal, self.reuse, self.progress = journal, reuse, progress
        self.rows: dict[int, dict] = {}
        self.reused = self.evaluated = 0
        self.done = self.total = 0

    def run(self, variants: Sequence[Variant]) -> list[dict]:
        todo = []
        for v in variants:
            values = v.as_dict()
            look = _lookup(self.ctx, values)
            derived = derived_values(self.definition.derived, look)
            key = variant_key(self.ctx, v.values)

            def look_all(name: str, derived: dict = derived, look: Callable = look) -> float:
                return derived[name] if name in derived else look(name)

            row: dict[str, Any]
            if key in self.reuse:
                row = dict(self.reuse[key], variant=v.index, _timing={}, _cache_hits={})
                self.reused += 1
            elif broken := broken_constraints(self.definition.constraints, look_all):
                row = _failed_row(v, derived, "constraint broken: " + "; ".join(broken),
                                  "excluded")
            else:
                todo.append((v, derived, key))
                continue
            row["_key"] = key
            self.journal.append(row)
            self.rows[v.index] = row
        self.total += len(variants)
        self.done += len(variants) - len(todo)
        self.progress(self.done, self.total)
        keys = {v.index: key for v, _, key in todo}

        def arrived(_i: int, row: dict) -> None:
            row["_key"] = keys[row["variant"]]
            if not row.get("_transient"):  # a lost task is tried again by --resume
                self.journal.append(row)
            self.rows[row["variant"]] = row
            self.done += 1
            self.progress(self.done, self.total)

        def lost(i: int, exc: BaseException) -> dict:
            v, derived, _ = todo[i]
            row = _failed_row(v, derived, f"engine: the task failed: {type(exc).__name__}: "
                                          f"{exc}")
            row["_transient"] = True
            return row

        self.engine.map(evaluate_variant, [(self.ctx, v, d) for v, d, _ in todo],
                        on_item=arrived, on_failure=lost)
        self.evaluated += len(todo)
        return [self.rows[v.index] for v in variants]


def run_sweep(spec_path: Path, definition: SweepDefinition, out_dir: Path, engine,
              options: SweepOptions = SweepOptions(), log: Log = lambda _: None,
              progress: Progress = lambda _d, _t: None) -> SweepResult:
    """Run the sweep into ``out_dir`` (see the module doc); returns its rows and files."""
    t_start = time.perf_counter()
    if not definition.varies:
        raise SweepError("nothing to vary: give --vary KEY=a:b:n or a sweep file with vary:")
    ctx = replace(load_base(spec_path), grid=options.grid, stages=options.stages,
                  criteria=options.criteria)
    for v in definition.varies:
        spec_value(ctx.mapping, v.key)  # every key exists and is a number
    check_objectives(definition, options, base_datasheet_columns(ctx))
    size = planned_variants(definition, options)
    if size > options.max_variants:
        how = ("max(5, popsize x keys) x (generations + 1)" if options.optimize
               else " x ".join(str(len(v.values)) for v in definition.varies))
        raise SweepError(f"the sweep would evaluate {size:,} variants ({how}); the budget is "
                         f"{options.max_variants:,}: use fewer values, or raise it with "
                         f"--max-variants")
    out_dir = Path(out_dir)
    journal = Journal(out_dir)
    previous = journal.load() if options.resume else {}
    runner = _Runner(ctx, definition, engine, journal, previous, progress)
    journal.start([])
    if options.optimize:
        rows = _optimise(runner, definition, options)
    else:
        log(f"{size} variant(s) of {spec_path} on the {engine.description}")
        rows = runner.run(grid_variants(definition.varies))
    rows = sorted(rows, key=lambda r: r["variant"])
    inputs = [v.key for v in definition.varies]
    derived = [d.name for d in definition.derived]
    cols = columns(rows, inputs, derived)
    files = [str(p.relative_to(out_dir)) for p in write_table(out_dir, "table", rows, cols)]
    ok_rows = [r for r in rows if r["status"] == "ok"]
    front_pos = pareto_front(ok_rows, definition.objectives)
    front = [ok_rows[i] for i in front_pos]
    from boomtool.adapters.io.files import write_atomic

    write_atomic(out_dir / "front.csv", csv_text(front, cols))
    files.append("front.csv")
    files += _write_best(out_dir, front, definition.objectives, options.best)
    stage_seconds: dict[str, float] = {}
    hits: dict[str, int] = {}
    cpu = sum(r.get("_cpu_s") or 0.0 for r in rows)
    for r in rows:
        for stage, seconds in (r.get("_timing") or {}).items():
            stage_seconds[stage] = stage_seconds.get(stage, 0.0) + seconds
        for kind, n in (r.get("_cache_hits") or {}).items():
            hits[kind] = hits.get(kind, 0) + n
    seconds = time.perf_counter() - t_start
    result = SweepResult(out_dir, tuple(rows), tuple(cols),
                         tuple(r["variant"] for r in front), tuple(files), runner.reused,
                         runner.evaluated, seconds, stage_seconds)
    timings = {"engine": engine.description, "wall_s": seconds, "evaluated": runner.evaluated,
               "reused": runner.reused, "stage_s": stage_seconds, "cache_hits": hits,
               "worker_cpu_s": cpu}
    write_atomic(out_dir / "timings.json", json.dumps(timings, indent=2) + "\n")
    files.append("timings.json")
    if options.report:
        from boomtool.adapters.sweep.report import write_sweep_reports

        files += write_sweep_reports(result, definition, spec_path, options.report)
    return replace(result, files=tuple(sorted(files)))


def planned_variants(definition: SweepDefinition, options: SweepOptions) -> int:
    """How many variants the sweep evaluates at most: the grid's size, or the optimiser's
    max(5, popsize x keys) x (generations + 1)."""
    if options.optimize:
        return max(5, options.popsize * len(definition.varies)) * (options.generations + 1)
    return math.prod(len(v.values) for v in definition.varies)


def base_datasheet_columns(ctx: SweepContext) -> tuple[str, ...]:
    """The data-sheet columns of the base spec (:func:`boomtool.core.rating.datasheet_columns`:
    its chart's reaches), as every variant's row has them."""
    from boomtool.adapters.io.mapping import spec_from_mapping
    from boomtool.core.rating import datasheet_columns

    base = spec_from_mapping(ctx.mapping, ctx.source, base_geometry=ctx.base_geometry,
                             base_joints=ctx.base_joints)
    return datasheet_columns(base)


def check_objectives(definition: SweepDefinition, options: SweepOptions,
                     datasheet: Sequence[str] = ()) -> None:
    """SweepError unless every objective names a numeric column of the table (before any
    work: ``min:status`` or ``max:__class__`` would give an empty front); ``datasheet``: the
    base spec's data-sheet columns."""
    from boomtool.core.gates import GATES
    from boomtool.core.sweep.pareto import check_objective_columns
    from boomtool.core.sweep.rows import FIGURE_COLUMNS

    numeric = [*(v.key for v in definition.varies), *(d.name for d in definition.derived),
               *(c for c in FIGURE_COLUMNS if c != "check_passed"), *datasheet]
    if "check" in options.stages:
        numeric += [f"gate.{g}" for g in GATES]
    check_objective_columns(definition.objectives, numeric)


def _optimise(runner: _Runner, definition: SweepDefinition, options: SweepOptions
              ) -> list[dict]:
    from boomtool.core.sweep.optimize import PENALTY, optimise

    objective: Objective = definition.objectives[0]
    counter = [0]

    def evaluate(points: list[tuple[tuple[str, float], ...]]) -> list[float]:
        variants = []
        for values in points:
            variants.append(Variant(counter[0], values))
            counter[0] += 1
        costs = []
        for row in runner.run(variants):
            value = row.get(objective.column)
            ok = (row["status"] == "ok" and isinstance(value, int | float)
                  and math.isfinite(value))
            costs.append(objective.cost(float(value)) if ok and value is not None else PENALTY)
        return costs

    optimise(definition.varies, evaluate, seed=options.seed, popsize=options.popsize,
             generations=options.generations)
    return list(runner.rows.values())


def _write_best(out_dir: Path, front: list[dict], objectives: Sequence[Objective],
                best: int) -> list[str]:
    """The front's specs (with their fitted schedules), best first by the first objective."""
    from boomtool.adapters.io.files import write_atomic

    first = objectives[0]
    ranked = sorted((r for r in front if r.get("_spec_yaml")),
                    key=lambda r: (first.cost(r[first.column]), r["variant"]))[:best]
    names = []
    for r in ranked:
        name = f"best/variant-{r['variant']:04d}.yaml"
        write_atomic(out_dir / name, r["_spec_yaml"])
        names.append(name)
    return names
