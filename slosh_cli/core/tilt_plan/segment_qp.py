"""One stop-to-stop segment of the tilt-compensated plan as a quadratic programme (linear
constraints), and its minimum number of samples.

Per horizontal axis the state is the container frame origin (the pendulum's pivot) ``p, v, a``
driven by its jerk, the liquid's linear pendulum ``s`` (tangent of the surface normal's angle
to the vertical, ``s'' + 2 xi w s' + w^2 s = w^2 a / g``: the linearisation in
``slosh_cli.core.liquid.nonlinear``, whose quasi-static solution ``s = a / g`` is exactly the
tangent of the pendulum direction ``g e_z + a`` for a horizontal ``a``) and the container
axis ``c`` (the tangent of its tilt, ``z_c ~ (c_x, c_y, 1)``) with ``c', c''`` driven by
``c'''``; the vertical axis has ``p, v, a`` only. Every input is constant over a sample, so the
discrete dynamics are exact (matrix exponential). At the samples:

* the task limits on ``v, a, j`` per axis, the container's tilt ``|c| <= tan(tilt_max)`` and
  the angle between the liquid and the container ``|s - c| <= tan(alpha)`` (inscribed
  polygons of the discs; ``|s - c|`` bounds ``alpha_rel`` from above, the arctangent being
  1-Lipschitz), the container's angular rate ``|c'| <= w_v`` and acceleration ``|c''| <= w_a``
  per axis (stand-ins for the wrist's joint limits, adjusted by the planner);
* pass-through points: the pivot within ``pass_radius`` (a box of half-width pass_radius / sqrt 3,
  inside that ball: one of half-width pass_radius passed a corner 7.07 mm off) at a fixed share
  of the time
  (:func:`slosh_cli.core.min_time.passage.passage_fractions`);
* at the end: the pivot at rest on the stop, the container upright at rest, and the liquid's
  free oscillation at most ``alpha`` (``|s_i|, |s_i'| / w <= tan(alpha) / 2`` per axis).

This is the idea of Muchacho et al., IROS 2022 (the pivot and the pendulum in one QP) with the
container axis a separate, rate-limited state, so that both the upright plan (``c = 0``) and
full compensation (``c = s``) are feasible points of the same problem. The minimum time is
found by bisection on the number of samples; among the feasible motions of that length the QP
takes the one with the least sum of squared inputs (:func:`_smooth_cost`; clarabel). That
optimum is unique: an LP's (the least L1 variation of ``c''``, as before) was a face, and which
vertex HiGHS returned moved with the rounding of its input, so the planner's rounds, which
test the joints on that vertex, gave other plans for the same problem (straight at 10 deg:
0.984 or 1.024 s depending on the pendulum's arithmetic); the QP gives the same plan to the
printed digit either way, and solves in a fraction of the LP's time (a tilt plan in 3-8 s
instead of 10-80 s on the straight and diagonal benchmark paths).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.linalg import expm

from slosh_cli.core.liquid.model import G, LiquidModel

N_POLY = 16
"""Sides of the inscribed polygons that stand for the discs (|.| <= r cos(pi / 16), 2 % inside)."""


@dataclass(frozen=True)
class SegmentLimits:
    """Limits of one segment's LP (SI; angles as tangents where said).

    Attributes:
        velocity, acceleration, jerk: pivot limits per axis (3,).
        tan_tilt: largest ``|c|``; tan_alpha: largest ``|s - c|``.
        rate, rate_acc, rate_jerk: per axis bounds on ``c', c'', c'''`` (1/s, 1/s^2, 1/s^3).
        pass_radius: m, for pass-through points.
    """

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    tan_tilt: float
    tan_alpha: float
    rate: float
    rate_acc: float
    rate_jerk: float
    pass_radius: float = 0.005


@dataclass(frozen=True)
class SegmentSolution:
    """Samples 0..N of one segment (SI): pivot ``p, v, a`` (N+1, 3), jerk (N, 3); liquid
    ``s, sd`` (N+1, 2); container ``c, cd, cdd`` (N+1, 2)."""

    h: float
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    jerk: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    c: np.ndarray
    cd: np.ndarray
    cdd: np.ndarray

    @property
    def n(self) -> int:
        return int(self.jerk.shape[0])


# variable layout per sample: horizontal axis i in (0, 1) -> 8 states, then z 3 states
_H = ("p", "v", "a", "s", "sd", "c", "cd", "cdd")
NX = 2 * len(_H) + 3
NU = 5  # jerk x, y, z; c''' x, y


def _ix(axis: int, name: str) -> int:
    if axis == 2:
        return 16 + ("p", "v", "a").index(name)
    return axis * 8 + _H.index(name)


def _discrete(liquid: LiquidModel, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact one-sample maps x+ = Ad x + Bd u of the whole state (inputs held)."""
    w, xi = liquid.omega_n, liquid.xi
    a_c = np.zeros((NX, NX))
    b_c = np.zeros((NX, NU))
    for i in range(3):
        a_c[_ix(i, "p"), _ix(i, "v")] = 1.0
        a_c[_ix(i, "v"), _ix(i, "a")] = 1.0
        b_c[_ix(i, "a"), i] = 1.0
    for i in range(2):
        a_c[_ix(i, "s"), _ix(i, "sd")] = 1.0
        a_c[_ix(i, "sd"), _ix(i, "s")] = -w * w
        a_c[_ix(i, "sd"), _ix(i, "sd")] = -2.0 * xi * w
        a_c[_ix(i, "sd"), _ix(i, "a")] = w * w / G
        a_c[_ix(i, "c"), _ix(i, "cd")] = 1.0
        a_c[_ix(i, "cd"), _ix(i, "cdd")] = 1.0
        b_c[_ix(i, "cdd"), 3 + i] = 1.0
    m = np.zeros((NX + NU, NX + NU))
    m[:NX, :NX], m[:NX, NX:] = a_c, b_c
    e = expm(m * h)
    return e[:NX, :NX], e[:NX, NX:]


