"""Columns that contradict each other: velocity or acceleration columns against the positions.

A certificate of data that contradict themselves is a wrong answer, so verify refuses them. The
comparison is exact for the file's own semantics, and its tolerance states its noise model:

* Acceleration against positions, at every inner sample k: the second divided difference
  2 [(x_k+1 - x_k)/h+ - (x_k - x_k-1)/h-] / (h- + h+) equals the average of x'' weighted by the
  hat function over [t_k-1, t_k+1] (the Peano kernel of the divided difference). For the
  file's acceleration, linear between samples, that average is
  [h- (a_k-1 + 2 a_k) + h+ (2 a_k + a_k+1)] / (3 (h- + h+)); held per sample (ZOH) it is
  (h- a_k-1 + h+ a_k) / (h- + h+).
* Velocity against positions, on every interval: (x_k+1 - x_k) / h against the mean velocity,
  exactly h (2 a_k + a_k+1) / 6 + v_k (linear acceleration columns), h a_k / 2 + v_k (ZOH), or
  the trapezoid (v_k + v_k+1) / 2 without acceleration columns.

Tolerance = rounding (each column exact to half its printed step, :func:`.resolution.column_resolution`,
bounded through the weights of the difference; the time column's as a position error of the
speed times half its step) + 6 standard deviations of an optional position
noise + the signal's own variation (half the larger change of either side between neighbouring
samples: a motion sampled at its samples is not exactly linear or held between them, e.g. the
jerk inside a controller cycle) + 1 % of the value + the rest thresholds of
:mod:`.pivot` (1e-4 m/s, 1e-3 m/s^2: differences below what verify calls rest). A contradiction is a
difference beyond all of these: zero accelerations of a moving container, the wrong sign or a
5 % scale error, a time shift of many samples.

Every check runs at every scale: on the samples k - m, k, k + m for m = 1, 2, 4, ... up to half
the file. At m = 1 the noise of the positions is amplified by 1/h^2 (6 mm/s^2 per um at 4 ms): a
noise of 0.1 mm, or positions printed to the mm, would hide any acceleration column, zeros
included. At a step of m samples the same noise counts 1/m^2 as much, and the exact comparison
still holds: the second divided difference of the positions equals that of the double integral
of the file's acceleration (exact for its linear or held semantics), which is its hat-weighted
average. The interpolation allowance at scale m is the largest of the local ones (from the
acceleration or velocity columns' own changes) inside the window.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from slosh_cli.core.certify.pivot import REST_ACC, REST_SPEED
from slosh_cli.core.certify.resolution import column_resolution, step_of


@dataclass(frozen=True)
class Discrepancy:
    """The worst disagreement of a column group with the positions (SI values).

    Attributes:
        quantity: "acceleration" or "velocity".
        index: the sample (acceleration) or the interval's first sample (velocity).
        axis: 0, 1, 2 for x, y, z.
        given: what the columns say there; implied: what the positions say.
        tolerance: the allowed difference there.
        span: the step of the difference, s (the next sample's, or m samples' at scale m).
        stride: m, the samples per step of the difference (above 1, ``given`` is the columns'
            average over the step as the difference weights it, not one printed value).
    """

    quantity: str
    index: int
    axis: int
    given: float
    implied: float
    tolerance: float
    span: float = 0.0
    stride: int = 1


def _variation(x: np.ndarray) -> np.ndarray:
    """Per row, the larger change to either neighbour."""
    d = np.abs(np.diff(x, axis=0))
    out = np.zeros_like(x)
    out[:-1] = d
    out[1:] = np.maximum(out[1:], d)
    return out


def _worst(quantity, given, implied, tol, m: int, t: np.ndarray,
           centred: bool = True) -> Discrepancy | None:
    """The largest excess over the tolerance on the rows of scale m (row j: sample j + m of a
    centred difference, else the interval from sample j), or None."""
    excess = np.abs(given - implied) - tol
    j, ax = np.unravel_index(int(np.argmax(excess)), excess.shape)
    if excess[j, ax] <= 0:
        return None
    k = int(j) + (m if centred else 0)
    return Discrepancy(quantity, k, int(ax), float(given[j, ax]), float(implied[j, ax]),
                       float(tol[j, ax]), float(t[k + m] - t[k]), m)


def _scales(n: int) -> list[int]:
    """Sample strides m = 1, 2, 4, ... with 2 m < n (the nodes k - m, k, k + m exist)."""
    out, m = [], 1
    while 2 * m < n:
        out.append(m)
        m *= 2
    return out


class _WindowMax:
    """The largest value of an array within r rows either side, r widened on demand (r -> 2 r + 1:
    the maximum of the radius-r windows at the row and r + 1 rows either side)."""

    def __init__(self, w: np.ndarray) -> None:
        self.w, self.r = w, 0

    def radius(self, m: int) -> np.ndarray:
        """The window maxima of radius at least m."""
        while self.r < m:
            s, w = self.r + 1, self.w
            pad = np.concatenate([np.repeat(w[:1], s, axis=0), w, np.repeat(w[-1:], s, axis=0)])
            self.w, self.r = np.maximum(np.maximum(pad[:-2 * s], pad[2 * s:]), w), 2 * self.r + 1
        return self.w


@dataclass(frozen=True)
class ColumnSteps:
    """The printed step of each array the checks use, as its reader found it (SI; one step per
    array, :func:`.resolution.step_of`); an array missing: inferred from its values
    (:func:`.resolution.column_resolution`)."""

    known: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def of_trajectory(cls, traj, own_positions: bool) -> ColumnSteps:
        """What its reader found of ``traj``'s time, velocity and acceleration columns (their
        values, not differences, are integrated: every column counts), and of its positions
        (the columns that vary) if those checked are its own (``own_positions``: not the
        forward kinematics of its joints)."""
        if not traj.steps:
            return cls()
        known = {name: step_of(traj, name) for name in ("t", "velocity", "acceleration")
                 if getattr(traj, name) is not None and name in traj.steps}
        if own_positions and traj.position is not None and "position" in traj.steps:
            known["position"] = step_of(traj, "position", differences=True)
        return cls(known)

    def of(self, name: str, values: np.ndarray) -> float:
        step = self.known.get(name)
        return column_resolution(values) if step is None else float(step)


def _position_error(t: np.ndarray, pos: np.ndarray, steps: ColumnSteps) -> _WindowMax:
    """Per sample and axis, how far a position may be from the motion at its printed time: half
    its printed step, plus the speed times half the time column's printed step (t printed to
    1 us at 1024 Hz moves a 1 m/s sample by up to 0.5 um, which a second difference on 2 ms
    turns into 0.5 m/s^2); window maxima of it for the nodes of each stride."""
    speed = np.zeros_like(pos)
    if t.size > 1:
        v = np.abs(np.diff(pos, axis=0)) / np.diff(t)[:, None]
        speed[:-1], speed[1:] = v, np.maximum(speed[1:], v)
    return _WindowMax(0.5 * steps.of("position", pos) + _time_error(t, steps) * speed)


def _time_error(t: np.ndarray, steps: ColumnSteps) -> float:
    """How far a printed time may be from the sample's time, s: half the time column's printed
    step. A grid that looks exact (0.004, 0.008, ...) may be a jittered log printed to 1 ms, so
    it is not taken as exact (the longer strides still see a contradiction)."""
    if t.size < 2:
        return 0.0
    return 0.5 * steps.of("t", t)


def _double_integral(t: np.ndarray, acc: np.ndarray, hold: str) -> np.ndarray:
    """The double integral of the acceleration from t[0], exact for its linear or held (ZOH)
    semantics between samples (zero value and slope at t[0])."""
    h = np.diff(t)[:, None]
    if hold == "zoh":
        d1, d2 = h * acc[:-1], 0.5 * h**2 * acc[:-1]
    else:
        d1, d2 = 0.5 * h * (acc[:-1] + acc[1:]), h**2 * (2 * acc[:-1] + acc[1:]) / 6.0
    v = np.vstack([np.zeros((1, acc.shape[1])), np.cumsum(d1, axis=0)])
    return np.vstack([np.zeros((1, acc.shape[1])), np.cumsum(h * v[:-1] + d2, axis=0)])


def _second_difference(t: np.ndarray, x: np.ndarray, m: int):
    """The second divided difference on the samples k - m, k, k + m, and the spacings."""
    hm, hp = (t[m:-m] - t[:-2 * m])[:, None], (t[2 * m:] - t[m:-m])[:, None]
    return 2.0 * ((x[2 * m:] - x[m:-m]) / hp - (x[m:-m] - x[:-2 * m]) / hm) / (hm + hp), hm, hp


def acceleration_discrepancy(t: np.ndarray, pos: np.ndarray, acc: np.ndarray, hold: str,
                             position_noise: float = 0.0,
                             steps: ColumnSteps | None = None) -> Discrepancy | None:
    """The worst sample and scale where the acceleration columns contradict the positions, or
    None. ``steps``: the printed steps its reader found (else inferred from the values)."""
    if t.size < 3:
        return None
    steps = steps or ColumnSteps()
    a2 = None
    res_acc = steps.of("acceleration", acc)
    err = _position_error(t, pos, steps)
    for m in _scales(t.size):
        implied, hm, hp = _second_difference(t, pos, m)
        span = hm + hp
        if m == 1:      # the hat average of the acceleration directly: no cumulative sums
            a_prev, a_k, a_next = acc[:-2], acc[1:-1], acc[2:]
            if hold == "zoh":
                given = (hm * a_prev + hp * a_k) / span
            else:
                given = (hm * (a_prev + 2 * a_k) + hp * (2 * a_k + a_next)) / (3 * span)
            # interpolation allowance per sample; wider windows take the acceleration columns'
            # own changes only (the positions' would carry their noise, amplified 1/h^2)
            here = 0.5 * np.maximum(_variation(given), _variation(implied))
            own = np.zeros_like(acc)
            own[1:-1] = 0.5 * _variation(given)
            window = _WindowMax(own)
        else:
            a2 = _double_integral(t, acc, hold) if a2 is None else a2
            given = _second_difference(t, a2, m)[0]
            here = window.radius(m)[m:-m]
        w_abs = 4.0 / (hm * hp)                   # sum of |weights| of the divided difference
        w_rms = 2.0 * np.sqrt(1 / hp**2 + (1 / hp + 1 / hm) ** 2 + 1 / hm**2) / span
        allowance = here + 0.01 * np.maximum(np.abs(given), np.abs(implied))
        tol = (err.radius(m)[m:-m] * w_abs + 0.5 * res_acc + 6.0 * position_noise * w_rms
               + allowance + REST_ACC)
        found = _worst("acceleration", given, implied, tol, m, t)
        if found is not None:
            return found
    return None


def velocity_discrepancy(t: np.ndarray, pos: np.ndarray, vel: np.ndarray,
                         acc: np.ndarray | None = None, hold: str = "linear",
                         position_noise: float = 0.0,
                         steps: ColumnSteps | None = None) -> Discrepancy | None:
    """The worst interval and scale where the velocity columns contradict the positions, or
    None. ``steps``: as for :func:`acceleration_discrepancy`."""
    steps = steps or ColumnSteps()
    h = np.diff(t)[:, None]
    if acc is not None:
        if hold == "zoh":
            mean = vel[:-1] + 0.5 * h * acc[:-1]
        else:
            mean = vel[:-1] + h * (2 * acc[:-1] + acc[1:]) / 6.0
    else:
        mean = 0.5 * (vel[:-1] + vel[1:])
    v1 = np.vstack([np.zeros((1, vel.shape[1])), np.cumsum(h * mean, axis=0)])
    res_vel = steps.of("velocity", vel)
    err = _position_error(t, pos, steps)
    for m in _scales(t.size + 1):
        dt = (t[m:] - t[:-m])[:, None]
        if m == 1:
            implied, given = np.diff(pos, axis=0) / dt, mean
            here = 0.5 * np.maximum(_variation(given), _variation(implied))
            own = np.zeros_like(vel)
            own[:-1] = 0.5 * _variation(given)
            window = _WindowMax(own)
        else:
            implied, given = (pos[m:] - pos[:-m]) / dt, (v1[m:] - v1[:-m]) / dt
            # radius m around the interval's first sample covers its m intervals
            here = window.radius(m)[:-m]
        allowance = here + 0.01 * np.maximum(np.abs(given), np.abs(implied))
        tol = (2.0 * err.radius(m)[:-m] / dt + 0.5 * res_vel + allowance
               + 6.0 * position_noise * np.sqrt(2.0) / dt + REST_SPEED)
        found = _worst("velocity", given, implied, tol, m, t, centred=False)
        if found is not None:
            return found
    return None
