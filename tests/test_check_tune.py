"""boomtool check (every gate fails on a variant built to fail it, JUnit, --jobs) and tune."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from click.testing import CliRunner

from boomtool.adapters.io import check_results
from boomtool.adapters.verify.back_to_back import find_compiler
from boomtool.app import check as gating
from boomtool.app.cli import cli
from boomtool.core import gates as core_gates

from .conftest import BOOMS, PAPER


def variant(tmp_path: Path, name: str, edit) -> Path:
    text = edit(PAPER.read_text().replace("name: paper-forwarder", f"name: {name}"))
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


def gate(result: core_gates.VariantResult, name: str) -> core_gates.GateResult:
    return next(g for g in result.gates if g.gate == name)


def gates_without_export(path: Path, criteria: gating.Criteria | None = None,
                         scenarios: str = "none"):
    """The gates of a valid spec file like check_variant, but without the export gates (the C
    export and its verification are most of a check's time; test_export_gate and the booms/
    runs cover them) and, by default, without the scenario battery (tests/test_scenarios.py
    and the booms/ runs cover it): the motion gates judge the cycles."""
    from boomtool.adapters.io.loader import load_spec

    spec = load_spec(path)
    thresholds, _ = (criteria or gating.Criteria()).for_variant(spec.name)
    return core_gates.evaluate_spec(spec, thresholds, scenarios=scenarios)


@pytest.fixture(scope="module")
def paper_result(booms_serial):
    """check_variant of the paper boom at the default criteria (one of the booms/ runs)."""
    return next(r for r in booms_serial if Path(r.path).name == PAPER.name)


@pytest.mark.slow
def test_paper_boom_fails_the_motion_gates_and_the_export_tolerance(paper_result):
    # the paper's boom has no acceleration limits and no valve model: pushed into its stops
    # it arrives at full speed, and on slower valves too; and its one-circle schedule (a
    # 1.4 m band) cannot be tabulated to 5 mm in 64 KiB; its data sheet: the reconstructed
    # boom cylinder needs 4.67:1 over the paper's 115 deg (stroke), and its unramped speed
    # steps overload the actuators (pressure_margin: docs/datasheet.md)
    failed = [g.gate for g in paper_result.gates if g.passed is False]
    assert failed == ["pressure_margin", "stroke", "end_stop_speed", "accel_limits", "robust",
                      "export_tolerance"], failed
    assert "4.67:1" in gate(paper_result, "stroke").message
    assert "carrying the rated payload" in gate(paper_result, "pressure_margin").message
    assert "slew, boom, jib, extension: no acceleration limit" in gate(
        paper_result, "accel_limits").message
    assert "scenario end-stop-" in gate(paper_result, "end_stop_speed").message
    assert [g.gate for g in paper_result.gates] == list(core_gates.GATES)
    tol = gate(paper_result, "export_tolerance")
    assert tol.threshold == 5.0 and 5.0 < tol.value < 10.0
    assert "does not meet the export tolerance 5 mm" in tol.message
    assert gate(paper_result, "table_error").passed  # the 10 mm CI threshold


@pytest.mark.slow
def test_paper_boom_gate_values(paper_result):
    assert 0.8 < gate(paper_result, "capacity_path").value < gate(paper_result,
                                                                     "capacity_mean").value
    assert 0.2 < gate(paper_result, "d3_lag").value < 0.5     # the paper's 1.4 m band
    assert 0.2 < gate(paper_result, "singularity").value < 0.3  # θ2 ~ 15 deg at C
    assert gate(paper_result, "pump_limited").value == 0.0    # no hydraulics section
    # its own cycle never runs into a stop; the battery's pushes do, at full speed
    from boomtool.adapters.io.loader import load_spec

    spec = load_spec(PAPER)
    run = core_gates.simulate_cycle(spec, spec.cycles[0])
    assert max(core_gates.end_stop_speeds(spec, run).values()) < 1e-6
    assert gate(paper_result, "end_stop_speed").value > 0.9
    # the only warnings: the end stops no push reached (the extension is scheduled inside)
    assert paper_result.warnings and all("did not reach its" in w for w in paper_result.warnings)


def test_invalid_spec_fails_valid(tmp_path):
    path = variant(tmp_path, "broken", lambda t: t.replace("boom_length_m: 3.7",
                                                           "boom_length_m: -3.7"))
    g = gate(gating.check_variant(str(path), gating.Criteria()), "valid")
    assert g.passed is False
    assert "boom_length_m: -3.7: must be greater than zero" in g.message


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_capacity_gates_name_value_and_threshold(tmp_path):
    # a heavy extension kept fully out everywhere: capacity lost wherever it need not be out
    path = variant(tmp_path, "always-out", lambda t: t.replace(
        "  lower: {r_centre_m: 3.5, rho_min_m: 3.5, rho_max_m: 4.9}",
        "  lower: {r_centre_m: 3.5, rho_min_m: 3.5, rho_max_m: 4.9}\n  d3_low_m: 1.4").replace(
        "extension: {mass_kg: 95, com_m: 2.7}", "extension: {mass_kg: 900, com_m: 2.7}"))
    criteria = gating.criteria_from_mapping(
        {"defaults": {"capacity_mean": 0.9, "capacity_p5": 0.6}}, "gate.yaml")
    result = gates_without_export(path, criteria)
    for name, limit in (("capacity_mean", 0.9), ("capacity_p5", 0.6)):
        g = gate(result, name)
        assert g.passed is False
        assert g.value < limit and g.threshold == limit
        assert f"{g.value:.3f} is below the threshold {limit:.3f}" in g.message
    g = gate(result, "capacity_path")  # the path at 1 m/s too
    assert g.passed is False and g.value < 0.75 and g.threshold == 0.75
    assert f"paper-abc: the capacity ratio along the path drops to {g.value:.3f}" in g.message
    # the same boom with the capacity-fitted schedule passes those thresholds
    from boomtool.adapters.io.loader import load_spec, save_spec
    from boomtool.core.fit import fit

    tuned = tmp_path / "tuned.yaml"
    save_spec(fit(load_spec(path), "circles", grid=80, nd3=21).spec, tuned)
    result = gates_without_export(tuned, criteria)
    assert gate(result, "capacity_mean").passed and gate(result, "capacity_p5").passed


def test_failed_cycle_and_slowdown(tmp_path):
    # a straight segment between two reachable points that leaves the workspace
    path = variant(tmp_path, "hole", lambda t: t.replace(
        "waypoints_m: [[1.5, 1.0], [5.5, 1.0], [5.5, -3.0], [1.5, 1.0]]",
        "waypoints_m: [[3.5, 7.0], [0.4, 0.3]]"))
    g = gate(gates_without_export(path), "cycles")
    assert g.passed is False and "1 of 1 cycle(s) failed" in g.message
    assert "segment 1" in g.message
    fast = variant(tmp_path, "fast", lambda t: t.replace("speed_m_per_s: 1.0",
                                                         "speed_m_per_s: 5.0"))
    g = gate(gates_without_export(fast), "slowdown")
    assert g.passed is False and g.value > 0.25 and g.threshold == 0.25
    assert "slower than its ideal time (threshold 25.0%)" in g.message


def test_singularity_gate(tmp_path):
    # jib allowed to 0 deg and a cycle that starts with the jib stretched to 0.1 deg
    # (θ1 = 60 deg, d3 = 1.4 m) and folds it in
    path = variant(tmp_path, "stretched", lambda t: t.replace(
        "    lower_deg: 2\n", "    lower_deg: 0\n").replace(
        "waypoints_m: [[1.5, 1.0], [5.5, 1.0], [5.5, -3.0], [1.5, 1.0]]",
        "waypoints_m: [[7.22669, 5.76298], [5.7267, 5.763]]"))
    g = gate(gates_without_export(path), "singularity")
    assert g.passed is False and 0 <= g.value < 0.01 and g.threshold == 0.15
    assert "|sin θ2| = 0.00" in g.message and "below the threshold 0.15" in g.message


def test_singularity_threshold_outside_the_jib_range_is_a_warning():
    criteria = gating.criteria_from_mapping({"defaults": {"singularity_sin": 0.03}}, "g.yaml")
    thresholds, _ = criteria.for_variant("paper-forwarder")
    from boomtool.adapters.io.loader import load_spec

    warnings = core_gates.gate_warnings(load_spec(PAPER), thresholds)
    assert len(warnings) == 1 and "the gate cannot trip" in warnings[0]
    assert "raise singularity_sin above 0.035" in warnings[0]  # sin 2 deg
    with pytest.raises(gating.CriteriaError, match="singularity: no longer a threshold; use "
                                                   "singularity_sin"):
        gating.criteria_from_mapping({"defaults": {"singularity": 0}}, "g.yaml")


# the circles `fit --design-speed none` gives the paper boom (a 1.42 m band): the jib folds
# faster than the schedule, and the boom runs into its upper stop at 56 % of its speed limit
FAST_CIRCLES = """schedule:
  type: circles
  z_c_m: 2.3943
  upper: {r_centre_m: 0.692, rho_min_m: 5.6189, rho_max_m: 7.0428}
  lower: {r_centre_m: -6.4986, rho_min_m: 12.8095, rho_max_m: 14.2334}
  d3_low_m: 0.0
  d3_high_m: 1.4
