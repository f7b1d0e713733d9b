"""The generated C step in the simulator's loop (boomtool.adapters.sil, issue 29): it runs the
cycles and the scenario battery as the Python step does on the same look-up tables, check
judges it by default and says so, it is built once per spec and cached."""

from __future__ import annotations

import dataclasses
import functools
import json
import pickle
import shutil

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from boomtool.adapters import sil
from boomtool.adapters.export.c_code import build_c_package
from boomtool.adapters.export.package import bounded_options, export_options
from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.verify.back_to_back import STEP_TOL
from boomtool.app.check import JudgedController
from boomtool.app.cli import cli
from boomtool.core.backend import PYTHON_STEP
from boomtool.core.control import Controller, valve_commands
from boomtool.core.cycles import standard_cycles
from boomtool.core.measures import measure
from boomtool.core.scenarios import battery, plant_variants, scenario_series
from boomtool.core.schedule import make_schedule
from boomtool.core.simulate import SPEED_COLUMNS, simulate_cycle
from boomtool.core.spec import JOINT_NAMES
from boomtool.core.tables import TableTwinSchedule

from .conftest import BOOMS, PAPER
from .test_scenarios import ramped

pytestmark = pytest.mark.usefixtures("require_compiler")
SPECS = ["paper-forwarder", "paper-forwarder-accel", "harvester-long-reach", "truck-loader",
         "truck-loader-offset"]


class _PythonOnTables:
    """The Python step on the C package's own tables: the oracle the C step must equal."""

    name = "python"

    def __init__(self, spec):
        pkg = build_c_package(spec, bounded_options(spec, export_options(None, {})))
        self._impl = dataclasses.replace(PYTHON_STEP, schedule=TableTwinSchedule(pkg.tables))

    def implementation(self, spec):
        return self._impl


def _limits(spec) -> np.ndarray:
    return np.array([max(spec.joints[n].speed_pos, spec.joints[n].speed_neg)
                     for n in JOINT_NAMES])


def _load(name: str):
    return load_spec(BOOMS / f"{name}.yaml")


@pytest.fixture(scope="module")
def valve_truck():
    return ramped(_load("truck-loader"), valves=True)


@pytest.mark.parametrize("name", [pytest.param(n, marks=[] if n == "paper-forwarder-accel"
                                               else [pytest.mark.slow]) for n in SPECS])
def test_cycles_through_the_c_step_equal_python_on_the_tables(name):
    # slow for four of the five: a build (~3 s) and both loops per boom
    spec = _load(name)
    oracle, c = _PythonOnTables(spec), sil.CBackend()
    limits = _limits(spec)
    for cycle in standard_cycles(spec):
        a = simulate_cycle(spec, cycle, backend=oracle)
        b = simulate_cycle(spec, cycle, backend=c)
        assert [s.time_s for s in a.segments] == pytest.approx([s.time_s for s in b.segments],
                                                               abs=2e-3)
        n = min(len(a.series), len(b.series))
        speed = np.abs(a.series[:n, SPEED_COLUMNS] - b.series[:n, SPEED_COLUMNS]) / limits
        # float32 against float64 in closed loop: an event (a limit reached, the active joints
        # changing, a table cell edge crossed: the gradient jumps there) may fall a step
        # apart, and the two differ for some tens of ms until the tracking brings them together
        # (harvester fell-far: 36 of 23533 rows above STEP_TOL, at most 2.5 STEP_TOL)
        assert np.quantile(speed.max(axis=1), 0.995) <= STEP_TOL, cycle.name
        assert speed.max() <= 10 * STEP_TOL, (cycle.name, speed.max())
        assert np.abs(a.series[:n, 2:6] - b.series[:n, 2:6]).max() <= 3e-4  # harvester 1.6e-4


@pytest.mark.slow  # the whole battery on four plants, twice (~45 s)
def test_the_valve_trucks_battery_through_the_c_step_equals_python_on_the_tables(valve_truck):
    _battery_agrees(valve_truck, battery(valve_truck), plant_variants(valve_truck))


def test_the_valve_trucks_releases_and_stops_through_the_c_step(valve_truck):
    scenarios = [s for s in battery(valve_truck) if s.kind in ("release", "end_stop")][:4]
    plants = plant_variants(valve_truck)
    _battery_agrees(valve_truck, scenarios, (plants[0], plants[-1]))


