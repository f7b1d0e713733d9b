"""The crane's actuators in the simulator: commanded joint speeds to achieved motion.

Per joint (joint order slew, boom, jib, extension) a proportional valve: a transport delay
(round(delay/dt) steps), a dead band (an overlapped spool: commands below b = dead_band × the
speed limit in their direction give no flow; beyond it the flow grows from zero to the full
speed at the full command, (|u| − b)/(1 − dead_band)), then a first-order lag with time
constant τ, exact for a command held over dt: v += (1 − e^(−dt/τ)) (v_cmd − v). The lag's
state is the valve's delivered speed; the joint moves with it until it reaches a position
limit, where it stops (the cylinder at its end) while the valve may go on delivering
(:func:`integrate`). The controller jumps the dead band (control.valve_commands).

:class:`ValveDynamics` is the data (the spec's ``valve_*`` per joint, or a scaled or default
set for robustness runs); :class:`Plant` is its state in a run. Pure: SI units, no I/O.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from boomtool.core.spec import JOINT_NAMES, BoomSpec

#: A valve model boomtool assumes where a spec gives none, for the robustness runs only: the
#: middle of the typical ranges in shared practice (spool lag 30-100 ms, pilot and hose delay
#: 10-50 ms; crane-motion.md), no dead band. boomtool's default, from no standard.
DEFAULT_VALVE_LAG = 0.06
DEFAULT_VALVE_DELAY = 0.02
#: A valve counts as closed once its delivered speed is this small [rad/s | m/s]: 1 µm/s.
SETTLED_SPEED = 1e-6


@dataclass(frozen=True)
class ValveDynamics:
    """Per joint: lag time constant τ [s], transport delay [s], dead band [share of the speed
    limit in that direction], and the speed limits the dead band refers to [rad/s | m/s]."""

    lag: tuple[float, ...]
    delay: tuple[float, ...]
    dead_band: tuple[float, ...]
    speed_pos: tuple[float, ...]
    speed_neg: tuple[float, ...]

    @classmethod
    def from_spec(cls, spec: BoomSpec) -> ValveDynamics:
        joints = [spec.joints[n] for n in JOINT_NAMES]
        return cls(tuple(j.valve_lag for j in joints), tuple(j.valve_delay for j in joints),
                   tuple(j.valve_dead_band for j in joints),
                   tuple(j.speed_pos for j in joints), tuple(j.speed_neg for j in joints))

    @property
    def ideal(self) -> bool:
        """True when every joint passes its command through unchanged."""
        return not any(self.lag) and not any(self.delay) and not any(self.dead_band)

    @property
    def has_timing(self) -> bool:
        """True when some joint has a lag or a delay (what :meth:`scaled` scales)."""
        return any(self.lag) or any(self.delay)

    def scaled(self, factor: float) -> ValveDynamics:
        """Lag and delay × ``factor`` (dead band unchanged): oil temperature and wear."""
        return dataclasses.replace(self, lag=tuple(v * factor for v in self.lag),
                                   delay=tuple(v * factor for v in self.delay))

    def without_valves(self) -> ValveDynamics:
        """The ideal plant (no lag, delay or dead band)."""
        zero = (0.0,) * len(self.lag)
        return dataclasses.replace(self, lag=zero, delay=zero, dead_band=zero)

    def with_default_timing(self) -> ValveDynamics:
        """:data:`DEFAULT_VALVE_LAG` and :data:`DEFAULT_VALVE_DELAY` on every joint (dead band
        kept): the robustness runs of a spec that gives no valve timing."""
        n = len(self.lag)
        return dataclasses.replace(self, lag=(DEFAULT_VALVE_LAG,) * n,
                                   delay=(DEFAULT_VALVE_DELAY,) * n)


def controller_spec(spec: BoomSpec, dynamics: ValveDynamics | None) -> BoomSpec:
    """The spec whose controller runs on ``dynamics``: ``spec`` itself, but on the ideal plant
    the spec without its valve data (a crane with perfect valves runs a controller tuned for
    them: no braking ahead of a lag that is not there, no dead-band jump)."""
    if dynamics is None or not dynamics.ideal or ValveDynamics.from_spec(spec).ideal:
        return spec
    joints = {name: dataclasses.replace(j, valve_lag=0.0, valve_delay=0.0, valve_dead_band=0.0)
              for name, j in spec.joints.items()}
    return dataclasses.replace(spec, joints=joints)


class Plant:
    """The valves' state in one run at a fixed step ``dt`` [s]: built from a spec (its
    ``valve_*``) or from :class:`ValveDynamics`."""

    def __init__(self, source: BoomSpec | ValveDynamics, dt: float):
        dyn = source if isinstance(source, ValveDynamics) else ValveDynamics.from_spec(source)
        self.dynamics = dyn
        self.dt = dt
        self.ideal = dyn.ideal
        self.delay = [max(round(d / dt), 0) for d in dyn.delay]
        self.queue: list[list[float]] = [[0.0] * d for d in self.delay]
        self.band = [(b * neg, b * pos) for b, pos, neg in
                     zip(dyn.dead_band, dyn.speed_pos, dyn.speed_neg, strict=True)]
        self.spread = [1.0 / (1.0 - b) for b in dyn.dead_band]  # flow per command beyond it
        self.gain = [1.0 - math.exp(-dt / lag) if lag > 0.0 else 1.0 for lag in dyn.lag]
        self.speed = [0.0] * 4

    def step(self, command: tuple[float, ...]) -> tuple[float, ...]:
        """The valves' delivered joint speeds this step for this step's commanded ones."""
        if self.ideal:
            return command
        for i in range(4):
            v = command[i]
            if self.delay[i]:
                self.queue[i].append(v)
                v = self.queue[i].pop(0)
            neg, pos = self.band[i]
            if v >= pos:
                v = (v - pos) * self.spread[i]
            elif v <= -neg:
                v = (v + neg) * self.spread[i]
            else:
                v = 0.0
            self.speed[i] += self.gain[i] * (v - self.speed[i])
        return tuple(self.speed)

    def copy(self) -> Plant:
        """An independent plant in the same state (to try what happens next)."""
        twin = object.__new__(Plant)
        twin.__dict__.update(self.__dict__)
        twin.queue = [list(q) for q in self.queue]
        twin.speed = list(self.speed)
        return twin

    @property
    def settled(self) -> bool:
        """True when nothing is left in the valves: nothing in a delay, and every delivered
        speed within ``SETTLED_SPEED`` of 0 (a lag's tail decays without end)."""
        return (all(-SETTLED_SPEED <= v <= SETTLED_SPEED for v in self.speed)
                and not any(any(q) for q in self.queue))


def integrate(q: list[float], delivered: tuple[float, ...], lower: tuple[float, ...],
              upper: tuple[float, ...], dt: float) -> tuple[float, ...]:
    """Move the joints one step: q += dt × delivered speed, clamped to the position limits (in
    place). Returns the achieved joint speeds: the delivered ones, but 0 for a joint that sits
    at a limit and is pushed into it (the cylinder at its end does not move) [rad/s | m/s]."""
    out = list(delivered)
    for i in range(4):
        v = delivered[i]
        x = q[i]
        lo, hi = lower[i], upper[i]
        if (v < 0.0 and x <= lo) or (v > 0.0 and x >= hi):
            out[i] = 0.0
        x += dt * v
        if x < lo:
            x = lo
        elif x > hi:
            x = hi
        q[i] = x
    return tuple(out)
