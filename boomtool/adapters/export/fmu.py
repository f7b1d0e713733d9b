"""The control step as an FMI 2.0 co-simulation FMU (``boomtool export --target fmu``).

The FMU wraps the default float C package (tables, control step, calibration constants) in the
FMI 2.0 C API (``templates/fmu/fmu.c.j2``): joint sensor readings and joystick deflections in,
joint speed commands, scale, the schedule's d3 and the step's flags out, units in the model
description. It carries its sources (``sources/``) and a binary for this platform
(``binaries/<platform>/<prefix>.so``), built with the C compiler on PATH. The archive is
deterministic: fixed entry order, times and permissions, a GUID derived from the spec's hash.

FMI 2.0 rather than 3.0: every co-simulation tool in use with cranes' hydraulics (Simulink,
Amesim, SimulationX, OpenModelica, fmpy) imports 2.0, the controller needs nothing 3.0 adds
(clocks would describe its sampling, arrays its joints), and 2.0 is what fmpy validates here.
"""

from __future__ import annotations

import hashlib
import io
import platform
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

from boomtool.adapters.export.c_code import CPackage, build_c_package
from boomtool.adapters.export.options import ExportOptions
from boomtool.adapters.io.files import write_atomic
from boomtool.adapters.templating import render
from boomtool.core.errors import ExportError
from boomtool.core.spec import JOINT_NAMES, BoomSpec
from boomtool.core.version import __version__

#: Compiler flags of the FMU's binary (the wrapper is C99; only the fmi2 functions are exported).
FMU_FLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra",
             "-Werror")
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


@dataclass(frozen=True)
class FmuVariable:
    """One ScalarVariable of the model description."""

    name: str
    vr: int
    causality: str
    variability: str
    unit: str
    description: str
    type: str = "Real"
    start: str | None = None
    initial: str | None = None


@dataclass(frozen=True)
class FmuPackage:
    """The FMU archive's bytes and what it was made from."""

    data: bytes
    prefix: str
    guid: str
    c_package: CPackage
    model_description: str
    variables: tuple[FmuVariable, ...]
    tip_speed: float
    slew_speed: float
    period: float

    @property
    def file_name(self) -> str:
        return f"{self.prefix}.fmu"


def fmi_platform() -> str:
    """This machine's FMI 2.0 platform folder (binaries/<platform>)."""
    bits = "64" if sys.maxsize > 2**32 else "32"
    system = platform.system()
    if system == "Linux":
        return f"linux{bits}"
    if system == "Darwin":
        return f"darwin{bits}"
    if system == "Windows":
        return f"win{bits}"
    raise ExportError(f"an FMU binary for {system} cannot be named in FMI 2.0")


def _library_suffix() -> str:
    return {"Darwin": ".dylib", "Windows": ".dll"}.get(platform.system(), ".so")


def _guid(digest: str) -> str:
    h = hashlib.sha256(f"boomtool {__version__} fmu {digest}".encode()).hexdigest()
    return f"{{{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}}}"