def _battery_agrees(spec, scenarios, plants):
    """Every scenario's positions within 0.1 mm / mrad and its gate measures within a small
    share of their thresholds, C step against the Python step on the same tables."""
    oracle, c = _PythonOnTables(spec), sil.CBackend()
    ctrl = Controller.from_spec(spec, make_schedule(spec.schedule))
    for sc in scenarios:
        for variant in plants:
            a = scenario_series(spec, sc, variant, backend=oracle)
            b = scenario_series(spec, sc, variant, backend=c)
            n = min(len(a), len(b))
            assert abs(len(a) - len(b)) <= 5, (sc.name, variant.name)  # settled 5 ms apart
            assert np.abs(a[:n, 2:6] - b[:n, 2:6]).max() <= 1e-4, (sc.name, variant.name)
            ma, mb = (measure(spec, ctrl, sc, variant, s) for s in (a, b))
            where = (sc.name, variant.name)
            assert mb.end_stop.value == pytest.approx(ma.end_stop.value, abs=5e-3), where
            assert mb.off_line_m.value == pytest.approx(ma.off_line_m.value, abs=5e-4), where
            assert (mb.stop_distance_m or 0.0) == pytest.approx(ma.stop_distance_m or 0.0,
                                                                abs=1e-3), where
            assert mb.accel.value == pytest.approx(ma.accel.value, abs=2e-3), where


def _check_json(args, monkeypatch=None) -> dict:
    done = CliRunner().invoke(cli, ["check", *args, "--json"])
    assert done.exit_code in (0, 1), done.output
    return json.loads(done.output)


@pytest.mark.slow  # check twice on the truck loader, full battery (~45 s)
def test_check_judges_the_c_step_by_default_and_names_it():
    truck = str(BOOMS / "truck-loader.yaml")
    c = _check_json([truck])["variants"][0]
    py = _check_json([truck, "--controller", "python"])["variants"][0]
    assert c["controller"] == "c" and py["controller"] == "python"
    assert [r["scenario"] for r in c["scenarios"]] == [r["scenario"] for r in py["scenarios"]]
    # the same verdicts; the values differ by what the tables change (the C runs on them)
    for gc, gp in zip(c["gates"], py["gates"], strict=True):
        assert gc["gate"] == gp["gate"] and gc["passed"] == gp["passed"], gc["gate"]
        if gc["value"] is not None:
            assert gc["value"] == pytest.approx(gp["value"], rel=0.02, abs=1e-3), gc["gate"]


def test_check_quick_names_the_controller_in_json_junit_and_text(tmp_path):
    junit = tmp_path / "check.xml"
    done = CliRunner().invoke(cli, ["check", str(PAPER), "--scenarios", "quick",
                                    "--junit", str(junit)])
    assert "controller judged: c (the generated C step" in done.output
    assert '<property name="controller" value="c"' in junit.read_text()


def test_without_a_compiler_auto_judges_python_and_warns(monkeypatch):
    monkeypatch.setattr(sil, "available", lambda: False)
    judged = JudgedController("auto")
    assert judged.name == "python" and "no C compiler found" in judged.notes[0]
    assert judged.implementation(_load("paper-forwarder")) is PYTHON_STEP
    assert judged.label() == "python"
    done = CliRunner().invoke(cli, ["check", str(PAPER), "--scenarios", "none",
                                    "--controller", "c"])
    assert done.exit_code == 2 and "no C compiler" in done.output


def test_auto_falls_back_to_python_when_the_c_step_does_not_build(monkeypatch):
    def broken(self, spec):
        from boomtool.core.errors import ExportError

        raise ExportError("export refused: a field the C step cannot carry")

    monkeypatch.setattr(sil.CBackend, "implementation", broken)
    judged = JudgedController("auto")
    assert judged.implementation(_load("paper-forwarder")) is PYTHON_STEP
    assert judged.label() == "python" and "could not be built" in judged.notes[-1]
    strict = JudgedController("c")
    with pytest.raises(Exception, match="export refused"):
        strict.implementation(_load("paper-forwarder"))


def test_the_library_is_cached_on_disk_and_the_backend_pickles(tmp_path, monkeypatch):
    monkeypatch.setenv("BOOMTOOL_CACHE_DIR", str(tmp_path))
    sil.clear_loaded()
    spec = _load("paper-forwarder-accel")
    sil.CBackend().implementation(spec)
    (built,) = (tmp_path / "sil").iterdir()
    assert (built / "step.so").is_file() and not list((tmp_path / "sil").glob("build-*"))
    sil.clear_loaded()

    def no_compiler(*args, **kwargs):
        raise AssertionError("compiled again although the library is cached")

    monkeypatch.setattr(sil.subprocess, "run", no_compiler)
    backend = pickle.loads(pickle.dumps(sil.CBackend()))
    impl = backend.implementation(spec)
    assert impl.name == "c"
    # a changed spec is another library
    other = dataclasses.replace(spec, control=dataclasses.replace(spec.control,
                                                                  tracking_gain=15.0))
    monkeypatch.undo()
    monkeypatch.setenv("BOOMTOOL_CACHE_DIR", str(tmp_path))
    sil.CBackend().implementation(other)
    assert len(list((tmp_path / "sil").iterdir())) == 2
    sil.clear_loaded()
    shutil.rmtree(tmp_path / "sil")


