"""Recorded joystick traces (CSV) for ``boomtool simulate --joystick``.

Columns (a header row, comma-separated, any order; a UTF-8 byte order mark, as spreadsheets
write one, is skipped; a column named twice or one not listed here is refused):

- ``t_s``: sample time [s], starting at 0, strictly increasing; each sample is held until the
  next one, the last one for a single step.
- cylindrical mode: ``radial``, ``vertical``, ``slew``: deflections in [−1, 1] commanding ṙ, ż
  (full deflection = the tip speed) and θ̇0 (full deflection = the slew's speed limit);
- Cartesian mode: ``x``, ``y``, ``vertical``: deflections in [−1, 1] commanding the tip along the
  base frame's x, y and z (full deflection = the tip speed), slewing coupled to the tip.

A file with both sets, or neither, is refused. Problems name the file, the row and the column.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from boomtool.adapters.io.files import read_text
from boomtool.core.errors import NO_VALUE, Problem, SpecError
from boomtool.core.replay import JOYSTICK_MODES, JoystickTrace


def read_joystick(path: Path) -> JoystickTrace:
    """The trace in ``path``; raises SpecError naming every problem."""
    source = str(path)
    rows = list(csv.reader(io.StringIO(read_text(path).removeprefix("\ufeff"))))
    problems: list[Problem] = []
    if not rows:
        raise SpecError([Problem(source, "", NO_VALUE, "is empty: a header row is required")])
    header = [h.strip() for h in rows[0]]
    known = {"t_s", *(c for cols in JOYSTICK_MODES.values() for c in cols)}
    for name in dict.fromkeys(header):
        if header.count(name) > 1:
            problems.append(Problem(source, f"header.{name}", ",".join(header),
                                    "a column may appear only once"))
        elif name not in known:
            problems.append(Problem(source, f"header.{name}", name,
                                    f"unknown column: the columns are {', '.join(sorted(known))}"))
    if problems:
        raise SpecError(problems)
    modes = [m for m, cols in JOYSTICK_MODES.items() if all(c in header for c in cols)]
    if "t_s" not in header or len(modes) != 1:
        want = " or ".join(", ".join(("t_s", *c)) for c in JOYSTICK_MODES.values())
        raise SpecError([Problem(source, "header", ",".join(header),
                                 f"needs the columns {want} (one joystick mode)")])
    mode = modes[0]
    index = [header.index(c) for c in ("t_s", *JOYSTICK_MODES[mode])]
    values: list[list[float]] = []
    for n, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue
        out = []
        for col, i in zip(("t_s", *JOYSTICK_MODES[mode]), index, strict=True):
            cell = row[i].strip() if i < len(row) else ""
            try:
                number = float(cell)
            except ValueError:
                problems.append(Problem(source, f"row {n}.{col}", cell, "must be a number"))
                break
            if not math.isfinite(number):
                problems.append(Problem(source, f"row {n}.{col}", cell, "must be finite"))
                break
            if col != "t_s" and abs(number) > 1.0:
                problems.append(Problem(source, f"row {n}.{col}", cell,
                                        "a deflection must lie in [-1, 1]"))
                break
            out.append(number)
        else:
            if values and out[0] <= values[-1][0]:
                problems.append(Problem(source, f"row {n}.t_s", out[0],
                                        "times must increase strictly"))
            values.append(out)
    if not values and not problems:
        problems.append(Problem(source, "", NO_VALUE, "has no samples"))
    if values and values[0][0] != 0.0:
        problems.append(Problem(source, "row 2.t_s", values[0][0], "the trace must start at 0"))
    if problems:
        raise SpecError(problems)
    data = np.array(values, dtype=float)
    return JoystickTrace(mode, data[:, 0], data[:, 1:])
