"""The URDF adapter: reading, writing, round trips, kinematics against chained URDF transforms,
and one test per rule with the message it gives."""

from __future__ import annotations

import dataclasses
import math
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from boomtool.adapters.io.loader import load_spec
from boomtool.adapters.io.urdf import (
    AXIS_TOL,
    CONTINUOUS_LIMIT,
    ROUNDING,
    is_unlimited,
    load_urdf_spec,
    read_urdf,
    spec_to_urdf,
)
from boomtool.core.errors import SpecError
from boomtool.core.kinematics import forward_3d
from boomtool.core.spec import BoomSpec, Geometry, JointSpec, Metadata

from .conftest import BOOMS
from .spec_compare import assert_specs_close

TRUCK_URDF = BOOMS / "truck-loader.urdf"
TRUCK_YAML = BOOMS / "truck-loader.yaml"
TOL = 1e-9


# ----------------------------------------------------------------------------- helpers

def write(tmp: Path, text: str, name: str = "boom.urdf") -> Path:
    path = tmp / name
    path.write_text(text, encoding="utf-8")
    return path


def problems_of(path: Path) -> list[str]:
    with pytest.raises(SpecError) as info:
        read_urdf(path)
    return [str(p).replace(str(path), path.name) for p in info.value.problems]


def one_problem(path: Path) -> str:
    lines = problems_of(path)
    assert len(lines) == 1, lines
    return lines[0]


def base_chain() -> list[dict]:
    """A valid truck-loader-like chain, ROS style: x along each link, boom zero horizontal."""
    return [
        {"name": "slew", "type": "revolute", "xyz": "0 0 0", "axis": "0 0 1",
         "limit": {"lower": "-3.4", "upper": "3.4", "velocity": "0.5"}},
        {"name": "boom_joint", "type": "revolute", "xyz": "0 0 1.9", "axis": "0 1 0",
         "limit": {"lower": "-1.39", "upper": "0.17", "velocity": "0.3"}},
        {"name": "jib_joint", "type": "revolute", "xyz": "3.9 0 0", "axis": "0 1 0",
         "limit": {"lower": "0.05", "upper": "3.05", "velocity": "0.3"}},
        {"name": "extension_joint", "type": "prismatic", "xyz": "3 0 0", "axis": "1 0 0",
         "limit": {"lower": "0", "upper": "1.6", "velocity": "0.35"}},
        {"name": "tip_joint", "type": "fixed", "xyz": "0 0 0"},
    ]


def chain_urdf(joints: list[dict], extra: str = "", name: str = "test-boom") -> str:
    """A straight chain link0 -> link1 -> ... with the given joints (keys as in base_chain)."""
    lines = [f'<robot name="{name}">']
    lines += [f'  <link name="link{i}"/>' for i in range(len(joints) + 1)]
    for i, joint in enumerate(joints):
        lines.append(f'  <joint name="{joint["name"]}" type="{joint["type"]}">')
        lines.append(f'    <parent link="link{i}"/><child link="link{i + 1}"/>')
        lines.append(f'    <origin xyz="{joint["xyz"]}" rpy="{joint.get("rpy", "0 0 0")}"/>')
        if "axis" in joint:
            lines.append(f'    <axis xyz="{joint["axis"]}"/>')
        if joint.get("limit") is not None:
            attrs = " ".join(f'{k}="{v}"' for k, v in joint["limit"].items() if v is not None)
            lines.append(f"    <limit {attrs}/>")
        lines.append("  </joint>")
    lines.append(extra)
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def rpy_matrix(rpy: list[float]) -> np.ndarray:
    """URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll), written out by hand."""
    roll, pitch, yaw = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    k = axis / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def homogeneous(rotation: np.ndarray, translation) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


def floats(text: str | None, default: str) -> list[float]:
    return [float(x) for x in (text if text is not None else default).split()]


def urdf_chain(text: str | ET.Element) -> list[ET.Element]:
    """The joints of a URDF from its root link to its leaf, in order (stdlib parser)."""
    root = ET.fromstring(text) if isinstance(text, str) else text
    joints = root.findall("joint")
    by_parent = {j.find("parent").get("link"): j for j in joints}
    children = {j.find("child").get("link") for j in joints}
    link = next(lk.get("name") for lk in root.findall("link") if lk.get("name") not in children)
    chain = []
    while link in by_parent:
        chain.append(by_parent[link])
        link = by_parent[link].find("child").get("link")
    return chain


