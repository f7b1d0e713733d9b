"""The architecture holds: a pure core, one version source, a working entry point."""

from __future__ import annotations

import functools
import json
import subprocess
import sys
from pathlib import Path

import pytest

import boomtool

from . import module_graph
from .conftest import console_script

MODULES = module_graph.module_files()
CORE_MODULES = sorted(m for m in MODULES if module_graph.layer_of(m) == ["core"])
ADAPTERS = sorted(m for m in MODULES if module_graph.layer_of(m) == ["adapters"])
FORBIDDEN = ["click", "yaml", "matplotlib", "jinja2", "yourdfpy"]


@functools.cache
def imports() -> tuple:
    """Every import in boomtool/ (parsed on first use, not while pytest collects)."""
    return tuple(module_graph.import_graph())


def test_every_module_on_disk_is_in_exactly_one_layer():
    unplaced = {m: module_graph.layer_of(m) for m in MODULES
                if len(module_graph.layer_of(m)) != 1}
    assert unplaced == {}, "declare each module's layer once in tests/module_graph.LAYERS"
    import fnmatch

    stale = [p for patterns in module_graph.LAYERS.values() for p in patterns
             if not any(fnmatch.fnmatchcase(m, p) for m in MODULES)]
    assert stale == [], "LAYERS names modules that are not on disk"
    # the core really is the bulk of the maths: a layout change cannot empty it unnoticed
    assert {"boomtool.core.spec", "boomtool.core.kinematics", "boomtool.core.control",
            "boomtool.core.simulate"} <= set(CORE_MODULES)


def test_core_imports_only_stdlib_numpy_scipy_and_core():
    allowed = set(sys.stdlib_module_names) | set(module_graph.CORE_THIRD_PARTY)
    bad = [f"{i.source}:{i.line} imports {i.target}" for i in imports()
           if i.source in CORE_MODULES
           and (i.target not in CORE_MODULES if i.target.startswith("boomtool")
                else i.target not in allowed)]
    assert bad == []


def test_adapters_never_import_the_application():
    # the folders are the layers: an adapter reaching up into app/ would make them lie
    app = {m for m in MODULES if module_graph.layer_of(m) == ["application"]}
    bad = [f"{i.source}:{i.line} imports {i.target}" for i in imports()
           if i.source in ADAPTERS and i.target in app]
    assert app and bad == []


def test_each_layer_is_its_folder():
    folders = {"core": "boomtool.core", "adapters": "boomtool.adapters",
               "application": "boomtool.app"}
    misplaced = [m for m in MODULES if m != "boomtool" and not (
        m == folders[module_graph.layer_of(m)[0]]
        or m.startswith(folders[module_graph.layer_of(m)[0]] + "."))]
    assert misplaced == []


def test_no_import_cycles():
    # deferred imports (inside functions) count too: a cycle through them is still a tangle
    assert module_graph.find_cycle(module_graph.internal_edges(imports())) is None


def test_the_cycle_finder_finds_a_cycle():
    edges = {("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")}
    assert module_graph.find_cycle(edges) == ["a", "b", "c", "a"]
    assert module_graph.find_cycle(edges - {("c", "a")}) is None


def test_nothing_imports_the_cli():
    # the command line is the top: adapters, core and the application modules never import it
    users = [f"{i.source}:{i.line}" for i in imports() if i.target == "boomtool.app.cli"]
    assert users == []
    assert ADAPTERS and all(i.target != "boomtool.app.cli" for i in imports()
                            if i.source in ADAPTERS)


def test_import_scanner_resolves_module_and_name_imports():
    edges = module_graph.internal_edges(imports())
    # from boomtool.core import bounds; from boomtool.core.spec import X; a package's __init__
    assert ("boomtool.core.compare", "boomtool.core.bounds") in edges
    assert ("boomtool.core.kinematics", "boomtool.core.spec") in edges
    assert ("boomtool.adapters.report", "boomtool.adapters.report.build") in edges
    graph = module_graph.mermaid(edges, sorted(MODULES))
    assert graph.startswith("flowchart LR")
    assert "boomtool_core_compare --> boomtool_core_bounds" in graph


