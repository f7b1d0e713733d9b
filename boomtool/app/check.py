"""``boomtool check``: CI gates for boom variants, from files.

Loads each variant, measures its gates (:mod:`boomtool.core.gates`, which lists them), makes
and verifies the default C export for the export gates, in one process or several. The outputs
(table, JSON, JUnit) are :mod:`boomtool.adapters.io.check_results`. Thresholds:
:data:`boomtool.core.gates.DEFAULT_THRESHOLDS`, overridden by a criteria file globally
(``defaults:``) or per variant name (``variants: {name: {...}}``), where
``gates: {export: false}`` turns a gate off for that variant.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from boomtool.core.backend import PYTHON_STEP, StepImplementation
from boomtool.core.errors import BoomtoolError, CriteriaError, SpecError, printable
from boomtool.core.gates import (
    DEFAULT_THRESHOLDS,
    GATES,
    MOTION_GATES,
    RETIRED_THRESHOLDS,
    GateResult,
    VariantResult,
    apply_enabled,
    evaluate_spec,
)
from boomtool.core.motion_gates import scenario_rows
from boomtool.core.spec import BoomSpec


@dataclass(frozen=True)
class Criteria:
    """Thresholds (``defaults``, and per variant name), and how much of the scenario battery
    runs (:data:`boomtool.core.scenario_data.LEVELS`; ``full`` unless ``check --scenarios``)."""

    defaults: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_THRESHOLDS))
    variants: dict[str, dict] = field(default_factory=dict)
    scenarios: str = "full"
    #: the control step judged (:data:`CONTROLLERS`): ``auto`` = the generated C where a C
    #: compiler is found and the export builds, else the Python model with a warning
    controller: str = "auto"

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
        entry: dict[str, object] = {**_thresholds(
            {k: v for k, v in item.items() if k != "gates"}, where)}
        if "gates" in item:
            gates = item["gates"]
            if not isinstance(gates, Mapping) or any(
                    g not in GATES or not isinstance(v, bool) for g, v in gates.items()):
                raise CriteriaError(f"{where}.gates: must map gate names ({', '.join(GATES)}) "
                                    f"to true or false")
            entry["gates"] = dict(gates)
        variants[str(name)] = entry
    return Criteria(defaults, variants)


def variant_names(paths: list[str]) -> list[str]:
    """The variant name of each spec file (metadata.name; the file's stem if it does not load),
    for checking the names a criteria file uses."""
    from boomtool.adapters.io.loader import load_spec

    names = []
    for path in paths:
        try:
            names.append(load_spec(path).name)
        except (BoomtoolError, OSError, UnicodeError):
            names.append(Path(path).stem)
    return names


def check_variant_names(criteria: Criteria, names: list[str], source: str) -> None:
    """A criteria file may only name variants that are being checked (a misspelt name would
    silently leave that variant on the defaults)."""
    unknown = sorted(set(criteria.variants) - set(names))
    if unknown:
        raise CriteriaError(f"{source}: variants.{unknown[0]}: no such variant among the specs "
                            f"checked ({', '.join(sorted(set(names)))})")


def _section(data: Mapping, key: str, source: str) -> Mapping:
    """``data[key]`` if it is a mapping ({} if absent or empty); CriteriaError otherwise."""
    value = data.get(key)
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        kinds: dict[type, str] = {list: "a list", str: "a string"}
        kind = kinds.get(type(value), type(value).__name__)
        raise CriteriaError(f"{source}: {key}: must be a mapping "
                            f"({'threshold: value' if key == 'defaults' else 'variant: {...}'}),"
                            f" not {kind}")
    return value


def _thresholds(data: Mapping, where: str) -> dict[str, float]:
    out = {}
    for key, value in data.items():
        if key in RETIRED_THRESHOLDS:
            raise CriteriaError(f"{where}.{key}: no longer a threshold; use "
                                f"{RETIRED_THRESHOLDS[key]}")
        if key not in DEFAULT_THRESHOLDS:
            raise CriteriaError(f"{where}.{key}: unknown threshold; valid: "
                                f"{', '.join(DEFAULT_THRESHOLDS)}")
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
                value) or value < 0:
            raise CriteriaError(f"{where}.{key}: {value!r}: must be a finite number >= 0")
        out[key] = float(value)
    return out


#: The gates the export makes, and those the scenario battery feeds.
EXPORT_GATES = ("export", "export_tolerance", "table_error")
BATTERY_GATES = ("scenarios", "robust", *MOTION_GATES)

#: ``check --controller`` choices.
CONTROLLERS = ("auto", "c", "python")


class JudgedController:
    """The :class:`boomtool.core.backend.StepBackend` a check runs: the C step in the loop
    (:class:`boomtool.adapters.sil.CBackend`) for ``c``, and for ``auto`` where it builds (a
    compiler found, the export made), else the Python step; ``python``: the Python step.
    ``judged``: the implementations used; ``notes``: why the C step was not."""

    def __init__(self, choice: str):
        from boomtool.adapters import sil

        if choice not in CONTROLLERS:
            raise ValueError(f"controller {choice!r}: must be one of {', '.join(CONTROLLERS)}")
        self.choice = choice
        self.judged: set[str] = set()
        self.notes: list[str] = []
        self._c: sil.CBackend | None = None
        if choice == "c" or (choice == "auto" and sil.available()):
            self._c = sil.CBackend()
        elif choice == "auto":
            self.notes.append("no C compiler found (cc, gcc, clang): the Python model of the "
                              "controller was judged, not the generated C step")

    @property
    def name(self) -> str:
        return "c" if self._c is not None else "python"

    def implementation(self, spec: BoomSpec) -> StepImplementation:
        impl = PYTHON_STEP
        if self._c is not None:
            try:
                impl = self._c.implementation(spec)
            except BoomtoolError as exc:
                if self.choice == "c":
                    raise
                self._c = None
                self.notes.append(f"the C step could not be built ({printable(str(exc))[:300]}): "
                                  f"the Python model of the controller was judged")
        self.judged.add(impl.name)
        return impl

    def label(self) -> str:
        """What was judged: ``c``, ``python``, ``c+python`` (a fallback part way), ``-``."""
        return "+".join(sorted(self.judged, reverse=True)) or "-"


def check_variant(path: str, criteria: Criteria) -> VariantResult:
    """Run every gate on the spec at ``path`` (a module-level function: picklable for --jobs)."""
    from boomtool.adapters.io.loader import load_spec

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
    controller = JudgedController(criteria.controller)
    # work for gates the criteria turn off is not done (issue 31): the export and its
    # verification when all three export gates are off, the scenario battery when every gate
    # it feeds is off
    export = run_export if any(enabled[g] for g in EXPORT_GATES) else None
    level = criteria.scenarios if any(enabled[g] for g in BATTERY_GATES) else "none"
    evaluation = evaluate_spec(spec, thresholds, export=export, scenarios=level,
                               backend=controller)
    results = [GateResult("valid", True, None, None), *evaluation.gates]
    rows = (scenario_rows(evaluation.battery, thresholds) if evaluation.battery is not None
            else ())
    return VariantResult(name, str(path), apply_enabled(results, enabled),
                         evaluation.warnings + tuple(controller.notes), rows, controller.label())


def invalid_variant(path: str, message: str, problems: float | None = None,
                    name: str | None = None) -> VariantResult:
    """The row of a variant that could not be checked: ``valid`` fails with ``message``
    (``problems``: how many), every other gate is not run."""
    gates = [GateResult("valid", False, problems, None, printable(message, limit=2000))]
    gates += [GateResult(g, False, None, None, "not run: the spec is invalid")
              for g in GATES[1:]]
    return VariantResult(printable(name or Path(path).stem), str(path), tuple(gates),
                         controller="-")


def run_export(spec: BoomSpec, thresholds: Mapping[str, float]) -> Mapping | str:
    """The default C export made and verified in a scratch folder: its summary, or the error."""
    from boomtool.adapters.export.package import export_c

    with tempfile.TemporaryDirectory(prefix="boomtool-check-") as tmp:
        try:
            return export_c(spec, Path(tmp), verify=True,
                            tolerance=thresholds["export_tolerance_mm"] / 1000.0).summary()
        except BoomtoolError as exc:
            return f"export failed: {exc}"


def spec_paths(arguments: list[str]) -> list[str]:
    """Files to check: each argument, or for a directory every .yaml/.yml/.urdf in it, less the
    URDFs that a YAML in the same directory takes its geometry from (they are part of that
    variant, not variants of their own)."""
    from boomtool.adapters.io.yaml_spec import read_yaml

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
        out.append(VariantResult(r.variant, r.path, tuple(gates), r.warnings, r.scenarios,
                                 r.controller))
    return out
