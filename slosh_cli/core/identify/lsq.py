"""Bounded nonlinear least squares for the decay fit: Levenberg-Marquardt, optionally with the
``soft_l1`` robust loss.

What ``scipy.optimize.least_squares`` does for the decay model's eight parameters, which is all
the decay fit needs: minimise ``sum rho(r_i^2 / f^2) f^2`` with ``rho(u) = 2 (sqrt(1 + u) - 1)``
(``soft_l1``, scale ``f``) or ``sum r_i^2`` (``f`` None), the parameters kept inside box bounds.
The robust loss is minimised by iteratively reweighted Gauss-Newton steps (weights
``rho'(r^2/f^2) = 1/sqrt(1 + r^2/f^2)``: at a fixed point the gradient of the robust cost is
zero, the optimality condition scipy's solver reaches), damped Levenberg-Marquardt style with
the damping scaled by the diagonal of the normal matrix (More 1978); a step that leaves the box
is clipped to it. The analytic Jacobian comes from the caller. Importing ``scipy.optimize``
costs ~0.45 s of CPU, more than the fit itself on a 10 s recording; the results agree with
scipy's to its tolerances (tests/test_identify_fast_paths.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

Fun = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class LsqResult:
    x: np.ndarray          # the solution
    jac: np.ndarray        # the residuals' Jacobian there
    cost: float            # half the (robust) sum of squares, as scipy reports it
    iterations: int


def _cost(r: np.ndarray, f: float | None) -> float:
    if f is None:
        return 0.5 * float(r @ r)
    return float(np.sum(f * f * (np.sqrt(1.0 + (r / f) ** 2) - 1.0)))


def least_squares(fun: Fun, jac: Fun, x0: np.ndarray, lb: np.ndarray, ub: np.ndarray,
                  f_scale: float | None = None, max_iter: int = 200, xtol: float = 1e-12,
                  ftol: float = 1e-14) -> LsqResult:
    """Minimise the residuals ``fun(x)`` (M,) with Jacobian ``jac(x)`` (M, P) inside
    ``lb <= x <= ub``; ``f_scale`` the soft_l1 scale (None: plain least squares). Stops when a
    step changes neither ``x`` (relative ``xtol``) nor the cost (relative ``ftol``) or no
    damping makes the cost decrease."""
    x = np.clip(np.asarray(x0, dtype=float), lb, ub)
    r = fun(x)
    cost = _cost(r, f_scale)
    lam = 1e-3
    it = 0
    for it in range(1, max_iter + 1):
        j = jac(x)
        w = np.ones_like(r) if f_scale is None else 1.0 / np.sqrt(1.0 + (r / f_scale) ** 2)
        a = j.T @ (j * w[:, None])
        g = j.T @ (w * r)
        d = np.maximum(np.diag(a), 1e-300)
        improved = False
        while lam < 1e16:
            try:
                step = np.linalg.solve(a + lam * np.diag(d), -g)
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            xn = np.clip(x + step, lb, ub)
            rn = fun(xn)
            cn = _cost(rn, f_scale)
            if cn <= cost:
                improved = True
                break
            lam *= 10.0
        if not improved:
            break
        dx = np.linalg.norm(xn - x)
        dc = cost - cn
        x, r, cost = xn, rn, cn
        lam = max(lam / 10.0, 1e-12)
        if dx <= xtol * (np.linalg.norm(x) + xtol) or dc <= ftol * max(cost, 1e-300):
            break
    return LsqResult(x, jac(x), cost, it)


__all__ = ["LsqResult", "least_squares"]