def test_core_imports_no_adapter_library():
    code = (
        "import sys, json\n"
        + "".join(f"import {m}\n" for m in CORE_MODULES)
        + f"print(json.dumps([m for m in {FORBIDDEN!r} if m in sys.modules]))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == []


@pytest.mark.parametrize("module", CORE_MODULES)
def test_core_module_source_has_no_file_io(module):
    import importlib
    import inspect

    source = inspect.getsource(importlib.import_module(module))
    for word in ("open(", "read_text(", "write_text(", "import yaml", "import click"):
        assert word not in source, f"{module} uses {word}"


#: What computing a report takes (issue 30: the application computes it, the report adapter
#: renders what it is given): the fit, the capacity map, the simulations, the bounds, the
#: gates, the strategy comparison, the scenario runs.
REPORT_COMPUTATIONS = {
    "boomtool.core.fit": {"fit", "capacity_map", "schedule_capacity_ratio"},
    "boomtool.core.simulate": {"simulate_cycle", "simulate"},
    "boomtool.core.gates": {"evaluate_spec"},
    "boomtool.core.bounds": {"schedule_free_bound", "cycle_schedule_free_bound"},
    "boomtool.core.compare": {"compare_cycle"},
    "boomtool.core.scenarios": {"scenario_series", "run_battery"},
}


def test_the_report_adapter_renders_what_it_is_given():
    """No module of adapters/report imports what computes a report's results; the application
    (boomtool.app.report) does, and tune and report call it."""
    import ast

    folder = module_graph.PACKAGE_DIR / "adapters" / "report"
    found = []
    for path in sorted(folder.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module in REPORT_COMPUTATIONS:
                names = {a.name for a in node.names} & REPORT_COMPUTATIONS[node.module]
                found += [f"{path.name}: {node.module}.{n}" for n in sorted(names)]
    assert found == []
    service = (module_graph.PACKAGE_DIR / "app" / "report.py").read_text(encoding="utf-8")
    assert "evaluate_spec" in service and "simulate_cycle" in service  # the control: it is there


def test_installed_entry_point_reports_the_version():
    out = subprocess.run(
        [console_script("boomtool"), "--version"], capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == f"boomtool, version {boomtool.__version__}"


def test_module_entry_point_runs():
    out = subprocess.run([sys.executable, "-m", "boomtool.app.cli", "--help"], capture_output=True,
                         text=True, check=True)
    assert "validate" in out.stdout


#: scipy's submodules and the report and URDF libraries: a command that does not use them must
#: not pay for importing them (benchmarks/bench_cli_start.py times it).
HEAVY_ON_DEMAND = ["scipy.interpolate", "scipy.optimize", "scipy.ndimage", "scipy.sparse",
                   "matplotlib", "jinja2", "yourdfpy"]


def heavy_import_probe(args: list[str]) -> str:
    """Python source that runs ``boomtool args`` and prints, as its last stdout line, JSON
    [exit code, the HEAVY_ON_DEMAND modules it imported]."""
    return ("import sys, json\nfrom boomtool.app.cli import main\n"
            f"sys.argv = ['boomtool'] + {args!r}\ncode = 0\n"
            "try:\n    main()\nexcept SystemExit as exc:\n    code = exc.code\n"
            f"print(json.dumps([code, [m for m in {HEAVY_ON_DEMAND!r} if m in sys.modules]]))\n")


def test_simulating_a_circle_schedule_boom_imports_no_heavy_module(tmp_path):
    spec = Path(__file__).resolve().parent.parent / "booms" / "paper-forwarder.yaml"
    probe = heavy_import_probe(["simulate", str(spec), "-o", str(tmp_path / "sim")])
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True)
    assert json.loads(out.stdout.splitlines()[-1]) == [0, []]


def test_import_scanner_sees_deferred_and_relative_imports(tmp_path):
    pkg = tmp_path / "boomtool"
    (pkg / "adapters" / "io").mkdir(parents=True)
    (pkg / "core").mkdir()
    for init in ("", "adapters/", "core/"):
        (pkg / f"{init}__init__.py").write_text("")
    (pkg / "adapters" / "io" / "__init__.py").write_text("from . import files\n")
    (pkg / "adapters" / "io" / "files.py").write_text("from ...core.spec import X\n")
    (pkg / "core" / "spec.py").write_text("import numpy.linalg\n\ndef f():\n    import yaml\n")
    found = {(i.source, i.target, i.top_level) for i in module_graph.import_graph(pkg)}
    assert found == {("boomtool.adapters.io", "boomtool.adapters.io.files", True),
                     ("boomtool.adapters.io.files", "boomtool.core.spec", True),
                     ("boomtool.core.spec", "numpy", True), ("boomtool.core.spec", "yaml", False)}


def test_readme_test_command_is_what_ci_runs():
    from .conftest import ROOT

    readme = (ROOT / "README.md").read_text()
    block = readme.split("Install and run the tests")[1].split("```sh\n")[1].split("```")[0]
    ci_lines = {line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()}
    commands = [c.strip() for c in block.strip().split("&&")]
    assert len(commands) == 2 and any("pytest" in c for c in commands)
    assert [c for c in commands if c not in ci_lines] == []


def test_a_missing_tool_skips_with_its_reason_and_fails_where_ci_requires_it(monkeypatch):
    """Issue 30: a fresh machine without a system tool skips its tests with the reason (the
    apt-get line to run); CI sets BOOMTOOL_REQUIRE_TOOLS=1 so there nothing is skipped."""
    from . import conftest

    monkeypatch.setattr(conftest, "REQUIRE_TOOLS", False)
    with pytest.raises(pytest.skip.Exception, match="apt-get install -y nothere-pkg"):
        conftest.require_tool("nothere-tool-xyz", "nothere-pkg")
    monkeypatch.setattr(conftest, "REQUIRE_TOOLS", True)
    with pytest.raises(pytest.fail.Exception, match="nothere-tool-xyz not found"):
        conftest.require_tool("nothere-tool-xyz", "nothere-pkg")
    assert "BOOMTOOL_REQUIRE_TOOLS=1" in (conftest.ROOT / ".ci" / "run").read_text()
