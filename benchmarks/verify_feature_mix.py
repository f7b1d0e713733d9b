"""The C export's step-with-memory check on the truck loaders with a tip ramp, per-direction
acceleration limits (decel != accel), or both: the worst speed difference from the Python step
(share of the joint's speed limit; tolerance verify.STEP_TOL) and where it is.

Run: python benchmarks/verify_feature_mix.py [--quick]   (--quick, CI's run, benchmarks/_quick.py:
the offset truck loader with both features only)

Found in session 8: the offset truck loader with both a tip ramp and decel limits fails the
check at one step (0.00311 of the extension's limit against 0.002): the C (and the ST, the same
figure) make a 1.4 mm/s change of the extension speed one step after the Python step does. At
that step the tip is 0.5 µm from a node line of the tables (t_r = (r - r0)/h = 20.999997): the
float64 tip of the Python step is in cell 20, the float32 tip of the C in cell 21, and the
law's gradient (the tables' bilinear surface) changes across a cell edge. So a cell-edge
rounding, not a wrong formula; each feature alone, and both on the truck loader without
offsets, pass. The raw figure is printed first; the check itself (verify.verify_memory) now
compares such a row with the Python step in the neighbouring cell (verify.EDGE_CELLS) and
names how many rows needed it: its worst is printed last.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path
from typing import cast

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)
import numpy as np

from boomtool.adapters.export.package import export_c
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.verify import back_to_back as verify
from boomtool.core.control import Controller
from boomtool.core.schedule import Schedule
from boomtool.core.spec import JOINT_NAMES, BoomSpec
from boomtool.core.tables import TableTwinSchedule

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from tests.conftest import with_decel, with_tip_ramp  # noqa: E402  (the tests' feature mixes)


def worst_memory_row(spec: BoomSpec) -> tuple[float, int, str, verify.Check]:
    """(worst share of the limit, row, joint) of the random command sequences with memory,
    without the cell-edge comparison, and the verification's own check of the step with
    memory (cycles and the same sequences)."""
    with tempfile.TemporaryDirectory() as tmp:
        out_dir = Path(tmp)
        pkg = export_c(spec, out_dir, verify=False, node_values="sampled").package
        exe = verify.compile_harness(out_dir, pkg, out_dir, verify.STRICT_FLAGS, "harness")
        twin = cast(Schedule, TableTwinSchedule(pkg.tables))  # a Schedule by its methods
        ctrl = Controller.from_spec(spec, twin, "exact")
        lines: list[str] = []
        expected: list[tuple] = []
        kinds: list[int] = []
        verify._memory_sequences(ctrl, lines, expected, kinds)
        answers = verify.run_harness(exe, lines)
        check = verify.verify_memory(exe, spec, pkg, ctrl)[0]
    got = np.array([[float(v) for v in row[:4]]
                    for row, kind in zip(answers, kinds, strict=True) if not kind])
    limits = np.array([max(spec.joints[n].speed_pos, spec.joints[n].speed_neg)
                       for n in JOINT_NAMES])
    err = np.abs(got - np.array(expected)[:, :4]) / limits
    row = int(np.argmax(err.max(axis=1)))
    return float(err.max()), row, JOINT_NAMES[int(np.argmax(err[row]))], check


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _quick.add_flag(parser)
    quick = parser.parse_args().quick
    print(f"step with memory, 6 random sequences: worst share of the limit "
          f"(tolerance {verify.STEP_TOL:g})")
    for boom in ("truck-loader-offset",) if quick else ("truck-loader", "truck-loader-offset"):
        base = load_spec(ROOT / "booms" / f"{boom}.yaml")
        mixes = [("tip ramp", with_tip_ramp(base)), ("decel", with_decel(base)),
                 ("tip ramp + decel", with_decel(with_tip_ramp(base)))]
        for label, spec in mixes[-1:] if quick else mixes:
            worst, row, joint, check = worst_memory_row(spec)
            flag = "ok" if worst <= verify.STEP_TOL else "OVER"
            edge = check.name.split("Python", 1)[1].strip() or "(no cell edge)"
            print(f"  {boom:20s} {label:17s} {worst:9.3g}  {flag:4s} (row {row}, {joint});"
                  f" check {check.worst:.3g} {'ok' if check.passed else 'FAIL'} {edge}")


if __name__ == "__main__":
    main()
