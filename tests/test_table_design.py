"""Table design: grid choice and minimax node values. The certified bound holds on dense random
points, minimax beats sampled nodes on the same grid, the lookup's clip keeps d3 in the
schedule's range, and the fitted paper boom meets the ECU target (<= 8 KiB, <= 5 mm) at the
default export options."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from click.testing import CliRunner

from boomtool.adapters.export.c_code import ExportOptions, build_c_package
from boomtool.adapters.io.loader import load_spec
from boomtool.app.cli import cli
from boomtool.core.fit import capacity_map, fit_circles
from boomtool.core.schedule import make_schedule
from boomtool.core.table_design import (
    design_tables,
    minimax_d3,
    mm_axis,
    sub_samples_for,
    table_domain,
    tabulate,
)
from boomtool.core.tables import (
    ScheduleTables,
    a_priori_bound,
    bilinear_lookup,
    curvature,
    in_jump_cell,
)

from .conftest import BOOMS, PAPER

SCHEDULED = ["paper-forwarder.yaml", "harvester-long-reach.yaml", "truck-loader.yaml"]


def _grid(spec, nr: int, nz: int):
    (r0, r1), (z0, z1) = table_domain(spec)
    return mm_axis(r0, (r1 - r0) / (nr - 1), nr), mm_axis(z0, (z1 - z0) / (nz - 1), nz)


def _dense_error(tables: ScheduleTables, schedule, n: int = 200_000, seed: int = 3):
    """Largest |lookup − schedule| at n random points of the grid, outside jump cells."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(tables.r.start, tables.r.stop, n)
    z = rng.uniform(tables.z.start, tables.z.stop, n)
    d3, _, _, _ = bilinear_lookup(tables, r, z, dtype=np.float64)
    err = np.abs(d3 - schedule.evaluate(r, z).d3)
    return float(err[~in_jump_cell(tables, r, z)].max())


@pytest.mark.parametrize("name", [pytest.param(n, marks=[] if n == "paper-forwarder.yaml"
                                              else [pytest.mark.slow]) for n in SCHEDULED])
@pytest.mark.parametrize("cells", [(20, 34), (41, 60)])
def test_certified_bound_holds_and_beats_sampled_nodes(name, cells):
    spec = load_spec(BOOMS / name)
    schedule = make_schedule(spec.schedule)
    r, z = _grid(spec, *cells)
    sampled = tabulate(schedule, r, z, "sampled")
    minimax = tabulate(schedule, r, z, "minimax")
    dense = _dense_error(minimax, schedule)
    assert dense <= minimax.error_bound_m * (1 + 1e-9)
    assert minimax.achieved_error_m <= minimax.error_bound_m * (1 + 1e-9)
    # same grid, same bytes: about half the error of sampled nodes
    assert dense < 0.65 * _dense_error(sampled, schedule)
    assert minimax.error_bound_m < sampled.error_bound_m
    # gradient tables are untouched, d3 nodes move by at most the a-priori bound
    np.testing.assert_array_equal(minimax.d3_dr, sampled.d3_dr)
    np.testing.assert_array_equal(minimax.d3_dz, sampled.d3_dz)
    assert np.max(np.abs(minimax.d3 - sampled.d3)) <= sampled.a_priori_bound_m + 1e-12


def test_lookup_is_clipped_to_the_schedule_range_and_plateaus_stay_sampled(paper_spec):
    schedule = make_schedule(paper_spec.schedule)
    r, z = _grid(paper_spec, 20, 34)
    t = tabulate(schedule, r, z, "minimax")
    lo, hi = t.d3_clip
    assert (lo, hi) == (0.0, paper_spec.joints["extension"].upper)
    assert t.d3.min() < lo or t.d3.max() > hi  # the fit does use the freedom outside
    rng = np.random.default_rng(1)
    rr = rng.uniform(r.start - 1, r.stop + 1, 50_000)
    zz = rng.uniform(z.start - 1, z.stop + 1, 50_000)
    for dtype in (np.float32, np.float64):
        d3, _, _, _ = bilinear_lookup(t, rr, zz, dtype=dtype)
        assert d3.min() >= dtype(lo) and d3.max() <= dtype(hi)
    # far from the transition band the schedule is flat and the nodes keep its value
    rows, cols = np.meshgrid(r.values, z.values, indexing="ij")
    flat = np.abs(schedule.evaluate(rows, cols).d3_dr) + np.abs(
        schedule.evaluate(rows, cols).d3_dz) == 0
    from scipy.ndimage import binary_erosion

    deep = binary_erosion(flat, iterations=2)
    assert deep.any()
    sampled = tabulate(schedule, r, z, "sampled")
    np.testing.assert_array_equal(t.d3[deep], sampled.d3[deep])


