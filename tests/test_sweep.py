"""boomtool sweep: the design space, the Pareto front, the optimiser, the per-variant
evaluation, the engines (process pool and a Dask LocalCluster, with a worker killed mid-sweep),
the table, --resume and the command line."""

from __future__ import annotations

import copy
import json
import math
import os
import signal
import subprocess
import sys

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from boomtool.adapters.sweep.sweepfile import definition_from_mapping, merge
from boomtool.app.cli import cli
from boomtool.app.sweep.evaluate import SweepContext, evaluate_variant, spec_value, with_values
from boomtool.core.gates import GATES
from boomtool.core.sweep import space
from boomtool.core.sweep.optimize import optimise
from boomtool.core.sweep.pareto import Objective, pareto_front, parse_objectives
from boomtool.core.sweep.space import SweepError, Variant, grid_variants, parse_vary

from .conftest import BOOMS, PAPER

BORE = "lift.actuators.boom.cylinder.bore_mm"
GAIN = "control.tracking_gain_per_s"


# ------------------------------------------------------------------ the design space

def test_range_and_list():
    v = parse_vary("geometry.boom_length_m=3.4:4.0:7")
    assert v.key == "geometry.boom_length_m" and not v.discrete
    assert v.values == (3.4, 3.5, 3.6, 3.7, 3.8, 3.9, 4.0)
    w = parse_vary(f"{BORE}=100,110,125")
    assert w.values == (100.0, 110.0, 125.0) and w.discrete
    assert parse_vary("a.b=2:2:1").values == (2.0,)


@pytest.mark.parametrize("text, words", [
    ("geometry.boom_length_m", "KEY=a:b:n"),
    ("geometry.boom_length_m=3:4", "a:b:n"),
    ("geometry.boom_length_m=3:4:1", "count 1"),
    ("geometry.boom_length_m=3:4:x", "whole number"),
    ("geometry.boom_length_m=3,x", "'x' is not a number"),
    ("geometry.boom_length_m=3,3", "repeats"),
    ("geometry..x=1,2", "dotted spec key"),
    ("geometry.boom_length_m=nan,1", "finite"),
])
def test_bad_vary_names_the_rule(text, words):
    with pytest.raises(SweepError, match=words):
        parse_vary(text)


@settings(max_examples=60, deadline=None)
@given(a=st.floats(-1e3, 1e3), b=st.floats(-1e3, 1e3), n=st.integers(2, 40))
def test_range_has_n_values_from_a_to_b_in_order(a, b, n):
    v = parse_vary(f"k={a!r}:{b!r}:{n}")
    assert len(v.values) == n
    assert v.values[0] == pytest.approx(a, abs=1e-9) and v.values[-1] == pytest.approx(
        b, abs=1e-9)
    steps = np.diff(v.values)
    assert np.all(steps >= -1e-9) if b >= a else np.all(steps <= 1e-9)


def test_grid_is_every_combination_in_a_fixed_order():
    vs = grid_variants([parse_vary("a=1,2"), parse_vary("b=10:30:3")])
    assert [v.as_dict() for v in vs] == [{"a": a, "b": b} for a in (1.0, 2.0)
                                         for b in (10.0, 20.0, 30.0)]
    assert [v.index for v in vs] == list(range(6))
    with pytest.raises(SweepError, match="varied twice"):
        grid_variants([parse_vary("a=1,2"), parse_vary("a=3,4")])


def test_expressions_evaluate_and_refuse_anything_else():
    values = {"geometry.boom_length_m": 3.7, "geometry.jib_length_m": 3.24, "cycles.0.x": 2.0}
    e = space.parse_expression("geometry.boom_length_m + geometry.jib_length_m * 2 - "
                               "sqrt(cycles[0].x) ** 2", "t", comparison=False)
    assert e.evaluate(values.__getitem__) == pytest.approx(3.7 + 6.48 - 2.0)
    assert set(e.names) == set(values)
    c = space.parse_expression("1 <= max(geometry.boom_length_m, 2) < 4", "t", comparison=True)
    assert c.evaluate(values.__getitem__) is True
    for bad, words in [("__import__('os')", "only numbers"), ("a.b()", "only numbers"),
                       ("'x'", "not a number"),
                       ("a if b else c", "only numbers"), ("a == 1", "< <= > >= only"),
                       ("a +", "not an expression"), ("min", "is a function")]:
        with pytest.raises(SweepError, match=words):
            space.parse_expression(bad, "t", comparison=bad == "a == 1")
    with pytest.raises(SweepError, match="must compare"):
        space.parse_expression("a + 1", "t", comparison=True)
    with pytest.raises(SweepError, match="only as a constraint"):
        space.parse_expression("a < 1", "t", comparison=False)


