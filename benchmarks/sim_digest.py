"""SHA-256 digests of everything the stateful control step feeds: the proof that a speed-up of
the step or the simulation loop changed no number.

Run: python benchmarks/sim_digest.py [--against REV] [--quick]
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
subprocess) and print whether every digest is the same. --quick (CI, benchmarks/_quick.py): the
paper boom only (not its accelerated variant), verify_memory on the random command sequences only
(not along the cycles).
"""

from __future__ import annotations

import ast
import dataclasses
import hashlib
import importlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import _quick  # benchmarks/_quick.py (scripts run from benchmarks/)
from revision import extract  # benchmarks/revision.py

if TYPE_CHECKING:  # names for the type checker only: digests() runs on older trees too
    from boomtool.core.control import SaturationMode
    from boomtool.core.schedule import Schedule

ROOT = Path(__file__).resolve().parent.parent
#: acceleration and deceleration limits for the booms without any [rad/s², m/s²]
EXTRA_ACCEL = ((0.8, 1.5, 2.0, 1.0), (1.6, 3.0, 1.0, 2.0))
MODES: tuple[SaturationMode, ...] = ("exact", "paper")


def _digest(*parts: object) -> str:
    h = hashlib.sha256()
    for part in parts:
        h.update(part if isinstance(part, bytes) else repr(part).encode())
    return h.hexdigest()[:16]


def _verify_module() -> Any:
    """The back-to-back checks of the boomtool imported (this tree's or an older one's:
    boomtool.adapters.verify.back_to_back, before that boomtool.adapters.export.verify), typed
    Any: their names and signatures are those of that revision."""
    for name in ("boomtool.adapters.verify.back_to_back", "boomtool.adapters.export.verify"):
        try:
            return importlib.import_module(name)
        except ModuleNotFoundError:
            continue
    raise SystemExit("boomtool has no verify module (adapters/verify/back_to_back.py or "
                     "adapters/export/verify.py)")


def _run_digest(run: Any) -> str:
    """The digest of a cycle's run (a CycleResult of whichever boomtool is imported)."""
    return _digest(run.series.tobytes(), run.series.shape, repr(run.segments))


def digests(quick: bool = False) -> dict[str, str]:
    """Item name → digest, computed with the boomtool found first on sys.path (``quick``: the
    reduced set of the module doc's --quick)."""
    import numpy as np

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

    verify = _verify_module()
    out: dict[str, str] = {}
    booms = sorted((ROOT / "booms").glob("*.yaml"))
    if quick:
        booms = [p for p in booms if p.stem == "paper-forwarder"]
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
    for name in ("paper-forwarder",) if quick else ("paper-forwarder", "paper-forwarder-accel"):
        spec = load_spec(ROOT / "booms" / f"{name}.yaml")
        ramped = dataclasses.replace(spec, control=dataclasses.replace(
            spec.control, tip_accel=3.0, tip_jerk=30.0))
        for label, s in (("", spec), (" ramp", ramped)):
            for mode in MODES:
                replayed = replay_joystick(s, trace, (3.0, 1.0), 2.0, mode)
                out[f"joystick {name}{label} {mode}"] = _digest(_run_digest(replayed.run),
                                                                replayed.release_drift_m)
    # verify_memory's Python side: its harness lines and every control_step it calls
    step = control.control_step
    for path in booms:
        spec = load_spec(path)
        assert spec.schedule is not None  # (every bundled boom has one)
        r_range, z_range = table_domain(spec)
        tables = design_tables(make_schedule(spec.schedule), r_range, z_range, 2e-3, 1 << 16,
                               "float32", "sampled")
        twin = cast("Schedule", TableTwinSchedule(tables))  # a Schedule by its methods
        for mode in MODES:
            ctrl = Controller.from_spec(spec, twin, mode)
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

            verify.control_step = record
            try:
                runs = [] if quick else verify.standard_runs(spec, ctrl)
                # the harness: a callable (run_harness takes one); the package: not read
                verify.verify_memory(harness, spec, None, ctrl, runs)
            finally:
                verify.control_step = step
            values = np.array([[*r[0], r[1], *r[2], *r[3], *r[4:]] for r in results], float)
            out[f"verify_memory {path.stem} {mode}"] = _digest(
                *map(_run_digest, runs), values.tobytes(), values.shape, "\n".join(sent))
    return out


def _print(items: dict[str, str]) -> None:
    for key, value in items.items():
        print(f"  {key:<48} {value}")
    print(f"  {'total':<48} {_digest(sorted(items.items()))}")


def against(rev: str, quick: bool = False) -> None:
    """Print this tree's digests and whether REV's are the same."""
    new = digests(quick)
    with tempfile.TemporaryDirectory() as tmp:
        old = extract(rev, Path(tmp) / "old")
        code = (f"import sys; sys.path.insert(0, {str(old)!r}); "
                f"sys.path.insert(1, {str(ROOT / 'benchmarks')!r}); "
                f"import sim_digest; print(repr(sim_digest.digests({quick})))")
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
    quick = _quick.take_flag(sys.argv)
    if "--against" in sys.argv:
        against(sys.argv[sys.argv.index("--against") + 1], quick)
    else:
        print("digests of this tree")
        _print(digests(quick))
