"""Online trajectory generation over the 4-D task (x, y, z, yaw) with ruckig (paper Section II).

Every controller cycle the generator plans a jerk-limited, time-optimal profile from the *actual*
task state to the current target and returns its state one sample later: that is the reference
the QP tracks. Units: m, m/s, m/s^2, m/s^3 for x, y, z; rad, rad/s, rad/s^2, rad/s^3 for yaw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.errors import InfeasibleError, ModelError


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


@dataclass(frozen=True)
class OtgSample:
    """Generator state one sample ahead: position, velocity, acceleration (4,) and whether the
    profile has reached its target (``finished``)."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    finished: bool


class TaskOtg:
    """A ruckig generator of 4 DoF stepped at the controller's sample time."""

    def __init__(self, dt: float, limits: TaskLimits) -> None:
        import ruckig  # local: keep the core import cheap

        self._rk = ruckig
        self.dt = float(dt)
        self._otg = ruckig.Ruckig(4, self.dt)
        self._inp = ruckig.InputParameter(4)
        self._out = ruckig.OutputParameter(4)
        # phase synchronisation: straight lines for rest-to-rest moves (ruckig falls back to time
        # synchronisation when the state does not allow it)
        self._inp.synchronization = ruckig.Synchronization.Phase
        self.set_limits(limits)

    def set_limits(self, limits: TaskLimits) -> None:
        self.limits = limits
        self._inp.max_velocity = limits.velocity.tolist()
        self._inp.max_acceleration = limits.acceleration.tolist()
        self._inp.max_jerk = limits.jerk.tolist()

    def step(self, position: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
             target: np.ndarray, target_velocity: np.ndarray | None = None) -> OtgSample:
        """Plan from the given (actual) state to ``target`` and return the state after one sample."""
        inp, out = self._inp, self._out
        inp.current_position = np.asarray(position, dtype=float).tolist()
        inp.current_velocity = np.asarray(velocity, dtype=float).tolist()
        inp.current_acceleration = np.asarray(acceleration, dtype=float).tolist()
        inp.target_position = np.asarray(target, dtype=float).tolist()
        inp.target_velocity = ([0.0] * 4 if target_velocity is None
                               else np.asarray(target_velocity, dtype=float).tolist())
        inp.target_acceleration = [0.0] * 4
        try:
            res = self._otg.update(inp, out)
        except RuntimeError as exc:  # ruckig raises on invalid input
            raise InfeasibleError(f"trajectory generator failed: {exc}") from exc
        if res not in (self._rk.Result.Working, self._rk.Result.Finished):
            raise InfeasibleError(f"trajectory generator failed ({res}) from state "
                                  f"{np.round(position, 4)} to target {np.round(target, 4)}")
        return OtgSample(np.array(out.new_position), np.array(out.new_velocity),
                         np.array(out.new_acceleration), res == self._rk.Result.Finished)

    def duration(self) -> float:
        """Duration of the profile planned by the last ``step`` (s)."""
        return float(self._out.trajectory.duration)
