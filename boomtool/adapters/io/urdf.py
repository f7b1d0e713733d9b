"""URDF adapter: read a knuckle boom's geometry and joint limits from a URDF, and write one.

Three steps as everywhere in boomtool: parse (strictly, with no DTD, with our own code on the
lxml tree), collect every problem with its path (``joint[jib_joint].axis``,
``joint[slew_joint].limit.velocity``, ``link[tip]``), then construct the spec objects.

The chain
---------
base link -> slew (revolute or continuous) -> boom (revolute) -> jib (revolute) -> extension
(prismatic) -> tip link, as KDL-based tools pick it: ``base_link`` and ``tip_link`` name the two
links (default: the root link, and the tree followed down while it does not branch; a branch is
reported with the candidate chains). Joints after the tip link (rotator, tilt, grapple) and the
rest of the tree are ignored and listed in the notes. Movable joints are matched to the roles
by their order from the base, never by their names. Fixed joints anywhere in the chain are
composed into the link frames, so their offsets land in the geometry. A ``<mimic>`` joint, a
floating or planar joint and a fifth movable joint on the chain are refused; a xacro file is
refused with the advice to run xacro first.

Every vector below is in the base link's frame ("world", z up) with all joints at URDF value 0.
For joint k, F_k = (pose of its parent link) @ origin_k is its frame, p_k = F_k's translation
the point on its axis, a_k = rot(F_k) @ axis_k / |axis_k| its unit axis.

Reading signs: position = sign × URDF value + zero offset, sign ±1 per joint (the spec's
       ``reading_sign``): -1 where the URDF axis turns the other way from boomtool's convention.
       The geometry is read at all joint values 0 and does not depend on the signs.
Slew:  a_slew must be ±z (within ``AXIS_TOL``): +z sign +1, -z (clockwise seen from above)
       sign -1; any other direction is a tilted axis, which the model lacks. θ0 = sign q_slew +
       zero_offset, with zero_offset = atan2(e_r.y, e_r.x) where e_r is the outward direction of
       the arm's plane at q = 0 (below). A continuous slew is unlimited: its limits are
       ±``CONTINUOUS_LIMIT`` (5 turns each way; :func:`is_unlimited` tells it apart, the
       writer writes it back as continuous).
Plane: a_boom horizontal; the model's boom axis is a = s_boom a_boom, e_r = a × ẑ (a rotation
       by +θ about a carries ẑ toward e_r, the paper's sense), sideways e_t = a. A link at
       direction φ from the vertical has u = sin φ e_r + cos φ ẑ and normal n = u × a =
       −cos φ e_r + sin φ ẑ (spec.Geometry's convention). Of the two senses of a, the one that
       puts the jib's range inside 0..π (boomtool's jib folds one way) is taken: s_boom = +1
       if a_boom's does, else -1 if -a_boom's does (a URDF whose positive boom rotation raises
       the boom), else +1 and the range rule reports the jib.
Boom:  c = p_boom - p_slew: d0 = c·ẑ (>= 0), pivot_offset = c·e_r.
       b = p_jib - p_boom: d1 = |(b·e_r, b·ẑ)|, θ1 = s_boom q_boom + zero_offset with
       zero_offset = atan2(b·e_r, b·ẑ). A URDF has no boom line apart from its two joints,
       so the boom line runs through both: jib_joint_offset = 0.
Jib:   a_jib must be parallel or antiparallel to a_boom: its sign is s_boom (parallel) or
       −s_boom, so that θ2 = s_jib q_jib + zero_offset turns about a. The jib's direction is
       the extension axis u = s_ext a_ext (perpendicular to a_boom, else refused as a tilted
       axis); zero_offset = wrap(atan2(u·e_r, u·ẑ) - θ1 at zero) in [-π, π].
Extension: j = p_ext - p_jib; s_ext = -1 if a_ext points back toward the jib joint (j·a_ext
       < 0), else +1. d2 = j·u > 0 (**the extension joint's origin marks the extension's
       zero**), extension_offset = j·n. t = tip - p_ext: the extension's zero offset is t·u
       (d3 = s_ext q_ext + t·u; the tip is the extension's end), tool_normal = t·n;
       tool_along is 0 (a URDF cannot tell it from the extension's zero offset).
Side:  lateral_offset = (c + b + j + t)·a: whatever lies along the boom axis shifts the
       plane the tip moves in.
Offsets below ``ROUNDING`` (1 µm) are composition noise and read as exactly 0.

Then, with r, z the model's planar tip position (spec.Geometry's docstring),
tip = p_slew + r e_r(θ0) + lateral e_t(θ0) + z ẑ for all joint values (tests check this against
chained URDF transforms).

Angle offsets are recovered in [-π, π]; :func:`spec_to_urdf` writes them into link poses, so a
spec round-trips exactly when its angle zero offsets lie in (-π, π) and it has no
jib_joint_offset or tool_along (these come back folded into the other fields, the same motion).

Limits: ``<limit lower upper velocity>`` are required on the four joints (``velocity`` only on a
continuous slew); boomtool's position limits are the URDF's times the sign plus the zero offset
(swapped for sign -1);
speed_pos = speed_neg = velocity (URDF holds one speed); effort is ignored. A URDF's axes need
not be unit vectors: they are normalised (also for the prismatic joint, whose motion is then
q_ext along the unit axis).

Rounding: adding a zero offset rounds, so a boom or jib limit within 1e-12 rad of the model's
bounds (±π for the boom, 0 and π for the jib) is put exactly on the bound.

Security: a URDF needs no DTD, so one is refused. A first pass with expat (parameter entities
never parsed, stopped at the document type declaration, before any entity is declared, let alone
expanded) finds a real ``<!DOCTYPE`` (not one inside a comment or CDATA, which a text search
would also find); so entity expansion ("billion laughs") and external entities cannot happen.
The lxml parser that builds the tree is also configured not to load DTDs, resolve entities or
use the network, and its result is checked for a DTD once more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np

from boomtool.adapters.io.files import read_text
from boomtool.adapters.io.mapping import check_joint_ranges
from boomtool.adapters.io.reader import Reader, text_rule
from boomtool.core.errors import NO_VALUE, Problem, SpecError
from boomtool.core.spec import (
    JOINT_NAMES,
    BoomSpec,
    ControlSpec,
    Geometry,
    JointKind,
    JointSpec,
    Metadata,
)

if TYPE_CHECKING:
    from lxml import etree

#: Largest angle [rad] by which an axis may miss its required direction (vertical, horizontal,
#: parallel, in the plane): 1e-5 rad is 0.1 mm over 10 m, and lets rpy="1.5708 0 0" pass.
AXIS_TOL = 1e-5
#: Shortest boom length [m] (the jib joint must lie away from the boom joint).
OFFSET_TOL = 1e-3
#: Lengths smaller than this [m] read as 0: the rounding noise of composed transforms, and
#: below the smallest plausible non-zero length (units.PLAUSIBLE, 1 µm) a YAML may hold.
ROUNDING = 1e-6
#: The limits [rad] of a slew imported from a continuous joint: ±5 turns, unlimited in practice
#: (a 300 s cycle budget at 0.5 rad/s turns 24 rad < 31.4 rad) and inside the plausible range.
CONTINUOUS_LIMIT = 10 * math.pi

#: (role, URDF joint type) in chain order from the base.
ROLES: tuple[tuple[str, str], ...] = (
    ("slew", "revolute"), ("boom", "revolute"), ("jib", "revolute"), ("extension", "prismatic"),
)
_ORDINAL = ("1st", "2nd", "3rd", "4th")


@dataclass(frozen=True)
class UrdfBoom:
    """What a URDF holds of a boom: robot name, geometry [m] and joint limits (SI, paper
    convention, with zero offsets; speeds symmetric); notes say which chain was read, which
    joints were ignored and folded."""

    name: str
    geometry: Geometry
    joints: dict[str, JointSpec]
    notes: tuple[str, ...] = ()


# ----------------------------------------------------------------------------- reading

def read_urdf(path: Path, base_link: str | None = None, tip_link: str | None = None,
              where: str = "") -> UrdfBoom:
    """Read a boom from a URDF file; :class:`SpecError` listing every problem found.

    base_link, tip_link: the links where the boom's chain starts and ends (None: the root link,
    and the chain's end found from the tree). where: how the caller names them in messages
    ("--" for the command line's ``--base-link``, "geometry." for the YAML keys; default
    ``base_link``/``tip_link``).
    """
    path = Path(path)
    source = str(path)
    if path.suffix.lower() == ".xacro":
        raise SpecError([_xacro_problem(source, path.name)])
    text = read_text(path)
    root = _parse_xml(text, source, path.name)
    reader = Reader(source)
    name, links, joints = _parse_elements(root, reader)
    if reader.problems:
        raise SpecError(reader.problems)
    selected = _select_chain(links, joints, reader, base_link, tip_link, where)
    if reader.problems or selected is None:
        raise SpecError(reader.problems)
    chain, notes = selected
    movable = _assign_roles(chain, reader, tip_link is None)
    if reader.problems or movable is None:
        raise SpecError(reader.problems)
    boom = _build_boom(name, chain, movable, reader, notes)
    if reader.problems or boom is None:
        raise SpecError(reader.problems)
    return boom


def load_urdf_spec(path: Path, base_link: str | None = None,
                   tip_link: str | None = None) -> BoomSpec:
    """A spec from a URDF alone: metadata name = robot name, no lift, schedule or cycles."""
    boom = read_urdf(path, base_link, tip_link)
    return BoomSpec(metadata=Metadata(name=boom.name), geometry=boom.geometry,
                    joints=dict(boom.joints), control=ControlSpec())


def _xacro_problem(source: str, filename: str) -> Problem:
    target = filename[:-len(".xacro")] if filename.endswith(".xacro") else filename
    if not target.endswith(".urdf"):
        target = Path(target).stem + ".urdf"
    return Problem(source, "", NO_VALUE,
                   f"is a xacro file (macros, not yet a URDF): run xacro first, e.g. "
                   f"`xacro {filename} > {target}`, and give boomtool the URDF it writes")


def _xml_parser() -> etree.XMLParser:
    """A strict lxml parser that never loads a DTD, resolves an entity or touches the network."""
    from lxml import etree

    return etree.XMLParser(resolve_entities=False, load_dtd=False, no_network=True,
                           dtd_validation=False, huge_tree=False, remove_comments=True,
                           remove_pis=True, recover=False, encoding="utf-8")


class _DoctypeFound(Exception):
    def __init__(self, line: int):
        self.line = line


def _refuse_dtd(data: bytes, source: str) -> None:
    """SpecError if ``data`` has a document type declaration (found by expat, which stops there:
    no entity is declared or expanded); malformed XML is left to lxml to report."""
    from xml.parsers import expat

    parser = expat.ParserCreate()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)

    def found(*_: object) -> None:
        raise _DoctypeFound(parser.CurrentLineNumber)

    parser.StartDoctypeDeclHandler = found
    parser.EntityDeclHandler = found
    try:
        parser.Parse(data, True)
    except _DoctypeFound as exc:
        raise SpecError([Problem(source, f"line {exc.line}", "<!DOCTYPE",
                                 "a URDF must not contain a DOCTYPE or ENTITY declaration "
                                 "(refused before any entity is declared: entities could "
                                 "expand without bound or read other files)")]) from None
    except expat.ExpatError:
        return  # malformed XML: _parse_xml's lxml pass reports it with its line


def _is_xacro(root: etree._Element) -> bool:
    """True if the document declares the xacro namespace or uses an element from it."""
    if any("xacro" in (uri or "") for uri in root.nsmap.values()):
        return True
    return any(isinstance(el.tag, str) and "xacro" in el.tag.partition("}")[0]
               for el in root.iter())


def _parse_xml(text: str, source: str, filename: str = "boom.urdf") -> etree._Element:
    """The root element of ``text``; refuses any DTD (first pass), malformed XML (lxml) and
    xacro documents."""
    from lxml import etree

    _refuse_dtd(text.encode("utf-8"), source)
    try:
        root = etree.fromstring(text.encode("utf-8"), _xml_parser())
    except etree.XMLSyntaxError as exc:
        if "xacro" in str(exc.msg):  # e.g. "Namespace prefix xacro on macro is not defined"
            raise SpecError([_xacro_problem(source, filename)]) from None
        line, column = exc.position if exc.position else (0, 0)
        where = f"line {line}, column {column}" if line else ""
        raise SpecError([Problem(source, where, NO_VALUE, f"malformed XML: {exc.msg}")]) from None
    tree = root.getroottree()
    if tree.docinfo.doctype or tree.docinfo.internalDTD is not None:
        raise SpecError([Problem(source, "", NO_VALUE,
                                 "a URDF must not contain a DOCTYPE or ENTITY declaration")])
    if _is_xacro(root):
        raise SpecError([_xacro_problem(source, filename)])
    return root


@dataclass(frozen=True)
class _Limit:
    """A URDF ``<limit>``: positions [rad or m] and speed [rad/s or m/s]; None where absent."""

    lower: float | None
    upper: float | None
    velocity: float | None


@dataclass
class _Joint:
    """One URDF joint: origin 4x4 (identity if absent), axis unit (zero if given as zero)."""

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    axis_raw: list[float]
    limit: _Limit | None
    mimic: str | None

    @property
    def movable(self) -> bool:
        return self.type != "fixed"


#: The joint types of the URDF format.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


def _label(kind: str, element: etree._Element, index: int) -> str:
    name = element.get("name")
    return f"{kind}[{name}]" if name else f"{kind}[#{index + 1}]"


def _numbers(reader: Reader, element: etree._Element | None, attr: str, path: str,
             count: int) -> list[float] | None:
    """``count`` finite numbers separated by spaces in ``element.attr`` (None if absent)."""
    if element is None or element.get(attr) is None:
        return None
    text = element.get(attr) or ""
    full = f"{path}.{attr}"
    what = "a number" if count == 1 else f"{count} numbers separated by spaces"
    try:
        values = [float(x) for x in text.split()]
    except ValueError:
        reader.problem(full, text, f"must be {what}")
        return None
    if len(values) != count:
        reader.problem(full, text, f"must be {what}")
        return None
    if not all(math.isfinite(v) for v in values):
        reader.problem(full, text, "must be finite numbers (no NaN or infinity)")
        return None
    return values


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw [rad]: R = Rz(yaw) Ry(pitch) Rx(roll), shape (3, 3)."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(xyz: list[float] | None, rpy: list[float] | None) -> np.ndarray:
    """4x4 pose of ``<origin xyz rpy>`` (URDF defaults 0)."""
    out = np.eye(4)
    out[:3, :3] = rpy_matrix(*(rpy or (0.0, 0.0, 0.0)))
    out[:3, 3] = xyz or (0.0, 0.0, 0.0)
    return out


def _parse_elements(root: etree._Element, reader: Reader
                    ) -> tuple[str, list[str], list[_Joint]]:
    """The robot name, link names and joints, parsed from the XML; problems to ``reader``."""
    if not isinstance(root.tag, str) or root.tag != "robot":
        reader.problem("", f"<{root.tag}>", "the root element must be <robot>")
        return "", [], []
    name = root.get("name")
    if name is None or not name.strip():
        reader.problem("robot.name", NO_VALUE if name is None else name,
                       "is required: <robot name=\"...\">")
    elif (rule := text_rule(name)) is not None:
        reader.problem("robot.name", name, rule)
    links: list[str] = []
    for i, element in enumerate(root.findall("link")):
        label = _label("link", element, i)
        link_name = element.get("name")
        if not link_name:
            reader.problem(f"{label}.name", NO_VALUE, "is required")
        elif link_name in links:
            reader.problem(f"{label}.name", link_name, "link names must be unique")
        else:
            links.append(link_name)
    joints: list[_Joint] = []
    seen: set[str] = set()
    for i, element in enumerate(root.findall("joint")):
        joint = _parse_joint(element, _label("joint", element, i), seen, reader)
        if joint is not None:
            joints.append(joint)
    return name or "", links, joints


def _parse_joint(element: etree._Element, label: str, seen: set[str],
                 reader: Reader) -> _Joint | None:
    """One ``<joint>`` (URDF defaults: origin identity, axis 1 0 0); None on a problem."""
    n_before = len(reader.problems)
    joint_name = element.get("name")
    if not joint_name:
        reader.problem(f"{label}.name", NO_VALUE, "is required")
    elif joint_name in seen:
        reader.problem(f"{label}.name", joint_name, "joint names must be unique")
    seen.add(joint_name or "")
    kind = element.get("type")
    if kind is None:
        reader.problem(f"{label}.type", NO_VALUE, "is required")
    elif kind not in JOINT_TYPES:
        reader.problem(f"{label}.type", kind, f"must be one of {', '.join(JOINT_TYPES)}")
    ends: dict[str, str] = {}
    for tag in ("parent", "child"):
        sub = element.find(tag)
        if sub is None or not sub.get("link"):
            reader.problem(f"{label}.{tag}", NO_VALUE, f"is required: <{tag} link=\"...\"/>")
        else:
            ends[tag] = sub.get("link") or ""
    origin = element.find("origin")
    xyz = _numbers(reader, origin, "xyz", f"{label}.origin", 3)
    rpy = _numbers(reader, origin, "rpy", f"{label}.origin", 3)
    axis_raw = _numbers(reader, element.find("axis"), "xyz", f"{label}.axis", 3)
    limit_el = element.find("limit")
    values = {attr: _numbers(reader, limit_el, attr, f"{label}.limit", 1)
              for attr in ("lower", "upper", "velocity", "effort")}
    mimic_el = element.find("mimic")
    mimic = None if mimic_el is None else (mimic_el.get("joint") or NO_VALUE)
    if len(reader.problems) > n_before:
        return None
    if axis_raw is None:
        axis_raw = [1.0, 0.0, 0.0]  # the URDF default axis
    axis = np.asarray(axis_raw, dtype=float)
    norm = float(np.linalg.norm(axis))
    limit = None if limit_el is None else _Limit(
        *(None if values[a] is None else values[a][0]  # type: ignore[index]
          for a in ("lower", "upper", "velocity")))
    return _Joint(name=joint_name or "", type=kind or "", parent=ends["parent"],
                  child=ends["child"], origin=_origin(xyz, rpy),
                  axis=axis / norm if norm > 1e-12 else np.zeros(3), axis_raw=axis_raw,
                  limit=limit, mimic=str(mimic) if mimic is not None else None)


# ----------------------------------------------------------------------------- the chain

def _select_chain(links: list[str], joints: list[_Joint], reader: Reader,
                  base_link: str | None, tip_link: str | None, where: str
                  ) -> tuple[list[_Joint], list[str]] | None:
    """The joints from the base link to the tip link, in order, and notes on what is ignored.

    Without ``tip_link`` the chain runs from the base down while the tree does not branch (a
    branch is reported with the candidate chains); joints not on the chain are ignored.
    """
    known = set(links)
    parent_joint: dict[str, _Joint] = {}
    children: dict[str, list[_Joint]] = {link: [] for link in links}
    for joint in joints:
        label = f"joint[{joint.name}]"
        for tag, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in known:
                reader.problem(f"{label}.{tag}", link, "names no <link> of this robot")
        if joint.parent == joint.child:
            reader.problem(f"{label}.child", joint.child, "must differ from the parent link")
        if joint.child in parent_joint:
            reader.problem(f"link[{joint.child}]", [parent_joint[joint.child].name, joint.name],
                           "is the child of two joints; each link has at most one parent")
        parent_joint.setdefault(joint.child, joint)
        if joint.parent in children:
            children[joint.parent].append(joint)
    if reader.problems:
        return None
    if not links:
        reader.problem("robot", NO_VALUE, "has no <link>: the boom needs a chain of links")
        return None
    keys = {end: f"--{end}-link" if where == "--" else f"{where}{end}_link"
            for end in ("base", "tip")}
    for key, given in (("base", base_link), ("tip", tip_link)):
        if given is not None and given not in known:
            reader.problem(keys[key], given, f"names no <link> of this robot "
                                            f"(links: {_names(links)})")
    if reader.problems:
        return None
    if base_link is None:
        roots = [link for link in links if link not in parent_joint]
        if len(roots) != 1:
            reader.problem("robot", roots, "must have exactly one root link (a link that is no "
                                           "joint's child)")
            return None
        base_link = roots[0]
    chain: list[_Joint] = []
    if tip_link is not None:
        link = tip_link
        while link != base_link:
            if link not in parent_joint:
                reader.problem(keys["tip"], tip_link,
                               f"is not below the base link {base_link!r} in the tree "
                               f"(the chain runs from the base link down to the tip link)")
                return None
            chain.insert(0, parent_joint[link])
            link = parent_joint[link].parent
        if not chain:
            reader.problem(keys["tip"], tip_link, "must differ from the base link")
            return None
    else:
        link = base_link
        while children[link]:
            if len(children[link]) > 1:
                reader.problem(f"link[{link}]", [j.name for j in children[link]],
                               "branches into several joints: give the boom's chain with "
                               "--base-link/--tip-link (or geometry.base_link/tip_link); "
                               + _candidates(joints, parent_joint, base_link))
                return None
            chain.append(children[link][0])
            link = chain[-1].child
    on_chain = {j.name for j in chain}
    tip = chain[-1].child if chain else base_link
    after = [j.name for j in _below(tip, children)]
    rest = [j.name for j in joints if j.name not in on_chain and j.name not in set(after)]
    notes = [f"chain: {base_link} -> {tip} ({', '.join(j.name for j in chain)})"]
    if after:
        notes.append(f"ignored after the tip link {tip!r}: {', '.join(after)}")
    if rest:
        notes.append(f"ignored elsewhere in the tree: {', '.join(rest)}")
    return chain, notes


def _names(items: list[str], most: int = 12) -> str:
    shown = ", ".join(items[:most])
    return shown + (f", ... ({len(items)} in all)" if len(items) > most else "")


def _below(link: str, children: dict[str, list[_Joint]]) -> list[_Joint]:
    """Every joint in the subtree under ``link``, depth first in file order."""
    out: list[_Joint] = []
    for joint in children.get(link, []):
        out.append(joint)
        out.extend(_below(joint.child, children))
    return out


def _candidates(joints: list[_Joint], parent_joint: dict[str, _Joint], base_link: str) -> str:
    """Text naming the chains below ``base_link`` that fit slew, boom, jib, extension: for each
    prismatic joint, the three movable joints above it must be revolute (the first may be
    continuous); base = the slew joint's parent link, tip = the prismatic joint's child."""
    found = []
    for joint in joints:
        if joint.type != "prismatic":
            continue
        movable = [joint]
        link = joint.parent
        while len(movable) < 4 and link in parent_joint and link != base_link:
            above = parent_joint[link]
            if above.movable:
                movable.append(above)
            link = above.parent
        if _fits(movable[::-1]):
            found.append(f"base {movable[-1].parent!r}, tip {joint.child!r} "
                         f"({', '.join(j.name for j in reversed(movable))})")
    if not found:
        return ("no chain in this tree has a slew, boom, jib (revolute) and extension "
                "(prismatic) in a row")
    return "candidate chains: " + "; ".join(found)


def _fits(movable: list[_Joint]) -> bool:
    """True if these joints (from the base) are of the types of slew, boom, jib, extension."""
    kinds = [j.type for j in movable]
    return len(kinds) == len(ROLES) and kinds[0] in ("revolute", "continuous") \
        and kinds[1:] == ["revolute", "revolute", "prismatic"]


def _assign_roles(chain: list[_Joint], reader: Reader,
                  tip_found: bool) -> dict[str, _Joint] | None:
    """Movable joints by order from the base: slew (revolute or continuous), boom, jib
    (revolute), extension (prismatic); mimic joints refused."""
    # Every non-fixed joint counts as movable, so a floating or planar joint is reported
    # either as the wrong type for its role or as an extra movable joint.
    movable = [j for j in chain if j.movable]
    if len(movable) > len(ROLES) and _fits(movable[-len(ROLES):]):
        first = movable[-len(ROLES)]
        reader.problem("robot", [j.name for j in movable],
                       f"the chain has {len(movable)} movable joints; boomtool's boom has four "
                       f"(slew, boom, jib, extension): to start the chain at the slew "
                       f"{first.name!r} give --base-link {first.parent} (or geometry.base_link)")
        return None
    for i, joint in enumerate(movable):
        label = f"joint[{joint.name}]"
        if i >= len(ROLES):
            if i == len(ROLES):
                hint = (f"; to ignore the joints after the extension give --tip-link "
                        f"{movable[3].child} (or geometry.tip_link)"
                        if tip_found and movable[3].type == "prismatic" else "")
                reader.problem(label, joint.type,
                               f"extra movable joint: the chain already has slew, boom, jib "
                               f"and extension ({', '.join(j.name for j in movable[:4])}) "
                               f"before it; boomtool's boom has exactly these four movable "
                               f"joints{hint}")
            continue
        role, kind = ROLES[i]
        allowed = (kind, "continuous") if role == "slew" else (kind,)
        if joint.type not in allowed:
            extra = (" (a continuous joint has no position limits; only the slew may be "
                     "continuous)" if joint.type == "continuous" else "")
            reader.problem(f"{label}.type", joint.type,
                           f"the {_ORDINAL[i]} movable joint from the base is the {role} "
                           f"and must be {' or '.join(allowed)}{extra}")
        if joint.mimic is not None:
            reader.problem(f"{label}.mimic", joint.mimic,
                           f"the {role} joint must be independent: a <mimic> joint (its "
                           f"position follows another joint's) is not supported; remove "
                           f"<mimic> or choose another chain")
    if len(movable) < len(ROLES):
        missing = [role for role, _ in ROLES[len(movable):]]
        reader.problem("robot", [j.name for j in movable],
                       f"missing movable joint: the chain has {len(movable)} "
                       f"movable joints but needs slew, boom, jib (revolute) and extension "
                       f"(prismatic) in that order; missing: {', '.join(missing)}")
    if reader.problems:
        return None
    return {role: joint for (role, _), joint in zip(ROLES, movable, strict=False)}


def _angle_between(a: np.ndarray, b: np.ndarray) -> float:
    """Angle [rad] between unit vectors a and b (accurate near 0 and π)."""
    return float(2.0 * math.atan2(np.linalg.norm(a - b), np.linalg.norm(a + b)))


def _vec(v: np.ndarray) -> list[float]:
    return [round(float(x), 9) + 0.0 for x in v]


def _axis_problem(reader: Reader, joint: _Joint, world_axis: np.ndarray, rule: str) -> None:
    """A problem at ``joint[name].axis`` with the axis as written; the rule adds the axis's
    direction in the base frame when the joint's origin rotates it."""
    written = np.asarray(joint.axis_raw, float)
    norm = float(np.linalg.norm(written))
    if not (norm > 0 and np.allclose(written / norm, world_axis, atol=1e-9)):
        rule += f" (this axis is {_vec(world_axis)} in the base link's frame)"
    reader.problem(f"joint[{joint.name}].axis", joint.axis_raw, rule)