def test_sub_samples_keep_the_between_sample_term_small():
    assert sub_samples_for(0.0, 0.005, 100) == 2
    assert sub_samples_for(0.016, 0.005, 600) == 8  # sqrt(0.016 / 0.00025) = 8
    assert sub_samples_for(1.0, 0.005, 100) == 8  # capped
    assert sub_samples_for(1.0, 0.005, 20_000) == 2  # LP sample budget


def test_minimax_certificate_counts_the_between_sample_term(paper_spec):
    """The certificate is the LP's sub-grid error plus B/sub²: with sub = 2 the second term is
    a quarter of the a-priori bound and the dense error stays below the sum."""
    schedule = make_schedule(paper_spec.schedule)
    r, z = _grid(paper_spec, 16, 24)
    bound = a_priori_bound(curvature(schedule, (r.start, r.stop), (z.start, z.stop)),
                           r.step, z.step)
    rr, zz = np.meshgrid(r.values, z.values, indexing="ij")
    sampled = schedule.evaluate(rr, zz).d3
    fit = minimax_d3(schedule, r, z, sampled, bound, None, 2, 0.005)
    assert bound / 4 <= fit.bound < bound
    t = ScheduleTables(r, z, fit.values, sampled, sampled, bound, 0.0, 0.0, None, "minimax",
                       fit.value_range, fit.bound)
    assert _dense_error(t, schedule) <= fit.bound


def test_edge_points_belong_to_the_clean_cell_next_to_a_jump():
    from boomtool.core.tables import Axis

    r, z = Axis(0.0, 1.0, 4), Axis(0.0, 1.0, 6)
    jumps = np.zeros((3, 5), dtype=bool)
    jumps[0, 0] = True  # dilated: (0,0), (1,0), (0,1)
    t = ScheduleTables(r, z, np.zeros((4, 6)), np.zeros((4, 6)), np.zeros((4, 6)), 0.0, 0.0,
                       0.0, jumps)
    pts_r = np.array([0.5, 1.5, 1.5, 2.0, 2.5, 0.5])
    pts_z = np.array([0.5, 0.5, 1.0, 0.5, 0.5, 2.0])
    assert in_jump_cell(t, pts_r, pts_z).tolist() == [True, True, False, False, False, False]


@pytest.fixture(scope="module")
def fitted_paper():
    spec = load_spec(PAPER)
    cmap = capacity_map(spec, 120, 120, 29)
    return dataclasses.replace(spec, schedule=fit_circles(spec, cmap, design_speed=1.0))


@pytest.mark.slow  # a fit at 1 m/s and two exports with the LP (~4.3 s per storage)
@pytest.mark.parametrize("storage", ["float32", "int16"])
def test_fitted_paper_boom_meets_the_ecu_target_at_default_options(fitted_paper, storage):
    """Issue 5's target: tables <= 8 KiB with <= 5 mm error, at the default grid (tolerance
    5 mm, cap 64 KiB) of the schedule fitted at a 1 m/s design speed."""
    pkg = build_c_package(fitted_paper, ExportOptions(storage=storage))
    assert pkg.table_bytes <= 8 * 1024
    assert pkg.tables.error_bound_m <= 0.005
    assert pkg.tables.achieved_error_m <= pkg.tables.error_bound_m
    sampled = build_c_package(fitted_paper, ExportOptions(storage=storage,
                                                          node_values="sampled"))
    assert sampled.table_bytes > 1.5 * pkg.table_bytes  # what the minimax nodes save


