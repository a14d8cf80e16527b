"""Bounds of the sloshing angle: for all time after the container comes to rest, and between
evaluation points of a simulation.
"""

from __future__ import annotations

import numpy as np

from slosh_cli.core.liquid.cone import ConeKind, free_response_coefficients
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.liquid.nonlinear import energy, versine


def linear_after_rest_bound(model: LiquidModel, tau: np.ndarray, tau_dot: np.ndarray) -> float:
    """Upper bound of |tau(t)| for all t >= 0 of the free linear oscillation from (tau, tau').

    tau(t) = exp(-xi w t) C [cos w_d t, sin w_d t]^T with both tilt axes: the curve traces a
    (shrinking) ellipse whose largest radius is the largest singular value of the 2x2 matrix C —
    not the root-sum-square of the entries (that is the paper's looser envelope). The ``tight``
    cone of :mod:`slosh_cli.core.liquid.cone`.
    """
    return float(ConeKind.TIGHT.bound(free_response_coefficients(model, tau, tau_dot)))


def linear_envelope_rss(model: LiquidModel, tau: np.ndarray, tau_dot: np.ndarray) -> float:
    """The paper's envelope: sqrt of the sum of squares of the coefficients (>= the SVD bound)."""
    return float(ConeKind.ENVELOPE.bound(free_response_coefficients(model, tau, tau_dot)))


def nonlinear_energy_bound(model: LiquidModel, n: np.ndarray, ndot: np.ndarray) -> float:
    """Energy bound of the pendulum angle for all later time with the pivot at rest, rad.

    With damping >= 0 the energy E cannot grow, and g L (1 - cos alpha) <= E, so
    alpha <= arccos(1 - E / (g L)) (pi if the energy could reach the top). Exact for a planar
    swing, up to sqrt(2) too high for a circular one.
    """
    e = float(energy(model, np.asarray(n, float), np.asarray(ndot, float)))
    c = 1.0 - e / (model.g * model.length)
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def _half_versine_angle(w: float) -> float:
    """The angle whose 1 - cos is w (w in [0, 2]), well conditioned for small w."""
    return float(2.0 * np.arcsin(np.sqrt(np.clip(w, 0.0, 2.0) / 2.0)))


def turning_angle(model: LiquidModel, eps: float, h: float) -> float:
    """The outer turning angle of the undamped spherical pendulum orbit with energy ``eps``
    (per L^2: |n'|^2/2 + w^2 (1 - cos theta)) and vertical angular momentum ``h`` (per L^2:
    (n x n')_z), rad: the largest root of  w^2 (1 - cos theta) + h^2 / (2 sin^2 theta) = eps.

    In w = 1 - cos theta the left side is convex on (0, 2): the root is bracketed between its
    minimum and 2, and found by brentq; the returned angle is rounded up.
    """
    from scipy.optimize import brentq, minimize_scalar

    w2 = model.omega_n**2
    if eps <= 0.0:
        return 0.0
    s = eps / w2  # scale: W = w / s, F(W) = W + k / (2 W (2 - s W)) - 1
    if s < 1e-24:  # below 1e-12 rad: the energy bound (>= the turning angle), without underflow
        return _half_versine_angle(s * (1 + 1e-12))
    k = h * h / (w2 * s * s)
    if k < 1e-10:  # a planar swing to rounding: the energy bound, within k/2 of the root
        return np.pi if s >= 2.0 else _half_versine_angle(s * (1 + 1e-12))
    # both roots lie in (0, 1) (the k term is positive), and below the top W = 2 / s
    hi = min(1.0, 2.0 / s * (1.0 - 1e-15))

    def f(big_w: float) -> float:
        return (big_w - 1.0) + k / (2.0 * big_w * (2.0 - s * big_w))

    if s >= 2.0 and f(hi) <= 0.0:  # energy to reach the top
        return np.pi
    lo = minimize_scalar(f, bounds=(0.0, hi), method="bounded", options={"xatol": 1e-14 * hi}).x
    if f(lo) >= 0.0:  # a circular orbit: both roots at the minimum (up to rounding)
        root = lo
    else:
        root = brentq(f, lo, hi, xtol=1e-15 * max(lo, 1e-300), rtol=4 * np.finfo(float).eps)
    return _half_versine_angle(s * root * (1.0 + 1e-10))