def _polygon_rows(n_vars: int, cols_a: tuple[int, int], cols_b: tuple[int, int] | None,
                  radius: float, samples: range, stride: int) -> tuple[sp.csr_matrix, np.ndarray]:
    """Rows ``u . d_k <= radius cos(pi/M)`` for the unit directions d_k, with u = x_a - x_b."""
    ang = np.arange(N_POLY) * 2 * np.pi / N_POLY
    rows, cols, vals = [], [], []
    r = 0
    for k in samples:
        for th in ang:
            for col, sign in ((cols_a, 1.0), (cols_b, -1.0)):
                if col is None:
                    continue
                rows += [r, r]
                cols += [k * stride + col[0], k * stride + col[1]]
                vals += [sign * np.cos(th), sign * np.sin(th)]
            r += 1
    mat = sp.csr_matrix((vals, (rows, cols)), shape=(r, n_vars))
    return mat, np.full(r, radius * np.cos(np.pi / N_POLY))


def _smooth_cost(n_vars: int, n: int, stride: int, lim: SegmentLimits) -> sp.csc_matrix:
    """The cost: the sum of squares of the inputs (the container's third derivative and the
    pivot's jerk, each over its limit; the pivot's 100x lighter), strictly convex in the
    inputs, which fix every state: the optimum of a length is unique, so that a tiny change of
    the problem moves it a little instead of to another vertex of an LP's optimal face."""
    w = np.zeros(n_vars)
    for k in range(n):
        for i in range(3):
            w[k * stride + NX + i] = 1e-2 / (n * float(lim.jerk[i]) ** 2)
        for i in range(2):
            w[k * stride + NX + 3 + i] = 1.0 / (n * lim.rate_jerk ** 2)
    return sp.diags(w, format="csc")


def _solve_qp(p: sp.csc_matrix, a_eq: sp.csr_matrix, a_ub: sp.csr_matrix, b_ub: np.ndarray,
              lo: np.ndarray, hi: np.ndarray) -> np.ndarray | None:
    """``min x'Px/2`` subject to ``a_eq x = 0``, ``a_ub x <= b_ub``, ``lo <= x <= hi``
    (clarabel), or None if no solution was found."""
    import clarabel

    from slosh_cli.core.conic import quiet_settings, solved

    nv = p.shape[0]
    eye = sp.identity(nv, format="csr")
    fixed = np.isfinite(lo) & np.isfinite(hi) & (lo == hi)
    up = np.isfinite(hi) & ~fixed
    down = np.isfinite(lo) & ~fixed
    a = sp.vstack([a_eq, eye[fixed], a_ub, eye[up], -eye[down]], format="csc")
    b = np.concatenate([np.zeros(a_eq.shape[0]), lo[fixed], b_ub, hi[up], -lo[down]])
    cones = [clarabel.ZeroConeT(a_eq.shape[0] + int(fixed.sum())),
             clarabel.NonnegativeConeT(a_ub.shape[0] + int(up.sum()) + int(down.sum()))]
    sol = clarabel.DefaultSolver(sp.triu(p, format="csc"), np.zeros(nv), a, b, cones,
                                 quiet_settings(max_iter=200)).solve()
    if solved(sol.status):
        return np.asarray(sol.x)
    # infeasible, or a numerical failure: either way this length is not taken and the search
    # looks at longer ones (a plan found is checked by the planner and certified by verify)
    return None


