"""ZV and ZVD input shapers for the liquid's first mode (paper ref. [7]; Singer & Seering 1990).

A shaper is a train of positive impulses ``A_i`` at times ``t_i`` (sum 1). Convolving a
reference with it cancels the residual vibration of a damped mode (omega_n, xi):

* ZV:  ``A = [1, K] / (1 + K)`` at ``[0, T_d/2]``;
* ZVD: ``A = [1, 2K, K^2] / (1 + K)^2`` at ``[0, T_d/2, T_d]`` (zero derivative w.r.t. the
  frequency too: robust to model error), with ``K = exp(-xi pi / sqrt(1 - xi^2))`` and
  ``T_d = 2 pi / omega_d``.

Because the impulses are positive and sum to one, a shaped signal is a convex combination of
delayed copies of the reference: per-axis (or norm) velocity and acceleration limits of the
reference hold for the shaped motion, which lasts the shaper's duration longer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import ModelError


@dataclass(frozen=True)
class Shaper:
    """Impulse times (s, increasing, first 0) and amplitudes (> 0, sum 1)."""

    times: tuple[float, ...]
    amplitudes: tuple[float, ...]
    name: str = "shaper"

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float)
        a = np.asarray(self.amplitudes, dtype=float)
        if t.ndim != 1 or t.shape != a.shape or t.size == 0:
            raise ModelError("a shaper needs as many impulse times as amplitudes (at least one)")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(a))):
            raise ModelError("shaper times and amplitudes must be finite")
        if t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ModelError("shaper impulse times must start at 0 and increase")
        if np.any(a <= 0) or abs(a.sum() - 1.0) > 1e-12:
            raise ModelError("shaper amplitudes must be > 0 and sum to 1")
        object.__setattr__(self, "times", tuple(float(v) for v in t))
        object.__setattr__(self, "amplitudes", tuple(float(v) for v in a))

    @property
    def duration(self) -> float:
        """Delay the shaper adds to a motion, s."""
        return self.times[-1]


def _k(model: LiquidModel) -> float:
    return float(np.exp(-model.xi * np.pi / np.sqrt(1.0 - model.xi**2)))


def zv(model: LiquidModel) -> Shaper:
    """Zero-vibration shaper for the mode (two impulses, half a damped period)."""
    k = _k(model)
    half = np.pi / model.omega_d
    return Shaper((0.0, half), (1.0 / (1.0 + k), k / (1.0 + k)), name="ZV")


def zvd(model: LiquidModel) -> Shaper:
    """Zero-vibration-and-derivative shaper (three impulses, one damped period)."""
    k = _k(model)
    half = np.pi / model.omega_d
    s = (1.0 + k) ** 2
    return Shaper((0.0, half, 2.0 * half), (1.0 / s, 2.0 * k / s, k * k / s), name="ZVD")


def residual_vibration(shaper: Shaper, model: LiquidModel) -> float:
    """Residual vibration of a mode after the shaper's last impulse, relative to one impulse.

    ``V = exp(-xi w t_n) |sum_i A_i exp(xi w t_i) exp(j w_d t_i)|`` (1 = unshaped; 0 = cancelled).
    ``model`` may differ from the one the shaper was designed for (robustness).
    """
    t = np.asarray(shaper.times)
    a = np.asarray(shaper.amplitudes)
    sw = model.xi * model.omega_n
    z = np.sum(a * np.exp(sw * t) * np.exp(1j * model.omega_d * t))
    return float(np.exp(-sw * t[-1]) * abs(z))


def shape_signal(shaper: Shaper, t: np.ndarray, signal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convolve a uniformly sampled signal with the shaper.

    The signal is taken linear between samples and constant (its first/last value) outside
    the sampled interval (a rest-to-rest reference). The output is sampled on the same step,
    extended by ``ceil(duration / dt)`` samples so that it ends at rest too.

    Args:
        t: sample times, (N,), uniform.
        signal: (N,) or (N, k).

    Returns:
        (t_out, shaped): (M,), (M,) or (M, k).
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(signal, dtype=float)
    if t.ndim != 1 or t.size < 2 or x.shape[0] != t.size:
        raise ModelError("shape_signal needs t (N,) and a signal with N rows, N >= 2")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0 or np.max(np.abs(np.diff(t) - dt)) > 1e-9 * max(1.0, abs(t[-1])):
        raise ModelError("shape_signal needs uniformly sampled, increasing times")
    flat = x.reshape(t.size, -1)
    extra = int(np.ceil(shaper.duration / dt - 1e-9))
    t_out = t[0] + np.arange(t.size + extra) * dt
    out = np.zeros((t_out.size, flat.shape[1]))
    for ti, ai in zip(shaper.times, shaper.amplitudes):
        for j in range(flat.shape[1]):
            out[:, j] += ai * np.interp(t_out - ti, t, flat[:, j])
    return t_out, out.reshape((t_out.size,) + x.shape[1:])


def shape_trajectory(shaper: Shaper, traj: Trajectory) -> Trajectory:
    """Shape a sampled container reference (position, and velocity/acceleration/yaw if given).

    The reference must be at rest at both ends (the shaped motion then is too). Shaping is
    linear, so the shaped velocity and acceleration are the shaped reference's derivatives
    (exactly, up to the linear interpolation between samples).
    """
    if traj.position is None:
        raise ModelError("shaping needs the container positions of the reference")
    fields = {}
    t_out = None
    for name in ("position", "velocity", "acceleration", "yaw"):
        val = getattr(traj, name)
        if val is not None:
            t_out, fields[name] = shape_signal(shaper, traj.t, val)
    return Trajectory(t=t_out, acc_hold="linear", **fields)
