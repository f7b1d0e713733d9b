"""The hanging load (core/sway.py): the pendulum's physics on tip paths with known answers, the
amplitude of a free swing, the spec field and its bad input, and the battery's residual sway."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boomtool.core.sway import GRAVITY, residual_sway, sway_amplitude, swing

from .conftest import BOOMS

LENGTH = 2.5  # m
OMEGA = math.sqrt(GRAVITY / LENGTH)
PERIOD = 2 * math.pi / OMEGA
DT = 1e-3


def _step_move(v: float, duration: float, tail: float = 2.0, lift: float = 0.0):
    """A tip that rests for 0.1 s, jumps to speed v along x for ``duration`` s and stops at
    once, rising at a constant acceleration ``lift`` [m/s²] throughout; sampled every DT."""
    t = np.arange(0.0, 0.1 + duration + tail, DT)
    x = v * np.clip(t - 0.1, 0.0, duration)
    z = 0.5 * lift * t**2
    return t, np.stack([x, np.zeros_like(t), z], axis=1)


@pytest.mark.parametrize("periods, expected", [(1.0, 0.0), (2.0, 0.0), (0.5, 2.0), (1.5, 2.0)])
def test_a_speed_step_leaves_the_sway_input_shaping_predicts(periods, expected):
    # start and stop each kick the load by v/ω; a move lasting whole periods cancels them
    v = 0.5
    t, tip = _step_move(v, periods * PERIOD)
    got = residual_sway(t, tip, LENGTH)
    assert got == pytest.approx(expected * v / OMEGA, abs=0.01 * v / OMEGA)


def test_a_constant_acceleration_trails_the_load_by_a_l_over_g():
    a = 0.4
    t = np.arange(0.0, 6 * PERIOD, DT)
    tip = np.stack([0.5 * a * t**2, np.zeros_like(t), np.zeros_like(t)], axis=1)
    u, _ = swing(t, tip, LENGTH)
    trail = -a * LENGTH / GRAVITY
    # from rest it swings between 0 and twice the trailing offset, about the offset
    assert u[:, 0].min() == pytest.approx(2 * trail, rel=0.01)
    assert u[:, 0].max() == pytest.approx(0.0, abs=0.01 * abs(trail))
    assert np.mean(u[:, 0]) == pytest.approx(trail, rel=0.02)
    assert np.all(u[:, 1] == 0.0)


def test_a_tip_accelerating_upwards_shortens_the_period():
    # rising at 2 m/s², the pendulum's period is 2π√(L/(g+2)): a move of that length cancels,
    # one of the still tip's period does not
    lift = 2.0
    stiff = 2 * math.pi * math.sqrt(LENGTH / (GRAVITY + lift))
    v = 0.5
    assert residual_sway(*_step_move(v, stiff, lift=lift), LENGTH) < 0.01 * v / OMEGA
    assert residual_sway(*_step_move(v, PERIOD, lift=lift), LENGTH) > 0.1 * v / OMEGA


def test_a_still_tip_leaves_the_load_still():
    t = np.arange(0.0, 3.0, DT)
    tip = np.tile([4.0, -1.0, 2.0], (len(t), 1))
    assert residual_sway(t, tip, LENGTH) == 0.0
    assert residual_sway(t[:2], tip[:2], LENGTH) == 0.0


@settings(max_examples=40, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(-2.0, 2.0), st.floats(-2.0, 2.0),
       st.floats(0.0, 20.0))
def test_the_amplitude_of_a_free_swing_is_constant_and_bounds_it(ux, uy, vx, vy, at):
    u0, v0 = np.array([ux, uy]), np.array([vx, vy])
    amp = sway_amplitude(u0, v0, LENGTH)
    # the free swing at time ``at``: u = u0 cos ωt + u̇0/ω sin ωt
    c, s = math.cos(OMEGA * at), math.sin(OMEGA * at)
    u, v = u0 * c + v0 / OMEGA * s, -u0 * OMEGA * s + v0 * c
    assert sway_amplitude(u, v, LENGTH) == pytest.approx(amp, rel=1e-9, abs=1e-12)
    assert np.linalg.norm(u) <= amp * (1 + 1e-9) + 1e-12


def test_the_amplitude_of_a_planar_swing_is_its_largest_offset():
    assert sway_amplitude(np.array([0.3, 0.0]), np.zeros(2), LENGTH) == pytest.approx(0.3)
    assert sway_amplitude(np.zeros(2), np.array([0.0, 0.3 * OMEGA]), LENGTH) == \
        pytest.approx(0.3)
    # an ellipse 0.3 × 0.1: its semi-major axis
    assert sway_amplitude(np.array([0.3, 0.0]), np.array([0.0, 0.1 * OMEGA]), LENGTH) == \
        pytest.approx(0.3)


# ---------------------------------------------------------------- the spec and the battery


def _yaml_with_load(tmp_path, load: str):
    text = (BOOMS / "truck-loader.yaml").read_text() + f"hanging_load:\n{load}"
    for urdf in BOOMS.glob("truck-loader*.urdf"):  # the spec takes its geometry from one
        (tmp_path / urdf.name).write_text(urdf.read_text())
    path = tmp_path / "swinging.yaml"
    path.write_text(text)
    return path


def test_a_spec_reads_and_writes_its_hanging_load(tmp_path):
    from boomtool.adapters.io.loader import load_spec
    from boomtool.adapters.io.mapping import spec_from_mapping, spec_to_mapping

    spec = load_spec(_yaml_with_load(tmp_path, "  length_mm: 3200\n  mass_kg: 450\n"))
    assert spec.hanging_load.length == pytest.approx(3.2)
    assert spec.hanging_load.mass == pytest.approx(450.0)
    again = spec_from_mapping(spec_to_mapping(spec), "round trip")
    assert again.hanging_load == spec.hanging_load
    assert load_spec(BOOMS / "truck-loader.yaml").hanging_load is None


@pytest.mark.parametrize("load, field, rule", [
    ("  length_m: -1\n  mass_kg: 450\n", "hanging_load.length_m", "greater than zero"),
    ("  length_m: .nan\n  mass_kg: 450\n", "hanging_load.length_m", "finite"),
    ("  length_m: 2\n  mass_kg: -5\n", "hanging_load.mass_kg", "not be negative"),
    ("  mass_kg: 450\n", "hanging_load.length_m", "required"),
])
def test_a_bad_hanging_load_is_refused_by_name(tmp_path, load, field, rule):
    from click.testing import CliRunner

    from boomtool.app.cli import cli

    path = _yaml_with_load(tmp_path, load)
    result = CliRunner().invoke(cli, ["validate", str(path)])
    assert result.exit_code == 1, result.output  # bad file: exit 1
    assert field in result.output and rule in result.output and str(path) in result.output
    assert "Traceback" not in result.output


def test_the_battery_measures_the_sway_left_after_a_release():
    from boomtool.adapters.io.loader import load_spec
    from boomtool.core.scenarios import battery, plant_variants, run_battery
    from boomtool.core.spec import HangingLoad

    truck = load_spec(BOOMS / "truck-loader.yaml")
    scenarios = [s for s in battery(truck) if s.name in ("release-radial-mid", "creep-radial")]
    plants = plant_variants(truck)[:1]
    assert all(m.residual_sway_m is None
               for m in run_battery(truck, scenarios=tuple(scenarios), plants=plants).measures)
    swinging = dataclasses.replace(truck, hanging_load=HangingLoad(3.0, 500.0))
    release, creep = run_battery(swinging, scenarios=tuple(scenarios), plants=plants).measures
    # a release from scenario speed swings the load by up to twice v/ω; a creep barely
    v_over_w = scenarios[0].speed / math.sqrt(GRAVITY / 3.0)
    assert 0.05 * v_over_w < release.residual_sway_m <= 2.0 * v_over_w * 1.05
    assert creep.residual_sway_m < 0.1 * release.residual_sway_m
