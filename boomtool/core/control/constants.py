"""The control step's numerical constants: tolerances, margins, the period range.

Part of :mod:`boomtool.core.control` (see its docstring for the law).
"""

from __future__ import annotations

import math
from typing import Literal

SaturationMode = Literal["exact", "paper"]


SATURATION_MODES: tuple[str, ...] = ("exact", "paper")


#: |sin θ2| below which the jib counts as stretched/folded: the step flags it [1].
SINGULAR_SIN = math.sin(math.radians(0.5))


#: Smallest distance from the jib joint to the tip the law accepts [m]: a sensor reporting the
#: extension further in (the tip at or behind the jib joint) is a fault, and the step stops.
MIN_REACH = 1e-3


#: Smallest fraction of full speed inside a braking zone before the limit is reached [1].
CREEP = 0.02


#: Null-vector components smaller than this are treated as zero [1].
NULL_EPS = 1e-12


#: Relative slope difference below which two saturation lines count as parallel [1].
PARALLEL_EPS = 1e-12


#: A joint counts as at its speed limit above this fraction of it [1].
AT_LIMIT = 1.0 - 1e-9


#: Relative slack within which rounding does not make the (s, λ) problem infeasible [1].
FEASIBLE_EPS = 1e-12


_INF = math.inf


#: Braking ahead of the limits counts the valves' undelivered motion this many times
#: (:func:`undelivered`): the step brakes as if lag and delay were 1.5 × the model, so a valve
#: that slow still stops short of the limit; with the nominal valves the joint stops a little
#: early and creeps the rest (the box reopens as the valves empty).
BRAKING_MARGIN = 1.5


#: The control periods [s] the step accepts (the time since its last call): beyond them it
#: stops, as for any invalid input (a clock fault, a task stalled past any ramp's meaning).
DT_MIN, DT_MAX = 1e-5, 0.1


#: A measured position this share of its joint's travel beyond a limit is a sensor fault: the
#: step stops (the cylinder cannot be there; a software limit a little beyond is not a fault).
RANGE_MARGIN = 0.05


#: Weight of the tip's motion across its line against its progress along it in the
#: least-squares fallback of :func:`saturate` (:func:`_line_rows`).
OFF_LINE_WEIGHT = 10.0


#: How far beyond the command's range [0, 1] the on-line fallback of :func:`saturate` looks
#: for a scale of the command (the tip on its line, braking) before the least-squares one:
#: a reversal needs about −1; beyond (a full-speed tip cut to a creep command) the weighted
#: least squares keeps the tip near its line. 2: the fixed-point step's proved range.
ON_LINE_SCALE = 2.0

#: The step's tolerances in single precision, for the float32 ports of the step (C, ST): the
#: counterparts of NULL_EPS, PARALLEL_EPS, AT_LIMIT and FEASIBLE_EPS [1].
FLOAT32_TOLERANCES = {"null_eps": 1e-7, "parallel_eps": 1e-6, "at_limit": 1.0 - 1e-6,
                      "feasible_eps": 1e-6}