def _clean(value: object) -> float:
    """Lengths below ``ROUNDING`` are composition noise: exactly 0 (so has_offsets is False)."""
    number = float(value)  # type: ignore[arg-type]
    return 0.0 if abs(number) < ROUNDING else number + 0.0


class _Plane:
    """The arm's plane for the model's boom axis ``axis`` (unit, horizontal): outward
    e_r = axis × ẑ, and the boom's and jib's zero offsets [rad] (angles from the vertical toward
    e_r) of the boom line ``boom_vec`` (boom joint to jib joint) and the jib direction ``u``."""

    def __init__(self, axis: np.ndarray, u: np.ndarray, boom_vec: np.ndarray):
        z_hat = np.array([0.0, 0.0, 1.0])
        self.axis = axis
        e_r = np.cross(axis, z_hat)
        self.e_r = e_r / np.linalg.norm(e_r)

        def angle(v: np.ndarray) -> float:
            return math.atan2(float(v @ self.e_r), float(v @ z_hat))

        self.off_boom = angle(boom_vec)
        self.off_jib = math.remainder(angle(u) - self.off_boom, 2 * math.pi)


def _model_limits(lower: float, upper: float, sign: int, offset: float) -> tuple[float, float]:
    """Limits in boomtool's convention of URDF limits: position = sign × value + offset."""
    if sign > 0:
        return lower + offset, upper + offset
    return -upper + offset, -lower + offset


