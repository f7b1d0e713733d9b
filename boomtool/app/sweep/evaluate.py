"""One variant of a sweep, evaluated: validate, fit, simulate, lower bound, check gates.

:func:`evaluate_variant` is the unit of work every engine runs (a module-level function of
picklable arguments). It never raises: a variant that fails validation, fitting or simulation
becomes a row with ``status`` and ``error`` set, so one bad variant never stops a sweep.

Per variant (``stages`` may leave out ``bound`` and ``check``):

1. the base mapping with the variant's values set -> :func:`spec_from_mapping` (validation);
2. circles fitted at the cycles' design speed (the fastest standard cycle) on a ``grid`` x
   ``grid`` capacity map, as ``check`` maps (:data:`boomtool.core.gates.MAP_GRID`, 29 extensions);
3. the standard cycles simulated with the fitted schedule (exact saturation);
4. the schedule-free lower bound of each cycle (:func:`cycle_schedule_free_bound`);
5. ``check``'s gates: the fitted spec written to a temporary YAML and passed to
   :func:`boomtool.app.check.check_variant` (its public per-variant evaluation, not a copy).

What is shared between variants is cached per process, keyed by the inputs it depends on: the
capacity map and the fit (geometry, joints, lift, grid, design speed) and each cycle's bound
(geometry, joints, hydraulics, lift, cycle, start extension): a sweep over cylinder sizes computes
each geometry's bounds once. Stage timings (wall seconds) go into ``row["_timing"]``, the
variant's CPU seconds of this process into ``row["_cpu_s"]`` (not into the table: the table is
deterministic, timings are not).
"""

from __future__ import annotations

import copy
import math
import tempfile
import time
import traceback
from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from boomtool.core.errors import BoomtoolError, SpecError, SweepError
from boomtool.core.spec import BoomSpec, Geometry, JointSpec, Metadata
from boomtool.core.sweep.rows import FIGURE_COLUMNS
from boomtool.core.sweep.space import Variant

if TYPE_CHECKING:
    from boomtool.core.fit import RatioStats
    from boomtool.core.spec import ScheduleSpec

STAGES: tuple[str, ...] = ("bound", "check")
CACHE_SIZE = 64


@dataclass(frozen=True)
class SweepContext:
    """What every variant shares: the base spec's parsed mapping and source name, the URDF
    base geometry/joints (``geometry.urdf`` specs), the fit grid, the stages to run and the
    check criteria (:class:`boomtool.app.check.Criteria`, None for the defaults)."""

    mapping: Mapping
    source: str
    base_geometry: Geometry | None = None
    base_joints: Mapping[str, JointSpec] | None = None
    grid: int = 120
    nd3: int = 29
    stages: tuple[str, ...] = STAGES
    criteria: Any = None  # boomtool.app.check.Criteria (imported lazily) or None
    keep_spec: bool = True


#: Per-process caches (kind -> key -> value), shared by every variant this process evaluates.
T = TypeVar("T")
_CACHE: dict[str, OrderedDict] = {}


# ------------------------------------------------------------------ mapping keys

def _walk(mapping: Mapping, key: str) -> tuple[Any, Any]:
    """(container, last part) of ``key`` in ``mapping``; SweepError naming the missing part."""
    node: Any = mapping
    parts = key.split(".")
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise SweepError(f"--vary {key}: {'.'.join(parts[:depth + 1])}: no such list "
                                 f"item (the list has {len(node)})")
            index: str | int = int(part)
        elif isinstance(node, Mapping):
            if part not in node:
                raise SweepError(f"--vary {key}: {'.'.join(parts[:depth + 1])}: not in the "
                                 f"spec (the key must exist there, with its unit as spelled "
                                 f"in the file)")
            index = part
        else:
            raise SweepError(f"--vary {key}: {'.'.join(parts[:depth])} is not a section")
        if last:
            return node, index
        node = node[index]
    raise SweepError(f"--vary {key}: empty key")  # unreachable: keys are checked non-empty


def spec_value(mapping: Mapping, key: str) -> float:
    """The number at ``key`` in the spec mapping; SweepError if absent or not a number."""
    container, index = _walk(mapping, key)
    value = container[index]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SweepError(f"{key}: {value!r} is not a number (only numeric keys can be varied)")
    return float(value)


def with_values(mapping: Mapping, values: Mapping[str, float]) -> dict:
    """A deep copy of ``mapping`` with each key set to its value (ints kept int if whole)."""
    out = copy.deepcopy(dict(mapping))
    for key, value in values.items():
        container, index = _walk(out, key)
        old = container[index]
        if isinstance(old, bool) or not isinstance(old, int | float):
            raise SweepError(f"{key}: {old!r} is not a number (only numeric keys can be "
                             f"varied)")
        container[index] = int(value) if isinstance(old, int) and float(value).is_integer() \
            else float(value)
    return out