def test_design_tables_returns_the_most_accurate_grid_when_the_cap_binds(paper_spec):
    schedule = make_schedule(paper_spec.schedule)
    r_range, z_range = table_domain(paper_spec)
    t = design_tables(schedule, r_range, z_range, 0.001, 2048, "float32", "minimax")
    assert 3 * 4 * t.cells <= 2048
    assert t.error_bound_m > 0.001  # cannot be met in 2 KiB


def test_cli_node_values_option(tmp_path):
    runner = CliRunner()
    out = {}
    for nv in ("sampled", "minimax"):
        res = runner.invoke(cli, ["export", str(PAPER), "-o", str(tmp_path / nv),
                                  "--max-table-bytes", "4096", "--node-values", nv, "--json"])
        assert res.exit_code == 0, res.output
        import json

        out[nv] = json.loads(res.output)
    assert out["sampled"]["node_values"] == "sampled"
    assert out["minimax"]["node_values"] == "minimax"
    assert out["sampled"]["error_bound_m"] == out["sampled"]["a_priori_bound_m"]
    assert out["minimax"]["error_bound_m"] < out["sampled"]["error_bound_m"]
    assert out["minimax"]["achieved_error_m"] < out["sampled"]["achieved_error_m"]


@pytest.mark.slow  # two LP solvers on one grid (~3 s); the certified-bound tests stay fast
def test_tie_breaking_stage_keeps_nodes_at_their_samples_and_narrows_solver_spread(
        paper_spec, monkeypatch):
    """Stage 1 alone is degenerate: interior point and simplex return optimal node values tens
    of mm apart, nearly every node moved. Stage 2 (least weighted departure from the samples at
    the same error) moves far fewer nodes, by less, and the solvers then nearly agree; the
    certified bound is the same either way."""
    from boomtool.core import table_design

    schedule = make_schedule(paper_spec.schedule)
    r, z = _grid(paper_spec, 20, 34)
    samples = tabulate(schedule, r, z, "sampled").d3
    fits = {}
    for unique in (False, True):
        for method in ("highs-ipm", "highs-ds"):
            monkeypatch.setattr(table_design, "_LP_METHOD", method)
            fits[unique, method] = tabulate(schedule, r, z, "minimax", unique=unique)

    def spread(unique):
        return np.max(np.abs(fits[unique, "highs-ipm"].d3 - fits[unique, "highs-ds"].d3))

    def moved(unique):
        return int(np.sum(np.abs(fits[unique, "highs-ipm"].d3 - samples) > 1e-6))

    assert spread(False) > 0.02
    assert spread(True) < 0.25 * spread(False)
    assert moved(True) < 0.75 * moved(False)
    for method in ("highs-ipm", "highs-ds"):
        assert fits[True, method].error_bound_m == pytest.approx(
            fits[False, method].error_bound_m, abs=2e-6)


def test_clip_range_holds_a_table_schedule_whose_peak_lies_inside_a_cell():
    """A table schedule may peak between nodes: the clip range must hold the schedule there,
    not only at the nodes, or clipping would add error beyond the certificate."""
    from boomtool.core.spec import TableSchedule

    axis = np.linspace(0.0, 5.0, 21)
    rr, zz = np.meshgrid(axis, axis, indexing="ij")
    bowl = 1.0 - ((rr - 1.875) ** 2 + (zz - 1.875) ** 2) / 8.0
    schedule = make_schedule(TableSchedule(tuple(axis), tuple(axis), tuple(map(tuple, bowl))))
    assert schedule.value_range() is None
    for n in (5, 9):  # the peak at a cell centre, then on a node
        r = z = mm_axis(0.0, 5.0 / (n - 1), n)
        t = tabulate(schedule, r, z, "minimax")
        assert t.d3_clip[1] >= 1.0  # the peak value, not the largest node value
        assert _dense_error(t, schedule) <= t.error_bound_m
