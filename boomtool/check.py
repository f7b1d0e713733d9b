"""``boomtool check``: CI gates for boom variants.

Gates per variant, each with a measured value and a threshold:

==================  ==========================================================================
``valid``           the spec loads (every problem listed on failure)
``capacity_mean``   mean capacity ratio of the variant's schedule over the workspace >= threshold
``capacity_p5``     its 5th percentile >= threshold
``cycles``          every standard cycle completes
``slowdown``        each segment's time / ideal time − 1 <= threshold
``joint_limits``    no joint speed above its limit, no position outside its limits, at any step
``singularity``     no step with the jib stretched/folded (singular flag)
``export``          the C export's back-to-back verification passes
``table_error``     the exported d3 tables' error bound against the schedule [mm] <= threshold
==================  ==========================================================================

A variant without a schedule is fitted first (circles); one without lift data fails the capacity
gates (there is nothing to measure). Thresholds: :data:`DEFAULT_THRESHOLDS`, overridden by a
criteria file globally (``defaults:``) or per variant name (``variants: {name: {...}}``), where
``gates: {export: false}`` turns a gate off for that variant.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from boomtool.cycles import standard_cycles
from boomtool.errors import BoomtoolError, SpecError, printable
from boomtool.simulate import simulate_cycle
from boomtool.spec import JOINT_NAMES, BoomSpec

GATES: tuple[str, ...] = ("valid", "capacity_mean", "capacity_p5", "cycles", "slowdown",
                          "joint_limits", "singularity", "export", "table_error")
DEFAULT_THRESHOLDS: dict[str, float] = {
    "capacity_mean": 0.85,   # mean capacity ratio, at least
    "capacity_p5": 0.50,     # 5th percentile of the capacity ratio, at least
    "slowdown": 0.25,        # segment time / ideal − 1, at most
    "joint_limits": 1e-6,    # relative excess of a speed or position limit, at most
    "singularity": 0.0,      # seconds with the singular flag raised, at most
    "table_error_mm": 10.0,  # d3 error bound of the exported tables (default export), at most
}
MAP_GRID = 120


class CriteriaError(BoomtoolError):
    """A criteria file that breaks its rules."""


@dataclass(frozen=True)
class Criteria:
    defaults: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_THRESHOLDS))
    variants: dict[str, dict] = field(default_factory=dict)

    def for_variant(self, name: str) -> tuple[dict[str, float], dict[str, bool]]:
        thresholds = dict(self.defaults)
        enabled = dict.fromkeys(GATES, True)
        override = self.variants.get(name, {})
        for key, value in override.items():
            if key == "gates":
                enabled.update(value)
            else:
                thresholds[key] = value
        return thresholds, enabled


def criteria_from_mapping(data: object, source: str) -> Criteria:
    """Validate a parsed criteria file: {defaults: {...}, variants: {name: {...}}}."""
    if data is None:
        return Criteria()
    if not isinstance(data, Mapping):
        raise CriteriaError(f"{source}: must be a mapping with defaults and/or variants")
    unknown = set(data) - {"defaults", "variants"}
    if unknown:
        raise CriteriaError(f"{source}: {sorted(unknown)[0]}: unknown key; valid keys: "
                            f"defaults, variants")
    defaults = dict(DEFAULT_THRESHOLDS)
    defaults.update(_thresholds(_section(data, "defaults", source), f"{source}: defaults"))
    variants = {}
    for name, item in _section(data, "variants", source).items():
        where = f"{source}: variants.{name}"
        if not isinstance(item, Mapping):
            raise CriteriaError(f"{where}: must be a mapping of thresholds and gates")
        entry = _thresholds({k: v for k, v in item.items() if k != "gates"}, where)
        if "gates" in item:
            gates = item["gates"]
            if not isinstance(gates, Mapping) or any(
                    g not in GATES or not isinstance(v, bool) for g, v in gates.items()):
                raise CriteriaError(f"{where}.gates: must map gate names ({', '.join(GATES)}) "
                                    f"to true or false")
            entry["gates"] = dict(gates)
        variants[str(name)] = entry
    return Criteria(defaults, variants)


def _section(data: Mapping, key: str, source: str) -> Mapping:
    """``data[key]`` if it is a mapping ({} if absent or empty); CriteriaError otherwise."""
    value = data.get(key)
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        kind = {list: "a list", str: "a string"}.get(type(value), type(value).__name__)
        raise CriteriaError(f"{source}: {key}: must be a mapping "
                            f"({'threshold: value' if key == 'defaults' else 'variant: {...}'}),"
                            f" not {kind}")
    return value


def _thresholds(data: Mapping, where: str) -> dict[str, float]:
    out = {}
    for key, value in data.items():
        if key not in DEFAULT_THRESHOLDS:
            raise CriteriaError(f"{where}.{key}: unknown threshold; valid: "
                                f"{', '.join(DEFAULT_THRESHOLDS)}")
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
                value) or value < 0:
            raise CriteriaError(f"{where}.{key}: {value!r}: must be a finite number >= 0")
        out[key] = float(value)
    return out


@dataclass(frozen=True)
class GateResult:
    """One gate: passed (None when turned off), measured value and threshold (None where a gate
    is pass/fail only), and a message naming both on failure."""

    gate: str
    passed: bool | None
    value: float | None
    threshold: float | None
    message: str = ""


@dataclass(frozen=True)
class VariantResult:
    variant: str
    path: str
    gates: tuple[GateResult, ...]

    @property
    def passed(self) -> bool:
        return all(g.passed is not False for g in self.gates)


def _gate(name: str, ok: bool, value: float | None, threshold: float | None,
          message: str) -> GateResult:
    return GateResult(name, bool(ok), value, threshold, "" if ok else message)


def check_variant(path: str, criteria: Criteria) -> VariantResult:
    """Run every gate on the spec at ``path`` (a module-level function: picklable for --jobs)."""
    from boomtool.io.loader import load_spec

    name = Path(path).stem
    try:
        spec = load_spec(path)
    except SpecError as exc:
        return invalid_variant(path, f"{len(exc.problems)} problem(s): " + "; ".join(
            str(p) for p in exc.problems[:3]), float(len(exc.problems)))
    except BoomtoolError as exc:
        return invalid_variant(path, str(exc))
    name = spec.name
    thresholds, enabled = criteria.for_variant(name)
    results = [GateResult("valid", True, None, None)]
    spec, fit_note = _with_schedule(spec)
    results += _capacity_gates(spec, thresholds, fit_note)
    results += _cycle_gates(spec, thresholds)
    results += _export_gates(spec, thresholds)
    final = []
    for gate in results:
        if not enabled.get(gate.gate, True):
            final.append(GateResult(gate.gate, None, gate.value, gate.threshold, "turned off"))
        else:
            final.append(gate)
    return VariantResult(name, str(path), tuple(final))


def invalid_variant(path: str, message: str, problems: float | None = None,
                    name: str | None = None) -> VariantResult:
    """The row of a variant that could not be checked: ``valid`` fails with ``message``
    (``problems``: how many), every other gate is not run."""
    gates = [GateResult("valid", False, problems, None, printable(message, limit=2000))]
    gates += [GateResult(g, False, None, None, "not run: the spec is invalid")
              for g in GATES[1:]]
    return VariantResult(printable(name or Path(path).stem), str(path), tuple(gates))


def _with_schedule(spec: BoomSpec) -> tuple[BoomSpec, str]:
    if spec.schedule is not None:
        return spec, ""
    if spec.lift is None:
        return spec, "no schedule and no lift data to fit one"
    from boomtool.fit import fit

    return fit(spec, "circles", grid=MAP_GRID, nd3=29).spec, "schedule fitted by check"


def _capacity_gates(spec: BoomSpec, thresholds: dict[str, float],
                    note: str) -> list[GateResult]:
    if spec.lift is None or spec.schedule is None:
        why = note or "no lift data: the capacity ratio cannot be measured"
        return [GateResult(g, False, None, thresholds[g], why)
                for g in ("capacity_mean", "capacity_p5")]
    from boomtool.fit import capacity_map, ratio_stats, schedule_capacity_ratio
    from boomtool.schedule import make_schedule

    cmap = capacity_map(spec, MAP_GRID, MAP_GRID, 29)
    ratios = schedule_capacity_ratio(spec, cmap, make_schedule(spec.schedule))
    stats = ratio_stats(ratios[np.isfinite(ratios)])
    out = []
    for gate, value in (("capacity_mean", stats.mean), ("capacity_p5", stats.p5)):
        limit = thresholds[gate]
        out.append(_gate(gate, value >= limit, value, limit,
                         f"{gate.replace('_', ' ')} {value:.3f} is below the threshold "
                         f"{limit:.3f}"))
    return out


def _cycle_gates(spec: BoomSpec, thresholds: dict[str, float]) -> list[GateResult]:
    if spec.schedule is None:
        return [GateResult(g, False, None, thresholds.get(g), "no schedule to simulate")
                for g in ("cycles", "slowdown", "joint_limits", "singularity")]
    failures, slow, excess, singular_s = [], (-math.inf, ""), (0.0, ""), 0.0
    cycles = standard_cycles(spec)
    for cycle in cycles:
        try:
            run = simulate_cycle(spec, cycle)
        except BoomtoolError as exc:
            failures.append(str(exc))
            continue
        for seg in run.segments:
            ratio = seg.time_s / seg.ideal_time_s - 1.0
            if ratio > slow[0]:
                slow = (ratio, f"{cycle.name} segment {seg.index + 1}")
            if seg.max_speed_ratio - 1.0 > excess[0]:
                excess = (seg.max_speed_ratio - 1.0, f"{cycle.name} segment {seg.index + 1} "
                                                     f"(speed)")
            singular_s += seg.singular_s
        q = run.series[:, 2:6]
        for i, name in enumerate(JOINT_NAMES):
            joint = spec.joints[name]
            span = joint.upper - joint.lower
            over = max(float(np.max(q[:, i]) - joint.upper), float(joint.lower - np.min(q[:, i])))
            if over / span > excess[0]:
                excess = (over / span, f"{cycle.name}: {name} position")
    out = [_gate("cycles", not failures, float(len(failures)), 0.0,
                 f"{len(failures)} of {len(cycles)} cycle(s) failed: " + "; ".join(failures))]
    if slow[1]:
        out.append(_gate("slowdown", slow[0] <= thresholds["slowdown"], slow[0],
                         thresholds["slowdown"], f"{slow[1]} is {slow[0]:.1%} slower than its "
                         f"ideal time (threshold {thresholds['slowdown']:.1%})"))
    else:
        out.append(GateResult("slowdown", False, None, thresholds["slowdown"],
                              "no segment completed"))
    out.append(_gate("joint_limits", excess[0] <= thresholds["joint_limits"], excess[0],
                     thresholds["joint_limits"], f"{excess[1]}: limit exceeded by "
                     f"{excess[0]:.3g} (threshold {thresholds['joint_limits']:.3g})"))
    out.append(_gate("singularity", singular_s <= thresholds["singularity"], singular_s,
                     thresholds["singularity"], f"the singular flag was raised for "
                     f"{singular_s:.3f} s (threshold {thresholds['singularity']:g} s)"))
    return out


def _export_gates(spec: BoomSpec, thresholds: dict[str, float]) -> list[GateResult]:
    """``export`` (the default C export's verification passes) and ``table_error`` (its d3
    error bound, mm, within the threshold)."""
    limit = thresholds["table_error_mm"]
    if spec.schedule is None:
        return [GateResult(g, False, None, t, "no schedule to export")
                for g, t in (("export", None), ("table_error", limit))]
    from boomtool.export.package import export_c

    with tempfile.TemporaryDirectory(prefix="boomtool-check-") as tmp:
        try:
            res = export_c(spec, Path(tmp), verify=True)
        except BoomtoolError as exc:
            return [GateResult(g, False, None, t, f"export failed: {exc}")
                    for g, t in (("export", None), ("table_error", limit))]
    failed = [c for c in res.verification.checks if not c.passed]
    worst = max((c.worst / c.tolerance if c.tolerance else float(c.worst > 0))
                for c in res.verification.checks)
    tables = res.package.tables
    bound_mm = tables.error_bound_m * 1000.0
    return [
        _gate("export", not failed, worst, 1.0,
              "verification failed: " + "; ".join(
                  f"{c.name}: {c.worst:.3g} > {c.tolerance:.3g}" for c in failed)),
        _gate("table_error", bound_mm <= limit, bound_mm, limit,
              f"d3 table error bound {bound_mm:.2f} mm (grid {tables.r.count} x "
              f"{tables.z.count}, {res.package.table_bytes} bytes) is above the threshold "
              f"{limit:g} mm"),
    ]


def spec_paths(arguments: list[str]) -> list[str]:
    """Files to check: each argument, or for a directory every .yaml/.yml/.urdf in it, less the
    URDFs that a YAML in the same directory takes its geometry from (they are part of that
    variant, not variants of their own)."""
    from boomtool.io.yaml_spec import read_yaml

    out: list[str] = []
    for arg in arguments:
        path = Path(arg)
        if not path.is_dir():
            out.append(str(path))
            continue
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in (".yaml", ".yml", ".urdf"))
        referenced = set()
        for p in files:
            if p.suffix.lower() == ".urdf":
                continue
            try:  # bounded, never blocks on a FIFO; a bad file is reported by its own row
                data = read_yaml(p)
            except (OSError, BoomtoolError):
                continue
            geometry = data.get("geometry") if isinstance(data, dict) else None
            if isinstance(geometry, dict) and isinstance(geometry.get("urdf"), str):
                referenced.add((p.parent / geometry["urdf"]).resolve())
        out += [str(p) for p in files if p.resolve() not in referenced]
    return out


def run_checks(paths: list[str], criteria: Criteria, jobs: int = 1) -> list[VariantResult]:
    """Check every variant, in ``jobs`` processes; results in the order of ``paths``. A variant
    that crashes (an unexpected exception, a worker killed) is one failing row, never the end
    of the run; two variants with the same name fail both (criteria select by name)."""
    if jobs <= 1 or len(paths) <= 1:
        results = [_guarded(check_variant, p, criteria) for p in paths]
    else:
        from concurrent.futures.process import BrokenProcessPool

        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = [pool.submit(_guarded, check_variant, p, criteria) for p in paths]
            results = []
            for path, future in zip(paths, futures, strict=True):
                try:
                    results.append(future.result())
                except BrokenProcessPool:
                    results.append(invalid_variant(path, "the check's worker process died "
                                                         "(out of memory or killed)"))
    return flag_duplicate_names(results)


def _guarded(check, path: str, criteria: Criteria) -> VariantResult:
    """``check(path, criteria)``, with any exception turned into the variant's failing row."""
    try:
        return check(path, criteria)
    except Exception as exc:  # one bad variant must not end the run (the row names the error)
        return invalid_variant(path, f"internal error while checking: {type(exc).__name__}: "
                                     f"{exc}"[:500])


