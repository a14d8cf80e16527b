"""An independent reference for `slosh verify` on tilted and turning containers: the true maximum
of alpha_rel (the angle between the liquid surface and the container's axis), both models.

Shares only the documented input semantics (README "What verify certifies", docs/tilt.md), never
the production code: the pivot acceleration of a C2 spline through the positions (or the given
pieces), the orientation as scipy's ``Slerp`` between the samples (constant angular velocity per
interval), held after the last sample. Plain ``solve_ivp`` (DOP853, rtol 1e-12) per interval:

* nonlinear: ``n'' = P_n (g e_z + a)/L - 2 xi w (n' - w_c x n) - |n'|^2 n``,
  ``alpha_rel = angle(n, z_c)``;
* linear: ``tau'' + 2 xi w tau' + w^2 tau = a_xy / L``, ``alpha_rel = |tau - theta_c u_c|``
  (the axis's tilt angle along its horizontal direction).

The angle is scanned densely with local maxima refined; after the last sample the free swing is
integrated on until the energy bound plus the final tilt is below the maximum found (or
``max_tail_periods``). Also the IRB 140's forward kinematics from its DH table (as
tests/test_robot.py) and the tool offset, for joint files.
"""

from __future__ import annotations

import math

import numpy as np
from reference_sloshing import ATOL, G, RTOL, Piece, pieces_from_positions
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar
from scipy.spatial.transform import Rotation, Slerp

E_Z = np.array([0.0, 0.0, 1.0])


def _angle(n, z):
    return math.atan2(np.linalg.norm(np.cross(n, z)), float(n @ z))


def _tilt_vector(z):
    rho = math.hypot(z[0], z[1])
    if rho == 0.0:
        return np.zeros(2)
    return math.atan2(rho, z[2]) * np.asarray(z[:2]) / rho


class _Scan:
    def __init__(self):
        self.best = 0.0

    def scan(self, f, t0, t1, n):
        ts = np.linspace(t0, t1, max(n, 3))
        al = np.array([f(s) for s in ts])
        thr = max(self.best, float(al.max())) * (1 - 1e-3)
        for i in np.nonzero(al >= thr)[0]:
            lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, ts.size - 1)]
            val = al[i]
            if hi > lo:
                r = minimize_scalar(lambda s: -f(s), bounds=(lo, hi), method="bounded",
                                    options={"xatol": 1e-12 * max(1.0, abs(hi))})
                val = max(val, -r.fun)
            self.best = max(self.best, float(val))


def tilted_reference_max(omega_n, xi, pieces, t, rot, kind="nonlinear", max_tail_periods=80.0,
                         g=G):
    """True maximum of alpha_rel (rad) over [t0, inf) for the input pieces (one per sample
    interval of ``t``) and orientations ``rot`` (N, 3, 3) at the samples ``t``."""
    L, c, w = g / omega_n**2, 2 * xi * omega_n, omega_n
    r = Rotation.from_matrix(rot)
    slerp = Slerp(t, r)
    rel = (r[:-1].inv() * r[1:]).as_rotvec()
    omegas = r[:-1].apply(rel) / np.diff(t)[:, None]
    period = 2 * math.pi / omega_n
    sc = _Scan()

    def rhs(piece, wc):
        def f(s, y):
            a = np.zeros(3) if piece is None else piece.a0 + piece.slope * (s - piece.t0)
            if kind == "linear":
                return np.concatenate([y[2:], a[:2] / L - c * y[2:] - w * w * y[:2]])
            n, v = y[:3], y[3:]
            F = a + g * E_Z
            nn = n @ n
            acc = (F - n * (n @ F) / nn) / L - c * (v - np.cross(wc, n)) - n * (v @ v) / nn
            return np.concatenate([v, acc])
        return f

    def alpha(y, z):
        if kind == "linear":
            return float(np.linalg.norm(y[:2] - _tilt_vector(z)))
        return _angle(y[:3], z)

    y = np.zeros(4) if kind == "linear" else np.array([0, 0, 1.0, 0, 0, 0])
    for k, p in enumerate(pieces):
        sol = solve_ivp(rhs(p, omegas[k]), (p.t0, p.t1), y, method="DOP853", rtol=RTOL, atol=ATOL,
                        dense_output=True)
        assert sol.success, sol.message
        sc.scan(lambda s, sol=sol: alpha(sol.sol(s), slerp([s]).apply(E_Z)[0]), p.t0, p.t1,
                max(8, math.ceil((p.t1 - p.t0) / period * 400)))
        y = sol.y[:, -1]
    z_end = r[-1].apply(E_Z)
    tilt_end = _angle(z_end, E_Z)
    tt = float(t[-1])
    for _ in range(int(max_tail_periods)):
        if kind == "linear":
            e = 0.5 * (y[2:] @ y[2:]) + 0.5 * w * w * (y[:2] @ y[:2])
            bound = math.sqrt(2 * e) / w
        else:
            e = 0.5 * L * L * (y[3:] @ y[3:]) + g * L * (1 - y[2] / np.linalg.norm(y[:3]))
            bound = math.acos(max(-1.0, min(1.0, 1 - e / (g * L))))
        if bound + tilt_end <= sc.best:
            break
        sol = solve_ivp(rhs(None, np.zeros(3)), (tt, tt + period), y, method="DOP853", rtol=RTOL,
                        atol=ATOL, dense_output=True)
        sc.scan(lambda s, sol=sol: alpha(sol.sol(s), z_end), tt, tt + period, 400)
        y = sol.y[:, -1]
        tt += period
    return sc.best


def pieces_from_accelerations(t, acc):
    """Linear between samples (the ``linear`` hold)."""
    return [Piece(t[k], t[k + 1], acc[k].copy(), (acc[k + 1] - acc[k]) / (t[k + 1] - t[k]))
            for k in range(len(t) - 1)]


# -- the IRB 140 from its DH table (tests/test_robot.py; ARTE robots/ABB/IRB140/parameters.m)
DH_D = [0.352, 0, 0, 0.380, 0, 0.065]
DH_A = [0.070, 0.360, 0, 0, 0, 0]
DH_ALPHA = np.radians([-90, 0, -90, 90, -90, 0])
DH_OFFSET = np.radians([0, -90, 0, 0, 0, 180])


def dh_fk(q):
    T = np.eye(4)
    for i in range(6):
        th = q[i] + DH_OFFSET[i]
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(DH_ALPHA[i]), np.sin(DH_ALPHA[i])
        T = T @ np.array([[ct, -st * ca, st * sa, DH_A[i] * ct], [st, ct * ca, -ct * sa, DH_A[i] * st],
                          [0, sa, ca, DH_D[i]], [0, 0, 0, 1]])
    return T


def container_poses(q, tool_xyz, tool_rpy_deg, r_flange_offset):
    """Container positions (N, 3) and rotations (N, 3, 3): flange (DH, times the constant
    rotation between DH's last frame and tool0) composed with the tool (URDF rpy)."""
    r_tool = Rotation.from_euler("ZYX", np.radians(tool_rpy_deg)[::-1]).as_matrix()
    pos, rot = [], []
    for qk in q:
        T = dh_fk(qk)
        rf = T[:3, :3] @ r_flange_offset
        pos.append(T[:3, 3] + rf @ np.asarray(tool_xyz))
        rot.append(rf @ r_tool)
    return np.array(pos), np.array(rot)


__all__ = ["container_poses", "pieces_from_accelerations", "pieces_from_positions",
           "tilted_reference_max"]
