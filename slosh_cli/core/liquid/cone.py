"""The free-oscillation cone: every bound of the oscillation that follows a slosh state, in its
scalar, QP and SOCP forms (the one home of the anti-spilling constraint, paper (13)-(14)).

If the horizontal acceleration is zero from some instant on, each tilt axis oscillates freely as
``tau(t) = exp(-xi w t) C [cos w_d t, sin w_d t]`` with the coefficient matrix (axes x cos/sin)

    C[i] = M s_i,      M = [[1, 0], [xi w / w_d, 1 / w_d]],      s_i = (tau_i, tau_i'),

linear in the state. A cone *kind* is a bound of the largest tilt ``max_t |tau(t)|`` written as
conic rows on ``vec C = (C00, C01, C10, C11)`` and auxiliaries ``t``::

    P vec(C) + T t + alpha e  in  K,

(``alpha`` the limit), feasible for some ``t`` exactly when the kind's scalar bound is <= alpha.
The kinds (:class:`ConeKind`):

* ``envelope`` (the paper's; spelled ``frobenius`` in the minimum-time vocabulary): the
  Frobenius norm ||C||_F, the sum of the per-axis envelopes squared; one 5-D cone.
* ``tight``: the exact maximum of the undamped free oscillation, the largest singular value
  sigma_max(C) = ||(a+d, c-b)||/2 + ||(a-d, b+c)||/2 with C = [[a, b], [c, d]]: one linear row
  t1 + t2 <= alpha and two 3-D cones ||(a+d, c-b)|| <= 2 t1, ||(a-d, b+c)|| <= 2 t2.

Both bound the free response for xi >= 0 (the decay only helps); sigma_max <= ||C||_F with
equality when the oscillation is planar (straight-line motion). The same rows serve

* the reactive QP (:class:`SloshCone`): C after one zero-order-hold sample is affine in the joint
  accelerations u, ``s1 = Phi s0 + Gamma0 (a0 + Ja u)`` (``a0 = (J-dot q-dot)_xy``, ``Ja = J_xy``);
* the minimum-time SOCP (:func:`socp_rows`): C is linear in the SOCP's state variables.

A *lower bound* of the time (``slosh bound``) needs the opposite: a condition every certified
motion meets, not one that implies the limit. For xi > 0 the kinds are stricter than the
condition itself (the decay helps), so the bound's arrival uses :func:`damped_rows` instead: the
damped free response at :data:`DAMPED_POINTS` instants of its first damped period, where its
largest tilt lies (``tau(t + T_d) = exp(-xi w T_d) tau(t)``), each a 3-D cone; necessary for
``max_t |tau(t)| <= alpha``; a state the rows admit swings to at most :func:`damped_excess`
times alpha (1.002 at xi = 0.008, 1.08 at xi = 0.6).

Adding a kind: a member of :class:`ConeKind`, its rows and bound in ``_FORMS``, its spellings in
``_SPELLINGS``/``CONE_KINDS``/``MIN_TIME_KINDS``, and the CLI choice lists.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

import numpy as np
import scipy.sparse as sp

from slosh_cli.core.conic import Block, ConeSpec
from slosh_cli.core.liquid.model import LiquidModel, discretise
from slosh_cli.errors import ModelError


class ConeKind(Enum):
    """A bound of the free oscillation's largest tilt (see the module docstring)."""

    ENVELOPE = "envelope"
    TIGHT = "tight"

    @property
    def n_aux(self) -> int:
        """Auxiliary variables of one cone of this kind."""
        return _FORMS[self].t.shape[1]

    @property
    def n_rows(self) -> int:
        return _FORMS[self].p.shape[0]

    @property
    def cones(self) -> ConeSpec:
        return _FORMS[self].cones

    def bound(self, c: np.ndarray):
        """The scalar bound (rad) of coefficients ``c`` (..., 2, 2): a float for one matrix."""
        return _FORMS[self].bound(np.asarray(c, dtype=float))

    def aux(self, c: np.ndarray) -> np.ndarray:
        """The auxiliaries (..., n_aux) with which the rows hold with alpha = the bound."""
        return _FORMS[self].aux(np.asarray(c, dtype=float))

    def slack(self, c: np.ndarray, t: np.ndarray, alpha: float) -> np.ndarray:
        """The rows' slack ``P vec(c) + T t + alpha e`` for one coefficient matrix (2, 2)."""
        f = _FORMS[self]
        vec_c = np.asarray(c, dtype=float).reshape(4)
        return f.p @ vec_c + f.t @ np.asarray(t, dtype=float) + alpha * f.e


