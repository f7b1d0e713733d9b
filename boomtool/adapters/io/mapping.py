"""Build a :class:`BoomSpec` from a plain mapping (parsed YAML), collecting every problem.

Three steps as everywhere in boomtool: the caller parses the file, this module walks the mapping
and records each problem with its field path, and only a problem-free mapping is constructed.
Quantities carry their unit in the key (``speed_rad_per_s``, ``lower_deg``,
``relief_pressure_bar``); see :mod:`boomtool.core.units`. The reverse, :func:`spec_to_mapping`,
writes preferred units.

Sections, keys, dimensions, defaults, signs and bounds come from the table in
:mod:`boomtool.core.specformat` (:meth:`Reader.fields`, :func:`section_to_mapping`); what remains
here is structure (nested sections, the two speed and torque forms, list shapes, URDF
fallbacks). Rules relating several fields are in :mod:`boomtool.core.spec_rules`; :func:`report`
turns their issues into problems quoting the file's keys and units.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from boomtool.adapters.io.reader import (
    Reader,
    _attrs,
    _build,
    _join,
    _q,
    _type_name,
    quantity_keys,
    read_points,
    report,
    section_to_mapping,
)
from boomtool.core import spec_rules, specformat, units
from boomtool.core.errors import NO_VALUE, Problem, SpecError, quoted
from boomtool.core.spec import (
    JOINT_NAMES,
    BoomSpec,
    CircleSchedule,
    CircleZone,
    ControlSpec,
    Cycle,
    Cylinder,
    Displacement,
    Geometry,
    HangingLoad,
    HydraulicsSpec,
    JointSpec,
    LiftSpec,
    LinkMass,
    Metadata,
    TableSchedule,
    TorqueCurve,
)
from boomtool.core.specformat import FORMAT_VERSION, dimension

#: Most nodes per axis of a table schedule (the fit writes at most 256).
MAX_TABLE_COUNT = 1000

# ----------------------------------------------------------------------------- joints

_JOINT_KIND = specformat.JOINT_KINDS


def joint_keys(kind: str) -> set[str]:
    """Every key a joint of ``kind`` accepts."""
    return specformat.JOINT.file_keys(kind)


def read_joint(
    reader: Reader, name: str, data: Mapping, path: str, base: JointSpec | None = None
) -> JointSpec | None:
    """One joint; fields absent from ``data`` fall back to ``base`` (e.g. from a URDF)."""
    kind = _JOINT_KIND[name]
    pos = dimension("joint.pos", kind)
    reader.check_keys(data, path, specformat.JOINT.file_keys(kind))
    n_before = len(reader.problems)
    values = reader.fields(specformat.JOINT, data, path, kind=kind, base=base, check=False)
    if base is not None and any(k in data for k in quantity_keys("zero_offset", pos)):
        reader.problem(_join(path, f"zero_offset_{units.PREFERRED[pos]}"),
                       NO_VALUE, "comes from the URDF (its limits are converted with it); "
                                 "change it in the URDF")
    values["reading_sign"] = read_reading_sign(reader, data, path, base)
    if len(reader.problems) > n_before:
        return None
    speed, speed_pos, speed_neg = values.pop("speed"), values["speed_pos"], values["speed_neg"]
    unit = units.PREFERRED[dimension("joint.speed", kind)]
    if speed is not None and (speed_pos is not None or speed_neg is not None):
        reader.problem(_join(path, f"speed_{unit}"), NO_VALUE,
                       "give either speed (both directions) or speed_pos and speed_neg, not both")
        return None
    if speed is not None:
        speed_pos = speed_neg = speed
    if speed_pos is None:
        speed_pos = base.speed_pos if base else None
    if speed_neg is None:
        speed_neg = base.speed_neg if base else None
    if speed_pos is None or speed_neg is None:
        missing = "speed_pos" if speed_pos is None else "speed_neg"
        reader.problem(_join(path, f"{missing}_{unit}"), NO_VALUE,
                       "is required: give speed, or both speed_pos and speed_neg")
        return None
    values.update(speed_pos=speed_pos, speed_neg=speed_neg)
    joint = JointSpec(name=name, kind=kind, **_attrs(specformat.JOINT, values))  # type: ignore
    issues = spec_rules.joint_issues(joint, pos, dimension("joint.accel", kind))
    return None if report(reader, path, data, issues) else joint


def read_reading_sign(reader: Reader, data: Mapping, path: str,
                      base: JointSpec | None) -> int | None:
    """A joint's ``reading_sign``: 1 or -1 (an integer, or a number equal to one); absent: the
    URDF's (``base``), else 1. With a URDF the file may not give it (the URDF's axis sets it)."""
    full = _join(path, "reading_sign")
    if "reading_sign" not in data:
        return base.reading_sign if base is not None else 1
    value = data["reading_sign"]
    if base is not None:
        reader.problem(full, value, "comes from the URDF (the sense of its joint axis); "
                                    "change the axis in the URDF")
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or value not in (1, -1):
        reader.problem(full, value, "must be 1 or -1 (the sense of the joint's reading)")
        return None
    return int(value)


def check_joint_ranges(reader: Reader, joints: Mapping[str, JointSpec], geometry: Geometry | None,
                       path: str) -> None:
    """Rules that tie joints to the knuckle-boom model (spec_rules.joint_range_issues)."""
    report(reader, path, {}, spec_rules.joint_range_issues(joints, geometry))


# ----------------------------------------------------------------------------- geometry

def read_geometry(reader: Reader, data: Mapping, path: str,
                  base: Geometry | None = None) -> Geometry | None:
    """The ``geometry`` section (``urdf``, ``base_link``, ``tip_link`` are the loader's)."""
    reader.check_keys(data, path, specformat.GEOMETRY.file_keys())
    n_before = len(reader.problems)
    values = reader.fields(specformat.GEOMETRY, data, path, base=base, check=False)
    if len(reader.problems) > n_before:
        return None
    return Geometry(**_attrs(specformat.GEOMETRY, values))


# ----------------------------------------------------------------------------- lift

def read_lift(reader: Reader, data: Mapping, path: str) -> LiftSpec | None:
    reader.check_keys(data, path, specformat.LIFT.file_keys())
    n_before = len(reader.problems)
    actuators: dict[str, Cylinder | TorqueCurve] = {}
    act = reader.section(data, "actuators", path)
    if act is not None:
        apath = _join(path, "actuators")
        reader.check_keys(act, apath, {"boom", "jib"})
        for name in ("boom", "jib"):
            section = reader.section(act, name, apath)
            if section is not None:
                actuator = read_actuator(reader, section, _join(apath, name))
                if actuator is not None:
                    actuators[name] = actuator
    links: dict[str, LinkMass] = {}
    link_data = reader.section(data, "links", path)
    if link_data is not None:
        lpath = _join(path, "links")
        reader.check_keys(link_data, lpath, {"boom", "jib", "extension"})
        for name in ("boom", "jib", "extension"):
            section = reader.section(link_data, name, lpath)
            if section is None:
                continue
            link = _build(reader, specformat.LINK, section, _join(lpath, name))
            if link is not None:
                links[name] = link
    values = reader.fields(specformat.LIFT, data, path, check=False)
    if len(reader.problems) > n_before:
        return None
    return LiftSpec(actuators=actuators, links=links, **_attrs(specformat.LIFT, values))


def read_actuator(reader: Reader, data: Mapping, path: str) -> Cylinder | TorqueCurve | None:
    kinds = [k for k in ("cylinder", "torque_curve") if k in data]
    reader.check_keys(data, path, {"cylinder", "torque_curve"})
    if len(kinds) != 1:
        reader.problem(path, sorted(data), "give exactly one of cylinder or torque_curve")
        return None
    section = reader.section(data, kinds[0], path)
    if section is None:
        return None
    p = _join(path, kinds[0])
    n_before = len(reader.problems)
    if kinds[0] == "cylinder":
        values = reader.fields(specformat.CYLINDER, section, p)
        for name in ("base", "rod_end"):
            point = values[name]
            if point is not None and len(point) != 2:
                reader.problem(_join(p, f"{name}_m"), point, "must be a list [u, v] of two numbers")
        if len(reader.problems) > n_before:
            return None
        values.update(base=tuple(values["base"]), rod_end=tuple(values["rod_end"]))
        cylinder = Cylinder(**values)
        return None if report(reader, p, section, spec_rules.cylinder_issues(cylinder)) \
            else cylinder
    values = reader.fields(specformat.TORQUE_CURVE, section, p)
    both, tpos, tneg = values.pop("torque"), values["torque_pos"], values["torque_neg"]
    if both is not None and (tpos is not None or tneg is not None):
        reader.problem(_join(p, "torque_nm"), NO_VALUE,
                       "give either torque (both directions) or torque_pos and torque_neg, "
                       "not both")
        return None
    if both is not None:
        tpos = tneg = both
    if len(reader.problems) > n_before:
        return None
    if tpos is None or tneg is None:
        reader.problem(_join(p, "torque_nm"), NO_VALUE,
                       "is required: give torque, or both torque_pos and torque_neg")
        return None
    lists = {"position": values["position"], "torque_pos": tpos, "torque_neg": tneg}
    for key, value in lists.items():
        if len(value) < 2:
            reader.problem(_join(p, key), value, "must be a list of at least two numbers")
            return None
    curve = TorqueCurve(**{k: tuple(v) for k, v in lists.items()})
    return None if report(reader, p, section, spec_rules.torque_curve_issues(curve)) else curve


def check_cylinder_levers(reader: Reader, lift: LiftSpec | None,
                          joints: Mapping[str, JointSpec], path: str) -> None:
    """No cylinder passes dead centre inside its joint's range (spec_rules.lever_issues)."""
    if lift is not None:
        report(reader, path, {}, spec_rules.lever_issues(lift, joints))


# ----------------------------------------------------------------------------- schedule

def read_schedule(reader: Reader, data: Mapping, path: str,
                  joints: Mapping[str, JointSpec]) -> CircleSchedule | TableSchedule | None:
    kind = data.get("type")
    if kind not in ("circles", "table"):
        reader.problem(_join(path, "type"), kind if "type" in data else NO_VALUE,
                       "must be one of: circles, table")
        return None
    ext = joints.get("extension")
    if kind == "circles":
        return _read_circles(reader, data, path, ext)
    return _read_table(reader, data, path, ext)


def _zone(reader: Reader, data: Mapping, path: str) -> CircleZone | None:
    zone = _build(reader, specformat.CIRCLE_ZONE, data, path)
    return None if zone is None or report(reader, path, data, spec_rules.zone_issues(zone)) \
        else zone


def _read_circles(reader: Reader, data: Mapping, path: str,
                  ext: JointSpec | None) -> CircleSchedule | None:
    reader.check_keys(data, path, specformat.SCHEDULE_CIRCLES.file_keys())
    n_before = len(reader.problems)
    values = reader.fields(specformat.SCHEDULE_CIRCLES, data, path, check=False)
    upper_data = reader.section(data, "upper", path)
    upper = _zone(reader, upper_data, _join(path, "upper")) if upper_data is not None else None
    lower_data = reader.section(data, "lower", path, required=False)
    lower = upper
    if lower_data is not None:
        lower = _zone(reader, lower_data, _join(path, "lower"))
    # Without a valid extension joint (already reported) the defaults are unknown: no new problem.
    for key, limit in (("d3_low", "lower"), ("d3_high", "upper")):
        if values[key] is None and ext is not None:
            values[key] = getattr(ext, limit)
    if len(reader.problems) > n_before or upper is None or lower is None \
            or values["d3_low"] is None or values["d3_high"] is None:
        return None
    schedule = CircleSchedule(upper=upper, lower=lower, **values)
    return None if report(reader, path, data, spec_rules.circles_issues(schedule, ext)) \
        else schedule


def _read_table(reader: Reader, data: Mapping, path: str,
                ext: JointSpec | None) -> TableSchedule | None:
    reader.check_keys(data, path, specformat.SCHEDULE_TABLE.file_keys())
    n_before = len(reader.problems)
    axes: dict[str, tuple[float, float, int]] = {}
    for axis in ("r", "z"):
        start = reader.field(specformat.SCHEDULE_TABLE,
                             specformat.SCHEDULE_TABLE.key(f"{axis}_start"), data, path)
        stop = reader.field(specformat.SCHEDULE_TABLE,
                            specformat.SCHEDULE_TABLE.key(f"{axis}_stop"), data, path)
        count = reader.integer(data, f"{axis}_count", path, minimum=4,
                               maximum=MAX_TABLE_COUNT)
        if start is not None and stop is not None and stop <= start:
            reader.problem(_join(path, f"{axis}_stop_m"), stop,
                           f"must be greater than {axis}_start ({start:g} m)")
        axes[axis] = (start, stop, count or 0)  # count None: a problem, returned below
    values = data.get("d3_m")
    if len(reader.problems) > n_before:
        return None
    r_axis = np.linspace(*axes["r"])
    z_axis = np.linspace(*axes["z"])
    vpath = _join(path, "d3_m")
    shape_ok = (isinstance(values, list) and len(values) == len(r_axis)
                and all(isinstance(row, list) and len(row) == len(z_axis) for row in values))
    if not shape_ok:
        reader.problem(vpath, NO_VALUE if values is None else f"<{_type_name(values)}>",
                       f"must be a list of r_count={len(r_axis)} rows of "
                       f"z_count={len(z_axis)} numbers")
        return None
    assert isinstance(values, list)
    rows = [tuple(reader.number(item, f"{vpath}[{i}][{j}]") for j, item in enumerate(row))
            for i, row in enumerate(values)]
    if len(reader.problems) > n_before:
        return None
    schedule = TableSchedule(r_axis=tuple(float(x) for x in r_axis),
                             z_axis=tuple(float(x) for x in z_axis),
                             values=rows)  # type: ignore[arg-type]
    return None if report(reader, path, data, spec_rules.table_issues(schedule, ext)) \
        else schedule


# ----------------------------------------------------------------------------- cycles

def read_cycles(reader: Reader, data: object, path: str) -> tuple[Cycle, ...]:
    if not isinstance(data, list):
        reader.problem(path, data, "must be a list of cycles")
        return ()
    cycles: list[tuple[int, Cycle]] = []
    for i, item in enumerate(data):
        p = f"{path}[{i}]"
        if not isinstance(item, Mapping):
            reader.problem(p, item, "must be a mapping with name, speed_m_per_s and waypoints_m")
            continue
        reader.check_keys(item, p, specformat.CYCLE.file_keys())
        n_before = len(reader.problems)
        name = reader.string(item, "name", p)
        speed = reader.field(specformat.CYCLE, specformat.CYCLE.key("speed"), item, p)
        points = _read_points(reader, item, p)
        slew = reader.field(specformat.CYCLE, specformat.CYCLE.key("slew"), item, p)
        if len(reader.problems) > n_before:
            continue
        cycles.append((i, Cycle(name=name, waypoints=points, speed=speed,  # type: ignore[arg-type]
                                slew=tuple(slew) if slew is not None else None)))
    issues = spec_rules.cycle_issues(tuple(c for _, c in cycles), [i for i, _ in cycles])
    report(reader, path, {}, issues)
    bad = {issue.key.split("]")[0] + "]" for issue in issues}
    valid = tuple(c for i, c in cycles if f"[{i}]" not in bad)
    time_issue = spec_rules.cycles_time_issue(valid)
    if time_issue is not None:
        reader.problem(path, quoted(f"<{time_issue.value:.4g} s of cycle time>"),
                       time_issue.rule)
    return valid


def _read_points(reader: Reader, item: Mapping,
                 path: str) -> tuple[tuple[float, float], ...] | None:
    return read_points(reader, item, path, "waypoints", minimum=2, apart=1e-3, form="[r, z]",
                       split="split the cycle", noun="waypoints")


def check_cycles_reachable(reader: Reader, spec_geometry: Geometry,
                           joints: Mapping[str, JointSpec], cycles: tuple[Cycle, ...],
                           path: str) -> None:
    """Slew angles and waypoints within reach (spec_rules.reach_issues)."""
    report(reader, path, {}, spec_rules.reach_issues(spec_geometry, joints, cycles))


# ----------------------------------------------------------------------------- whole spec

def read_control(reader: Reader, data: Mapping, path: str) -> ControlSpec:
    """The ``control`` section; absent fields keep ControlSpec's defaults."""
    values = reader.fields(specformat.CONTROL, data, path)
    braking = data.get("braking", "predicted")
    if braking not in specformat.BRAKING:
        reader.problem(_join(path, "braking"), braking,
                       f"must be one of {', '.join(specformat.BRAKING)}")
        braking = "predicted"
    return ControlSpec(braking=braking,
                       **{k: v for k, v in _attrs(specformat.CONTROL, values).items()
                          if v is not None or specformat.CONTROL.default(
                              specformat.CONTROL.key(k)) is None})


def control_to_mapping(control: ControlSpec) -> dict[str, Any]:
    """The ``control`` section in preferred units (unset ramps left out)."""
    return section_to_mapping(specformat.CONTROL, control, plain={"braking": control.braking})


TOP_KEYS = specformat.TOP.file_keys()


def read_hydraulics(reader: Reader, data: Mapping, path: str,
                    lift: LiftSpec | None, lift_failed: bool = False) -> HydraulicsSpec | None:
    """Pump flow and per-joint displacements; boom and jib may come from their cylinders.
    ``lift_failed``: the lift section had problems (already reported), so a missing boom or
    jib displacement is not reported as well (its cylinder may be what failed)."""
    reader.check_keys(data, path, specformat.HYDRAULICS.file_keys())
    n_before = len(reader.problems)
    values = reader.fields(specformat.HYDRAULICS, data, path, check=False)
    disp: dict[str, Displacement] = {}
    section = reader.section(data, "displacement", path, required=False) or {}
    dpath = _join(path, "displacement")
    reader.check_keys(section, dpath, set(JOINT_NAMES))
    for name in JOINT_NAMES:
        item = reader.section(section, name, dpath, required=False)
        if item is None:
            continue
        p = _join(dpath, name)
        values_d = reader.fields(specformat.DISPLACEMENT, item, p, kind=_JOINT_KIND[name])
        if values_d["pos"] is not None and values_d["neg"] is not None:
            disp[name] = Displacement(**values_d)
    hydraulics = HydraulicsSpec(pump_flow=values["pump_flow"], displacement=disp)
    report(reader, path, data, spec_rules.hydraulics_issues(hydraulics, lift, lift_failed))
    if len(reader.problems) > n_before:
        return None
    return hydraulics


def read_metadata(reader: Reader, data: Mapping, path: str) -> Metadata | None:
    """The ``metadata`` section: a name that is not blank, optional strings."""
    reader.check_keys(data, path, specformat.METADATA.file_keys())
    name = reader.string(data, "name", path)
    if name is not None and not name.strip():
        reader.problem(_join(path, "name"), name, "must not be empty")
    defaults = {k.name: specformat.METADATA.default(k) for k in specformat.METADATA.keys}
    fields = {k: reader.string(data, k, path, default=defaults[k], multiline=k == "notes")
              for k in ("manufacturer", "variant", "notes")}
    if name is not None and all(v is not None for v in fields.values()):
        return Metadata(name=name, **fields)  # type: ignore[arg-type]
    return None


def spec_from_mapping(
    data: object,
    source: str,
    base_geometry: Geometry | None = None,
    base_joints: Mapping[str, JointSpec] | None = None,
    extra_problems: list[Problem] | None = None,
) -> BoomSpec:
    """Build a spec from parsed YAML; raises :class:`SpecError` listing every problem.

    base_geometry / base_joints come from a URDF that the YAML points to (``geometry.urdf``);
    YAML fields override and extend them.
    """
    reader = Reader(source)
    reader.problems.extend(extra_problems or [])
    if not isinstance(data, Mapping):
        reader.problem("", data if not isinstance(data, str | list) else f"<{_type_name(data)}>",
                       "a spec must be a mapping with metadata, geometry and joints")
        raise SpecError(reader.problems)
    reader.check_keys(data, "", TOP_KEYS)
    version = data.get("boomtool_spec", FORMAT_VERSION)
    if isinstance(version, bool) or version != FORMAT_VERSION:
        reader.problem("boomtool_spec", version, f"unsupported format version; this boomtool "
                                                 f"reads version {FORMAT_VERSION}")
    meta = reader.section(data, "metadata", "")
    metadata = None if meta is None else read_metadata(reader, meta, "metadata")
    geo = reader.section(data, "geometry", "", required=base_geometry is None)
    geometry = base_geometry
    if geo is not None:
        geometry = read_geometry(reader, geo, "geometry", base=base_geometry)
    joint_data = reader.section(data, "joints", "", required=base_joints is None) or {}
    reader.check_keys(joint_data, "joints", set(JOINT_NAMES))
    joints: dict[str, JointSpec] = {}
    for name in JOINT_NAMES:
        base = (base_joints or {}).get(name)
        section = reader.section(joint_data, name, "joints", required=base is None)
        if section is None:
            if base is not None and joint_data.get(name) is None:
                joints[name] = base
            continue
        joint = read_joint(reader, name, section, f"joints.{name}", base=base)
        if joint is not None:
            joints[name] = joint
    check_joint_ranges(reader, joints, geometry, "joints")
    lift = None
    lift_data = reader.section(data, "lift", "", required=False)
    if lift_data is not None:
        lift = read_lift(reader, lift_data, "lift")
        check_cylinder_levers(reader, lift, joints, "lift")
    schedule = None
    sched_data = reader.section(data, "schedule", "", required=False)
    if sched_data is not None:
        schedule = read_schedule(reader, sched_data, "schedule", joints)
    cycles: tuple[Cycle, ...] = ()
    if data.get("cycles") is not None:
        cycles = read_cycles(reader, data["cycles"], "cycles")
    control = ControlSpec()
    control_data = reader.section(data, "control", "", required=False)
    if control_data is not None:
        control = read_control(reader, control_data, "control")
    hydraulics = None
    hyd_data = reader.section(data, "hydraulics", "", required=False)
    if hyd_data is not None:
        hydraulics = read_hydraulics(reader, hyd_data, "hydraulics", lift,
                                     lift_failed=lift_data is not None and lift is None)
    hanging = None
    hanging_data = reader.section(data, "hanging_load", "", required=False)
    if hanging_data is not None:
        values = reader.fields(specformat.HANGING_LOAD, hanging_data, "hanging_load")
        if all(v is not None for v in values.values()):
            hanging = HangingLoad(**_attrs(specformat.HANGING_LOAD, values))
    requirements = None
    req_data = reader.section(data, "requirements", "", required=False)
    if req_data is not None:
        from boomtool.adapters.io.requirements import read_requirements

        requirements = read_requirements(reader, req_data, "requirements", lift, joints)
    if geometry is not None and len(joints) == len(JOINT_NAMES) and cycles:
        check_cycles_reachable(reader, geometry, joints, cycles, "cycles")
    if reader.problems:
        raise SpecError(reader.problems)
    assert metadata is not None and geometry is not None
    return BoomSpec(metadata=metadata, geometry=geometry, joints=joints, lift=lift,
                    schedule=schedule, cycles=cycles, control=control, hydraulics=hydraulics,
                    hanging_load=hanging, requirements=requirements)


# ----------------------------------------------------------------------------- writing

def joint_to_mapping(joint: JointSpec) -> dict:
    speeds = ({"speed": joint.speed_pos, "speed_pos": None, "speed_neg": None}
              if joint.symmetric else {})
    sign = {"reading_sign": joint.reading_sign} if joint.reading_sign != 1 else {}
    return section_to_mapping(specformat.JOINT, joint, joint.kind, speeds, plain=sign)


def schedule_to_mapping(schedule: CircleSchedule | TableSchedule) -> dict:
    if isinstance(schedule, CircleSchedule):
        return section_to_mapping(specformat.SCHEDULE_CIRCLES, schedule, plain={
            "type": "circles",
            "upper": section_to_mapping(specformat.CIRCLE_ZONE, schedule.upper),
            "lower": section_to_mapping(specformat.CIRCLE_ZONE, schedule.lower)})
    axes = {"r": schedule.r_axis, "z": schedule.z_axis}
    return {"type": "table",
            **{k: v for axis, nodes in axes.items() for k, v in (
                (f"{axis}_start_m", _q(nodes[0], "length")),
                (f"{axis}_stop_m", _q(nodes[-1], "length")), (f"{axis}_count", len(nodes)))},
            "d3_m": [[_q(v, "length") for v in row] for row in schedule.values]}


def lift_to_mapping(lift: LiftSpec) -> dict:
    actuators: dict[str, Any] = {}
    for name, act in lift.actuators.items():
        if isinstance(act, Cylinder):
            actuators[name] = {"cylinder": section_to_mapping(specformat.CYLINDER, act)}
        else:
            actuators[name] = {"torque_curve": section_to_mapping(specformat.TORQUE_CURVE, act)}
    links = {name: section_to_mapping(specformat.LINK, link) for name, link in lift.links.items()}
    return section_to_mapping(specformat.LIFT, lift,
                              plain={"actuators": actuators, "links": links})


def spec_to_mapping(spec: BoomSpec) -> dict:
    """The spec as a plain mapping in the file format (preferred units), ready for YAML."""
    meta = {"name": spec.metadata.name}
    for key in ("manufacturer", "variant", "notes"):
        if getattr(spec.metadata, key):
            meta[key] = getattr(spec.metadata, key)
    out: dict[str, Any] = {
        "boomtool_spec": FORMAT_VERSION,
        "metadata": meta,
        "geometry": section_to_mapping(specformat.GEOMETRY, spec.geometry),
        "joints": {name: joint_to_mapping(spec.joints[name]) for name in JOINT_NAMES},
        "control": control_to_mapping(spec.control),
    }
    if spec.lift is not None:
        out["lift"] = lift_to_mapping(spec.lift)
    if spec.schedule is not None:
        out["schedule"] = schedule_to_mapping(spec.schedule)
    if spec.hydraulics is not None:
        disp = {name: section_to_mapping(specformat.DISPLACEMENT,
                                         spec.hydraulics.displacement[name], _JOINT_KIND[name])
                for name in JOINT_NAMES if name in spec.hydraulics.displacement}
        out["hydraulics"] = section_to_mapping(specformat.HYDRAULICS, spec.hydraulics,
                                               plain={"displacement": disp} if disp else {})
    if spec.cycles:
        out["cycles"] = [section_to_mapping(specformat.CYCLE, c, plain={"name": c.name})
                         for c in spec.cycles]
    if spec.hanging_load is not None:
        out["hanging_load"] = section_to_mapping(specformat.HANGING_LOAD, spec.hanging_load)
    if spec.requirements is not None:
        from boomtool.adapters.io.requirements import requirements_to_mapping

        out["requirements"] = requirements_to_mapping(spec.requirements)
    return out
