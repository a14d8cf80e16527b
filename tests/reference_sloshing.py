"""An independent reference for `slosh verify`: the true maximum sloshing angle of both models.

Written separately from the production path (slosh_cli/core/certify, liquid/nonlinear): it shares
only the documented *input semantics* (README, "How verify interpolates"), never the code:

* the pivot acceleration is rebuilt from the samples here (linear between samples, held per
  sample for ZOH, or the second derivative of a C2 cubic spline through the positions clamped to
  the end velocities), and it is zero after the last sample (the container at rest);
* both models are integrated with plain ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-12,
  atol 1e-14), one call per polynomial piece of the input so that no step straddles a kink;
* the angle is evaluated densely (dense output, >= 400 points per natural period and >= 8 per
  piece) and every local maximum near the running maximum is refined on the dense output;
* after the last sample the free swing is integrated on, a period at a time, until a new maximum
  is impossible: the energy bound (linear: |tau| <= sqrt(2 E)/w, nonlinear:
  alpha <= arccos(1 - E/(g L))) is below the maximum found, or ``max_tail_periods`` have passed
  (for a nearly circular swing at xi ~ 0 the energy bound never drops; its maximum recurs every
  half period and is found in the first periods).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar

G = 9.80665
RTOL, ATOL = 1e-12, 1e-14


@dataclass(frozen=True)
class Piece:
    """a(t) = a0 + slope (t - t0) on [t0, t1] (3-vectors, m/s^2)."""

    t0: float
    t1: float
    a0: np.ndarray
    slope: np.ndarray


def pieces_from_samples(t, acc, hold="linear"):
    t = np.asarray(t, float)
    acc = np.asarray(acc, float)
    out = []
    for k in range(t.size - 1):
        h = t[k + 1] - t[k]
        slope = np.zeros(3) if hold == "zoh" else (acc[k + 1] - acc[k]) / h
        out.append(Piece(t[k], t[k + 1], acc[k].copy(), slope))
    return out


def pieces_from_positions(t, pos, v0=None, v1=None):
    t = np.asarray(t, float)
    v0 = np.zeros(3) if v0 is None else np.asarray(v0, float)
    v1 = np.zeros(3) if v1 is None else np.asarray(v1, float)
    spl = CubicSpline(t, np.asarray(pos, float), bc_type=((1, v0), (1, v1)), axis=0)
    d2, d3 = spl.derivative(2), spl.derivative(3)
    # piece k of the acceleration: its value at t_k (the spline's a is continuous) and its
    # constant slope (the third derivative at the middle of the piece)
    mids = 0.5 * (t[:-1] + t[1:])
    a0, slope = d2(t[:-1]), d3(mids)
    return [Piece(t[k], t[k + 1], a0[k], slope[k]) for k in range(t.size - 1)]


@dataclass(frozen=True)
class Liquid:
    omega_n: float
    xi: float
    g: float = G

    @property
    def length(self):
        return self.g / self.omega_n**2


def _nl_rhs(liq: Liquid, piece: Piece | None):
    L, c, g = liq.length, 2 * liq.xi * liq.omega_n, liq.g

    def f(t, y):
        if piece is None:
            a = np.zeros(3)
        else:
            a = piece.a0 + piece.slope * (t - piece.t0)
        n, v = y[:3], y[3:]
        F = a + np.array([0.0, 0.0, g])
        nn = n @ n
        acc = (F - n * (n @ F) / nn) / L - c * v - n * (v @ v) / nn
        return np.concatenate([v, acc])

    return f


def _lin_rhs(liq: Liquid, piece: Piece | None):
    w2, c, L = liq.omega_n**2, 2 * liq.xi * liq.omega_n, liq.length

    def f(t, y):
        a = np.zeros(3) if piece is None else piece.a0 + piece.slope * (t - piece.t0)
        tau, v = y[:2], y[2:]
        return np.concatenate([v, a[:2] / L - c * v - w2 * tau])

    return f


def _nl_angle(y):
    return np.arctan2(np.hypot(y[0], y[1]), y[2])


def _lin_angle(y):
    return np.hypot(y[0], y[1])


class _Tracker:
    """Running maximum of the angle over dense output, with local refinement."""

    def __init__(self, angle):
        self.angle = angle
        self.best = 0.0
        self.t_best = 0.0

    def scan(self, sol, t0, t1, n):
        ts = np.linspace(t0, t1, max(n, 3))
        ys = sol(ts)
        al = self.angle(ys)
        k = int(np.argmax(al))
        # the largest sample and the local maxima within 1e-3 of the running best are refined
        # on the dense output (the others cannot become the maximum)
        thr = max(self.best, al[k]) * (1 - 1e-3)
        if al[k] < thr:
            return
        inner = np.nonzero((al[1:-1] >= al[:-2]) & (al[1:-1] >= al[2:]))[0] + 1
        cand = [k] + [int(i) for i in inner if al[i] >= thr]
        for i in set(cand):
            lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, ts.size - 1)]
            val, tv = al[i], ts[i]
            if hi > lo:
                r = minimize_scalar(lambda s: -self.angle(sol(s)), bounds=(lo, hi), method="bounded",
                                    options={"xatol": 1e-12 * max(1.0, abs(hi))})
                if -r.fun > val:
                    val, tv = -r.fun, r.x
            if val > self.best:
                self.best, self.t_best = float(val), float(tv)


def merge_pieces(pieces):
    """Consecutive pieces that are one polynomial (no kink between them: rest, a constant hold)
    joined, so that one solve_ivp call covers them."""
    out = []
    for p in pieces:
        if out:
            q = out[-1]
            cont = q.a0 + q.slope * (q.t1 - q.t0)
            if np.array_equal(q.slope, p.slope) and np.allclose(cont, p.a0, rtol=0, atol=1e-15):
                out[-1] = Piece(q.t0, p.t1, q.a0, q.slope)
                continue
        out.append(p)
    return out


def _run(liq: Liquid, pieces, kind: str, max_tail_periods: float, min_tail_periods: float):
    rhs_of = _nl_rhs if kind == "nonlinear" else _lin_rhs
    angle = _nl_angle if kind == "nonlinear" else _lin_angle
    y = np.array([0, 0, 1.0, 0, 0, 0]) if kind == "nonlinear" else np.zeros(4)
    tr = _Tracker(angle)
    period = 2 * math.pi / liq.omega_n
    per_period = 400
    for p in merge_pieces(pieces):
        sol = solve_ivp(rhs_of(liq, p), (p.t0, p.t1), y, method="DOP853", rtol=RTOL, atol=ATOL,
                        dense_output=True)
        assert sol.success, sol.message
        n = max(8, math.ceil((p.t1 - p.t0) / period * per_period))
        tr.scan(sol.sol, p.t0, p.t1, n)
        y = sol.y[:, -1]
    t = pieces[-1].t1 if pieces else 0.0
    L, w = liq.length, liq.omega_n
    elapsed = 0.0
    while elapsed < max_tail_periods * period:
        if kind == "nonlinear":
            e = 0.5 * L * L * (y[3:] @ y[3:]) + liq.g * L * (1 - y[2] / np.linalg.norm(y[:3]))
            bound = math.acos(max(-1.0, min(1.0, 1 - e / (liq.g * L))))
        else:
            e = 0.5 * (y[2:] @ y[2:]) + 0.5 * w * w * (y[:2] @ y[:2])
            bound = math.sqrt(2 * e) / w
        if elapsed >= min_tail_periods * period and bound <= tr.best:
            break
        sol = solve_ivp(rhs_of(liq, None), (t, t + period), y, method="DOP853", rtol=RTOL,
                        atol=ATOL, dense_output=True)
        assert sol.success, sol.message
        tr.scan(sol.sol, t, t + period, per_period)
        y = sol.y[:, -1]
        t += period
        elapsed += period
    return tr.best, tr.t_best


def reference_maxima(omega_n, xi, pieces, max_tail_periods=30.0, min_tail_periods=1.0, g=G):
    """True maxima (rad) of the linear and nonlinear sloshing angle over [t0, inf) and when.

    Returns:
        {"linear": (alpha, t), "nonlinear": (alpha, t)}.
    """
    liq = Liquid(omega_n, xi, g)
    return {k: _run(liq, pieces, k, max_tail_periods, min_tail_periods) for k in ("linear", "nonlinear")}
