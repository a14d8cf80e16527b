"""Joint acceleration bounds that keep each joint in its maximum invariant set (paper (4c), ref. [11],
ERRATA point 7).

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

import numpy as np


def _upper_v1(q: np.ndarray, v: np.ndarray, q_max: np.ndarray, a: np.ndarray, dt: float) -> np.ndarray:
    """Largest next velocity v1 that keeps (q1, v1) below the upper position limit."""
    m = a * dt * dt / 8.0
    c = q + 0.5 * dt * v + m - q_max
    disc = np.maximum(0.25 * dt * dt - 2.0 * c / a, 0.0)
    return np.where(c <= 0.0, a * (-0.5 * dt + np.sqrt(disc)), -2.0 * c / dt)


def joint_acc_bounds(q: np.ndarray, v: np.ndarray, q_min: np.ndarray, q_max: np.ndarray,
                     v_max: np.ndarray, a_max: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds u_inf <= u <= u_sup on the joint accelerations of the next step.

    If the state is outside the viable set (it never is when every step respects these bounds and
    the start is inside), the bounds can cross; they are then collapsed onto the maximum braking
    acceleration towards the violated limit, so the result is always usable (u_inf <= u_sup).
    """
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    v1_hi = np.minimum(_upper_v1(q, v, q_max, a_max, dt), v_max)
    v1_lo = np.maximum(-_upper_v1(-q, -v, -q_min, a_max, dt), -v_max)
    u_sup = np.minimum(a_max, (v1_hi - v) / dt)
    u_inf = np.maximum(-a_max, (v1_lo - v) / dt)
    bad = u_inf > u_sup
    if np.any(bad):
        brake = np.clip(-v / dt, -a_max, a_max)
        u_inf = np.where(bad, brake, u_inf)
        u_sup = np.where(bad, brake, u_sup)
    return u_inf, u_sup


def in_viable_set(q: np.ndarray, v: np.ndarray, q_min: np.ndarray, q_max: np.ndarray,
                  v_max: np.ndarray, a_max: np.ndarray, dt: float, tol: float = 1e-9) -> np.ndarray:
    """Per joint: is (q, v) inside the invariant set S (see the module docstring)?"""
    m = a_max * dt * dt / 8.0
    up = q + np.maximum(v, 0.0) ** 2 / (2 * a_max) + m <= q_max + tol
    lo = q - np.minimum(v, 0.0) ** 2 / (2 * a_max) - m >= q_min - tol
    return up & lo & (np.abs(v) <= v_max + tol)
