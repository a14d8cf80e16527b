"""Joint acceleration bounds that keep each joint in its maximum invariant set (paper (4c), ref. [11];
docs/physics-notes.md, section 7).

For one joint with state (q, v), sample time T and limits q_min..q_max, |v| <= v_max,
|u| <= a_max, a constant acceleration u over the step gives::

    v1 = v + T u,     q1 = q + T v + T^2 u / 2 = q + T (v + v1) / 2.

The viable set used here is::

    S = { (q, v) : q + max(v, 0)^2 / (2 a) + m <= q_max  and  q - min(v, 0)^2 / (2 a) - m >= q_min,
                   |v| <= v_max },     m = a T^2 / 8,

i.e. the joint can still stop before its position limit by braking with ``a_max`` in *discrete*
steps (the ``m`` term is the worst extra distance of the last, partial braking step). S is
invariant: from any state in S, u = -a_max (or the partial braking step) keeps the next state in S,
so bounds computed from it are always feasible for a state inside S. Requiring the next state to be
in S gives closed-form bounds: with ``c = q + T v / 2 + m - q_max``::

    v1 <= a (-T/2 + sqrt(T^2/4 - 2 c / a))   if c <= 0,      v1 <= -2 c / T   otherwise.

and the mirrored lower bound. All arrays are per joint (rad, rad/s, rad/s^2).
"""

from __future__ import annotations

import math

import numpy as np


def _upper_v1(q: float, v: float, q_max: float, a: float, dt: float) -> float:
    """Largest next velocity v1 that keeps (q1, v1) below the upper position limit (one joint)."""
    c = q + 0.5 * dt * v + a * dt * dt / 8.0 - q_max
    if c <= 0.0:
        return a * (-0.5 * dt + math.sqrt(0.25 * dt * dt - 2.0 * c / a))
    return -2.0 * c / dt


def joint_acc_bounds(q: np.ndarray, v: np.ndarray, q_min: np.ndarray, q_max: np.ndarray,
                     v_max: np.ndarray, a_max: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds u_inf <= u <= u_sup on the joint accelerations of the next step.

    If the state is outside the viable set (it never is when every step respects these bounds and
    the start is inside), the bounds can cross; they are then collapsed onto the maximum braking
    acceleration towards the violated limit, so the result is always usable (u_inf <= u_sup).
    (Plain Python per joint: for 6 joints it is several times faster than numpy.)
    """
    n = len(q)
    lo, hi = np.empty(n), np.empty(n)
    for i, (qi, vi, qlo, qhi, vm, am) in enumerate(zip(q.tolist(), v.tolist(), q_min.tolist(),
                                                       q_max.tolist(), v_max.tolist(), a_max.tolist())):
        v1_hi = min(_upper_v1(qi, vi, qhi, am, dt), vm)
        v1_lo = max(-_upper_v1(-qi, -vi, -qlo, am, dt), -vm)
        u_sup = min(am, (v1_hi - vi) / dt)
        u_inf = max(-am, (v1_lo - vi) / dt)
        if u_inf > u_sup:
            u_inf = u_sup = min(max(-vi / dt, -am), am)
        lo[i], hi[i] = u_inf, u_sup
    return lo, hi


def in_viable_set(q: np.ndarray, v: np.ndarray, q_min: np.ndarray, q_max: np.ndarray,
                  v_max: np.ndarray, a_max: np.ndarray, dt: float, tol: float = 1e-9) -> np.ndarray:
    """Per joint: is (q, v) inside the invariant set S (see the module docstring)?"""
    m = a_max * dt * dt / 8.0
    up = q + np.maximum(v, 0.0) ** 2 / (2 * a_max) + m <= q_max + tol
    lo = q - np.minimum(v, 0.0) ** 2 / (2 * a_max) - m >= q_min - tol
    return up & lo & (np.abs(v) <= v_max + tol)
