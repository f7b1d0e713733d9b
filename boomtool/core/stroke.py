"""Cylinder stroke: a cylinder's pin-to-pin length over its joint's range, the stroke it
needs, and whether a single-stage cylinder (or the one the spec gives) spans it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from boomtool.core.hydraulics import CylinderGeometry
from boomtool.core.spec import BoomSpec, Cylinder, RequirementsSpec

#: Single-stage cylinders are judged on their pin-to-pin length at this many joint angles.
STROKE_SAMPLES = 721


@dataclass(frozen=True)
class StrokeCheck:
    """A cylinder over its joint's range: pin-to-pin lengths [m], the stroke it needs [m], the
    ratio longest / shortest, the stroke data given (None: derived) and the figure judged:
    needed / available, at most 1 (single-stage: (stroke + dead length) / shortest length;
    with data: the larger of closed / shortest and longest / (closed + stroke))."""

    joint: str
    shortest: float
    longest: float
    dead_length: float
    stroke: float | None
    closed_length: float | None

    @property
    def stroke_needed(self) -> float:
        return self.longest - self.shortest

    @property
    def ratio(self) -> float:
        return self.longest / self.shortest

    @property
    def value(self) -> float:
        if self.stroke is None or self.closed_length is None:
            return (self.stroke_needed + self.dead_length) / self.shortest
        return max(self.closed_length / self.shortest,
                   self.longest / (self.closed_length + self.stroke))


def stroke_checks(spec: BoomSpec) -> tuple[StrokeCheck, ...]:
    """Each cylinder-driven joint's :class:`StrokeCheck` (none without cylinders)."""
    if spec.lift is None:
        return ()
    cyl = (spec.requirements or RequirementsSpec()).cylinders
    out = []
    for joint in ("boom", "jib"):
        act = spec.lift.actuators.get(joint)
        if not isinstance(act, Cylinder):
            continue
        j = spec.joints[joint]
        length, _ = CylinderGeometry.of(act).length_lever(
            np.linspace(j.lower, j.upper, STROKE_SAMPLES))
        given = cyl.strokes.get(joint)
        out.append(StrokeCheck(joint, float(length.min()), float(length.max()),
                               cyl.dead_length, None if given is None else given.stroke,
                               None if given is None else given.closed_length))
    return tuple(out)