def _fits_jib(limit: _Limit | None, sign: int, offset: float) -> bool:
    """True if the jib's URDF limits, read with ``sign`` and ``offset``, lie within 0..π (after
    the rounding snap); False without both limits."""
    if limit is None or limit.lower is None or limit.upper is None:
        return False
    bounds = _MODEL_BOUNDS["jib"]
    lower, upper = (_snap(v, bounds) for v in _model_limits(limit.lower, limit.upper, sign,
                                                              offset))
    return bounds[0] <= lower and upper <= bounds[1]


def _build_boom(name: str, chain: list[_Joint], roles: dict[str, _Joint],
                reader: Reader, notes: list[str]) -> UrdfBoom | None:
    """Geometry and joints from the chain at all joint values 0 (see the module docstring)."""
    # Poses in the base frame at q = 0: joint frame F = parent pose @ origin; the child link's
    # pose equals F because every joint motion is the identity at q = 0.
    pose = np.eye(4)
    frame: dict[str, np.ndarray] = {}
    for joint in chain:
        pose = pose @ joint.origin
        frame[joint.name] = pose
    index = {j.name: i for i, j in enumerate(chain)}
    axis = {role: frame[j.name][:3, :3] @ j.axis for role, j in roles.items()}

    def offset(role: str, to: str | None) -> np.ndarray:
        """Base-frame vector from joint ``role`` to joint ``to`` (None: the tip), chained from
        ``role``'s frame (origins only), so that 1.9 + 3.0 - 1.9 comes out as exactly 3.0."""
        start = index[roles[role].name]
        stop = len(chain) if to is None else index[roles[to].name] + 1
        rel = np.eye(4)
        for joint in chain[start + 1:stop]:
            rel = rel @ joint.origin
        return frame[roles[role].name][:3, :3] @ rel[:3, 3]

    label = {role: f"joint[{j.name}]" for role, j in roles.items()}
    z_hat = np.array([0.0, 0.0, 1.0])
    n_before = len(reader.problems)
    for role, joint in roles.items():
        if not np.any(joint.axis):
            reader.problem(f"{label[role]}.axis", joint.axis_raw, "must not be the zero vector")
    if len(reader.problems) > n_before:
        return None

    # Slew: vertical; pointing down (clockwise seen from above) is a reading sign of -1.
    a_slew = axis["slew"]
    signs = {"slew": 1, "boom": 1, "jib": 1, "extension": 1}
    if _angle_between(a_slew, -z_hat) <= AXIS_TOL:
        signs["slew"] = -1
    elif _angle_between(a_slew, z_hat) > AXIS_TOL:
        _axis_problem(reader, roles["slew"], a_slew,
                      "the slew axis must be vertical (+z or -z in the base link's frame); a "
                      "tilted slew axis is not in boomtool's model")
        return None  # every later rule is relative to the vertical: they would only echo this

    a_boom = axis["boom"] / np.linalg.norm(axis["boom"])
    if abs(math.pi / 2 - _angle_between(a_boom, z_hat)) > AXIS_TOL:
        _axis_problem(reader, roles["boom"], axis["boom"],
                      "the boom axis must be horizontal (perpendicular to the slew axis); a "
                      "tilted boom axis is not in boomtool's model")
    a_jib = axis["jib"]
    jib_sense = 1  # the jib axis's sense relative to the boom's
    if _angle_between(a_jib, -a_boom) <= AXIS_TOL:
        jib_sense = -1
    elif _angle_between(a_jib, a_boom) > AXIS_TOL:
        _axis_problem(reader, roles["jib"], a_jib,
                      f"the jib axis must be parallel to the boom axis "
                      f"{_vec(a_boom)} (base frame) and horizontal")
    a_ext = axis["extension"]
    if abs(math.pi / 2 - _angle_between(a_ext, a_boom)) > AXIS_TOL:
        _axis_problem(reader, roles["extension"], a_ext,
                      "the extension axis must lie in the boom's plane of motion "
                      "(perpendicular to the boom and jib axes); a tilted extension is not in "
                      "boomtool's model")
    if len(reader.problems) > n_before:
        return None

    column = offset("slew", "boom")
    boom_vec = offset("boom", "jib")
    jib_vec = offset("jib", "extension")
    tip_vec = offset("extension", None)
    # The extension's sense: the jib runs from its joint out to the extension joint, so an
    # axis pointing back toward the jib joint reads with sign -1.
    u = a_ext / np.linalg.norm(a_ext)  # the jib's (and the extension's) direction
    if float(jib_vec @ u) < 0:
        signs["extension"] = -1
        u = -u
    # The boom axis's sense picks which side is "outward" (a rotation by +θ about the model's
    # axis a turns ẑ toward e_r = a × ẑ, the paper's sense). Of the two, the one that puts the
    # jib's range inside boomtool's 0..π (the jib folds one way) is boomtool's: the other is
    # the same crane with the boom and jib readings counted the other way (sign -1).
    plane, flipped = _Plane(a_boom, u, boom_vec), _Plane(-a_boom, u, boom_vec)
    if not _fits_jib(roles["jib"].limit, jib_sense, plane.off_jib) \
            and _fits_jib(roles["jib"].limit, -jib_sense, flipped.off_jib):
        signs["boom"], plane = -1, flipped
    signs["jib"] = signs["boom"] * jib_sense
    a_model, e_r = plane.axis, plane.e_r

    off_slew = math.atan2(float(e_r[1]), float(e_r[0]))
    n = np.cross(u, a_model)
    d0 = _clean(column @ z_hat)
    if d0 < 0:
        reader.problem(f"{label['boom']}.origin", _vec(column),
                       f"the boom joint lies {-d0:.6g} m below the slew joint; the column "
                       f"height d0 must not be negative")
    # Everything along the boom axis shifts the arm's plane sideways (lateral offset).
    lateral = sum(float(v @ a_model) for v in (column, boom_vec, jib_vec, tip_vec))
    d1 = float(math.hypot(boom_vec @ e_r, boom_vec @ z_hat))
    if d1 < OFFSET_TOL:
        reader.problem(f"{label['jib']}.origin", _vec(boom_vec),
                       "the jib joint must lie away from the boom joint (boom length > 0)")
    d2 = float(jib_vec @ u)
    if d2 <= 0:
        reader.problem(f"{label['extension']}.origin", _vec(jib_vec),
                       f"the extension joint must lie out along the jib from the jib joint "
                       f"(jib length d2 = {d2:.6g} m must be > 0)")
    if len(reader.problems) > n_before:
        return None
    geometry = Geometry(column_height=d0, boom_length=d1, jib_length=d2,
                        pivot_offset=_clean(column @ e_r), lateral_offset=_clean(lateral),
                        extension_offset=_clean(jib_vec @ n), tool_normal=_clean(tip_vec @ n))
    offsets = {"slew": off_slew, "boom": plane.off_boom, "jib": plane.off_jib,
               "extension": float(tip_vec @ u)}
    joints = _read_limits(roles, offsets, signs, reader, notes)
    if joints is None:
        return None
    _check_ranges(reader, joints, geometry, roles)
    if len(reader.problems) > n_before:
        return None
    folded = [j.name for j in chain if not j.movable]
    if folded:
        notes.append(f"fixed joints folded into the geometry: {', '.join(folded)}")
    return UrdfBoom(name=name, geometry=geometry, joints=joints, notes=tuple(notes))


