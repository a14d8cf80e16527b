"""The compiled loop of the robust certificate's cell bound (numba; import lazily).

One pass over the evaluation grid per cell of liquids: the exact recurrence of the cell centre's
state and of its two sensitivities (d/dW at fixed C and d/dC at fixed W, W = omega^2,
C = 2 xi omega), and, on the fly, the three terms of the bound that
:mod:`slosh_cli.core.certify.robust_cells` states and proves: the first-order expansion's
largest norm at the four corners of the cell's (dW, dC) box with the between-grid margin, the
second-order remainder's bound (an exponential filter of the remainder's forcing), and after the
last sample the free oscillation's bound. Nothing is stored per time step.

``mats[u, k, m]`` is [Phi | Gamma0 | Gamma1] (2 x 4) of step kind u for cell k: m = 0 the
centre's, m = 1 its derivative in W, m = 2 in C. ``prm[k]``: W, C, dW_lo, dW_hi, dC_lo, dC_hi,
sigma_min, omega_d_min, beta_min, m1_lo, m1_hi, m2_lo, m2_hi, and the centre's m1, m2 (see
``robust_cells.cell_params``). ``out[k]``: bound, largest |tau_c| at the grid points,
dW_max max|v1|, dC_max max|v2|, and the centre's own certificate (``verify``'s bound of the
single liquid: the same margins with dW = dC = 0).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slosh_cli.core.liquid.model import G


@njit(cache=True, inline="always")
def _norm(x, y):
    return math.sqrt(x * x + y * y)


@njit(cache=True)
def _second(st, u0, u1, w, c, dd):
    """tau'', v1'', v2'' (dd[m, axis]) of the state st (3, 2, 2) under the input u (1/g units)."""
    for ax in range(2):
        u = u0 if ax == 0 else u1
        tau, tau_d = st[0, 0, ax], st[0, 1, ax]
        dd[0, ax] = w * u - c * tau_d - w * tau
        dd[1, ax] = u - tau - c * st[1, 1, ax] - w * st[1, 0, ax]
        dd[2, ax] = -tau_d - c * st[2, 1, ax] - w * st[2, 0, ax]


@njit(cache=True)
def _corner_dd(st, dd, dws, dcs, out):
    """|x_j''| of the expansion x_j = tau + dW_j v1 + dC_j v2 at the four corners j (and of
    tau at j = 4)."""
    out[4] = _norm(dd[0, 0], dd[0, 1])
    for j in range(4):
        dw, dc = dws[j // 2], dcs[j % 2]
        x0 = dd[0, 0] + dw * dd[1, 0] + dc * dd[2, 0]
        x1 = dd[0, 1] + dw * dd[1, 1] + dc * dd[2, 1]
        out[j] = _norm(x0, x1)


@njit(cache=True)
def _forcing_rate(st, dd, dwm, dcm):
    """Bound of |F'| = |dW^2 v1' + dW dC (v1'' + v2') + dC^2 v2''|."""
    a = _norm(st[1, 1, 0], st[1, 1, 1])
    b = _norm(dd[1, 0] + st[2, 1, 0], dd[1, 1] + st[2, 1, 1])
    c = _norm(dd[2, 0], dd[2, 1])
    return dwm * dwm * a + dwm * dcm * b + dcm * dcm * c


@njit(cache=True)
def _point(st, dws, dcs, dwm, dcm, mag):
    """|x_j| at the four corners (into mag; |tau| at j = 4), and the bound of |F| (returned)."""
    mag[4] = _norm(st[0, 0, 0], st[0, 0, 1])
    for j in range(4):
        dw, dc = dws[j // 2], dcs[j % 2]
        x0 = st[0, 0, 0] + dw * st[1, 0, 0] + dc * st[2, 0, 0]
        x1 = st[0, 0, 1] + dw * st[1, 0, 1] + dc * st[2, 0, 1]
        mag[j] = _norm(x0, x1)
    a = _norm(st[1, 0, 0], st[1, 0, 1])
    b = _norm(st[1, 1, 0] + st[2, 0, 0], st[1, 1, 1] + st[2, 0, 1])
    c = _norm(st[2, 1, 0], st[2, 1, 1])
    return dwm * dwm * a + dwm * dcm * b + dcm * dcm * c


@njit(cache=True)
def _step(st, new, mats, u, k, a0, a1, da0, da1):
    """new = the exact recurrence (value and both sensitivities) over one step of kind u."""
    d = mats[u, k]
    for ax in range(2):
        a = a0 if ax == 0 else a1
        da = da0 if ax == 0 else da1
        for m in range(3):
            for r in range(2):
                v = (d[m, r, 0] * st[0, 0, ax] + d[m, r, 1] * st[0, 1, ax]
                     + d[m, r, 2] * a + d[m, r, 3] * da)
                if m > 0:
                    v += d[0, r, 0] * st[m, 0, ax] + d[0, r, 1] * st[m, 1, ax]
                new[m, r, ax] = v


@njit(cache=True)
def _tail(st, dws, dcs, prm, i_end):
    """Bound of the free oscillation after the last sample for every liquid of the cell."""
    best = 0.0
    for j in range(4):
        dw, dc = dws[j // 2], dcs[j % 2]
        for mi in range(4):
            m1, m2 = prm[9 + mi // 2], prm[11 + mi % 2]
            # coefficient matrix, a row per axis: (x, m1 x + m2 x')
            a = st[0, 0, 0] + dw * st[1, 0, 0] + dc * st[2, 0, 0]
            ad = st[0, 1, 0] + dw * st[1, 1, 0] + dc * st[2, 1, 0]
            c = st[0, 0, 1] + dw * st[1, 0, 1] + dc * st[2, 0, 1]
            cd = st[0, 1, 1] + dw * st[1, 1, 1] + dc * st[2, 1, 1]
            b, d = m1 * a + m2 * ad, m1 * c + m2 * cd
            s = 0.5 * (_norm(a + d, c - b) + _norm(a - d, b + c))
            best = max(best, s)
    r, r_d = i_end / prm[7], i_end / prm[8]
    return best + _norm(r, prm[10] * r + prm[12] * r_d)


@njit(cache=True)
def _own_tail(st, m1, m2):
    """The centre's own free-oscillation bound (verify's)."""
    a, c = st[0, 0, 0], st[0, 0, 1]
    b, d = m1 * a + m2 * st[0, 1, 0], m1 * c + m2 * st[0, 1, 1]
    return 0.5 * (_norm(a + d, c - b) + _norm(a - d, b + c))


@njit(cache=True)
def cell_kernel(kind, h, a_r, a_l, mats, prm, at_rest, out):
    n = a_r.shape[0]
    st = np.zeros((3, 2, 2))
    new = np.zeros((3, 2, 2))
    dd = np.zeros((3, 2))
    mag0, mag1, dd0, dd1 = np.zeros(5), np.zeros(5), np.zeros(5), np.zeros(5)
    dws, dcs = np.zeros(2), np.zeros(2)
    ig = 1.0 / G
    for k in range(prm.shape[0]):
        p = prm[k]
        w, c = p[0], p[1]
        dws[0], dws[1], dcs[0], dcs[1] = p[2], p[3], p[4], p[5]
        dwm, dcm = max(abs(p[2]), abs(p[3])), max(abs(p[4]), abs(p[5]))
        sig, wd = p[6], p[7]
        st[:] = 0.0
        f0 = _point(st, dws, dcs, dwm, dcm, mag0)
        integ, during, own, lower, v1m, v2m = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        for i in range(n - 1):
            hi = h[i]
            # one-sided second derivatives at the interval's start (input a_r[i])
            _second(st, a_r[i, 0] * ig, a_r[i, 1] * ig, w, c, dd)
            _corner_dd(st, dd, dws, dcs, dd0)
            fd0 = _forcing_rate(st, dd, dwm, dcm)
            _step(st, new, mats, kind[i], k, a_r[i, 0], a_r[i, 1],
                  a_l[i + 1, 0] - a_r[i, 0], a_l[i + 1, 1] - a_r[i, 1])
            st[:] = new
            f1 = _point(st, dws, dcs, dwm, dcm, mag1)
            _second(st, a_l[i + 1, 0] * ig, a_l[i + 1, 1] * ig, w, c, dd)
            _corner_dd(st, dd, dws, dcs, dd1)
            fd1 = _forcing_rate(st, dd, dwm, dcm)
            # the expansion between the points: chord + h^2/8 * 2 max|x''| (bounds.py convention)
            lin = 0.0
            for j in range(4):
                lin = max(lin, max(mag0[j], mag1[j]) + hi * hi / 4.0 * max(dd0[j], dd1[j]))
            # the remainder: |r| <= I / omega_d_min, I' = -sigma I + sup|F| on the interval
            f_bar = max(f0, f1) + hi * max(fd0, fd1)
            during = max(during, lin + (integ + f_bar * hi) / wd)
            own = max(own, max(mag0[4], mag1[4]) + hi * hi / 4.0 * max(dd0[4], dd1[4]))
            e = math.exp(-sig * hi)
            integ = e * integ + f_bar * (-math.expm1(-sig * hi)) / sig
            f0 = f1
            mag0[:] = mag1
            lower = max(lower, _norm(st[0, 0, 0], st[0, 0, 1]))
            v1m = max(v1m, _norm(st[1, 0, 0], st[1, 0, 1]))
            v2m = max(v2m, _norm(st[2, 0, 0], st[2, 0, 1]))
        bound = during
        if at_rest:
            bound = max(bound, _tail(st, dws, dcs, p, integ))
            own = max(own, _own_tail(st, p[13], p[14]))
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = bound, lower, dwm * v1m, dcm * v2m
        out[k, 4] = own