CONE_KINDS = ("envelope", "tight")
"""Spellings of the reactive planner (``slosh plan --cone``, ControllerConfig, PlanOptions)."""
MIN_TIME_KINDS = ("tight", "frobenius")
"""Spellings of the minimum-time SOCP (``slosh bound --terminal``, ``min_time_segment``)."""
_SPELLINGS = {"envelope": ConeKind.ENVELOPE, "frobenius": ConeKind.ENVELOPE,
              "tight": ConeKind.TIGHT}


def cone_kind(name: str | ConeKind, allowed: tuple[str, ...] = CONE_KINDS,
              what: str = "cone kind") -> ConeKind:
    """The kind a spelling names; ModelError if ``name`` is not one of ``allowed``."""
    if isinstance(name, ConeKind):
        return name
    if name not in allowed:
        raise ModelError(f"{what} must be one of {', '.join(allowed)}, got {name!r}")
    return _SPELLINGS[name]


# -- the free-oscillation coefficients -------------------------------------------------------------
def coefficient_map(model: LiquidModel) -> np.ndarray:
    """M (2x2): free-oscillation (cos, sin) coefficients of one axis from its state (tau, tau')."""
    w, z, wd = model.omega_n, model.xi, model.omega_d
    return np.array([[1.0, 0.0], [z * w / wd, 1.0 / wd]])


def free_response_coefficients(model: LiquidModel, tau: np.ndarray,
                               tau_dot: np.ndarray) -> np.ndarray:
    """Coefficients of the free oscillation from a state, input zero from then on.

    ``tau(t) = exp(-xi w t) (C[..., 0] cos(w_d t) + C[..., 1] sin(w_d t))``.

    Args:
        tau, tau_dot: tilt and its rate, shape (..., k) (k axes).

    Returns:
        C, shape (..., k, 2): rows = axes, columns = (cos, sin) coefficients.
    """
    s = np.stack([np.asarray(tau, dtype=float), np.asarray(tau_dot, dtype=float)], axis=-1)
    return s @ coefficient_map(model).T


def state_coefficients(model: LiquidModel, s: np.ndarray) -> np.ndarray:
    """C (..., 2, 2) of slosh states ``s`` (..., 2, 2) = [[tau_x, tau_y], [tau_x', tau_y']]."""
    s = np.asarray(s, dtype=float)
    return free_response_coefficients(model, s[..., 0, :], s[..., 1, :])


# -- the kinds' rows and bounds ------------------------------------------------------------------
def envelope_bound(c: np.ndarray):
    """The paper's bound ||C||_F of the free oscillation (rad); C (..., 2, 2)."""
    c = np.asarray(c, dtype=float)
    return np.sqrt(np.sum(c * c, axis=(-2, -1)))


