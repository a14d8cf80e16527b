"""Free-decay identification of omega_n and xi from the two tilt components.

Model, both components ``j`` with a common natural frequency ``w`` and damping ratio ``z``
(``s = t - t_start``, ``w_d = w sqrt(1 - z^2)``)::

    tau_j(t) = c_j + exp(-z w s) (A_j cos(w_d s) + B_j sin(w_d s))

The offsets ``c_j`` refine the rest normal. The components are fitted, never the tilt magnitude
(it oscillates at twice the frequency).

Steps: (1) Lomb-Scargle spectrum of the components (timestamps need not be uniform) for the
frequency guess; (2) an amplitude envelope over one period; the free decay starts half a period
after the envelope's maximum (the end of the excitation) and ends at the end of the record, or
earlier if the envelope grows again (a new excitation); ``start``/``end`` override; (3) a grid
over (w, z) with the linear parameters solved exactly (variable projection) for the initial
guess; (4) least squares with the ``soft_l1`` loss (scale: the robust residual sigma;
:mod:`~slosh_cli.core.identify.lsq`, what ``scipy.optimize.least_squares`` does, without its
import); (5) points beyond 5 robust sigmas are dropped and a plain least-squares polish gives the
Jacobian, from which the standard errors follow: the larger of ``s^2 (J^T J)^-1`` (independent,
equal noise) and the Newey-West sandwich (noise varying over the decay or correlated between
frames, see ``_hac_cov``). The components are weighted by their own robust noise sigma.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slosh_cli.core.identify.lsq import least_squares
from slosh_cli.core.identify.spectrum import spectrum_peak
from slosh_cli.errors import IdentificationError, ModelError

MIN_CYCLES = 5.0
LOW_SNR = 6.0
"""A free decay whose first amplitude is below this many times the per-frame noise is warned:
there the fit is far from linear in xi and its standard error is optimistic (an independent
set at 1.5 m, 35 deg, ~3.5x: xi z-scores of rms 1.5, one at -3.0)."""


@dataclass(frozen=True)
class DecayFit:
    omega_n: float
    xi: float
    omega_n_std: float
    xi_std: float
    params: np.ndarray          # (8,) [w, z, c_a, A_a, B_a, c_b, A_b, B_b]
    t_ref: float                # s, time origin of the model (= start of the region)
    t_start: float
    t_end: float
    used: np.ndarray            # (N,) bool: sample used in the final fit
    in_region: np.ndarray       # (N,) bool: sample inside the fitted region
    rms: float                  # rad, RMS residual of the samples used
    cycles: float               # number of cycles in the region
    decay_ratio: float          # amplitude at the end of the region / at its start
    peak_ratio: float           # spectral peak over median spectrum
    warnings: tuple[str, ...] = field(default_factory=tuple)
    omega_n_std_iid: float = float("nan")   # s^2 (J^T J)^-1 alone (the std fields: the larger
    xi_std_iid: float = float("nan")        # of it and the Newey-West one, see _hac_cov)

    def __post_init__(self) -> None:
        if not (self.omega_n > 0 and 0 <= self.xi < 1):
            raise ModelError(f"fit gave omega_n={self.omega_n}, xi={self.xi}")

    @property
    def offset(self) -> np.ndarray:
        return self.params[[2, 5]]

    def predict(self, t: np.ndarray) -> np.ndarray:
        """Model tilt components (N, 2) at times ``t`` (rad)."""
        return _model(self.params, np.asarray(t, dtype=float) - self.t_ref)


def _model(p: np.ndarray, s: np.ndarray) -> np.ndarray:
    w, z = p[0], p[1]
    wd = w * np.sqrt(max(1.0 - z * z, 1e-12))
    e = np.exp(-z * w * s)
    cs, sn = e * np.cos(wd * s), e * np.sin(wd * s)
    return np.stack([p[2] + p[3] * cs + p[4] * sn, p[5] + p[6] * cs + p[7] * sn], axis=1)


def _model_jac(p: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Derivatives of the model (N, 2) with respect to the eight parameters: (N, 2, 8)."""
    w, z = p[0], p[1]
    q = np.sqrt(max(1.0 - z * z, 1e-12))
    e = np.exp(-z * w * s)
    cs, sn = e * np.cos(w * q * s), e * np.sin(w * q * s)
    out = np.zeros((s.size, 2, 8))
    for j, (a, b) in enumerate(((p[3], p[4]), (p[6], p[7]))):
        osc = a * cs + b * sn          # e (A cos + B sin)
        quad = b * cs - a * sn         # e (B cos - A sin): d/dphase
        out[:, j, 0] = -z * s * osc + q * s * quad
        out[:, j, 1] = -w * s * osc - w * z * s / q * quad
        out[:, j, 2 + 3 * j] = 1.0
        out[:, j, 3 + 3 * j] = cs
        out[:, j, 4 + 3 * j] = sn
    return out


