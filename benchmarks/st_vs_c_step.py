"""The Structured Text step and the float C step against the same Python reference (issue 13).

Run: python benchmarks/st_vs_c_step.py [--decel] [--quick] [BOOM ...]   (BOOM: a name in booms/;
default truck-loader and truck-loader-offset; needs blark and a C compiler; 2-3 minutes per boom;
--quick, CI's run, benchmarks/_quick.py: truck-loader only, unless booms are named)

For each boom (with ``--decel``: the accel and decel limits of
``tests/test_export_st_offsets.DECEL_LIMITS`` on every joint), export the float C and the ST
with ``--verify --node-values sampled`` at the default table size and print the control step's
checks of both side by side: worst speed error as a share of each joint's limit along the
standard cycles, on 2,000 random states and with memory, and the reachable speeds' excess.
The ST is the C operation for operation, so the two columns agree to the rounding of the sine
and cosine implementations (C libm against numpy float32).
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

from boomtool.adapters.export.package import export_c, export_st
from boomtool.adapters.io.loader import load_spec

BOOMS = Path(__file__).resolve().parent.parent / "booms"
#: the same limits as tests/test_export_st_offsets.DECEL_LIMITS (accel, decel) [SI]
DECEL_LIMITS = {"slew": (0.35, 0.7), "boom": (1.2, 2.5), "jib": (1.5, 0.9),
                "extension": (0.8, 1.6)}


def main(argv: list[str]) -> None:
    quick = _quick.take_flag(argv)
    decel = "--decel" in argv
    names = [a for a in argv if not a.startswith("--")] or (
        ["truck-loader"] if quick else ["truck-loader", "truck-loader-offset"])
    for name in names:
        spec = load_spec(BOOMS / f"{name}.yaml")
        if decel:
            spec = dataclasses.replace(spec, joints={
                n: dataclasses.replace(j, accel_max=DECEL_LIMITS[n][0],
                                       decel_max=DECEL_LIMITS[n][1])
                for n, j in spec.joints.items()})
        with tempfile.TemporaryDirectory() as tmp:
            c = export_c(spec, Path(tmp) / "c", verify=True, node_values="sampled")
            st = export_st(spec, Path(tmp) / "st", verify=True, node_values="sampled")
        assert c.verification is not None and st.verification is not None
        verdicts = ["passed" if r.passed else "FAILED" for r in (c.verification,
                                                                 st.verification)]
        print(f"{name}{' with decel' if decel else ''}: C {verdicts[0]}, ST {verdicts[1]}")
        st_checks = {ch.name.replace("ST ", "C "): ch for ch in st.verification.checks}
        for ch in c.verification.checks:
            if "step" not in ch.name or ("speeds" not in ch.name
                                         and "acceleration" not in ch.name):
                continue
            other = st_checks.get(ch.name)
            st_text = "-" if other is None else f"{other.worst:.3g}"
            print(f"  {ch.name:<62} C {ch.worst:.3g}  ST {st_text}  {ch.unit}")


if __name__ == "__main__":
    main(sys.argv[1:])
