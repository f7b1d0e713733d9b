"""Lifting capacity (a pose worked by hand, lever arms by independent geometry) and fits."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.io.mapping import spec_from_mapping
from boomtool.app.cli import cli
from boomtool.core.fit import (
    capacity_map,
    circle_params,
    circles_from_params,
    fit,
    fit_circles,
    fit_table,
    optimum_from_capacity,
    table_error_bound,
)
from boomtool.core.lift import actuator_torque_range, capacity, cylinder_lever
from boomtool.core.schedule import CircleZonesSchedule, make_schedule
from boomtool.core.spec import CircleSchedule, CircleZone, Cylinder

from .conftest import BOOMS, PAPER


def _hand_spec(paper_mapping):
    m = copy.deepcopy(paper_mapping)
    m["lift"] = {
        "actuators": {
            "boom": {"torque_curve": {"position_deg": [0, 180], "torque_nm": [1e5, 1e5]}},
            "jib": {"torque_curve": {"position_deg": [0, 180], "torque_nm": [5e4, 5e4]}},
        },
        "extension_force_n": 20000,
        "links": {"boom": {"mass_kg": 400, "com_m": 2.0}, "jib": {"mass_kg": 200, "com_m": 1.5},
                  "extension": {"mass_kg": 100, "com_m": 2.5}},
        "tool_mass_kg": 100,
        "gravity_m_per_s2": 10.0,
    }
    return spec_from_mapping(m, "hand")


def test_capacity_of_a_pose_worked_by_hand(paper_mapping):
    spec = _hand_spec(paper_mapping)
    # Pose: boom horizontal (θ1 = 90°), jib straight down (θ2 = 90°), d3 = 0; d1 = 3.7 m, so the
    # tip radius r = 3.7 m, s12 = 0, c12 = −1.  Efforts the actuators must supply, g = 10:
    #   boom:  boom weight 10·400·(−2.0) = −8000; jib 10·200·(−3.7 − 1.5·0) = −7400;
    #          extension 10·100·(−3.7) = −3700; tool 10·100·(−3.7) = −3700  → a1 = −22800 N·m
    #   jib:   every term has s12 = 0 → a2 = 0
    #   ext.:  extension 10·100·c12 = −1000; tool 10·100·c12 = −1000        → a3 = −2000 N
    # Per kg of payload: b = g·(−r, −L s12, c12) = (−37, 0, −10).
    #   boom holds 1e5 N·m:  m ≤ (1e5 − 22800)/37 = 2086.49 kg
    #   jib:                 b = 0, unlimited
    #   extension 20 kN:     m ≤ (20000 − 2000)/10 = 1800 kg   → capacity 1800 kg, extension
    c = capacity(spec.geometry, spec.lift, math.pi / 2, math.pi / 2, 0.0)
    assert float(c.payload) == pytest.approx(1800.0)
    assert int(c.limiting) == 2
    assert float(c.per_joint[0]) == pytest.approx(77200 / 37)
    assert math.isinf(float(c.per_joint[1]))


def test_cylinder_lever_is_the_perpendicular_distance_and_dl_dtheta(paper_spec):
    cyl = paper_spec.lift.actuators["boom"]
    for theta in np.radians([10.0, 45.0, 90.0, 120.0]):
        length, lever = cylinder_lever(cyl, theta)
        eps = 1e-7
        fd = (cylinder_lever(cyl, theta + eps)[0] - cylinder_lever(cyl, theta - eps)[0]) / (2 * eps)
        assert float(lever) == pytest.approx(float(fd), rel=1e-6)
        # independent geometry: base and rod end as points, distance from the joint to the line
        def world(point, phi):
            u = np.array([math.sin(phi), math.cos(phi)])
            v = np.array([math.cos(phi), -math.sin(phi)])
            return point[0] * u + point[1] * v
        pb, pr = world(cyl.base, 0.0), world(cyl.rod_end, theta)
        d = pr - pb
        assert float(length) == pytest.approx(np.linalg.norm(d))
        dist = abs(pb[0] * d[1] - pb[1] * d[0]) / np.linalg.norm(d)
        assert abs(float(lever)) == pytest.approx(dist)


def test_cylinder_force_sides():
    cyl = Cylinder(base=(-1.0, 0.3), rod_end=(1.0, -0.3), bore=0.1, rod=0.05,
                   relief_pressure=200e5)
    _, lever = cylinder_lever(cyl, 1.0)
    pos, neg = actuator_torque_range(cyl, 1.0)
    piston, annulus = math.pi / 4 * 0.1**2, math.pi / 4 * (0.1**2 - 0.05**2)
    # pushing (piston side) turns the joint the way the cylinder lengthens
    if lever < 0:
        assert float(neg) == pytest.approx(200e5 * piston * -float(lever))
        assert float(pos) == pytest.approx(200e5 * annulus * -float(lever))
    else:
        assert float(pos) == pytest.approx(200e5 * piston * float(lever))


def test_at_capacity_the_limiting_joint_is_at_its_limit(paper_spec):
    from boomtool.core.lift import gravity_torque, tip_load_arm

    rng = np.random.default_rng(3)
    t1 = rng.uniform(0.3, 2.0, 50)
    t2 = rng.uniform(0.3, 2.8, 50)
    d3 = rng.uniform(0, 1.4, 50)
    c = capacity(paper_spec.geometry, paper_spec.lift, t1, t2, d3)
    tau = gravity_torque(paper_spec.geometry, paper_spec.lift, t1, t2, d3) + c.payload * \
        tip_load_arm(paper_spec.geometry, paper_spec.lift, t1, t2, d3)
    for i in np.flatnonzero(c.payload > 0):
        j = c.limiting[i]
        act = paper_spec.lift.actuators.get(("boom", "jib")[j]) if j < 2 else None
        if act is None:
            limit = paper_spec.lift.extension_force
        else:
            pos, neg = actuator_torque_range(act, (t1, t2)[j][i])
            limit = float(pos) if tau[j, i] > 0 else float(neg)
        assert abs(tau[j, i]) == pytest.approx(limit, rel=1e-9)


@pytest.fixture(scope="module")
def coarse_map(paper_spec):
    return capacity_map(paper_spec, 80, 80, 29)


def test_capacity_map_shapes_and_optimum(coarse_map):
    cm = coarse_map
    assert cm.capacity.shape == (80, 80, 29)
    reach = np.isfinite(cm.optimal_capacity)
    assert reach.sum() > 1000
    assert np.all(cm.optimal_d3[reach] >= cm.admissible_lo[reach] - 1e-12)
    assert np.all(cm.optimal_d3[reach] <= cm.admissible_hi[reach] + 1e-12)
    best = np.nanmax(cm.capacity, axis=-1)
    pick = np.argmin(np.abs(cm.d3_values - np.nan_to_num(cm.optimal_d3)[..., None]), axis=-1)
    chosen = np.take_along_axis(np.nan_to_num(cm.capacity, nan=-1), pick[..., None],
                                axis=-1)[..., 0]
    ok = reach & (best > 0)
    assert np.all(chosen[ok] >= best[ok] * (1 - cm.flat_tolerance) - 1e-9)


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_synthetic_two_circle_optimum_is_recovered_to_1_cm(paper_spec):
    # band start C = 6.3 m; both inner radii >= C/2 (the fit's continuity constraint)
    true = CircleSchedule(z_c=0.4, upper=CircleZone(3.0, 3.3, 4.8),
                          lower=CircleZone(2.6, 3.7, 5.2), d3_low=0.0, d3_high=1.4)
    r, z, d3v = np.linspace(0.5, 8.0, 150), np.linspace(-4, 5, 180), np.linspace(0, 1.4, 41)
    rr, zz = np.meshgrid(r, z, indexing="ij")
    d3_true = CircleZonesSchedule(true).evaluate(rr, zz).d3
    # a synthetic boom whose capacity peaks exactly on the schedule
    cap = 1000.0 * (2.0 - (d3v[None, None, :] - d3_true[..., None]) ** 2)
    cmap = optimum_from_capacity(r, z, d3v, cap, flat_tolerance=0.0)
    got = fit_circles(paper_spec, cmap)
    assert np.max(np.abs(circle_params(got) - circle_params(true))) < 0.01


def test_table_fit_within_its_stated_error_bound(paper_spec, coarse_map):
    table = fit_table(paper_spec, coarse_map, 25, 25)
    schedule = make_schedule(table)
    bound = table_error_bound(schedule, coarse_map)
    # the stated bound holds on the map, and on a finer map of the same boom with slack for
    # the finer map's extra detail of d3* between the coarse cells (one coarse cell of slope)
    finer = capacity_map(paper_spec, 120, 120, 29)
    h = max(np.diff(coarse_map.r_axis)[0], np.diff(coarse_map.z_axis)[0])
    slope = max(np.nanmax(np.abs(np.gradient(coarse_map.optimal_d3, h))), 1.0)
    assert table_error_bound(schedule, coarse_map) <= bound + 1e-12
    assert table_error_bound(schedule, finer) <= bound + slope * h
    ext = paper_spec.joints["extension"]
    values = np.array(table.values)
    assert values.min() >= ext.lower and values.max() <= ext.upper


def test_table_gradient_limit_at_a_design_speed(paper_spec, coarse_map):
    table = fit_table(paper_spec, coarse_map, 25, 25, design_speed=1.0)
    values = np.array(table.values)
    g = 0.42 / 1.0
    dr = np.diff(table.r_axis)[0]
    dz = np.diff(table.z_axis)[0]
    rounding = 2e-5  # table values are written to 0.01 mm
    assert np.max(np.abs(np.diff(values, axis=0))) <= 0.8 * g * dr + rounding
    assert np.max(np.abs(np.diff(values, axis=1))) <= 0.8 * g * dz + rounding


@pytest.mark.slow  # two whole fits (~3.4 s); export determinism stays in the fast lane
def test_fit_is_deterministic(paper_spec):
    a = fit(paper_spec, "circles", grid=60, nd3=21)
    b = fit(paper_spec, "circles", grid=60, nd3=21)
    assert a.spec.schedule == b.spec.schedule
    assert a.capacity_ratio == b.capacity_ratio


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_fit_design_speed_bounds_the_gradient(paper_spec):
    res = fit(paper_spec, "circles", design_speed=1.0, grid=60, nd3=21)
    assert res.max_gradient * 1.0 <= 0.42 + 1e-6
    assert res.extension_speed_needed == pytest.approx(res.max_gradient)


@pytest.mark.slow  # fast lane: among its most CPU-heavy tests
def test_fit_cli_json_and_output(tmp_path):
    out = tmp_path / "tuned.yaml"
    result = CliRunner().invoke(cli, ["fit", str(PAPER), "--grid", "50", "--json", "-o",
                                      str(out)])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert set(data) == {"boom", "method", "capacity_ratio", "max_gradient", "schedule"}
    assert set(data["capacity_ratio"]) == {"mean", "p5", "min"}
    assert data["schedule"]["type"] == "circles"
    assert 0.0 <= data["capacity_ratio"]["min"] <= data["capacity_ratio"]["mean"] <= 1.0
    again = CliRunner().invoke(cli, ["validate", str(out)])
    assert again.exit_code == 0, again.output


def test_fit_without_lift_data_is_a_clear_error(tmp_path):
    text = PAPER.read_text()
    spec = tmp_path / "nolift.yaml"
    spec.write_text(text[: text.index("lift:")] + text[text.index("cycles:"):])
    result = CliRunner().invoke(cli, ["fit", str(spec)])
    assert result.exit_code == 1
    assert "lift: is required to fit a schedule" in result.output


def test_a_cylinder_through_dead_centre_inside_its_range_is_invalid(paper_mapping):
    from boomtool.adapters.io.mapping import spec_from_mapping
    from boomtool.core.errors import SpecError

    # the truck loader's two-pin jib cylinder, over the URDF's 3..175 deg: dead centre at 157.8
    paper_mapping["lift"]["actuators"]["jib"] = {"cylinder": {
        "base_m": [-2.50, -0.40], "rod_end_m": [-0.28, -0.17], "bore_mm": 125, "rod_mm": 70,
        "relief_pressure_bar": 300}}
    with pytest.raises(SpecError) as info:
        spec_from_mapping(paper_mapping, "boom.yaml")
    (problem,) = [str(p) for p in info.value.problems]
    assert problem.startswith("boom.yaml: lift.actuators.jib.cylinder: [2.0, 178.0]: the "
                              "cylinder passes dead centre at jib = 157.8 deg inside the joint's "
                              "range (its lever arm changes sign there)")
    paper_mapping["joints"]["jib"]["upper_deg"] = 150  # stops short of it: valid, and the
    del paper_mapping["cycles"]  # (point A needs a jib folded beyond 150 deg)
    spec = spec_from_mapping(paper_mapping, "boom.yaml")  # lever keeps its sign over the range
    theta = np.linspace(spec.joints["jib"].lower, spec.joints["jib"].upper, 500)
    _, lever = cylinder_lever(spec.lift.actuators["jib"], theta)
    assert np.all(lever > 0)
    theta = np.radians(np.linspace(150, 178, 200))
    assert np.min(cylinder_lever(spec.lift.actuators["jib"], theta)[1]) < 0


def test_fast_circle_d3_equals_the_schedule(paper_spec):
    from boomtool.core.fit import circle_d3

    rng = np.random.default_rng(3)
    r, z = rng.uniform(-1, 9, 5000), rng.uniform(-5, 9, 5000)
    for schedule in (paper_spec.schedule, circles_from_params(
            np.array([2.4, 5.0, 1.4, 3.0, 6.0, 0.0, 1.4]))):
        exact = make_schedule(schedule).evaluate(r, z).d3
        assert np.allclose(circle_d3(schedule, r, z), exact, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", [
    "paper-forwarder",
    *(pytest.param(n, marks=pytest.mark.slow) for n in (
        "harvester-long-reach", "truck-loader", "truck-loader-offset"))])
def test_the_circle_fit_stops_at_the_optimum_of_80_generations(name, monkeypatch):
    """Issue 29: the global search stops once converged (fit.DE_TOLERANCE) and still finds the
    optimum that 80 full generations (scipy's tol 1e-7: never met) find, to 1e-5 of the mean
    capacity ratio. Slow for three of the four: two fits per boom (~3 s)."""
    from scipy import optimize

    import boomtool.core.fit as fit
    from boomtool.core.cycles import standard_cycles
    from boomtool.core.gates import MAP_GRID, MAP_ND3

    spec = load_spec(BOOMS / f"{name}.yaml")
    cmap = fit.capacity_map(spec, MAP_GRID, MAP_GRID, MAP_ND3)
    speed = max(c.speed for c in standard_cycles(spec))
    generations = []
    real = optimize.differential_evolution

    def counted(*args, **kwargs):
        result = real(*args, **kwargs)
        generations.append(result.nit)
        return result

    monkeypatch.setattr(optimize, "differential_evolution", counted)

    def mean_ratio(schedule) -> float:
        return float(np.nanmean(fit.RatioEvaluator(cmap).of_schedule(
            CircleZonesSchedule(schedule))))

    early = mean_ratio(fit.fit_circles(spec, cmap, speed))
    monkeypatch.setattr(fit, "DE_TOLERANCE", 1e-7)
    full = mean_ratio(fit.fit_circles(spec, cmap, speed))
    assert generations[1] == fit.DE_GENERATIONS and generations[0] < fit.DE_GENERATIONS
    assert early == pytest.approx(full, abs=1e-5)
