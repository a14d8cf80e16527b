"""An independent reference for tilted containers: the liquid's angle to the container axis
(alpha_rel) from a trajectory CSV's joints alone.

Until ``slosh verify`` certifies alpha_rel for tilted containers, the tilt plan's tests use
this module; it shares no code with the planner's own check (slosh_cli/core/tilt_plan): the
container's pose comes from the joints through the robot's forward kinematics, the pivot's
acceleration from a cubic spline through the positions, the container's angular velocity from
the spline of its quaternions (w = 2 q' q*), and the spherical pendulum (docs/physics-notes.md,
section 1; the damping on the velocity relative to the container) is integrated with
X.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

G = 9.80665


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], 1)


def alpha_rel_from_poses(t, position, quat, omega_n, xi, t_end=None):
    """(times, alpha_rel rad, container axes) of the nonlinear pendulum in the container whose
    origin moves along ``position`` (N, 3) with orientation ``quat`` (N, 4, scalar first),
    the liquid at rest upright at ``t[0]``; integrated to ``t_end`` (default the last sample;
    the pose held after it)."""
    length = G / omega_n**2
    pos = CubicSpline(t, position, bc_type="clamped")
    acc = pos.derivative(2)
    qs = CubicSpline(t, quat)
    qd = qs.derivative(1)
    t_end = t[-1] if t_end is None else t_end

    def omega(tt):
        tc = min(tt, t[-1])
        q = qs(tc)
        q = q / np.linalg.norm(q)
        if tt > t[-1]:
            return np.zeros(3), q
        conj = q * np.array([1, -1, -1, -1])
        return 2.0 * _quat_mul(qd(tc)[None], conj[None])[0, 1:], q

    def rhs(tt, y):
        n, v = y[:3], y[3:]
        a = acc(min(tt, t[-1])) if tt <= t[-1] else np.zeros(3)
        w, _ = omega(tt)
        f = a + np.array([0, 0, G])
        tang = f - n * np.dot(n, f) / np.dot(n, n)
        return np.concatenate([v, tang / length - 2 * xi * omega_n * (v - np.cross(w, n))
                               - n * np.dot(v, v) / np.dot(n, n)])

    te = np.concatenate([t, np.arange(t[-1], t_end, t[1] - t[0])[1:]])
    sol = solve_ivp(rhs, (t[0], te[-1]), [0, 0, 1, 0, 0, 0], t_eval=te, method="RK45",
                    rtol=1e-9, atol=1e-11, max_step=float(t[1] - t[0]))
    n = sol.y[:3].T
    axes = np.array([_axis(omega(tt)[1]) for tt in te])
    cosang = np.sum(n * axes, 1) / np.linalg.norm(n, axis=1)
    sinang = np.linalg.norm(np.cross(n, axes), axis=1) / np.linalg.norm(n, axis=1)
    return te, np.arctan2(sinang, cosang), axes


def _axis(q):
    w, x, y, z = q
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
