"""The anti-spilling constraint as second-order cones in the joint accelerations (paper (13)-(14),
ERRATA point 6).

With the exact zero-order-hold discretisation of the linear model, the slosh state after one sample
is affine in the commanded horizontal acceleration ``a`` of the container (one axis, s = (tau, tau')):

    s1 = Phi s0 + Gamma0 a,       a = a0 + Ja u    (a0 = (J-dot q-dot)_xy, Ja = J_xy).

If the acceleration went back to zero after this sample the liquid would oscillate freely as
``tau(t) = exp(-xi w t) C [cos w_d t, sin w_d t]``, with the coefficient matrix (axes x cos/sin)

    C[i] = M s1_i,      M = [[1, 0], [xi w / w_d, 1 / w_d]],

which is affine in u. Two bounds of the free oscillation's largest tilt ``max_t |tau(t)|``:

* ``envelope`` (the paper's): the Frobenius norm ||C||_F (the sum of the per-axis envelopes
  squared); ``||vec C|| <= alpha`` is one 5-D cone.
* ``tight``: the exact maximum of the undamped free oscillation, the largest singular value
  sigma_max(C) = ||(a+d, c-b)||/2 + ||(a-d, b+c)||/2 with C = [[a, b], [c, d]];
  ``sigma_max <= alpha`` is two 3-D cones and one linear row with two auxiliary variables
  t1, t2: ||(a+d, c-b)|| <= 2 t1, ||(a-d, b+c)|| <= 2 t2, t1 + t2 <= alpha.

Both are exact (not approximations) as bounds of the free response for xi >= 0; sigma_max <= ||C||_F
with equality when the oscillation is planar (straight-line motion).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.core.liquid.model import LiquidModel, discretise
from slosh_cli.errors import ModelError

CONE_KINDS = ("envelope", "tight")


def coefficient_map(model: LiquidModel) -> np.ndarray:
    """M (2x2): free-oscillation (cos, sin) coefficients of one axis from its state (tau, tau')."""
    w, z, wd = model.omega_n, model.xi, model.omega_d
    return np.array([[1.0, 0.0], [z * w / wd, 1.0 / wd]])


def envelope_bound(c: np.ndarray) -> float:
    """The paper's bound ||C||_F of the free oscillation (rad)."""
    return float(np.linalg.norm(c))


def sigma_bound(c: np.ndarray) -> float:
    """The tight bound sigma_max(C) in closed form (rad)."""
    (a, b), (cc, d) = c
    return 0.5 * float(np.hypot(a + d, cc - b) + np.hypot(a - d, b + cc))


@dataclass(frozen=True)
class ConeRows:
    """Rows in clarabel's form ``A x + s = b``: the cone part of the QP.

    ``a`` has ``n_u + n_aux`` columns (joint accelerations first, then auxiliaries); ``cones`` is a
    list of ("soc", size) / ("nonneg", size) in row order.
    """

    a: np.ndarray
    b: np.ndarray
    cones: tuple[tuple[str, int], ...]
    n_aux: int


class SloshCone:
    """The anti-spill constraint of one controller: liquid model, sample time, kind and limit.

    Args:
        model: the liquid.
        dt: controller sample time (s).
        alpha: the bound the free oscillation must respect (rad), > 0.
        kind: ``envelope`` (paper) or ``tight`` (sigma_max).
    """

    def __init__(self, model: LiquidModel, dt: float, alpha: float, kind: str = "envelope") -> None:
        if kind not in CONE_KINDS:
            raise ModelError(f"cone kind must be one of {', '.join(CONE_KINDS)}, got {kind!r}")
        if not alpha > 0:
            raise ModelError(f"the cone's alpha must be > 0 rad, got {alpha}")
        self.model = model
        self.kind = kind
        self.alpha = float(alpha)
        self.disc = discretise(model, dt)
        self.m = coefficient_map(model)
        self.mg = self.m @ self.disc.gamma0   # (2,) coefficients per unit acceleration
        self.mphi = self.m @ self.disc.phi
        self.n_aux = 0 if kind == "envelope" else 2

    def bound(self, c: np.ndarray) -> float:
        return envelope_bound(c) if self.kind == "envelope" else sigma_bound(c)

    def coefficients(self, s0: np.ndarray, a: np.ndarray) -> np.ndarray:
        """C after one sample from slosh state s0 (2x2, [[tau], [tau']] x axes) with acceleration a (2,)."""
        return (self.mphi @ s0).T + np.outer(a, self.mg)

    def affine(self, s0: np.ndarray, a0: np.ndarray, ja: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """vec(C) = c0 + L u, entries ordered (C00, C01, C10, C11); L is (4, n_u)."""
        c0 = self.coefficients(s0, a0).reshape(4)
        lin = np.empty((4, ja.shape[1]))
        lin[0] = self.mg[0] * ja[0]
        lin[1] = self.mg[1] * ja[0]
        lin[2] = self.mg[0] * ja[1]
        lin[3] = self.mg[1] * ja[1]
        return c0, lin

    def rows(self, s0: np.ndarray, a0: np.ndarray, ja: np.ndarray) -> ConeRows:
        """The cone rows for the QP over x = [u, aux]."""
        c0, lin = self.affine(s0, a0, ja)
        nu = ja.shape[1]
        if self.kind == "envelope":
            a = np.zeros((5, nu))
            a[1:] = -lin
            b = np.concatenate([[self.alpha], c0])
            return ConeRows(a, b, (("soc", 5),), 0)
        # tight: v1 = (a+d, c-b), v2 = (a-d, b+c)
        p1 = np.array([[1, 0, 0, 1], [0, -1, 1, 0]], dtype=float)
        p2 = np.array([[1, 0, 0, -1], [0, 1, 1, 0]], dtype=float)
        a = np.zeros((7, nu + 2))
        b = np.zeros(7)
        a[0, nu] = -2.0
        a[1:3, :nu] = -(p1 @ lin)
        b[1:3] = p1 @ c0
        a[3, nu + 1] = -2.0
        a[4:6, :nu] = -(p2 @ lin)
        b[4:6] = p2 @ c0
        a[6, nu:] = 1.0
        b[6] = self.alpha
        return ConeRows(a, b, (("soc", 3), ("soc", 3), ("nonneg", 1)), 2)

    def fill(self, a: np.ndarray, b: np.ndarray, s0: np.ndarray, a0: np.ndarray, ja: np.ndarray) -> None:
        """Write the cone rows in place into ``a`` (rows x (n_u + n_aux)) and ``b`` (the controller's
        preallocated blocks); the same rows as :meth:`rows`, without allocating them."""
        c0 = ((self.mphi @ s0).T + np.outer(a0, self.mg)).reshape(4)
        nu = ja.shape[1]
        mg0, mg1 = self.mg
        if self.kind == "envelope":
            a[0, :nu] = 0.0
            a[1, :nu] = -mg0 * ja[0]
            a[2, :nu] = -mg1 * ja[0]
            a[3, :nu] = -mg0 * ja[1]
            a[4, :nu] = -mg1 * ja[1]
            b[0] = self.alpha
            b[1:5] = c0
            return
        # tight: v1 = (a+d, c-b) = (C00 + C11, C10 - C01), v2 = (C00 - C11, C01 + C10)
        a[:] = 0.0
        a[1, :nu] = -(mg0 * ja[0] + mg1 * ja[1])
        a[2, :nu] = -(mg0 * ja[1] - mg1 * ja[0])
        a[4, :nu] = -(mg0 * ja[0] - mg1 * ja[1])
        a[5, :nu] = -(mg1 * ja[0] + mg0 * ja[1])
        a[0, nu:] = (-2.0, 0.0)
        a[3, nu:] = (0.0, -2.0)
        a[6, nu:] = (1.0, 1.0)
        b[:] = (0.0, c0[0] + c0[3], c0[2] - c0[1], 0.0, c0[0] - c0[3], c0[1] + c0[2], self.alpha)

    def step(self, s0: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The slosh state after one ZOH sample with horizontal acceleration a (2,)."""
        return self.disc.phi @ s0 + np.outer(self.disc.gamma0, a)
