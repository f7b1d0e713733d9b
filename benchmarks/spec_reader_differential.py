"""The spec reader at another commit against this checkout's, on mutated bundled booms.

Run: python benchmarks/spec_reader_differential.py [REV] [--quick]   (default REV: b943d91, the
reader before the spec format table). For every key of every bundled YAML boom (URDF-based ones
excluded: their reader input needs the loader) it sets the key to each of a set of bad or
edge values, deletes it, renames it, or adds an unknown key next to a broken limit, and
compares the two readers' problem lists line by line. Prints the counts and each difference.
First, for every bundled boom (URDF ones through the loader), whether both readers build equal
specs and both writers write the same YAML text (key order included: exports hash it).
--quick (CI, benchmarks/_quick.py): the mutations of the paper boom only, and REV, unless given,
this tree's reader (read from its file as a revision's would be, no git).
"""

from __future__ import annotations

import copy
import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path
from types import ModuleType

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)
import yaml

from boomtool.adapters.io import mapping as current
from boomtool.core.errors import SpecError

ROOT = Path(__file__).resolve().parent.parent
VALUES: list[object] = [-1, 0, -0.0, 0.5, 1.0, 150, "x", True, None, [1, 2], 1e300, 1e-300,
                        {"a": 1}, "<delete>", "<rename>", "<extra>"]


def _source(rev: str | None, rel: str) -> str | None:
    """The text of the file ``rel`` at ``rev`` (None: in this tree), None if it has none."""
    if rev is None:
        path = ROOT / rel
        return path.read_text(encoding="utf-8") if path.exists() else None
    shown = subprocess.run(["git", "show", f"{rev}:{rel}"], cwd=ROOT, capture_output=True,
                           text=True)
    return shown.stdout if shown.returncode == 0 else None


def reader_at(rev: str | None) -> ModuleType:
    """The spec reader as it was at ``rev`` (None: this tree's; imported from a temporary
    file). Before the layout change it was boomtool/io/mapping.py and imported the core modules
    by their flat names, which are aliased to today's boomtool.core modules for it."""
    source = None
    for rel in ("boomtool/adapters/io/mapping.py", "boomtool/io/mapping.py"):
        source = _source(rev, rel)
        if source is not None:
            break
    if source is None:
        raise SystemExit(f"{rev}: no spec reader (boomtool/[adapters/]io/mapping.py)")
    import boomtool

    for name in ("budget", "errors", "kinematics", "spec", "units", "specformat", "spec_rules"):
        module = importlib.import_module(f"boomtool.core.{name}")
        sys.modules.setdefault(f"boomtool.{name}", module)
        setattr(boomtool, name, module)
    path = Path(tempfile.mkdtemp()) / "mapping_at_rev.py"
    path.write_text(source, encoding="utf-8")
    spec = importlib.util.spec_from_file_location("mapping_at_rev", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def problems(module: ModuleType, data: dict) -> list[str] | None:
    try:
        module.spec_from_mapping(copy.deepcopy(data), "f.yaml")
    except SpecError as exc:
        return [str(p) for p in exc.problems]
    return None


def key_paths(node, prefix: tuple = ()):
    if isinstance(node, dict):
        for key, value in node.items():
            yield (*prefix, key)
            yield from key_paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from key_paths(value, (*prefix, i))


def mutate(base: dict, path: tuple, value: object) -> dict | None:
    data = copy.deepcopy(base)
    node = data
    for key in path[:-1]:
        node = node[key]
    last = path[-1]
    if value == "<delete>":
        del node[last]
    elif value == "<rename>":
        if not isinstance(last, str):
            return None
        node[f"{last}x"] = node.pop(last)
    elif value == "<extra>":
        section = node[last]
        if not isinstance(section, dict):
            return None
        section["zz_extra"] = 1
        if "lower_deg" in section:  # and a broken rule in the same section
            section["lower_deg"] = section.get("upper_deg", 0) + 1
    else:
        node[last] = value
    return data


def same_specs(before: ModuleType) -> int:
    """Bundled booms: equal specs from both readers (a .urdf file alone has no YAML reader
    input: writers only), equal mappings from both writers. Returns the number that differ."""
    from boomtool.adapters.io import urdf
    from boomtool.adapters.io.loader import load_spec

    bad = 0
    for path in sorted((ROOT / "booms").iterdir()):
        if path.suffix not in (".yaml", ".urdf"):
            continue
        spec = load_spec(path)
        read_same: bool | str = "n/a"
        if path.suffix == ".yaml":
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
            base = {}
            if "urdf" in data["geometry"]:
                boom = urdf.read_urdf(path.parent / data["geometry"]["urdf"])
                base = {"base_geometry": boom.geometry, "base_joints": boom.joints}
            read_same = before.spec_from_mapping(data, path.name, **base) == spec
        written_same = yaml.safe_dump(before.spec_to_mapping(spec), sort_keys=False) == \
            yaml.safe_dump(current.spec_to_mapping(spec), sort_keys=False)  # key order too
        bad += read_same is False or not written_same
        print(f"{path.name}: same spec {read_same}, same written mapping {written_same}")
    return bad


def main(rev: str | None, quick: bool = False) -> int:
    before = reader_at(rev)
    same_specs(before)
    total = differ = 0
    paths = sorted((ROOT / "booms").glob("*.yaml"))
    for path in _quick.booms(paths) if quick else paths:
        base = yaml.safe_load(path.read_text(encoding="utf-8"))
        if "urdf" in base.get("geometry", {}):
            continue
        for key in list(key_paths(base)):
            for value in VALUES:
                data = mutate(base, key, value)
                if data is None:
                    continue
                total += 1
                old, new = problems(before, data), problems(current, data)
                if old != new:
                    differ += 1
                    print(f"{path.name} {key} {value!r}\n  {rev or 'this tree'}: {old}\n"
                          f"  now: {new}")
    print(f"{total} mutated specs: {total - differ} identical problem lists, {differ} differ")
    return 0


if __name__ == "__main__":
    argv = sys.argv[1:]
    quick = _quick.take_flag(argv)
    sys.exit(main(argv[0] if argv else (None if quick else "b943d91"), quick))
