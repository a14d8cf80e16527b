"""Types every planner and bound shares: the waypoints of a path, the task limits, the yaw
bookkeeping.

The task is the container frame's (x, y, z, yaw) in the robot base frame: metres and radians.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from slosh_cli.errors import ModelError


def wrap_angle(a: float) -> float:
    """An angle wrapped to [-pi, pi), rad."""
    return (a + np.pi) % (2 * np.pi) - np.pi


def unwrap_near(angle: float, near: float) -> float:
    """The equivalent of ``angle`` (rad) nearest to ``near``."""
    return near + wrap_angle(angle - near)


@dataclass(frozen=True)
class Waypoint:
    """A container pose to reach: position (3,) m, yaw rad (None: keep), pass without stopping."""

    position: np.ndarray
    yaw: float | None = None
    pass_through: bool = False
    name: str = "waypoint"


@dataclass(frozen=True)
class TaskLimits:
    """Generator limits of the task (x, y, z, yaw), per degree of freedom.

    Attributes:
        velocity, acceleration, jerk: arrays (4,), all > 0 (SI; yaw in rad).
    """

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray

    def __post_init__(self) -> None:
        for name in ("velocity", "acceleration", "jerk"):
            val = np.asarray(getattr(self, name), dtype=float)
            if val.shape != (4,) or not np.all(np.isfinite(val)) or np.any(val <= 0):
                raise ModelError(f"task {name} limits must be 4 finite numbers > 0, got {val}")
            val.setflags(write=False)
            object.__setattr__(self, name, val)

    @classmethod
    def from_scalars(cls, velocity: float, acceleration: float, jerk: float,
                     yaw_velocity: float, yaw_acceleration: float,
                     yaw_jerk: float | None = None) -> "TaskLimits":
        """The same translational limit on x, y, z; yaw jerk defaults to 10 x yaw acceleration / s."""
        yj = 10.0 * yaw_acceleration if yaw_jerk is None else yaw_jerk
        return cls(np.array([velocity] * 3 + [yaw_velocity]),
                   np.array([acceleration] * 3 + [yaw_acceleration]),
                   np.array([jerk] * 3 + [yj]))

    def scaled(self, acc_scale: float, jerk_scale: float) -> "TaskLimits":
        """Translational acceleration and jerk scaled (yaw untouched: it does not slosh)."""
        a = self.acceleration.copy()
        j = self.jerk.copy()
        a[:3] *= acc_scale
        j[:3] *= jerk_scale
        return TaskLimits(self.velocity.copy(), a, j)


def task_targets(waypoints: list[Waypoint], start: np.ndarray) -> np.ndarray:
    """Waypoint task vectors (N, 4), each yaw unwrapped to the equivalent nearest the previous."""
    out = []
    yaw = float(start[3])
    for wp in waypoints:
        if wp.yaw is not None:
            yaw = unwrap_near(wp.yaw, yaw)
        out.append([*np.asarray(wp.position, dtype=float), yaw])
    return np.array(out)


def min_travel_time(waypoints: list[Waypoint], start: np.ndarray, limits: TaskLimits) -> float:
    """A lower bound of the time to visit ``waypoints`` from ``start`` (x, y, z, yaw): each leg
    at least its largest per-axis distance over that axis's velocity limit, s."""
    pts = np.vstack([np.asarray(start, dtype=float)[None, :4], task_targets(waypoints, start)])
    legs = np.abs(np.diff(pts, axis=0)) / np.asarray(limits.velocity)[None, :]
    return float(np.sum(np.max(legs, axis=1)))


