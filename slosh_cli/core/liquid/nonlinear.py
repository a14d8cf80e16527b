"""The nonlinear sloshing model: a damped spherical pendulum driven by its pivot's acceleration.

Vector form on the unit sphere (no angle singularity anywhere, in particular not at the upright
rest state; why not the paper's eq. 9: docs/physics-notes.md, section 1). With ``n`` the liquid surface normal (= minus the rod direction,
pivot -> bob), pivot acceleration ``a`` (3-D, vertical included) and per unit bob mass::

    n'' = P_n (g e_z + a) / L  -  2 xi omega_n n'  -  |n'|^2 n,      P_n = I - n n^T

* ``P_n (g e_z + a)/L``: gravity and the pivot's inertial force, tangential part;
* ``-2 xi omega_n n'``: damping on the bob's velocity *relative to the container* (D/M = 2 xi w);
  for a container turning at angular velocity ``w_c`` (world frame) that relative velocity is
  ``n' - w_c x n`` (docs/tilt.md), which is ``n'`` for an upright, non-turning container;
* ``-|n'|^2 n``: the centripetal term that keeps ``|n| = 1``.

Linearised at ``n = e_z`` with ``tau = (n_x, n_y)``:
``tau'' + 2 xi w tau' + w^2 (1 + a_z/g) tau = a_xy / L`` — the paper's eq. (10) when the
vertical acceleration is dropped (tested in ``tests/test_models.py``).

Energy per unit mass with the pivot at rest: ``E = L^2 |n'|^2 / 2 + g L (1 - n_z)``;
``dE/dt = -2 xi w L^2 |n'|^2 <= 0``.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import PPoly

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.errors import ModelError


def acceleration_rhs(model: LiquidModel, n: np.ndarray, ndot: np.ndarray, acc: np.ndarray,
                     omega: np.ndarray | None = None) -> np.ndarray:
    """n'' for states and pivot accelerations; vectorised over a leading axis.

    Args:
        n, ndot: (..., 3); acc: pivot acceleration (..., 3), m/s^2.
        omega: the container's angular velocity (..., 3), rad/s (the damping acts on
            ``n' - omega x n``); None: zero.
    """
    g, L = model.g, model.length
    f = acc + np.array([0.0, 0.0, g])
    nn = np.sum(n * n, axis=-1, keepdims=True)
    tang = f - n * (np.sum(n * f, axis=-1, keepdims=True) / nn)
    rel = ndot if omega is None else ndot - np.cross(omega, n)
    return tang / L - 2.0 * model.xi * model.omega_n * rel - n * (np.sum(ndot * ndot, axis=-1, keepdims=True) / nn)


def simulate_nonlinear(model: LiquidModel, acc: PPoly, t_eval: np.ndarray,
                       state0: np.ndarray | None = None, rtol: float = 1e-9,
                       atol: float = 1e-11, omega: np.ndarray | None = None) -> np.ndarray:
    """Integrate the pendulum from ``t_eval[0]`` and return states at ``t_eval``.

    The input is a piecewise polynomial whose derivatives jump at its breakpoints: no step may
    straddle one (an adaptive step across a kink is inaccurate or wastes most of its steps). So
    the integration runs continuously inside each polynomial piece (the step size and the
    first-same-as-last stage carried over from one output time to the next) and restarts only at
    a breakpoint, with the right-hand side of the new piece. ``t_eval`` must contain the
    breakpoints of ``acc`` inside its range; every output time is a step end.

    The method is scipy's DOP853 (:class:`scipy.integrate.DOP853`: its Butcher tableau, error
    estimator and step-size control with the same tolerances), stepped in compiled code
    (numba) because a Python right-hand side called 13 times per sample made the certificate of a
    long trajectory take minutes. ``tests/test_models.py`` checks it against solve_ivp(DOP853).

    Args:
        model: the liquid.
        acc: pivot acceleration, a PPoly with 3-vector values (m/s^2) covering t_eval.
        t_eval: output times, increasing, (M,), including acc's breakpoints in range.
        state0: (6,) = (n, n') at t_eval[0]; the upright rest state if None.
        rtol, atol: integrator tolerances (as in solve_ivp: error below atol + rtol |y|).
        omega: the container's angular velocity on each piece of ``acc`` (P, 3), rad/s, constant
            per piece (:mod:`slosh_cli.core.certify.orientation`); None: zero (upright, still).

    Returns:
        (M, 6) states (n, n').
    """
    from slosh_cli.core.liquid.nonlinear_kernel import integrate_pieces

    t_eval = np.asarray(t_eval, dtype=float)
    y0 = np.array([0, 0, 1.0, 0, 0, 0]) if state0 is None else np.asarray(state0, dtype=float)
    if acc.c.ndim != 3 or acc.c.shape[2] != 3:
        raise ModelError("the pivot acceleration must be a PPoly with 3-vector values")
    if t_eval.ndim != 1 or y0.shape != (6,) or np.any(np.diff(t_eval) <= 0):
        raise ModelError("t_eval must be increasing times and state0 a 6-vector")
    x = np.asarray(acc.x, dtype=float)
    out = np.empty((t_eval.size, 6))
    out[0] = y0
    if t_eval.size == 1:
        return out
    # the piece of each output interval: the one containing its start (and its middle)
    pieces = np.clip(np.searchsorted(x, t_eval[:-1], side="right") - 1, 0, x.size - 2)
    mids = np.clip(np.searchsorted(x, 0.5 * (t_eval[:-1] + t_eval[1:]), side="right") - 1, 0, x.size - 2)
    if np.any(pieces != mids):
        raise ModelError("t_eval must contain the breakpoints of the acceleration in its range")
    coef = np.ascontiguousarray(acc.c, dtype=float)
    status, t_fail = integrate_pieces(coef, x, pieces.astype(np.int64), t_eval, y0, model.length,
                                      model.g, 2.0 * model.xi * model.omega_n, rtol, atol, out,
                                      omega)
    if status != 0:
        raise ModelError(f"nonlinear sloshing simulation failed at t = {t_fail:.4f} s "
                         f"({'step size too small' if status == 1 else 'non-finite state'})")
    return out


def sloshing_angle(n: np.ndarray) -> np.ndarray:
    """alpha = angle between n and e_z, rad (robust to |n| != 1)."""
    n = np.asarray(n, dtype=float)
    return np.arctan2(np.hypot(n[..., 0], n[..., 1]), n[..., 2])


def versine(n: np.ndarray) -> np.ndarray:
    """1 - cos(alpha) of the angle between n and e_z (robust to |n| != 1), without the
    cancellation of 1 - n_z: sin^2 / (1 + cos) where cos > 0. Below ~1e-8 rad, 1 - n_z is 0 in
    float64 while the angle is not, and a bound computed from it would be 0."""
    n = np.asarray(n, dtype=float)
    norm = np.linalg.norm(n, axis=-1)
    c = n[..., 2] / norm
    s2 = (n[..., 0] ** 2 + n[..., 1] ** 2) / norm**2
    return np.where(c > 0.0, s2 / (1.0 + np.maximum(c, 0.0)), 1.0 - c)


def energy(model: LiquidModel, n: np.ndarray, ndot: np.ndarray) -> np.ndarray:
    """Pendulum energy per unit mass in the pivot's rest frame, J/kg (zero at upright rest)."""
    L = model.length
    return 0.5 * L * L * np.sum(ndot * ndot, axis=-1) + model.g * L * versine(n)
