"""Issue 28: verdicts in kilograms, bar and tonne-metres. The rated load chart, cylinder pressure
and stroke, stability and structure (boomtool/core/rating.py, loads.py, rating_gates.py)."""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.io.mapping import spec_from_mapping
from boomtool.core import rating, stability, stroke, structure
from boomtool.core.errors import SpecError
from boomtool.core.gates import simulate_runs
from boomtool.core.lift import gravity_torque
from boomtool.core.loads import effort_along, mass_points, static_effort, utilisation_along
from boomtool.core.rating_gates import rating_gates
from boomtool.core.spec import (
    ChartPoint,
    Cylinder,
    Geometry,
    LiftSpec,
    LinkMass,
    RequirementsSpec,
    StabilitySpec,
)

ROOT = Path(__file__).resolve().parent.parent
BOOMS = sorted((ROOT / "booms").glob("*.yaml"))
TRUCK = ROOT / "booms" / "truck-loader.yaml"


@pytest.fixture(scope="module")
def truck():
    return load_spec(TRUCK)


def _gates(spec, runs=(), scenario_loads=()):
    return {g.gate: g for g in rating_gates(spec, runs, scenario_loads, {})}


def _load(data: dict, folder: Path, name: str = "spec.yaml"):
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return load_spec(path)


def _mapping(path: Path) -> dict:
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    urdf = data["geometry"].get("urdf")
    if urdf:
        data["geometry"]["urdf"] = str(path.parent / urdf)
    return data


# ------------------------------------------------------------------ the must-show

def test_a_quarter_of_the_cylinder_force_fails_rated_load_naming_reach_and_cylinder(truck):
    lift = truck.lift
    weak = {name: dataclasses.replace(act, relief_pressure=act.relief_pressure / 4.0)
            for name, act in lift.actuators.items()}
    spec = dataclasses.replace(truck, lift=dataclasses.replace(lift, actuators=weak))
    g = _gates(spec)["rated_load"]
    assert g.passed is False and g.value < 0.5, g
    assert " m reach" in g.message and "cylinder" in g.message, g.message
    assert "bore ≥" in g.message, g.message
    # the bore it names meets that chart point for that cylinder
    worst = min(rating.check_chart(spec), key=lambda c: c.group_ratio("pressure"))
    assert f"at {worst.point.reach:g} m reach" in g.message
    joint = "boom" if "boom cylinder bore" in g.message else "jib"
    bore_mm = float(g.message.split(f"{joint} cylinder bore ≥ ")[1].split(" mm")[0])
    fixed = dict(weak, **{joint: dataclasses.replace(weak[joint], bore=bore_mm / 1e3)})
    better = dataclasses.replace(spec, lift=dataclasses.replace(lift, actuators=fixed))
    check = rating.check_point(better, worst.point)
    assert check.per_limit[f"{joint} cylinder"] >= worst.rated
    smaller = dict(weak, **{joint: dataclasses.replace(weak[joint], bore=bore_mm / 1e3 - 0.006)})
    worse = dataclasses.replace(spec, lift=dataclasses.replace(lift, actuators=smaller))
    assert rating.check_point(worse, worst.point).per_limit[f"{joint} cylinder"] < worst.rated


def _pins_for_ratio(ratio: float, lower: float, upper: float) -> tuple[tuple, tuple]:
    """Base and rod-end pins (1 m from the joint each) whose pin-to-pin length grows
    ``ratio``:1 over [lower, upper] (ℓ = 2 sin(γ/2), γ = θ − α_b)."""
    def excess(alpha: float) -> float:
        return math.sin((upper - alpha) / 2) / math.sin((lower - alpha) / 2) - ratio

    alpha = brentq(excess, upper - math.pi + 1e-6, lower - 1e-6)
    return (math.cos(alpha), math.sin(alpha)), (1.0, 0.0)