def nonlinear_after_rest_bound(model: LiquidModel, n: np.ndarray, ndot: np.ndarray) -> float:
    """Upper bound of the pendulum angle for all time after a state (n, n'), pivot at rest, rad.

    With eps the energy and h the angular momentum about the vertical (both per L^2), every
    later angle is at most the turning angle of the *undamped* orbit through the state,
    :func:`turning_angle` (eps, h), when that is <= 90 deg or xi = 0: damping shrinks h exactly
    as exp(-2 xi w t) and the energy at least as fast as the turning angle needs
    (docs/verify-bounds.md proves it). The bound is exact for every swing shape at xi = 0 (and
    at a turning point of the swing for any xi). Beyond 90 deg with damping the turning angle
    can grow, and the bound is the one from Q = eps - h^2/2, which never grows:
    1 - cos alpha <= Q / w^2.
    """
    n = np.asarray(n, dtype=float)
    nd = np.asarray(ndot, dtype=float)
    nu = n / np.linalg.norm(n)
    eps = 0.5 * float(nd @ nd) + model.omega_n**2 * float(versine(nu))
    h = float(nu[0] * nd[1] - nu[1] * nd[0])
    # never below the present angle (near a circular orbit the two roots merge and the root is
    # known only to ~1e-8 relative: rounding of a double root)
    now = float(np.arctan2(np.hypot(nu[0], nu[1]), nu[2]))
    theta = min(np.pi, max(turning_angle(model, eps, h), now) * (1.0 + 1e-8))
    if model.xi == 0.0 or theta <= np.pi / 2:
        return theta
    q = (eps - 0.5 * h * h) / model.omega_n**2
    return np.pi if q >= 2.0 else _half_versine_angle(q * (1.0 + 1e-10))


VERSINE_MIN = 1e-12
"""Below this 1 - cos(alpha) (alpha ~1.4e-6 rad) the computed n_z'' is rounding; see
:func:`angle_between_samples_bound`."""


def angle_between_samples_bound(n: np.ndarray, n_dd: np.ndarray, t: np.ndarray,
                                safety: float = 2.0) -> tuple[np.ndarray, float]:
    """Upper bounds of the angle of a unit vector n(t) from e_z on each interval, rad.

    Two bounds, both from the chord bound of :func:`between_samples_bound`: the vertical
    component stays above min(n_z) - h^2/8 max|n_z''|, so alpha <= arccos of that (valid at
    any angle, also beyond 90 deg); and while n_z stays positive alpha = arcsin |n_xy| with
    |n_xy| below its own chord bound. The smaller one is returned.

    Args:
        n: (M, 3) the vector at the points (normalised here).
        n_dd: (M, 3) its second derivative at the points; or (M-1, 2, 3) per interval, the
            one-sided values at its start and end.
        t: (M,) the points.

    Returns:
        per-interval upper bounds (M-1,), and the largest amount added above the larger of the
        two end angles.
    """
    nu = n / np.linalg.norm(n, axis=1, keepdims=True)
    h2 = np.diff(t) ** 2 / 8.0 * safety
    n_dd = np.abs(np.asarray(n_dd, dtype=float))
    per = n_dd if n_dd.ndim == 3 else np.stack([n_dd[:-1], n_dd[1:]], axis=1)  # (M-1, 2, 3)
    # 1 - n_z from the versine, not from n_z: n_z is 1.0 in float64 below ~1e-8 rad. And n_z''
    # is computed as a difference of terms of order w^2 (g (1 - n_z^2) / L - |n'|^2 n_z), so its
    # rounding (~eps w^2) is its size where the versine is below ~1e-12: the bound by n_z is
    # used only above that (the one by |n_xy| holds at any small angle)
    vers = versine(nu)
    drop = h2 * per[:, :, 2].max(axis=1)
    z_lo = np.minimum(nu[:-1, 2], nu[1:, 2]) - drop
    v_hi = np.maximum(vers[:-1], vers[1:])
    by_z = np.where(v_hi >= VERSINE_MIN, 2.0 * np.arcsin(np.sqrt(np.clip(v_hi + drop, 0.0, 2.0) / 2.0)),
                    np.pi)
    s = np.linalg.norm(nu[:, :2], axis=1)
    s_up, _ = between_samples_bound(s, np.linalg.norm(per[:, :, :2], axis=2), t, safety)
    by_s = np.where(z_lo > 0.0, np.arcsin(np.clip(s_up, 0.0, 1.0)), np.pi)
    upper = np.minimum(by_z, by_s)
    alpha = np.arctan2(s, nu[:, 2])
    margin = float(np.max(upper - np.maximum(alpha[:-1], alpha[1:]), initial=0.0))
    return upper, max(margin, 0.0)


