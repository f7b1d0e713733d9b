"""Software in the loop: the generated C control step, compiled, in boomtool's simulator.

:class:`CBackend` is a :class:`boomtool.core.backend.StepBackend`: for a spec it builds the
default float C package (what ``boomtool export`` writes), adds a small shim
(``templates/c/sil_shim.c.j2``) and compiles both into a shared library that the simulator calls
through ctypes every step, with the simulator's :class:`~boomtool.core.control.StepState` as the
step's memory. The schedule the loop uses (start pose, the reported d3 schedule) is the C
package's own look-up (``<prefix>_schedule_law``). Libraries are cached by a digest of the spec,
boomtool's own sources and templates, the compiler and its flags: in this process, and on disk
in ``$BOOMTOOL_CACHE_DIR`` (default ``$XDG_CACHE_HOME/boomtool`` or ``~/.cache/boomtool``),
written atomically.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import struct
import subprocess
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from boomtool.core.backend import StepImplementation
from boomtool.core.control import Controller, StepResult, StepState
from boomtool.core.errors import ExportError
from boomtool.core.schedule import ScheduleValue
from boomtool.core.spec import BoomSpec

if TYPE_CHECKING:
    from boomtool.core.schedule import Schedule

#: How the library is compiled: the verified flags (warnings are errors), position independent.
SIL_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Wconversion", "-Wpedantic", "-Werror", "-O2",
             "-fPIC", "-shared")
#: The pump "sets the speed" when the step's joint speeds use this share of its flow or more.
PUMP_USED = 1.0 - 1e-4

_DOUBLES = ctypes.POINTER(ctypes.c_double)
#: the shim's io array: inputs (q, command, memory flag), with the memory, the memory and outputs
_INPUTS = struct.Struct("=10d")
_INPUTS_MEMORY = struct.Struct("=28d")
_OUTPUTS = struct.Struct("=27d")
_LOADED: dict[str, StepImplementation] = {}


def cache_dir() -> Path:
    """Where compiled steps are kept: $BOOMTOOL_CACHE_DIR, else $XDG_CACHE_HOME/boomtool, else
    ~/.cache/boomtool."""
    if os.environ.get("BOOMTOOL_CACHE_DIR"):
        return Path(os.environ["BOOMTOOL_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "boomtool"


@functools.cache
def _code_digest() -> str:
    """SHA-256 over boomtool's Python sources and its C templates (a new boomtool builds anew)."""
    from boomtool.adapters.templating import template_dir

    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    files = sorted(root.rglob("*.py")) + sorted((template_dir() / "c").glob("*.j2"))
    for path in files:
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def available() -> bool:
    """Whether a C compiler is on PATH (the C step can be built)."""
    from boomtool.adapters.verify.back_to_back import find_compiler

    try:
        find_compiler()
    except ExportError:
        return False
    return True


@dataclass(frozen=True)
class CBackend:
    """The generated float C step in the loop (picklable: each process builds or loads its own
    copy from the cache)."""

    name: str = "c"

    def implementation(self, spec: BoomSpec) -> StepImplementation:
        from boomtool.adapters.io.loader import spec_to_yaml
        from boomtool.adapters.verify.back_to_back import find_compiler

        cc = find_compiler()
        key = hashlib.sha256("\0".join([spec_to_yaml(spec), _code_digest(), cc, *SIL_FLAGS])
                             .encode()).hexdigest()[:32]
        impl = _LOADED.get(key)
        if impl is None:
            impl = _LOADED[key] = _load(_built(spec, cc, cache_dir() / "sil" / key))
        return impl


def _built(spec: BoomSpec, cc: str, folder: Path) -> Path:
    """The library for ``spec`` in ``folder``, compiled there (atomically) if it is not yet."""
    library = folder / "step.so"
    if library.is_file():
        return library
    from boomtool.adapters.export.c_code import build_c_package
    from boomtool.adapters.export.package import bounded_options, export_options
    from boomtool.adapters.templating import render

    pkg = build_c_package(spec, bounded_options(spec, export_options(None, {})))
    folder.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="build-", dir=folder.parent) as tmp:
        stage = Path(tmp) / "step"
        stage.mkdir()
        for name, text in pkg.files.items():
            if name.endswith((".c", ".h")) and "/" not in name:
                (stage / name).write_text(text)
        shim = render("c/sil_shim.c.j2", p=pkg.prefix, P=pkg.prefix.upper(),
                      valve_model=pkg.context.get("valve_model", False),
                      valve_dead_band=pkg.context.get("valve_dead_band", False))
        (stage / "sil_shim.c").write_text(shim)
        (stage / "prefix").write_text(pkg.prefix)
        sources = [str(p) for p in sorted(stage.glob("*.c"))]
        done = subprocess.run([cc, *SIL_FLAGS, f"-I{stage}", *sources, "-lm", "-o",
                               str(stage / "step.so")], capture_output=True, text=True)
        if done.returncode != 0:
            raise ExportError(f"compiling the C step for the loop failed:\n"
                              f"{done.stderr.strip()[-2000:]}")
        try:
            os.replace(stage, folder)
        except OSError:  # another process built it first (same key: the same library)
            if not library.is_file():
                raise
    return library


