"""Unit conversion at the edges: files and screens may use degrees, bar, mm and L/min,
always with the unit in the key. Inside boomtool everything is SI (m, rad, s, N, N·m, Pa).

A quantity field ``base`` is written in a file as ``base_<unit>``; each dimension lists the
unit suffixes it accepts and their factor to SI.
"""

from __future__ import annotations

import math

DIMENSIONS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "mm": 1e-3},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
    "speed": {"m_per_s": 1.0, "mm_per_s": 1e-3},
    "angular_speed": {"rad_per_s": 1.0, "deg_per_s": math.pi / 180.0},
    "accel": {"m_per_s2": 1.0},
    "angular_accel": {"rad_per_s2": 1.0, "deg_per_s2": math.pi / 180.0},
    "pressure": {"pa": 1.0, "bar": 1e5, "mpa": 1e6},
    "force": {"n": 1.0, "kn": 1e3},
    "torque": {"nm": 1.0, "knm": 1e3},
    "mass": {"kg": 1.0, "t": 1e3},
    "moment": {"kg_m": 1.0, "t_m": 1e3},
    "section_modulus": {"m3": 1.0, "cm3": 1e-6, "mm3": 1e-9},
    "gain": {"per_s": 1.0},
    "fraction": {"fraction": 1.0, "percent": 0.01},
    "jerk": {"m_per_s3": 1.0},
    "time": {"s": 1.0, "ms": 1e-3},
    "flow": {"m3_per_s": 1.0, "l_per_min": 1e-3 / 60.0},
    "volume_per_angle": {"m3_per_rad": 1.0, "l_per_rad": 1e-3, "cm3_per_rad": 1e-6},
    "volume_per_length": {"m3_per_m": 1.0, "l_per_m": 1e-3, "cm3_per_m": 1e-6},
}

#: The unit suffix boomtool itself writes for each dimension.
PREFERRED: dict[str, str] = {
    "length": "m",
    "angle": "deg",
    "speed": "m_per_s",
    "angular_speed": "rad_per_s",
    "accel": "m_per_s2",
    "angular_accel": "rad_per_s2",
    "pressure": "bar",
    "force": "n",
    "torque": "nm",
    "mass": "kg",
    "moment": "t_m",
    "section_modulus": "cm3",
    "gain": "per_s",
    "fraction": "fraction",
    "jerk": "m_per_s3",
    "time": "s",
    "flow": "l_per_min",
    "volume_per_angle": "l_per_rad",
    "volume_per_length": "l_per_m",
}


#: Plausible magnitudes per dimension, SI: (smallest non-zero, largest). A value outside is an
#: error (it is a typo, a unit mix-up or an attack, not a crane): beyond the largest it would
#: overflow or dominate float32 arithmetic in the generated code; a non-zero value below the
#: smallest is a denormal or a unit slip (1e-300 m/s) that float32 rounds to 0. Generous on
#: purpose, so that no real crane is refused; documented in docs/spec-format.md.
PLAUSIBLE: dict[str, tuple[float, float]] = {
    "length": (1e-6, 1e3),              # 1 µm .. 1 km
    "angle": (1e-9, 20 * math.pi),      # .. ten turns
    "speed": (1e-6, 100.0),             # 1 µm/s .. 100 m/s
    "angular_speed": (1e-6, 100.0),     # rad/s
    "accel": (1e-6, 1e4),               # m/s²
    "angular_accel": (1e-6, 1e4),       # rad/s²
    "pressure": (1.0, 1e10),            # 1 Pa .. 100,000 bar
    "force": (1e-3, 1e10),              # N
    "torque": (1e-3, 1e11),             # N·m
    "mass": (1e-6, 1e8),                # kg
    "moment": (1e-6, 1e9),              # kg·m (a gross lifting moment: mass × reach)
    "section_modulus": (1e-12, 10.0),   # m³
    "gain": (1e-6, 1e5),                # 1/s
    "fraction": (1e-9, 100.0),          # dead bands, shares, expo (1 = 100 %)
    "jerk": (1e-6, 1e6),                # m/s³
    "time": (1e-9, 1e6),                # s
    "flow": (1e-12, 10.0),              # m³/s (10 m³/s is 600,000 l/min)
    "volume_per_angle": (1e-12, 100.0),  # m³/rad
    "volume_per_length": (1e-12, 100.0),  # m³/m
}


def plausibility_rule(value_si: float, dimension: str, unit: str) -> str | None:
    """The rule ``value_si`` breaks, in ``unit`` (the file's unit), or None if plausible."""
    low, high = PLAUSIBLE[dimension]
    factor = DIMENSIONS[dimension][unit]
    magnitude = abs(value_si)
    if math.isfinite(magnitude) and (magnitude == 0.0 or low <= magnitude <= high):
        return None
    return (f"is out of the plausible range for a {dimension.replace('_', ' ')}: "
            f"{low / factor:g} .. {high / factor:g} (_{unit}) in magnitude")


def deg(value_rad: float) -> float:
    """Radians to degrees (for display)."""
    return value_rad * 180.0 / math.pi


def rad(value_deg: float) -> float:
    """Degrees to radians."""
    return value_deg * math.pi / 180.0


def to_si(value: float, dimension: str, unit: str) -> float:
    """Convert ``value`` given in ``unit`` (a suffix of ``dimension``) to SI."""
    return value * DIMENSIONS[dimension][unit]


def from_si(value: float, dimension: str, unit: str | None = None) -> float:
    """Convert an SI ``value`` to ``unit`` (default: the preferred unit of ``dimension``)."""
    unit = unit or PREFERRED[dimension]
    return value / DIMENSIONS[dimension][unit]


def keys_for(base: str, dimension: str) -> dict[str, str]:
    """All accepted file keys for quantity ``base``: {key: unit}."""
    return {f"{base}_{unit}": unit for unit in DIMENSIONS[dimension]}
