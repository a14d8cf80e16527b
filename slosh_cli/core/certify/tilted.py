"""Both models' bounds of ``alpha_rel``, the angle between the liquid surface and the axis of a
tilted or turning container (the orientation interpolated by :mod:`.orientation`).

What spills is the surface relative to the container's axis and rim, not to the vertical
(docs/tilt.md). The pendulum itself hangs from the pivot (the container frame origin, on the
axis) and is driven by the pivot's full acceleration as before; the container's orientation
enters the nonlinear model through the damping, which acts on the motion relative to the
container (``n' - w_c x n``), and both models through the angle measured:

* nonlinear: ``alpha_rel = angle(n, z_c)``, i.e. the angle from ``e_z`` of ``m = R^T n``, the
  normal seen from the container. Between evaluation points the chord bound of
  :func:`slosh_cli.core.liquid.bounds.angle_between_samples_bound` applies to ``m`` with
  ``m'' = R^T (n'' - 2 w x n' + w x (w x n))`` (``w`` constant on an interval, so ``w' = 0``).
* linear (small angles): ``alpha_rel = |tau - tau_c|``, ``tau`` the linear model's tilt vector
  (paper eq. 10, unchanged: horizontal acceleration, damping on ``tau'``), ``tau_c`` the axis's
  tilt vector; between points the chord bound of ``tau - tau_c`` with ``|tau''| + |tau_c''|``.
* after rest the container holds its last orientation, tilted ``theta_end``; the free swing hangs
  about the vertical, so by the triangle inequality on the sphere ``alpha_rel <= alpha +
  theta_end`` with ``alpha``'s after-rest bound from the vertical (exact for a planar swing in
  the plane of the tilt). The simulated free swing is evaluated exactly before that takes over.
"""

from __future__ import annotations

import numpy as np

from slosh_cli.core.certify.orientation import (
    ContainerOrientation,
    axis_tilt_vector_dd,
    axis_tilt_vectors,
)
from slosh_cli.core.liquid.bounds import (
    angle_between_samples_bound,
    between_samples_bound,
    linear_after_rest_bound,
)
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.liquid.nonlinear import acceleration_rhs, sloshing_angle


class TiltedInput:
    """The orientation on an evaluation grid: rotations and axes at the points, the angular
    velocity on each interval (zero after the last sample)."""

    def __init__(self, orient: ContainerOrientation, grid: np.ndarray) -> None:
        self.orient = orient
        self.rot = orient.rotations_at(grid)
        self.axis = self.rot[:, :, 2]
        self.omega = orient.omega_at(grid[:-1])

    def piece_omegas(self, breakpoints: np.ndarray) -> np.ndarray:
        """The angular velocity on each piece of the pivot input (P, 3)."""
        return self.orient.omega_at(np.asarray(breakpoints)[:-1])


def linear_relative(model: LiquidModel, grid, a_start, a_end, tin: TiltedInput,
                    after_from: float | None):
    """(|tau - tau_c| at the points, per-interval bounds, margin, after-rest bound, its margin)."""
    from slosh_cli.core.certify.linear_response import linear_on_grid

    states = linear_on_grid(model, grid, a_start[:, :2], a_end[:, :2])
    tau, tau_d = states[:, 0, :], states[:, 1, :]
    tau_c = axis_tilt_vectors(tin.axis)
    w2, cd, inv_l = model.omega_n**2, 2 * model.xi * model.omega_n, 1.0 / model.length
    dd = np.stack([np.linalg.norm(a_start[:, :2] * inv_l - cd * tau_d[:-1] - w2 * tau[:-1], axis=1)
                   + axis_tilt_vector_dd(tin.axis[:-1], tin.omega),
                   np.linalg.norm(a_end[:, :2] * inv_l - cd * tau_d[1:] - w2 * tau[1:], axis=1)
                   + axis_tilt_vector_dd(tin.axis[1:], tin.omega)], axis=1)
    mag = np.linalg.norm(tau - tau_c, axis=1)
    upper, margin = between_samples_bound(mag, dd, grid)
    after = after_margin = None
    if after_from is not None:
        simulated = float(np.max(upper[grid[:-1] >= after_from - 1e-12], initial=0.0))
        closed = linear_after_rest_bound(model, tau[-1], tau_d[-1]) + float(np.linalg.norm(tau_c[-1]))
        after, after_margin = max(simulated, closed), max(0.0, closed - simulated)
    return mag, upper, margin, after, after_margin


def relative_normals(y: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """``m = R^T n``: the surface normals seen from the container (M, 3)."""
    return np.einsum("kji,kj->ki", rot, y[:, :3])


def relative_angles(y: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """``alpha_rel`` at the points, rad."""
    return sloshing_angle(relative_normals(y, rot))


def _m_dd(model, y, acc, omega, rot):
    n, nd = y[:, :3], y[:, 3:]
    n_dd = acceleration_rhs(model, n, nd, acc, omega)
    world = n_dd - 2.0 * np.cross(omega, nd) + np.cross(omega, np.cross(omega, n))
    return np.einsum("kji,kj->ki", rot, world)


def nonlinear_relative_upper(model: LiquidModel, y, a_start, a_end, grid, rot, omega):
    """Per-interval bounds of ``alpha_rel`` and the largest amount they add (rad).

    Args:
        y: (M, 6) pendulum states at the grid; rot: (M, 3, 3) orientations at the grid;
        omega: (M-1, 3) the angular velocity on each interval; a_start, a_end: (M-1, 3).
    """
    m = relative_normals(y, rot)
    m_dd = np.stack([_m_dd(model, y[:-1], a_start, omega, rot[:-1]),
                     _m_dd(model, y[1:], a_end, omega, rot[1:])], axis=1)
    return angle_between_samples_bound(m, m_dd, grid)