# ------------------------------------------------------------------ caches

#: Cache hits per kind in this process since the last :func:`take_cache_hits`.
_HITS: dict[str, int] = {}


def take_cache_hits() -> dict[str, int]:
    """The cache hits counted since the last call (and reset the count)."""
    hits = dict(_HITS)
    _HITS.clear()
    return hits


def _cached(kind: str, key: str, compute: Callable[[], T]) -> T:
    store = _CACHE.setdefault(kind, OrderedDict())
    if key in store:
        store.move_to_end(key)
        _HITS[kind] = _HITS.get(kind, 0) + 1
        return store[key]
    value = compute()
    store[key] = value
    if len(store) > CACHE_SIZE:
        store.popitem(last=False)
    return value


def design_speed(spec: BoomSpec) -> float:
    """The cycles' design speed [m/s]: the fastest standard cycle's tip speed."""
    from boomtool.core.cycles import standard_cycles

    return max(c.speed for c in standard_cycles(spec))


# ------------------------------------------------------------------ one variant

def evaluate_variant(ctx: SweepContext, variant: Variant, derived: Mapping[str, float]
                     | None = None) -> dict:
    """The table row of ``variant`` (see the module doc); never raises."""
    row: dict = {"variant": variant.index, **variant.as_dict(), **(derived or {}),
                 "status": "ok", "error": ""}
    row.update(dict.fromkeys(FIGURE_COLUMNS, math.nan))
    row["check_passed"] = None
    timing: dict[str, float] = {}
    row["_timing"] = timing
    row["_spec_yaml"] = ""
    stage = {"name": "validate"}
    take_cache_hits()
    cpu0 = time.process_time()
    try:
        t0 = time.perf_counter()
        spec = _variant_spec(ctx, variant)
        timing["validate"] = time.perf_counter() - t0
        _evaluate(ctx, spec, row, timing, stage)
    except SpecError as exc:
        row["status"] = "invalid"
        row["error"] = "; ".join(str(p) for p in exc.problems)
    except _StageError as exc:
        row["status"], row["error"] = "failed", str(exc)
    except BoomtoolError as exc:
        row["status"], row["error"] = "failed", f"{stage['name']}: {exc}"
    except Exception as exc:  # a bug must not stop thousands of variants; keep its trace
        row["status"] = "failed"
        where = traceback.extract_tb(exc.__traceback__)[-1]
        row["error"] = (f"{stage['name']}: internal error {type(exc).__name__}: {exc} "
                        f"({Path(where.filename).name}:{where.lineno})")
    row["_cache_hits"] = take_cache_hits()
    row["_cpu_s"] = time.process_time() - cpu0
    return row


class _StageError(BoomtoolError):
    """A variant's stage failed; the row records the stage and the message."""


def _variant_spec(ctx: SweepContext, variant: Variant) -> BoomSpec:
    from boomtool.adapters.io.mapping import spec_from_mapping

    mapping = with_values(ctx.mapping, variant.as_dict())
    spec = spec_from_mapping(mapping, f"{ctx.source} [variant {variant.index}]",
                             base_geometry=ctx.base_geometry, base_joints=ctx.base_joints)
    meta = spec.metadata
    return replace(spec, metadata=Metadata(f"{meta.name}-v{variant.index:04d}",
                                           meta.manufacturer, meta.variant, meta.notes))


