"""CPU time of ``export --target st --verify`` (issue 15): blark's parse, the interpreter and the
whole verification.

Run: python benchmarks/bench_st_verify.py [BOOM] [--quick]   (BOOM: a name in booms/; default
truck-loader; needs blark; about a minute)

Prints, for the boom's text at the default table size (sampled node values): the CPU seconds of
blark parsing the text itself and through its skeleton (``st_eval.parse_text``; again with the
skeleton known, as for a second boom of the template), of the verification's control-step cases
through the fast code and the plain translation (same answers, asserted), and of two whole
verifications in one process (the second, the boom with other deceleration limits, finds the
skeleton parsed).

--quick (CI, benchmarks/_quick.py): the three parses of the text's part before the step function
block (the step block alone takes blark half a minute), the step lines replayed 1,000 per harness
call, the second whole verification only. The verification's own parse of the text stays: with
BOOMTOOL_ST_PARSE_CACHE set (tests/test_benchmarks_quick.py sets it) once per cache folder.
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
import time
from pathlib import Path
from typing import cast

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

from boomtool.adapters.export.c_code import CPackage, ExportOptions
from boomtool.adapters.export.package import export_st
from boomtool.adapters.export.st import build_st_package
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.verify import back_to_back as verify
from boomtool.adapters.verify import st_eval

BOOMS = Path(__file__).resolve().parent.parent / "booms"


def cpu(label: str, start: float) -> float:
    now = time.process_time()
    print(f"{label:<58} {now - start:6.2f} s CPU")
    return now


def main(argv: list[str]) -> None:
    quick = _quick.take_flag(argv)
    name = argv[0] if argv else "truck-loader"
    spec = load_spec(BOOMS / f"{name}.yaml")
    pkg = build_st_package(spec, ExportOptions(node_values="sampled"))
    text = pkg.files[f"{pkg.prefix}.st"]
    small = st_eval.shrink_arrays(text)[0]
    if quick:  # the declarations and functions before the step function block
        small = small[:small.index(f"FUNCTION_BLOCK {pkg.prefix}_step")]
    t = time.process_time()
    st_eval.parse_text(small, direct=True)
    t = cpu("blark parses the text itself", t)
    st_eval.parse_text(small, pkg.prefix)
    t = cpu("through its skeleton (new)", t)
    st_eval.parse_text(small, pkg.prefix)
    t = cpu("through its skeleton (known)", t)
    recorded: list[list[str]] = []
    harness = st_eval.StHarness(text, pkg.prefix)

    def record(lines: list[str]) -> list[str]:
        recorded.append(lines)
        return harness(lines)

    # as st_eval's own verification calls it: verify_cycles' exe may be a callable harness
    # (verify.run_harness takes one; the annotation says Path) and of the package it reads the
    # tables, which the ST package has too (the annotation says CPackage)
    verify.verify_cycles(cast(Path, record), spec, cast(CPackage, pkg))
    t = cpu("the verification's step cases, Python reference included", t)
    if quick:
        recorded = [lines[:1000] for lines in recorded]
    answers = {}
    for fast in (True, False):
        program = st_eval.load_st(text, fast=fast, prefix=pkg.prefix)
        out: list[str] = []
        for lines in recorded:
            st_eval.serve(program, pkg.prefix, lines, out.append)
        answers[fast] = out
        t = cpu(f"  the {sum(map(len, recorded))} step lines alone, "
                f"{'fast code' if fast else 'plain translation'}", t)
    assert answers[True] == answers[False]
    other = dataclasses.replace(spec, joints={
        n: dataclasses.replace(j, decel_max=None if j.accel_max is None else 2 * j.accel_max)
        for n, j in spec.joints.items()})
    runs = [("whole verification, new skeleton", spec),
            ("whole verification, known skeleton (other decel)", other)]
    if not quick:
        st_eval._TREES.clear()
        st_eval._MEMO.clear()
    with tempfile.TemporaryDirectory() as tmp:
        for label, s in runs[1:] if quick else runs:
            res = export_st(s, Path(tmp) / label[:5], verify=True, node_values="sampled")
            assert res.verification is not None and res.verification.passed
            t = cpu(label, t)


if __name__ == "__main__":
    main(sys.argv[1:])