#: The angle bounds that mapping.check_joint_ranges enforces [rad].
_MODEL_BOUNDS = {"boom": (-math.pi, math.pi), "jib": (0.0, math.pi)}
#: Adding a zero offset rounds; a limit this close outside a model bound is snapped onto it [rad].
_SNAP_TOL = 1e-12


def _snap(value: float, bounds: tuple[float, float]) -> float:
    for bound in bounds:
        if abs(value - bound) <= _SNAP_TOL:
            return bound
    return value


def is_unlimited(joint: JointSpec) -> bool:
    """True for a slew imported from a continuous joint (limits exactly ±CONTINUOUS_LIMIT)."""
    return joint.name == "slew" and (joint.lower, joint.upper) == (-CONTINUOUS_LIMIT,
                                                                   CONTINUOUS_LIMIT)


def _read_limits(roles: dict[str, _Joint], offsets: dict[str, float], signs: dict[str, int],
                 reader: Reader, notes: list[str]) -> dict[str, JointSpec] | None:
    """JointSpecs in the paper convention: position = sign × URDF value + zero offset. A
    continuous slew gets the limits ±CONTINUOUS_LIMIT."""
    joints: dict[str, JointSpec] = {}
    n_before = len(reader.problems)
    for role, kind in ROLES:
        joint = roles[role]
        path = f"joint[{joint.name}].limit"
        limit = joint.limit
        continuous = joint.type == "continuous"
        needed = ("velocity",) if continuous else ("lower", "upper", "velocity")
        if limit is None:
            reader.problem(path, NO_VALUE, f"is required: the {role} joint needs <limit "
                           + ("velocity=...>" if continuous
                              else "lower=... upper=... velocity=...>"))
            continue
        values: dict[str, float | None] = {}
        for attr in needed:
            value = getattr(limit, attr)
            if value is None:
                reader.problem(f"{path}.{attr}", NO_VALUE, f"is required on the {role} joint")
            values[attr] = value
        if any(v is None for v in values.values()):
            continue
        velocity = float(values["velocity"])  # type: ignore[arg-type]
        if continuous:
            lower, upper = -CONTINUOUS_LIMIT, CONTINUOUS_LIMIT
        else:
            lower, upper = float(values["lower"]), float(values["upper"])  # type: ignore[arg-type]
        if velocity <= 0:
            reader.problem(f"{path}.velocity", velocity, "must be greater than zero")
        if lower >= upper:
            reader.problem(f"{path}.lower", lower, f"must be less than upper ({upper:g})")
        if len(reader.problems) > n_before:
            continue
        offset, sign = offsets[role], signs[role]
        if not continuous:
            lower, upper = _model_limits(lower, upper, sign, offset)
        bounds = _MODEL_BOUNDS.get(role)
        if bounds is not None:
            lower, upper = _snap(lower, bounds), _snap(upper, bounds)
        joints[role] = JointSpec(name=role, kind=cast(JointKind, kind), lower=lower, upper=upper,
                                 speed_pos=velocity, speed_neg=velocity, zero_offset=offset,
                                 reading_sign=sign)
        if continuous:
            notes.append(f"continuous slew {joint.name!r}: unlimited, represented by the "
                         f"limits ±{math.degrees(CONTINUOUS_LIMIT):g} deg")
    if len(reader.problems) > n_before:
        return None
    flipped = [roles[role].name for role, _ in ROLES if signs[role] < 0]
    if flipped:
        notes.append(f"reading sign -1 (the URDF axis turns the other way from boomtool's "
                     f"convention): {', '.join(flipped)}")
    return joints