def _variables(spec: BoomSpec, tip_speed: float, slew_speed: float, period: float
               ) -> tuple[FmuVariable, ...]:
    def unit(name: str, speed: bool) -> str:
        base = "rad" if spec.joints[name].kind == "revolute" else "m"
        return f"{base}/s" if speed else base

    out = [FmuVariable(f"sensor.{n}", i, "input", "continuous", unit(n, False),
                       f"{n} sensor reading (its own zero and sense: q = sign * reading + "
                       f"offset)", start="0")
           for i, n in enumerate(JOINT_NAMES)]
    out += [FmuVariable(f"joystick.{axis}", 4 + i, "input", "continuous", "1",
                        f"joystick deflection -1 .. 1, {text}", start="0")
            for i, (axis, text) in enumerate((("radial", "tip along r"),
                                              ("vertical", "tip along z"),
                                              ("slew", "slewing")))]
    out += [FmuVariable(f"speed.{n}", 10 + i, "output", "discrete", unit(n, True),
                        f"{n} speed command (model convention)", start="0", initial="exact")
            for i, n in enumerate(JOINT_NAMES)]
    out += [FmuVariable(f"actuator.{n}", 14 + i, "output", "discrete", unit(n, True),
                        f"{n} speed command in the actuator's (sensor's) sense", start="0",
                        initial="exact")
            for i, n in enumerate(JOINT_NAMES)]
    out += [FmuVariable("scale", 18, "output", "discrete", "1",
                        "scale applied to the tip command, 0 .. 1", start="0", initial="exact"),
            FmuVariable("d3_schedule", 19, "output", "discrete", "m",
                        "the schedule's extension at the tip", start="0", initial="exact")]
    out += [FmuVariable(name, vr, "output", "discrete", "", text, type="Integer", start="0",
                        initial="exact")
            for name, vr, text in (("flags", 20, "step flags: 1 NaN, 2 clipped, 4 singular, "
                                                 "8 input invalid, 16 accel limited, "
                                                 "32 deviated"),
                                   ("saturated", 21, "bit i: joint i at its speed limit"),
                                   ("blocked", 22, "bit i: a position limit stopped joint i"))]
    out += [FmuVariable("tip_speed", 30, "parameter", "tunable", "m/s",
                        "tip speed at full radial or vertical deflection", start=repr(tip_speed),
                        initial="exact"),
            FmuVariable("slew_speed", 31, "parameter", "tunable", "rad/s",
                        "slew speed at full slew deflection", start=repr(slew_speed),
                        initial="exact"),
            FmuVariable("period", 32, "parameter", "fixed", "s",
                        "the control step's period (it runs at k * period)", start=repr(period),
                        initial="exact")]
    return tuple(out)


def build_fmu(spec: BoomSpec, options: ExportOptions | None = None,
              period: float = 1e-3) -> FmuPackage:
    """The FMU of ``spec``'s float C package (``options``: as for the C export, float32;
    :func:`boomtool.adapters.export.package.export_fmu` bounds its table budget first)."""
    from boomtool.adapters.verify.back_to_back import find_compiler
    from boomtool.core.scenarios import scenario_speed

    options = options or ExportOptions()
    if options.storage != "float32":
        raise ExportError(f"--target fmu wraps the float C step; storage {options.storage!r} "
                          f"is only available for --target c")
    pkg = build_c_package(spec, options)
    prefix = pkg.prefix
    slew = spec.joints["slew"]
    tip_speed = float(scenario_speed(spec))
    slew_speed = float(max(slew.speed_pos, slew.speed_neg))
    guid = _guid(pkg.spec_sha256)
    sources = {name: text for name, text in pkg.files.items()
               if name.endswith((".c", ".h")) and "/" not in name}
    sources[f"{prefix}_fmu.c"] = render("fmu/fmu.c.j2", p=prefix, guid=guid, period=repr(period),
                                        tip_speed=repr(tip_speed), slew_speed=repr(slew_speed))
    variables = _variables(spec, tip_speed, slew_speed, period)
    outputs = [i + 1 for i, v in enumerate(variables) if v.causality == "output"]
    description = render("fmu/modelDescription.xml.j2", model_name=spec.name, guid=guid,
                         version=__version__, spec_sha256=pkg.spec_sha256, p=prefix,
                         sources=sorted(n for n in sources if n.endswith(".c")),
                         period=repr(period), variables=variables, outputs=outputs)
    binary = _compile(find_compiler(), sources)
    entries = {"modelDescription.xml": description.encode("utf-8"),
               f"binaries/{fmi_platform()}/{prefix}{_library_suffix()}": binary}
    entries.update({f"sources/{name}": text.encode("utf-8") for name, text in sources.items()})
    return FmuPackage(_zip(entries), prefix, guid, pkg, description, variables, tip_speed,
                      slew_speed, period)


