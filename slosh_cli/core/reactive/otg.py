"""Online trajectory generation over the 4-D task (x, y, z, yaw) with ruckig (paper Section II).

Every controller cycle the generator plans a jerk-limited, time-optimal profile from the *actual*
task state to the current target and returns its state one sample later: that is the reference
the QP tracks. Units: m, m/s, m/s^2, m/s^3 for x, y, z; rad, rad/s, rad/s^2, rad/s^3 for yaw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.core.paths import TaskLimits
from slosh_cli.errors import InfeasibleError


_RESULT_TEXT = {
    -1: "unclassified error",
    -100: "invalid input (limits or state)",
    -101: "the motion would take longer than the generator's numerical limit (limits far too "
          "small for the distance?)",
    -102: "positional limits exceeded",
    -104: "a zero limit conflicts with the motion",
    -110: "no time-optimal profile found (limits too small or too large for the move?)",
    -111: "the axes could not be synchronised",
}
"""Ruckig's result codes (ruckig/result.hpp), for messages; the Python binding lacks some."""


def _result_code(exc: ValueError) -> int | str:
    """The integer code in ruckig's "-101 is not a valid Result" message."""
    head = str(exc).split(" ", 1)[0]
    try:
        return int(head)
    except ValueError:
        return head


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
        except ValueError as exc:    # a result code the Python binding has no enum member for
            code = _result_code(exc)
            raise InfeasibleError(f"trajectory generator failed: {_RESULT_TEXT.get(code, exc)} "
                                  f"(ruckig result {code}) from state {np.round(position, 4)} "
                                  f"to target {np.round(target, 4)}") from exc
        if res not in (self._rk.Result.Working, self._rk.Result.Finished):
            raise InfeasibleError(f"trajectory generator failed: {_RESULT_TEXT.get(int(res), res)} "
                                  f"(ruckig result {int(res)}) from state "
                                  f"{np.round(position, 4)} to target {np.round(target, 4)}")
        return OtgSample(np.array(out.new_position), np.array(out.new_velocity),
                         np.array(out.new_acceleration), res == self._rk.Result.Finished)

    def duration(self) -> float:
        """Duration of the profile planned by the last ``step`` (s)."""
        return float(self._out.trajectory.duration)
