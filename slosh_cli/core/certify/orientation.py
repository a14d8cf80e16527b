"""The container's orientation between samples: the second input of a tilted or rotating
container's certificate (the first is the pivot acceleration of :mod:`.pivot`).

Interpolation (README, "What verify certifies"; docs/tilt.md): between two samples the container
turns about one fixed axis at a constant rate — the geodesic (slerp) from ``R_k`` to ``R_k+1``:
``R(t) = exp((t - t_k) [w_k]x) R_k`` with the world-frame angular velocity
``w_k = R_k log(R_k^T R_k+1) / (t_k+1 - t_k)``, constant on the interval. After the last sample
the container holds its last orientation (``w = 0``), as its position is held (the container is
at rest there). The pendulum sees ``w`` only through its damping, which acts on the motion
relative to the container: a jump of ``w`` at a sample is a jump of the input, as a held
acceleration is, and the integrator restarts there.

The tilt vector of the axis, used by the linear model, is the axis's tilt angle along its
horizontal direction, ``tau_c = theta (z_x, z_y) / |z_xy|``: the small-angle counterpart of the
liquid's tilt vector ``tau`` (whose length the linear model takes as its angle), exact for a
static tilt (``|tau - tau_c| = theta`` for a liquid at rest).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from slosh_cli.core.certify.pivot import end_slope_bound
from slosh_cli.errors import ModelError

REST_RATE = 1e-4
"""Turning rate below which the container counts as not turning, rad/s (as REST_SPEED, m/s)."""
END_RATE_TOL = 1e-3
"""A container turning faster than this at the last sample (rad/s) does not end at rest."""
END_RATE_SAMPLES = 4
"""The last samples whose orientations estimate the end rate (pivot.end_slope_bound)."""
UPRIGHT_TOL = 1e-9
"""Largest tilt (rad) and turn between samples of a container treated as upright and still."""
_POLE = 1e-6
"""Below this distance of the axis from the vertical (sin of its tilt) the tilt vector's second
derivative is taken as that of (z_x, z_y): they differ by O(theta) |w|^2 there."""


@dataclass(frozen=True)
class ContainerOrientation:
    """The sampled orientations and the interpolation's angular velocities.

    Attributes:
        t: sample times (N,), s.
        rot: container frame in the base frame at the samples (N, 3, 3).
        omega: world-frame angular velocity on each sample interval (N-1, 3), rad/s.
    """

    t: np.ndarray
    rot: np.ndarray
    omega: np.ndarray

    @property
    def max_tilt(self) -> float:
        return float(np.max(tilt_angles(self.rot[:, :, 2])))

    @property
    def end_tilt(self) -> float:
        return float(tilt_angles(self.rot[-1, :, 2]))

    @property
    def upright_and_still(self) -> bool:
        """Axis vertical and no turn at all: the upright models apply unchanged."""
        turns = np.linalg.norm(self.omega, axis=1) * np.diff(self.t)
        return self.max_tilt <= UPRIGHT_TOL and float(np.max(turns, initial=0.0)) <= UPRIGHT_TOL

    def turning_span(self) -> tuple[float, float] | None:
        """(first, last) time the container turns faster than REST_RATE, or None."""
        idx = np.nonzero(np.linalg.norm(self.omega, axis=1) > REST_RATE)[0]
        if idx.size == 0:
            return None
        return float(self.t[idx[0]]), float(self.t[idx[-1] + 1])

    def end_rate(self) -> tuple[float, float]:
        """The turning rate at the last sample, at most, and the rest threshold, rad/s.

        As the container's end speed from its positions (:func:`.pivot.end_slope_bound`): the
        slope at the last sample of the parabola through the last three orientations (their
        rotation vectors from the last one) plus its error.
        """
        if self.t.size < 3:
            return float(np.linalg.norm(self.omega[-1])), END_RATE_TOL
        k = min(END_RATE_SAMPLES, self.t.size)
        last = Rotation.from_matrix(self.rot[-1])
        r = (last.inv() * Rotation.from_matrix(self.rot[-k:])).as_rotvec()  # body frame, r[-1] = 0
        return end_slope_bound(self.t[-k:], r), END_RATE_TOL

    def omega_at(self, times: np.ndarray) -> np.ndarray:
        """Angular velocity on the interval starting at each time (0 from the last sample on)."""
        k = np.searchsorted(self.t, times, side="right") - 1
        out = np.zeros((np.size(times), 3))
        inside = (k >= 0) & (k < self.t.size - 1)
        out[inside] = self.omega[k[inside]]
        return out

    def rotations_at(self, times: np.ndarray) -> np.ndarray:
        """Interpolated orientations (M, 3, 3) at ``times`` (held outside the samples)."""
        times = np.asarray(times, dtype=float)
        k = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, self.t.size - 1)
        dt = np.clip(times - self.t[k], 0.0, None)
        w = self.omega_at(times)
        turn = Rotation.from_rotvec(w * dt[:, None])
        return (turn * Rotation.from_matrix(self.rot[k])).as_matrix()


def container_orientation(t: np.ndarray, rotations: np.ndarray) -> ContainerOrientation:
    """The interpolation of sampled orientations (N, 3, 3) at times ``t`` (N,)."""
    t = np.asarray(t, dtype=float)
    rot = np.asarray(rotations, dtype=float)
    if rot.shape != (t.size, 3, 3) or not np.all(np.isfinite(rot)):
        raise ModelError(f"rotations must be finite (N, 3, 3) with N = {t.size}, got {rot.shape}")
    r = Rotation.from_matrix(rot)
    rel = (r[:-1].inv() * r[1:]).as_rotvec()            # body frame, the shorter way round
    omega = np.einsum("kij,kj->ki", r[:-1].as_matrix(), rel) / np.diff(t)[:, None]
    return ContainerOrientation(t=t, rot=r.as_matrix(), omega=omega)


def tilt_angles(axis: np.ndarray) -> np.ndarray:
    """Angle of unit axes (..., 3) from the vertical, rad (atan2: accurate near zero)."""
    axis = np.asarray(axis, dtype=float)
    return np.arctan2(np.hypot(axis[..., 0], axis[..., 1]), axis[..., 2])


def axis_tilt_vectors(axis: np.ndarray) -> np.ndarray:
    """``tau_c = theta (z_x, z_y) / |z_xy|`` for unit axes (..., 3); (0, 0) for a vertical one."""
    axis = np.asarray(axis, dtype=float)
    rho = np.hypot(axis[..., 0], axis[..., 1])
    theta = np.arctan2(rho, axis[..., 2])
    scale = np.divide(theta, rho, out=np.ones_like(rho), where=rho > 0)
    return axis[..., :2] * scale[..., None]


def axis_tilt_vector_dd(axis: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """|tau_c''| for unit axes (K, 3) turning at constant angular velocities (K, 3).

    With z' = w x z, z'' = w x (w x z), polar coordinates of the axis (theta from the vertical,
    psi its azimuth) and ``tau_c = theta e_r``:
    ``tau_c'' = (theta'' - theta psi'^2) e_r + (theta psi'' + 2 theta' psi') e_psi``.
    """
    z = np.asarray(axis, dtype=float)
    w = np.asarray(omega, dtype=float)
    zd = np.cross(w, z)
    zdd = np.cross(w, zd)
    rho = np.hypot(z[:, 0], z[:, 1])
    c, cd, cdd = z[:, 2], zd[:, 2], zdd[:, 2]
    safe = np.maximum(rho, _POLE)
    er = z[:, :2] / safe[:, None]
    ep = np.stack([-er[:, 1], er[:, 0]], axis=1)
    rho_d = np.sum(zd[:, :2] * er, axis=1)
    psi_d = np.sum(zd[:, :2] * ep, axis=1) / safe
    rho_dd = np.sum(zdd[:, :2] * er, axis=1) + rho * psi_d**2
    psi_dd = (np.sum(zdd[:, :2] * ep, axis=1) - 2.0 * rho_d * psi_d) / safe
    theta = np.arctan2(rho, c)
    theta_d = c * rho_d - rho * cd
    theta_dd = c * rho_dd - rho * cdd
    radial = theta_dd - theta * psi_d**2
    across = theta * psi_dd + 2.0 * theta_d * psi_d
    exact = np.hypot(radial, across)
    near = np.linalg.norm(zdd[:, :2], axis=1) + 2.0 * _POLE * np.sum(w * w, axis=1)
    return np.where(rho > _POLE, exact, near)
