"""boomtool's layers and its package-internal import graph, read from the source files.

``LAYERS`` is the one place that says which module is core, adapter or application;
tests/test_architecture.py checks it against the files on disk (every module in exactly one
layer) and the imports against the layering rules. Run as a script to print the module
dependency diagram as Mermaid (docs/architecture.md):

    python tests/module_graph.py [--modules] [--top-level-only] > graph.mmd
"""

from __future__ import annotations

import argparse
import ast
import fnmatch
import sys
from dataclasses import dataclass
from pathlib import Path

PACKAGE = "boomtool"
PACKAGE_DIR = Path(__file__).resolve().parent.parent / PACKAGE

# layer -> fnmatch patterns of dotted module names; the first layer whose pattern matches wins
# nowhere: tests/test_architecture.py requires exactly one match per module. Each layer is a
# folder (boomtool/core, boomtool/adapters, boomtool/app), so a new module needs no entry here.
LAYERS: dict[str, tuple[str, ...]] = {
    # pure: standard library, numpy, scipy and other core modules only; no file I/O
    "core": ("boomtool.core", "boomtool.core.*"),
    # files, formats and libraries around the core (YAML, URDF, C/ST/A2L, HTML/PDF, Parquet)
    "adapters": ("boomtool.adapters", "boomtool.adapters.*"),
    # the jobs users run (tune, check, sweep), the thin command line and the public Python
    # API ("boomtool" is the package's __init__: it exposes boomtool.app.api lazily)
    "application": ("boomtool", "boomtool.app", "boomtool.app.*"),
}
#: The layers' folders below the package (the layer of each is in LAYERS).
LAYER_FOLDERS = ("core", "adapters", "app")
# third-party distributions the core may import (besides the standard library)
CORE_THIRD_PARTY = ("numpy", "scipy")


@dataclass(frozen=True)
class Import:
    """One import statement: the importing module, the imported module, where it is."""

    source: str
    target: str
    line: int
    top_level: bool  # at module level (runs on import), not inside a function or class


def module_files(package_dir: Path = PACKAGE_DIR) -> dict[str, Path]:
    """Dotted module name -> source file, for every .py file of the package on disk."""
    root = package_dir.parent
    found = {}
    for path in sorted(package_dir.rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


def layer_of(module: str) -> list[str]:
    """The layers whose patterns match ``module`` (one for a well-declared module)."""
    return [name for name, patterns in LAYERS.items()
            if any(fnmatch.fnmatchcase(module, p) for p in patterns)]


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports_of(module: str, path: Path, modules: set[str]) -> list[Import]:
    """Every import in ``path``; names inside the package resolve to the module they load.

    ``from boomtool import bounds`` imports the module ``boomtool.core.bounds``; ``from
    boomtool.core.spec import BoomSpec`` imports ``boomtool.core.spec``. Third-party and
    standard-library imports keep their top-level name (``numpy``, ``xml``).
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    is_package = path.name == "__init__.py"
    top = {id(n) for n in tree.body}
    for n in tree.body:  # module-level `if`/`try` blocks run on import too
        if isinstance(n, ast.If | ast.Try):
            top.update(id(c) for c in ast.walk(n))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(module, is_package, node)
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                       for a in node.names]
        else:
            continue
        for target in targets:
            if not (target == PACKAGE or target.startswith(PACKAGE + ".")):
                target = target.split(".")[0]
            else:
                while target not in modules and "." in target:
                    target = target.rsplit(".", 1)[0]
            if target and target != "__future__" and target != module:
                found.append(Import(module, target, node.lineno, id(node) in top))
    return found


def import_graph(package_dir: Path = PACKAGE_DIR) -> list[Import]:
    """All imports of all modules of the package, in file order."""
    files = module_files(package_dir)
    names = set(files)
    return [imp for module, path in files.items() for imp in imports_of(module, path, names)]


def internal_edges(imports: list[Import], top_level_only: bool = False) -> set[tuple[str, str]]:
    """(importer, imported) pairs between the package's own modules."""
    return {(i.source, i.target) for i in imports
            if i.target.startswith(PACKAGE) and (i.top_level or not top_level_only)}


def find_cycle(edges: set[tuple[str, str]]) -> list[str] | None:
    """One import cycle as [a, b, ..., a], or None when the graph is acyclic."""
    graph: dict[str, list[str]] = {}
    for a, b in sorted(edges):
        graph.setdefault(a, []).append(b)
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in graph.get(node, []):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt):], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def collapse(edges: set[tuple[str, str]], modules: list[str]
             ) -> tuple[set[tuple[str, str]], list[str]]:
    """Subpackages below a layer's folder whose modules all sit in one layer, shown as one node
    (``boomtool.adapters.io``)."""
    def group(m: str) -> str:
        parts = m.split(".")
        depth = 3 if len(parts) > 1 and parts[1] in LAYER_FOLDERS else 2
        pkg = ".".join(parts[:depth])
        if len(parts) < depth or pkg not in modules:
            return m
        members = [x for x in modules if x == pkg or x.startswith(pkg + ".")]
        return pkg if len({tuple(layer_of(x)) for x in members}) == 1 else m

    grouped = {(group(a), group(b)) for a, b in edges}
    return {(a, b) for a, b in grouped if a != b}, sorted({group(m) for m in modules})


def mermaid(edges: set[tuple[str, str]], modules: list[str]) -> str:
    """A Mermaid flowchart: one subgraph per layer, one arrow per internal import."""
    def node_id(m: str) -> str:
        return m.replace(".", "_")

    def label(m: str) -> str:
        return m.removeprefix(PACKAGE + ".") if m != PACKAGE else f"{PACKAGE} (__init__)"

    lines = ["flowchart LR"]
    for layer in LAYERS:
        members = [m for m in modules if layer_of(m)[:1] == [layer]]
        lines.append(f"  subgraph {layer}")
        lines += [f'    {node_id(m)}["{label(m)}"]' for m in members]
        lines.append("  end")
    lines += [f"  {node_id(a)} --> {node_id(b)}" for a, b in sorted(edges)]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top-level-only", action="store_true",
                        help="leave out imports inside functions (deferred imports)")
    parser.add_argument("--modules", action="store_true",
                        help="one node per module (default: a one-layer subpackage is one node)")
    args = parser.parse_args(argv)
    modules = sorted(module_files())
    edges = internal_edges(import_graph(), args.top_level_only)
    if not args.modules:
        edges, modules = collapse(edges, modules)
    sys.stdout.write(mermaid(edges, modules))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
