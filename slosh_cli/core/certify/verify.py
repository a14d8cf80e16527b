"""The certificate: an upper bound of the sloshing angle over [t0, infinity) under both models.

How the bound is obtained (for the interpolated input of :mod:`slosh_cli.core.certify.pivot`):

1. The motion is evaluated on a grid that contains every sample and subdivides each interval
   so that no step exceeds ``T_n / points_per_period`` (default 50 points per natural period).
2. Linear model: simulated exactly at the grid points (exact discretisation for the
   piecewise-linear / piecewise-constant input). Nonlinear model: DOP853 with rtol 1e-9.
3. Between grid points the tilt vector is bounded by its chord plus ``h^2/8 * 2 max|s''|``
   (:func:`slosh_cli.core.liquid.bounds.between_samples_bound`); the added margin is reported.
4. After the container comes to rest (``motion_end``): the simulated bound up to the last
   sample, then, from the last sample's state on (zero input), the linear free oscillation
   bounded by the largest singular value of its coefficient matrix; the nonlinear one simulated
   on until its energy bound is below the simulated maximum (``_nonlinear_free_bound``).

The reported ``alpha_max`` is the larger of the during-motion bound and the after-rest bound.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PPoly

from slosh_cli.core.certify.pivot import (
    PivotMotion,
    acc_on_grid,
    evaluation_grid,
    pivot_motion,
)
from slosh_cli.core.liquid.bounds import (
    between_samples_bound,
    linear_after_rest_bound,
    nonlinear_after_rest_bound,
)
from slosh_cli.core.liquid.model import LiquidModel, simulate_linear
from slosh_cli.core.liquid.nonlinear import (
    acceleration_rhs,
    simulate_nonlinear,
    sloshing_angle,
)
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import ModelError

END_SPEED_TOL = 1e-3
"""A trajectory whose end speed exceeds this (m/s) does not end at rest: nothing is certified after it."""
TILT_WARN = np.radians(1.0)
"""Container tilt above which verify warns that the model assumes an upright container, rad."""


@dataclass(frozen=True)
class ModelCertificate:
    """Result for one model. Angles in rad, times in s."""

    name: str
    alpha_max: float
    t_max: float
    phase: str
    during_bound: float
    after_bound: float | None
    margin: float
    t: np.ndarray = field(repr=False)
    alpha: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        if self.phase not in ("during", "after"):
            raise ModelError(f"phase must be 'during' or 'after', got {self.phase!r}")
        if not self.alpha_max >= self.during_bound - 1e-15:
            raise ModelError("alpha_max must bound the during-motion maximum")


@dataclass(frozen=True)
class Certificate:
    linear: ModelCertificate
    nonlinear: ModelCertificate
    alpha_lim: float | None
    motion_start: float
    motion_end: float
    ends_at_rest: bool
    max_tilt: float | None
    warnings: tuple[str, ...] = ()

    @property
    def models(self) -> dict[str, ModelCertificate]:
        return {"linear": self.linear, "nonlinear": self.nonlinear}

    def model_passed(self, name: str) -> bool | None:
        if self.alpha_lim is None:
            return None
        m = self.models[name]
        return bool(self.ends_at_rest and m.alpha_max <= self.alpha_lim)

    @property
    def passed(self) -> bool | None:
        """True if both models stay within the limit for all time; None without a limit."""
        if self.alpha_lim is None:
            return None
        return bool(self.model_passed("linear") and self.model_passed("nonlinear"))


MAX_FREE_PERIODS = 40.0
"""Longest free swing the nonlinear after-rest bound simulates, in natural periods."""


def _nonlinear_upper(model: LiquidModel, y: np.ndarray, a_right: np.ndarray, a_left: np.ndarray,
                     grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|n_xy| / |n| at the grid points and the upper bound of the angle on each interval."""
    n, nd = y[:, :3], y[:, 3:]
    s = np.linalg.norm(n[:, :2], axis=1) / np.linalg.norm(n, axis=1)
    ndd = np.maximum(np.linalg.norm(acceleration_rhs(model, n, nd, a_right)[:, :2], axis=1),
                     np.linalg.norm(acceleration_rhs(model, n, nd, a_left)[:, :2], axis=1))
    s_up, _ = between_samples_bound(s, ndd, grid)
    upright = (n[:-1, 2] > 0) & (n[1:, 2] > 0)
    return s, np.where(upright, np.arcsin(np.clip(s_up, 0.0, 1.0)), np.pi)


