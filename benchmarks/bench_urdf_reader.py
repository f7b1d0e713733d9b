"""boomtool's own URDF reader against yourdfpy's URDF.load (decision D17 in docs/decisions.md):
import time in a fresh interpreter, and what each says about a malformed URDF.

    python benchmarks/bench_urdf_reader.py [--quick]   (--quick, CI's run, benchmarks/_quick.py:
    one import each)
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

BAD = """<robot name="b"><link name="a"/><link name="c"/>
<joint name="j" type="revolute"><parent link="a"/><child link="c"/><origin xyz="1 2"/>
<axis xyz="0 0 1"/><limit lower="x" upper="1" velocity="1" effort="1"/></joint></robot>
"""


def import_seconds(module: str, repeats: int = 3) -> float:
    """The best of ``repeats`` fresh-interpreter imports of ``module`` [s]."""
    code = f"import time; t = time.perf_counter(); import {module}; print(time.perf_counter() - t)"
    return min(float(subprocess.run([sys.executable, "-c", code], capture_output=True,
                                    text=True, check=True).stdout) for _ in range(repeats))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _quick.add_flag(parser)
    repeats = 1 if parser.parse_args().quick else 3
    ours = import_seconds("boomtool.adapters.io.urdf", repeats)
    theirs = import_seconds("yourdfpy", repeats)
    print(f"import: boomtool.adapters.io.urdf {ours:.2f} s, yourdfpy {theirs:.2f} s "
          f"({theirs / ours:.1f}x)")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "bad.urdf"
        path.write_text(BAD)
        from boomtool.adapters.io.urdf import read_urdf
        from boomtool.core.errors import SpecError

        try:
            read_urdf(path)
        except SpecError as exc:
            print("boomtool:", "; ".join(f"{p.path}: {p.value!r}: {p.rule}"
                                        for p in exc.problems))
        import yourdfpy

        try:
            yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
            print("yourdfpy: loaded without a complaint")
        except Exception as exc:  # what a user would see
            print(f"yourdfpy: {type(exc).__name__}: {exc}")


if __name__ == "__main__":
    main()
