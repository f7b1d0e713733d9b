"""Load a spec from a path: YAML (``.yaml``/``.yml``) or URDF (``.urdf``); and save one.

A URDF's boom chain is chosen by ``base_link``/``tip_link``: arguments of :func:`load_spec`,
else those of an enclosing :func:`chain_selection` (the CLI's ``--base-link``/``--tip-link``),
else the YAML's ``geometry.base_link``/``tip_link``, else found from the tree.
"""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Iterator
from pathlib import Path

from boomtool.adapters.io import urdf
from boomtool.adapters.io.files import write_atomic
from boomtool.adapters.io.mapping import spec_from_mapping, spec_to_mapping
from boomtool.adapters.io.yaml_spec import dump_yaml, read_yaml
from boomtool.core.errors import NO_VALUE, Problem, SpecError
from boomtool.core.spec import BoomSpec, ControlSpec, Metadata

YAML_SUFFIXES = (".yaml", ".yml")
URDF_SUFFIXES = (".urdf", ".xml")

#: (base_link, tip_link) chosen on the command line; (None, None) = not given.
_CHAIN: contextvars.ContextVar[tuple[str | None, str | None]] = contextvars.ContextVar(
    "boomtool_urdf_chain", default=(None, None))


@contextlib.contextmanager
def chain_selection(base_link: str | None, tip_link: str | None) -> Iterator[None]:
    """Within the block, URDF chains are chosen by these links (each None: not overridden)."""
    token = _CHAIN.set((base_link, tip_link))
    try:
        yield
    finally:
        _CHAIN.reset(token)


def load_spec(path: str | Path, base_link: str | None = None,
              tip_link: str | None = None) -> BoomSpec:
    """Read and validate one spec; raises :class:`SpecError` with every problem found."""
    return load_spec_notes(path, base_link, tip_link)[0]


def load_spec_notes(path: str | Path, base_link: str | None = None,
                    tip_link: str | None = None) -> tuple[BoomSpec, tuple[str, ...]]:
    """:func:`load_spec` and the URDF reader's notes (chain read, joints ignored and folded;
    empty for a spec without URDF)."""
    path = Path(path)
    suffix = path.suffix.lower()
    cli_base, cli_tip = _CHAIN.get()
    base_link = base_link if base_link is not None else cli_base
    tip_link = tip_link if tip_link is not None else cli_tip
    where = "--" if (base_link, tip_link) != (None, None) else ""
    if suffix in URDF_SUFFIXES or suffix == ".xacro":
        boom = urdf.read_urdf(path, base_link, tip_link, where=where)
        spec = BoomSpec(metadata=Metadata(name=boom.name), geometry=boom.geometry,
                        joints=dict(boom.joints), control=ControlSpec())
        return spec, boom.notes
    if suffix not in YAML_SUFFIXES:
        raise SpecError([Problem(str(path), "", NO_VALUE,
                                 "unknown spec format; use .yaml, .yml or .urdf")])
    data = read_yaml(path)
    base_geometry = base_joints = None
    notes: tuple[str, ...] = ()
    geometry = data.get("geometry") if isinstance(data, dict) else None
    if isinstance(geometry, dict) and "urdf" in geometry:
        ref = geometry["urdf"]
        if not isinstance(ref, str) or not ref:
            raise SpecError([Problem(str(path), "geometry.urdf", ref,
                                     "must be the path of a URDF file")])
        links = {}
        for key, given in (("base_link", base_link), ("tip_link", tip_link)):
            value = geometry.get(key)
            if value is not None and (not isinstance(value, str) or not value):
                raise SpecError([Problem(str(path), f"geometry.{key}", value,
                                         "must be the name of a link in the URDF")])
            links[key] = given if given is not None else value
        if (base_link, tip_link) == (None, None) and (links["base_link"], links["tip_link"]) \
                != (None, None):
            where = "geometry."
        urdf_path = (path.parent / ref) if not Path(ref).is_absolute() else Path(ref)
        boom = urdf.read_urdf(urdf_path, links["base_link"], links["tip_link"], where=where)
        base_geometry, base_joints, notes = boom.geometry, boom.joints, boom.notes
    elif isinstance(geometry, dict) and (base_link, tip_link) == (None, None):
        for key in ("base_link", "tip_link"):
            if key in geometry:
                raise SpecError([Problem(str(path), f"geometry.{key}", geometry[key],
                                         "is only allowed together with geometry.urdf")])
    spec = spec_from_mapping(data, str(path), base_geometry=base_geometry,
                             base_joints=base_joints)
    return spec, notes


def spec_inputs(path: str | Path) -> tuple[tuple[str, bytes], ...]:
    """Every file the spec at ``path`` is made from, (name, bytes): the spec file (its name),
    then for a YAML that names a URDF in ``geometry.urdf`` that file (the name as the spec
    writes it). The provenance hash of an export covers them all."""
    path = Path(path)
    out = [(path.name, path.read_bytes())]
    if path.suffix.lower() in YAML_SUFFIXES:
        data = read_yaml(path)
        geometry = data.get("geometry") if isinstance(data, dict) else None
        ref = geometry.get("urdf") if isinstance(geometry, dict) else None
        if isinstance(ref, str) and ref:
            urdf_path = (path.parent / ref) if not Path(ref).is_absolute() else Path(ref)
            out.append((ref, urdf_path.read_bytes()))
    return tuple(out)


def spec_to_yaml(spec: BoomSpec, header: str = "") -> str:
    """The spec as YAML text, with an optional comment header."""
    lines = "".join(f"# {line}\n".replace("# \n", "#\n") for line in header.splitlines())
    return lines + dump_yaml(spec_to_mapping(spec))


def save_spec(spec: BoomSpec, path: str | Path, header: str = "") -> None:
    """Write a spec as YAML or URDF (by suffix), atomically."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in URDF_SUFFIXES:
        write_atomic(path, urdf.spec_to_urdf(spec))
    elif suffix in YAML_SUFFIXES:
        write_atomic(path, spec_to_yaml(spec, header))
    else:
        raise SpecError([Problem(str(path), "", NO_VALUE,
                                 "unknown output format; use .yaml, .yml or .urdf")])