def _nonlinear_free_bound(model: LiquidModel, y_end: np.ndarray, simulated_max: float, h: float,
                          chunk_periods: float = 3.0) -> float:
    """Bound of the nonlinear angle for all time after ``y_end`` with the pivot at rest, rad.

    The energy bound (:func:`nonlinear_after_rest_bound`) is exact for a planar swing but loose for
    an elliptic one (whose kinetic energy never vanishes: up to sqrt(2) for a circular swing).
    Damping only lowers the energy, so the free swing is simulated chunk by chunk (step ``h``,
    the same between-samples bound as during the motion) until the energy bound at the end of
    the simulated swing is below its simulated maximum, or for at most ``MAX_FREE_PERIODS``:
    the result is max(simulated maximum, energy bound at the end), valid for all later time.
    """
    best = simulated_max
    y = np.asarray(y_end, dtype=float)
    e_bound = nonlinear_after_rest_bound(model, y[:3], y[3:])
    chunk = chunk_periods * model.period
    grid = np.linspace(0.0, chunk, int(np.ceil(chunk / h)) + 1)
    zero_acc = np.zeros((grid.size, 3))
    rest = PPoly(np.zeros((1, 1, 3)), np.array([0.0, chunk]))
    periods = 0.0
    while e_bound > best and periods < MAX_FREE_PERIODS:
        ys = simulate_nonlinear(model, rest, grid, state0=y)
        best = max(best, float(np.max(_nonlinear_upper(model, ys, zero_acc, zero_acc, grid)[1])))
        y = ys[-1]
        e_bound = nonlinear_after_rest_bound(model, y[:3], y[3:])
        periods += chunk_periods
    return max(best, e_bound)


def _with_rest_tail(acc: PPoly, t_end: float) -> PPoly:
    """The acceleration PPoly extended by a zero segment up to ``t_end`` (container at rest)."""
    if t_end <= acc.x[-1]:
        return acc
    c = np.zeros((acc.c.shape[0], 1, acc.c.shape[2]))
    out = PPoly(acc.c.copy(), acc.x.copy(), extrapolate=True)
    out.extend(c, np.array([t_end]))
    return out


def _finish(name: str, grid: np.ndarray, mag: np.ndarray, alpha: np.ndarray, upper: np.ndarray,
            margin: float, motion_end: float, after: float | None) -> ModelCertificate:
    during_mask = grid[1:] <= motion_end + 1e-12
    during = float(np.max(upper[during_mask], initial=0.0))
    if after is not None and after > during:
        after_idx = np.nonzero(grid >= motion_end)[0]
        k = int(after_idx[np.argmax(alpha[after_idx])])
        return ModelCertificate(name, after, float(grid[k]), "after", during, after, margin, grid, alpha)
    idx = np.nonzero(grid <= motion_end + 1e-12)[0]
    k = int(idx[np.argmax(alpha[idx])])
    best = during if after is None else max(during, after)
    return ModelCertificate(name, best, float(grid[k]), "during", during, after, margin, grid, alpha)


