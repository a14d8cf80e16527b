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
model is simulated exactly. The container is at rest after the last sample: a(t) = 0 there, so
a(t) *steps* to zero at the last sample when it is not zero there (a file that ends at the stop
while braking, or a non-zero last row). Both models see exactly this input
(:func:`rest_extended`, :func:`interval_inputs`): every evaluation interval lies inside one
polynomial piece and is fed that piece's values at its two ends (left and right limits differ
at a jump).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline, PPoly

from slosh_cli.core.certify.resolution import steps_of, varying_resolution
from slosh_cli.core.trajectory import Trajectory

REST_SPEED = 1e-4
"""Container speed below which it counts as at rest, m/s."""
REST_ACC = 1e-3
"""Container acceleration below which it counts as at rest, m/s^2."""
END_SPEED_TOL = 1e-3
"""A container faster than this at the last sample (m/s) does not end at rest."""


@dataclass(frozen=True)
class PivotMotion:
    """The interpolated container motion.

    Attributes:
        acc: PPoly of the acceleration (3-vector values, m/s^2) on [t0, tN].
        hold: "linear" or "zoh".
        v_start, v_end: container velocity at the ends used by the interpolation, m/s.
        motion_start, motion_end: first/last time the container moves (speed or acceleration
            above the rest thresholds), s.
        end_speed: the container's speed at the last sample, at most (the estimate plus its
            errors, :func:`end_slope_bound`), m/s.
        end_speed_source: where end_speed comes from (for messages).
        start_speed: the same at the first sample (from the first samples), m/s.
    """

    acc: PPoly
    hold: str
    v_start: np.ndarray
    v_end: np.ndarray
    motion_start: float
    motion_end: float
    end_speed: float = 0.0
    end_speed_source: str = "velocity columns"
    start_speed: float = 0.0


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
    end_speed, source = _edge_speed(traj, positions, last=True)
    start_speed, _ = _edge_speed(traj, positions, last=False)
    return PivotMotion(acc=acc, hold=hold, v_start=np.asarray(v0, float), v_end=np.asarray(v1, float),
                       motion_start=start, motion_end=end, end_speed=end_speed,
                       end_speed_source=source, start_speed=start_speed)


def end_slope_bound(t: np.ndarray, x: np.ndarray, resolution=0.0) -> float:
    """An upper estimate of |dx/dt| at the last sample of the rows ``x`` (N, k) at times ``t``:
    the slope at the last sample of the parabola through the last three samples (exact for a
    constant second derivative), plus its errors: the rows' rounding (each exact to half
    ``resolution``, one per column or one for all, through the weights) and, where four samples
    are there, the third difference's term (about h^2 |d3x/dt3| / 3).

    The slope plus its error, never the slope alone, is what must be below a rest threshold: the
    container could be moving by that error. Only the last samples can say so: a longer stride
    would miss a motion that starts in its last samples or repeats at the stride, so a file
    printed too coarsely for its sample rate cannot show a rest (positions to the mm at 100 Hz
    allow 0.2 m/s on one moving axis); velocity columns, or finer digits, can.
    """
    n = t.size
    res = float(np.linalg.norm(np.broadcast_to(np.asarray(resolution, float), (x.shape[1],))))
    if n < 2:
        return 0.0
    if n < 3:
        return float(np.linalg.norm((x[-1] - x[-2]) / (t[-1] - t[-2])) + res / (t[-1] - t[-2]))
    t0, t1, t2 = t[-3], t[-2], t[-1]
    w0 = (t2 - t1) / ((t0 - t1) * (t0 - t2))
    w1 = (t2 - t0) / ((t1 - t0) * (t1 - t2))
    w2 = (2 * t2 - t0 - t1) / ((t2 - t0) * (t2 - t1))
    v = w0 * x[-3] + w1 * x[-2] + w2 * x[-1]
    err = 0.5 * res * (abs(w0) + abs(w1) + abs(w2))
    if n >= 4:
        err += float(np.linalg.norm(x[-1] - 3 * x[-2] + 3 * x[-3] - x[-4])) / (3.0 * (t2 - t1))
    return float(np.linalg.norm(v)) + err


def _edge_speed(traj: Trajectory, positions: np.ndarray, last: bool) -> tuple[float, str]:
    """The container's speed at the last (or the first) sample, at most
    (:func:`end_slope_bound`), and its source: the
    velocity columns' row plus its rounding if there are velocity columns, else the positions'
    samples at that end (time reversed for the first)."""
    if traj.velocity is not None:
        v = traj.velocity[-1 if last else 0]   # known to half its column's step
        err = 0.5 * float(np.linalg.norm(steps_of(traj, "velocity")))   # each column's own
        return float(np.linalg.norm(v) + err), "velocity columns"
    x = np.asarray(positions, dtype=float)
    # the file's own positions, or a joint file's (its reader's steps: the joints' rounding
    # through the kinematics), else positions computed without a printed step
    own = (traj.position is None or x is traj.position or np.array_equal(x, traj.position))
    res = varying_resolution(x, traj.steps.get("position") if own and traj.steps else None)
    if last:
        return end_slope_bound(traj.t, x, res), "positions' last samples"
    # the start: the slope of the first three samples and their rounding, without the third
    # difference's term (a move that starts on its first sample with a jerk, at rest there, has
    # one of h^2 j / 3: 0.8 mm/s at 250 Hz and 144 m/s^3), against a looser threshold: this only
    # tells a log cut while the container moves (core/certify/verify.py START_SPEED_TOL)
    return end_slope_bound(-traj.t[:3][::-1], x[:3][::-1], res), "positions' first samples"


def rest_extended(motion: PivotMotion, t_stop: float) -> PPoly:
    """The model input on [t0, t_stop]: the interpolated acceleration, then zero after the last
    sample. Degree-1 coefficients (slope, value) on every piece."""
    c = motion.acc.c
    if c.shape[0] == 1:
        c = np.concatenate([np.zeros_like(c), c])
    x = motion.acc.x
    if t_stop > x[-1]:
        c = np.concatenate([c, np.zeros((2, 1, 3))], axis=1)
        x = np.append(x, t_stop)
    return PPoly(np.ascontiguousarray(c), np.array(x, dtype=float), extrapolate=False)


def evaluation_grid(t: np.ndarray, max_step) -> np.ndarray:
    """The sample times, each interval subdivided evenly so that no step exceeds ``max_step``
    (a number, or one per interval)."""
    h = np.diff(t)
    k = np.maximum(1, np.ceil(h / max_step - 1e-9).astype(int))
    idx = np.repeat(np.arange(h.size), k)
    first = np.concatenate([[0], np.cumsum(k)[:-1]])
    frac = (np.arange(idx.size) - np.repeat(first, k)) / np.repeat(k, k)
    return np.concatenate([t[idx] + h[idx] * frac, t[-1:]])


def interval_inputs(acc: PPoly, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The input at both ends of every grid interval, each from the interval's own piece:
    (start, end), each (M-1, 3). ``grid`` must contain the breakpoints of ``acc``."""
    x = acc.x
    piece = np.clip(np.searchsorted(x, grid[:-1], side="right") - 1, 0, x.size - 2)
    d0 = (grid[:-1] - x[piece])[:, None]
    d1 = (grid[1:] - x[piece])[:, None]
    start = np.zeros((grid.size - 1, 3))
    end = np.zeros((grid.size - 1, 3))
    for k in range(acc.c.shape[0]):
        start = start * d0 + acc.c[k, piece]
        end = end * d1 + acc.c[k, piece]
    return start, end
