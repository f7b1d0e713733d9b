"""Real crane offsets in the maths: FK(IK(x)) = x, Jacobians against finite differences, the
general P law (J·P = I, third row (f, g)), and the exact saturation's properties on random
offset geometries; with all offsets 0 the paper's closed forms come back."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boomtool.core.control import (
    Controller,
    _planar_law_offsets,
    cartesian_to_cylindrical,
    control_step,
    planar_law,
    speed_box,
)
from boomtool.core.kinematics import (
    elbow_angle,
    forward_3d,
    forward_planar,
    inverse_planar,
    jacobian_3d,
    jacobian_planar,
    jacobian_rows_scalar,
    jib_point_height_gradient,
    joint_points,
    planar_from_world,
    tip_scalar,
)
from boomtool.core.schedule import make_schedule
from boomtool.core.spec import GEOMETRY_OFFSETS, Geometry
from tests.conftest import BOOMS
from tests.test_control import _linprog_optimum
from tests.test_kinematics import _fd_jacobian

TOL = 1e-9

geometries = st.builds(
    Geometry,
    column_height=st.floats(0.5, 2.5), boom_length=st.floats(2.0, 5.0),
    jib_length=st.floats(2.0, 4.0), pivot_offset=st.floats(-0.5, 0.5),
    lateral_offset=st.floats(-0.5, 0.5), jib_joint_offset=st.floats(-0.4, 0.4),
    extension_offset=st.floats(-0.3, 0.3), tool_along=st.floats(-0.3, 0.5),
    tool_normal=st.floats(-0.5, 0.5))
angles = st.floats(math.radians(8), math.radians(123))
jib_angles = st.floats(math.radians(5), math.radians(175))
extensions = st.floats(0.0, 1.4)
speeds = st.floats(-3.0, 3.0)


def _elbow(geo: Geometry, t2: float, d3: float) -> float:
    """The effective elbow ψ2 = θ2 + β1 − β2 (docs/control.md)."""
    along = geo.jib_length + d3 + geo.tool_along
    return (t2 + math.atan2(geo.jib_joint_offset, geo.boom_length)
            - math.atan2(geo.extension_offset + geo.tool_normal, along))


# ---------------------------------------------------------------- kinematics

def test_hand_pose_with_offsets():
    # boom horizontal (θ1 = 90°), jib straight down (θ2 = 90°): n(90°) = (0, 1), n(180°) = (1, 0)
    geo = Geometry(1.6, 3.7, 3.24, pivot_offset=0.3, jib_joint_offset=0.2,
                   extension_offset=0.15, tool_along=0.1, tool_normal=-0.05)
    r, z = forward_planar(geo, math.pi / 2, math.pi / 2, 0.5)
    assert r == pytest.approx(0.3 + 3.7 + 0.15 - 0.05, abs=1e-12)
    assert z == pytest.approx(1.6 + 0.2 - (3.24 + 0.5 + 0.1), abs=1e-12)
    pts = joint_points(geo, math.pi / 2, math.pi / 2, 0.5)
    assert pts["jib_joint"] == pytest.approx((4.0, 1.8))
    assert pts["extension_end"] == pytest.approx((4.15, 1.8 - 3.74))
    assert pts["tip"] == pytest.approx((r, z))


@settings(max_examples=300, deadline=None)
@given(geo=geometries, t1=angles, t2=jib_angles, d3=extensions)
def test_fk_ik_roundtrip_offsets(geo, t1, t2, d3):
    elbow = _elbow(geo, t2, d3)
    assert float(elbow_angle(geo, t2, d3)) == pytest.approx(elbow, abs=1e-12)
    if not 0.02 < elbow < math.pi - 0.02:  # the knuckle-up branch, away from its ends
        return
    r, z = forward_planar(geo, t1, t2, d3)
    sol = inverse_planar(geo, r, z, d3)
    assert bool(sol.reachable)
    r2, z2 = forward_planar(geo, sol.theta_boom, sol.theta_jib, d3)
    assert abs(r2 - r) < 1e-9 and abs(z2 - z) < 1e-9
    assert math.remainder(float(sol.theta_boom) - t1, 2 * math.pi) == pytest.approx(0, abs=1e-6)
    assert float(sol.theta_jib) == pytest.approx(t2, abs=1e-6)


@settings(max_examples=200, deadline=None)
@given(geo=geometries, t0=st.floats(-3, 3), t1=st.floats(-3, 3), t2=st.floats(-3, 3),
       d3=st.floats(0, 3))
def test_jacobians_finite_differences_offsets(geo, t0, t1, t2, d3):
    num = _fd_jacobian(lambda q: forward_planar(geo, q[0], q[1], q[2]), [t1, t2, d3])
    np.testing.assert_allclose(jacobian_planar(geo, t1, t2, d3), num, atol=1e-6)
    np.testing.assert_allclose(jacobian_rows_scalar(geo, t1, t2, d3), num, atol=1e-6)
    num3 = _fd_jacobian(lambda q: forward_3d(geo, q[0], q[1], q[2], q[3]), [t0, t1, t2, d3])
    np.testing.assert_allclose(jacobian_3d(geo, t0, t1, t2, d3), num3, atol=1e-6)
    assert tip_scalar(geo, t1, t2, d3) == pytest.approx(forward_planar(geo, t1, t2, d3),
                                                         abs=1e-12)
    # a point on the jib: ∂z/∂θ by finite differences of its height
    along, normal = 1.3, geo.extension_offset

    def height(q):
        t12 = q[0] + q[1]
        return (geo.column_height + geo.boom_length * math.cos(q[0])
                + geo.jib_joint_offset * math.sin(q[0]) + along * math.cos(t12)
                + normal * math.sin(t12))

    dz = _fd_jacobian(height, [t1, t2])
    np.testing.assert_allclose(jib_point_height_gradient(geo, t1, t1 + t2, along, normal), dz,
                               atol=1e-6)


@settings(max_examples=200, deadline=None)
@given(geo=geometries, t0=st.floats(-3, 3), t1=angles, t2=jib_angles, d3=extensions)
def test_slew_inverse_offsets(geo, t0, t1, t2, d3):
    xyz = forward_3d(geo, t0, t1, t2, d3)
    r, _ = forward_planar(geo, t1, t2, d3)
    if r <= 0.05:
        return
    r2, t02 = planar_from_world(geo, xyz[0], xyz[1])
    assert float(r2) == pytest.approx(float(r), abs=1e-9)
    assert math.remainder(float(t02) - t0, 2 * math.pi) == pytest.approx(0, abs=1e-9)
    assert math.hypot(xyz[0], xyz[1]) == pytest.approx(math.hypot(r, geo.lateral_offset))


@settings(max_examples=200, deadline=None)
@given(t1=st.floats(-3, 3), t2=st.floats(-3, 3), d3=st.floats(0, 3))
def test_zero_offsets_give_the_paper_formulas_bit_for_bit(t1, t2, d3):
    geo = Geometry(1.6, 3.7, 3.24)
    reach = 3.24 + d3
    r = 3.7 * math.sin(t1) + reach * math.sin(t1 + t2)
    z = 1.6 + 3.7 * math.cos(t1) + reach * math.cos(t1 + t2)
    assert tip_scalar(geo, t1, t2, d3) == (r, z)
    s1, c1, s12, c12 = math.sin(t1), math.cos(t1), math.sin(t1 + t2), math.cos(t1 + t2)
    assert jacobian_rows_scalar(geo, t1, t2, d3) == (
        (3.7 * c1 + reach * c12, reach * c12, s12), (-3.7 * s1 - reach * s12, -reach * s12, c12))


# ---------------------------------------------------------------- the control law

@pytest.fixture(scope="module")
def ctrl_paper(paper_spec) -> Controller:
    return Controller.from_spec(paper_spec, make_schedule(paper_spec.schedule), "exact")


def _with_geometry(ctrl: Controller, geo: Geometry) -> Controller:
    return dataclasses.replace(
        ctrl, column_height=geo.column_height, boom_length=geo.boom_length,
        jib_length=geo.jib_length, offsets=tuple(getattr(geo, k) for k in GEOMETRY_OFFSETS))


@settings(max_examples=300, deadline=None)
@given(geo=geometries, t1=angles, t2=jib_angles, d3=extensions, f=st.floats(-2, 2),
       g=st.floats(-2, 2))
def test_general_p_law(ctrl_paper, geo, t1, t2, d3, f, g):
    ctrl = _with_geometry(ctrl_paper, geo)
    q = (0.0, t1, t2, d3)
    col_r, n, n3, singular = planar_law(ctrl, q, 1.0, 0.0, f, g)
    col_z, _, _, _ = planar_law(ctrl, q, 0.0, 1.0, f, g)
    P = np.array([col_r, col_z]).T
    J = jacobian_planar(geo, t1, t2, d3)
    assert singular == (abs(math.sin(_elbow(geo, t2, d3))) < math.sin(math.radians(0.5)))
    np.testing.assert_allclose(P[2], [f, g], atol=1e-12)
    assert math.isclose(np.linalg.norm(n), 1.0) and n3 == n[2]
    if not singular:  # (in the singular band det J₁₂ is clamped, as without offsets)
        np.testing.assert_allclose(J @ P, np.eye(2), atol=1e-9)
        np.testing.assert_allclose(J @ np.array(n), [0.0, 0.0], atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(t1=angles, t2=jib_angles, d3=extensions, f=st.floats(-2, 2), g=st.floats(-2, 2),
       rd=speeds, zd=speeds)
def test_general_law_is_the_closed_form_without_offsets(ctrl_paper, t1, t2, d3, f, g, rd, zd):
    q = (0.0, t1, t2, d3)
    closed = planar_law(ctrl_paper, q, rd, zd, f, g)
    general = _planar_law_offsets(ctrl_paper, q, rd, zd, f, g)
    assert closed[3] == general[3]
    np.testing.assert_allclose(general[0], closed[0], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(general[1], closed[1], rtol=1e-9, atol=1e-12)


@settings(max_examples=300, deadline=None)
@given(geo=geometries, t1=angles, t2=jib_angles, d3=extensions, rd=speeds, zd=speeds,
       asym=st.booleans())
def test_exact_saturation_on_offset_geometries(ctrl_paper, geo, t1, t2, d3, rd, zd, asym):
    ctrl = _with_geometry(ctrl_paper, geo)
    if asym:
        ctrl = dataclasses.replace(ctrl, speed_pos=(ctrl.speed_pos[0], 0.88, 1.23, 0.42),
                                   speed_neg=(ctrl.speed_neg[0], 0.63, 0.88, 0.3))
    q = (0.0, t1, t2, d3)
    res = control_step(ctrl, q, rd, zd)
    assert 0.0 <= res.scale <= 1.0
    boxes = [speed_box(ctrl, q, i) for i in range(4)]
    for v, (lo, hi) in zip(res.joint_speed, boxes, strict=True):  # limits
        assert lo - TOL <= v <= hi + TOL
    if res.singular:
        return
    tip = jacobian_planar(geo, t1, t2, d3) @ np.array(res.joint_speed[1:])  # direction
    np.testing.assert_allclose(tip, res.scale * np.array([rd, zd]), atol=1e-8)
    r, z = tip_scalar(geo, t1, t2, d3)
    _, f, g = ctrl.schedule.evaluate_scalar(r, z)
    p, n, _, _ = planar_law(ctrl, q, rd, zd, f, g)
    lo, hi = [b[0] for b in boxes[1:]], [b[1] for b in boxes[1:]]
    assert res.scale == pytest.approx(_linprog_optimum(p, n, lo, hi)[0], abs=1e-7)  # optimal


@settings(max_examples=300, deadline=None)
@given(geo=geometries, t0=st.floats(-3, 3), t1=angles, t2=jib_angles, d3=extensions,
       vx=speeds, vy=speeds, vz=speeds)
def test_cartesian_mode_with_lateral_offset(ctrl_paper, geo, t0, t1, t2, d3, vx, vy, vz):
    ctrl = _with_geometry(ctrl_paper, geo)
    r, _ = tip_scalar(geo, t1, t2, d3)
    if r < 0.3:
        return
    q = (t0, t1, t2, d3)
    r_dot, slew_rate = cartesian_to_cylindrical(t0, r, vx, vy, lateral=geo.lateral_offset)
    res = control_step(ctrl, q, r_dot, vz, slew_rate, couple_slew=True)
    lo, hi = speed_box(ctrl, q, 0)
    assert lo - TOL <= res.joint_speed[0] <= hi + TOL
    if not res.singular:
        tip = jacobian_3d(geo, t0, t1, t2, d3) @ np.array(res.joint_speed)
        np.testing.assert_allclose(tip, res.scale * np.array([vx, vy, vz]), atol=1e-7)


# ---------------------------------------------------------------- the export

def test_offset_boom_c_has_offsets_and_zero_offset_c_does_not(paper_spec):
    from boomtool.adapters.export.c_code import build_c_package
    from boomtool.adapters.export.options import ExportOptions
    from boomtool.adapters.io.loader import load_spec

    spec = load_spec(BOOMS / "truck-loader-offset.yaml")
    assert spec.geometry.has_offsets
    sampled = ExportOptions(node_values="sampled")  # the code, not the tables' LP, is tested
    source = "\n".join(build_c_package(spec, sampled).files.values())
    for key in ("pivot_offset", "jib_joint_offset", "tip_normal", "tool_along", "lateral_offset"):
        assert f"_{key} = " in source
    assert "sin_elbow" in source
    paper = "\n".join(build_c_package(paper_spec, sampled).files.values())
    assert "pivot_offset" not in paper and "sin_elbow" not in paper


def test_refuse_offsets_names_the_field(paper_spec):
    from boomtool.adapters.export.c_code import refuse_offsets
    from boomtool.core.errors import ExportError

    refuse_offsets(paper_spec, "int16 control step")  # no offsets: nothing to refuse
    spec = dataclasses.replace(paper_spec, geometry=dataclasses.replace(
        paper_spec.geometry, extension_offset=0.15))
    with pytest.raises(ExportError, match=r"geometry\.extension_offset_m = 0\.15 m.*int16"):
        refuse_offsets(spec, "int16 control step")
