"""Which implementation of the control step a simulation runs in its loop.

The Python step (:func:`boomtool.core.control.control_step`) is the reference. A backend
gives, for the spec a controller is made from, a :class:`StepImplementation`: the step
function, the valve-command function that follows it (the dead-band jump), and the schedule the
step carries (the exported C carries its look-up tables: the loop's own uses of the schedule,
the start pose among them, read the same values). The generated C step compiled into the loop
(software in the loop) is :class:`boomtool.adapters.sil.CBackend`; the core knows it only by
this protocol.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from boomtool.core.control import (
    Controller,
    StepResult,
    StepState,
    control_step,
    valve_commands,
)

if TYPE_CHECKING:
    from boomtool.core.schedule import Schedule
    from boomtool.core.spec import BoomSpec


class StepFunction(Protocol):
    """A control step with :func:`boomtool.core.control.control_step`'s signature: the joint
    speeds for state q [rad, rad, rad, m] and the tip command (ṙ, ż [m/s], slew rate [rad/s],
    Cartesian coupling); ``state``: the memory between calls, updated in place."""

    def __call__(self, ctrl: Controller, q: tuple[float, ...], r_dot: float, z_dot: float,
                 slew_rate: float = 0.0, couple_slew: bool = False,
                 state: StepState | None = None) -> StepResult: ...


@dataclass(frozen=True)
class StepImplementation:
    """A control step to run in a loop. name: what was judged (``python``, ``c``); step: the
    step function; valve: joint speeds → valve commands [rad/s, m/s] (the dead-band jump, shape
    (4,)); schedule: the schedule the step carries, or None for the spec's own."""

    name: str
    step: StepFunction
    valve: Callable[[Controller, Sequence[float]], tuple[float, ...]]
    schedule: Schedule | None = None


class StepBackend(Protocol):
    """Makes the :class:`StepImplementation` for the controller of a spec. Picklable: a check
    with ``--jobs`` sends it to its worker processes."""

    @property
    def name(self) -> str: ...

    def implementation(self, spec: BoomSpec) -> StepImplementation: ...


class PythonBackend:
    """The reference: the Python step on the spec's own schedule."""

    name = "python"

    def implementation(self, spec: BoomSpec) -> StepImplementation:
        return PYTHON_STEP


PYTHON_STEP = StepImplementation("python", control_step, valve_commands)
PYTHON = PythonBackend()


@dataclass(frozen=True)
class PythonOnSchedule:
    """The Python step on a given schedule: on the exported tables' twin
    (:class:`boomtool.core.tables.TableTwinSchedule`) the oracle the C step in the loop (and
    the FMU) must equal."""

    schedule: Schedule
    name: str = "python"

    def implementation(self, spec: BoomSpec) -> StepImplementation:
        return StepImplementation("python", control_step, valve_commands, self.schedule)


def step_for(backend: StepBackend | None, spec: BoomSpec) -> StepImplementation:
    """The implementation of ``backend`` (None: the Python step) for ``spec``'s controller."""
    return PYTHON_STEP if backend is None else backend.implementation(spec)