def test_a_cylinder_growing_2_29_to_1_validates_but_fails_stroke(tmp_path):
    data = _mapping(TRUCK)
    spec0 = _load(copy.deepcopy(data), tmp_path)
    boom = spec0.joints["boom"]
    base, rod = _pins_for_ratio(2.29, boom.lower, boom.upper)
    cyl = data["lift"]["actuators"]["boom"]["cylinder"]
    cyl["base_m"], cyl["rod_end_m"] = list(base), list(rod)
    spec = _load(data, tmp_path, "truck-2.29.yaml")  # it validates
    (check,) = [c for c in stroke.stroke_checks(spec) if c.joint == "boom"]
    assert check.ratio == pytest.approx(2.29, rel=1e-3)
    g = _gates(spec)["stroke"]
    assert g.passed is False and g.value > 1.0, g
    assert "boom cylinder" in g.message and "2.29:1" in g.message, g.message
    # given a telescopic cylinder's data that spans the travel, it passes
    req = dataclasses.replace(spec.requirements, cylinders=dataclasses.replace(
        spec.requirements.cylinders, strokes={"boom": rating_stroke(check)}))
    assert _gates(dataclasses.replace(spec, requirements=req))["stroke"].passed is True


def rating_stroke(check):
    from boomtool.core.spec import CylinderStroke

    return CylinderStroke(stroke=check.stroke_needed + 0.01, closed_length=check.shortest - 0.005)


def test_outriggers_retracted_fail_stability_in_the_side_sectors(truck):
    stab = truck.requirements.stability
    wheels = tuple(p for p in stab.supports if abs(p[1]) <= 1.0 + 1e-9)
    assert len(wheels) == 4
    retracted = dataclasses.replace(truck, requirements=dataclasses.replace(
        truck.requirements, stability=dataclasses.replace(stab, supports=wheels)))
    g = _gates(retracted)["stability"]
    assert g.passed is False and g.value < stab.margin, g
    worst = min(rating.check_chart(retracted), key=lambda c: c.stability_ratio)
    heading = stab.slew_zero + worst.stability_where[1]
    assert abs(math.sin(heading)) > 0.7, math.degrees(heading)  # over the side
    assert "tips about the support edge" in g.message and "outriggers" in g.message
    # per sector: over the bed (rear) it stands, to the side it does not
    point = truck.requirements.load_chart[-1]
    rear = dataclasses.replace(point, sector=(math.radians(-20), math.radians(20)))
    side = dataclasses.replace(point, sector=(math.radians(70), math.radians(110)))
    assert rating.check_point(retracted, rear).stability_ratio >= stab.margin
    assert rating.check_point(retracted, side).stability_ratio < stab.margin
    assert _gates(truck)["stability"].passed is True  # with the outriggers out


#: What a bundled boom fails of its data sheet, on purpose, with the words that say why.
KNOWN_FAILURES = {
    # the paper's 115 deg boom range takes a 4.67:1 cylinder (a real crane uses a linkage)
    "paper-forwarder": {"stroke": "4.67:1", "pressure_margin": "without acceleration limits"},
    "paper-forwarder-accel": {"stroke": "4.67:1"},
}


@pytest.mark.parametrize("path", BOOMS, ids=lambda p: p.stem)
def test_the_bundled_booms_meet_their_data_sheets(path):
    """Every bundled boom has requirements and meets them along its cycles, but for the
    paper boom's known faults (KNOWN_FAILURES), which the gates must find."""
    spec = load_spec(path)
    assert spec.requirements is not None and spec.requirements.load_chart
    gates = _gates(spec, simulate_runs(spec))
    known = KNOWN_FAILURES.get(path.stem, {})
    for name, g in gates.items():
        if name in known:
            assert g.passed is False and known[name] in g.message, (name, g.message)
        else:
            assert g.passed is True, (name, g.message)


# ------------------------------------------------------------------ the largest payload

def _configurations(spec):
    boom, jib, ext = (spec.joints[n] for n in ("boom", "jib", "extension"))
    return st.tuples(st.floats(boom.lower, boom.upper), st.floats(jib.lower, jib.upper),
                     st.floats(ext.lower, ext.upper), st.floats(-math.pi, math.pi))


