"""The integer control step (int16 variant) against the Python step on random states: the
figures of tests/test_fixed_step.py::test_error_bound_on_a_million_random_states for every
boom in booms/ with a schedule (the test runs three of them).

Run: python benchmarks/fixed_step_states.py [--count N] [--quick] [boom.yaml ...]
(--quick, CI's run, benchmarks/_quick.py: --count 20000 unless given, on the paper boom and the
truck loader unless booms are named)
Per boom: states, worst |integer − Python| off the step's decision boundaries and over all
states (fraction of each joint's speed limit), states beyond the bound (2e-4) and how many of
those are at a decision boundary, states with a speed over its limit, and the CPU seconds
(this process and the harness) from the export to the figures. The package is the test's
(sampled d3 nodes, 3,000 table bytes); the Python reference is verify.batch.control_steps (numpy,
equal to control_step bit for bit), a few seconds per 10^6 states.
"""

from __future__ import annotations

import resource
import sys
import tempfile
from pathlib import Path

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)

from boomtool.adapters.export.fixed_step import STEP_BOUND
from boomtool.adapters.export.package import export_c
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.verify.back_to_back import (
    STRICT_FLAGS,
    compile_harness,
    random_state_figures,
)

BOOMS = Path(__file__).resolve().parent.parent / "booms"


def main() -> None:
    args = sys.argv[1:]
    quick = _quick.take_flag(args)
    count = 20_000 if quick else 1_000_000
    if "--count" in args:
        at = args.index("--count")
        count = int(args[at + 1])
        del args[at:at + 2]
    every = sorted(BOOMS.glob("*.yaml"))
    paths = [BOOMS / a for a in args] or (_quick.booms(every) if quick else every)
    print(f"integer step vs Python step on {count} random memoryless states per boom "
          f"(bound {STEP_BOUND:g} of each speed limit)")
    for path in paths:
        spec = load_spec(path)
        if spec.schedule is None:
            continue
        start = _cpu()
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp)
            pkg = export_c(spec, out / "out", storage="int16", node_values="sampled",
                           max_bytes=3000).package
            exe = compile_harness(out / "out", pkg, out, STRICT_FLAGS, "harness")
            fig = random_state_figures(exe, spec, pkg, count=count,
                                       chunk=min(count, 100_000))
        print(f"  {path.name:<28} states {fig['steps']}  worst {fig['worst']:.3g} "
              f"(all states {fig['worst_any']:.3g})  beyond {fig['beyond']} "
              f"(at a boundary {fig['at_boundary']})  over a limit {fig['over_limit']}  "
              f"({_cpu() - start:.1f} s CPU)", flush=True)


def _cpu() -> float:
    """User + system CPU seconds of this process and its finished children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


if __name__ == "__main__":
    main()
