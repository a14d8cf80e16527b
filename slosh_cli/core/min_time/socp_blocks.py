"""The constraint families of the minimum-time SOCP, each one :class:`slosh_cli.core.conic.Block`
over the variables of a :class:`slosh_cli.core.min_time.socp.Layout` (see
:mod:`slosh_cli.core.min_time.segment` for the formulation). The free-oscillation cones come from
:func:`slosh_cli.core.liquid.cone.socp_rows`.

Rows are in clarabel's form ``A x + s = b``: an equality ``x_c = v`` is the row ``(e_c, v)`` in a
zero cone, a bound ``x_c <= v`` the row ``(e_c, v)`` in a nonnegative cone, and a second-order
cone ``||y|| <= lim`` the rows ``(0, lim)`` then ``(-dy/dx, y(0))``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from slosh_cli.core.conic import Block


def _block(rows, cols, vals, b, cones, nvar: int) -> Block:
    """A block from its entries (row, column, value), flattened in the order given."""
    rows, cols = np.ravel(rows), np.ravel(cols)
    vals = np.broadcast_to(np.asarray(vals, dtype=float), np.shape(rows)).ravel() \
        if np.ndim(vals) == 0 else np.ravel(vals)
    b = np.asarray(b, dtype=float).ravel()
    a = sp.csc_matrix((vals, (rows, cols)), shape=(b.shape[0], nvar))
    return Block(a, b, tuple(cones))


def _fixed(cols, values, nvar: int) -> Block:
    """Equalities ``x[cols] = values``."""
    cols = np.asarray(cols, dtype=int).ravel()
    return _block(np.arange(cols.size), cols, 1.0, values, (("zero", cols.size),), nvar)


def boundary(lay, p0: np.ndarray, p1: np.ndarray) -> Block:
    """Rest at the start and at arrival: per axis v_0 = 0, p_0 = p0, v_n = 0, p_n = p1."""
    n, i = lay.n, np.arange(3)
    cols = np.stack([lay.v(0, i), lay.p(0, i), lay.v(n, i), lay.p(n, i)], axis=1)
    vals = np.stack([np.zeros(3), p0, np.zeros(3), p1], axis=1)
    return _fixed(cols, vals, lay.nvar)


def via(lay, ks: list[int], points: np.ndarray) -> Block:
    """Pass-through points: p_k = w at the sample assigned to each."""
    i = np.arange(3)
    cols = np.array([lay.p(k, i) for k in ks], dtype=int).reshape(-1)
    return _fixed(cols, np.asarray(points).reshape(-1)[:cols.size], lay.nvar)


def initial_slosh(lay, s0: list[np.ndarray]) -> Block:
    """The given initial slosh states (2, 2) [[tau_x, tau_y], [tau_x', tau_y']], one per slosh
    block (a robust plan's liquids each start from their own)."""
    cols = [lay.s(b, 0, 2 * ax + m) for b in range(len(lay.slosh)) for ax in range(2)
            for m in range(2)]
    vals = [s0[b][m, ax] for b in range(len(lay.slosh)) for ax in range(2) for m in range(2)]
    return _fixed(cols, vals, lay.nvar)


def vertical_motion(lay, az: np.ndarray) -> Block:
    """The vertical acceleration fixed to a profile planned beforehand (keeps the SOCP convex)."""
    return _fixed(lay.a(np.arange(lay.n), 2), az, lay.nvar)


def kinematics(lay, dt: float) -> Block:
    """ZOH integration per sample and axis: v_(k+1) = v_k + dt a_k, p_(k+1) = p_k + dt v_k +
    dt^2/2 a_k (rows in the order k, axis, (v, p))."""
    k, i = [g.ravel() for g in np.meshgrid(np.arange(lay.n), np.arange(3), indexing="ij")]
    rv = 2 * (3 * k + i)
    rows = np.concatenate([rv, rv, rv, rv + 1, rv + 1, rv + 1, rv + 1])
    cols = np.concatenate([lay.v(k + 1, i), lay.v(k, i), lay.a(k, i),
                           lay.p(k + 1, i), lay.p(k, i), lay.v(k, i), lay.a(k, i)])
    m = k.size
    vals = np.repeat([1.0, -1.0, -dt, 1.0, -1.0, -dt, -0.5 * dt * dt], m)
    return _block(rows, cols, vals, np.zeros(2 * m), (("zero", 2 * m),), lay.nvar)


def slosh_dynamics(lay, block: int, discs: list) -> Block:
    """Exact ZOH slosh dynamics of one model: s_(k+1) = Phi_k s_k + Gamma0_k a_k per axis, with
    the discretisation of each sample (rows in the order k, axis, state component m)."""
    phi = np.array([d.phi for d in discs])                      # (k, m, j)
    gam = np.array([d.gamma0 for d in discs])                   # (k, m)
    k, ax, m = (g.ravel() for g in np.meshgrid(np.arange(lay.n), np.arange(2), np.arange(2),
                                                indexing="ij"))
    r = 4 * k + 2 * ax + m
    s0 = lay.s(block, k, 2 * ax)
    rows = np.concatenate([r] * 4)
    cols = np.concatenate([lay.s(block, k + 1, 2 * ax + m), s0, s0 + 1, lay.a(k, ax)])
    vals = np.concatenate([np.ones(r.size), -phi[k, m, 0], -phi[k, m, 1], -gam[k, m]])
    return _block(rows, cols, vals, np.zeros(r.size), (("zero", r.size),), lay.nvar)


def dynamics(lay, dt: float, discs: list[list]) -> Block:
    """All dynamics equalities, sample by sample: the kinematics of sample k, then the slosh
    dynamics of sample k of each model (``discs[b][k]``)."""
    parts = [kinematics(lay, dt)] + [slosh_dynamics(lay, b, d) for b, d in enumerate(discs)]
    # row r of part j belongs to sample r // rows_per_sample[j]; order by sample, then part
    per = [6] + [4] * len(discs)
    key = np.concatenate([np.arange(p.b.size) // m * len(per) + j
                          for j, (p, m) in enumerate(zip(parts, per))])
    order = np.argsort(key, kind="stable")
    a = sp.vstack([p.a for p in parts], format="csr")[order]
    b = np.concatenate([p.b for p in parts])[order]
    return Block(a.tocsc(), b, (("zero", b.size),))


def box_limits(lay, v_max: np.ndarray, a_max: np.ndarray) -> Block:
    """Per-axis limits |a_k| <= a_max (k < n) and |v_k| <= v_max (0 < k < n), the paper's box."""
    out_rows, out_cols, out_vals, b = [], [], [], []
    r = 0
    for col, lim, ks in ((lay.a, a_max, np.arange(lay.n)), (lay.v, v_max, np.arange(1, lay.n))):
        k, i = [g.ravel() for g in np.meshgrid(ks, np.arange(3), indexing="ij")]
        rr = r + 2 * np.arange(k.size)
        out_rows += [rr, rr + 1]
        out_cols += [col(k, i), col(k, i)]
        out_vals += [np.ones(k.size), -np.ones(k.size)]
        b.append(np.repeat(lim[i], 2))
        r += 2 * k.size
    rows, cols, vals = (np.concatenate(x) for x in (out_rows, out_cols, out_vals))
    return _block(rows, cols, vals, np.concatenate(b), (("nonneg", r),), lay.nvar)


def jerk_limits(lay, j_max: np.ndarray, dt: float) -> Block:
    """|a_k - a_(k-1)| <= j_max dt for k = 0..n, the acceleration zero before and after."""
    n = lay.n
    k, i = [g.ravel() for g in np.meshgrid(np.arange(n + 1), np.arange(3), indexing="ij")]
    r = 2 * np.arange(k.size)
    now, before = k < n, k > 0
    rows = np.concatenate([r[now], r[before], r[now] + 1, r[before] + 1])
    cols = np.concatenate([lay.a(k[now], i[now]), lay.a(k[before] - 1, i[before])] * 2)
    vals = np.concatenate([np.ones(now.sum()), -np.ones(before.sum()),
                           -np.ones(now.sum()), np.ones(before.sum())])
    b = np.repeat(j_max[i] * dt, 2)
    return _block(rows, cols, vals, b, (("nonneg", 2 * k.size),), lay.nvar)


def norm_limits(lay, v_max: float, a_max: float) -> Block:
    """|a_k| <= a_max (k < n) and |v_k| <= v_max (0 < k < n) on the norm: one 4-D cone each."""
    cols = np.concatenate([lay.a(np.arange(lay.n)[:, None], np.arange(3)),
                           lay.v(np.arange(1, lay.n)[:, None], np.arange(3))])
    lims = np.concatenate([np.full(lay.n, a_max), np.full(lay.n - 1, v_max)])
    rows = 4 * np.arange(cols.shape[0])[:, None] + np.arange(1, 4)
    b = np.zeros((cols.shape[0], 4))
    b[:, 0] = lims
    return _block(rows, cols, -1.0, b, (("soc", 4),) * cols.shape[0], lay.nvar)


def tilt_cones(lay, block: int, lim: float, inner: list[list]) -> Block:
    """|tau| <= lim at the samples k = 1..n (the initial state is given, not constrained) and at
    the instants inside each sample whose discretisations ``inner[k]`` lists."""
    n = lay.n
    k = np.arange(1, n + 1)
    rows = [3 * (k - 1) + 1, 3 * (k - 1) + 2]
    cols = [lay.s(block, k, 0), lay.s(block, k, 2)]
    vals = [-np.ones(n), -np.ones(n)]
    r = 3 * n
    for kk in range(n):
        for d in inner[kk]:
            for ax in range(2):
                rows.append(np.full(3, r + 1 + ax))
                cols.append(np.array([lay.s(block, kk, 2 * ax), lay.s(block, kk, 2 * ax + 1),
                                      lay.a(kk, ax)]))
                vals.append(-np.array([d.phi[0, 0], d.phi[0, 1], d.gamma0[0]]))
            r += 3
    b = np.zeros(r)
    b[::3] = lim
    return _block(np.concatenate(rows), np.concatenate(cols), np.concatenate(vals), b,
                  (("soc", 3),) * (r // 3), lay.nvar)
