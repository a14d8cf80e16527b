"""The pivot (container) acceleration a(t) of a sampled trajectory: the input of both models.

Interpolation (documented in the README, "How verify interpolates"):

* With per-sample accelerations: linear between samples (``acc_hold = "linear"``), or held
  from each sample to the next (``"zoh"``, what a controller with piecewise-constant commands
  does).
* Otherwise the container positions are interpolated by a C2 cubic spline through every
  sample, clamped at both ends to the given end velocities (zero when the file has none: a
  trajectory is taken to start and end at rest). Its acceleration is continuous and linear
  between samples.

Either way a(t) is a piecewise polynomial of degree <= 1 between samples, for which the linear
model is simulated exactly. The container is held at its last position after the last sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline, PPoly

from slosh_cli.core.trajectory import Trajectory


@dataclass(frozen=True)
class PivotMotion:
    """The interpolated container motion.

    Attributes:
        acc: PPoly of the acceleration (3-vector values, m/s^2) on [t0, tN].
        hold: "linear" or "zoh".
        v_start, v_end: container velocity at the ends, m/s.
        motion_start, motion_end: first/last time the container moves (speed or acceleration
            above the rest thresholds), s.
    """

    acc: PPoly
    hold: str
    v_start: np.ndarray
    v_end: np.ndarray
    motion_start: float
    motion_end: float


REST_SPEED = 1e-4
"""Container speed below which it counts as at rest, m/s."""
REST_ACC = 1e-3
"""Container acceleration below which it counts as at rest, m/s^2."""


def _linear_ppoly(t: np.ndarray, a: np.ndarray, hold: str) -> PPoly:
    h = np.diff(t)[:, None]
    if hold == "zoh":
        c = np.stack([np.zeros_like(a[:-1]), a[:-1]])
    else:
        c = np.stack([(a[1:] - a[:-1]) / h, a[:-1]])
    return PPoly(c, t, extrapolate=True)


def pivot_motion(traj: Trajectory, positions: np.ndarray) -> PivotMotion:
    """Interpolate the container motion of ``traj`` whose container positions are ``positions``."""
    t = traj.t
    if traj.velocity is not None:
        v0, v1 = traj.velocity[0], traj.velocity[-1]
    else:
        v0 = v1 = np.zeros(3)
    if traj.acceleration is not None:
        acc = _linear_ppoly(t, traj.acceleration, traj.acc_hold)
        hold = traj.acc_hold
        speed = np.linalg.norm(traj.velocity, axis=1) if traj.velocity is not None else None
        amag = np.linalg.norm(traj.acceleration, axis=1)
    else:
        spline = CubicSpline(t, positions, bc_type=((1, v0), (1, v1)), axis=0)
        acc = spline.derivative(2)
        hold = "linear"
        speed = np.linalg.norm(spline(t, 1), axis=1)
        amag = np.linalg.norm(spline(t, 2), axis=1)
    moving = amag > REST_ACC
    if speed is not None:
        moving |= speed > REST_SPEED
    if hold == "zoh":
        # a held sample acts until the next one: the motion lasts until the next sample
        moving = moving | np.concatenate([[False], moving[:-1]])
    idx = np.nonzero(moving)[0]
    if idx.size == 0:
        start = end = float(t[0])
    else:
        start = float(t[max(idx[0] - 1, 0)])
        end = float(t[min(idx[-1] + 1, t.size - 1)])
    return PivotMotion(acc=acc, hold=hold, v_start=np.asarray(v0, float), v_end=np.asarray(v1, float),
                       motion_start=start, motion_end=end)


def evaluation_grid(t: np.ndarray, max_step: float) -> np.ndarray:
    """The sample times, each interval subdivided evenly so that no step exceeds ``max_step``."""
    h = np.diff(t)
    k = np.maximum(1, np.ceil(h / max_step - 1e-9).astype(int))
    parts = [t[i] + h[i] * np.arange(k[i]) / k[i] for i in range(h.size)]
    return np.concatenate(parts + [t[-1:]])


def acc_on_grid(motion: PivotMotion, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Acceleration at the grid points: right limits and left limits (they differ at ZOH jumps)."""
    right = motion.acc(grid)
    x = motion.acc.x
    # evaluate each point with the segment to its left (left limit)
    idx = np.clip(np.searchsorted(x, grid, side="left") - 1, 0, x.size - 2)
    dt = grid - x[idx]
    c = motion.acc.c
    left = np.zeros_like(right)
    for k in range(c.shape[0]):
        left = left + c[k, idx] * (dt ** (c.shape[0] - 1 - k))[:, None]
    return right, left