def flag_duplicate_names(results: list[VariantResult]) -> list[VariantResult]:
    """Variants sharing a name fail ``valid`` (criteria files select variants by name)."""
    by_name: dict[str, list[str]] = {}
    for r in results:
        by_name.setdefault(r.variant, []).append(r.path)
    out = []
    for r in results:
        others = [p for p in by_name[r.variant] if p != r.path]
        if not others:
            out.append(r)
            continue
        message = (f"the variant name {r.variant!r} is also used by {', '.join(others)}; "
                   f"give each variant its own metadata.name")
        gates = [GateResult("valid", False, g.value, None, "; ".join(
            m for m in (g.message, message) if m)) if g.gate == "valid" else g for g in r.gates]
        out.append(VariantResult(r.variant, r.path, tuple(gates)))
    return out


def format_table(results: list[VariantResult]) -> str:
    width = max([len(r.variant) for r in results] + [7])
    lines = [f"{'variant':<{width}}  " + "  ".join(f"{g:<17}" for g in GATES) + "  result"]
    for r in results:
        cells = []
        for g in r.gates:
            mark = {True: "ok", False: "FAIL", None: "off"}[g.passed]
            if g.value is None:
                text = mark
            elif g.threshold is None:
                text = f"{mark} {g.value:.3g}"
            else:
                text = f"{mark} {g.value:.3g}/{g.threshold:.3g}"
            cells.append(f"{text:<17}")
        lines.append(f"{r.variant:<{width}}  " + "  ".join(cells) + "  "
                     + ("PASS" if r.passed else "FAIL"))
    failures = [(r.variant, g) for r in results for g in r.gates if g.passed is False]
    for variant, g in failures:
        lines.append(f"  {variant}: {g.gate}: {g.message}")
    return "\n".join(lines)


