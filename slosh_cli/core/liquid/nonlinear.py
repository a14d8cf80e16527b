"""The nonlinear sloshing model: a damped spherical pendulum driven by its pivot's acceleration.

Vector form on the unit sphere (no angle singularity anywhere, in particular not at the upright
rest state; why not the paper's eq. 9: docs/physics-notes.md, section 1). With ``n`` the liquid surface normal (= minus the rod direction,
pivot -> bob), pivot acceleration ``a`` (3-D, vertical included) and per unit bob mass::

    n'' = P_n (g e_z + a) / L  -  2 xi omega_n n'  -  |n'|^2 n,      P_n = I - n n^T

* ``P_n (g e_z + a)/L``: gravity and the pivot's inertial force, tangential part;
* ``-2 xi omega_n n'``: damping on the bob's velocity *relative to the container* (D/M = 2 xi w);
* ``-|n'|^2 n``: the centripetal term that keeps ``|n| = 1``.

Linearised at ``n = e_z`` with ``tau = (n_x, n_y)``:
``tau'' + 2 xi w tau' + w^2 (1 + a_z/g) tau = a_xy / L`` — the paper's eq. (10) when the
vertical acceleration is dropped (tested in ``tests/test_models.py``).

Energy per unit mass with the pivot at rest: ``E = L^2 |n'|^2 / 2 + g L (1 - n_z)``;
``dE/dt = -2 xi w L^2 |n'|^2 <= 0``.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import ode
from scipy.interpolate import PPoly

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.errors import ModelError


def acceleration_rhs(model: LiquidModel, n: np.ndarray, ndot: np.ndarray, acc: np.ndarray) -> np.ndarray:
    """n'' for states and pivot accelerations; vectorised over a leading axis.

    Args:
        n, ndot: (..., 3); acc: pivot acceleration (..., 3), m/s^2.
    """
    g, L = model.g, model.length
    f = acc + np.array([0.0, 0.0, g])
    nn = np.sum(n * n, axis=-1, keepdims=True)
    tang = f - n * (np.sum(n * f, axis=-1, keepdims=True) / nn)
    return tang / L - 2.0 * model.xi * model.omega_n * ndot - n * (np.sum(ndot * ndot, axis=-1, keepdims=True) / nn)


def simulate_nonlinear(model: LiquidModel, acc: PPoly, t_eval: np.ndarray,
                       state0: np.ndarray | None = None, rtol: float = 1e-9,
                       atol: float = 1e-11) -> np.ndarray:
    """Integrate the pendulum from ``t_eval[0]`` and return states at ``t_eval``.

    The input is a piecewise polynomial whose derivatives jump at its breakpoints; an adaptive
    integrator stepping across them wastes most of its steps. So the integration is restarted at
    every evaluation point (scipy's Fortran DOP853 via ``scipy.integrate.ode``), and each call
    uses only the polynomial piece of its own interval (correct one-sided values at jumps).
    ``t_eval`` must therefore contain the breakpoints of ``acc`` inside its range.

    Args:
        model: the liquid.
        acc: pivot acceleration, a PPoly with 3-vector values (m/s^2) covering t_eval.
        t_eval: output times, increasing, (M,), including acc's breakpoints in range.
        state0: (6,) = (n, n') at t_eval[0]; the upright rest state if None.
        rtol, atol: integrator tolerances.

    Returns:
        (M, 6) states (n, n').
    """
    t_eval = np.asarray(t_eval, dtype=float)
    y0 = np.array([0, 0, 1.0, 0, 0, 0]) if state0 is None else np.asarray(state0, dtype=float)
    if acc.c.ndim != 3 or acc.c.shape[2] != 3:
        raise ModelError("the pivot acceleration must be a PPoly with 3-vector values")
    g, L = model.g, model.length
    c_damp = 2.0 * model.xi * model.omega_n
    x = acc.x
    deg = acc.c.shape[0] - 1
    coef = [acc.c[:, i, :].tolist() for i in range(x.size - 1)]  # per piece, highest power first
    seg = {"i": 0, "x0": float(x[0])}

    def rhs(t: float, y):
        d = t - seg["x0"]
        c = coef[seg["i"]]
        ax, ay, az = c[0]
        for k in range(1, deg + 1):
            ax = ax * d + c[k][0]
            ay = ay * d + c[k][1]
            az = az * d + c[k][2]
        az += g
        n0, n1, n2, v0, v1, v2 = y
        nn = n0 * n0 + n1 * n1 + n2 * n2
        p = (n0 * ax + n1 * ay + n2 * az) / nn
        q = (v0 * v0 + v1 * v1 + v2 * v2) / nn
        return [v0, v1, v2, (ax - n0 * p) / L - c_damp * v0 - n0 * q,
                (ay - n1 * p) / L - c_damp * v1 - n1 * q, (az - n2 * p) / L - c_damp * v2 - n2 * q]

    out = np.empty((t_eval.size, 6))
    out[0] = y0
    if t_eval.size == 1:
        return out
    pieces = np.clip(np.searchsorted(x, t_eval[:-1], side="right") - 1, 0, x.size - 2)
    solver = ode(rhs).set_integrator("dop853", rtol=rtol, atol=atol, nsteps=100000,
                                     first_step=float(np.min(np.diff(t_eval))))
    solver.set_initial_value(y0, t_eval[0])
    for k in range(1, t_eval.size):
        seg["i"] = int(pieces[k - 1])
        seg["x0"] = float(x[pieces[k - 1]])
        out[k] = solver.integrate(t_eval[k])
        if not solver.successful():
            raise ModelError(f"nonlinear sloshing simulation failed at t = {t_eval[k - 1]:.4f} s "
                             f"(integrator code {solver.get_return_code()})")
    return out


def sloshing_angle(n: np.ndarray) -> np.ndarray:
    """alpha = angle between n and e_z, rad (robust to |n| != 1)."""
    n = np.asarray(n, dtype=float)
    return np.arctan2(np.hypot(n[..., 0], n[..., 1]), n[..., 2])


def energy(model: LiquidModel, n: np.ndarray, ndot: np.ndarray) -> np.ndarray:
    """Pendulum energy per unit mass in the pivot's rest frame, J/kg (zero at upright rest)."""
    L = model.length
    nu = n / np.linalg.norm(n, axis=-1, keepdims=True)
    return 0.5 * L * L * np.sum(ndot * ndot, axis=-1) + model.g * L * (1.0 - nu[..., 2])
