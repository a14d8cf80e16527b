"""The linear model's response to one trajectory for a batch of liquids, and the bounds of a
cell of liquids around each: the numerics of :mod:`slosh_cli.core.certify.robust` (whose
docstring states the argument).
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
from slosh_cli.core.liquid.cone import sigma_bound
from slosh_cli.core.liquid.model import G
from slosh_cli.core.trajectory import Trajectory


def impulse_l1(omega, xi):
    """||g||_1 of the impulse response of 1 / (s^2 + 2 xi w s + w^2), s^2 (closed form)."""
    beta = np.sqrt(1.0 - xi * xi)
    return 1.0 / np.tanh(np.pi * xi / (2.0 * beta)) / omega**2


@dataclass(frozen=True)
class Evals:
    """Per liquid of a batch: upper (sup |tau| bound), lower (max |tau| at the grid points,
    attained) and rate (sup |tau'| bound)."""

    upper: np.ndarray
    lower: np.ndarray
    rate: np.ndarray


def _free_bound(omega: np.ndarray, xi: np.ndarray, x: np.ndarray, x_dot: np.ndarray) -> np.ndarray:
    """sigma_max bound of the free oscillation from (x, x') (K, 2) for K liquids (see cone.py)."""
    wd = omega * np.sqrt(1.0 - xi * xi)
    c = np.stack([x, (xi * omega / wd)[:, None] * x + x_dot / wd[:, None]], axis=-1)
    return sigma_bound(c)


def _discretise_batch(omega: np.ndarray, xi: np.ndarray, dt: np.ndarray) -> tuple[np.ndarray, ...]:
    """Phi, Gamma0, Gamma1 of :func:`slosh_cli.core.liquid.model.discretise` for K liquids and
    U step lengths at once, shapes (U, K, 2, 2), (U, K, 2), (U, K, 2).

    Closed forms (a 2x2 A with eigenvalues -s +- i w_d, Cayley-Hamilton):
    ``Phi = exp(-s dt) (cos(w_d dt) I + sin(w_d dt) / w_d (A + s I))``; the input integrals
    ``Gamma0 = A^-1 (Phi - I) B`` and, for an input rising linearly over the step,
    ``Gamma1 = A^-1 (Gamma0 / dt - B)``. scipy's expm would loop over the batch in Python; the
    test suite checks these against ``discretise``.
    """
    w, z = omega[None, :], xi[None, :]
    h = dt[:, None]
    s, wd = z * w, w * np.sqrt(1.0 - z * z)
    ex, co, si = np.exp(-s * h), np.cos(wd * h), np.sin(wd * h) / wd
    phi = np.empty(np.broadcast(w, h).shape + (2, 2), dtype=np.result_type(w, h, float))
    phi[..., 0, 0] = ex * (co + si * s)
    phi[..., 0, 1] = ex * si
    phi[..., 1, 0] = -ex * si * w * w
    phi[..., 1, 1] = ex * (co - si * s)
    b1 = w * w / G                                     # B = (0, b1)
    inv_a = np.empty_like(phi)                         # A^-1 = [[-2 s, -1], [w^2, 0]] / w^2
    inv_a[..., 0, 0] = -2 * s / (w * w)
    inv_a[..., 0, 1] = -1.0 / (w * w)
    inv_a[..., 1, 0] = 1.0
    inv_a[..., 1, 1] = 0.0
    pb = (phi - np.eye(2))[..., :, 1] * b1[..., None]  # (Phi - I) B
    g0 = np.einsum("...ij,...j->...i", inv_a, pb)
    rhs = g0 / h[..., None]
    rhs[..., 1] -= b1
    g1 = np.einsum("...ij,...j->...i", inv_a, rhs)
    return phi, g0, g1


def _norm(x: np.ndarray) -> np.ndarray:
    """|x| over the last axis of length 2 (hypot: much faster than linalg.norm on big batches)."""
    return np.hypot(x[..., 0], x[..., 1])


class LinearResponse:
    """The linear model's response to one trajectory, for a batch of liquids (shared grid, input)."""

    def __init__(self, traj: Trajectory, positions: np.ndarray, omega_max: float,
                 points_per_period: int) -> None:
        motion = pivot_motion(traj, positions)
        self.ends_at_rest = bool(np.linalg.norm(motion.v_end) <= END_SPEED_TOL)
        self.hold = motion.hold
        self.grid = evaluation_grid(traj.t, 2 * np.pi / omega_max / points_per_period)
        # verify's input semantics (core/certify/pivot.py): each interval fed by its own piece,
        # the container at rest (zero input) after the last sample
        a_s, a_e = interval_inputs(rest_extended(motion, float(traj.t[-1])), self.grid)
        self.a_r = np.vstack([a_s, np.zeros((1, 3))])[:, :2]   # right limits at the points
        self.a_l = np.vstack([a_s[:1], a_e])[:, :2]            # left limits at the points
        self.a_max = float(max(np.max(np.linalg.norm(self.a_r, axis=1)),
                               np.max(np.linalg.norm(self.a_l, axis=1))))
        self.h = np.diff(self.grid)
        self.slope = np.linalg.norm(self.a_l[1:] - self.a_r[:-1], axis=1) / self.h  # |a'| per interval
        self.dts, self.step_kind = np.unique(np.round(self.h, 12), return_inverse=True)
        self.da = self.a_l[1:] - self.a_r[:-1]   # zero on a held (ZOH) interval

    def simulate(self, omega: np.ndarray, xi: np.ndarray) -> np.ndarray:
        """States (K, N, 2, 2) of K liquids: the exact discretisation of
        :func:`slosh_cli.core.liquid.model.discretise` (closed-form, batched), its
        recurrence run for the whole batch at once."""
        k = omega.size
        phi, g0, g1 = _discretise_batch(omega, xi, self.dts)
        out = np.zeros((k, self.grid.size, 2, 2), dtype=phi.dtype)
        s = out[:, 0]
        for i, u in enumerate(self.step_kind):
            s = phi[u] @ s + g0[u][:, :, None] * self.a_r[i] + g1[u][:, :, None] * self.da[i]
            out[:, i + 1] = s
        return out

    def evaluate(self, omega: np.ndarray, xi: np.ndarray, s: np.ndarray | None = None) -> Evals:
        omega, xi = np.atleast_1d(np.asarray(omega, float)), np.atleast_1d(np.asarray(xi, float))
        s = self.simulate(omega, xi) if s is None else s
        tau, tau_d = s[:, :, 0, :], s[:, :, 1, :]
        w2, cd = (omega**2)[:, None, None], (2 * xi * omega)[:, None, None]
        inv_l = w2 / G
        dd_r = self.a_r * inv_l - cd * tau_d - w2 * tau
        dd_l = self.a_l * inv_l - cd * tau_d - w2 * tau
        mag = _norm(tau)
        dd = np.maximum(_norm(dd_r), _norm(dd_l))
        h2 = self.h * self.h / 8.0 * 2.0   # the safety factor of between_samples_bound
        t_up = np.max(np.maximum(mag[:, :-1], mag[:, 1:]) + h2 * np.maximum(dd[:, :-1], dd[:, 1:]), axis=1)
        # tau' between grid points: chord + h^2/8 * 2 max|tau'''|, tau''' = a'/L - cd tau'' - w2 tau'
        vel = _norm(tau_d)
        w2s, cds = w2[:, :, 0], cd[:, :, 0]
        ddd = (self.slope * w2s / G + cds * np.maximum(dd[:, :-1], dd[:, 1:])
               + w2s * np.maximum(vel[:, :-1], vel[:, 1:]))
        d_up = np.max(np.maximum(vel[:, :-1], vel[:, 1:]) + h2 * ddd, axis=1)
        if self.ends_at_rest:
            # the input is zero after the last sample; tau' obeys the same free equation as tau
            x, xd = tau[:, -1], tau_d[:, -1]
            t_up = np.maximum(t_up, _free_bound(omega, xi, x, xd))
            d_up = np.maximum(d_up, _free_bound(omega, xi, xd, -cd[:, 0] * xd - w2[:, 0] * x))
        return Evals(t_up, np.max(mag, axis=1), d_up)

    def sensitivities(self, omega: np.ndarray, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """d s / d(w^2) at fixed 2 xi w, and d s / d(2 xi w) at fixed w^2, (K, N, 2, 2), by
        complex-step differentiation of the exact recurrence (exact to rounding: no difference
        quotient; Squire & Trapp, SIAM Review 40, 1998)."""
        w2, c = omega**2, 2 * xi * omega
        h1, h2 = 1e-20 * w2, 1e-20 * c
        wz = np.sqrt(w2 + 1j * h1)
        s1 = self.simulate(wz, 0.5 * c / wz).imag / h1[:, None, None, None]
        s2 = self.simulate(omega + 0j, (c + 1j * h2) / (2 * omega)).imag / h2[:, None, None, None]
        return s1, s2


def _interval_bound(x: np.ndarray, xdd: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Per-interval upper bound of |x(t)| (K, N-1): chord + h^2/8 * 2 max|x''| (between_samples_bound)."""
    mag, dd = _norm(x), xdd
    return np.maximum(mag[:, :-1], mag[:, 1:]) + h * h / 4.0 * np.maximum(dd[:, :-1], dd[:, 1:])


def _coef_map_norms(omega: np.ndarray, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Entries (xi w / w_d, 1 / w_d) of the coefficient map M of cone.py."""
    beta = np.sqrt(1.0 - xi * xi)
    return xi / beta, 1.0 / (omega * beta)


def cell_bounds(resp: LinearResponse, wc: np.ndarray, zc: np.ndarray, dw: np.ndarray,
                dz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Bound of the linear angle for every liquid of K cells (centre wc, zc; half-widths dw, dz).

    For a liquid p of the cell, with dW2 = w_p^2 - w_c^2 and dC = 2 xi_p w_p - 2 xi_c w_c,
    tau_p = tau_c + dW2 v1 + dC v2 + r exactly, where v1, v2 are the centre's sensitivities
    (:meth:`LinearResponse.sensitivities`) and r = (g_p - g_c) * f is second order:
    g_p - g_c = g_p * (-dW2 g_c - dC g_c'), so ||r||_inf <= ||g_p||_1 (|dW2| ||g_c||_1 +
    |dC| ||g_c'||_1) sup|f| (the module docstring's f; ||g'||_1 <= 1 / (xi w sqrt(1 - xi^2))).
    Up to the last sample: the sum of the three terms' between-grid bounds, plus r. After it
    (input zero): the liquid's own free-oscillation bound sigma(M_p s_p(T)), with s_p(T) split
    the same way and M_p - M_c bounded at the cell's corners (M's entries are monotone).

    Returns:
        bound (K,), attained max |tau_c| at the grid points (K,), and the omega / xi shares of
        the first-order margin (K,) that decide along which axis a cell is split.
    """
    s = resp.simulate(wc, zc)
    ev = resp.evaluate(wc, zc, s)
    s1, s2 = resp.sensitivities(wc, zc)
    w2, c = (wc**2)[:, None, None], (2 * zc * wc)[:, None, None]
    tau, tau_d, v1, v1_d, v2, v2_d = s[:, :, 0], s[:, :, 1], s1[:, :, 0], s1[:, :, 1], s2[:, :, 0], s2[:, :, 1]
    dd_t = np.maximum(_norm(w2 * resp.a_r / G - c * tau_d - w2 * tau), _norm(w2 * resp.a_l / G - c * tau_d - w2 * tau))
    dd_1 = np.maximum(_norm(resp.a_r / G - tau - c * v1_d - w2 * v1), _norm(resp.a_l / G - tau - c * v1_d - w2 * v1))
    dd_2 = _norm(-tau_d - c * v2_d - w2 * v2)
    d_w2 = (2 * wc * dw + dw * dw)[:, None]
    d_c = (2 * ((zc + dz) * (wc + dw) - zc * wc))[:, None]
    b1, b2 = d_w2 * _interval_bound(v1, dd_1, resp.h), d_c * _interval_bound(v2, dd_2, resp.h)
    during = np.max(_interval_bound(tau, dd_t, resp.h) + b1 + b2, axis=1)
    # the second-order remainder r and r' (for all time)
    w_lo, z_lo, z_hi = wc - dw, zc - dz, zc + dz
    g_c, g_p = impulse_l1(wc, zc), impulse_l1(w_lo, z_lo)
    gd_c = 1.0 / (zc * wc * np.sqrt(1 - zc**2))
    gd_p = 1.0 / (w_lo * np.minimum(z_lo * np.sqrt(1 - z_lo**2), z_hi * np.sqrt(1 - z_hi**2)))
    f_sup = d_w2[:, 0] * (resp.a_max / G + ev.upper) + d_c[:, 0] * ev.rate
    inner = d_w2[:, 0] * g_c + d_c[:, 0] * gd_c
    r, r_d = g_p * inner * f_sup, gd_p * inner * f_sup
    bound = during + r
    if resp.ends_at_rest:
        m10, m11 = _coef_map_norms(wc, zc)
        m_c = np.sqrt(1 + m10**2 + m11**2)                       # ||M_c||_F
        corners = [_coef_map_norms(wc + sw * dw, zc + sz * dz) for sw in (-1, 1) for sz in (-1, 1)]
        dm = np.sqrt(np.max([np.abs(a - m10) for a, _ in corners], axis=0) ** 2
                     + np.max([np.abs(b - m11) for _, b in corners], axis=0) ** 2)
        x_c = np.sqrt(np.sum(s[:, -1] ** 2, axis=(1, 2)))
        dx = (d_w2[:, 0] * np.sqrt(np.sum(s1[:, -1] ** 2, axis=(1, 2)))
              + d_c[:, 0] * np.sqrt(np.sum(s2[:, -1] ** 2, axis=(1, 2))) + np.hypot(r, r_d))
        own = _free_bound(wc, zc, tau[:, -1], tau_d[:, -1])
        bound = np.maximum(bound, own + m_c * dx + dm * (x_c + dx))
    # the first-order bound of the module docstring holds as well: keep the smaller
    e_w, e_c = cell_margins(resp.a_max, ev.upper, ev.rate, wc, zc, dw, dz)
    first = ev.upper + e_w + e_c
    use_first = first < bound
    return (np.where(use_first, first, bound), ev.lower, np.where(use_first, e_w, np.max(b1, axis=1)),
            np.where(use_first, e_c, np.max(b2, axis=1)))


def cell_margins(a_max: float, upper: np.ndarray, rate: np.ndarray, wc: np.ndarray, zc: np.ndarray,
                 dw: np.ndarray, dz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The bound E of |tau_p - tau_c| over cells (centre wc, zc; half-widths dw, dz), split into
    its omega and xi shares (the module docstring's inequality)."""
    gl1 = impulse_l1(wc - dw, zc - dz)
    d_w2 = 2 * wc * dw + dw * dw
    d_c = 2 * ((zc + dz) * (wc + dw) - zc * wc)
    return gl1 * d_w2 * (a_max / G + upper), gl1 * d_c * rate
