"""The frequency guess of the decay fit: the Lomb-Scargle periodogram of the tilt components.

Lomb-Scargle (Lomb 1976, Scargle 1982) because the timestamps are not uniform (capture jitter,
dropped and rejected frames). It is the formula of ``scipy.signal.lombscargle`` in its default
mode (weights equal, no floating mean, "power" normalisation; scipy/signal/_spectral_py.py,
Townsend 2010, eqs. 7-19), written out here in numpy: importing ``scipy.signal`` costs more
CPU (~0.45 s) than the rest of a 10 s recording's decay fit, and the periodogram is a few array
expressions (tests/test_identify_fast_paths.py compares the two).
"""

from __future__ import annotations

import numpy as np

from slosh_cli.errors import IdentificationError


def lomb_scargle(t: np.ndarray, y: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Lomb-Scargle power of ``y`` (N,) sampled at ``t`` (N,) at angular frequencies ``omega``
    (K,) rad/s; the units of ``scipy.signal.lombscargle(t, y, omega)`` (amplitude^2 N / 4)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    n = t.shape[0]
    ph = np.asarray(omega, dtype=float)[None, :] * t[:, None]
    c, s = np.cos(ph), np.sin(ph)
    # the sums over the samples once; the phase-shifted ones (by tau) follow from them by the
    # angle-addition formulas instead of a second cos/sin of the whole (N, K) grid
    cc = np.einsum("nk,nk->k", c, c) / n
    cs = np.einsum("nk,nk->k", c, s) / n
    ss = 1.0 - cc
    yc, ys = (y @ c) / n, (y @ s) / n
    tau = 0.5 * np.arctan2(2.0 * cs, cc - ss)
    ct, st = np.cos(tau), np.sin(tau)
    yc_tau = ct * yc + st * ys
    ys_tau = ct * ys - st * yc
    cc_tau = ct * ct * cc + 2.0 * ct * st * cs + st * st * ss
    eps = np.finfo(float).epsneg
    cc_tau = np.maximum(cc_tau, eps)
    ss_tau = np.maximum(1.0 - cc_tau, eps)
    return 2.0 * (yc_tau * yc_tau / cc_tau + ys_tau * ys_tau / ss_tau) * (n / 4.0)


GRID_ELEMENTS = 2_000_000
"""Largest (samples x frequencies) block of the periodogram computed at once (16 MB a grid)."""


def spectrum_peak(t: np.ndarray, y: np.ndarray, f_min: float = 0.3) -> tuple[float, float]:
    """Angular frequency of the strongest spectral peak of both components, and the ratio of its
    power to the median power (Lomb-Scargle, for non-uniform timestamps)."""
    dt = np.median(np.diff(t))
    f_max = 0.5 / dt
    span = t[-1] - t[0]
    if span <= 0 or f_max <= f_min:
        raise IdentificationError("record too short for a spectrum")
    df = 1.0 / span          # coarse grid (one bin per 1/span), then a fine one at the peak

    def power_at(freqs: np.ndarray) -> np.ndarray:
        w = 2 * np.pi * freqs
        pw = np.zeros_like(w)
        # in blocks of frequencies: the (N, K) phase grid of a long recording (9000 frames by
        # 4500 frequencies for 5 min at 30 fps) would otherwise take gigabytes
        step = max(1, GRID_ELEMENTS // t.size)
        for j in range(y.shape[1]):
            yj = y[:, j] - np.mean(y[:, j])
            if np.any(yj):
                for b in range(0, w.size, step):
                    pw[b:b + step] += lomb_scargle(t, yj, w[b:b + step])
        return pw

    freqs = np.arange(f_min, f_max, df)
    power = power_at(freqs)
    k = int(np.argmax(power))
    fine = np.linspace(max(freqs[k] - df, f_min), freqs[k] + df, 41)
    pf = power_at(fine)
    wk = 2 * np.pi * fine[int(np.argmax(pf))]
    med = np.median(power)
    return float(wk), float(pf.max() / med) if med > 0 else float("inf")


__all__ = ["lomb_scargle", "spectrum_peak"]