def _violations(spec, q, m: float) -> list[str]:
    """The limits payload m breaks at configuration q = (θ1, θ2, d3, θ0), from their
    definitions (efforts, moments), not from the payload formulas."""
    req = spec.requirements
    t1, t2, d3, slew = (np.array(x) for x in q)
    phi, g = req.dynamic_factor, spec.lift.gravity
    out = []
    a, b = rating.actuator_efforts(spec, phi, t1, t2, d3)
    pos, neg = rating.actuator_ranges(spec, t1, t2)
    tau = a + b * m
    for j in range(3):
        if tau[j] > pos[j] * (1 + 1e-9) or tau[j] < -neg[j] * (1 + 1e-9):
            out.append(rating.actuator_names(spec)[j])
    moments = stability.stability_moments(spec, req.stability, phi, t1, t2, d3, slew)
    if np.min(moments.ratio(phi * m * g)) < req.stability.margin * (1 - 1e-9):
        out.append("stability")
    for link in req.structure.sections:
        m0, bl = structure.root_moments(spec, link, phi, t1, t2, d3)
        if abs(m0 + bl * m) > structure.structure_allowed(spec, link) * (1 + 1e-9):
            out.append(f"{link} structure")
    return out


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_the_payload_is_the_largest_every_limit_admits(truck, data):
    q = data.draw(_configurations(truck))
    limits = rating.limits(truck, *(np.array(x) for x in q))
    m = min(float(lim.payload) for lim in limits)
    if not math.isfinite(m):
        return
    if m > 0.0:
        assert _violations(truck, q, m) == [], (q, m)
    more = m * (1 + 1e-6) + 1e-6
    assert _violations(truck, q, more), (q, m)  # a little more breaks one


def test_the_chart_point_is_the_best_extension_at_the_worst_height(truck):
    point = truck.requirements.load_chart[2]
    check = rating.check_point(truck, point)
    grid = rating.point_grid(truck, point.reach, point.sector)
    iz = int(np.argmin(np.abs(grid.z - check.height)))
    for k, d3 in enumerate(grid.d3):
        if not grid.valid[iz, k, 0]:
            continue
        q = (grid.theta_boom[iz, k, 0], grid.theta_jib[iz, k, 0], d3, grid.slew[0])
        assert _violations(truck, q, check.lifted * (1 + 1e-6) + 1e-6), d3  # none lifts more
    assert min(check.groups.values()) == pytest.approx(check.lifted)
    assert check.limit in check.per_limit


# ------------------------------------------------------------------ hand-computed cases

def _massless(geometry: Geometry, cylinder=None, tool=0.0) -> LiftSpec:
    links = {n: LinkMass(0.0, 1.0) for n in ("boom", "jib", "extension")}
    acts = {"boom": cylinder} if cylinder is not None else {}
    return LiftSpec(actuators=acts, extension_force=1e9, links=links, tool_mass=tool)


def _point_spec(truck, lift, stability=None, factor=1.0):
    req = RequirementsSpec(load_chart=(ChartPoint(reach=5.0, payload=1000.0),),
                           dynamic_factor=factor, stability=stability)
    return dataclasses.replace(truck, lift=lift, requirements=req,
                               geometry=Geometry(1.5, 4.0, 3.0))


@pytest.mark.parametrize("heading_deg", [0.0, 45.0, 90.0, 200.0])
def test_stability_against_a_hand_computed_square(truck, heading_deg):
    """A 4 m square of supports around the slew axis, 10 t at its centre, a massless boom:
    with the tip at R along heading ψ, the edges facing it have the load's lever 2 − R·(its
    component), the vehicle's 2 m: S/T = 10000·2 / (m (R_n − 2)) about the worst edge."""
    stab = StabilitySpec(vehicle_mass=10000.0, vehicle_com=(0.0, 0.0),
                         supports=((2, 2), (-2, 2), (-2, -2), (2, -2)), margin=1.25)
    spec = _point_spec(truck, _massless(Geometry(1.5, 4.0, 3.0)), stab)
    psi = math.radians(heading_deg)
    t1, t2, d3 = math.radians(90), 0.0, 0.0  # boom horizontal, jib in line: R = 7 m
    reach = 7.0
    out = max(abs(math.cos(psi)), abs(math.sin(psi))) * reach  # across the worst edge
    m = 800.0
    moments = stability.stability_moments(spec, stab, 1.0, np.array(t1), np.array(t2),
                                       np.array(d3), np.array(psi))
    assert np.min(moments.ratio(m * 9.81)) == pytest.approx(20000.0 / (m * (out - 2.0)),
                                                            rel=1e-9)
    payload = stability.stability_payload(moments, 1.25, 1.0, 9.81)
    assert payload == pytest.approx(20000.0 / (1.25 * (out - 2.0)), rel=1e-9)


