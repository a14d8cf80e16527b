"""Compiled stepping of the nonlinear pendulum (see :func:`.nonlinear.simulate_nonlinear`).

scipy's DOP853 (Hairer, Norsett & Wanner, *Solving Ordinary Differential Equations I*, 2nd ed.,
sec. II.10; the Butcher tableau, the 5th/3rd-order error estimators and the step-size control of
:class:`scipy.integrate.DOP853`, coefficients taken from that class, not retyped) with the
pendulum's right-hand side inlined, compiled by numba. Imported lazily: numba's import and the
cached machine code load only when a simulation runs.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.integrate import DOP853

_A = np.ascontiguousarray(DOP853.A, dtype=float)
_B = np.ascontiguousarray(DOP853.B, dtype=float)
_C = np.ascontiguousarray(DOP853.C, dtype=float)
_E3 = np.ascontiguousarray(DOP853.E3, dtype=float)
_E5 = np.ascontiguousarray(DOP853.E5, dtype=float)
_EXPONENT = -1.0 / (DOP853.error_estimator_order + 1)
# scipy.integrate._ivp.rk: SAFETY, MIN_FACTOR, MAX_FACTOR of the step-size controller
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0


@njit(cache=True)
def _rhs(t, y, coef, x0, p, L, g, cdamp, omega, out):
    """n'' of the damped spherical pendulum, the pivot acceleration from piece p (Horner), the
    damping on the velocity relative to the container turning at omega[p] (zero: upright)."""
    d = t - x0
    ax = coef[0, p, 0]
    ay = coef[0, p, 1]
    az = coef[0, p, 2]
    for k in range(1, coef.shape[0]):
        ax = ax * d + coef[k, p, 0]
        ay = ay * d + coef[k, p, 1]
        az = az * d + coef[k, p, 2]
    az += g
    n0, n1, n2, v0, v1, v2 = y[0], y[1], y[2], y[3], y[4], y[5]
    nn = n0 * n0 + n1 * n1 + n2 * n2
    pr = (n0 * ax + n1 * ay + n2 * az) / nn
    q = (v0 * v0 + v1 * v1 + v2 * v2) / nn
    out[0] = v0
    out[1] = v1
    out[2] = v2
    w0, w1, w2 = omega[p, 0], omega[p, 1], omega[p, 2]
    # n' - w x n (exactly n' when w = 0: the upright results do not change by a bit)
    r0 = v0 - (w1 * n2 - w2 * n1)
    r1 = v1 - (w2 * n0 - w0 * n2)
    r2 = v2 - (w0 * n1 - w1 * n0)
    out[3] = (ax - n0 * pr) / L - cdamp * r0 - n0 * q
    out[4] = (ay - n1 * pr) / L - cdamp * r1 - n1 * q
    out[5] = (az - n2 * pr) / L - cdamp * r2 - n2 * q


@njit(cache=True)
def _integrate(coef, x, pieces, t_eval, y0, L, g, cdamp, omega, rtol, atol, out, A, B, C, E3, E5,
               exponent, safety, min_factor, max_factor):
    n_st = B.shape[0]
    K = np.empty((n_st + 1, 6))
    y = y0.copy()
    y_new = np.empty(6)
    ys = np.empty(6)
    f_new = np.empty(6)
    t = t_eval[0]
    h_abs = t_eval[1] - t_eval[0]
    prev_piece = -1
    for k in range(t_eval.size - 1):
        p = pieces[k]
        x0 = x[p]
        t_end = t_eval[k + 1]
        if p != prev_piece:  # a breakpoint: the right-hand side changes, restart its first stage
            _rhs(t, y, coef, x0, p, L, g, cdamp, omega, K[0])
            prev_piece = p
        while t < t_end:
            min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
            h_abs = max(h_abs, min_step)
            rejected = False
            while True:
                if h_abs < min_step:
                    return 1, t
                h = h_abs
                last = t + h >= t_end
                if last:
                    h = t_end - t
                for s in range(1, n_st):
                    for i in range(6):
                        acc = 0.0
                        for j in range(s):
                            acc += A[s, j] * K[j, i]
                        ys[i] = y[i] + h * acc
                    _rhs(t + C[s] * h, ys, coef, x0, p, L, g, cdamp, omega, K[s])
                for i in range(6):
                    acc = 0.0
                    for j in range(n_st):
                        acc += B[j] * K[j, i]
                    y_new[i] = y[i] + h * acc
                t_new = t_end if last else t + h
                _rhs(t_new, y_new, coef, x0, p, L, g, cdamp, omega, f_new)
                for i in range(6):
                    K[n_st, i] = f_new[i]
                e5 = 0.0
                e3 = 0.0
                for i in range(6):
                    sc = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                    a5 = 0.0
                    a3 = 0.0
                    for j in range(n_st + 1):
                        a5 += K[j, i] * E5[j]
                        a3 += K[j, i] * E3[j]
                    e5 += (a5 / sc) ** 2
                    e3 += (a3 / sc) ** 2
                if e5 == 0.0:  # (scipy: both zero; e3 alone can be subnormal, 0.01 e3 zero)
                    err = 0.0
                else:
                    err = h * e5 / np.sqrt((e5 + 0.01 * e3) * 6.0)
                if not np.isfinite(err):
                    return 2, t
                if err < 1.0:
                    factor = max_factor if err == 0.0 else min(max_factor, safety * err ** exponent)
                    if rejected:
                        factor = min(1.0, factor)
                    # a step cut short to land on an output time does not shrink the next one
                    h_abs = max(h_abs, h) * factor if not last else max(h_abs, h * factor)
                    break
                h_abs = h * max(min_factor, safety * err ** exponent)
                rejected = True
            t = t_new
            for i in range(6):
                y[i] = y_new[i]
                K[0, i] = f_new[i]
        for i in range(6):
            out[k + 1, i] = y[i]
    return 0, t


def integrate_pieces(coef: np.ndarray, x: np.ndarray, pieces: np.ndarray, t_eval: np.ndarray,
                     y0: np.ndarray, length: float, g: float, cdamp: float, rtol: float,
                     atol: float, out: np.ndarray,
                     omega: np.ndarray | None = None) -> tuple[int, float]:
    """Fill ``out[1:]`` with the states at ``t_eval[1:]``; returns (status, t): 0 ok, 1 step
    size too small, 2 non-finite state, and the time reached. ``omega``: the container's
    angular velocity per piece of ``coef`` (P, 3), rad/s; None: zero (an upright container)."""
    w = np.zeros((coef.shape[1], 3)) if omega is None else np.ascontiguousarray(omega, dtype=float)
    status, t = _integrate(coef, x, pieces, t_eval, np.asarray(y0, dtype=float), float(length),
                           float(g), float(cdamp), w, float(rtol), float(atol), out, _A, _B, _C,
                           _E3, _E5, _EXPONENT, _SAFETY, _MIN_FACTOR, _MAX_FACTOR)
    return int(status), float(t)