def _sigma_vectors(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a, b, cc, d = c[..., 0, 0], c[..., 0, 1], c[..., 1, 0], c[..., 1, 1]
    return np.hypot(a + d, cc - b), np.hypot(a - d, b + cc)


def sigma_bound(c: np.ndarray):
    """The tight bound sigma_max(C) in closed form (rad); C (..., 2, 2)."""
    n1, n2 = _sigma_vectors(np.asarray(c, dtype=float))
    return 0.5 * (n1 + n2)


@dataclass(frozen=True)
class _Form:
    """One kind's rows ``P vec(C) + T t + alpha e in cones`` and its scalar bound."""

    p: np.ndarray
    t: np.ndarray
    e: np.ndarray
    cones: ConeSpec
    bound: Callable[[np.ndarray], np.ndarray]
    aux: Callable[[np.ndarray], np.ndarray]


def _envelope_form() -> _Form:
    p = np.vstack([np.zeros((1, 4)), np.eye(4)])            # (alpha, vec C)
    e = np.array([1.0, 0, 0, 0, 0])
    return _Form(p, np.zeros((5, 0)), e, (("soc", 5),), envelope_bound,
                 lambda c: np.zeros(c.shape[:-2] + (0,)))


def _tight_form() -> _Form:
    p = np.zeros((7, 4))
    t = np.zeros((7, 2))
    t[0] = (-1.0, -1.0)                                    # alpha - t1 - t2 >= 0
    t[1, 0] = 2.0                                          # (2 t1, a + d, c - b)
    p[2] = (1, 0, 0, 1)
    p[3] = (0, -1, 1, 0)
    t[4, 1] = 2.0                                          # (2 t2, a - d, b + c)
    p[5] = (1, 0, 0, -1)
    p[6] = (0, 1, 1, 0)
    e = np.zeros(7)
    e[0] = 1.0
    return _Form(p, t, e, (("nonneg", 1), ("soc", 3), ("soc", 3)), sigma_bound,
                 lambda c: 0.5 * np.stack(_sigma_vectors(c), axis=-1))


_FORMS = {ConeKind.ENVELOPE: _envelope_form(), ConeKind.TIGHT: _tight_form()}


# -- the QP form: affine in the joint accelerations ----------------------------------------------
class SloshCone:
    """The anti-spill constraint of one controller: liquid model, sample time, kind and limit.

    Args:
        model: the liquid.
        dt: controller sample time (s).
        alpha: the bound the free oscillation must respect (rad), > 0.
        kind: ``envelope`` (paper) or ``tight`` (sigma_max), or a :class:`ConeKind`.
    """

    def __init__(self, model: LiquidModel, dt: float, alpha: float,
                 kind: str | ConeKind = "envelope") -> None:
        self.kind = cone_kind(kind)
        if not alpha > 0:
            raise ModelError(f"the cone's alpha must be > 0 rad, got {alpha}")
        self.model = model
        self.alpha = float(alpha)
        self.disc = discretise(model, dt)
        self.m = coefficient_map(model)
        self.mg = self.m @ self.disc.gamma0   # (2,) coefficients per unit acceleration
        self.mphi = self.m @ self.disc.phi
        f = _FORMS[self.kind]
        # vec C = c0 + kron(I2, mg) Ja u: the rows' matrix on u is -(P kron(I2, mg)) Ja
        self._p = f.p
        self._pg = -(f.p @ np.kron(np.eye(2), self.mg[:, None]))
        self._pg0, self._pg1 = self._pg[:, :1].copy(), self._pg[:, 1:].copy()
        self._neg_t = -f.t
        self._b0 = self.alpha * f.e
        self.n_aux = f.t.shape[1]

    def bound(self, c: np.ndarray) -> float:
        return float(self.kind.bound(c))

    def coefficients(self, s0: np.ndarray, a: np.ndarray) -> np.ndarray:
        """C after one sample from slosh state s0 (2x2, [[tau], [tau']] x axes) with acceleration a (2,)."""
        return (self.mphi @ s0).T + np.outer(a, self.mg)

    def rows(self, s0: np.ndarray, a0: np.ndarray, ja: np.ndarray) -> Block:
        """The cone rows for the QP over x = [u, aux] (``ja`` is (2, n_u))."""
        c0 = self.coefficients(s0, a0).reshape(4)
        # (pg @ ja) written as its two products per entry: no fused multiply-add, so the rows do
        # not depend on the BLAS build
        a = self._pg0 * ja[0] + self._pg1 * ja[1]
        if self.n_aux:
            a = np.hstack([a, self._neg_t])
        return Block(a, self._p @ c0 + self._b0, self.kind.cones)

    def pattern(self, nu: int) -> np.ndarray:
        """Where :meth:`rows` may be nonzero (bool, rows x (n_u + n_aux)), whatever the state."""
        dense_u = np.any(self._pg != 0, axis=1)
        return np.hstack([np.repeat(dense_u[:, None], nu, axis=1), self._neg_t != 0])

    def step(self, s0: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The slosh state after one ZOH sample with horizontal acceleration a (2,)."""
        return self.disc.phi @ s0 + np.outer(self.disc.gamma0, a)


# -- the SOCP form: linear in the state variables ------------------------------------------------
def socp_rows(kind: ConeKind, model: LiquidModel, alpha: float, state_cols: np.ndarray,
              aux_cols: np.ndarray, n_cols: int) -> Block:
    """K cones of one kind on the free oscillation of K slosh states that are SOCP variables.

    Args:
        kind: the bound.
        model: the liquid whose free oscillation is bounded.
        alpha: the limit, rad.
        state_cols: (K, 4) column indices of each state (tau_x, tau_x', tau_y, tau_y').
        aux_cols: (K, n_aux) column indices of each cone's auxiliaries.
        n_cols: number of SOCP variables.

    Returns:
        A block of ``K * kind.n_rows`` rows with a sparse matrix (cones in the order of K).
    """
    f = _FORMS[kind]
    state_cols = np.asarray(state_cols, dtype=int).reshape(-1, 4)
    aux_cols = np.asarray(aux_cols, dtype=int).reshape(state_cols.shape[0], f.t.shape[1])
    k, m = state_cols.shape[0], f.p.shape[0]
    # vec C = kron(I2, M) s: the rows' matrix on a state is -(P kron(I2, M)), on t it is -T
    tmpl = np.hstack([-(f.p @ np.kron(np.eye(2), coefficient_map(model))), -f.t])
    r, c = np.nonzero(tmpl)
    cols = np.hstack([state_cols, aux_cols])[:, c]           # (K, nnz)
    rows = r[None, :] + m * np.arange(k)[:, None]
    a = sp.csc_matrix((np.tile(tmpl[r, c], k), (rows.ravel(), cols.ravel())), shape=(k * m, n_cols))
    return Block(a, np.tile(alpha * f.e, k), f.cones * k)


# -- the damped free response at instants: the lower bound's arrival ---------------------------
DAMPED_POINTS = 64
"""Instants of the first damped period at which :func:`damped_rows` bounds the free response."""


def damped_gains(model: LiquidModel, points: int = DAMPED_POINTS) -> np.ndarray:
    """G (points, 2): the free response's tilt of one axis at ``t_j = j T_d / points`` from its
    state (tau, tau'), ``tau(t_j) = G[j] @ (tau, tau')`` (the module docstring's C, evaluated)."""
    t = np.arange(points) * (2 * np.pi / model.omega_d) / points
    wave = np.stack([np.cos(model.omega_d * t), np.sin(model.omega_d * t)], axis=1)
    return (np.exp(-model.xi * model.omega_n * t)[:, None] * wave) @ coefficient_map(model)


def damped_excess(model: LiquidModel, points: int = DAMPED_POINTS) -> float:
    """How far above alpha the free response of a state :func:`damped_rows` admits can swing:
    between two instants ``Delta = T_d / points`` apart the direction u(w_d t) is a combination
    a u_j + b u_(j+1), a, b >= 0, a + b <= 1 / cos(pi / points) (the chord), and the decay
    factor changes by at most exp(xi w Delta)."""
    step = 2 * np.pi * model.xi * model.omega_n / (model.omega_d * points)
    return float(np.exp(step) / np.cos(np.pi / points))


def damped_peak(model: LiquidModel, s: np.ndarray, points: int = DAMPED_POINTS) -> float:
    """The largest tilt of the free response from state ``s`` (2, 2) = [[tau_x, tau_y],
    [tau_x', tau_y']] at the instants of :func:`damped_gains` (rad): what :func:`damped_rows`
    bound; with more points, the maximum itself."""
    return float(np.max(np.linalg.norm(damped_gains(model, points) @ np.asarray(s, float), axis=1)))


def damped_rows(model: LiquidModel, alpha: float, state_cols: np.ndarray, n_cols: int,
                points: int = DAMPED_POINTS) -> Block:
    """``|tau(t_j)| <= alpha`` for the free response of K slosh states that are SOCP variables
    (``state_cols`` (K, 4): tau_x, tau_x', tau_y, tau_y'), one 3-D cone (alpha, tau_x, tau_y)
    per state and instant; no auxiliaries."""
    g = damped_gains(model, points)
    state_cols = np.asarray(state_cols, dtype=int).reshape(-1, 4)
    rows, cols, vals = [], [], []
    for k, sc in enumerate(state_cols):
        base = 3 * points * k + 3 * np.arange(points)
        for axis, (c_tau, c_rate) in enumerate(((sc[0], sc[1]), (sc[2], sc[3]))):
            for col, gain in ((c_tau, g[:, 0]), (c_rate, g[:, 1])):
                rows.append(base + 1 + axis)
                cols.append(np.full(points, col))
                vals.append(-gain)          # A x + s = b: the slack is tau(t_j) itself
    n_rows = 3 * points * state_cols.shape[0]
    a = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(n_rows, n_cols))
    b = np.zeros(n_rows)
    b[0::3] = alpha
    return Block(a, b, (("soc", 3),) * (points * state_cols.shape[0]))