@pytest.mark.parametrize("text, words", [
    # issue 31: each of these raised OverflowError, RecursionError or TypeError, or wrote
    # inf / NaN into the table; a fullwidth letter was folded into its ASCII twin
    ("geometry.boom_length_m + " + "9" * 401, "integer of 401 digits is out of range"),
    ("+".join(["1"] * 100_000), "199999 characters; at most 1000"),
    ("(-8) ** (1/3)", "is not a real number"),
    ("1e308 * 10", "is not finite"),
    ("1e308 * 10 - 1e308 * 10", "is not finite"),
    ("\uff47eometry.boom_length_m * 2", r"U\+FF47"),
])
def test_expressions_refuse_what_has_no_finite_real_value(text, words):
    look = {"geometry.boom_length_m": 3.7}.__getitem__
    with pytest.raises(SweepError, match=words):
        space.derived_values([space.Derived("x", space.parse_expression(text, "derived.x",
                                                                        comparison=False))],
                             look)
    with pytest.raises(SweepError, match=r"U\+FF47"):
        space.check_key("\uff47eometry.boom_length_m", "--vary")


@pytest.mark.parametrize("text", ["k=3:4:1000000000", "k=" + ",".join(str(i) for i in
                                                                        range(10_001))])
def test_a_key_takes_at_most_10000_values_checked_before_they_are_made(text):
    with pytest.raises(SweepError, match="at most 10,000 values per key"):
        parse_vary(text)


def test_sweep_file_with_derived_values_and_constraints():
    d = definition_from_mapping({
        "boomtool_sweep": 1,
        "vary": {"geometry.boom_length_m": "3.4:4.0:3", BORE: [100, 125],
                 "joints.extension.upper_m": {"from": 1.2, "to": 1.6, "count": 3}},
        "derived": {"reach_nominal_m": "geometry.boom_length_m + geometry.jib_length_m + "
                                       "joints.extension.upper_m",
                    "margin_m": "9.0 - reach_nominal_m"},
        "constraints": ["margin_m >= 0"],
        "objectives": ["cycle_time", "max:reach_nominal_m"]}, "s.yaml")
    assert [v.key for v in d.varies] == ["geometry.boom_length_m", BORE,
                                        "joints.extension.upper_m"]
    look = {"geometry.boom_length_m": 4.0, "geometry.jib_length_m": 3.24,
            "joints.extension.upper_m": 1.6}.__getitem__
    derived = space.derived_values(d.derived, look)
    assert derived["margin_m"] == pytest.approx(9.0 - 8.84)
    assert space.broken_constraints(d.constraints, lambda n: derived.get(n) or look(n)) == []
    merged = merge(d, ("geometry.boom_length_m=3.0,3.1",), None)
    assert merged.varies[0].values == (3.0, 3.1) and merged.objectives == d.objectives


@pytest.mark.parametrize("data, words", [
    ({"vary": {"a.b": "1:2"}}, "s.yaml: vary.a.b"),
    ({"vary": {}, "colour": 1}, "s.yaml: colour: unknown key"),
    ({"derived": {"x y": "1"}}, "s.yaml: derived.x y: a derived name"),
    ({"constraints": ["a + 1"]}, r"s.yaml: constraints\[0\]"),
    ({"objectives": ["speediness"]}, "s.yaml: objectives: .*speediness"),
    ({"boomtool_sweep": 2}, "unsupported version"),
])
def test_bad_sweep_file_names_file_and_field(data, words):
    with pytest.raises(SweepError, match=words):
        definition_from_mapping(data, "s.yaml")