def _check_ranges(reader: Reader, joints: dict[str, JointSpec], geometry: Geometry,
                  roles: dict[str, _Joint]) -> None:
    """mapping.check_joint_ranges, with its paths turned into this URDF's joint names."""
    scratch = Reader(reader.source)
    check_joint_ranges(scratch, joints, geometry, "")
    for problem in scratch.problems:
        role, _, rest = problem.path.partition(".")
        joint = roles[role]
        path = f"joint[{joint.name}].limit" + (".lower" if rest.startswith("lower") else "")
        offset, sign = joints[role].zero_offset, joints[role].reading_sign
        note = (f" (limits in boomtool's convention: {'-' if sign < 0 else ''}URDF value + "
                f"zero offset {offset:.6g} {'m' if role == 'extension' else 'rad'})")
        if role == "jib":
            note += ("; read either way round (the boom and jib axes' sense) the jib's range "
                     "does not fit: boomtool's jib folds one way only, from in line with the "
                     "boom")
        reader.problem(path, problem.value, problem.rule + note)


# ----------------------------------------------------------------------------- writing

def _num(value: float) -> str:
    """Shortest text that reads back as the same float; no '-0.0'."""
    value = float(value) + 0.0
    if value == int(value) and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def _nums(*values: float) -> str:
    return " ".join(_num(v) for v in values)


