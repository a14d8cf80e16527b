"""The exact ZOH/FOH discretisation of the linear model for many effective gravities at once.

The minimum-time SOCP with the vertical acceleration (``slosh_cli.core.min_time.socp``) needs one
discretisation per sample, each for the stiffness of its effective gravity ``g + a_z``
(``tau'' + 2 xi w tau' + (g + a_z)/L tau = a_xy / L``). :func:`slosh_cli.core.liquid.model.discretise`
computes one with a matrix exponential of the augmented 4x4 system per call; here the same
quantities come in closed form, vectorised over the samples. For the second-order system
``A = [[0, 1], [-k, -c]]`` (Cayley-Hamilton; e.g. Franklin, Powell & Workman, *Digital Control
of Dynamic Systems*, section 4.3): with ``m = -c/2``, ``N = A - m I`` and ``N^2 = d I``,
``d = m^2 - k``::

    Phi    = exp(A h) = e^(m h) (cosh(s h) I + sinh(s h)/s N),   s = sqrt(d)
    Gamma0 = int_0^h exp(A r) dr B              = A^-1 (Phi - I) B
    Gamma1 = 1/h int_0^h exp(A r) (h - r) dr B  = Gamma0 - A^-1 Phi B + A^-1 Gamma0 / h

(``int_0^h r exp(A r) dr = A^-1 h Phi - A^-2 (Phi - I)``); ``A`` is invertible since k > 0.
The tests compare it with ``discretise`` (scipy's expm) over the stiffness range.
"""

from __future__ import annotations

import numpy as np

from slosh_cli.core.liquid.model import Discretisation, LiquidModel
from slosh_cli.errors import ModelError


def discretise_vertical(model: LiquidModel, dt: float, a_z: np.ndarray) -> list[Discretisation]:
    """Per vertical acceleration ``a_z[k]`` (m/s^2), the exact discretisation over ``dt`` (s) of
    the model with effective gravity ``g + a_z[k]`` (the damping coefficient ``2 xi w`` and the
    input gain ``1/L`` unchanged, as :func:`slosh_cli.core.min_time.socp.vertical_model`).

    Raises:
        ModelError: ``dt <= 0`` or a vertical acceleration cancels gravity.
    """
    if not dt > 0:
        raise ModelError(f"time step must be > 0, got {dt}")
    a_z = np.atleast_1d(np.asarray(a_z, dtype=float))
    g_eff = model.g + a_z
    if np.any(g_eff <= 0):
        raise ModelError(f"a vertical acceleration of {a_z[g_eff <= 0][0]:.4g} m/s^2 cancels "
                         "gravity (the liquid leaves the container)")
    length = model.g / model.omega_n**2
    k = g_eff / length
    c = 2.0 * model.xi * model.omega_n
    phi, g0, g1 = closed_form(k, c, 1.0 / length, float(dt))
    return [Discretisation(dt=float(dt), phi=phi[i], gamma0=g0[i], gamma1=g1[i])
            for i in range(k.shape[0])]


def closed_form(k, c, b, h):
    """Phi (..., 2, 2), Gamma0 (..., 2), Gamma1 (..., 2) of ``x' = [[0, 1], [-k, -c]] x + [0, b] u``
    over steps ``h``; k, c, b, h broadcast together. Real inputs give real outputs (any damping);
    complex ones are carried through unchanged (complex-step differentiation: the formulas use
    only cosh(sqrt(d) h) and sinh(sqrt(d) h) / sqrt(d), entire functions of d, so the branch of
    the square root does not matter)."""
    k, c, b, h = np.broadcast_arrays(*(np.asarray(x) for x in (k, c, b, h)))
    real = not any(np.iscomplexobj(x) for x in (k, c, b))
    m = -0.5 * c
    s = np.sqrt((m * m - k).astype(complex))
    sh_arg = s * h
    small = np.abs(sh_arg) < 1e-8
    ch = np.cosh(sh_arg)
    sh = np.where(small, h, np.sinh(sh_arg) / np.where(small, 1.0, s))
    e = np.exp(m * h)
    phi = np.empty(k.shape + (2, 2), dtype=complex)
    phi[..., 0, 0] = e * (ch - m * sh)
    phi[..., 0, 1] = e * sh
    phi[..., 1, 0] = -e * sh * k
    phi[..., 1, 1] = e * (ch + (-c - m) * sh)
    pb = phi[..., :, 1] * b[..., None]                          # Phi B
    g0 = _solve_a(k, c, pb - np.stack([0 * b, b], axis=-1))     # A^-1 (Phi - I) B
    g1 = g0 - _solve_a(k, c, pb) + _solve_a(k, c, g0) / h[..., None]
    if real:
        return phi.real, g0.real, g1.real
    return phi, g0, g1


def _solve_a(k, c, v):
    """A^-1 v for A = [[0, 1], [-k, -c]]: A^-1 = [[-c, -1], [k, 0]] / k (k > 0)."""
    return np.stack([-(c * v[..., 0] + v[..., 1]) / k, v[..., 0]], axis=-1)
