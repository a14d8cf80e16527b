"""The virtual-quadrotor baseline: Arrizabalaga et al., "Geometric Slosh-Free Tracking for
Robotic Manipulators", ICRA 2024 (arXiv 2402.05197; code: github.com/jonarriza96/gsft), as its
published reference generation does it, on this tool's paths.

Per stop-to-stop segment (the points: its start, its pass-through waypoints, its stop):

1. a piecewise polynomial of degree 9 through the points on uniform knots of a normalised time
   ``u`` in [0, 1], at rest at both ends (velocity, acceleration, jerk and snap zero),
   continuous to the 6th derivative at the interior points, with the least integral of
   squared jerk plus squared snap (gsft's ``min_jerk_qp``: order 10, uniform knots, objective
   weights on jerk and snap, ``maxConti`` 6);
2. the time law ``t = T u`` with the shortest ``T`` that keeps the path's velocity,
   acceleration and jerk limits per axis (gsft raises ``T`` in steps of 0.2 s until they hold,
   ``scale_time``; here the exact smallest, from ``d^k p / dt^k = T^-k d^k p / du^k``), times a
   ``slow`` factor (gsft's navigation time is its user's choice);
3. the orientation by differential flatness of a quadrotor: the container's axis along the
   specific force ``a + g e_z`` (gsft's ``differential_flatness``: ``b3 = (a + g e3) / |.|``),
   which is the direction of the liquid's equivalent pendulum at quasi-static equilibrium; the
   heading as the path asks (a quintic turn per segment), kept by the minimal rotation
   (:func:`slosh_cli.core.tilt_plan.orientation.tilt_rotations`).

gsft has no angle bound and no identification: it aligns the container with the quasi-static
pendulum and relies on the motion being smooth; what the liquid then does is what ``slosh
verify`` certifies (``alpha_rel``). The joint-space QP that tracks this reference on the robot
(gsft's ``QP_a``) is replaced by this tool's pose tracking (:mod:`slosh_cli.core.robot.pose_ik`)
where the baseline is run on the IRB 140 (bench/bench_baselines.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from math import factorial

import numpy as np

from slosh_cli.core.liquid.model import G
from slosh_cli.core.paths import TaskLimits, Waypoint, task_targets
from slosh_cli.core.tilt_plan.orientation import tilt_rotations
from slosh_cli.core.tilt_plan.sampling import yaw_profile, yaw_time
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import ModelError

DEGREE = 9
"""gsft's polynomial order 10: ten coefficients per piece."""
END_ORDERS = 4
"""Derivatives zero at both ends of a segment: velocity, acceleration, jerk, snap."""
CONTINUITY = 6
"""Derivatives continuous at an interior point (gsft's ``maxConti``)."""
MIN_SPECIFIC_FORCE_Z = 0.1
"""The least upward share of g in the specific force the flat reference accepts: below it the
axis would lean past ~84 deg (at the task's accelerations; at 0 it would point down)."""
COST_ORDERS = (3, 4)
"""The derivatives whose squared integral is minimised: jerk and snap (weights 1, 1)."""


@dataclass(frozen=True)
class FlatSegment:
    """One segment's polynomial: ``coeffs`` (M, 10, 3), piece ``i`` on ``[i/M, (i+1)/M]`` of the
    normalised time, ``p(u) = sum_k coeffs[i, k] (u - i/M)^k``."""

    coeffs: np.ndarray

    @property
    def pieces(self) -> int:
        return int(self.coeffs.shape[0])

    def derivative(self, u: np.ndarray, order: int) -> np.ndarray:
        """``d^order p / du^order`` at ``u`` in [0, 1], (len(u), 3)."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        m = self.pieces
        i = np.minimum((u * m).astype(int), m - 1)
        s = u - i / m
        out = np.zeros((len(u), 3))
        for k in range(order, DEGREE + 1):
            out += (factorial(k) // factorial(k - order)) * self.coeffs[i, k] * (s ** (k - order))[:, None]
        return out


def _row(s: float, order: int) -> np.ndarray:
    """The coefficients' weights of ``d^order p / ds^order`` at local time ``s``."""
    r = np.zeros(DEGREE + 1)
    for k in range(order, DEGREE + 1):
        r[k] = factorial(k) // factorial(k - order) * s ** (k - order)
    return r