def urdf_tip(text: str, values: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """Independent forward kinematics: chain 4x4 transforms origin @ motion(q) from the root.

    values: one per movable joint in chain order (URDF convention). Returns (tip, slew joint
    position), both in the root frame [m]. Axes are normalised (boomtool's convention).
    """
    pose = np.eye(4)
    movable = iter(values)
    slew_point = None
    for joint in urdf_chain(text):
        origin = joint.find("origin")
        xyz = floats(None if origin is None else origin.get("xyz"), "0 0 0")
        rpy = floats(None if origin is None else origin.get("rpy"), "0 0 0")
        pose = pose @ homogeneous(rpy_matrix(rpy), xyz)
        kind = joint.get("type")
        if kind == "fixed":
            continue
        if slew_point is None:
            slew_point = pose[:3, 3].copy()
        axis_el = joint.find("axis")
        axis = np.array(floats(None if axis_el is None else axis_el.get("xyz"), "1 0 0"))
        q = next(movable)
        if kind in ("revolute", "continuous"):
            pose = pose @ homogeneous(rodrigues(axis, q), [0, 0, 0])
        else:
            pose = pose @ homogeneous(np.eye(3), q * axis / np.linalg.norm(axis))
    return pose[:3, 3], slew_point


def mirror_axes(text: str, names: tuple[str, ...]) -> str:
    """The URDF with the named joints' axes reversed and their limits negated and swapped: the
    same machine, each of these joints read the other way round (ElementTree; comments go)."""
    root = ET.fromstring(text)
    for joint in root.findall("joint"):
        if joint.get("name") not in names:
            continue
        axis = joint.find("axis")
        axis.set("xyz", " ".join(repr(-x + 0.0) for x in floats(axis.get("xyz"), "1 0 0")))
        limit = joint.find("limit")
        if limit.get("lower") is not None:
            lower, upper = float(limit.get("lower")), float(limit.get("upper"))
            limit.set("lower", repr(-upper + 0.0))
            limit.set("upper", repr(-lower + 0.0))
    return ET.tostring(root, encoding="unicode")


def reread(text: str) -> BoomSpec:
    with tempfile.TemporaryDirectory() as folder:
        return load_urdf_spec(write(Path(folder), text))


def generic_frames(text: str, seed: int) -> str:
    """The same boom written with arbitrary link frames, unnormalised axes, the crane moved off
    the root origin and an extra fixed joint before the extension: a URDF boomtool never writes.

    A link frame rotated by G turns a joint's origin O (parent P, child C) into
    G_P⁻¹ · O · G_C and its axis a into G_Cᵀ a; the root link keeps its frame.
    """
    rng = np.random.default_rng(seed)
    root = ET.fromstring(text)
    chain = urdf_chain(root)
    frames = {chain[0].find("parent").get("link"): np.eye(3)}
    for joint in chain:
        frames[joint.find("child").get("link")] = Rotation.random(random_state=rng).as_matrix()
    for joint in chain:
        parent, child = joint.find("parent").get("link"), joint.find("child").get("link")
        origin = joint.find("origin")
        matrix = homogeneous(rpy_matrix(floats(origin.get("rpy"), "0 0 0")),
                             floats(origin.get("xyz"), "0 0 0"))
        if joint is chain[0]:
            matrix[:3, 3] += rng.uniform(-2, 2, 3)  # the whole crane off the root origin
        new = homogeneous(frames[parent].T, [0, 0, 0]) @ matrix \
            @ homogeneous(frames[child], [0, 0, 0])
        if joint.get("type") == "prismatic":
            # split the origin with an extra fixed joint: parent -> mid (A), mid -> child (A⁻¹ O')
            mid = f"{parent}_mid"
            split = homogeneous(Rotation.random(random_state=rng).as_matrix(),
                                rng.uniform(-1, 1, 3))
            ET.SubElement(root, "link", name=mid)
            fixed = ET.SubElement(root, "joint", name=f"{mid}_fixed", type="fixed")
            ET.SubElement(fixed, "parent", link=parent)
            ET.SubElement(fixed, "child", link=mid)
            set_origin(ET.SubElement(fixed, "origin"), split)
            joint.find("parent").set("link", mid)
            new = np.linalg.inv(split) @ new
        set_origin(origin, new)
        axis = joint.find("axis")
        if axis is not None:
            vector = frames[child].T @ np.array(floats(axis.get("xyz"), "1 0 0"))
            axis.set("xyz", " ".join(repr(float(x)) for x in vector * rng.uniform(0.5, 2.0)))
    return ET.tostring(root, encoding="unicode")


def set_origin(element: ET.Element, matrix: np.ndarray) -> None:
    rpy = Rotation.from_matrix(matrix[:3, :3]).as_euler("xyz")  # extrinsic: Rz·Ry·Rx
    element.set("xyz", " ".join(repr(float(x)) for x in matrix[:3, 3]))
    element.set("rpy", " ".join(repr(float(x)) for x in rpy))


# ----------------------------------------------------------------------------- strategies

@st.composite
def joint_specs(draw, name: str, kind: str, lo: float, hi: float, span: tuple[float, float],
                offset: tuple[float, float]) -> JointSpec:
    lower = draw(st.floats(lo, hi - span[0]))
    upper = draw(st.floats(lower + span[0], min(hi, lower + span[1])))
    speed = draw(st.floats(0.01, 2.0))
    zero = draw(st.floats(*offset))
    sign = draw(st.sampled_from([1, -1]))
    return JointSpec(name=name, kind=kind, lower=lower, upper=upper, speed_pos=speed,
                     speed_neg=speed, zero_offset=zero, reading_sign=sign)


@st.composite
def boom_specs(draw) -> BoomSpec:
    """Valid specs with symmetric speeds (what a URDF can hold), angle zero offsets in (-π, π),
    either reading sign and the geometry offsets a URDF expresses (all but jib_joint_offset and
    tool_along)."""
    angle_offset = (-3.1, 3.1)

    def offset(high: float) -> float:
        # 0 or at least 2 µm: the reader reads lengths below ROUNDING (1 µm) as 0, so a value
        # of exactly 1 µm sits on that edge (composed transforms read it as 0.99999...e-6)
        value = draw(st.one_of(st.just(0.0), st.floats(-high, high)))
        return 0.0 if abs(value) < 2 * ROUNDING else value

    column = draw(st.floats(0.0, 3.0))
    geometry = Geometry(column_height=0.0 if column < 2 * ROUNDING else column,  # as offset()
                        boom_length=draw(st.floats(0.5, 8.0)),
                        jib_length=draw(st.floats(0.5, 6.0)),
                        pivot_offset=offset(0.8), lateral_offset=offset(0.5),
                        extension_offset=offset(0.4), tool_normal=offset(0.4))
    joints = {
        "slew": draw(joint_specs("slew", "revolute", -4.0, 4.0, (0.1, 8.0), angle_offset)),
        "boom": draw(joint_specs("boom", "revolute", -math.pi, math.pi, (0.1, 3.0),
                                 angle_offset)),
        "jib": draw(joint_specs("jib", "revolute", 0.0, math.pi, (0.1, 3.0), angle_offset)),
        "extension": draw(joint_specs("extension", "prismatic",
                                      -0.9 * geometry.jib_length, 3.0, (0.05, 3.0),
                                      (-2.0, 2.0))),
    }
    return BoomSpec(metadata=Metadata(name=draw(st.sampled_from(["b", "crane 2", "x<&>---y-"]))),
                    geometry=geometry, joints=joints)


def configurations(spec: BoomSpec, seed: int, n: int = 8) -> list[list[float]]:
    """Random joint values within the limits, in the URDF convention
    ((paper - zero offset) × reading sign)."""
    rng = np.random.default_rng(seed)
    return [[(rng.uniform(j.lower, j.upper) - j.zero_offset) * j.reading_sign
             for j in spec.joints.values()] for _ in range(n)]


def to_paper(spec: BoomSpec, values: list[float]) -> list[float]:
    """URDF joint values (chain order) in boomtool's convention: sign × value + zero offset."""
    joints = [spec.joints[name] for name in ("slew", "boom", "jib", "extension")]
    return [j.reading_sign * q + j.zero_offset for q, j in zip(values, joints, strict=True)]


def model_tip(geo: Geometry, slew: float, boom: float, jib: float, d3: float) -> np.ndarray:
    """The tip (x, y, z) [m] by spec.Geometry's conventions, written out independently of
    boomtool.core.kinematics: link directions φ from the vertical, u = (sin φ, cos φ) and
    n = (−cos φ, sin φ) in the arm's (r, z) plane, the plane lateral_offset beside the slew
    axis toward e_t = (−sin θ0, cos θ0)."""
    def u(phi):
        return np.array([math.sin(phi), math.cos(phi)])

    def n(phi):
        return np.array([-math.cos(phi), math.sin(phi)])

    pivot = np.array([geo.pivot_offset, geo.column_height])
    knee = pivot + geo.boom_length * u(boom) + geo.jib_joint_offset * n(boom)
    tip = knee + (geo.jib_length + d3 + geo.tool_along) * u(boom + jib) \
        + (geo.extension_offset + geo.tool_normal) * n(boom + jib)
    r, z = tip
    return np.array([r * math.cos(slew) - geo.lateral_offset * math.sin(slew),
                     r * math.sin(slew) + geo.lateral_offset * math.cos(slew), z])


def assert_tip_matches(text: str, spec: BoomSpec, seed: int) -> None:
    """The tip from chained URDF transforms equals the model's tip for the spec (paper
    convention); on a geometry without offsets also boomtool's forward_3d."""
    for values in configurations(spec, seed):
        tip, slew_point = urdf_tip(text, values)
        paper = to_paper(spec, values)
        expected = model_tip(spec.geometry, *paper)
        np.testing.assert_allclose(tip - slew_point, expected, atol=TOL, rtol=0)
        if not spec.geometry.has_offsets:
            np.testing.assert_allclose(forward_3d(spec.geometry, *paper), expected, atol=1e-12)


# ----------------------------------------------------------------------------- reading

def test_truck_loader_urdf():
    boom = read_urdf(TRUCK_URDF)
    assert boom.name == "truck-loader"
    assert boom.geometry == Geometry(column_height=1.9, boom_length=3.9, jib_length=3.0)
    deg = {name: (math.degrees(j.lower), math.degrees(j.upper)) for name, j in boom.joints.items()}
    assert deg["slew"] == pytest.approx((-200, 200))
    assert deg["boom"] == pytest.approx((10, 100))  # URDF: -80..+10 deg from horizontal
    assert deg["jib"] == pytest.approx((3, 175))
    ext = boom.joints["extension"]
    assert (ext.lower, ext.upper, ext.speed_pos, ext.speed_neg) == (0.0, 1.6, 0.35, 0.35)
    assert boom.joints["boom"].zero_offset == pytest.approx(math.pi / 2, abs=1e-15)
    for name in ("slew", "jib", "extension"):
        assert boom.joints[name].zero_offset == 0.0
    assert boom.joints["boom"].speed_pos == boom.joints["boom"].speed_neg == 0.28
    assert [j.kind for j in boom.joints.values()] == ["revolute"] * 3 + ["prismatic"]


def test_truck_loader_kinematics_by_transforms():
    text = TRUCK_URDF.read_text()
    assert_tip_matches(text, load_urdf_spec(TRUCK_URDF), seed=1)
    # boom horizontal, jib in line, extension out: tip at r = 3.9 + 3.0 + 1.6, z = 1.9
    tip, _ = urdf_tip(text, [0.0, 0.0, 0.0, 1.6])
    np.testing.assert_allclose(tip, [8.5, 0.0, 1.9], atol=1e-12)


def test_load_urdf_spec_has_no_lift_schedule_or_cycles():
    spec = load_spec(TRUCK_URDF)
    assert spec.name == "truck-loader"
    assert spec.lift is None and spec.schedule is None and spec.cycles == ()
    assert spec.control.tracking_gain == 20.0


def test_axes_are_normalised(tmp_path):
    joints = base_chain()
    joints[0]["axis"] = "0 0 5"
    joints[1]["axis"] = "0 0.25 0"
    joints[3]["axis"] = "2 0 0"
    spec = load_urdf_spec(write(tmp_path, chain_urdf(joints)))
    reference = load_urdf_spec(write(tmp_path, chain_urdf(base_chain()), "ref.urdf"))
    assert_specs_close(spec.geometry, reference.geometry)
    assert_specs_close(spec.joints, reference.joints)


def test_boom_axis_sign_sets_the_outward_direction(tmp_path):
    """A -y boom axis (with a -y jib axis) is the same crane seen from the other side: the
    boom points along -x at slew 0, so the slew's zero offset is π."""
    joints = base_chain()
    joints[1]["axis"] = joints[2]["axis"] = "0 -1 0"
    joints[2]["xyz"] = "-3.9 0 0"
    joints[3]["xyz"] = "-3 0 0"
    joints[3]["axis"] = "-1 0 0"
    text = chain_urdf(joints)
    spec = load_urdf_spec(write(tmp_path, text))
    assert abs(spec.joints["slew"].zero_offset) == pytest.approx(math.pi)
    assert spec.joints["boom"].zero_offset == pytest.approx(math.pi / 2)
    assert spec.geometry == Geometry(1.9, 3.9, 3.0)
    assert_tip_matches(text, spec, seed=2)


def test_offsets_fold_into_the_geometry(tmp_path):
    """Pivot off the slew axis and beside it, the jib joint out of the boom's plane, the
    extension off the jib line, the tip off the extension axis, a fixed joint inside the boom:
    all land in the geometry offsets, and the tip moves as the chained transforms say."""
    joints = base_chain()
    joints[1]["xyz"] = "0.3 0.28 1.9"
    joints[2]["xyz"] = "3.9 0.02 0"
    joints[3]["xyz"] = "3 0 0.15"
    joints[4]["xyz"] = "0.2 0 -0.1"
    joints.insert(2, {"name": "boom_split", "type": "fixed", "xyz": "1.0 0 0.0"})
    joints[3]["xyz"] = "2.9 0.02 0"
    text = chain_urdf(joints)
    boom = read_urdf(write(tmp_path, text))
    geo = boom.geometry
    assert (geo.column_height, geo.boom_length, geo.jib_length) == pytest.approx((1.9, 3.9, 3.0))
    assert geo.pivot_offset == pytest.approx(0.3)
    assert geo.lateral_offset == pytest.approx(0.30)  # 0.28 at the pivot + 0.02 at the knee
    assert geo.extension_offset == pytest.approx(0.15)  # n points up on a horizontal jib
    assert geo.tool_normal == pytest.approx(-0.1)
    assert geo.jib_joint_offset == 0.0 and geo.tool_along == 0.0
    assert boom.joints["extension"].zero_offset == pytest.approx(0.2)
    assert "fixed joints folded into the geometry: boom_split, tip_joint" in boom.notes
    assert_tip_matches(text, load_urdf_spec(write(tmp_path, text)), seed=5)


def test_offset_below_rounding_reads_as_zero(tmp_path):
    joints = base_chain()
    joints[1]["xyz"] = "1e-7 0 1.9"
    assert not read_urdf(write(tmp_path, chain_urdf(joints))).geometry.has_offsets


def test_tip_offset_is_the_extension_zero_offset(tmp_path):
    """The extension joint's origin marks d3 = 0; a tip 0.2 m beyond it reads d3 = q + 0.2."""
    joints = base_chain()
    joints[4]["xyz"] = "0.2 0 0"
    text = chain_urdf(joints)
    spec = load_urdf_spec(write(tmp_path, text))
    ext = spec.joints["extension"]
    assert ext.zero_offset == pytest.approx(0.2)
    assert (ext.lower, ext.upper) == pytest.approx((0.2, 1.8))
    assert spec.geometry.jib_length == 3.0
    assert_tip_matches(text, spec, seed=3)


# ----------------------------------------------------------------------------- round trips

def test_truck_loader_urdf_to_spec_to_urdf_to_spec():
    spec = load_urdf_spec(TRUCK_URDF)
    text = spec_to_urdf(spec)
    again = reread(text)
    assert_specs_close(again, spec, rel=TOL)
    assert spec_to_urdf(load_urdf_spec(TRUCK_URDF)) == text  # same spec, same bytes
    assert_tip_matches(text, again, seed=4)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(spec=boom_specs(), seed=st.integers(0, 2**32 - 1))
def test_round_trip_and_kinematics(spec, seed):
    text = spec_to_urdf(spec)
    assert spec_to_urdf(spec) == text  # deterministic
    again = reread(text)
    assert again.name == spec.name
    assert_specs_close(again.geometry, spec.geometry, rel=TOL)
    assert_specs_close(again.joints, spec.joints, rel=TOL)
    third = reread(spec_to_urdf(again))
    assert_specs_close(third.joints, spec.joints, rel=TOL)
    assert_specs_close(third.geometry, spec.geometry, rel=TOL)
    # the URDF's own transforms agree with boomtool's kinematics, with the spec and as reread
    assert_tip_matches(text, spec, seed)
    assert_tip_matches(text, again, seed)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(spec=boom_specs(), seed=st.integers(0, 2**32 - 1))
def test_generic_frames_read_as_the_same_boom(spec, seed):
    """A URDF with arbitrary link frames reads as the same spec and moves the tip the same way."""
    text = generic_frames(spec_to_urdf(spec), seed)
    again = reread(text)
    assert_specs_close(again.geometry, spec.geometry, rel=TOL)
    assert_specs_close(again.joints, spec.joints, rel=TOL)
    assert_tip_matches(text, again, seed)


def test_offsets_urdf_cannot_hold_fold_into_the_same_motion(tmp_path):
    """jib_joint_offset and tool_along have no place of their own in a URDF (it has no boom
    line, and a tip beyond the extension is its zero offset): they come back folded into the
    boom length, zero offsets and limits, with the same tip for every URDF joint value."""
    spec = load_urdf_spec(TRUCK_URDF)
    geo = Geometry(1.9, 3.9, 3.0, pivot_offset=0.3, lateral_offset=0.28, jib_joint_offset=0.12,
                   extension_offset=0.15, tool_along=0.25, tool_normal=-0.2)
    offset = BoomSpec(metadata=Metadata(name="offset"), geometry=geo, joints=spec.joints)
    text = spec_to_urdf(offset)
    for phrase in ("jib joint offset 0.12 m", "tool point's 0.25 m along the jib"):
        assert phrase in text
    again = reread(text)
    assert again.geometry.boom_length == pytest.approx(math.hypot(3.9, 0.12), abs=TOL)
    assert (again.geometry.jib_joint_offset, again.geometry.tool_along) == (0.0, 0.0)
    for key in ("pivot_offset", "lateral_offset", "extension_offset", "tool_normal"):
        assert getattr(again.geometry, key) == pytest.approx(getattr(geo, key), abs=TOL)
    shift = math.atan2(0.12, 3.9)
    assert again.joints["boom"].zero_offset == pytest.approx(math.pi / 2 - shift, abs=TOL)
    assert again.joints["jib"].zero_offset == pytest.approx(shift, abs=TOL)
    assert again.joints["extension"].zero_offset == pytest.approx(0.25, abs=TOL)
    assert_tip_matches(text, offset, seed=11)
    assert_tip_matches(text, again, seed=11)
    assert spec_to_urdf(again) == spec_to_urdf(reread(spec_to_urdf(again)))  # stable after one


def test_written_urdf_says_what_it_cannot_hold():
    spec = load_spec(TRUCK_YAML)
    text = spec_to_urdf(spec)
    for phrase in ("direction-dependent speeds", "lift data", "schedule", "cycles",
                   "boom +0.36/-0.28 rad/s"):
        assert phrase in text
    again = reread(text)
    boom = again.joints["boom"]
    assert boom.speed_pos == boom.speed_neg == 0.28  # min of 0.36 and 0.28
    assert_specs_close(again.geometry, spec.geometry, rel=TOL)
    for name, joint in spec.joints.items():
        assert again.joints[name].lower == pytest.approx(joint.lower, abs=TOL)
        assert again.joints[name].upper == pytest.approx(joint.upper, abs=TOL)
        assert again.joints[name].zero_offset == pytest.approx(joint.zero_offset, abs=TOL)


def test_awkward_robot_name_is_escaped(tmp_path):
    spec = load_urdf_spec(TRUCK_URDF)
    name = 'a "b" <c> & ---d -'  # (control characters such as a newline are refused)
    odd = BoomSpec(metadata=Metadata(name=name), geometry=spec.geometry, joints=spec.joints)
    text = spec_to_urdf(odd)
    comment = text[text.index("<!--") + 4:text.index("-->")]
    assert "--" not in comment and not comment.endswith("-")
    assert read_urdf(write(tmp_path, text)).name == name


# ----------------------------------------------------------------------------- reading sign

@pytest.mark.parametrize("value, ok", [(-1, True), (1, True), (-1.0, True), (2, False),
                                       (0, False), (True, False), ("-1", False)])
def test_yaml_reading_sign_is_plus_or_minus_one(tmp_path, value, ok):
    """reading_sign in a YAML: +1 or -1, written back only when -1; the JSON Schema agrees."""
    import jsonschema
    import yaml

    from boomtool.adapters.io.loader import save_spec
    from boomtool.adapters.schema import spec_json_schema

    data = yaml.safe_load((BOOMS / "paper-forwarder.yaml").read_text())
    data["joints"]["jib"]["reading_sign"] = value
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    schema_ok = jsonschema.Draft202012Validator(spec_json_schema()).is_valid(data)
    assert schema_ok == ok
    if not ok:
        with pytest.raises(SpecError) as info:
            load_spec(path)
        assert [str(p).replace(str(path), "s.yaml") for p in info.value.problems] == [
            f"s.yaml: joints.jib.reading_sign: {value!r}: must be 1 or -1 (the sense of the "
            f"joint's reading)"]
        return
    spec = load_spec(path)
    assert spec.joints["jib"].reading_sign == value and type(spec.joints["jib"].reading_sign) \
        is int
    save_spec(spec, tmp_path / "back.yaml")
    written = (tmp_path / "back.yaml").read_text()
    assert written.count("reading_sign") == (1 if value == -1 else 0)
    assert_specs_close(load_spec(tmp_path / "back.yaml").joints, spec.joints)


def test_yaml_may_not_give_a_reading_sign_over_a_urdf(tmp_path):
    import yaml

    shutil.copy(TRUCK_URDF, tmp_path / TRUCK_URDF.name)
    data = yaml.safe_load(TRUCK_YAML.read_text())
    data["joints"]["boom"]["reading_sign"] = -1
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert [str(p).replace(str(path), "t.yaml") for p in info.value.problems] == [
        "t.yaml: joints.boom.reading_sign: -1: comes from the URDF (the sense of its joint "
        "axis); change the axis in the URDF"]


# ----------------------------------------------------------------------------- YAML with URDF

def test_truck_loader_yaml_overrides_the_urdf():
    spec = load_spec(TRUCK_YAML)
    boom, jib = spec.joints["boom"], spec.joints["jib"]
    assert spec.geometry == read_urdf(TRUCK_URDF).geometry
    assert (boom.speed_pos, boom.speed_neg) == (0.36, 0.28)
    assert (jib.speed_pos, jib.speed_neg) == (0.40, 0.32)
    assert math.degrees(boom.braking_zone) == pytest.approx(4)
    assert spec.joints["extension"].braking_zone == 0.08
    assert spec.joints["slew"].accel_max == 0.35
    assert spec.joints["slew"].speed_pos == pytest.approx(math.radians(30))  # from the URDF
    assert math.degrees(boom.lower) == pytest.approx(10)  # URDF limit + 90 deg zero offset
    assert boom.zero_offset == pytest.approx(math.pi / 2)
    assert spec.metadata.manufacturer == "generic"
    assert spec.lift is not None and spec.lift.actuators["boom"].bore == 0.16
    assert spec.cycle("truck-load").waypoints[0] == (5.0, -1.5)


@pytest.mark.parametrize("path", [TRUCK_URDF, TRUCK_YAML], ids=lambda p: p.name)
def test_booms_file_validates_on_its_own(path):
    assert load_spec(path).name == "truck-loader"


def test_yaml_reports_problems_of_its_urdf(tmp_path):
    joints = base_chain()
    del joints[2]["limit"]
    urdf = write(tmp_path, chain_urdf(joints), "broken.urdf")
    yaml_path = write(tmp_path, "metadata: {name: x}\ngeometry: {urdf: broken.urdf}\n", "b.yaml")
    with pytest.raises(SpecError) as info:
        load_spec(yaml_path)
    assert [p.source for p in info.value.problems] == [str(urdf)]
    assert info.value.problems[0].path == "joint[jib_joint].limit"


# ----------------------------------------------------------------------------- rules

def test_missing_joint(tmp_path):
    joints = base_chain()
    joints[3]["type"] = "fixed"
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert "boom.urdf: robot: ['slew', 'boom_joint', 'jib_joint']: missing movable joint" in line
    assert "missing: extension" in line


def test_extra_joint(tmp_path):
    joints = base_chain()
    joints.insert(4, {"name": "rotator", "type": "revolute", "xyz": "0 0 0", "axis": "0 0 1",
                      "limit": {"lower": "-1", "upper": "1", "velocity": "1"}})
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line.startswith("boom.urdf: joint[rotator]: 'revolute': extra movable joint")


def test_wrong_joint_type(tmp_path):
    joints = base_chain()
    joints[2]["type"] = "prismatic"
    joints[2]["axis"] = "1 0 0"
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line == ("boom.urdf: joint[jib_joint].type: 'prismatic': the 3rd movable joint from "
                    "the base is the jib and must be revolute")


def test_continuous_slew_is_unlimited(tmp_path):
    joints = base_chain()
    joints[0]["type"] = "continuous"
    joints[0]["limit"] = {"velocity": "0.5"}
    spec = load_urdf_spec(write(tmp_path, chain_urdf(joints)))
    slew = spec.joints["slew"]
    assert (slew.lower, slew.upper) == (-CONTINUOUS_LIMIT, CONTINUOUS_LIMIT) and is_unlimited(slew)
    assert slew.speed_pos == 0.5
    text = spec_to_urdf(spec)
    assert '<joint name="slew_joint" type="continuous">' in text
    assert_specs_close(reread(text).joints, spec.joints, rel=TOL)


def test_continuous_boom_refused(tmp_path):
    joints = base_chain()
    joints[1]["type"] = "continuous"
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line.startswith("boom.urdf: joint[boom_joint].type: 'continuous': the 2nd movable "
                           "joint from the base is the boom and must be revolute")
    assert "only the slew may be continuous" in line


def test_slew_axis_not_vertical(tmp_path):
    joints = base_chain()
    joints[0]["axis"] = "0.1 0 1"
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line == ("boom.urdf: joint[slew].axis: [0.1, 0.0, 1.0]: the slew axis must be "
                    "vertical (+z or -z in the base link's frame); a tilted slew axis is not in "
                    "boomtool's model")


def test_slew_axis_tilted_by_its_origin(tmp_path):
    joints = base_chain()
    joints[0]["rpy"] = "0.2 0 0"
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line == ("boom.urdf: joint[slew].axis: [0.0, 0.0, 1.0]: the slew axis must be "
                    "vertical (+z or -z in the base link's frame); a tilted slew axis is not in "
                    "boomtool's model (this axis is [0.0, -0.198669331, 0.980066578] in the "
                    "base link's frame)")


def reversed_axes(joints: list[dict], indices: tuple[int, ...]) -> list[dict]:
    """The same boom with joints[i]'s axis reversed and its limits negated and swapped (the
    same motion, the reading counted the other way)."""
    for i in indices:
        joints[i]["axis"] = " ".join(str(-float(x) + 0.0) for x in joints[i]["axis"].split())
        limit = joints[i]["limit"]
        limit["lower"], limit["upper"] = str(-float(limit["upper"])), str(-float(limit["lower"]))
    return joints


@pytest.mark.parametrize("indices, flipped", [
    ((0,), ("slew",)),  # a slew axis pointing down turns clockwise seen from above
    ((3,), ("extension",)),  # an extension axis pointing back toward the jib joint
    ((1, 2), ("boom", "jib")),  # positive rotation raises the boom and unfolds the jib
    ((0, 1, 2, 3), ("slew", "boom", "jib", "extension")),  # the whole chain mirrored
])
def test_reversed_axes_read_with_sign_minus_one(tmp_path, indices, flipped):
    """A joint whose URDF axis turns the other way from boomtool's convention reads as the same
    boom with reading_sign -1: the same geometry, limits and zero offsets, and the tip where
    the URDF's chained transforms put it."""
    reference = load_urdf_spec(write(tmp_path, chain_urdf(base_chain()), "ref.urdf"))
    text = chain_urdf(reversed_axes(base_chain(), indices))
    boom = read_urdf(write(tmp_path, text))
    assert {n for n, j in boom.joints.items() if j.reading_sign == -1} == set(flipped)
    names = [base_chain()[i]["name"] for i in indices]
    assert ("reading sign -1 (the URDF axis turns the other way from boomtool's convention): "
            + ", ".join(names)) in boom.notes
    assert boom.geometry == reference.geometry
    for name, joint in boom.joints.items():
        assert (joint.lower, joint.upper, joint.zero_offset, joint.speed_pos) == pytest.approx(
            (reference.joints[name].lower, reference.joints[name].upper,
             reference.joints[name].zero_offset, reference.joints[name].speed_pos), abs=1e-15)
    spec = load_urdf_spec(write(tmp_path, text))
    assert_tip_matches(text, spec, seed=len(indices))
    written = spec_to_urdf(spec)  # written back with the axes reversed: the same boom again
    again = reread(written)
    assert_specs_close(again.joints, spec.joints, rel=TOL)
    assert_specs_close(again.geometry, spec.geometry, rel=TOL)
    assert "Reading sign -1 (axis reversed here): " + ", ".join(flipped) in written
    assert_tip_matches(written, spec, seed=7)


def test_jib_axis_opposite_turns_the_outward_side(tmp_path):
    """A jib axis opposite to the boom's with a jib folding upward over a boom pointing +x:
    boomtool's jib folds one way, so the crane reads from the other side (outward -x, the boom
    leaning back over the slew axis) with the boom's reading counted the other way."""
    joints = base_chain()
    joints[2]["axis"] = "0 -1 0"
    text = chain_urdf(joints)
    spec = load_urdf_spec(write(tmp_path, text))
    assert [spec.joints[n].reading_sign for n in ("slew", "boom", "jib", "extension")] == [
        1, -1, 1, 1]
    assert abs(spec.joints["slew"].zero_offset) == pytest.approx(math.pi)
    assert spec.joints["boom"].upper < 0  # leaning back past the vertical
    assert_tip_matches(text, spec, seed=8)


def test_axis_tolerance(tmp_path):
    joints = base_chain()
    joints[0]["axis"] = f"{0.5 * AXIS_TOL} 0 1"  # within the tolerance: accepted
    read_urdf(write(tmp_path, chain_urdf(joints)))
    joints[0]["axis"] = f"{2 * AXIS_TOL} 0 1"
    assert "must be vertical" in one_problem(write(tmp_path, chain_urdf(joints)))


def test_boom_axis_not_horizontal(tmp_path):
    joints = base_chain()
    joints[1]["axis"] = joints[2]["axis"] = "0 1 0.3"
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line == ("boom.urdf: joint[boom_joint].axis: [0.0, 1.0, 0.3]: the boom axis must be "
                    "horizontal (perpendicular to the slew axis); a tilted boom axis is not in "
                    "boomtool's model")


def test_jib_axis_not_parallel(tmp_path):
    joints = base_chain()
    joints[2]["axis"] = "1 0 0"
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line.startswith("boom.urdf: joint[jib_joint].axis: [1.0, 0.0, 0.0]: the jib axis must "
                           "be parallel to the boom axis")


def test_extension_axis_out_of_plane(tmp_path):
    joints = base_chain()
    joints[3]["axis"] = "1 0.5 0"
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line.startswith("boom.urdf: joint[extension_joint].axis: [1.0, 0.5, 0.0]: the "
                           "extension axis must lie in the boom's plane")


def test_zero_axis(tmp_path):
    joints = base_chain()
    joints[1]["axis"] = "0 0 0"
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line == "boom.urdf: joint[boom_joint].axis: [0.0, 0.0, 0.0]: must not be the zero vector"


def test_extension_joint_at_the_jib_joint(tmp_path):
    joints = base_chain()
    joints[3]["xyz"] = "0 0 0"
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert "joint[extension_joint].origin" in line and "must be > 0" in line


def test_missing_limit(tmp_path):
    joints = base_chain()
    joints[2]["limit"] = None
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line == ("boom.urdf: joint[jib_joint].limit: is required: the jib joint needs "
                    "<limit lower=... upper=... velocity=...>")


def test_missing_velocity_and_lower_are_all_reported(tmp_path):
    joints = base_chain()
    joints[0]["limit"]["velocity"] = None
    joints[3]["limit"]["lower"] = None
    assert problems_of(write(tmp_path, chain_urdf(joints))) == [
        "boom.urdf: joint[slew].limit.velocity: is required on the slew joint",
        "boom.urdf: joint[extension_joint].limit.lower: is required on the extension joint",
    ]


def test_lower_not_below_upper_and_zero_velocity(tmp_path):
    joints = base_chain()
    joints[1]["limit"] = {"lower": "0.2", "upper": "0.1", "velocity": "0.3"}
    joints[2]["limit"]["velocity"] = "0"
    assert problems_of(write(tmp_path, chain_urdf(joints))) == [
        "boom.urdf: joint[boom_joint].limit.lower: 0.2: must be less than upper (0.1)",
        "boom.urdf: joint[jib_joint].limit.velocity: 0.0: must be greater than zero",
    ]


@pytest.mark.parametrize("bad", ["nan", "inf", "1e999"])
def test_non_finite_limit(tmp_path, bad):
    joints = base_chain()
    joints[1]["limit"]["upper"] = bad
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line == (f"boom.urdf: joint[boom_joint].limit.upper: {bad!r}: must be finite numbers "
                    "(no NaN or infinity)")


def test_bad_origin_numbers(tmp_path):
    joints = base_chain()
    joints[2]["xyz"] = "3.9 0"
    joints[3]["rpy"] = "0 zero 0"
    assert problems_of(write(tmp_path, chain_urdf(joints))) == [
        "boom.urdf: joint[jib_joint].origin.xyz: '3.9 0': must be 3 numbers separated by spaces",
        "boom.urdf: joint[extension_joint].origin.rpy: '0 zero 0': must be 3 numbers separated "
        "by spaces",
    ]


def test_jib_limits_outside_the_knuckle_up_branch(tmp_path):
    joints = base_chain()
    joints[2]["limit"]["lower"] = "-0.5"
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line.startswith("boom.urdf: joint[jib_joint].limit: [-28.64789, 174.752128]: jib "
                           "limits must lie within 0..180 deg")


def test_branching_tree_names_the_candidate_chains(tmp_path):
    extra = ('  <link name="camera"/>\n  <joint name="camera_mount" type="fixed">'
             '<parent link="link2"/><child link="camera"/></joint>')
    path = write(tmp_path, chain_urdf(base_chain(), extra=extra))
    line = one_problem(path)
    assert line == ("boom.urdf: link[link2]: ['jib_joint', 'camera_mount']: branches into several "
                    "joints: give the boom's chain with --base-link/--tip-link (or "
                    "geometry.base_link/tip_link); candidate chains: base 'link0', tip 'link4' "
                    "(slew, boom_joint, jib_joint, extension_joint)")
    boom = read_urdf(path, tip_link="link5")
    assert boom.geometry == Geometry(1.9, 3.9, 3.0)
    assert "ignored elsewhere in the tree: camera_mount" in boom.notes

def test_two_roots_and_broken_links(tmp_path):
    extra = ('  <link name="loose"/>\n  <joint name="ghost" type="fixed">'
             '<parent link="nowhere"/><child link="link5"/></joint>')
    assert problems_of(write(tmp_path, chain_urdf(base_chain(), extra=extra))) == [
        "boom.urdf: joint[ghost].parent: 'nowhere': names no <link> of this robot",
        "boom.urdf: link[link5]: ['tip_joint', 'ghost']: is the child of two joints; each link "
        "has at most one parent",
    ]


def test_missing_robot_name_and_joint_parts(tmp_path):
    text = ('<robot><link name="a"/><link name="b"/>'
            '<joint name="j"><child link="b"/></joint></robot>')
    assert problems_of(write(tmp_path, text)) == [
        "boom.urdf: robot.name: is required: <robot name=\"...\">",
        "boom.urdf: joint[j].type: is required",
        "boom.urdf: joint[j].parent: is required: <parent link=\"...\"/>",
    ]


def test_wrong_root_element(tmp_path):
    assert one_problem(write(tmp_path, "<sdf/>")) == (
        "boom.urdf: '<sdf>': the root element must be <robot>")


def test_malformed_xml(tmp_path):
    text = chain_urdf(base_chain()).replace("</robot>", "")
    line = one_problem(write(tmp_path, text))
    assert line.startswith("boom.urdf: line ") and "malformed XML" in line


def test_empty_file(tmp_path):
    assert one_problem(write(tmp_path, "  \n")) == "boom.urdf: file is empty"


def test_missing_file(tmp_path):
    with pytest.raises(SpecError) as info:
        read_urdf(tmp_path / "nope.urdf")
    assert str(info.value) == f"{tmp_path / 'nope.urdf'}: file not found"


# ----------------------------------------------------------------------------- XML security

def test_doctype_refused(tmp_path):
    text = '<?xml version="1.0"?>\n<!DOCTYPE robot>\n' + chain_urdf(base_chain())
    line = one_problem(write(tmp_path, text))
    assert line.startswith("boom.urdf: line 2: '<!DOCTYPE': a URDF must not contain a DOCTYPE")


def test_entity_refused(tmp_path):
    text = '<!ENTITY x "y">' + chain_urdf(base_chain())  # outside a DTD: not even XML
    assert one_problem(write(tmp_path, text)).startswith("boom.urdf: line 1, column 2: "
                                                         "malformed XML")
    text = ('<?xml version="1.0"?>\n<!DOCTYPE robot [\n<!ENTITY x "y">]>\n'
            + chain_urdf(base_chain()))
    assert one_problem(write(tmp_path, text)).startswith(
        "boom.urdf: line 2: '<!DOCTYPE': a URDF must not contain a DOCTYPE or ENTITY")


def test_doctype_in_comment_or_cdata_is_text(tmp_path):
    body = chain_urdf(base_chain())
    head, _, tail = body.partition(">")
    text = (head + "><!-- <!DOCTYPE robot [<!ENTITY x 'y'>]> -->"
            + "<![CDATA[<!DOCTYPE x>]]>" + tail)
    assert "<!DOCTYPE" in text
    read_urdf(write(tmp_path, text))


def test_billion_laughs_refused_quickly(tmp_path):
    entities = ['<!ENTITY lol "lol">'] + [
        f'<!ENTITY lol{i} "{("&lol" + (str(i - 1) if i > 1 else "") + ";") * 10}">'
        for i in range(1, 10)]
    text = ('<?xml version="1.0"?>\n<!DOCTYPE robot [\n' + "\n".join(entities)
            + '\n]>\n<robot name="&lol9;"/>\n')
    path = write(tmp_path, text)
    start = time.perf_counter()
    line = one_problem(path)
    assert time.perf_counter() - start < 1.0
    assert "must not contain a DOCTYPE or ENTITY" in line


def test_external_entity_not_read(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP-SECRET-CONTENT")
    for target in ("file:///etc/passwd", secret.as_uri()):
        text = (f'<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY x SYSTEM "{target}">]>\n'
                '<robot name="&x;"><link name="a"/></robot>\n')
        with pytest.raises(SpecError) as info:
            read_urdf(write(tmp_path, text))
        message = str(info.value)
        assert "DOCTYPE" in message
        assert "root:" not in message and "TOP-SECRET" not in message


def test_parser_itself_resolves_no_entities(tmp_path):
    """Defence in depth: even past the text check, the parser would not read the file."""
    from lxml import etree

    from boomtool.adapters.io.urdf import _xml_parser

    secret = tmp_path / "secret.txt"
    secret.write_text("TOP-SECRET-CONTENT")
    xml = (f'<!DOCTYPE r [<!ENTITY x SYSTEM "{secret.as_uri()}">]><r>&x;</r>').encode()
    root = etree.fromstring(xml, _xml_parser())
    assert "TOP-SECRET" not in etree.tostring(root, encoding="unicode")


def test_reader_and_writer_never_import_yourdfpy():
    """boomtool parses and writes URDF itself (lxml / xml.etree): no yourdfpy, no trimesh."""
    code = ("import sys; from boomtool.adapters.io.loader import load_spec, save_spec; "
            "spec = load_spec('booms/truck-loader.yaml'); "
            "save_spec(spec, sys.argv[1]); load_spec(sys.argv[1]); "
            "assert 'yourdfpy' not in sys.modules and 'trimesh' not in sys.modules")
    with tempfile.TemporaryDirectory() as folder:
        subprocess.run([sys.executable, "-c", code, str(Path(folder) / "t.urdf")], check=True,
                       cwd=BOOMS.parent)


# ----------------------------------------------------------------------------- chain selection

VEHICLE = Path(__file__).parent / "data" / "forwarder-vehicle.urdf"


def test_vehicle_tree_without_links_names_the_candidates():
    line = one_problem(VEHICLE)
    assert "link[rear_frame]: ['articulation', 'wheel_rl_joint', 'wheel_rr_joint']: " \
        "branches" in line
    assert line.endswith("candidate chains: base 'crane_pedestal', tip 'extension_link' (slew, "
                         "boom_lift, jib_fold, telescope)")


def test_vehicle_chain_by_base_and_tip_link():
    boom = read_urdf(VEHICLE, base_link="crane_pedestal", tip_link="boom_tip")
    geo = boom.geometry
    assert (geo.column_height, geo.pivot_offset, geo.lateral_offset) == pytest.approx(
        (1.8, 0.25, 0.1))
    assert geo.boom_length == pytest.approx(math.hypot(4.2, 0.12))
    assert (geo.jib_length, geo.extension_offset, geo.tool_normal) == pytest.approx(
        (3.1, -0.15, -0.05))
    assert boom.joints["extension"].zero_offset == pytest.approx(0.2)
    assert is_unlimited(boom.joints["slew"])
    assert boom.notes == (
        "chain: crane_pedestal -> boom_tip (slew, boom_lift, boom_knee_fixed, jib_fold, "
        "telescope, boom_tip_fixed)",
        "ignored after the tip link 'boom_tip': rotator_joint, grapple_a, grapple_b",
        "ignored elsewhere in the tree: articulation, wheel_rl_joint, wheel_rr_joint, "
        "wheel_fl_joint, wheel_fr_joint, pedestal_mount",
        "continuous slew 'slew': unlimited, represented by the limits ±1800 deg",
        "fixed joints folded into the geometry: boom_knee_fixed, boom_tip_fixed",
    )
    # the mimic joint grapple_b lies after the tip: ignored, not refused


def test_vehicle_chain_tip_at_the_extension():
    boom = read_urdf(VEHICLE, base_link="crane_pedestal", tip_link="extension_link")
    assert boom.geometry.tool_normal == 0.0 and boom.joints["extension"].zero_offset == 0.0
    assert "ignored after the tip link 'extension_link': boom_tip_fixed, rotator_joint, " \
           "grapple_a, grapple_b" in boom.notes


def test_vehicle_chain_needs_the_base_link():
    line = one_problem_with(VEHICLE, tip_link="boom_tip")
    assert line.endswith("the chain has 5 movable joints; boomtool's boom has four (slew, boom, "
                         "jib, extension): to start the chain at the slew 'slew' give "
                         "--base-link crane_pedestal (or geometry.base_link)")


def test_vehicle_chain_past_the_extension():
    line = one_problem_with(VEHICLE, base_link="crane_pedestal", tip_link="grapple_arm_a")
    assert line.startswith("forwarder-vehicle.urdf: joint[rotator_joint]: 'continuous': extra "
                           "movable joint")


@pytest.mark.parametrize("base, tip, expected", [
    ("nowhere", None, "base_link: 'nowhere': names no <link> of this robot (links: rear_frame,"),
    ("crane_pedestal", "wheel_fl", "tip_link: 'wheel_fl': is not below the base link "
                                   "'crane_pedestal'"),
    ("jib", "jib", "tip_link: 'jib': must differ from the base link"),
])
def test_bad_chain_links(base, tip, expected):
    assert expected in one_problem_with(VEHICLE, base_link=base, tip_link=tip)


def test_extra_joint_after_the_extension_suggests_the_tip_link(tmp_path):
    joints = base_chain()
    joints.insert(4, {"name": "rotator", "type": "continuous", "xyz": "0 0 0", "axis": "0 0 1",
                      "limit": {"velocity": "1"}})
    line = one_problem(write(tmp_path, chain_urdf(joints)))
    assert line.endswith("to ignore the joints after the extension give --tip-link link4 (or "
                         "geometry.tip_link)")
    assert read_urdf(write(tmp_path, chain_urdf(joints)), tip_link="link4").joints


def test_mimic_in_the_chain_refused(tmp_path):
    joints = base_chain()
    text = chain_urdf(joints).replace(
        '<axis xyz="0 1 0"/>\n    <limit lower="0.05"',
        '<axis xyz="0 1 0"/>\n    <mimic joint="boom_joint" multiplier="-1"/>\n'
        '    <limit lower="0.05"')
    assert "<mimic" in text
    assert one_problem(write(tmp_path, text)) == (
        "boom.urdf: joint[jib_joint].mimic: 'boom_joint': the jib joint must be independent: a "
        "<mimic> joint (its position follows another joint's) is not supported; remove <mimic> "
        "or choose another chain")


@pytest.mark.parametrize("kind", ["namespace", "prefix only", "suffix"])
def test_xacro_detected(tmp_path, kind):
    body = chain_urdf(base_chain())
    name = "boom.urdf"
    if kind == "namespace":
        text = body.replace("<robot ", '<robot xmlns:xacro="http://www.ros.org/wiki/xacro" ')
    elif kind == "prefix only":
        text = body.replace("</robot>", '<xacro:include filename="arm.xacro"/></robot>')
    else:
        text, name = body, "boom.urdf.xacro"
    path = write(tmp_path, text, name)
    assert one_problem(path) == (f"{name}: is a xacro file (macros, not yet a URDF): run xacro "
                                 f"first, e.g. `xacro {name} > boom.urdf`, and give boomtool the "
                                 f"URDF it writes")
    if kind == "suffix":
        with pytest.raises(SpecError, match="run xacro first"):
            load_spec(path)


def one_problem_with(path: Path, **links) -> str:
    with pytest.raises(SpecError) as info:
        read_urdf(path, **links)
    lines = [str(p).replace(str(path), path.name) for p in info.value.problems]
    assert len(lines) == 1, lines
    return lines[0]


def test_yaml_keys_pick_the_chain(tmp_path):
    urdf = tmp_path / "vehicle.urdf"
    urdf.write_text(VEHICLE.read_text())
    yaml_path = write(tmp_path, "metadata: {name: v}\ngeometry: {urdf: vehicle.urdf, "
                                "base_link: crane_pedestal, tip_link: boom_tip}\n", "v.yaml")
    spec = load_spec(yaml_path)
    assert spec.geometry.tool_normal == pytest.approx(-0.05)
    # the command line's choice wins over the YAML's
    assert load_spec(yaml_path, tip_link="extension_link").geometry.tool_normal == 0.0
    bad = write(tmp_path, "metadata: {name: v}\ngeometry: {urdf: vehicle.urdf, tip_link: x}\n",
                "bad.yaml")
    with pytest.raises(SpecError) as info:
        load_spec(bad)
    assert str(info.value).startswith(f"{urdf}: geometry.tip_link: 'x': names no <link>")


def test_chain_keys_need_a_urdf(tmp_path):
    path = write(tmp_path, "metadata: {name: v}\ngeometry: {column_height_m: 1, boom_length_m: 2,"
                           " jib_length_m: 2, tip_link: t}\n", "v.yaml")
    with pytest.raises(SpecError, match=r"geometry\.tip_link: 't': is only allowed together "
                                        r"with geometry\.urdf"):
        load_spec(path)


def test_cli_links_and_summary(tmp_path):
    from click.testing import CliRunner

    from boomtool.app.cli import cli

    runner = CliRunner()
    result = runner.invoke(cli, ["validate", str(VEHICLE)])
    assert result.exit_code == 1 and "candidate chains: base 'crane_pedestal'" in result.output
    result = runner.invoke(cli, ["validate", str(VEHICLE), "--base-link", "crane_pedestal",
                                 "--tip-link", "boom_tip", "--json"])
    assert result.exit_code == 0, result.output
    import json

    summary = json.loads(result.output)["files"][0]["summary"]
    assert "ignored after the tip link 'boom_tip': rotator_joint, grapple_a, grapple_b" \
        in summary["urdf"]
    assert summary["geometry_m"]["pivot_offset"] == pytest.approx(0.25)
    result = runner.invoke(cli, ["validate", str(VEHICLE), "--base-link", "crane_pedestal",
                                 "--tip-link", "nope"])
    assert result.exit_code == 1
    assert "--tip-link: 'nope': names no <link> of this robot" in result.output
    out = tmp_path / "vehicle.yaml"
    result = runner.invoke(cli, ["convert", str(VEHICLE), "-o", str(out), "--base-link",
                                 "crane_pedestal", "--tip-link", "boom_tip"])
    assert result.exit_code == 0, result.output
    assert "pivot_offset_m: 0.25" in out.read_text()


# ----------------------------------------------------------------------------- convert both ways

def urdf_part(spec: BoomSpec) -> tuple[Geometry, dict[str, tuple]]:
    """What both formats express: the geometry and per joint kind, limits, zero offset and
    one speed (the slower direction)."""
    joints = {name: (j.kind, j.lower, j.upper, j.zero_offset, min(j.speed_pos, j.speed_neg))
              for name, j in spec.joints.items()}
    return spec.geometry, joints


def convert(runner, source: Path, target: Path) -> None:
    from boomtool.app.cli import cli

    result = runner.invoke(cli, ["convert", str(source), "-o", str(target)])
    assert result.exit_code == 0, result.output


OFFSET_GEOMETRY = {"pivot_offset_m": 0.3, "lateral_offset_m": -0.28, "extension_offset_m": 0.15,
                   "tool_normal_m": -0.2}


@pytest.mark.parametrize("name", [p.name for p in BOOMS.glob("*.yaml")] + ["offset"])
def test_convert_yaml_urdf_yaml_keeps_what_both_express(tmp_path, name):
    """YAML -> URDF -> YAML through `boomtool convert`: the geometry (offsets included) and the
    joints' limits, zero offsets and speeds come back; converting twice gives the same bytes."""
    import yaml
    from click.testing import CliRunner

    runner = CliRunner()
    source = BOOMS / name
    if name == "offset":  # the paper boom with every offset a URDF holds
        data = yaml.safe_load((BOOMS / "paper-forwarder.yaml").read_text())
        data["geometry"].update(OFFSET_GEOMETRY)
        data.pop("cycles", None)  # cycle waypoints are checked against the geometry
        source = tmp_path / "offset.yaml"
        source.write_text(yaml.safe_dump(data))
    spec = load_spec(source)
    convert(runner, source, tmp_path / "boom.urdf")
    convert(runner, tmp_path / "boom.urdf", tmp_path / "back.yaml")
    back = load_spec(tmp_path / "back.yaml")
    if spec.geometry.jib_joint_offset or spec.geometry.tool_along:
        # no place of their own in a URDF: folded into the boom line and the extension's zero
        # (test_offsets_urdf_cannot_hold_fold_into_the_same_motion); the same motion comes back
        assert_tip_matches((tmp_path / "boom.urdf").read_text(), spec, seed=5)
        for key in ("pivot_offset", "lateral_offset", "extension_offset", "tool_normal"):
            assert getattr(back.geometry, key) == pytest.approx(getattr(spec.geometry, key),
                                                                abs=TOL)
    else:
        geometry, joints = urdf_part(spec)
        geometry_back, joints_back = urdf_part(back)
        assert_specs_close(geometry_back, geometry, rel=TOL)
        assert_specs_close(joints_back, joints, rel=TOL)
    assert back.name == spec.name
    if name == "offset":
        assert back.geometry.has_offsets
    for target in ("again.urdf", "again2.urdf"):  # deterministic (YAML rounds to 15 digits,
        convert(runner, tmp_path / "back.yaml", tmp_path / target)  # so not boom.urdf's bytes)
    assert (tmp_path / "again.urdf").read_bytes() == (tmp_path / "again2.urdf").read_bytes()


def test_convert_urdf_yaml_urdf_vehicle(tmp_path):
    """URDF -> YAML -> URDF on the vehicle's chain: the same boom (offsets and continuous slew
    included) both times."""
    boom = read_urdf(VEHICLE, base_link="crane_pedestal", tip_link="boom_tip")
    spec = BoomSpec(metadata=Metadata(name=boom.name), geometry=boom.geometry,
                    joints=boom.joints)
    from boomtool.adapters.io.loader import save_spec

    save_spec(spec, tmp_path / "v.yaml")
    again = load_spec(tmp_path / "v.yaml")
    assert_specs_close(again.geometry, spec.geometry, rel=TOL)
    assert_specs_close(again.joints, spec.joints, rel=TOL)
    save_spec(again, tmp_path / "v.urdf")
    third = load_spec(tmp_path / "v.urdf")
    assert_specs_close(urdf_part(third), urdf_part(spec), rel=TOL)
    assert_tip_matches((tmp_path / "v.urdf").read_text(), spec, seed=12)


def test_written_urdf_is_well_formed_xml_written_by_a_writer():
    """The writer escapes what it writes (no f-string XML): a robot name full of markup comes
    back as written, the document parses with the stdlib parser and has one comment."""
    spec = load_urdf_spec(TRUCK_URDF)
    name = "<b>&amp;\"'</b>"
    odd = BoomSpec(metadata=Metadata(name=name), geometry=spec.geometry, joints=spec.joints)
    root = ET.fromstring(spec_to_urdf(odd))
    assert root.get("name") == name
    assert [j.get("name") for j in root.findall("joint")] == [
        "slew_joint", "boom_joint", "jib_joint", "extension_joint", "tip_joint"]


VEHICLE_CRANE = ("slew", "boom_lift", "jib_fold", "telescope")


def test_mirrored_vehicle_reads_with_sign_minus_one(tmp_path):
    """The vehicle with its crane's four axes reversed (positive boom rotation raises the boom,
    as on many real machines): the same boom with reading_sign -1 on every joint, the tip where
    the URDF's transforms put it, the signs written back by the YAML and URDF writers."""
    from boomtool.adapters.io.loader import save_spec

    path = write(tmp_path, mirror_axes(VEHICLE.read_text(), VEHICLE_CRANE), "mirrored.urdf")
    chain = {"base_link": "crane_pedestal", "tip_link": "boom_tip"}
    boom, reference = read_urdf(path, **chain), read_urdf(VEHICLE, **chain)
    assert boom.geometry == reference.geometry
    for name, joint in boom.joints.items():
        assert joint.reading_sign == -1
        assert joint == dataclasses.replace(reference.joints[name], reading_sign=-1)
    assert "reading sign -1 (the URDF axis turns the other way from boomtool's convention): " \
           "slew, boom_lift, jib_fold, telescope" in boom.notes
    spec = BoomSpec(metadata=Metadata(name=boom.name), geometry=boom.geometry,
                    joints=boom.joints)
    for values in configurations(spec, seed=14, n=12):
        tip, _ = urdf_tip_of(path.read_text(), values, "crane_pedestal", "boom_tip")
        np.testing.assert_allclose(tip, model_tip(spec.geometry, *to_paper(spec, values)),
                                   atol=TOL, rtol=0)
    save_spec(spec, tmp_path / "m.yaml")
    assert (tmp_path / "m.yaml").read_text().count("reading_sign: -1") == 4
    assert_specs_close(load_spec(tmp_path / "m.yaml").joints, spec.joints, rel=TOL)
    save_spec(spec, tmp_path / "m.urdf")
    assert_specs_close(load_spec(tmp_path / "m.urdf").joints, spec.joints, rel=TOL)
    assert_tip_matches((tmp_path / "m.urdf").read_text(), spec, seed=15)


def urdf_tip_of(text: str, values: list[float], base: str, tip: str) -> tuple[np.ndarray, None]:
    """The tip link's position in the base link's frame for the crane's four joint values
    (yourdfpy's forward kinematics, an independent parser)."""
    import yourdfpy

    with tempfile.TemporaryDirectory() as folder:
        model = yourdfpy.URDF.load(str(write(Path(folder), text)), build_scene_graph=True,
                                   load_meshes=False)
    model.update_cfg(dict(zip(VEHICLE_CRANE, values, strict=True)))
    return model.get_transform(tip, base)[:3, 3], None


def test_vehicle_tip_agrees_with_yourdfpy():
    """An independent parser's forward kinematics (yourdfpy's public URDF.load, update_cfg,
    get_transform) puts the tip where boomtool's reading of the chain (offsets, continuous
    slew, fixed joints) does, for random joint values."""
    import yourdfpy

    model = yourdfpy.URDF.load(str(VEHICLE), build_scene_graph=True, load_meshes=False)
    boom = read_urdf(VEHICLE, base_link="crane_pedestal", tip_link="boom_tip")
    spec = BoomSpec(metadata=Metadata(name=boom.name), geometry=boom.geometry, joints=boom.joints)
    names = ("slew", "boom_lift", "jib_fold", "telescope")
    for values in configurations(spec, seed=13, n=12):
        model.update_cfg(dict(zip(names, values, strict=True)))
        tip = model.get_transform("boom_tip", "crane_pedestal")[:3, 3]
        np.testing.assert_allclose(tip, model_tip(spec.geometry, *to_paper(spec, values)),
                                   atol=TOL, rtol=0)