def _load(library: Path) -> StepImplementation:
    prefix = (library.parent / "prefix").read_text().strip()
    lib = ctypes.CDLL(str(library))
    step = getattr(lib, f"{prefix}_sil_step")
    step.argtypes = None  # called with a ready pointer: no conversion per call
    step.restype = None
    schedule = getattr(lib, f"{prefix}_sil_schedule")
    schedule.argtypes = [ctypes.c_double, ctypes.c_double, _DOUBLES]
    schedule.restype = None
    valve = getattr(lib, f"{prefix}_sil_valve")
    valve.argtypes = [_DOUBLES, _DOUBLES]
    valve.restype = None
    c_step = CStep(lib, step, valve)
    return StepImplementation("c", c_step, c_step.valve,
                              cast("Schedule", CSchedule(lib, schedule)))


class CStep:
    """The compiled step as a :class:`boomtool.core.backend.StepFunction`. Flags it has no bit
    for are measured on its output: ``pump_limited`` when its joint speeds use the pump's flow."""

    def __init__(self, lib: ctypes.CDLL, step, valve):
        self._lib = lib  # keeps the library loaded
        self._step = step
        self._valve = valve
        #: the shim's io array (templates/c/sil_shim.c.j2) and a pointer to it
        self._io: Any = (ctypes.c_double * 37)()
        self._io_pointer = ctypes.cast(self._io, _DOUBLES)
        self._buffer = memoryview(self._io).cast("B")  # packed and read with struct
        self._speed: Any = (ctypes.c_double * 4)()
        self._valve_out: Any = (ctypes.c_double * 4)()

    def __call__(self, ctrl: Controller, q: tuple[float, ...], r_dot: float, z_dot: float,
                 slew_rate: float = 0.0, couple_slew: bool = False,
                 state: StepState | None = None) -> StepResult:
        buffer = self._buffer
        if state is None:
            _INPUTS.pack_into(buffer, 0, *q, r_dot, z_dot, slew_rate, float(couple_slew),
                              ctrl.dt, 0.0)
        else:
            _INPUTS_MEMORY.pack_into(buffer, 0, *q, r_dot, z_dot, slew_rate,
                                     float(couple_slew), ctrl.dt, 1.0, *state.speed,
                                     *state.tip, *state.tip_rate, *state.pipe, *state.valve)
        self._step(self._io_pointer)
        got = _OUTPUTS.unpack_from(buffer, 80)
        if state is not None:
            state.speed[:] = got[0:4]
            state.tip[:] = got[4:7]
            state.tip_rate[:] = got[7:10]
            state.pipe[:] = got[10:14]
            state.valve[:] = got[14:18]
        speeds = (got[18], got[19], got[20], got[21])
        sat, blocked, flags = int(got[24]), int(got[25]), int(got[26])
        return StepResult(speeds, got[22],
                          (bool(sat & 1), bool(sat & 2), bool(sat & 4), bool(sat & 8)),
                          (bool(blocked & 1), bool(blocked & 2), bool(blocked & 4),
                           bool(blocked & 8)),
                          bool(flags & 4), got[23], _pump_used_up(ctrl, q, speeds),
                          bool(flags & 16), bool(flags & 32))

    def valve(self, ctrl: Controller, speeds: Sequence[float]) -> tuple[float, ...]:
        """The C's valve commands for joint speeds (the dead-band jump)."""
        self._speed[:] = speeds
        self._valve(self._speed, self._valve_out)
        return tuple(self._valve_out)


def _pump_used_up(ctrl: Controller, q: tuple[float, ...], speeds: tuple[float, ...]) -> bool:
    if ctrl.pump is None:
        return False
    dpos, dneg = ctrl.pump.displacement(q)
    used = 0.0
    for i in range(4):
        v = speeds[i]
        used += dpos[i] * v if v > 0.0 else -dneg[i] * v
    return bool(used >= ctrl.pump.flow * PUMP_USED)


class CSchedule:
    """The C package's schedule look-up (``<prefix>_schedule_law``: d3 and the gradient of the
    bilinear d3 surface, in float) as a :class:`boomtool.core.schedule.Schedule`."""

    def __init__(self, lib: ctypes.CDLL, function):
        self._lib = lib
        self._function = function
        self._out = (ctypes.c_double * 3)()

    def evaluate_scalar(self, r: float, z: float) -> tuple[float, float, float]:
        self._function(r, z, self._out)
        return self._out[0], self._out[1], self._out[2]

    def evaluate(self, r: np.ndarray, z: np.ndarray) -> ScheduleValue:
        r, z = np.broadcast_arrays(np.asarray(r, dtype=float), np.asarray(z, dtype=float))
        values = np.array([self.evaluate_scalar(float(a), float(b))
                           for a, b in zip(r.ravel(), z.ravel(), strict=True)]).reshape(
            (*r.shape, 3)) if r.size else np.zeros((*r.shape, 3))
        return ScheduleValue(values[..., 0], values[..., 1], values[..., 2])


def clear_loaded() -> None:
    """Forget the libraries loaded in this process (tests that build anew)."""
    _LOADED.clear()


__all__ = [
    "SIL_FLAGS",
    "CBackend",
    "CSchedule",
    "CStep",
    "available",
    "cache_dir",
    "clear_loaded",
]
