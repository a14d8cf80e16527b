"""Tilted-container kinematics: the liquid's pendulum direction, the container axis that follows
it within a tilt limit, and the relative angle between the liquid surface and the container.

With the container tilted (tilt compensation, as in Muchacho et al., IROS 2022, who align the
container with the liquid's equivalent pendulum), what spills is not the surface's angle to the
vertical but its angle to the *container's axis*: ``alpha_rel = angle(n, z_c)``, ``n`` the
surface normal, ``z_c`` the container's z axis (both world frame).

The nonlinear pendulum (``slosh_cli.core.liquid.nonlinear``:
``n'' = P_n (g e_z + a)/L - ...``) is at rest relative to the pivot where ``P_n (g e_z + a) = 0``,
i.e. ``n`` along ``g e_z + a`` (``a`` the pivot's acceleration): the *pendulum direction* a
container axis should follow so that the liquid stays level in it. Not yet used by the planner
or by the certificate (only the upright modes exist); a planning mode with ``tilt`` would use
:func:`limited_axis` for its container axis and certify ``alpha_rel``.
"""

from __future__ import annotations

import numpy as np

from slosh_cli.core.liquid.model import G
from slosh_cli.errors import ModelError

E_Z = np.array([0.0, 0.0, 1.0])


def pendulum_direction(acc: np.ndarray, g: float = G) -> np.ndarray:
    """Unit vectors along ``g e_z + a`` for pivot accelerations ``acc`` (..., 3), m/s^2: the
    surface normal of the liquid at rest relative to a container accelerating at ``a``.

    Raises:
        ModelError: an acceleration cancels gravity (no direction).
    """
    f = np.asarray(acc, dtype=float) + g * E_Z
    norm = np.linalg.norm(f, axis=-1, keepdims=True)
    if np.any(norm <= 1e-9 * g):
        raise ModelError("an acceleration of -g e_z leaves the pendulum without a direction")
    return f / norm


def relative_angle(n: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """``alpha_rel``: the angle between the surface normals ``n`` (..., 3) and the container axes
    ``axis`` (..., 3), rad (neither needs to be normalised). ``atan2(|n x z|, n . z)`` rather
    than ``arccos``, which loses half the digits near zero, where the limit is checked."""
    n = np.asarray(n, dtype=float)
    z = np.asarray(axis, dtype=float)
    return np.arctan2(np.linalg.norm(np.cross(n, z), axis=-1), np.sum(n * z, axis=-1))


def limited_axis(direction: np.ndarray, tilt_max: float) -> np.ndarray:
    """The container axis nearest ``direction`` (unit vectors (..., 3)) that is tilted at most
    ``tilt_max`` (rad) from the vertical: ``direction`` itself if it is within, else the vector
    at ``tilt_max`` in the vertical plane through it (the rotation about ``e_z x direction``).

    Raises:
        ModelError: ``tilt_max`` outside [0, 90) deg, or a direction beyond it points straight
            down (no vertical plane through it).
    """
    if not 0.0 <= tilt_max < np.pi / 2:
        raise ModelError(f"tilt_max must be in [0, 90) deg, got {np.degrees(tilt_max)} deg")
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    tilt = relative_angle(d, np.broadcast_to(E_Z, d.shape))
    horiz = d.copy()
    horiz[..., 2] = 0.0
    h = np.linalg.norm(horiz, axis=-1, keepdims=True)
    if np.any((tilt > tilt_max) & (h[..., 0] <= 1e-12)):
        raise ModelError("a direction pointing straight down has no vertical plane to tilt in")
    unit_h = np.divide(horiz, h, out=np.zeros_like(horiz), where=h > 0)
    clipped = np.cos(tilt_max) * E_Z + np.sin(tilt_max) * unit_h
    return np.where((tilt <= tilt_max)[..., None], d, clipped)
