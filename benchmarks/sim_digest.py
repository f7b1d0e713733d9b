"""SHA-256 digests of everything the stateful control step feeds: the proof that a speed-up of
the step or the simulation loop changed no number.

Run: python benchmarks/sim_digest.py [--against REV]
Prints one digest per item and a total:

- ``simulate`` of every boom in booms/, modes exact and paper: the series arrays' bytes and
  the segments' figures (repr, exact for floats); a failing run's message instead;
- the pseudo-inverse strategy's run of every boom (``saturate`` with n = 0);
- the joystick trace booms/paper-forwarder-joystick.csv replayed on the paper boom and on its
  accelerated variant, both modes, with and without a tip ramp (tip_accel, tip_jerk);
- the Python side of ``verify_memory`` (the exported tables' twin schedule, sampled nodes;
  acceleration limits added to the booms without them; every harness line and every step
  result), in both modes.

--against REV (a git revision): also run this script on REV's tree (``git archive``, a
subprocess) and print whether every digest is the same.
"""

from __future__ import annotations

import ast
import dataclasses
import hashlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from revision import extract  # benchmarks/revision.py (scripts run from benchmarks/)

ROOT = Path(__file__).resolve().parent.parent
#: acceleration and deceleration limits for the booms without any [rad/s², m/s²]
EXTRA_ACCEL = ((0.8, 1.5, 2.0, 1.0), (1.6, 3.0, 1.0, 2.0))


def _digest(*parts: object) -> str:
    h = hashlib.sha256()
    for part in parts:
        h.update(part if isinstance(part, bytes) else repr(part).encode())
    return h.hexdigest()[:16]


def _run_digest(run) -> str:
    return _digest(run.series.tobytes(), run.series.shape, repr(run.segments))


def digests() -> dict[str, str]:
    """Item name → digest, computed with the boomtool found first on sys.path."""
    import numpy as np

    from boomtool.adapters.export import verify
    from boomtool.adapters.io.joystick import read_joystick
    from boomtool.adapters.io.loader import load_spec
    from boomtool.core import control
    from boomtool.core.control import Controller
    from boomtool.core.errors import SimulationError
    from boomtool.core.replay import replay_joystick
    from boomtool.core.schedule import make_schedule
    from boomtool.core.simulate import simulate, simulate_cycle
    from boomtool.core.strategies import factory
    from boomtool.core.table_design import design_tables, table_domain
    from boomtool.core.tables import TableTwinSchedule

    out: dict[str, str] = {}
    booms = sorted((ROOT / "booms").glob("*.yaml"))
    for path in booms:
        spec = load_spec(path)
        for mode in ("exact", "paper"):
            try:
                res = simulate(spec, mode=mode)
                out[f"simulate {path.stem} {mode}"] = _digest(*map(_run_digest, res.cycles))
            except SimulationError as exc:
                out[f"simulate {path.stem} {mode}"] = _digest("error", str(exc))
        parts = []
        for cycle in spec.cycles:
            try:
                parts.append(_run_digest(simulate_cycle(
                    spec, cycle, strategy=factory("pseudo-inverse", spec))))
            except SimulationError as exc:
                parts.append(str(exc))
        out[f"pseudo-inverse {path.stem}"] = _digest(*parts)
    trace = read_joystick(ROOT / "booms" / "paper-forwarder-joystick.csv")
    for name in ("paper-forwarder", "paper-forwarder-accel"):
        spec = load_spec(ROOT / "booms" / f"{name}.yaml")
        ramped = dataclasses.replace(spec, control=dataclasses.replace(
            spec.control, tip_accel=3.0, tip_jerk=30.0))
        for label, s in (("", spec), (" ramp", ramped)):
            for mode in ("exact", "paper"):
                res = replay_joystick(s, trace, (3.0, 1.0), 2.0, mode)
                out[f"joystick {name}{label} {mode}"] = _digest(_run_digest(res.run),
                                                                res.release_drift_m)
    # verify_memory's Python side: its harness lines and every control_step it calls
    step = control.control_step
    for path in booms:
        spec = load_spec(path)
        r_range, z_range = table_domain(spec)
        tables = design_tables(make_schedule(spec.schedule), r_range, z_range, 2e-3, 1 << 16,
                               "float32", "sampled")
        twin = TableTwinSchedule(tables)
        for mode in ("exact", "paper"):
            ctrl = Controller.from_spec(spec, twin, mode)  # type: ignore[arg-type]
            if not ctrl.accel_limited:
                ctrl = dataclasses.replace(ctrl, accel=EXTRA_ACCEL[0], decel=EXTRA_ACCEL[1])
            results: list[tuple] = []
            sent: list[str] = []

            def record(*args, results=results, **kwargs):
                res = step(*args, **kwargs)
                results.append(tuple(res))
                return res

            def harness(lines: list[str], sent: list[str] = sent) -> list[str]:
                sent.extend(lines)
                return ["0 0 0 0 0" for line in lines]

            verify.control_step = record  # type: ignore[attr-defined]
            try:
                runs = verify.standard_runs(spec, ctrl)
                verify.verify_memory(harness, spec, None, ctrl, runs)  # type: ignore[arg-type]
            finally:
                verify.control_step = step  # type: ignore[attr-defined]
            values = np.array([[*r[0], r[1], *r[2], *r[3], *r[4:]] for r in results], float)
            out[f"verify_memory {path.stem} {mode}"] = _digest(
                *map(_run_digest, runs), values.tobytes(), values.shape, "\n".join(sent))
    return out


def _print(items: dict[str, str]) -> None:
    for key, value in items.items():
        print(f"  {key:<48} {value}")
    print(f"  {'total':<48} {_digest(sorted(items.items()))}")


def against(rev: str) -> None:
    """Print this tree's digests and whether REV's are the same."""
    new = digests()
    with tempfile.TemporaryDirectory() as tmp:
        old = extract(rev, Path(tmp) / "old")
        code = (f"import sys; sys.path.insert(0, {str(old)!r}); "
                f"sys.path.insert(1, {str(ROOT / 'benchmarks')!r}); "
                f"import sim_digest; print(repr(sim_digest.digests()))")
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        text = subprocess.run([sys.executable, "-c", code], check=True, cwd=old, env=env,
                              capture_output=True, text=True).stdout
    ref = ast.literal_eval(text.strip().splitlines()[-1])
    print(f"digests of this tree against {rev}")
    for key in sorted(set(new) | set(ref)):
        same = new.get(key) == ref.get(key)
        print(f"  {key:<48} {new.get(key, '-'):<16} {'identical' if same else 'DIFFERENT'}")
    print("all identical" if new == ref else "SOME DIFFER")


if __name__ == "__main__":
    if "--against" in sys.argv:
        against(sys.argv[sys.argv.index("--against") + 1])
    else:
        print("digests of this tree")
        _print(digests())
