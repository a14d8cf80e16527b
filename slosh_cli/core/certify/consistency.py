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

Tolerance = rounding (each column exact to half its printed step, :func:`.pivot.column_resolution`,
bounded through the weights of the difference) + 6 standard deviations of an optional position
noise + the signal's own variation (half the larger change of either side between neighbouring
samples: a motion sampled at its samples is not exactly linear or held between them, e.g. the
jerk inside a controller cycle) + 1 % of the value + the rest thresholds of
:mod:`.pivot` (1e-4 m/s, 1e-3 m/s^2: differences below what verify calls rest). A contradiction is a
difference beyond all of these: zero accelerations of a moving container, the wrong sign or a
5 % scale error, a time shift of many samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.core.certify.pivot import REST_ACC, REST_SPEED, column_resolution


@dataclass(frozen=True)
class Discrepancy:
    """The worst disagreement of a column group with the positions (SI values).

    Attributes:
        quantity: "acceleration" or "velocity".
        index: the sample (acceleration) or the interval's first sample (velocity).
        axis: 0, 1, 2 for x, y, z.
        given: what the columns say there; implied: what the positions say.
        tolerance: the allowed difference there.
    """

    quantity: str
    index: int
    axis: int
    given: float
    implied: float
    tolerance: float


def _variation(x: np.ndarray) -> np.ndarray:
    """Per row, the larger change to either neighbour."""
    d = np.abs(np.diff(x, axis=0))
    out = np.zeros_like(x)
    out[:-1] = d
    out[1:] = np.maximum(out[1:], d)
    return out


def _allowance(given: np.ndarray, implied: np.ndarray) -> np.ndarray:
    return (0.5 * np.maximum(_variation(given), _variation(implied))
            + 0.01 * np.maximum(np.abs(given), np.abs(implied)))


def _worst(quantity, given, implied, tol) -> Discrepancy | None:
    excess = np.abs(given - implied) - tol
    k, ax = np.unravel_index(int(np.argmax(excess)), excess.shape)
    if excess[k, ax] <= 0:
        return None
    return Discrepancy(quantity, int(k), int(ax), float(given[k, ax]), float(implied[k, ax]),
                       float(tol[k, ax]))


def acceleration_discrepancy(t: np.ndarray, pos: np.ndarray, acc: np.ndarray, hold: str,
                             position_noise: float = 0.0) -> Discrepancy | None:
    """The worst sample where the acceleration columns contradict the positions, or None."""
    if t.size < 3:
        return None
    hm, hp = np.diff(t)[:-1, None], np.diff(t)[1:, None]
    span = hm + hp
    implied = 2.0 * ((pos[2:] - pos[1:-1]) / hp - (pos[1:-1] - pos[:-2]) / hm) / span
    a_prev, a_k, a_next = acc[:-2], acc[1:-1], acc[2:]
    if hold == "zoh":
        given = (hm * a_prev + hp * a_k) / span
    else:
        given = (hm * (a_prev + 2 * a_k) + hp * (2 * a_k + a_next)) / (3 * span)
    allowance = _allowance(given, implied)
    w_abs = 4.0 / (hm * hp)                       # sum of |weights| of the divided difference
    w_rms = 2.0 * np.sqrt(1 / hp**2 + (1 / hp + 1 / hm) ** 2 + 1 / hm**2) / span
    tol = (0.5 * column_resolution(pos) * w_abs + 0.5 * column_resolution(acc)
           + 6.0 * position_noise * w_rms + allowance + REST_ACC)
    found = _worst("acceleration", given, implied, tol)
    return None if found is None else Discrepancy(found.quantity, found.index + 1, found.axis,
                                                  found.given, found.implied, found.tolerance)


def velocity_discrepancy(t: np.ndarray, pos: np.ndarray, vel: np.ndarray,
                         acc: np.ndarray | None = None, hold: str = "linear",
                         position_noise: float = 0.0) -> Discrepancy | None:
    """The worst interval where the velocity columns contradict the positions, or None."""
    h = np.diff(t)[:, None]
    implied = np.diff(pos, axis=0) / h
    if acc is not None:
        if hold == "zoh":
            given = vel[:-1] + 0.5 * h * acc[:-1]
        else:
            given = vel[:-1] + h * (2 * acc[:-1] + acc[1:]) / 6.0
    else:
        given = 0.5 * (vel[:-1] + vel[1:])
    allowance = _allowance(given, implied)
    tol = (column_resolution(pos) / h + 0.5 * column_resolution(vel) + allowance
           + 6.0 * position_noise * np.sqrt(2.0) / h + REST_SPEED)
    return _worst("velocity", given, implied, tol)
