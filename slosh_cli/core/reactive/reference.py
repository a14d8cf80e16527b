"""Reference sources for the controller: what it tracks, one sample ahead.

The seam
--------
A reference source is any object with::

    next(x, xd, xdd) -> Reference

called once per cycle with the *actual* task state (x, y, z, yaw; its velocity; the acceleration
estimate) and returning the reference one sample later, which waypoint it is heading for and
whether the motion is finished (the last stop reached). It owns the waypoint logic (stops,
pass-through). The default is :class:`OtgReference` (ruckig from the actual state, the paper's
scheme); a precomputed time-optimal container trajectory (``--method optimal``) only has to return
its sample at the next time step from ``next`` (ignoring or using the actual state as it likes) and
``finished=True`` once its last sample is reached and the actual state has arrived.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np

from slosh_cli.core.paths import TaskLimits
from slosh_cli.core.reactive.otg import TaskOtg


@dataclass(frozen=True)
class Reference:
    """One reference sample: position, velocity, acceleration (4,) of (x, y, z, yaw); the index of
    the waypoint being approached; ``finished`` once the last stop is reached."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    target: int
    finished: bool


class ReferenceSource(Protocol):
    def next(self, x: np.ndarray, xd: np.ndarray, xdd: np.ndarray) -> Reference: ...


@dataclass(frozen=True)
class ArrivalTolerance:
    """When the container counts as arrived at a stop: position (m), yaw (rad), speed (m/s, rad/s)."""

    position: float = 1e-4
    yaw: float = 1e-3
    speed: float = 1e-3


def pass_speed_for_distance(d: float, a: float, j: float) -> float:
    """Largest speed from which a jerk-limited stop takes at most half the distance d:
    v^2 / (2 a) + v a / (2 j) <= d / 2 (so a pass-through speed never forces an overshoot of the
    next waypoint nor needs more than the previous gap to build up)."""
    b = a / (2 * j)
    return float(a * (-b + np.sqrt(b * b + d / a)))


class OtgReference:
    """The paper's generator: ruckig from the actual task state to the current waypoint.

    Args:
        targets: waypoint task positions (N, 4), yaw unwrapped.
        pass_through: (N,) bools; a pass-through waypoint is reached with a velocity along the
            chord from the previous to the next waypoint (``pass_speed`` times the translational
            velocity limit, capped by :func:`pass_speed_for_distance` of the shorter neighbouring
            gap with the leg's acceleration and jerk limits) and the generator switches to the next waypoint once the reference has
            reached it or the container is within ``pass_radius``.
        leg_limits: generator limits per leg (a leg ends at a stop; one entry per stop).
        dt: sample time.
        start: task position at the start (4,).
        resync: (position, velocity) deviation of the actual state from the generator's previous
            output above which the generator restarts from the actual state (always the case
            when a constraint bends the motion). Below it, the actual state *is* the previous
            output to within the tolerance and the generator continues its own profile: replanning
            from a state that differs only by rounding makes ruckig re-synchronise its DoFs
            differently each cycle, which alone produces millimetre overshoots.
    """

    def __init__(self, targets: np.ndarray, pass_through: Sequence[bool], leg_limits: Sequence[TaskLimits],
                 dt: float, start: np.ndarray, pass_radius: float = 0.005, pass_speed: float = 0.5,
                 tol: ArrivalTolerance = ArrivalTolerance(),
                 resync: tuple[float, float] = (1e-4, 5e-3)) -> None:
        self.targets = np.asarray(targets, dtype=float)
        self.pass_through = [bool(p) for p in pass_through]
        self.leg_limits = list(leg_limits)
        self.tol = tol
        self.pass_radius = pass_radius
        self.otg = TaskOtg(dt, self.leg_limits[0])
        self.index = 0
        self.leg = 0
        self.finished = False
        self._otg_done = False
        self._last = None
        self.restarts = 0
        self.restart_log: list[tuple[float, float]] = []
        self.resync = resync
        prev = np.asarray(start, dtype=float)
        self.target_velocity = np.zeros_like(self.targets)
        for i, wp in enumerate(self.targets):
            if self.pass_through[i] and i + 1 < len(self.targets):
                chord = self.targets[i + 1, :3] - prev[:3]
                nrm = np.linalg.norm(chord)
                if nrm > 1e-9:
                    lim = self.leg_limits[min(self._leg_of(i), len(self.leg_limits) - 1)]
                    d = min(np.linalg.norm(wp[:3] - prev[:3]), np.linalg.norm(self.targets[i + 1, :3] - wp[:3]))
                    speed = min(pass_speed * float(np.min(lim.velocity[:3])),
                                pass_speed_for_distance(d, float(np.min(lim.acceleration[:3])),
                                                        float(np.min(lim.jerk[:3]))))
                    self.target_velocity[i, :3] = speed * chord / nrm
            prev = wp

    def _leg_of(self, i: int) -> int:
        return sum(1 for p in self.pass_through[:i] if not p)

    def _arrived(self, x: np.ndarray, xd: np.ndarray, wp: np.ndarray) -> bool:
        t = self.tol
        return (self._otg_done and np.linalg.norm(x[:3] - wp[:3]) <= t.position
                and abs(x[3] - wp[3]) <= t.yaw and np.linalg.norm(xd[:3]) <= t.speed
                and abs(xd[3]) <= t.speed)

    def next(self, x: np.ndarray, xd: np.ndarray, xdd: np.ndarray) -> Reference:
        while not self.finished:
            wp = self.targets[self.index]
            if self.pass_through[self.index]:
                switch = self._otg_done or np.linalg.norm(x[:3] - wp[:3]) <= self.pass_radius
            else:
                switch = self._arrived(x, xd, wp)
                if switch:
                    self.leg += 1
                    if self.leg < len(self.leg_limits):
                        self.otg.set_limits(self.leg_limits[self.leg])
            if not switch:
                break
            self._otg_done = False
            self.index += 1
            if self.index >= len(self.targets):
                self.finished = True
                self.index = len(self.targets) - 1
        wp = self.targets[self.index]
        if self.finished:
            self._last = None
            z = np.zeros(4)
            return Reference(wp.copy(), z, z, self.index, True)
        last = self._last
        if (last is not None and np.max(np.abs(x - last.position)) <= self.resync[0]
                and np.max(np.abs(xd - last.velocity)) <= self.resync[1]):
            x, xd, xdd = last.position, last.velocity, last.acceleration  # continue own profile
        else:
            self.restarts += 1
            if last is not None:
                self.restart_log.append((float(np.max(np.abs(x - last.position))),
                                         float(np.max(np.abs(xd - last.velocity))),
                                         int(np.argmax(np.abs(x - last.position))), self.index))
        s = self.otg.step(x, xd, xdd, wp, self.target_velocity[self.index])
        self._last = s
        self._otg_done = s.finished
        return Reference(s.position, s.velocity, s.acceleration, self.index, False)