def test_pressure_against_a_hand_computed_boom(truck):
    """Boom horizontal, jib in line, massless links, payload m at 7 m: the cylinder from 1 m
    below the pivot to 1 m out along the boom pushes with lever 1/√2 m, so the piston side
    sees m g 7 √2 / A_piston; with the boom accelerating at α the tip adds m 7² α."""
    cyl = Cylinder(base=(-1.0, 0.0), rod_end=(1.0, 0.0), bore=0.1, rod=0.05,
                   relief_pressure=300e5)
    geo = Geometry(1.5, 4.0, 3.0)
    spec = dataclasses.replace(_point_spec(truck, _massless(geo, cyl)), geometry=geo)
    m, g, area = 1200.0, 9.81, math.pi / 4 * 0.1**2
    t = np.arange(0.0, 0.2, 1e-3)
    q = np.zeros((len(t), 4))
    q[:, 1], q[:, 2] = math.pi / 2, 0.0
    u = utilisation_along(spec, t, q, m)
    assert u[0] == pytest.approx(m * g * 7.0 * math.sqrt(2) / area / 300e5, rel=1e-9)
    alpha = -0.5  # the boom lifting (θ1 shrinking), speeding up
    q[:, 1] = math.pi / 2 + 0.5 * alpha * t**2
    tau = effort_along(geo, spec.lift, t, q, m)
    mid = len(t) // 2
    static = -m * g * 7.0 * math.cos(q[mid, 1] - math.pi / 2)
    assert tau[0, mid] == pytest.approx(static + m * 7.0**2 * alpha, rel=1e-4)


def test_the_mass_points_hold_what_the_lift_model_holds(truck):
    """g Σ m ∂z/∂q over the point masses equals the lift model's gravity torque, and the
    load point's equals its per-kg arm, on the offset truck (every offset nonzero)."""
    spec = load_spec(ROOT / "booms" / "truck-loader-offset.yaml")
    rng = np.random.default_rng(3)
    t1, t2, d3 = rng.uniform(0.2, 1.7, 200), rng.uniform(0.1, 2.6, 200), rng.uniform(0, 1.6, 200)
    pts = mass_points(spec.geometry, spec.lift, t1, t2, d3)
    empty = dataclasses.replace(spec.lift, tool_mass=0.0)
    assert np.allclose(static_effort(pts, spec.lift.gravity, 0.0),
                       gravity_torque(spec.geometry, empty, t1, t2, d3), rtol=1e-12, atol=1e-9)
    # finite differences of the points' heights give their Jacobian rows
    h = 1e-6
    for j, name in enumerate(("t1", "t2", "d3")):
        args = [t1, t2, d3]
        args[j] = args[j] + h
        up = mass_points(spec.geometry, spec.lift, *args)
        for p0, p1 in zip(pts, up, strict=True):
            assert np.allclose((p1.z - p0.z) / h, p0.dz[j], atol=1e-5), (p0.name, name)
            assert np.allclose((p1.r - p0.r) / h, p0.dr[j], atol=1e-5), (p0.name, name)


# ------------------------------------------------------------------ the spec's section

@pytest.mark.parametrize(("edit", "path", "rule"), [
    (lambda r: r["load_chart"][0].update(sector_deg=[30, -30]),
     "requirements.load_chart[0].sector_deg", "from < to"),
    (lambda r: (r["load_chart"][0].pop("payload_kg"), r["load_chart"][0].update(moment_t_m=0.1)),
     "requirements.load_chart[0].moment_t_m", "less than the tool's moment"),
    (lambda r: r["load_chart"][0].update(moment_t_m=9.0),
     "requirements.load_chart[0].payload_kg", "exactly one of payload or moment"),
    (lambda r: r["stability"].update(supports_m=[[0, 0], [1, 1], [2, 2]]),
     "requirements.stability.supports_m", "not all on one line"),
    (lambda r: r.update(height_band_m=[3.0, 1.0]), "requirements.height_band_m", "low < high"),
    (lambda r: r.update(dynamic_factor=0.9), "requirements.dynamic_factor", "between 1 and 100"),
    (lambda r: r["stability"].update(margin="high"), "requirements.stability.margin",
     "must be a number"),
    (lambda r: r["structure"].update(boom={"section_modulus_cm3": -1,
                                           "yield_strength_mpa": 700}),
     "requirements.structure.boom.section_modulus_cm3", "greater than zero"),
    (lambda r: r.update(stability={"vehicle_mass_kg": 1000}),
     "requirements.stability.vehicle_com_m", "is required"),
])
def test_bad_requirements_name_the_field_and_the_rule(tmp_path, edit, path, rule):
    data = _mapping(TRUCK)
    edit(data["requirements"])
    with pytest.raises(SpecError) as info:
        _load(data, tmp_path)
    hits = [p for p in info.value.problems if p.path == path]
    assert hits and rule in hits[0].rule, [str(p) for p in info.value.problems]