# ------------------------------------------------------------------ Pareto front

def test_objectives():
    assert parse_objectives("cycle_time,capacity_p5") == (Objective("cycle_time_s", "min"),
                                                          Objective("capacity_p5", "max"))
    assert parse_objectives("max:reach_m")[0] == Objective("reach_m", "max")
    with pytest.raises(SweepError, match="unknown objective"):
        parse_objectives("fast")
    with pytest.raises(SweepError, match="twice"):
        parse_objectives("cycle_time,cycle_time_s")


def test_pareto_front_small_case():
    rows = [{"t": 1.0, "c": 0.5}, {"t": 2.0, "c": 0.9}, {"t": 2.0, "c": 0.8},
            {"t": 3.0, "c": 0.9}, {"t": math.nan, "c": 1.0}, {"t": 1.0, "c": 0.5}]
    objs = (Objective("t", "min"), Objective("c", "max"))
    assert pareto_front(rows, objs) == [0, 1, 5]


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6), st.integers(0, 6)),
                min_size=1, max_size=40))
def test_pareto_front_is_exactly_the_non_dominated_rows(points):
    rows = [{"a": float(a), "b": float(b), "c": float(c)} for a, b, c in points]
    objs = (Objective("a", "min"), Objective("b", "max"), Objective("c", "min"))
    cost = [(r["a"], -r["b"], r["c"]) for r in rows]

    def dominates(p, q):
        return all(x <= y for x, y in zip(p, q, strict=True)) and p != q

    front = pareto_front(rows, objs)
    for i in range(len(rows)):
        dominated = any(dominates(cost[j], cost[i]) for j in range(len(rows)))
        assert (i in front) == (not dominated)


# ------------------------------------------------------------------ the optimiser

def test_optimise_finds_the_minimum_deterministically():
    varies = [parse_vary("x=-2:3:6"), parse_vary("k=1,2,5")]
    calls: list[tuple] = []

    def cost_of(points):
        return [(dict(p)["x"] - 1.3) ** 2 + abs(dict(p)["k"] - 2) for p in points]

    def evaluate(points):
        calls.extend(points)
        return cost_of(points)

    best, cost = optimise(varies, evaluate, seed=3, popsize=6, generations=15)
    assert dict(best)["k"] == 2.0 and dict(best)["x"] == pytest.approx(1.3, abs=0.05)
    assert cost == pytest.approx((dict(best)["x"] - 1.3) ** 2)
    assert len(calls) == len(set(calls)), "a point was evaluated twice"
    assert all(dict(p)["k"] in (1.0, 2.0, 5.0) and -2 <= dict(p)["x"] <= 3 for p in calls)
    again: list[tuple] = []
    optimise(varies, lambda ps: (again.extend(ps), cost_of(ps))[1], seed=3, popsize=6,
             generations=15)
    assert again == calls


# ------------------------------------------------------------------ one variant

@pytest.fixture(scope="module")
def paper_map():
    return yaml.safe_load(PAPER.read_text())


def test_keys_must_exist_and_be_numbers(paper_map):
    assert spec_value(paper_map, BORE) == 110.0
    assert spec_value(paper_map, "cycles.0.speed_m_per_s") == 1.0
    for key, words in [("geometry.boom_length", "not in the spec"),
                       ("cycles.3.speed_m_per_s", "no such list item"),
                       ("metadata.name", "not a number"),
                       ("geometry.boom_length_m.x", "not a section")]:
        with pytest.raises(SweepError, match=words):
            spec_value(paper_map, key)
    changed = with_values(paper_map, {BORE: 125.0, "cycles.0.speed_m_per_s": 0.8})
    assert changed["lift"]["actuators"]["boom"]["cylinder"]["bore_mm"] == 125
    assert isinstance(changed["lift"]["actuators"]["boom"]["cylinder"]["bore_mm"], int)
    assert paper_map["lift"]["actuators"]["boom"]["cylinder"]["bore_mm"] == 110