def between_samples_bound(mag: np.ndarray, dd_mag: np.ndarray, t: np.ndarray,
                          safety: float = 2.0) -> tuple[np.ndarray, float]:
    """Upper bounds of a smooth vector signal's norm on each interval between evaluation points.

    For a C2 vector signal s(t), on [t_i, t_i+1] of length h the distance to the chord is at most
    h^2/8 max|s''|, and the chord's norm is at most max(|s_i|, |s_i+1|) (convexity). The maximum
    of |s''| on the interval is estimated from its values at both ends times ``safety`` (the
    intervals are a small fraction of the oscillation period, so s'' changes little across one).

    Args:
        mag: |s| at the points, (M,).
        dd_mag: |s''| at the points, (M,); or per interval, (M-1, 2), its one-sided values at the
            interval's start and end (they differ where the input jumps at a point).
        t: the points, (M,).

    Returns:
        per-interval upper bounds (M-1,), and the largest correction term added.
    """
    h = np.diff(t)
    dd_mag = np.asarray(dd_mag, dtype=float)
    ends = dd_mag.max(axis=1) if dd_mag.ndim == 2 else np.maximum(dd_mag[:-1], dd_mag[1:])
    corr = h * h / 8.0 * safety * ends
    return np.maximum(mag[:-1], mag[1:]) + corr, float(np.max(corr, initial=0.0))


def min_move_time(model: LiquidModel, distance: float, alpha_lim: float,
                  g_eff: float | None = None, slack: float = 2.0) -> float:
    """A lower bound of the time of any stop-to-stop move of ``distance`` (m) during which the
    linear model's tilt stays within ``alpha_lim`` (rad), s; 0 without a limit.

    The pendulum's bob y = x - L tau (container x, tilt vector tau) accelerates at
    y'' = g tau + 2 xi w L tau' (paper eq. 10 with w^2 L = g), so with |tau| <= s:
    |y'(t)| <= g s t + 4 xi w L s + |y'(0)|, and at a stop y' = -L tau' is at most
    (1 + xi) w L s (a free oscillation within the limit); the same holds from the end. The bob
    covers at least distance - 2 L s, so (g s / 4) T^2 + (1 + 5 xi) w L s T >= distance - 2 L s.
    ``s = slack tan(alpha_lim)`` covers the tilt between the samples a planner constrains and
    the convention of the angle (sin, tan or the angle itself); ``g_eff`` the gravity plus the
    largest upward acceleration (default g).
    """
    if not np.isfinite(alpha_lim) or alpha_lim <= 0:
        return 0.0
    s = slack * np.tan(min(alpha_lim, np.radians(60.0)))
    g = model.g if g_eff is None else float(g_eff)
    length, w, xi = model.length, model.omega_n, model.xi
    reach = distance - 2.0 * length * s
    if reach <= 0:
        return 0.0
    c = (1.0 + 5.0 * xi) * w * length * s
    return float((-c + np.sqrt(c * c + g * s * reach)) / (g * s / 2.0))