def certify(traj: Trajectory, model: LiquidModel, alpha_lim: float | None = None,
            positions: np.ndarray | None = None, rotations: np.ndarray | None = None,
            points_per_period: int = 50, after_periods: float = 3.0) -> Certificate:
    """Certify the maximum sloshing angle of a trajectory under the linear and nonlinear models.

    Args:
        traj: the trajectory (container positions in ``traj.position`` unless ``positions``).
        model: the liquid.
        alpha_lim: the limit, rad, or None.
        positions: container positions (N, 3) if not in ``traj`` (e.g. from forward kinematics).
        rotations: container orientations (N, 3, 3), if known (for the tilt check).
        points_per_period: evaluation density, points per natural period (>= 8).
        after_periods: free oscillation simulated after the motion (the curve, t_max and the
            nonlinear after-rest bound, which is the simulated maximum over this window and the
            energy bound at its end).
    """
    if points_per_period < 8:
        raise ModelError("points_per_period must be >= 8")
    if alpha_lim is not None and not alpha_lim > 0:
        raise ModelError(f"alpha_lim must be > 0, got {alpha_lim}")
    pos = traj.position if positions is None else np.asarray(positions, dtype=float)
    if pos is None or pos.shape != (traj.n, 3):
        raise ModelError("certify needs container positions (N, 3)")
    warnings: list[str] = []
    motion = pivot_motion(traj, pos)
    ends_at_rest = bool(np.linalg.norm(motion.v_end) <= END_SPEED_TOL)
    if not ends_at_rest:
        warnings.append(f"the container still moves at {np.linalg.norm(motion.v_end):.3g} m/s at the "
                        "last sample: nothing can be certified after the trajectory")
    if np.linalg.norm(motion.v_start) > END_SPEED_TOL:
        warnings.append("the container moves at the first sample; the liquid is assumed at rest there")
    max_tilt = None
    if rotations is not None:
        tilt = np.arccos(np.clip(np.asarray(rotations)[:, 2, 2], -1.0, 1.0))
        max_tilt = float(np.max(tilt))
        if max_tilt > TILT_WARN:
            warnings.append(f"the container tilts up to {np.degrees(max_tilt):.2f} deg from vertical; "
                            "the sloshing models assume an upright container")
    t_last = float(traj.t[-1])
    motion_end = motion.motion_end if ends_at_rest else t_last
    t_stop = max(t_last, motion_end + after_periods * model.period) if ends_at_rest else t_last
    acc = _with_rest_tail(motion.acc, t_stop)
    knots = np.concatenate([traj.t, [t_stop]]) if t_stop > t_last else traj.t
    grid = evaluation_grid(knots, model.period / points_per_period)
    a_right, a_left = acc_on_grid(PivotMotion(acc, motion.hold, motion.v_start, motion.v_end,
                                              motion.motion_start, motion.motion_end), grid)
    # -- linear model (horizontal acceleration only, as eq. 10)
    states = simulate_linear(model, grid, a_right[:, :2], hold=motion.hold)
    tau, tau_d = states[:, 0, :], states[:, 1, :]
    w2, cd, inv_l = model.omega_n**2, 2 * model.xi * model.omega_n, 1.0 / model.length
    dd = np.maximum(np.linalg.norm(a_right[:, :2] * inv_l - cd * tau_d - w2 * tau, axis=1),
                    np.linalg.norm(a_left[:, :2] * inv_l - cd * tau_d - w2 * tau, axis=1))
    mag = np.linalg.norm(tau, axis=1)
    upper, margin = between_samples_bound(mag, dd, grid)
    # After the motion: the simulated bound up to the last sample (the input may still carry
    # sub-threshold creep there), then the free-oscillation bound from the last sample's state
    # (the input is exactly zero after it).
    k_last = int(np.searchsorted(grid, t_last - 1e-12))
    rest_iv = (grid[:-1] >= motion_end - 1e-12) & (grid[1:] <= t_last + 1e-12)
    after_lin = None
    if ends_at_rest:
        after_lin = max(linear_after_rest_bound(model, tau[k_last], tau_d[k_last]),
                        float(np.max(upper[rest_iv], initial=0.0)))
    lin = _finish("linear", grid, mag, mag, upper, margin, motion_end, after_lin)
    # -- nonlinear model (full 3-D pivot acceleration)
    y = simulate_nonlinear(model, acc, grid)
    n = y[:, :3]
    alpha = sloshing_angle(n)
    s, up_alpha = _nonlinear_upper(model, y, a_right, a_left, grid)
    after_nl = None
    if ends_at_rest:
        tail_iv = grid[:-1] >= motion_end - 1e-12
        after_nl = _nonlinear_free_bound(model, y[-1], float(np.max(up_alpha[tail_iv], initial=0.0)),
                                         model.period / points_per_period)
    nl_margin = float(np.max(up_alpha - np.maximum(alpha[:-1], alpha[1:]), initial=0.0))
    nl = _finish("nonlinear", grid, s, alpha, up_alpha, max(nl_margin, 0.0), motion_end, after_nl)
    return Certificate(linear=lin, nonlinear=nl, alpha_lim=alpha_lim, motion_start=motion.motion_start,
                       motion_end=motion_end, ends_at_rest=ends_at_rest, max_tilt=max_tilt,
                       warnings=tuple(warnings))