def _evaluate(ctx: SweepContext, spec: BoomSpec, row: dict, timing: dict[str, float],
              stage: dict[str, str]) -> None:
    """Fill ``row`` stage by stage; ``stage["name"]`` names the one running (for errors)."""
    from boomtool.core.cycles import standard_cycles
    from boomtool.core.kinematics import workspace_envelope

    row["reach_m"] = float(workspace_envelope(spec.geometry, spec.joints).r_max)
    speed = design_speed(spec)
    row["design_speed_m_per_s"] = speed
    if spec.lift is None:
        raise _StageError("fit: the spec has no lift: section (cylinders or torque curves, "
                          "extension force, link masses); nothing to fit")
    stage["name"] = "fit"
    t0 = time.perf_counter()
    fitted = _fit(ctx, spec, speed)
    timing["fit"] = time.perf_counter() - t0
    spec = replace(spec, schedule=fitted.schedule)
    row["capacity_mean"], row["capacity_p5"], row["capacity_min"] = (
        fitted.stats.mean, fitted.stats.p5, fitted.stats.min)
    row["max_gradient"] = fitted.max_gradient
    if ctx.keep_spec:
        from boomtool.adapters.io.loader import spec_to_yaml

        row["_spec_yaml"] = spec_to_yaml(spec, header=f"{spec.name}: variant of {ctx.source} "
                                                      f"written by boomtool sweep")
    cycles = standard_cycles(spec)
    stage["name"] = "simulate"
    t0 = time.perf_counter()
    errors = []
    total = 0.0
    from boomtool.core.rating import datasheet_figures
    from boomtool.core.simulate import simulate_cycle

    series = []
    for cycle in cycles:
        try:
            run = simulate_cycle(spec, cycle)
            total += run.time_s
            series.append(run.series)
        except BoomtoolError as exc:
            errors.append(f"simulate {cycle.name}: {exc}")
    timing["simulate"] = time.perf_counter() - t0
    row["cycle_time_s"] = math.nan if errors else total
    stage["name"] = "datasheet"
    t0 = time.perf_counter()
    row.update(datasheet_figures(spec, series))
    timing["datasheet"] = time.perf_counter() - t0
    if "bound" in ctx.stages:
        stage["name"] = "bound"
        t0 = time.perf_counter()
        bound = 0.0
        for cycle in cycles:
            try:
                b = _bound(ctx, spec, cycle)
            except BoomtoolError as exc:
                b = (False, math.inf, str(exc))
            if not b[0]:
                errors.append(f"bound {cycle.name}: {b[2]}")
            bound += b[1]
        timing["bound"] = time.perf_counter() - t0
        row["lower_bound_s"] = bound if math.isfinite(bound) else math.nan
        if math.isfinite(row["cycle_time_s"]) and bound > 0 and math.isfinite(bound):
            row["bound_ratio"] = row["cycle_time_s"] / bound
    if "check" in ctx.stages:
        stage["name"] = "check"
        t0 = time.perf_counter()
        try:
            _check(ctx, spec, row)
        except BoomtoolError as exc:
            errors.append(f"check: {exc}")
        timing["check"] = time.perf_counter() - t0
    if errors:
        row["status"], row["error"] = "failed", "; ".join(errors)


@dataclass(frozen=True)
class _Fitted:
    schedule: ScheduleSpec | None
    stats: RatioStats
    max_gradient: float


def _fit(ctx: SweepContext, spec: BoomSpec, speed: float) -> _Fitted:
    from boomtool.core.fit import fit

    key = repr((spec.geometry, sorted(spec.joints.items()), spec.lift, ctx.grid, ctx.nd3,
                speed))

    def compute() -> _Fitted:
        result = fit(spec, "circles", speed, grid=ctx.grid, nd3=ctx.nd3)
        return _Fitted(result.spec.schedule, result.capacity_ratio, result.max_gradient)

    return _cached("fit", key, compute)


def _bound(ctx: SweepContext, spec: BoomSpec, cycle) -> tuple[bool, float, str]:
    """(feasible, the cycle's schedule-free bound [s] (inf if infeasible), message)."""
    from boomtool.core.bounds import cycle_schedule_free_bound, simulator_start_d3

    start = simulator_start_d3(spec, cycle)
    start_key = start if isinstance(start, str) else round(float(start), 9)
    # everything the bound reads: the lift section too, whose cylinders set the joints' oil
    # displacement under a pump (without it a bore sweep hit another bore's bound, and the
    # table depended on which process had evaluated what: issue 31)
    key = repr((spec.geometry, sorted(spec.joints.items()), spec.hydraulics, spec.lift, cycle,
                start_key))

    def compute() -> tuple[bool, float, str]:
        b = cycle_schedule_free_bound(spec, cycle, start_d3=start)
        return b.feasible, float(b.time_s), b.message

    return _cached("bound", key, compute)


def _check(ctx: SweepContext, spec: BoomSpec, row: dict) -> None:
    from boomtool.adapters.io.loader import save_spec
    from boomtool.app import check as gating

    criteria = ctx.criteria if ctx.criteria is not None else gating.Criteria()
    with tempfile.TemporaryDirectory(prefix="boomtool-sweep-") as tmp:
        path = Path(tmp) / f"{spec.name}.yaml"
        save_spec(spec, path)
        result = gating.check_variant(str(path), criteria)
    for g in result.gates:
        row[f"gate.{g.gate}"] = math.nan if g.value is None else float(g.value)
        row[f"pass.{g.gate}"] = g.passed
    row["check_passed"] = bool(result.passed)
    if result.scenarios:  # the battery in two columns: how many runs fail, and which
        bad = [s for s in result.scenarios if not s["passed"]]
        row["scenarios_failed"] = len(bad)
        row["scenario_failures"] = "; ".join(
            f"{s['scenario']} [{s['plant']}]: {', '.join(s['failed']) or s['error']}"
            for s in bad)
    failed = [f"{g.gate}: {g.message}" for g in result.gates if g.passed is False]
    if failed:
        row["check_failures"] = "; ".join(failed)