def _comment_text(text: str) -> str:
    """Text safe inside an XML comment: no '--' (and so no '-->'), not ending in '-'."""
    while "--" in text:
        text = text.replace("--", "- -")
    return text + " " if text.endswith("-") else text


def _header(spec: BoomSpec) -> list[str]:
    """The comment lines at the top of a written URDF: what it lacks and how to read it."""
    geo = spec.geometry
    slew, boom, jib, ext = (spec.joints[name] for name in JOINT_NAMES)

    def speed_note(joint: JointSpec, unit: str) -> str:
        if joint.symmetric:
            return f"{joint.name} {joint.speed_pos:.6g} {unit}"
        return (f"{joint.name} +{joint.speed_pos:.6g}/-{joint.speed_neg:.6g} {unit} "
                f"(written: {min(joint.speed_pos, joint.speed_neg):.6g})")

    lost = [
        "direction-dependent speeds (velocity is min(speed_pos, speed_neg)): "
        + ", ".join(speed_note(j, "m/s" if j.kind == "prismatic" else "rad/s")
                    for j in (slew, boom, jib, ext)),
        "acceleration limits and braking zones",
        "lift data (cylinders, torque curves, masses, tool mass); effort is written as 0",
        "the d3 schedule, the work cycles, the control settings and metadata other than the name",
    ]
    if geo.jib_joint_offset:
        lost.append(f"the jib joint offset {geo.jib_joint_offset:.6g} m as such: a URDF has no "
                    f"boom line, so it reads back folded into the boom length and the boom "
                    f"and jib zero offsets (the same motion)")
    if geo.tool_along:
        lost.append(f"the tool point's {geo.tool_along:.6g} m along the jib as such: it reads "
                    f"back as part of the extension's zero offset (the same motion)")
    return [
        f"Written by boomtool from the spec {spec.name!r}.",
        "URDF cannot hold, so this file lacks:",
        *[f"  - {item}" for item in lost],
        "Keep the YAML spec as the master and point to this file with geometry: {urdf: ...}.",
        "boomtool position = " + ("reading sign × " if any(
            j.reading_sign != 1 for j in (slew, boom, jib, ext)) else "")
        + "URDF joint value + zero offset; zero offsets here: "
        + ", ".join(f"{j.name} {j.zero_offset:.12g} {'m' if j.kind == 'prismatic' else 'rad'}"
                    for j in (slew, boom, jib, ext)) + "."
        + _signs_note(slew, boom, jib, ext),
        "Boom and jib angles in boomtool are from the vertical and relative to the main boom.",
        "Link frames: z along each link, y the boom and jib axis (the arm's plane is x-z).",
    ]


