"""Bounds of the sloshing angle: for all time after the container comes to rest, and between
evaluation points of a simulation.
"""

from __future__ import annotations

import numpy as np

from slosh_cli.core.liquid.cone import ConeKind, free_response_coefficients
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.liquid.nonlinear import energy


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


def nonlinear_after_rest_bound(model: LiquidModel, n: np.ndarray, ndot: np.ndarray) -> float:
    """Energy bound of the pendulum angle for all later time with the pivot at rest, rad.

    With damping >= 0 the energy E cannot grow, and g L (1 - cos alpha) <= E, so
    alpha <= arccos(1 - E / (g L)) (pi if the energy could reach the top).
    """
    e = float(energy(model, np.asarray(n, float), np.asarray(ndot, float)))
    c = 1.0 - e / (model.g * model.length)
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def between_samples_bound(mag: np.ndarray, dd_mag: np.ndarray, t: np.ndarray,
                          safety: float = 2.0) -> tuple[np.ndarray, float]:
    """Upper bounds of a smooth vector signal's norm on each interval between evaluation points.

    For a C2 vector signal s(t), on [t_i, t_i+1] of length h the distance to the chord is at most
    h^2/8 max|s''|, and the chord's norm is at most max(|s_i|, |s_i+1|) (convexity). The maximum
    of |s''| on the interval is estimated from its values at both ends times ``safety`` (the
    intervals are a small fraction of the oscillation period, so s'' changes little across one).

    Args:
        mag: |s| at the points, (M,).
        dd_mag: |s''| at the points, (M,).
        t: the points, (M,).

    Returns:
        per-interval upper bounds (M-1,), and the largest correction term added.
    """
    h = np.diff(t)
    corr = h * h / 8.0 * safety * np.maximum(dd_mag[:-1], dd_mag[1:])
    return np.maximum(mag[:-1], mag[1:]) + corr, float(np.max(corr, initial=0.0))