def _compile(cc: str, sources: dict[str, str]) -> bytes:
    with tempfile.TemporaryDirectory(prefix="boomtool-fmu-") as tmp:
        folder = Path(tmp)
        for name, text in sources.items():
            (folder / name).write_text(text)
        c_files = sorted(n for n in sources if n.endswith(".c"))
        done = subprocess.run([cc, *FMU_FLAGS, "-I.", *c_files, "-lm", "-o", "model.so"],
                              cwd=folder, capture_output=True, text=True)
        if done.returncode != 0:
            raise ExportError(f"compiling the FMU's binary failed:\n{done.stderr.strip()[-2000:]}")
        return (folder / "model.so").read_bytes()


def _zip(entries: dict[str, bytes]) -> bytes:
    """A zip of ``entries`` with fixed order, times and permissions (byte-identical again)."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            archive.writestr(info, entries[name])
    return buffer.getvalue()


def write_fmu(fmu: FmuPackage, out_dir: Path) -> Path:
    """Write the FMU into ``out_dir`` atomically; returns its path."""
    path = Path(out_dir) / fmu.file_name
    write_atomic(path, fmu.data)
    return path


def verify_fmu(spec: BoomSpec, fmu: FmuPackage, path: Path, traces) -> list:
    """fmpy's validation of the FMU at ``path`` and its simulation by fmpy on each of
    ``traces`` ((name, JoystickTrace, start (r, z), slew) tuples) against the Python step on the
    package's tables, fed the same sensor positions: a list of
    :class:`boomtool.adapters.verify.back_to_back.Check`. Needs fmpy (pip install fmpy)."""
    import numpy as np

    from boomtool.adapters.verify.back_to_back import STEP_TOL, Check
    from boomtool.core.backend import PythonOnSchedule
    from boomtool.core.replay import replay_joystick
    from boomtool.core.simulate import CMD_SPEED_COLUMNS
    from boomtool.core.tables import TableTwinSchedule

    try:
        import fmpy
        from fmpy.validation import validate_fmu
    except ImportError:
        raise ExportError("verifying an FMU needs fmpy: pip install fmpy") from None
    problems = validate_fmu(str(path))
    checks = [Check("fmpy validation" + (": " + "; ".join(problems)[:300] if problems else ""),
                    float(len(problems)), 0.0, "problems", 1)]
    oracle = PythonOnSchedule(TableTwinSchedule(fmu.c_package.tables))  # type: ignore[arg-type]
    joints = [spec.joints[n] for n in JOINT_NAMES]
    limits = np.array([max(j.speed_pos, j.speed_neg) for j in joints])
    sign = np.array([float(j.reading_sign) for j in joints])
    offset = np.array([j.zero_offset for j in joints])
    names = [v.name for v in fmu.variables]
    inputs = [name for name in names if name.startswith(("sensor.", "joystick."))]
    outputs = [f"speed.{n}" for n in JOINT_NAMES]
    for label, trace, start, slew in traces:
        run = replay_joystick(spec, trace, start, fmu.tip_speed, dt=fmu.period, slew=slew,
                              backend=oracle, path_error=False).run.series
        t = run[:, 0]
        held = np.clip(np.searchsorted(trace.t, t + 1e-12, side="right") - 1, 0, None)
        table = np.zeros(len(t), dtype=[("time", float)] + [(name, float) for name in inputs])
        table["time"] = t
        readings = sign * (run[:, 2:6] - offset)
        for i, joint in enumerate(JOINT_NAMES):
            table[f"sensor.{joint}"] = readings[:, i]
        for i, axis in enumerate(("radial", "vertical", "slew")):
            table[f"joystick.{axis}"] = trace.deflection[held, i]
        result = fmpy.simulate_fmu(str(path), fmi_type="CoSimulation", start_time=0.0,
                                   stop_time=float(t[-1] + fmu.period),
                                   step_size=fmu.period, output_interval=fmu.period,
                                   input=table, output=outputs)
        got = np.column_stack([result[o] for o in outputs])
        # the FMU's outputs after DoStep(t_k) are the step at t_k: fmpy records them at t_k+1
        n = min(len(got) - 1, len(run))
        err = np.abs(got[1:n + 1] - run[:n, CMD_SPEED_COLUMNS]) / limits
        checks.append(Check(f"FMU (fmpy) vs Python step, {label}: speeds",
                            float(err.max()), STEP_TOL, "of limit", n))
    return checks
