"""Baseline: time-optimal path parameterisation (TOPP-RA, ``toppra``) with a quasi-static tilt limit.

The geometric path of one rest-to-rest segment is a cubic spline through its waypoints
(a straight line for two), parameterised by chord length, in the coordinates
``(x, y, z[, yaw])``. TOPP-RA finds the fastest timing along it under

* per-coordinate velocity and acceleration limits (the task limits, per axis as in the paper's
  (4d)/(4e); yaw limits for the 4th coordinate);
* the quasi-static anti-spill rule ``|a_horizontal| <= g tan(alpha_lim)``: in steady state the
  liquid surface tilts by ``atan(|a_h| / g)``. The disc is replaced by the inscribed regular
  polygon with ``polygon_sides`` sides (conservative by ``1 - cos(pi / sides)``, 0.5 % for 32),
  because TOPP-RA takes linear constraints in (s'', s'^2).

The parameterisation has constant path acceleration on each grid interval
(``ParametrizeConstAccel``); on a straight line the limits then hold in continuous time, on a
curve exactly at the grid points. Nothing here models the liquid's dynamics: the rule ignores
the oscillation a fast change of acceleration excites, which is what the benchmark measures.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from slosh_cli.core.liquid.model import G
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import InfeasibleError, ModelError


@dataclass(frozen=True)
class ToppraResult:
    """A TOPP-RA timed segment, sampled uniformly with a step <= the requested dt.

    Attributes:
        time: motion duration, s.
        t: sample times (n,), from 0 to ``time``.
        coords: path coordinates at the samples (n, d): x, y, z (m) [, yaw (rad)].
        velocity, acceleration: their time derivatives, (n, d).
        gridpoints: number of TOPP-RA grid points used.
    """

    time: float
    t: np.ndarray
    coords: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    gridpoints: int

    def __post_init__(self) -> None:
        n = np.asarray(self.t).shape[0]
        for name in ("coords", "velocity", "acceleration"):
            val = np.asarray(getattr(self, name), dtype=float)
            if val.ndim != 2 or val.shape[0] != n or val.shape[1] < 3:
                raise ModelError(f"ToppraResult.{name} must have shape ({n}, d >= 3)")
            object.__setattr__(self, name, val)

    def to_trajectory(self) -> Trajectory:
        """Container trajectory (positions, yaw if planned, velocity, acceleration)."""
        yaw = self.coords[:, 3] if self.coords.shape[1] > 3 else None
        return Trajectory(t=self.t, position=self.coords[:, :3], yaw=yaw,
                          velocity=self.velocity[:, :3], acceleration=self.acceleration[:, :3],
                          acc_hold="linear")


def _limits(value, d: int, name: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (d,)).copy()
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ModelError(f"{name} limits must be finite and > 0, got {value}")
    return arr


def toppra_segment(waypoints, velocity, acceleration, alpha_lim: float, dt: float = 0.004, *,
                   g: float = G, gridpoints: int | None = None,
                   polygon_sides: int = 32) -> ToppraResult:
    """Time-optimal rest-to-rest timing along the spline through ``waypoints``.

    Args:
        waypoints: (M, d), M >= 2, d = 3 (x, y, z in m) or 4 (plus yaw in rad).
        velocity, acceleration: per-coordinate limits (scalar or (d,)), m/s, m/s^2 (rad/s...).
        alpha_lim: quasi-static tilt limit, rad (inf: none), ``|a_xy| <= g tan(alpha_lim)``.
        dt: output sample step upper bound, s.
        gridpoints: TOPP-RA grid size (default: 100 per waypoint interval, at least 200).
        polygon_sides: sides of the polygon that replaces the disc of horizontal accelerations.

    Raises:
        ModelError: bad arguments. InfeasibleError: toppra found no parameterisation.
    """
    from slosh_cli.core.baselines.toppra_import import import_toppra

    toppra = import_toppra()
    algo, constraint = toppra.algorithm, toppra.constraint

    toppra.setup_logging("WARNING")
    wp = np.asarray(waypoints, dtype=float)
    if wp.ndim != 2 or wp.shape[0] < 2 or wp.shape[1] not in (3, 4) or not np.all(np.isfinite(wp)):
        raise ModelError("waypoints must be an (M >= 2, 3 or 4) array of finite numbers")
    d = wp.shape[1]
    vmax, amax = _limits(velocity, d, "velocity"), _limits(acceleration, d, "acceleration")
    if np.isnan(alpha_lim) or alpha_lim < 0 or alpha_lim >= np.pi / 2 and np.isfinite(alpha_lim):
        raise ModelError(f"alpha_lim must be in [0, 90) deg or inf, got {alpha_lim} rad")
    if not dt > 0 or polygon_sides < 3:
        raise ModelError("dt must be > 0 and polygon_sides >= 3")
    chord = np.linalg.norm(np.diff(wp, axis=0), axis=1)
    if np.any(chord <= 0):
        raise ModelError("consecutive waypoints of a segment must differ")
    ss = np.concatenate([[0.0], np.cumsum(chord)])
    path = toppra.SplineInterpolator(ss, wp, bc_type="natural" if wp.shape[0] > 2 else "not-a-knot")
    if gridpoints is None:
        gridpoints = max(200, 100 * (wp.shape[0] - 1))
    grid = np.linspace(0.0, ss[-1], int(gridpoints))
    cons = [constraint.JointVelocityConstraint(np.stack([-vmax, vmax], axis=1)),
            constraint.JointAccelerationConstraint(np.stack([-amax, amax], axis=1))]
    if np.isfinite(alpha_lim):
        r = g * np.tan(alpha_lim) * np.cos(np.pi / polygon_sides)
        ang = 2 * np.pi * np.arange(polygon_sides) / polygon_sides
        f_mat = np.stack([np.cos(ang), np.sin(ang)], axis=1)
        g_vec = np.full(polygon_sides, r)
        cons.append(constraint.SecondOrderConstraint(
            lambda q, qd, qdd: np.asarray(qdd)[:2], lambda q: f_mat, lambda q: g_vec, dof=d,
            discretization_scheme=constraint.DiscretizationType.Interpolation))
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)  # toppra's nan on failure
            inst = algo.TOPPRA(cons, path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
            traj = inst.compute_trajectory(0.0, 0.0)
    except Exception as exc:
        raise InfeasibleError(f"toppra failed: {exc}") from exc
    if traj is None or not np.isfinite(traj.duration) or traj.duration <= 0:
        raise InfeasibleError("toppra found no time parameterisation of the segment "
                              "(a zero tilt limit with horizontal motion?)")
    total = float(traj.duration)
    n = int(np.ceil(total / dt - 1e-9)) + 1
    t = np.linspace(0.0, total, max(n, 2))
    q, qd, qdd = traj(t), traj(t, 1), traj(t, 2)
    return ToppraResult(time=total, t=t, coords=q, velocity=qd, acceleration=qdd,
                        gridpoints=int(gridpoints))