@functools.cache
def _valve_spec():
    return ramped(_load("truck-loader"), valves=True)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4))
def test_the_c_valve_commands_equal_python(shares):
    spec = _valve_spec()
    ctrl = Controller.from_spec(spec, make_schedule(spec.schedule))
    impl = sil.CBackend().implementation(spec)
    # the step's speeds are floats in the C: compare on float32 values (a speed of 1e-274
    # is 0 there, and 0 commands no dead-band jump)
    speeds = [float(np.float32(v * top)) for v, top in zip(shares, ctrl.speed_pos,
                                                           strict=True)]
    assert impl.valve(ctrl, speeds) == pytest.approx(valve_commands(ctrl, speeds), rel=1e-6,
                                                      abs=1e-7)


def test_simulate_cli_runs_the_c_step():
    done = CliRunner().invoke(cli, ["simulate", str(PAPER), "--controller", "c", "--json"])
    assert done.exit_code == 0, done.output
    segments = json.loads(done.output)["cycles"][0]["segments"]
    assert [round(s["time_s"], 3) for s in segments] == [4.0, 4.0, 5.655]
    bad = CliRunner().invoke(cli, ["simulate", str(PAPER), "--controller", "c", "--mode",
                                   "paper"])
    assert bad.exit_code == 2 and "saturates exactly" in bad.output


@pytest.mark.slow  # five valve models, each built (~4 s), 10^5 steps in all through both steps
def test_1e5_random_steps_through_the_c_equal_python_within_their_ramps():
    """Issue 27's property at 10^5 states: random valve models (lag 0-150 ms, delay 0-50 ms,
    dead band 0-10 %), random command sequences (holds, releases, reversals, both joystick
    modes) and state jumps on the truck loader with ramps: from the same memory every step the
    C step's speeds equal the Python step's within the back-to-back tolerance, and neither
    changes a joint's speed by more than its acceleration and deceleration limits allow."""
    from boomtool.core.control import StepState, control_step, reachable_speeds

    rng = np.random.default_rng(27)
    base = ramped(_load("truck-loader"), valves=False)
    steps, worst_speed, worst_ramp = 0, 0.0, -1.0
    for _ in range(5):
        lag, delay, band = rng.uniform(0.0, 0.15), rng.uniform(0.0, 0.05), rng.uniform(0, 0.1)
        joints = {n: dataclasses.replace(j, valve_lag=lag, valve_delay=delay,
                                         valve_dead_band=band)
                  for n, j in base.joints.items()}
        spec = dataclasses.replace(base, joints=joints)
        oracle = _PythonOnTables(spec).implementation(spec)
        impl = sil.CBackend().implementation(spec)
        ctrl = Controller.from_spec(spec, oracle.schedule)
        assert isinstance(oracle, type(impl)) and ctrl.valve_model == (lag + delay > 0)
        limits = _limits(spec)
        lower, upper = np.array(ctrl.lower), np.array(ctrl.upper)
        q = (lower + upper) / 2.0
        state = StepState()
        command = (0.0, 0.0, 0.0, False)
        for k in range(20_000):
            if k % 2000 == 0:  # a crane at rest somewhere else (a jump with the joints
                # moving would ask for a stop no ramp allows before the nearer limit)
                q = rng.uniform(lower + 0.02 * (upper - lower), upper - 0.02 * (upper - lower))
                state = StepState()
            if k % 150 == 0:  # a new command: a hold, a reversal or a release
                speed = rng.choice([0.0, 0.3, 0.6, 1.0])
                heading = rng.uniform(0.0, 2.0 * np.pi)
                command = (speed * np.cos(heading), speed * np.sin(heading),
                           rng.uniform(-0.3, 0.3) * (speed > 0), bool(rng.random() < 0.3))
            prev = list(state.speed)
            c_state = state.copy()
            res_c = impl.step(ctrl, tuple(q), *command, c_state)
            res_p = control_step(ctrl, tuple(q), *command, state)
            diff = np.abs(np.subtract(res_c.joint_speed, res_p.joint_speed)) / limits
            worst_speed = max(worst_speed, float(diff.max()))
            for speeds in (res_p.joint_speed, res_c.joint_speed):
                for i, up, down in ctrl.accel_steps:
                    lo, hi = reachable_speeds(prev[i], up, down)
                    worst_ramp = max(worst_ramp, (speeds[i] - hi) / max(hi - prev[i], 1e-12),
                                     (lo - speeds[i]) / max(prev[i] - lo, 1e-12))
            q = np.clip(q + ctrl.dt * np.array(res_p.joint_speed), lower, upper)
            steps += 1
    assert steps == 100_000
    assert worst_speed <= STEP_TOL, worst_speed
    assert worst_ramp <= 1e-3, worst_ramp  # float32 rounding of the C's speeds