def test_invalid_variant_is_a_row_not_an_exception(paper_map):
    ctx = SweepContext(paper_map, str(PAPER), stages=())
    row = evaluate_variant(ctx, Variant(7, (("joints.extension.upper_m", -1.0),)))
    assert row["status"] == "invalid" and row["variant"] == 7
    assert "[variant 7]: joints.extension.lower_m" in row["error"]
    assert math.isnan(row["capacity_mean"]) and row["check_passed"] is None


def test_variant_without_lift_fails_with_the_reason(paper_map):
    data = copy.deepcopy(paper_map)
    del data["lift"]
    row = evaluate_variant(SweepContext(data, "nolift.yaml", stages=()),
                           Variant(0, ((GAIN, 10.0),)))
    assert row["status"] == "failed" and "no lift: section" in row["error"]
    assert row["reach_m"] > 8.0


# ------------------------------------------------------------------ whole sweeps

def _sweep_args(out, *extra):
    return ["sweep", str(PAPER), "--vary", f"{GAIN}=5,20,60", "--vary",
            "joints.extension.upper_m=1.4,-1", "--skip", "bound", "--skip", "check",
            "--grid", "40", "-o", str(out), *extra]


@pytest.fixture(scope="module")
def pool_sweep(tmp_path_factory):
    """The sweep of :func:`_sweep_args` on 2 processes with its report: (folder, CLI output,
    the table files' bytes as first written; the resume test changes the folder later)."""
    out = tmp_path_factory.mktemp("sweep") / "sw"
    result = CliRunner().invoke(cli, _sweep_args(out, "--jobs", "2"))
    assert result.exit_code == 0, result.output
    tables = {name: (out / name).read_bytes() for name in ("table.csv", "table.parquet")}
    return out, result.output, tables


@pytest.mark.slow  # the whole sweep command: table, front, report, resume (~6 s)
def test_sweep_command_table_front_report_and_resume(pool_sweep):
    runner = CliRunner()
    out, output, _ = pool_sweep
    assert "6 variants (3 ok, 0 failed, 3 invalid, 0 excluded; 0 reused)" in output
    from boomtool.adapters.sweep.table import read_parquet_rows

    rows = read_parquet_rows(out / "table.parquet")
    assert [r["variant"] for r in rows] == list(range(6))
    assert [r["status"] for r in rows] == ["ok", "invalid"] * 3
    assert [r[GAIN] for r in rows] == [5.0, 5.0, 20.0, 20.0, 60.0, 60.0]
    ok = [r for r in rows if r["status"] == "ok"]
    # one geometry: one fit, so the capacity is shared; the tracking gain changes the cycle
    assert len({r["capacity_mean"] for r in ok}) == 1
    assert all(13.0 < r["cycle_time_s"] < 20.0 for r in ok)
    assert all("joints.extension.lower_m" in r["error"] for r in rows if r["status"] != "ok")
    csv_lines = (out / "table.csv").read_text().splitlines()
    assert len(csv_lines) == 7 and csv_lines[0].startswith(f"variant,{GAIN},")
    front = (out / "front.csv").read_text().splitlines()
    assert len(front) >= 2
    best = sorted((out / "best").iterdir())
    assert best and all(p.suffix == ".yaml" for p in best)
    from boomtool.adapters.io.loader import load_spec

    assert load_spec(best[0]).schedule is not None
    html = (out / "report.html").read_text()
    assert "Pareto front" in html and "data:image/png;base64," in html
    assert (out / "report.pdf").read_bytes().startswith(b"%PDF")
    timings = json.loads((out / "timings.json").read_text())
    assert timings["evaluated"] == 6 and timings["stage_s"]["fit"] > 0
    table = (out / "table.csv").read_bytes()
    # --resume: nothing left to do, the same table; a torn journal line is ignored
    with (out / "rows.jsonl").open("a") as handle:
        handle.write('{"_key": "torn')
    again = runner.invoke(cli, _sweep_args(out, "--resume", "--report", ""))
    assert again.exit_code == 0, again.output
    assert "6 reused" in again.output
    assert (out / "table.csv").read_bytes() == table
    # a changed sweep (one more value) reuses the six and evaluates one more
    more = runner.invoke(cli, [*_sweep_args(out, "--resume", "--report", ""), "--vary",
                               f"{GAIN}=5,20,60,80"])
    assert more.exit_code == 0, more.output
    assert "8 variants" in more.output and "6 reused" in more.output