def to_json(results: list[VariantResult]) -> dict:
    def clean(value: object) -> object:
        if isinstance(value, float) and not math.isfinite(value):
            return None
        return value

    return {"passed": all(r.passed for r in results), "variants": [
        {"variant": r.variant, "path": r.path, "passed": r.passed,
         "gates": [{k: clean(v) for k, v in asdict(g).items()} for g in r.gates]}
        for r in results]}


def junit_failure_text(g: GateResult) -> str:
    """A failed gate's JUnit text: the measured value and threshold where the gate has them
    (never ``None``), then the message."""
    figures = []
    if g.value is not None:
        figures.append(f"measured {g.value:.6g}")
    if g.threshold is not None:
        figures.append(f"threshold {g.threshold:.6g}")
    return ", ".join(figures) + (": " if figures else "") + printable(g.message, limit=4000)


def to_junit(results: list[VariantResult]) -> str:
    """JUnit XML: a testsuite per variant, a testcase per gate (turned-off gates skipped)."""
    root = ET.Element("testsuites", name="boomtool check",
                      tests=str(sum(len(r.gates) for r in results)),
                      failures=str(sum(g.passed is False for r in results for g in r.gates)))
    for r in results:
        suite = ET.SubElement(root, "testsuite", name=printable(r.variant),
                              tests=str(len(r.gates)),
                              failures=str(sum(g.passed is False for g in r.gates)),
                              skipped=str(sum(g.passed is None for g in r.gates)))
        ET.SubElement(suite, "properties")
        for g in r.gates:
            case = ET.SubElement(suite, "testcase", name=g.gate, classname=printable(r.variant))
            if g.passed is False:
                failure = ET.SubElement(case, "failure", message=printable(g.message, 4000),
                                        type="gate")
                failure.text = junit_failure_text(g)
            elif g.passed is None:
                ET.SubElement(case, "skipped", message="gate turned off by the criteria file")
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"