def envelope(t: np.ndarray, y: np.ndarray, omega: float) -> np.ndarray:
    """Amplitude of the tilt vector over a one-period window centred on each sample."""
    period = 2 * np.pi / omega
    yc = y - np.median(y, axis=0)
    sq = np.sum(yc**2, axis=1)
    cs = np.concatenate([[0.0], np.cumsum(sq)])
    lo = np.searchsorted(t, t - period / 2)
    hi = np.searchsorted(t, t + period / 2, side="right")
    n = np.maximum(hi - lo, 1)
    return np.sqrt(2.0 * (cs[hi] - cs[lo]) / n)


def detect_region(t: np.ndarray, y: np.ndarray, omega: float) -> tuple[float, float]:
    """The free-decay region (t_start, t_end): from half a period after the envelope maximum to
    the end, or to where the envelope (over two periods, so noise does not trigger it) grows
    again to twice its running minimum and to a third of its maximum, and stays there for a
    period: a new excitation."""
    env = envelope(t, y, omega)
    period = 2 * np.pi / omega
    k = int(np.argmax(env))
    t_start = t[k] + 0.5 * period
    i0 = int(np.searchsorted(t, t_start))
    t_end = t[-1]
    if i0 < len(t):
        env2 = envelope(t, y, omega / 2.0)[i0:]
        run_min = np.minimum.accumulate(env2)
        cond = (env2 > 2.0 * run_min) & (env2 > env2.max() / 3.0)
        tt = t[i0:]
        j = 0
        while j < cond.size:
            if not cond[j]:
                j += 1
                continue
            e = j
            while e + 1 < cond.size and cond[e + 1]:
                e += 1
            if tt[e] - tt[j] >= period:
                t_end = tt[j] - period
                break
            j = e + 1
    return float(t_start), float(t_end)