@pytest.mark.slow
def test_sweep_is_deterministic_across_engines_and_runs(tmp_path, pool_sweep):
    """The process pool (2 processes, pool_sweep) and one process give the same table bytes."""
    out = tmp_path / "b"
    result = CliRunner().invoke(cli, _sweep_args(out, "--jobs", "1", "--report", ""))
    assert result.exit_code == 0, result.output
    for name, data in pool_sweep[2].items():
        assert (out / name).read_bytes() == data, name


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_constraints_exclude_variants(tmp_path):
    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(yaml.safe_dump({
        "vary": {"geometry.boom_length_m": [3.7, 4.5], GAIN: [20]},
        "derived": {"reach_nominal_m": "geometry.boom_length_m + geometry.jib_length_m + "
                                       "joints.extension.upper_m"},
        "constraints": ["reach_nominal_m <= 8.5"],
        "objectives": ["cycle_time", "capacity_mean"]}, sort_keys=False))
    out = tmp_path / "sw"
    result = CliRunner().invoke(cli, ["sweep", str(PAPER), "--file", str(sweep_file), "-o",
                                      str(out), "--skip", "bound", "--skip", "check", "--grid",
                                      "40", "--jobs", "1", "--report", ""])
    assert result.exit_code == 0, result.output
    lines = (out / "table.csv").read_text().splitlines()
    assert lines[0].startswith("variant,geometry.boom_length_m,control.tracking_gain_per_s,"
                               "reach_nominal_m,status,error")
    assert ",excluded,constraint broken: reach_nominal_m <= 8.5," in lines[2]
    assert "8.34" in lines[1] and ",ok," in lines[1]


@pytest.mark.parametrize("args, words", [
    (["--vary", "geometry.boom_length=3,4"], "geometry.boom_length: not in the spec"),
    (["--vary", "geometry.boom_length_m=3:4"], "a:b:n"),
    (["--vary", "metadata.name=1,2"], "not a number"),
    ([], "nothing to vary"),
    (["--vary", "geometry.boom_length_m=3,4", "--objectives", "speed"], "unknown objective"),
    (["--vary", "geometry.boom_length_m=3,4", "--scheduler", "local:x"], "local:N"),
    (["--vary", "geometry.boom_length_m=3,4", "--report", "docx"], "html, pdf"),
    # issue 31: objectives must be numeric columns; a sweep over the budget is refused with
    # its size before any work
    (["--vary", "geometry.boom_length_m=3,4", "--objectives", "min:status"],
     "min:status: not a numeric column"),
    (["--vary", "geometry.boom_length_m=3,4", "--objectives", "max:__class__"],
     "max:__class__: not a numeric column"),
    (["--vary", "geometry.boom_length_m=3:4:200", "--vary", "geometry.jib_length_m=2:3:100"],
     "20,000 variants (200 x 100); the budget is 10,000"),
    (["--vary", "geometry.boom_length_m=3:4:5", "--max-variants", "4"],
     "5 variants (5); the budget is 4"),
    (["--vary", "geometry.boom_length_m=3:4:5", "--optimize", "--generations", "999",
      "--popsize", "100"], "the budget is 10,000"),
])
def test_bad_usage_exits_2_without_traceback(tmp_path, args, words):
    result = CliRunner().invoke(cli, ["sweep", str(PAPER), "-o", str(tmp_path / "o"), *args])
    assert result.exit_code in (1, 2) and "Traceback" not in result.output
    assert words in result.output
    if "local:x" not in args:
        assert result.exit_code == 2