"""


def test_end_stop_speed_gate(tmp_path):
    path = variant(tmp_path, "end-stop", lambda t: t.replace(
        """schedule:                   # the paper's simulation: one circle, r1 = r2 = r_c
  type: circles
  z_c_m: 0.65
  upper: {r_centre_m: 3.5, rho_min_m: 3.5, rho_max_m: 4.9}
  lower: {r_centre_m: 3.5, rho_min_m: 3.5, rho_max_m: 4.9}
""", FAST_CIRCLES))
    g = gate(gates_without_export(path), "end_stop_speed")
    # the worst arrival over the cycles and the scenario battery, on achieved speed
    assert g.passed is False and g.value >= 0.4 and g.threshold == 0.10
    assert "reaches its position limit at" in g.message
    from boomtool.adapters.io.loader import load_spec

    spec = load_spec(path)
    cycle = next(c for c in spec.cycles if c.name == "paper-abc")
    run = core_gates.simulate_cycle(spec, cycle)
    assert 0.4 < core_gates.end_stop_speeds(spec, run)["boom"] < 0.7  # the cycle's own


@pytest.mark.slow
def test_d3_lag_gate_fails_the_harvester(booms_serial):
    result = next(r for r in booms_serial if r.variant == "harvester-long-reach")
    g = gate(result, "d3_lag")
    assert g.passed is False and 1.0 < g.value < 1.5 and g.threshold == 0.5
    assert "the extension lags its schedule by" in g.message


def test_pump_limited_gate(tmp_path):
    truck = BOOMS / "truck-loader.yaml"
    text = truck.read_text().replace("pump_flow_l_per_min: 60", "pump_flow_l_per_min: 25")
    text = text.replace("urdf: truck-loader.urdf", f"urdf: {truck.parent / 'truck-loader.urdf'}")
    path = tmp_path / "small-pump.yaml"
    path.write_text(text)
    from boomtool.adapters.io.loader import load_spec

    spec = load_spec(path)
    runs = core_gates.simulate_runs(spec)
    evaluation = core_gates.evaluate_spec(spec, runs=runs, scenarios="none")
    g = evaluation.gate("pump_limited")
    assert g.passed is False and g.value > 0.3 and g.threshold == 0.3
    assert "truck-load: the pump limits the speed for" in g.message
    assert evaluation.gate("export").passed is None  # not run
    from boomtool.adapters.io.results import sim_to_json
    from boomtool.core.simulate import SimResult

    data = sim_to_json(SimResult(spec.name, "exact", 1e-3, (runs[0].result,)))
    pumped = sum(s["pump_limited_s"] for s in data["cycles"][0]["segments"])
    assert pumped == pytest.approx(g.value * runs[0].result.time_s, abs=1e-5)


def test_joint_limit_gate(monkeypatch):
    # the exact controller cannot exceed a limit, so the simulation is doctored to show the
    # gate reads every step
    real = core_gates.simulate_cycle

    def doctored(spec, cycle, *args, **kwargs):
        run = real(spec, cycle, *args, **kwargs)
        run.series[10, 3] = spec.joints["boom"].upper + 0.01
        return run

    monkeypatch.setattr(core_gates, "simulate_cycle", doctored)
    g = gate(gates_without_export(PAPER), "joint_limits")
    assert g.passed is False
    assert "boom position: limit exceeded by" in g.message and "threshold 1e-06" in g.message


@pytest.mark.slow  # a C export with verification
def test_export_gate(monkeypatch):
    from boomtool.adapters.verify import back_to_back as verify

    monkeypatch.setattr(verify, "FLOAT_TWIN_TOL", 0.0)  # any float rounding now fails
    tight = gating.Criteria(defaults={**core_gates.DEFAULT_THRESHOLDS, "table_error_mm": 1.0})
    result = gating.check_variant(str(PAPER), tight)
    g = gate(result, "export")
    assert g.passed is False
    assert "verification failed: lookup d3: C vs numpy float32 twin" in g.message
    t = gate(result, "table_error")  # the paper's own circles: 7.4 mm in 64 KiB
    assert t.passed is False and t.threshold == 1.0 and 5.0 < t.value < 10.0
    assert f"d3 table error bound {t.value:.2f} mm" in t.message
    assert "above the threshold 1 mm" in t.message


def test_criteria_override_per_variant_and_errors():
    criteria = gating.criteria_from_mapping(
        {"defaults": {"slowdown": 0.1},
         "variants": {"paper-forwarder": {"slowdown": 0.5, "gates": {"export": False}}}},
        "gate.yaml")
    thresholds, enabled = criteria.for_variant("paper-forwarder")
    assert thresholds["slowdown"] == 0.5 and not enabled["export"]
    assert criteria.for_variant("other")[0]["slowdown"] == 0.1
    with pytest.raises(gating.CriteriaError, match=r"gate\.yaml: defaults\.speedup: unknown"):
        gating.criteria_from_mapping({"defaults": {"speedup": 1}}, "gate.yaml")
    with pytest.raises(gating.CriteriaError, match="must be a finite number >= 0"):
        gating.criteria_from_mapping({"defaults": {"slowdown": -1}}, "gate.yaml")


def test_criteria_naming_an_unknown_variant_is_a_usage_error(tmp_path):
    gate_file = tmp_path / "gate.yaml"
    gate_file.write_text("variants:\n  paper-forwarderr: {slowdown: 0.5}\n")
    result = CliRunner().invoke(cli, ["check", str(PAPER), "--criteria", str(gate_file)])
    assert result.exit_code == 2
    assert "variants.paper-forwarderr: no such variant among the specs checked " \
           "(paper-forwarder)" in result.output
    gate_file.write_text("variants:\n  paper-forwarder: {slow_down: 0.5}\n")
    result = CliRunner().invoke(cli, ["check", str(PAPER), "--criteria", str(gate_file)])
    assert result.exit_code == 2 and "variants.paper-forwarder.slow_down: unknown threshold" \
        in result.output
    gate_file.write_text("variants:\n  paper-forwarder: {gates: {singularty: false}}\n")
    result = CliRunner().invoke(cli, ["check", str(PAPER), "--criteria", str(gate_file)])
    assert result.exit_code == 2 and "must map gate names" in result.output


def test_report_unknown_cycle_is_a_usage_error(tmp_path):
    result = CliRunner().invoke(cli, ["report", str(PAPER), "-o", str(tmp_path / "r.html"),
                                      "--cycle", "paper-abd"])
    assert result.exit_code == 2 and "no cycle named 'paper-abd'" in result.output
    assert not (tmp_path / "r.html").exists()


def test_directory_skips_urdfs_that_a_yaml_uses():
    paths = [Path(p).name for p in gating.spec_paths([str(BOOMS)])]
    assert "truck-loader.urdf" not in paths
    assert {"paper-forwarder.yaml", "truck-loader.yaml", "harvester-long-reach.yaml"} <= set(
        paths)


@pytest.fixture(scope="module")
def booms_serial():
    """check_variant of every boom in booms/, in this process (every row is a full check)."""
    results = gating.run_checks(gating.spec_paths([str(BOOMS)]), gating.Criteria(), jobs=1)
    for r in results:
        assert [g.gate for g in r.gates] == list(core_gates.GATES), r.variant
        assert gate(r, "valid").passed and gate(r, "export").passed, r.variant
    return results


#: The two booms/ variants that check fastest: enough for one per worker process.
PARALLEL_PAIR = ("paper-forwarder.yaml", "paper-forwarder-accel.yaml")


@pytest.mark.slow
def test_jobs_2_equals_jobs_1(booms_serial):
    """Two variants in two worker processes give the serial run's rows (booms_serial, which
    checks every boom), in order."""
    paths = [p for p in gating.spec_paths([str(BOOMS)]) if Path(p).name in PARALLEL_PAIR]
    assert len(paths) == 2
    parallel = gating.run_checks(paths, gating.Criteria(), jobs=2)
    serial = [r for r in booms_serial if Path(r.path).name in PARALLEL_PAIR]
    assert check_results.to_json(parallel) == check_results.to_json(serial)


@pytest.mark.slow  # a check of the truck loader on a one-worker Dask cluster
def test_check_on_a_scheduler_gives_the_same_results(booms_serial):
    """`check --scheduler local:1 --json` in a new interpreter (the variant checked on a Dask
    worker) prints the serial check's row (booms_serial) of the truck loader, a spec over a
    URDF (the worker reads the URDF beside it)."""
    row = next(r for r in booms_serial if Path(r.path).name == "truck-loader.yaml")
    root = BOOMS.parent
    done = subprocess.run([sys.executable, "-m", "boomtool.app.cli", "check", row.path,
                           "--json", "--scheduler", "local:1"], capture_output=True, text=True,
                          cwd=root, env={**os.environ, "PYTHONPATH": str(root)})
    assert done.returncode == (0 if row.passed else 1), done.stderr
    expected = json.dumps(check_results.to_json([row]), allow_nan=False)
    assert json.loads(done.stdout) == json.loads(expected)


@pytest.mark.slow  # a C export with verification
def test_junit_counts_and_cli(tmp_path):
    bad = variant(tmp_path, "broken", lambda t: t.replace("speed_rad_per_s: 1.23",
                                                          "speed_rad_per_s: 0"))
    junit = tmp_path / "out.xml"
    loose = tmp_path / "gate.yaml"  # the paper's circles tabulate to 7.4 mm in 64 KiB
    # the paper boom has no acceleration limits (and a reconstructed boom cylinder it cannot
    # have): its motion gates and those two data-sheet gates are turned off here, so that one
    # variant passes its gates
    loose.write_text("defaults: {export_tolerance_mm: 8}\nvariants:\n  paper-forwarder:\n"
                     "    gates: {end_stop_speed: false, accel_limits: false, robust: false,\n"
                     "            pressure_margin: false, stroke: false}\n")
    result = CliRunner().invoke(cli, ["check", str(PAPER), str(bad), "--junit", str(junit),
                                      "--criteria", str(loose), "--scenarios", "quick"])
    assert result.exit_code == 1
    assert "broken: valid: 1 problem(s)" in result.output
    root = ET.parse(junit).getroot()
    suites = root.findall("testsuite")
    assert [s.get("name") for s in suites] == ["paper-forwarder", "paper-forwarder scenarios",
                                               "broken"]
    gate_suites = [suites[0], suites[2]]
    assert all(len(s.findall("testcase")) == len(core_gates.GATES) for s in gate_suites)
    assert suites[0].get("failures") == "0" and suites[0].get("skipped") == "5"
    assert int(suites[2].get("failures")) == len(core_gates.GATES)
    # the scenario suite: one testcase per scenario of each kind, on two plants
    from boomtool.core.scenario_data import KINDS

    cases = suites[1].findall("testcase")
    assert len(cases) == 2 * len(KINDS) and cases[0].get("name").endswith("[spec]")
    scenario_failures = int(suites[1].get("failures"))
    assert scenario_failures == len(suites[1].findall("testcase/failure")) > 0
    assert root.get("failures") == str(len(core_gates.GATES) + scenario_failures)
    message = suites[2].find("testcase/failure").get("message")
    assert "joints.jib.speed_rad_per_s: 0: must be greater than zero" in message
    # --json (on the invalid spec alone: the paper's passing row is in the JUnit file above)
    data = json.loads(CliRunner().invoke(cli, ["check", str(bad), "--json"]).output)
    assert data["passed"] is False and data["variants"][0]["variant"] == "broken"
    assert data["variants"][0]["warnings"] == []
    valid = data["variants"][0]["gates"][0]
    assert valid["gate"] == "valid" and valid["passed"] is False and valid["value"] == 1.0


@pytest.mark.slow  # the whole tune: fit, C export with verification, HTML and PDF
def test_tune_writes_every_promised_file_and_its_c_compiles(tmp_path):
    """One whole tune into a folder that holds a file of the user's: every promised file, the
    results, the verdict, a C file that compiles; and tune lists and replaces only its own
    files (the user's stays, no staging folder is left, the manifest lists what it wrote)."""
    out = tmp_path / "pkg"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    result = CliRunner().invoke(cli, ["tune", "-o", str(out), "--grid", "60"])
    assert result.exit_code == 0, result.output
    listed = [line.strip() for line in result.stdout.splitlines()[1:]]
    assert "notes.txt" not in listed and "tuned.yaml" in listed and "c/paper_forwarder.c" in listed
    assert (out / "notes.txt").read_text() == "mine"
    assert not [p for p in tmp_path.iterdir() if ".stage-" in p.name]
    assert ".stage-" not in (out / "report.html").read_text()
    manifest = json.loads((out / ".boomtool-manifest.json").read_text())
    assert sorted(manifest["files"]) == sorted(listed)
    for name in ("tuned.yaml", "report.html", "report.pdf", "results.json",
                 "c/paper_forwarder.h", "c/paper_forwarder.c", "c/paper_forwarder_data.c",
                 "c/paper_forwarder.a2l"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    results = json.loads((out / "results.json").read_text())
    assert set(results) == {"fit", "simulate", "export", "schedules", "verdict"}
    verdict = results["verdict"]  # the report's first page, also on the log and in the JSON
    assert verdict["passed"] is (not verdict["failed_gates"])
    assert ("verdict (the gates of `boomtool check`, default thresholds): "
            + ("PASS" if verdict["passed"] else "FAIL")) in result.output
    choice = results["schedules"]
    assert choice["design_speed_m_per_s"] == 1.0  # the paper cycle's speed, by default
    assert choice["kept"] == "fitted" and choice["fitted"]["total_s"] <= choice["spec"]["total_s"]
    assert "it replaces the spec's" in choice["why"]
    assert "design speed 1 m/s" in result.output
    assert results["export"]["verification"]["passed"] is True
    assert results["simulate"]["cycles"][0]["name"] == "paper-abc"
    obj = tmp_path / "boom.o"
    subprocess.run([find_compiler(), "-std=c99", "-Wall", "-Werror", "-c",
                    str(out / "c" / "paper_forwarder.c"), f"-I{out / 'c'}", "-o", str(obj)],
                   check=True)
    assert obj.stat().st_size > 0
    assert np.isfinite(results["fit"]["capacity_ratio"]["mean"])


def test_tune_never_swaps_in_a_slower_schedule(tmp_path):
    # without a design speed the fit ignores the 0.42 m/s extension: slower at 1 m/s
    args = ["tune", "-o", str(tmp_path / "strict"), "--grid", "40", "--design-speed", "none"]
    result = CliRunner().invoke(cli, [*args, "--strict"])
    assert result.exit_code == 1
    assert "is slower on the spec's cycles than the spec's own" in result.output
    assert "--strict does not replace a faster schedule with a slower one" in result.output
    assert not (tmp_path / "strict" / "tuned.yaml").exists()
    from boomtool.app.pipeline import ScheduleRun, choose_schedule
    from boomtool.core.fit import RatioStats

    stats = RatioStats(0.9, 0.8, 0.1)

    class Timed:
        def __init__(self, t: float):
            self.time_s = t

    fast = ScheduleRun("spec", None, {"a": Timed(13.655)}, stats)
    slow = ScheduleRun("fitted", None, {"a": Timed(13.822)}, stats)
    chosen, why = choose_schedule(fast, slow)
    assert chosen is fast and "slower on the spec's cycles (13.822 s vs 13.655 s" in why
    chosen, why = choose_schedule(slow, fast)
    assert chosen is fast and "it replaces the spec's" in why
    assert choose_schedule(None, slow)[0] is slow


def test_fit_help_states_the_default_design_speed():
    text = CliRunner().invoke(cli, ["fit", "--help"]).output
    assert "Default: the fastest cycle speed in the spec" in " ".join(text.split())
    result = CliRunner().invoke(cli, ["fit", str(PAPER), "--design-speed", "fast"])
    assert result.exit_code == 2 and "must be a tip speed in m/s" in result.output


def test_gates_turned_off_in_the_criteria_do_no_work(monkeypatch):
    """Issue 31: a gate switched off in a criteria file still ran its work; now the export
    (three gates) and the scenario battery (every gate it feeds) are not run when all their
    gates are off, and read "off"."""
    from boomtool.app import check as gating

    def no_export(spec, thresholds):
        raise AssertionError("the export ran although its gates are off")

    monkeypatch.setattr(gating, "run_export", no_export)
    off = dict.fromkeys((*gating.EXPORT_GATES, *gating.BATTERY_GATES), False)
    rules = gating.Criteria(variants={"paper-forwarder": {"gates": off}}, controller="python")
    result = gating.check_variant(str(PAPER), rules)
    assert result.scenarios == ()  # the battery did not run
    gates = {g.gate: g for g in result.gates}
    assert all(gates[g].passed is None for g in off)
    assert gates["capacity_mean"].passed is not None and gates["cycles"].passed is True


def test_the_d3_lag_hint_does_not_ask_to_refit_a_schedule_already_fit_for_the_speed():
    """Issue 31: the hint said "refit with --design-speed" for a spec already fitted at its
    design speed; it does so only when the bands are narrower than that speed allows."""
    import dataclasses

    from boomtool.adapters.io.loader import load_spec
    from boomtool.core.fit import min_band_width
    from boomtool.core.gates import _lag_hint

    spec = load_spec(PAPER)
    sched = spec.schedule
    need = min_band_width(spec, max(c.speed for c in spec.cycles),
                          sched.d3_high - sched.d3_low)
    narrow = sched.upper.rho_max - sched.upper.rho_min
    assert narrow < need and "refit" in _lag_hint(spec)  # the paper's 1.4 m band at 1 m/s

    def widened(zone):
        return dataclasses.replace(zone, rho_max=zone.rho_min + 1.1 * need)

    wide = dataclasses.replace(spec, schedule=dataclasses.replace(
        sched, upper=widened(sched.upper), lower=widened(sched.lower)))
    hint = _lag_hint(wide)
    assert "refit" not in hint and "already" in hint
