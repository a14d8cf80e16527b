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
        raise ModelError(f"a vertical acceleration of {a_z[g_eff <= 0][0]} m/s^2 cancels gravity")
    length = model.g / model.omega_n**2
    k = g_eff / length
    c = 2.0 * model.xi * model.omega_n
    phi, g0, g1 = _closed_form(k, c, 1.0 / length, float(dt))
    return [Discretisation(dt=float(dt), phi=phi[i], gamma0=g0[i], gamma1=g1[i])
            for i in range(k.shape[0])]


def _closed_form(k: np.ndarray, c: float, b: float, h: float):
    """Phi (K, 2, 2), Gamma0 (K, 2), Gamma1 (K, 2) of ``x' = [[0, 1], [-k, -c]] x + [0, b] u``."""
    m = -0.5 * c
    d = (m * m - k).astype(complex)
    s = np.sqrt(d)
    ch = np.cosh(s * h).real
    small = np.abs(s * h) < 1e-8
    sh = np.where(small, h, np.sinh(s * h) / np.where(small, 1.0, s)).real
    e = np.exp(m * h)
    n_mat = np.zeros((k.shape[0], 2, 2))
    n_mat[:, 0, 0], n_mat[:, 0, 1], n_mat[:, 1, 0], n_mat[:, 1, 1] = -m, 1.0, -k, -c - m
    phi = e * (ch[:, None, None] * np.eye(2) + sh[:, None, None] * n_mat)
    inv = np.zeros_like(n_mat)  # A^-1 = [[-c, -1], [k, 0]] / k
    inv[:, 0, 0], inv[:, 0, 1], inv[:, 1, 0] = -c / k, -1.0 / k, 1.0
    bvec = np.array([0.0, b])
    g0 = np.einsum("kij,kj->ki", inv, (phi - np.eye(2)) @ bvec)
    g1 = g0 - np.einsum("kij,kj->ki", inv, phi @ bvec) + np.einsum("kij,kj->ki", inv, g0) / h
    return phi, g0, g1
