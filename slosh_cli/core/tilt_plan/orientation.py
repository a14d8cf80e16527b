"""The container's orientation from its axis and heading.

The tilted frame is the upright frame ``Rz(yaw)`` turned by the *minimal* rotation that takes
``e_z`` to the axis ``z_c`` (about ``e_z x z_c``, by the tilt angle): the heading is kept as
the path asks and the container does not spin about its own axis more than the tilt needs.
The trajectory CSV writes these as quaternions (``qw, qx, qy, qz``, slosh_cli/io/traj_csv.py).
"""

from __future__ import annotations

import numpy as np


def axes_from_tangents(c: np.ndarray) -> np.ndarray:
    """Unit container axes (N, 3) for the tangents ``c = (c_x, c_y)`` (N, 2) of the tilt."""
    z = np.column_stack([c[:, 0], c[:, 1], np.ones(len(c))])
    return z / np.linalg.norm(z, axis=1, keepdims=True)


def axes_from_tilt_vectors(e: np.ndarray) -> np.ndarray:
    """Unit axes (N, 3) of tilt vectors ``theta u`` (N, 2) (tilt angle times the unit direction
    of the lean): the inverse of :func:`slosh_cli.core.certify.orientation.axis_tilt_vectors`."""
    th = np.linalg.norm(e, axis=1)
    sinc = np.divide(np.sin(th), th, out=np.ones_like(th), where=th > 0)
    return np.column_stack([e * sinc[:, None], np.cos(th)])


def tilt_rotations(axes: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3): ``R(e_z -> z_c) Rz(yaw)`` (Rodrigues, minimal rotation)."""
    z = np.asarray(axes, dtype=float)
    n = len(z)
    cz, sz = np.cos(yaw), np.sin(yaw)
    rz = np.zeros((n, 3, 3))
    rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1], rz[:, 2, 2] = cz, -sz, sz, cz, 1.0
    # R(e_z -> z) = I + [k]x + [k]x^2 / (1 + cos), k = e_z x z, cos = z_z (no 180 deg tilts here)
    k = np.column_stack([-z[:, 1], z[:, 0], np.zeros(n)])
    kx = np.zeros((n, 3, 3))
    kx[:, 0, 1], kx[:, 0, 2] = -k[:, 2], k[:, 1]
    kx[:, 1, 0], kx[:, 1, 2] = k[:, 2], -k[:, 0]
    kx[:, 2, 0], kx[:, 2, 1] = -k[:, 1], k[:, 0]
    r_tilt = np.eye(3)[None] + kx + (kx @ kx) / (1.0 + z[:, 2])[:, None, None]
    return r_tilt @ rz
