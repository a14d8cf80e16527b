"""The container's orientation from its axis and heading, and unit quaternions.

The tilted frame is the upright frame ``Rz(yaw)`` turned by the *minimal* rotation that takes
``e_z`` to the axis ``z_c`` (about ``e_z x z_c``, by the tilt angle): the heading is kept as
the path asks and the container does not spin about its own axis more than the tilt needs.
Quaternions are unit, scalar first ``(w, x, y, z)``, the rotation of the container frame in the
robot base frame (the trajectory CSV's ``qw, qx, qy, qz``), sign fixed by continuity.
"""

from __future__ import annotations

import numpy as np


def axes_from_tangents(c: np.ndarray) -> np.ndarray:
    """Unit container axes (N, 3) for the tangents ``c = (c_x, c_y)`` (N, 2) of the tilt."""
    z = np.column_stack([c[:, 0], c[:, 1], np.ones(len(c))])
    return z / np.linalg.norm(z, axis=1, keepdims=True)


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


def quaternions(rot: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4), scalar first, of rotation matrices (N, 3, 3); consecutive ones
    on the same hemisphere (q and -q are the same rotation)."""
    r = np.asarray(rot, dtype=float)
    tr = np.trace(r, axis1=1, axis2=2)
    cand = np.stack([
        np.stack([1 + tr, r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], 1),
        np.stack([r[:, 2, 1] - r[:, 1, 2], 1 + r[:, 0, 0] - r[:, 1, 1] - r[:, 2, 2],
                  r[:, 0, 1] + r[:, 1, 0], r[:, 0, 2] + r[:, 2, 0]], 1),
        np.stack([r[:, 0, 2] - r[:, 2, 0], r[:, 0, 1] + r[:, 1, 0],
                  1 - r[:, 0, 0] + r[:, 1, 1] - r[:, 2, 2], r[:, 1, 2] + r[:, 2, 1]], 1),
        np.stack([r[:, 1, 0] - r[:, 0, 1], r[:, 0, 2] + r[:, 2, 0], r[:, 1, 2] + r[:, 2, 1],
                  1 - r[:, 0, 0] - r[:, 1, 1] + r[:, 2, 2]], 1),
    ], axis=1)
    # the best-conditioned of the four formulas: the one with the largest diagonal element
    diag = np.stack([tr, r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    best = np.argmax(diag, axis=1)
    q = cand[np.arange(len(r)), best]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0] *= -1.0
    for i in range(1, len(q)):
        if q[i] @ q[i - 1] < 0:
            q[i] = -q[i]
    return q


def rotation_from_quaternion(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of quaternions (N, 4), scalar first (normalised here)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], axis=1)