def test_a_stroke_for_a_torque_curve_is_refused():
    data = _mapping(ROOT / "booms" / "harvester-long-reach.yaml")
    data.setdefault("requirements", {})["cylinders"] = {
        "jib": {"stroke_mm": 500, "closed_length_mm": 900}}
    with pytest.raises(SpecError) as info:
        spec_from_mapping(data, "harvester.yaml")
    assert any("a torque curve has no stroke" in p.rule for p in info.value.problems)


# ------------------------------------------------------------------ pressure-limited plant

def _held(truck, mass: float):
    from boomtool.core.spec import HangingLoad

    return dataclasses.replace(truck, hanging_load=HangingLoad(length=1.5, mass=mass))


def _push(spec, vertical: float):
    from boomtool.core.replay import JoystickTrace, replay_joystick

    trace = JoystickTrace("cylindrical", np.array([0.0, 2.0, 3.0]),
                          np.array([(0.0, vertical, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]))
    return replay_joystick(spec, trace, (6.0, 0.5), 0.4).run.series


def test_a_load_beyond_the_actuators_cannot_be_lifted_but_can_be_lowered(truck):
    """Issue 28: a joint whose load needs more than its actuator gives at relief cannot move
    against the load in the plant; the series flags it, and lowering still works."""
    from boomtool.core.simulate import SERIES_COLUMNS

    z, flag = SERIES_COLUMNS.index("z_m"), SERIES_COLUMNS.index("load_limited")
    capacity = rating.check_point(dataclasses.replace(truck, requirements=RequirementsSpec()),
                                  ChartPoint(reach=6.0, payload=0.0)).lifted
    heavy = _held(truck, 1.6 * capacity + truck.lift.tool_mass)  # ×1.6: beyond the ×1.15 rating
    up = _push(heavy, 1.0)
    assert up[:, flag].any()
    assert up[-1, z] - up[0, z] < 0.05, up[-1, z] - up[0, z]  # it does not lift
    light = _held(truck, 0.5 * capacity + truck.lift.tool_mass)
    lifted = _push(light, 1.0)
    assert not lifted[:, flag].any() and lifted[-1, z] - lifted[0, z] > 0.3
    down = _push(heavy, -1.0)
    assert down[-1, z] - down[0, z] < -0.3  # lowering with the load is not blocked


@pytest.mark.slow  # 40 pushes of 3 s with the load checked at every step (~25 s)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_the_plant_never_moves_a_joint_against_a_load_it_cannot_hold(truck, data):
    from boomtool.core.loads import LoadHolding
    from boomtool.core.simulate import SERIES_COLUMNS, SPEED_COLUMNS

    mass = data.draw(st.floats(500.0, 8000.0))
    spec = _held(truck, mass)
    holding = LoadHolding.of(spec)
    series = _push(spec, data.draw(st.sampled_from([1.0, -1.0, 0.5])))
    q = series[:, 2:6]
    v = series[:, SPEED_COLUMNS]
    for k in range(0, len(series), 7):
        blocked = holding.blocked(list(q[k]))
        assert all(b * s <= 0.0 for b, s in zip(blocked, v[k], strict=True)), (k, blocked, v[k])
    assert SERIES_COLUMNS[-1] == "load_limited"


def test_a_thin_boom_fails_structure_and_the_section_it_names_meets_it(truck):
    runs = simulate_runs(truck)
    st_ = truck.requirements.structure
    thin = dataclasses.replace(st_, sections={**st_.sections, "boom": dataclasses.replace(
        st_.sections["boom"], section_modulus=st_.sections["boom"].section_modulus / 3)})
    spec = dataclasses.replace(truck, requirements=dataclasses.replace(truck.requirements,
                                                                      structure=thin))
    g = _gates(spec, runs)["structure"]
    assert g.passed is False and "boom's root" in g.message, g
    need_cm3 = float(g.message.split("section modulus ≥ ")[1].split(" cm³")[0])
    fixed = dataclasses.replace(thin, sections={**thin.sections, "boom": dataclasses.replace(
        thin.sections["boom"], section_modulus=(need_cm3 + 1) * 1e-6)})
    spec = dataclasses.replace(spec, requirements=dataclasses.replace(spec.requirements,
                                                                     structure=fixed))
    assert _gates(spec, runs)["structure"].passed is True


def test_root_bending_against_a_hand_computed_boom(truck):
    """Massless links, boom horizontal, jib in line (tip at 7 m), the boom cylinder's rod end
    1 m out: the boom's root section there carries m g (7 − 1) with payload m; the jib's root
    (its joint, the rod end sits behind it) m g 3. Reported with or without section data."""
    cyl = Cylinder(base=(-1.0, 0.0), rod_end=(1.0, 0.0), bore=0.1, rod=0.05,
                   relief_pressure=300e5)
    jib = Cylinder(base=(-1.0, 0.3), rod_end=(-0.2, 0.1), bore=0.1, rod=0.05,
                   relief_pressure=300e5)
    geo = Geometry(1.5, 4.0, 3.0)
    lift = dataclasses.replace(_massless(geo, cyl), actuators={"boom": cyl, "jib": jib})
    spec = dataclasses.replace(_point_spec(truck, lift), geometry=geo)
    q = (np.array(math.pi / 2), np.array(0.0), np.array(0.0))
    m0, b = structure.root_moments(spec, "boom", 1.0, *q)
    assert float(m0) == pytest.approx(0.0, abs=1e-9) and float(b) == pytest.approx(9.81 * 6.0)
    m0, b = structure.root_moments(spec, "jib", 1.0, *q)
    assert float(b) == pytest.approx(9.81 * 3.0)
    check = rating.check_point(spec, ChartPoint(reach=7.0, payload=500.0))
    assert check.utilisation == {} and set(check.bending) == {"boom", "jib"}
    assert check.bending["boom"] > 0.0


def test_a_chart_point_out_of_reach_fails_rated_load_saying_so(truck):
    chart = (*truck.requirements.load_chart, ChartPoint(reach=15.0, payload=100.0))
    spec = dataclasses.replace(truck, requirements=dataclasses.replace(truck.requirements,
                                                                      load_chart=chart))
    gates = _gates(spec)
    g = gates["rated_load"]
    assert g.passed is False and "cannot reach 15 m" in g.message, g.message
    # the other gates judge the points the tip reaches, not the unreachable one as 0
    assert gates["stability"].passed is True and gates["structure"].passed is True


def test_a_band_taller_than_any_crane_is_judged_in_bounded_work(truck):
    """A 2 km height band (the reader's largest lengths) is sampled at MAX_HEIGHTS heights,
    not 8,000 (the work is bounded by the sample count), and the points are out of reach."""
    req = dataclasses.replace(truck.requirements, height_band=(-1000.0, 1000.0))
    spec = dataclasses.replace(truck, requirements=req)
    assert len(rating.heights(spec)) == rating.MAX_HEIGHTS
    g = _gates(spec)["rated_load"]
    assert g.passed is False and "cannot reach" in g.message


@pytest.mark.parametrize("name", ["truck-loader-offset", "harvester-long-reach"])
def test_the_plants_load_holding_is_the_lift_model(name):
    """LoadHolding's scalar efforts (every plant step) equal lift.gravity_torque plus the
    payload's arm, and its blocked directions the actuators' ranges, at random positions of a
    boom with every offset and of one with a torque curve."""
    from boomtool.core.lift import actuator_torque_range, tip_load_arm
    from boomtool.core.loads import LoadHolding

    spec = load_spec(ROOT / "booms" / f"{name}.yaml")
    holding = LoadHolding(spec, 1800.0)
    rng = np.random.default_rng(11)
    joints = [spec.joints[n] for n in ("slew", "boom", "jib", "extension")]
    for _ in range(300):
        q = [float(rng.uniform(j.lower, j.upper)) for j in joints]
        t1, t2, d3 = (np.array(v) for v in q[1:])
        ref = (gravity_torque(spec.geometry, spec.lift, t1, t2, d3)
               + 1800.0 * tip_load_arm(spec.geometry, spec.lift, t1, t2, d3))
        got = holding.efforts(q)
        assert np.allclose(got, ref, rtol=1e-12, atol=1e-6), (q, got, ref)
        want = [0, 0, 0, 0]
        for j, joint in enumerate(("boom", "jib")):
            pos, neg = actuator_torque_range(spec.lift.actuators[joint], np.array(q[j + 1]))
            want[j + 1] = 1 if ref[j] > pos else (-1 if ref[j] < -neg else 0)
        f = spec.lift.extension_force
        want[3] = 1 if ref[2] > f else (-1 if ref[2] < -f else 0)
        assert holding.blocked(q) == tuple(want), q
