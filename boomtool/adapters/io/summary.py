"""A plain-data summary of a spec (reach, height range, limits, speeds) for screens and JSON."""

from __future__ import annotations

from boomtool.core import units
from boomtool.core.kinematics import workspace_envelope
from boomtool.core.spec import GEOMETRY_OFFSETS, JOINT_NAMES, BoomSpec


def spec_summary(spec: BoomSpec, urdf_notes: tuple[str, ...] = ()) -> dict:
    """Summary with display units named in the keys (deg, m, deg/s, m/s); urdf_notes: what the
    URDF reader says (chain, ignored and folded joints), under ``urdf`` when given."""
    env = workspace_envelope(spec.geometry, spec.joints)
    joints = {}
    for name in JOINT_NAMES:
        j = spec.joints[name]
        if j.kind == "revolute":
            joints[name] = {
                "lower_deg": round(units.deg(j.lower), 6),
                "upper_deg": round(units.deg(j.upper), 6),
                "speed_pos_deg_per_s": round(units.deg(j.speed_pos), 6),
                "speed_neg_deg_per_s": round(units.deg(j.speed_neg), 6),
            }
        else:
            joints[name] = {
                "lower_m": round(j.lower, 6),
                "upper_m": round(j.upper, 6),
                "speed_pos_m_per_s": round(j.speed_pos, 6),
                "speed_neg_m_per_s": round(j.speed_neg, 6),
            }
    g = spec.geometry
    return {
        "name": spec.name,
        "geometry_m": {"column_height": g.column_height, "boom_length": g.boom_length,
                       "jib_length": g.jib_length,
                       **{k: getattr(g, k) for k in GEOMETRY_OFFSETS if getattr(g, k) != 0.0}},
        "reach_m": round(env.reach, 4),
        "height_range_m": [round(env.z_min, 4), round(env.z_max, 4)],
        "joints": joints,
        "lift_data": spec.lift is not None,
        "schedule": spec.schedule.type if spec.schedule is not None else None,
        "cycles": [c.name for c in spec.cycles],
        "requirements": _requirements(spec),
        **({"urdf": list(urdf_notes)} if urdf_notes else {}),
    }


def _requirements(spec: BoomSpec) -> list[str]:
    """What the spec's data sheet holds (the data-sheet gates judge it), as short phrases."""
    req = spec.requirements
    if req is None:
        return []
    out = []
    if req.load_chart:
        reaches = sorted({p.reach for p in req.load_chart})
        out.append(f"load chart {len(req.load_chart)} point(s), {reaches[0]:g}..{reaches[-1]:g}"
                   f" m")
    out.append(f"dynamic factor {req.dynamic_factor:g}")
    if req.stability is not None:
        out.append(f"stability on {len(req.stability.supports)} supports, margin "
                   f"{req.stability.margin:g}")
    if req.structure is not None:
        out.append(f"structure: {', '.join(req.structure.sections)}")
    if req.cylinders.strokes:
        out.append(f"strokes: {', '.join(req.cylinders.strokes)}")
    return out


def format_summary(summary: dict) -> str:
    """Human-readable lines of :func:`spec_summary`."""
    lines = [
        f"{summary['name']}: reach {summary['reach_m']:.2f} m, height "
        f"{summary['height_range_m'][0]:.2f} .. {summary['height_range_m'][1]:.2f} m",
    ]
    for name, j in summary["joints"].items():
        if "lower_deg" in j:
            rng = f"{j['lower_deg']:8.2f} .. {j['upper_deg']:8.2f} deg"
            spd = f"+{j['speed_pos_deg_per_s']:.1f} / -{j['speed_neg_deg_per_s']:.1f} deg/s"
        else:
            rng = f"{j['lower_m']:8.3f} .. {j['upper_m']:8.3f} m  "
            spd = f"+{j['speed_pos_m_per_s']:.3f} / -{j['speed_neg_m_per_s']:.3f} m/s"
        lines.append(f"  {name:<10} {rng}   speed {spd}")
    extras = [
        "lift data" if summary["lift_data"] else "no lift data",
        f"schedule: {summary['schedule'] or 'none'}",
        f"cycles: {', '.join(summary['cycles']) or 'none'}",
    ]
    lines.append("  " + "; ".join(extras))
    if summary.get("requirements"):
        lines.append("  requirements: " + "; ".join(summary["requirements"]))
    offsets = {k: v for k, v in summary["geometry_m"].items() if k in GEOMETRY_OFFSETS}
    if offsets:
        lines.append("  offsets: " + ", ".join(f"{k.replace('_', ' ')} {v:.4g} m"
                                               for k, v in offsets.items()))
    lines += [f"  URDF {note}" for note in summary.get("urdf", [])]
    return "\n".join(lines)
