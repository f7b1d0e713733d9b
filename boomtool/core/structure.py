"""Root bending of the boom and the jib: the moment of the weights outboard of a link's root
section (at its cylinder rod-end pin's station) and what its section allows
(:mod:`boomtool.core.rating`'s ``structure`` limits)."""

from __future__ import annotations

import numpy as np

from boomtool.core.loads import mass_points
from boomtool.core.spec import BoomSpec, Cylinder


def root_station(spec: BoomSpec, link: str) -> float:
    """Where the link's root section lies along it from its joint [m] (module docstring)."""
    assert spec.lift is not None
    act = spec.lift.actuators.get(link)
    return max(0.0, act.rod_end[0]) if isinstance(act, Cylinder) else 0.0


def root_moments(spec: BoomSpec, link: str, factor: float, t1: np.ndarray, t2: np.ndarray,
                 d3: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(M0, b): the bending moment at ``link``'s root section is M0 + b·m [N·m] with payload
    m [kg] (broadcast configurations; positive: the outboard weight bends the link down)."""
    assert spec.lift is not None
    g = spec.lift.gravity
    t1, t2, d3 = np.broadcast_arrays(*(np.asarray(a, float) for a in (t1, t2, d3)))
    s = root_station(spec, link)
    geo = spec.geometry
    outboard: tuple[str, ...] = ("boom", "jib", "extension", "load")
    if link == "boom":
        r_s = geo.pivot_offset + s * np.sin(t1)
    else:
        r_s = (geo.pivot_offset + geo.boom_length * np.sin(t1)
               - geo.jib_joint_offset * np.cos(t1) + s * np.sin(t1 + t2))
        outboard = outboard[1:]
    m0 = np.zeros_like(t1)
    b = np.zeros_like(t1)
    for p in mass_points(geo, spec.lift, t1, t2, d3):
        if p.name not in outboard:
            continue
        arm = p.r - r_s
        if p.name == "load":
            m0 = m0 + factor * spec.lift.tool_mass * g * arm
            b = factor * g * arm
        elif p.name != link or (link in spec.lift.links and spec.lift.links[link].com > s):
            m0 = m0 + p.mass * g * arm
    return m0, b


def structure_allowed(spec: BoomSpec, link: str) -> float:
    """The root's allowed bending moment f_y W / SF [N·m]."""
    req = spec.requirements
    assert req is not None and req.structure is not None
    sec = req.structure.sections[link]
    return sec.yield_strength * sec.section_modulus / req.structure.safety_factor
