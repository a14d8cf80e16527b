"""The liquid's angle to a tilting, turning container: the nonlinear spherical pendulum of
``slosh_cli.core.liquid.nonlinear`` with its damping on the velocity *relative to the
container* (``n' - w_c x n``, ``w_c`` the container's angular velocity), which is what that
model's damping term means once the container rotates; and the linear pendulum (paper eq. 10)
whose angle to the container ``slosh verify`` reads as ``|tau - tau_c|`` (docs/tilt.md, "The
models"). Used by the tilt planner to check its plan against both of verify's models; the tests
check the written trajectory with verify and with an independent implementation
(tests/reference_plan_tilt.py)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from slosh_cli.core.liquid.model import LiquidModel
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
    rest upright at ``t[0]``), the pivot acceleration ``acc`` (N, 3) and the container's
    angular velocity ``omega`` (N, 3) interpolated linearly between samples.

    Python's solve_ivp is ~60 % of a tilt plan's time. Tried: the compiled model verify uses
    (:func:`slosh_cli.core.liquid.nonlinear.simulate_nonlinear`, ``omega`` constant per interval):
    straight at 10 deg then took a third round of the planner and 1.120 s instead of 0.984 s
    (5 deg: 1.056 instead of 1.048; diagonal at 5 and straight at 15 deg unchanged). So did this
    same right-hand side in scalar arithmetic (8x faster, the same operations: states equal to
    the rounding the adaptive steps amplify, 1e-6, as a 1e-15 change of the input also gives):
    straight at 10 deg 1.024 s. The cause is the tilt LP, not the model: round 1 is the same to
    the printed digit, and in round 2 the LP's optimum is degenerate (the same length, another
    vertex) and the vertex it returns loads the joints 1.05x or 1.21x, which decides round 3.
    The swap waits for an LP whose optimum is unique (docs/plan.md, "Tilt compensation")."""
    g, length, c = liquid.g, liquid.length, 2.0 * liquid.xi * liquid.omega_n

    def lerp(tt: float, arr: np.ndarray) -> np.ndarray:
        k = int(np.clip(np.searchsorted(t, tt) - 1, 0, len(t) - 2))
        f = (tt - t[k]) / (t[k + 1] - t[k])
        return (1.0 - f) * arr[k] + f * arr[k + 1]

    def rhs(tt: float, y: np.ndarray) -> np.ndarray:
        n, nd = y[:3], y[3:]
        f = lerp(tt, acc) + np.array([0.0, 0.0, g])
        nn = n @ n
        rel = nd - np.cross(lerp(tt, omega), n)
        ndd = (f - n * (n @ f) / nn) / length - c * rel - n * (nd @ nd) / nn
        return np.concatenate([nd, ndd])

    sol = solve_ivp(rhs, (t[0], t[-1]), np.array([0, 0, 1.0, 0, 0, 0]), t_eval=t,
                    method="DOP853", rtol=1e-9, atol=1e-11, max_step=float(np.min(np.diff(t))))
    n = sol.y[:3].T
    return n, relative_angle(n, axis)


def simulate_linear(liquid: LiquidModel, dt: float, acc: np.ndarray) -> np.ndarray:
    """The linear pendulum's tilt vector ``tau`` (N, 2) rad at samples ``dt`` apart, the liquid
    at rest at the first, driven by the horizontal acceleration ``acc[:, :2]`` interpolated
    linearly between samples (verify's ``acceleration_hold: linear``); exact per step (matrix
    exponential of the pendulum with the input's value and slope as states).

    The same as :func:`slosh_cli.core.liquid.model.simulate_linear` to ~1e-14 (checked in
    tests/test_plan_tilt.py). Kept because the tilt LP's optimum is degenerate: a 1e-14 change of
    this angle changes the next round's plan (straight at 10 deg: 0.976 s instead of 0.984 s,
    both passing), and BENCHMARKS.md's tilt rows were measured with this one; swap it with the
    next re-measurement of those rows."""
    w, c = liquid.omega_n, 2.0 * liquid.xi * liquid.omega_n
    m = np.zeros((4, 4))
    m[0, 1] = 1.0
    m[1, 0], m[1, 1], m[1, 2] = -w * w, -c, w * w / liquid.g
    m[2, 3] = 1.0
    e = expm(m * dt)[:2]
    a = np.asarray(acc, dtype=float)[:, :2]
    slope = np.diff(a, axis=0) / dt
    tau = np.zeros((len(a), 2))
    for i in range(2):
        x = np.zeros(2)
        for k in range(len(a) - 1):
            x = e @ np.array([x[0], x[1], a[k, i], slope[k, i]])
            tau[k + 1, i] = x[0]
    return tau