def min_path_time(waypoints: list[Waypoint], start: np.ndarray, limits: TaskLimits) -> float:
    """A lower bound of the path's time with all its limits, s: :func:`min_travel_time`, or each
    stop-to-stop segment (pass-through waypoints inside) at least the per-axis rest-to-rest
    time that the acceleration and jerk limits allow on its straight per-axis distance d,
    2 sqrt(d / a) (bang-bang acceleration) and (32 d / j)^(1/3) (bang-bang jerk), if longer."""
    targets = task_targets(waypoints, start)
    stops = np.vstack([np.asarray(start, dtype=float)[None, :4],
                       targets[[not w.pass_through for w in waypoints]]])
    d = np.abs(np.diff(stops, axis=0))
    rest = np.maximum(2.0 * np.sqrt(d / np.asarray(limits.acceleration)[None, :]),
                      np.cbrt(32.0 * d / np.asarray(limits.jerk)[None, :]))
    return max(min_travel_time(waypoints, start, limits),
               float(np.sum(np.max(rest, axis=1), initial=0.0)))


REACHABLE_MARGIN = 10.0
"""How far above what the path can ever reach a limit is kept as given (reachable_limits)."""


def reachable_limits(limits: TaskLimits, waypoints: list[Waypoint], start: np.ndarray,
                     jerk_limited: bool = True) -> TaskLimits:
    """The limits with a velocity or acceleration no motion of this path can come near lowered
    to REACHABLE_MARGIN times what it can reach: a rest-to-rest motion whose axis travels D in
    total (the legs' per-axis distances summed, taken as at least 1 m or 1 rad) reaches at most the acceleration
    (j^2 D / 2)^(1/3) (bang-bang jerk) and the speed sqrt(a D) (bang-bang acceleration). Such a
    limit never binds, so lowering it changes no plan; it keeps the solvers' numbers in range
    (a velocity limit of 1e9 m/s made the minimum-time SOCP report no solution)."""
    pts = np.vstack([np.asarray(start, dtype=float)[None, :4], task_targets(waypoints, start)])
    # at least 1 m (1 rad): only limits far beyond any path of a robot cell are touched
    travel = np.maximum(np.sum(np.abs(np.diff(pts, axis=0)), axis=0), 1.0)
    jerk = np.asarray(limits.jerk, dtype=float)
    acc = np.asarray(limits.acceleration, dtype=float)
    if jerk_limited:   # without the jerk limit (bound --no-jerk) any acceleration is reachable
        acc = np.minimum(acc, REACHABLE_MARGIN * np.cbrt(jerk**2 * travel / 2.0))
    vel = np.minimum(limits.velocity, REACHABLE_MARGIN * np.sqrt(acc * travel))
    if np.array_equal(acc, limits.acceleration) and np.array_equal(vel, limits.velocity):
        return limits
    return dataclasses.replace(limits, velocity=vel, acceleration=acc)


VERTICAL_ACC_SHARE = 0.8
"""The largest vertical acceleration a plan uses, as a share of g (:func:`vertical_held`)."""


def vertical_held(limits: TaskLimits) -> TaskLimits:
    """The limits with the vertical acceleration at most VERTICAL_ACC_SHARE g. A container
    accelerated downward at g or more no longer holds its liquid (the effective gravity g + a_z
    of the pendulum, docs/physics-notes.md, reaches 0: the models have no frequency left), and a
    lift that brakes at 12 m/s^2 is such a motion; the share below 1 keeps the pendulum's
    frequency at least sqrt(0.2) of its own. Both directions, as the task limits are symmetric."""
    from slosh_cli.core.liquid.model import G

    cap = VERTICAL_ACC_SHARE * G
    if limits.acceleration[2] <= cap:
        return limits
    acc = np.asarray(limits.acceleration, dtype=float).copy()
    acc[2] = cap
    return dataclasses.replace(limits, acceleration=acc)


def stop_distances(waypoints: list[Waypoint], start: np.ndarray) -> list[float]:
    """Straight-line distances (m) from stop to stop (the start pose first), pass-through
    waypoints skipped."""
    pts = np.vstack([np.asarray(start, dtype=float)[None, :3],
                     [np.asarray(w.position, dtype=float) for w in waypoints if not w.pass_through]])
    return [float(d) for d in np.linalg.norm(np.diff(pts, axis=0), axis=1)]
