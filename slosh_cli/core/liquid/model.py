"""The liquid's equivalent spherical pendulum: parameters and the linear model (paper eq. 10).

Conventions (used throughout slosh)
-----------------------------------
* World frame: z up, gravity ``-G * e_z``.
* ``n`` is the unit normal of the liquid surface (equivalently minus the pendulum rod direction,
  from pivot to bob). At rest ``n = e_z``.
* The *tilt vector* ``tau = (n_x, n_y)`` (rad, small-angle) is the linear model's state. A pivot
  acceleration ``+a_x`` tilts the surface normal towards ``+x`` (liquid piles up at the back);
  in steady state ``tau = a / g``.
* The sloshing angle is ``alpha = arccos(n_z)``; in the linear model ``alpha = |tau|``
  (paper eq. 8).

Linear model, per horizontal axis (paper eq. 10 with mu = 1/g; docs/physics-notes.md, section 2)::

    tau'' + 2 xi omega_n tau' + omega_n^2 tau = (omega_n^2 / g) a = a / L,   L = g / omega_n^2

The paper's angles map as ``delta_phi = -tau_x`` and ``delta_theta = tau_y``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.errors import ModelError

G = 9.80665
"""Standard gravity, m/s^2."""


@dataclass(frozen=True)
class LiquidModel:
    """Equivalent pendulum of the first sloshing mode.

    Attributes:
        omega_n: natural frequency, rad/s (> 0).
        xi: damping ratio, 0 <= xi < 1.
        g: gravity, m/s^2.
    """

    omega_n: float
    xi: float
    g: float = G

    def __post_init__(self) -> None:
        if not np.isfinite(self.omega_n) or self.omega_n <= 0:
            raise ModelError(f"omega_n must be a finite number > 0 rad/s, got {self.omega_n}")
        if not np.isfinite(self.xi) or not 0 <= self.xi < 1:
            raise ModelError(f"xi must satisfy 0 <= xi < 1, got {self.xi}")
        if not np.isfinite(self.g) or self.g <= 0:
            raise ModelError(f"g must be > 0 m/s^2, got {self.g}")

    @property
    def length(self) -> float:
        """Equivalent pendulum length L = g / omega_n^2, m."""
        return self.g / self.omega_n**2

    @property
    def omega_d(self) -> float:
        """Damped natural frequency, rad/s."""
        return self.omega_n * np.sqrt(1.0 - self.xi**2)

    @property
    def period(self) -> float:
        """Undamped natural period 2 pi / omega_n, s."""
        return 2.0 * np.pi / self.omega_n

    def state_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """Continuous state space of one axis: state (tau, tau'), input a (m/s^2).

        Returns:
            A (2x2) and B (2,) with ``d/dt [tau, tau'] = A [tau, tau'] + B a``.
        """
        w, z = self.omega_n, self.xi
        a_mat = np.array([[0.0, 1.0], [-w * w, -2.0 * z * w]])
        b_vec = np.array([0.0, w * w / self.g])
        return a_mat, b_vec

    def transfer_function(self):
        """python-control transfer function G(s) = mu w^2 / (s^2 + 2 xi w s + w^2), mu = 1/g."""
        import control  # local: keep the import of the core cheap

        w, z = self.omega_n, self.xi
        return control.tf([w * w / self.g], [1.0, 2.0 * z * w, w * w])


@dataclass(frozen=True)
class Discretisation:
    """Exact discretisation of one axis over a step ``dt`` for an input that is linear in time.

    With ``a(t) = a0 + (a1 - a0) (t - t0) / dt`` on the step, the state after it is exactly::

        s1 = Phi s0 + Gamma0 a0 + Gamma1 (a1 - a0)

    (zero-order hold is the special case a1 = a0). Computed with one matrix exponential of the
    augmented system, so it is exact up to rounding.
    """

    dt: float
    phi: np.ndarray
    gamma0: np.ndarray
    gamma1: np.ndarray


def discretise(model: LiquidModel, dt: float) -> Discretisation:
    """Exact ZOH/FOH discretisation of the linear model over a step ``dt`` (s)."""
    if not dt > 0:
        raise ModelError(f"time step must be > 0, got {dt}")
    a_mat, b_vec = model.state_matrices()
    # Augmented state [s, a, a_slope*dt]: d/dt a = (a1-a0)/dt, i.e. u1 := (a1 - a0) is constant.
    m = np.zeros((4, 4))
    m[:2, :2] = a_mat * dt
    m[:2, 2] = b_vec * dt
    m[2, 3] = 1.0  # a(tau) = a0 + u1 * tau, tau in [0, 1] after scaling by dt
    from scipy.linalg import expm   # here: LiquidModel alone must not import scipy (identify)

    e = expm(m)
    return Discretisation(dt=float(dt), phi=e[:2, :2], gamma0=e[:2, 2], gamma1=e[:2, 3])


def simulate_linear(model: LiquidModel, t: np.ndarray, acc: np.ndarray,
                    state0: np.ndarray | None = None, hold: str = "linear") -> np.ndarray:
    """Simulate the linear model exactly for a piecewise-linear (or piecewise-constant) input.

    Args:
        model: the liquid.
        t: sample times, shape (N,), strictly increasing, s.
        acc: horizontal pivot acceleration at the samples, shape (N, 2), m/s^2.
        state0: initial state, shape (2, 2) as [[tau_x, tau_y], [tau_x', tau_y']]; zero if None.
        hold: ``"linear"`` (input linear between samples) or ``"zoh"`` (``acc[k]`` held on
            ``[t_k, t_{k+1})``).

    Returns:
        States at the samples, shape (N, 2, 2): ``[k, 0, :]`` = tau, ``[k, 1, :]`` = tau'.
    """
    t = np.asarray(t, dtype=float)
    acc = np.asarray(acc, dtype=float)
    if acc.ndim != 2 or acc.shape[0] != t.shape[0]:
        raise ModelError(f"acc must have shape (N, k) with N = len(t) = {t.shape[0]}")
    if hold not in ("linear", "zoh"):
        raise ModelError(f"hold must be 'linear' or 'zoh', got {hold!r}")
    n = t.shape[0]
    dts = np.diff(t)
    if state0 is None and n > 2 and np.ptp(dts) <= 1e-9 * dts[0]:
        return _simulate_uniform(discretise(model, float(np.mean(dts))), acc, hold)
    out = np.zeros((n, 2, acc.shape[1]))
    if state0 is not None:
        out[0] = state0
    cache: dict[float, Discretisation] = {}
    state = out[0].copy()
    for k in range(n - 1):
        key = round(float(dts[k]), 12)
        d = cache.get(key)
        if d is None:
            d = cache[key] = discretise(model, dts[k])
        a0 = acc[k]
        da = np.zeros_like(a0) if hold == "zoh" else acc[k + 1] - a0
        state = d.phi @ state + np.outer(d.gamma0, a0) + np.outer(d.gamma1, da)
        out[k + 1] = state
    return out


def _simulate_uniform(d: Discretisation, acc: np.ndarray, hold: str) -> np.ndarray:
    """The same recurrence for a uniform step and a zero initial state, as an IIR filter.

    s_{k+1} = Phi s_k + G a_k + Gamma1 a_{k+1} (G = Gamma0 - Gamma1; Gamma1 = 0 for ZOH) has the
    transfer function adj(zI - Phi) (G + Gamma1 z) / det(zI - Phi) per state component, run by
    scipy.signal.lfilter in C instead of a Python loop over the samples. lfilter assumes zero
    input before the first sample; with s_0 = 0 and any a_0, the FOH case is split into the
    response to (a - a_0) (zero at k = 0) plus the ZOH response to the constant a_0.
    """
    from scipy.signal import lfilter

    p = d.phi
    den = np.array([1.0, -(p[0, 0] + p[1, 1]), p[0, 0] * p[1, 1] - p[0, 1] * p[1, 0]])

    def run(g1: np.ndarray, u: np.ndarray) -> np.ndarray:
        g = d.gamma0 - g1
        num0 = [g1[0], g[0] - p[1, 1] * g1[0] + p[0, 1] * g1[1], -p[1, 1] * g[0] + p[0, 1] * g[1]]
        num1 = [g1[1], p[1, 0] * g1[0] + g[1] - p[0, 0] * g1[1], p[1, 0] * g[0] - p[0, 0] * g[1]]
        return np.stack([lfilter(num0, den, u, axis=0), lfilter(num1, den, u, axis=0)], axis=1)

    if hold == "zoh":
        return run(np.zeros(2), acc)
    a0 = acc[:1]
    return run(d.gamma1, acc - a0) + run(np.zeros(2), np.broadcast_to(a0, acc.shape))

