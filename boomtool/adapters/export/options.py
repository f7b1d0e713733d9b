"""The export's options, declared once: the C (float32 and int16), Structured Text and A2L
exporters take one :class:`ExportOptions`, and the CLI's option defaults are read from it."""

from __future__ import annotations

from dataclasses import dataclass

#: Table storage types (``--fixed int16`` selects the second).
STORAGES: tuple[str, ...] = ("float32", "int16")
#: Export targets: C99, IEC 61131-3 Structured Text, or an FMI 2.0 co-simulation FMU.
TARGETS: tuple[str, ...] = ("c", "st", "fmu")


@dataclass(frozen=True)
class ExportOptions:
    """tolerance: target d3 error of the tables [m]; max_bytes: size cap of the three tables;
    storage: ``float32`` or ``int16``; prefix: C identifier prefix (default from the name);
    node_values: ``minimax`` (d3 nodes fitted to halve the interpolation error) or ``sampled``
    (d3 nodes equal the schedule), see :mod:`boomtool.core.table_design`; target: ``c`` or ``st``;
    a2l: also write ``<prefix>.a2l``; verify: compile the C and check it back to back."""

    tolerance: float = 0.005
    max_bytes: int = 64 * 1024
    storage: str = "float32"
    prefix: str | None = None
    node_values: str = "minimax"
    #: the spec file's bytes and name: the provenance hash is sha256 of these bytes (None: of
    #: the spec's canonical YAML, for specs not read from a file)
    spec_bytes: bytes | None = None
    spec_file: str | None = None
    #: every file the spec was made from, (name, bytes), the spec file first (a YAML and the
    #: URDF it names): when given, the provenance hash covers them all
    #: (:func:`boomtool.adapters.export.c_code.spec_digest`) and replaces spec_bytes/spec_file
    spec_inputs: tuple[tuple[str, bytes], ...] = ()
    #: int16 variant: axis steps rounded up to a power of two millimetres (index by a shift)
    pow2_spacing: bool = False
    target: str = "c"
    a2l: bool = False
    verify: bool = False