def _grid_sse(w: float, zs: np.ndarray, s: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """SSE and linear coefficients of the model for one w and many z at once (batched normal
    equations of the basis [1, e cos, e sin])."""
    wd = w * np.sqrt(1 - zs * zs)[:, None]
    e = np.exp(-zs[:, None] * w * s[None, :])
    basis = np.stack([np.ones_like(e), e * np.cos(wd * s), e * np.sin(wd * s)], axis=-1)  # (Z,N,3)
    bt = basis.transpose(0, 2, 1)
    gram = bt @ basis                                                                   # (Z,3,3)
    rhs = bt @ y                                                                        # (Z,3,2)
    coef = np.linalg.solve(gram + 1e-15 * np.eye(3), rhs)                               # (Z,3,2)
    sse = np.sum(y * y) - np.einsum("zkj,zkj->z", rhs, coef)
    return sse, coef


def _initial_guess(w0: float, s: np.ndarray, y: np.ndarray) -> np.ndarray:
    best = (np.inf, None)
    zs = np.geomspace(5e-4, 0.3, 40)
    for w in w0 * np.linspace(0.97, 1.03, 25):
        sse, coef = _grid_sse(w, zs, s, y)
        i = int(np.argmin(sse))
        if sse[i] < best[0]:
            best = (sse[i], (w, zs[i], coef[i]))
    w, z, coef = best[1]
    zs2 = z * np.geomspace(0.8, 1.25, 11)
    for w2 in w * np.linspace(0.9975, 1.0025, 11):   # a finer pass around the best grid point
        sse, coef2 = _grid_sse(w2, zs2, s, y)
        i = int(np.argmin(sse))
        if sse[i] < best[0]:
            best = (sse[i], (w2, zs2[i], coef2[i]))
    w, z, coef = best[1]
    return np.array([w, z, coef[0, 0], coef[1, 0], coef[2, 0], coef[0, 1], coef[1, 1], coef[2, 1]])


def _robust_sigma(r: np.ndarray) -> float:
    return float(1.4826 * np.median(np.abs(r - np.median(r))))


def fit_decay(t: np.ndarray, y: np.ndarray, start: float | None = None, end: float | None = None,
              min_cycles: float = MIN_CYCLES, min_peak_ratio: float = 8.0,
              window: tuple[float, float] | None = None) -> DecayFit:
    """Identify omega_n and xi from tilt components ``y`` (N, 2) rad at times ``t`` (N,) s.

    ``start``/``end`` (same clock as ``t``) fix the free-decay region; otherwise it is detected
    inside ``window`` (default: the whole record), or inside ``[start, end]`` for the side not
    given. Every estimate (the spectrum, the envelope, the fit) uses the samples of that span
    only.

    Raises:
        IdentificationError: no oscillation, a region too short, or a failed fit.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape != (t.size, 2):
        raise ModelError("t must be (N,) and y (N, 2)")
    if t.size < 12:
        raise IdentificationError(f"only {t.size} usable frames: need at least 12 for a fit")
    lo = t[0] if start is None else max(start, t[0])
    hi = t[-1] if end is None else min(end, t[-1])
    if window is not None:
        lo = max(lo, window[0]) if start is None else lo
        hi = min(hi, window[1]) if end is None else hi
    span = (t >= lo) & (t <= hi)
    if span.sum() < 12:
        raise IdentificationError(
            f"only {int(span.sum())} usable frames between {lo - t[0]:.2f} and {hi - t[0]:.2f} s "
            "after the first frame: need at least 12 for a fit")
    origin, n_all, idx = t[0], t.size, np.nonzero(span)[0]
    t, y = t[span], y[span]
    w_all, ratio_all = spectrum_peak(t, y)
    if ratio_all < min_peak_ratio:
        raise IdentificationError(
            f"no oscillation found: the strongest spectral peak ({w_all / (2 * np.pi):.2f} Hz) is "
            f"only {ratio_all:.1f}x the median spectrum (need {min_peak_ratio:g}x); "
            "is the liquid opaque and the ROI on its surface?")
    auto0, auto1 = detect_region(t, y, w_all)
    t0 = auto0 if start is None else lo
    t1 = auto1 if end is None else hi
    region = (t >= t0) & (t <= t1)
    n_reg = int(region.sum())
    period = 2 * np.pi / w_all
    cycles = (t1 - t0) / period if t1 > t0 else 0.0
    if cycles < min_cycles or n_reg < 12:
        raise IdentificationError(
            f"record too short to fit: the free decay ({t0 - origin:.2f}-{t1 - origin:.2f} s after "
            f"the first frame) covers {max(cycles, 0):.1f} cycles of {w_all / (2 * np.pi):.2f} Hz; "
            f"need at least {min_cycles:g} cycles ({min_cycles * period:.1f} s)")
    tr, yr = t[region], y[region]
    s = tr - t0
    # refine the frequency on the region itself
    w_reg, peak_ratio = spectrum_peak(tr, yr)
    w0 = w_reg
    p0 = _initial_guess(w0, s, yr)
    r0 = (yr - _model(p0, s)).ravel()
    sig0 = max(_robust_sigma(r0), 1e-6)
    lb = np.array([0.8 * w0, 0.0] + [-np.inf] * 6)
    ub = np.array([1.2 * w0, 0.95] + [np.inf] * 6)
    p0 = np.clip(p0, lb + 1e-12, ub - 1e-12)

    def resid(p, ss, yy, wt):
        return ((yy - _model(p, ss)) * wt).ravel()

    def solve(p, ss, yy, wt, f_scale):
        return least_squares(lambda q: resid(q, ss, yy, wt),
                             lambda q: -(_model_jac(q, ss) * wt[None, :, None]).reshape(-1, 8),
                             p, lb, ub, f_scale)

    try:
        one = np.ones(2)
        sol = solve(p0, s, yr, one, 2 * sig0)
        # each component weighted by its own noise (a tilted camera sees the surface
        # foreshortened along one axis: that component is noisier), then refitted robustly
        r = (yr - _model(sol.x, s))
        sig_j = np.array([max(_robust_sigma(r[:, j]), 1e-9) for j in range(2)])
        wt = sig_j.min() / sig_j
        sol = solve(sol.x, s, yr, wt, 2 * sig_j.min())
        r = (yr - _model(sol.x, s)) * wt
        sig = max(_robust_sigma(r.ravel()), 1e-9)
        keep = np.all(np.abs(r) <= 5 * sig, axis=1)
        sol2 = solve(sol.x, s[keep], yr[keep], wt, None)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise IdentificationError(f"the damped-sinusoid fit failed: {exc}") from exc
    p = sol2.x
    resw = resid(p, s[keep], yr[keep], wt)
    res = resid(p, s[keep], yr[keep], one)
    dof = max(resw.size - p.size, 1)
    s2w = float(resw @ resw) / dof
    s2 = float(res @ res) / dof
    jac = sol2.jac
    try:
        binv = np.linalg.inv(jac.T @ jac)
        std_iid = np.sqrt(np.clip(np.diag(s2w * binv), 0, None))
        std_hac = np.sqrt(np.clip(np.diag(_hac_cov(jac, resw, binv, p.size)), 0, None))
        std = np.maximum(std_iid, std_hac)
    except np.linalg.LinAlgError:
        std = std_iid = np.full(p.size, np.nan)
    warns = []
    amp0 = float(np.hypot(np.hypot(p[3], p[4]), np.hypot(p[6], p[7])))
    decay_ratio = float(np.exp(-p[1] * p[0] * (t1 - t0)))
    if p[1] <= 1e-6:
        warns.append("the fitted damping is zero: the oscillation does not decay in the region")
    if amp0 < 3 * np.sqrt(s2):
        raise IdentificationError(
            f"no oscillation found in the free decay: amplitude {np.degrees(amp0):.3f} deg is "
            f"below 3x the noise ({np.degrees(np.sqrt(s2)):.3f} deg)")
    if amp0 < LOW_SNR * np.sqrt(s2):
        warns.append(f"the free decay starts only {amp0 / np.sqrt(s2):.1f}x the per-frame noise "
                     f"({np.degrees(np.sqrt(s2)):.2f} deg): xi's standard error may be optimistic "
                     "(a nearer camera, a larger ROI or a larger excitation give more)")
    if decay_ratio > 0.8:
        warns.append(f"the amplitude decays only {100 * (1 - decay_ratio):.0f}% over the fitted "
                     "region: xi is poorly determined; record a longer decay")
    in_region = np.zeros(n_all, dtype=bool)
    in_region[idx[region]] = True
    used = np.zeros(n_all, dtype=bool)
    used[idx[np.nonzero(region)[0][keep]]] = True
    return DecayFit(float(p[0]), float(p[1]), float(std[0]), float(std[1]), p, float(t0),
                    float(t0), float(t1), used, in_region, float(np.sqrt(np.mean(res**2))),
                    float(cycles), decay_ratio, float(peak_ratio), tuple(warns),
                    float(std_iid[0]), float(std_iid[1]))


def _hac_cov(jac: np.ndarray, r: np.ndarray, binv: np.ndarray, n_par: int) -> np.ndarray:
    """Heteroscedasticity- and autocorrelation-consistent (Newey-West) covariance of a
    least-squares fit: ``B^-1 S B^-1`` with ``B = J^T J`` and ``S`` the long-run covariance of the
    per-frame scores ``g_t = sum_j J_tj r_tj`` (both components of a frame together), Bartlett
    weights up to lag ``L = floor(4 (N/100)^(2/9))``, scaled by ``N / (N - p)``. It holds when
    the per-frame noise is not constant over the decay (e.g. it grows with the surface's tilt
    seen by a tilted camera) or is correlated from frame to frame, where ``s^2 (J^T J)^-1``
    is too optimistic."""
    n = r.size // 2
    g = (jac * r[:, None]).reshape(n, 2, -1).sum(axis=1)          # (N, p)
    lag = int(4 * (n / 100.0) ** (2.0 / 9.0))
    s = g.T @ g
    for l in range(1, min(lag, n - 1) + 1):
        c = g[l:].T @ g[:-l]
        s += (1.0 - l / (lag + 1.0)) * (c + c.T)
    return binv @ s @ binv * (n / max(n - n_par, 1))