def _cost(h: float) -> np.ndarray:
    """``int_0^h sum_d (p^(d))^2 ds`` over the cost orders as ``c' Q c`` (10, 10)."""
    q = np.zeros((DEGREE + 1, DEGREE + 1))
    for d in COST_ORDERS:
        for j in range(d, DEGREE + 1):
            for k in range(d, DEGREE + 1):
                e = j + k - 2 * d + 1
                q[j, k] += (factorial(j) // factorial(j - d)) * (factorial(k) // factorial(k - d)) * h**e / e
    return q


def flat_segment(points: np.ndarray) -> FlatSegment:
    """The least jerk-and-snap polynomial through ``points`` (M + 1, 3), rest at both ends
    (step 1 of the module docstring): the equality-constrained least squares, by its KKT
    system."""
    pts = np.asarray(points, dtype=float)
    m = len(pts) - 1
    if m < 1:
        raise ModelError("a segment needs two points")
    h, nc = 1.0 / m, DEGREE + 1
    nv = m * nc
    rows, rhs = [], []

    def add(piece: int, s: float, order: int, value, other: int | None = None) -> None:
        r = np.zeros(nv)
        r[piece * nc:(piece + 1) * nc] = _row(s, order)
        if other is not None:
            r[other * nc:(other + 1) * nc] -= _row(0.0, order)
        rows.append(r)
        rhs.append(np.broadcast_to(value, 3))

    add(0, 0.0, 0, pts[0])
    add(m - 1, h, 0, pts[-1])
    for d in range(1, END_ORDERS + 1):
        add(0, 0.0, d, 0.0)
        add(m - 1, h, d, 0.0)
    for i in range(1, m):
        add(i - 1, h, 0, pts[i])
        add(i, 0.0, 0, pts[i])
        for d in range(1, CONTINUITY + 1):
            add(i - 1, h, d, 0.0, other=i)
    a, b = np.array(rows), np.array(rhs)
    q = np.kron(np.eye(m), _cost(h))
    kkt = np.block([[2.0 * q, a.T], [a, np.zeros((len(a), len(a)))]])
    sol = np.linalg.solve(kkt, np.vstack([np.zeros((nv, 3)), b]))
    return FlatSegment(coeffs=sol[:nv].reshape(m, nc, 3))


def shortest_time(seg: FlatSegment, limits: TaskLimits, samples: int = 4001) -> float:
    """The smallest ``T`` for which ``p(t / T)`` keeps the velocity, acceleration and jerk
    limits per axis (step 2), on ``samples`` points of the normalised time."""
    u = np.linspace(0.0, 1.0, samples)
    caps = (limits.velocity[:3], limits.acceleration[:3], limits.jerk[:3])
    t = 0.0
    for order, cap in enumerate(caps, start=1):
        peak = np.max(np.abs(seg.derivative(u, order)), axis=0)
        t = max(t, float(np.max((peak / np.asarray(cap, dtype=float)) ** (1.0 / order))))
    return t


def flat_axes(acceleration: np.ndarray) -> np.ndarray:
    """Unit container axes (N, 3) along the specific force ``a + g e_z`` (step 3)."""
    f = np.asarray(acceleration, dtype=float) + np.array([0.0, 0.0, G])
    return f / np.linalg.norm(f, axis=1, keepdims=True)


def gsft_trajectory(start: np.ndarray, waypoints: list[Waypoint], limits: TaskLimits,
                    dt: float, slow: float = 1.0, settle: float = 0.5,
                    oriented: bool = True) -> tuple[Trajectory, dict[int, int]]:
    """The baseline's container motion from ``start`` (x, y, z, yaw) through the waypoints,
    sampled every ``dt`` s, ``settle`` s of rest after the last stop; and the sample of the
    arrival at each stop (waypoint index -> sample). ``slow`` >= 1 stretches each segment's
    time law (the same shape, slower). ``oriented`` False: without the orientation (the
    positions and the time law only).

    Raises:
        ModelError: ``slow`` < 1, no stop, or (oriented) a downward acceleration the container
            cannot follow (:data:`MIN_SPECIFIC_FORCE_Z`).
    """
    if not slow >= 1.0:
        raise ModelError(f"slow must be >= 1, got {slow}")
    targets = task_targets(waypoints, start)
    parts, stops, k0 = [], {}, 0
    prev, yaw0, pts = np.asarray(start, dtype=float)[:3], float(start[3]), []
    for idx, (wp, tg) in enumerate(zip(waypoints, targets)):
        pts.append(tg[:3])
        if wp.pass_through:
            continue
        seg_pts = np.vstack([prev, *pts])
        if np.allclose(seg_pts, seg_pts[0]):
            n = max(1, math.ceil(yaw_time(tg[3] - yaw0, limits.velocity[3], limits.acceleration[3]) / dt))
            pos = np.repeat(prev[None], n + 1, axis=0)
            vel = acc = np.zeros((n + 1, 3))
        else:
            seg = flat_segment(seg_pts)
            t_seg = slow * max(shortest_time(seg, limits),
                               yaw_time(tg[3] - yaw0, limits.velocity[3], limits.acceleration[3]))
            n = max(1, math.ceil(t_seg / dt - 1e-9))
            big_t, u = n * dt, np.linspace(0.0, 1.0, n + 1)
            pos = seg.derivative(u, 0)
            vel = seg.derivative(u, 1) / big_t
            acc = seg.derivative(u, 2) / big_t**2
        yaw = yaw_profile(yaw0, float(tg[3]), n)
        keep = slice(0 if not parts else 1, None)
        parts.append((pos[keep], vel[keep], acc[keep], yaw[keep]))
        k0 += n
        stops[idx] = k0
        prev, yaw0, pts = tg[:3], float(tg[3]), []
    if not parts:
        raise ModelError("no stop to move to")
    n_hold = int(round(settle / dt))
    last = parts[-1]
    parts.append((np.repeat(last[0][-1:], n_hold, axis=0), np.zeros((n_hold, 3)),
                  np.zeros((n_hold, 3)), np.repeat(last[3][-1:], n_hold)))
    pos, vel, acc, yaw = (np.concatenate([p[j] for p in parts]) for j in range(4))
    t = np.arange(len(pos)) * dt
    if not oriented:
        return Trajectory(t=t, position=pos, yaw=yaw, velocity=vel, acceleration=acc), stops
    if np.any(acc[:, 2] + G <= MIN_SPECIFIC_FORCE_Z * G):
        # falling faster than g: the specific force points down and no container holds the
        # liquid along it (a slower time law may not: the caller decides)
        raise ModelError(f"the flat reference accelerates downwards by {-acc[:, 2].min():.3g} "
                         f"m/s^2, more than g allows a container to follow")
    rot = tilt_rotations(flat_axes(acc), yaw)
    tilt = np.arccos(np.clip(rot[:, 2, 2], -1.0, 1.0))
    return Trajectory(t=t, position=pos, yaw=yaw, velocity=vel, acceleration=acc, tilt=tilt,
                      rotation=rot), stops


__all__ = ["FlatSegment", "flat_segment", "shortest_time", "flat_axes", "gsft_trajectory"]
