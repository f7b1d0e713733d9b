"""gcc CPU time of the verification's sanitizer build (ASan+UBSan) of the truck loader's C
package: at verify.SANITIZE_FLAGS (-O0) and at the same flags with -O1 (the setting before
session 8), each the least of three builds. The sanitizer harness only runs the lookup check,
so the optimisation buys nothing (test_an_out_of_bounds_read_is_caught_by_the_sanitizer_build
shows the -O0 build catching an out-of-bounds read).

Run: python benchmarks/bench_sanitizer_build.py [--quick]   (--quick, CI's run,
benchmarks/_quick.py: one build each)
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

from boomtool.adapters.export.c_code import CPackage
from boomtool.adapters.export.package import export_c
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.verify import back_to_back as verify

ROOT = Path(__file__).resolve().parent.parent


def build_cpu(out_dir: Path, pkg: CPackage, flags: list[str], builds: int = 3) -> float:
    """Least children CPU time [s] of ``builds`` builds with ``flags`` (no reuse of earlier
    builds)."""
    best = float("inf")
    for k in range(builds):
        verify._BUILT.clear()
        before = os.times()
        verify.compile_harness(out_dir, pkg, out_dir, flags, f"h{k}")
        after = os.times()
        best = min(best, after.children_user - before.children_user
                   + after.children_system - before.children_system)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _quick.add_flag(parser)
    builds = 1 if parser.parse_args().quick else 3
    spec = load_spec(ROOT / "booms" / "truck-loader.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        out_dir = Path(tmp)
        pkg = export_c(spec, out_dir, node_values="sampled").package
        o1 = [("-O1" if f == "-O0" else f) for f in verify.SANITIZE_FLAGS]
        now = build_cpu(out_dir, pkg, verify.SANITIZE_FLAGS, builds)
        before = build_cpu(out_dir, pkg, o1, builds)
    print(f"truck loader sanitizer build, gcc CPU: {now:.2f} s at -O0 (verify.SANITIZE_FLAGS), "
          f"{before:.2f} s at -O1 ({now / before:.2f}x)")


if __name__ == "__main__":
    main()