def test_invalid_base_spec_exits_1(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(PAPER.read_text().replace("boom_length_m: 3.7", "boom_length_m: -3.7"))
    result = CliRunner().invoke(cli, ["sweep", str(bad), "--vary", f"{GAIN}=1,2", "-o",
                                      str(tmp_path / "o")])
    assert result.exit_code == 1 and "geometry.boom_length_m" in result.output


@pytest.mark.slow
def test_optimize_searches_on_the_same_engine(tmp_path):
    out = tmp_path / "opt"
    result = CliRunner().invoke(cli, [
        "sweep", str(PAPER), "--vary", f"{GAIN}=2:60:2", "--optimize", "--objectives",
        "cycle_time", "--generations", "2", "--popsize", "3", "--skip", "bound", "--skip",
        "check", "--grid", "40", "--jobs", "2", "-o", str(out), "--report", "html"])
    assert result.exit_code == 0, result.output
    from boomtool.adapters.sweep.table import read_parquet_rows

    rows = read_parquet_rows(out / "table.parquet")
    assert 5 <= len(rows) <= 15  # max(5, popsize·1) members, 1 + 2 generations
    gains = [r[GAIN] for r in rows]
    assert len(set(gains)) == len(gains) and all(2 <= g <= 60 for g in gains)
    times = [r["cycle_time_s"] for r in rows]
    best = min(times)
    assert best <= times[0]


@pytest.mark.slow
def test_full_stages_record_bound_and_check_gates(tmp_path, monkeypatch):
    """Bound and check on one variant: the gate columns are check_variant's own results, and
    the spec it checked is the one written to best/ (check_variant on that file is this
    result: the check is not run a second time)."""
    from boomtool.adapters.io.loader import load_spec
    from boomtool.app import check as gating

    checked = []
    real = gating.check_variant

    def recording(path, criteria):
        result = real(path, criteria)
        checked.append((load_spec(path), result))
        return result

    monkeypatch.setattr(gating, "check_variant", recording)
    out = tmp_path / "full"
    result = CliRunner().invoke(cli, ["sweep", str(PAPER), "--vary", f"{GAIN}=20", "-o",
                                      str(out), "--jobs", "1", "--report", ""])
    assert result.exit_code == 0, result.output
    from boomtool.adapters.sweep.table import read_parquet_rows

    row = read_parquet_rows(out / "table.parquet")[0]
    assert row["status"] == "ok", row["error"]
    assert row["lower_bound_s"] > 10 and 0.9 < row["bound_ratio"] < 1.5
    assert len(checked) == 1
    spec, expected = checked[0]
    assert load_spec(out / "best" / "variant-0000.yaml") == spec
    assert [g.gate for g in expected.gates] == list(GATES)
    for g in expected.gates:
        assert row[f"pass.{g.gate}"] == g.passed
        if g.value is not None:
            assert row[f"gate.{g.gate}"] == pytest.approx(g.value, rel=1e-9)
    assert row["check_passed"] == expected.passed


# ------------------------------------------------------------------ Dask

def _run(engine, out, gains=(5, 10, 20, 30, 45, 60)):
    from boomtool.adapters.sweep import sweepfile
    from boomtool.app.sweep import run

    definition = sweepfile.merge(None, (f"{GAIN}=" + ",".join(map(str, gains)),), None)
    return run.run_sweep(PAPER, definition, out, engine,
                         run.SweepOptions(grid=40, stages=(), report=()))


@pytest.fixture(scope="module")
def pool_table(tmp_path_factory):
    """The six-variant sweep of :func:`_run` on a process pool of 2: the reference table."""
    from boomtool.adapters.sweep.engines import ProcessEngine

    out = tmp_path_factory.mktemp("pool")
    _run(ProcessEngine(2), out)
    return out


@pytest.mark.slow
def test_a_dask_cluster_gives_the_process_pool_table_even_with_a_worker_killed(tmp_path,
                                                                              pool_table):
    """A two-worker Dask LocalCluster: after the first result, the worker process that has
    tasks in hand is killed (SIGKILL); its tasks run again elsewhere, and the table, its
    parquet copy and the front are byte for byte the process pool's. (One cluster for both
    properties: a table equal to the pool's after a kill is equal without one.)"""
    from boomtool.adapters.sweep import engines
    from boomtool.adapters.sweep.engines import DaskEngine

    engine = DaskEngine("local:2")
    assert len(engine.client.scheduler_info()["workers"]) == 2
    killed = {}
    original = engine.map

    def map_and_kill(fn, args, on_result=engines._quiet, on_item=None, on_failure=None):
        def item(i, value):
            if not killed:
                processing = engine.client.processing()
                pids = engine.client.run(os.getpid)
                busy = sorted(a for a, keys in processing.items() if keys)
                assert busy, "no worker has tasks in hand after the first result"
                killed["address"], killed["tasks"] = busy[0], len(processing[busy[0]])
                os.kill(pids[busy[0]], signal.SIGKILL)
            if on_item is not None:
                on_item(i, value)
        return original(fn, args, on_result, item, on_failure)

    engine.map = map_and_kill
    try:
        result = _run(engine, tmp_path / "dask")
    finally:
        engine.close()
    assert killed["tasks"] >= 1
    assert [r["variant"] for r in result.rows] == list(range(6))
    assert all(r["status"] == "ok" for r in result.rows)
    for name in ("table.csv", "table.parquet", "front.csv"):
        assert (tmp_path / "dask" / name).read_bytes() == (pool_table / name).read_bytes()


def test_sweep_core_is_pure():
    code = ("import sys, json\nimport boomtool.core.sweep.space, boomtool.core.sweep.pareto, "
            "boomtool.core.sweep.optimize\nprint(json.dumps([m for m in ['click', 'yaml', "
            "'matplotlib', 'jinja2', 'distributed', 'pyarrow'] if m in sys.modules]))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert json.loads(out.stdout) == []


def test_pareto_front_in_blocks_is_the_same(monkeypatch):
    from boomtool.core.sweep import pareto

    rng = np.random.default_rng(5)
    rows = [{"a": float(a), "b": float(b)} for a, b in rng.integers(0, 30, size=(200, 2))]
    objs = (Objective("a", "min"), Objective("b", "max"))
    whole = pareto_front(rows, objs)
    monkeypatch.setattr(pareto, "BLOCK", 7)
    assert pareto_front(rows, objs) == whole and len(whole) >= 2


def _half(x: float) -> float:
    if x == 3:
        raise ValueError("three")
    return x / 2


@pytest.mark.parametrize("jobs", [1, 2])
def test_process_engine_keeps_order_and_replaces_a_failed_item(jobs):
    from boomtool.adapters.sweep.engines import ProcessEngine

    seen = []
    out = ProcessEngine(jobs).map(_half, [(x,) for x in range(6)],
                                  on_item=lambda i, v: seen.append(i),
                                  on_failure=lambda i, exc: f"lost {i}: {exc}")
    assert out == [0.0, 0.5, 1.0, "lost 3: three", 2.0, 2.5]
    assert sorted(seen) == list(range(6))
    with pytest.raises(ValueError, match="three"):
        ProcessEngine(jobs).map(_half, [(3,)])


@pytest.mark.slow  # eight truck variants with bounds on three engines (~2 min)
def test_a_bore_sweep_gives_one_table_on_every_engine_and_the_bounds_of_compare(tmp_path):
    """Issue 31: variant 4's lower_bound_s was 75.323 s on the pool and 77.861 s on local:2:
    the per-process bound cache ignored the lift section, whose cylinder bores set the joints'
    oil displacement under the pump. Three keys (boom bore, jib bore, boom speed) on the
    truck loader on a small pump: one process, a pool of 2 and a Dask LocalCluster of 2 give
    the same table bytes, and each variant's bound is compare's for that variant's spec."""
    from boomtool.adapters.io.loader import load_spec
    from boomtool.adapters.sweep import sweepfile
    from boomtool.adapters.sweep.engines import DaskEngine, ProcessEngine
    from boomtool.app.sweep import run
    from boomtool.core.compare import compare_cycle
    from boomtool.core.cycles import standard_cycles

    # the truck loader on a 20 L/min pump: the pump sets the bound, so the bores change it
    for name in ("truck-loader.yaml", "truck-loader.urdf"):
        (tmp_path / name).write_text((BOOMS / name).read_text().replace(
            "pump_flow_l_per_min: 60", "pump_flow_l_per_min: 20"))
    truck = tmp_path / "truck-loader.yaml"
    keys = ("lift.actuators.boom.cylinder.bore_mm=120,160",
            "lift.actuators.jib.cylinder.bore_mm=100,125",
            "joints.boom.speed_pos_rad_per_s=0.3,0.36")
    definition = sweepfile.merge(None, keys, "cycle_time,lower_bound")
    options = run.SweepOptions(grid=40, stages=("bound",), report=())
    tables = {}
    for label, engine in (("serial", ProcessEngine(1)), ("pool", ProcessEngine(2)),
                          ("local:2", DaskEngine("local:2"))):
        try:
            result = run.run_sweep(truck, definition, tmp_path / label, engine, options)
        finally:
            engine.close()
        tables[label] = (tmp_path / label / "table.csv").read_bytes()
    assert tables["serial"] == tables["pool"] == tables["local:2"]
    rows = [r for r in result.rows if r["status"] == "ok"]
    assert len(rows) == 8 and len({r["lower_bound_s"] for r in rows}) > 2
    for row in rows[:3]:  # each variant's own spec (with its fitted schedule), through compare
        path = tmp_path / f"variant-{row['variant']}.yaml"
        path.write_text(row["_spec_yaml"])
        spec = load_spec(path)
        expected = sum(compare_cycle(spec, c, strategies=()).bound_s
                       for c in standard_cycles(spec))
        assert row["lower_bound_s"] == pytest.approx(expected, rel=1e-9), row["variant"]


@pytest.mark.slow  # three truck variants fitted and simulated (~10 s)
def test_a_jib_bore_sweep_ranks_by_payload_at_reach_when_asked(tmp_path):
    """Issue 28: payload at the chart's reaches, gross lifting moment, stability and pressure
    margins and the stroke are columns; ``max:payload_7_5m`` ranks the jib bore that lifts the
    most at 7.5 m best, and the payload there grows with the bore while the jib cylinder sets
    it (cycle time alone ranked the smallest bore best)."""
    from boomtool.adapters.sweep import sweepfile
    from boomtool.adapters.sweep.engines import ProcessEngine
    from boomtool.app.sweep import run
    from boomtool.core import rating

    definition = sweepfile.merge(None, ("lift.actuators.jib.cylinder.bore_mm=100,125,150",),
                                 "max:payload_7_5m")
    options = run.SweepOptions(grid=40, stages=(), report=())
    engine = ProcessEngine(1)
    try:
        result = run.run_sweep(BOOMS / "truck-loader.yaml", definition, tmp_path / "s", engine,
                               options)
    finally:
        engine.close()
    rows = sorted((r for r in result.rows if r["status"] == "ok"),
                  key=lambda r: r["lift.actuators.jib.cylinder.bore_mm"])
    assert len(rows) == 3
    payloads = [r["payload_7_5m"] for r in rows]
    assert payloads[0] < payloads[1] < payloads[2], payloads
    for column in rating.DATASHEET_COLUMNS:
        assert all(math.isfinite(r[column]) for r in rows), column
    front = (tmp_path / "s" / "front.csv").read_text().splitlines()
    assert len(front) == 2 and ",150.0," in front[1]
    best = sorted((tmp_path / "s" / "best").iterdir())
    assert [p.name for p in best] == [f"variant-{rows[2]['variant']:04d}.yaml"]


def test_an_objective_on_a_reach_the_chart_lacks_is_refused_before_work(tmp_path):
    result = CliRunner().invoke(cli, ["sweep", str(BOOMS / "truck-loader.yaml"), "--vary",
                                      "lift.actuators.jib.cylinder.bore_mm=100,125",
                                      "--objectives", "max:payload_9m", "-o",
                                      str(tmp_path / "o")])
    assert result.exit_code != 0 and "payload_9m" in result.output
    assert "payload_7_5m" in result.output  # the columns it could have named
    assert not (tmp_path / "o").exists()