def solve_segment(liquid: LiquidModel, p0: np.ndarray, p1: np.ndarray, liquid0: np.ndarray,
                  lim: SegmentLimits, n: int, h: float,
                  vias: list[tuple[int, np.ndarray]] = ()) -> SegmentSolution | None:
    """The QP of ``n`` samples of ``h`` s from ``p0`` to ``p1`` (m), the liquid starting at
    ``liquid0 = (s_x, s_y, sd_x, sd_y)``; ``vias``: (sample, point) pass-through constraints.
    None if infeasible."""
    ad, bd = _discrete(liquid, h)
    stride = NX + NU
    nv = (n + 1) * stride
    lo = np.full(nv, -np.inf)
    hi = np.full(nv, np.inf)

    def bound(k: int, col: int, lo_v: float, hi_v: float) -> None:
        lo[k * stride + col] = max(lo[k * stride + col], lo_v)
        hi[k * stride + col] = min(hi[k * stride + col], hi_v)

    for k in range(n + 1):
        for i in range(3):
            bound(k, _ix(i, "v"), -lim.velocity[i], lim.velocity[i])
            bound(k, _ix(i, "a"), -lim.acceleration[i], lim.acceleration[i])
            bound(k, NX + i, -lim.jerk[i], lim.jerk[i])
        for i in range(2):
            bound(k, _ix(i, "cd"), -lim.rate, lim.rate)
            bound(k, _ix(i, "cdd"), -lim.rate_acc, lim.rate_acc)
            bound(k, NX + 3 + i, -lim.rate_jerk, lim.rate_jerk)
    start = np.zeros(NX)
    for i in range(3):
        start[_ix(i, "p")] = p0[i]
    for i in range(2):
        start[_ix(i, "s")], start[_ix(i, "sd")] = liquid0[i], liquid0[2 + i]
    for j in range(NX):
        bound(0, j, start[j], start[j])
    for i in range(3):
        for name, val in (("p", p1[i]), ("v", 0.0), ("a", 0.0)):
            bound(n, _ix(i, name), val, val)
    r_end = lim.tan_alpha / 2.0
    for i in range(2):
        for name in ("c", "cd", "cdd"):
            bound(n, _ix(i, name), 0.0, 0.0)
        bound(n, _ix(i, "s"), -r_end, r_end)
        w = liquid.omega_n
        bound(n, _ix(i, "sd"), -r_end * w, r_end * w)
    half = lim.pass_radius / np.sqrt(3.0)   # the box inscribed in the ball of pass_radius
    for k, point in vias:
        for i in range(3):
            bound(k, _ix(i, "p"), point[i] - half, point[i] + half)
    # dynamics: x_{k+1} - Ad x_k - Bd u_k = 0
    blk = sp.hstack([sp.csr_matrix(-ad), sp.csr_matrix(-bd)])
    eye = sp.hstack([sp.identity(NX), sp.csr_matrix((NX, NU))])
    a_eq = (sp.kron(sp.eye(n, n + 1), blk) + sp.kron(sp.eye(n, n + 1, k=1), eye)).tocsr()
    cs = (_ix(0, "s"), _ix(1, "s"))
    cc = (_ix(0, "c"), _ix(1, "c"))
    tilt_a, tilt_b = _polygon_rows(nv, cc, None, lim.tan_tilt, range(1, n), stride)
    rel_a, rel_b = _polygon_rows(nv, cs, cc, lim.tan_alpha, range(1, n + 1), stride)
    x = _solve_qp(_smooth_cost(nv, n, stride, lim), a_eq, sp.vstack([tilt_a, rel_a], format="csr"),
                  np.concatenate([tilt_b, rel_b]), lo, hi)
    if x is None:
        return None
    x = x.reshape(n + 1, stride)

    def col(name: str, axes: range) -> np.ndarray:
        return np.stack([x[:, _ix(i, name)] for i in axes], axis=1)

    return SegmentSolution(h=h, p=col("p", range(3)), v=col("v", range(3)), a=col("a", range(3)),
                           jerk=x[:-1, NX:NX + 3], s=col("s", range(2)), sd=col("sd", range(2)),
                           c=col("c", range(2)), cd=col("cd", range(2)), cdd=col("cdd", range(2)))


def min_samples(solve, n_lo: int, n_max: int) -> tuple[int, SegmentSolution]:
    """The fewest samples ``n >= n_lo`` for which ``solve(n)`` is feasible (doubling, then
    bisection; feasibility is taken as monotone in ``n``, as it is for a rest-to-rest problem
    that may wait at its end). Raises ValueError if none up to ``n_max``."""
    n_lo = max(n_lo, 2)
    n, best = n_lo, None
    while n <= n_max:
        best = solve(n)
        if best is not None:
            break
        n_lo = n + 1
        n = min(n_max, int(np.ceil(n * 1.25))) if n < n_max else n_max + 1
    if best is None:
        raise ValueError(f"no feasible motion within {n_max} samples")
    hi_n = n
    while n_lo < hi_n:
        mid = (n_lo + hi_n) // 2
        sol = solve(mid)
        if sol is None:
            n_lo = mid + 1
        else:
            hi_n, best = mid, sol
    return hi_n, best
