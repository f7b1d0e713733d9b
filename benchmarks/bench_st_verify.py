"""CPU time of ``export --target st --verify`` (issue 15): blark's parse, the interpreter and the
whole verification.

Run: python benchmarks/bench_st_verify.py [BOOM]   (BOOM: a name in booms/; default truck-loader;
needs blark; about a minute)

Prints, for the boom's text at the default table size (sampled node values): the CPU seconds of
blark parsing the text itself and through its skeleton (``st_eval.parse_text``; again with the
skeleton known, as for a second boom of the template), of the verification's control-step cases
through the fast code and the plain translation (same answers, asserted), and of two whole
verifications in one process (the second, the boom with other deceleration limits, finds the
skeleton parsed).
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
import time
from pathlib import Path

from boomtool.adapters.export import st_eval, verify
from boomtool.adapters.export.c_code import ExportOptions
from boomtool.adapters.export.package import export_st
from boomtool.adapters.export.st import build_st_package
from boomtool.adapters.io.loader import load_spec

BOOMS = Path(__file__).resolve().parent.parent / "booms"


def cpu(label: str, start: float) -> float:
    now = time.process_time()
    print(f"{label:<58} {now - start:6.2f} s CPU")
    return now


def main(argv: list[str]) -> None:
    name = argv[0] if argv else "truck-loader"
    spec = load_spec(BOOMS / f"{name}.yaml")
    pkg = build_st_package(spec, ExportOptions(node_values="sampled"))
    text = pkg.files[f"{pkg.prefix}.st"]
    small = st_eval.shrink_arrays(text)[0]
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

    verify.verify_cycles(record, spec, pkg)  # type: ignore[arg-type]
    t = cpu("the verification's step cases, Python reference included", t)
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
    st_eval._TREES.clear()
    st_eval._MEMO.clear()
    other = dataclasses.replace(spec, joints={
        n: dataclasses.replace(j, decel_max=None if j.accel_max is None else 2 * j.accel_max)
        for n, j in spec.joints.items()})
    with tempfile.TemporaryDirectory() as tmp:
        for label, s in (("whole verification, new skeleton", spec),
                         ("whole verification, known skeleton (other decel)", other)):
            res = export_st(s, Path(tmp) / label[:5], verify=True, node_values="sampled")
            assert res.verification is not None and res.verification.passed
            t = cpu(label, t)


if __name__ == "__main__":
    main(sys.argv[1:])
