"""The bound of the linear model's angle over a cell of liquids, for one trajectory: the
numerics of :mod:`slosh_cli.core.certify.robust` (the branch and bound).

A cell is omega in [w_c - dw, w_c + dw], xi in [xi_c - dz, xi_c + dz]. In the coordinates
W = omega^2 and C = 2 xi omega the linear model (paper eq. 10) reads L_p tau = W a / g with
L_p = D^2 + C D + W; the cell lies in the box W_c + [dW_lo, dW_hi], C_c + [dC_lo, dC_hi] (W and
C are monotone in omega and xi). For a liquid p of the cell, with dW = W_p - W_c, dC = C_p - C_c,

    tau_p = x(dW, dC) + r,     x = tau_c + dW v1 + dC v2,

where v1 = d tau / dW and v2 = d tau / dC are the centre's exact sensitivities
(L_c v1 = a / g - tau_c, L_c v2 = -tau_c'; computed by running the exact recurrence's
derivative, whose matrices come from complex-step differentiation of the closed-form
discretisation, Squire & Trapp, SIAM Review 40, 1998). Applying L_p = L_c + dC D + dW to x
gives, exactly (all start at rest),

    L_p r = -F,    F = dW^2 v1 + dW dC (v1' + v2) + dC^2 v2',

so r = -g_p * F with g_p(u) = exp(-sigma u) sin(w_d u) / w_d, |g_p| <= exp(-sigma_min u) /
w_d,min and |g_p'| <= exp(-sigma_min u) / beta_min on the cell (sigma = xi omega,
beta = sqrt(1 - xi^2)). Hence, for every time t and every liquid of the cell,

    |tau_p(t)| <= max over the 4 corners of the (dW, dC) box of |x(t)| + I(t) / w_d,min,
    I(t) = int_0^t exp(-sigma_min (t - s)) |F|_max(s) ds,

with |F|_max using the largest |dW|, |dC| of the cell. The first term is exact at each time
(|x| is convex in (dW, dC), so its maximum over the box is at a corner): it keeps the phase of
the oscillation, which is why the bound is tight (second order in the cell's size) where the
old bound through ||g_p||_1 sup|tau_p - tau_c| was first order with a 1/xi constant. Between
grid points |x| and |F| get the margins of
:func:`slosh_cli.core.liquid.bounds.between_samples_bound` (chord + h^2/8 * 2 max|x''| and
max|F| + h max|F'|, both ends' one-sided values; same convention as ``verify``).

After the last sample (the container at rest, zero input) the liquid oscillates freely from
its state s_p(T) = X + (r(T), r'(T)): the bound is sigma_max(M_p s_p(T)) (cone.py's tight free
oscillation bound, as ``verify``) <= max over the corners of X and of M's entries
(xi / beta and 1 / (omega beta), monotone on the cell) of sigma_max(M X) + ||M_p (r, r')||_F
(sigma_max(M X) is convex in M and in X separately, so its maximum is at the vertices).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.core.certify.pivot import (
    evaluation_grid,
    interval_inputs,
    pivot_motion,
    rest_extended,
)
from slosh_cli.core.certify.verify import END_SPEED_TOL
from slosh_cli.core.liquid.discretise_many import closed_form
from slosh_cli.core.liquid.model import G
from slosh_cli.core.trajectory import Trajectory

STEP = 1e-20
"""Relative complex step (the derivative is exact to rounding for any small step)."""


class LinearResponse:
    """The input of the linear model to one trajectory on its evaluation grid (verify's
    semantics, core/certify/pivot.py), shared by every cell of liquids."""

    def __init__(self, traj: Trajectory, positions: np.ndarray, omega_max: float,
                 points_per_period: int) -> None:
        motion = pivot_motion(traj, positions)
        self.ends_at_rest = bool(np.linalg.norm(motion.v_end) <= END_SPEED_TOL)
        self.grid = evaluation_grid(traj.t, 2 * np.pi / omega_max / points_per_period)
        # each interval fed by its own piece, the container at rest (zero input) after the last
        # sample
        a_s, a_e = interval_inputs(rest_extended(motion, float(traj.t[-1])), self.grid)
        self.a_r = np.ascontiguousarray(np.vstack([a_s, np.zeros((1, 3))])[:, :2])  # right limits
        self.a_l = np.ascontiguousarray(np.vstack([a_s[:1], a_e])[:, :2])           # left limits
        self.h = np.diff(self.grid)
        self.dts, kind = np.unique(np.round(self.h, 12), return_inverse=True)
        self.kind = kind.astype(np.int64)

    def matrices(self, w2: np.ndarray, c: np.ndarray) -> np.ndarray:
        """(U, K, 3, 2, 4): [Phi | Gamma0 | Gamma1] of every step kind for K liquids (W = w2,
        C = c), and their derivatives in W (at fixed C) and in C (at fixed W)."""
        h = self.dts[:, None]
        out = np.empty((self.dts.size, w2.size, 3, 2, 4))
        _pack(out, 0, closed_form(w2[None], c[None], w2[None] / G, h), 1.0)
        k = w2 + 1j * STEP * w2
        _pack(out, 1, closed_form(k[None], c[None], k[None] / G, h), STEP * w2)
        _pack(out, 2, closed_form(w2[None], (c + 1j * STEP * c)[None], w2[None] / G, h), STEP * c)
        return out


def _pack(out: np.ndarray, m: int, mats: tuple[np.ndarray, ...], step) -> None:
    """Into out[:, :, m]: the matrices (m = 0) or their complex-step derivatives."""
    phi, g0, g1 = mats
    if m == 0:
        phi, g0, g1 = phi.real, g0.real, g1.real
    else:
        inv = 1.0 / np.asarray(step)[None, :, None]
        phi, g0, g1 = phi.imag * inv[..., None], g0.imag * inv, g1.imag * inv
    out[:, :, m, :, :2] = phi
    out[:, :, m, :, 2] = g0
    out[:, :, m, :, 3] = g1


def cell_params(wc: np.ndarray, zc: np.ndarray, dw: np.ndarray, dz: np.ndarray) -> np.ndarray:
    """(K, 15) per cell: W_c, C_c, the (dW, dC) box, sigma_min, omega_d_min, beta_min, the
    ranges of M's entries xi / beta and 1 / (omega beta), and their values at the centre
    (robust_kernel.py's ``prm``)."""
    w_lo, w_hi, z_lo, z_hi = wc - dw, wc + dw, zc - dz, zc + dz
    w2, c = wc * wc, 2 * zc * wc
    b_lo, b_hi = np.sqrt(1 - z_lo**2), np.sqrt(1 - z_hi**2)      # beta at xi_lo, xi_hi
    b_c = np.sqrt(1 - zc**2)
    return np.column_stack([
        w2, c, w_lo**2 - w2, w_hi**2 - w2, 2 * z_lo * w_lo - c, 2 * z_hi * w_hi - c,
        z_lo * w_lo, w_lo * b_hi, b_hi,
        z_lo / b_lo, z_hi / b_hi, 1 / (w_hi * b_lo), 1 / (w_lo * b_hi), zc / b_c, 1 / (wc * b_c)])


@dataclass(frozen=True)
class CellBounds:
    """Per cell (K,): ``bound`` for every liquid of the cell, all time; ``lower`` the largest
    |tau| of the centre at the grid points (an angle a real liquid reaches); ``own`` the
    centre's single-liquid certificate (``verify``'s bound, the floor the time grid's margins
    put under any bound); ``swing_w``, ``swing_c`` the first-order swings dW_max max|v1| and
    dC_max max|v2|, whose squares the bound's excess over the centre scales with (they decide
    along which axis a cell is split)."""

    bound: np.ndarray
    lower: np.ndarray
    own: np.ndarray
    swing_w: np.ndarray
    swing_c: np.ndarray


def cell_bounds(resp: LinearResponse, wc: np.ndarray, zc: np.ndarray, dw: np.ndarray,
                dz: np.ndarray) -> CellBounds:
    """Bounds of the linear angle for every liquid of K cells (module docstring)."""
    from slosh_cli.core.certify.robust_kernel import cell_kernel

    wc, zc, dw, dz = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (wc, zc, dw, dz))
    prm = cell_params(wc, zc, dw, dz)
    out = np.empty((wc.size, 5))
    cell_kernel(resp.kind, resp.h, resp.a_r, resp.a_l, resp.matrices(prm[:, 0], prm[:, 1]),
                np.ascontiguousarray(prm), resp.ends_at_rest, out)
    return CellBounds(bound=out[:, 0], lower=out[:, 1], own=out[:, 4], swing_w=out[:, 2],
                      swing_c=out[:, 3])
