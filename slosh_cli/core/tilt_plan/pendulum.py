"""The liquid's angle to a tilting, turning container, for the tilt planner's check: the
nonlinear spherical pendulum of ``slosh_cli.core.liquid.nonlinear`` with its damping on the
velocity *relative to the container* (``n' - w_c x n``, ``w_c`` the container's angular
velocity; docs/tilt.md, "The models"), as verify integrates it, from sampled poses. The linear
pendulum is :func:`slosh_cli.core.liquid.model.simulate_linear` itself. The tests check the
written trajectory with verify and with an independent implementation
(tests/reference_plan_tilt.py)."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import PPoly

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.liquid.nonlinear import simulate_nonlinear
from slosh_cli.core.liquid.tilt import relative_angle


def angular_velocity(t: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """World-frame angular velocities (N, 3) of sampled rotations (N, 3, 3): ``vee(R' R^T)``
    with ``R'`` by central differences."""
    rd = np.gradient(rot, t, axis=0)
    w = rd @ np.transpose(rot, (0, 2, 1))
    return 0.5 * np.column_stack([w[:, 2, 1] - w[:, 1, 2], w[:, 0, 2] - w[:, 2, 0],
                                  w[:, 1, 0] - w[:, 0, 1]])


def simulate_relative(liquid: LiquidModel, t: np.ndarray, acc: np.ndarray, axis: np.ndarray,
                      omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Surface normals (N, 3) and ``alpha_rel`` (N,) rad at the samples ``t`` (the liquid at
    rest upright at ``t[0]``), the pivot acceleration ``acc`` (N, 3) interpolated linearly
    between samples and the container's angular velocity ``omega`` (N, 3) at each interval's
    mean: :func:`slosh_cli.core.liquid.nonlinear.simulate_nonlinear`, the model ``verify``
    certifies with (compiled DOP853, the same tolerances)."""
    t = np.asarray(t, dtype=float)
    a = np.asarray(acc, dtype=float)
    slope = np.diff(a, axis=0) / np.diff(t)[:, None]
    pieces = PPoly(np.stack([slope, a[:-1]]), t)
    w = np.asarray(omega, dtype=float)
    y = simulate_nonlinear(liquid, pieces, t, omega=0.5 * (w[:-1] + w[1:]))
    n = y[:, :3]
    return n, relative_angle(n, axis)