def _signs_note(*joints: JointSpec) -> str:
    """' Reading signs -1 (axes reversed here): boom, jib.' or '' when every sign is +1."""
    flipped = [j.name for j in joints if j.reading_sign != 1]
    return f" Reading sign -1 (axis reversed here): {', '.join(flipped)}." if flipped else ""


def spec_to_urdf(spec: BoomSpec) -> str:
    """URDF text of the spec's geometry and joint limits; the same spec gives the same bytes.

    Link frames: z along each link (column up, boom, jib, extension), y the boom and jib axis,
    x = −n (n the link's normal). Zero offsets go into the link poses: the slew offset as the
    slew joint's yaw, the boom and jib offsets as pitch of their joints' origins, the extension
    offset as the tip's distance beyond the extension joint frame. Offsets go into the
    origins: the pivot (pivot, lateral, column height) in the column frame, the jib joint at
    (−jib_joint_offset, 0, d1) in the boom frame, the extension joint at (−extension_offset,
    0, d2) in the jib frame, the tip at (−tool_normal, 0, zero offset + tool_along). A slew
    with limits ±CONTINUOUS_LIMIT is written as a continuous joint. A joint with reading_sign
    -1 gets its axis reversed and its limits negated and swapped (the reader reads it back).
    """
    from xml.etree import ElementTree as ET

    geo = spec.geometry
    slew, boom, jib, ext = (spec.joints[name] for name in JOINT_NAMES)
    robot = ET.Element("robot", {"name": spec.name})
    robot.append(ET.Comment("\n" + "\n".join(f"  {_comment_text(line)}"
                                             for line in _header(spec)) + "\n"))

    def link(name: str, length: float = 0.0, radius: float = 0.0, start: float = 0.0) -> None:
        element = ET.SubElement(robot, "link", {"name": name})
        if length <= 0:
            return
        visual = ET.SubElement(element, "visual")
        ET.SubElement(visual, "origin", {"xyz": _nums(0, 0, start + length / 2), "rpy": "0 0 0"})
        shape = ET.SubElement(visual, "geometry")
        ET.SubElement(shape, "cylinder", {"radius": _num(radius), "length": _num(length)})

    def joint(name: str, kind: str, parent: str, child: str, xyz: tuple[float, ...],
              rpy: tuple[float, ...], axis: tuple[float, ...] | None = None,
              spec_joint: JointSpec | None = None) -> None:
        if spec_joint is not None and is_unlimited(spec_joint):
            kind = "continuous"
        element = ET.SubElement(robot, "joint", {"name": name, "type": kind})
        ET.SubElement(element, "parent", {"link": parent})
        ET.SubElement(element, "child", {"link": child})
        ET.SubElement(element, "origin", {"xyz": _nums(*xyz), "rpy": _nums(*rpy)})
        if axis is None or spec_joint is None:
            return
        sign = spec_joint.reading_sign
        ET.SubElement(element, "axis", {"xyz": _nums(*(sign * a for a in axis))})
        velocity = _num(min(spec_joint.speed_pos, spec_joint.speed_neg))
        if kind == "continuous":
            ET.SubElement(element, "limit", {"velocity": velocity, "effort": "0"})
            return
        lower, upper = ((v - spec_joint.zero_offset) * sign
                        for v in (spec_joint.lower, spec_joint.upper))
        ET.SubElement(element, "limit", {
            "lower": _num(min(lower, upper)), "upper": _num(max(lower, upper)),
            "velocity": velocity, "effort": "0"})

    stroke = max(ext.upper - ext.lower, 0.1)
    link("base_link")
    link("column_link", geo.column_height, 0.15)
    link("boom_link", geo.boom_length, 0.12)
    link("jib_link", geo.jib_length, 0.10)
    link("extension_link", stroke, 0.08, ext.zero_offset - stroke)
    link("tip_link")
    joint("slew_joint", "revolute", "base_link", "column_link", (0, 0, 0),
          (0, 0, slew.zero_offset), (0, 0, 1), slew)
    joint("boom_joint", "revolute", "column_link", "boom_link",
          (geo.pivot_offset, geo.lateral_offset, geo.column_height),
          (0, boom.zero_offset, 0), (0, 1, 0), boom)
    joint("jib_joint", "revolute", "boom_link", "jib_link",
          (-geo.jib_joint_offset, 0, geo.boom_length), (0, jib.zero_offset, 0), (0, 1, 0), jib)
    joint("extension_joint", "prismatic", "jib_link", "extension_link",
          (-geo.extension_offset, 0, geo.jib_length), (0, 0, 0), (0, 0, 1), ext)
    joint("tip_joint", "fixed", "extension_link", "tip_link",
          (-geo.tool_normal, 0, ext.zero_offset + geo.tool_along), (0, 0, 0))
    ET.indent(robot, space="  ")
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(robot, encoding="unicode") \
        + "\n"


__all__ = ["CONTINUOUS_LIMIT", "UrdfBoom", "is_unlimited", "load_urdf_spec", "read_urdf",
           "rpy_matrix", "spec_to_urdf"]
