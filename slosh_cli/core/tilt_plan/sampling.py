"""From the QP's coarse samples to the output samples, exactly, and the heading profile.

The QP (:mod:`slosh_cli.core.tilt_plan.segment_qp`) holds each input over a step of ``h``; the
output step ``dt`` divides ``h``, and the state between the QP's samples is the same matrix
exponential for a shorter step, so the fine samples lie on the QP's motion (no interpolation
error). The heading turns by a quintic smoothstep over the segment (zero rate and acceleration
at both stops), no faster than the yaw limits allow.
"""

from __future__ import annotations

import math

import numpy as np

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.tilt_plan import segment_qp as qp

QUINTIC_RATE = 1.875
"""Peak rate of ``10 u^3 - 15 u^4 + 6 u^5`` over [0, 1] (at u = 1/2)."""
QUINTIC_ACC = 10.0 / math.sqrt(3.0)
"""Peak second derivative of the quintic smoothstep (at u = 1/2 -/+ sqrt(3)/6)."""


def yaw_time(delta: float, rate: float, acc: float) -> float:
    """The shortest duration of a quintic-smoothstep turn by ``delta`` rad within the limits."""
    d = abs(delta)
    return max(QUINTIC_RATE * d / rate, math.sqrt(QUINTIC_ACC * d / acc))


def yaw_profile(yaw0: float, yaw1: float, n: int) -> np.ndarray:
    """Headings at ``n + 1`` equally spaced samples of a quintic smoothstep turn."""
    u = np.linspace(0.0, 1.0, n + 1)
    return yaw0 + (yaw1 - yaw0) * (10 * u**3 - 15 * u**4 + 6 * u**5)


def refine(sol: qp.SegmentSolution, liquid: LiquidModel, sub: int) -> dict[str, np.ndarray]:
    """The segment's states at ``sub`` output samples per QP step (the last QP sample
    included): pivot ``p, v, a``, liquid ``s, sd``, container ``c, cd, cdd``."""
    n = sol.n
    x = np.zeros((n + 1, qp.NX))
    for i in range(3):
        for name in ("p", "v", "a"):
            x[:, qp._ix(i, name)] = getattr(sol, name)[:, i]
    for i in range(2):
        for name in ("s", "sd", "c", "cd", "cdd"):
            x[:, qp._ix(i, name)] = getattr(sol, name)[:, i]
    u = np.zeros((n, qp.NU))
    u[:, :3] = sol.jerk
    u[:, 3:] = np.diff(sol.cdd, axis=0) / sol.h
    rows = [x[:-1]]
    for j in range(1, sub):
        ad, bd = qp._discrete(liquid, sol.h * j / sub)
        rows.append(x[:-1] @ ad.T + u @ bd.T)
    fine = np.stack(rows, axis=1).reshape(n * sub, qp.NX)
    fine = np.vstack([fine, x[-1:]])

    def col(name: str, axes: range) -> np.ndarray:
        return np.stack([fine[:, qp._ix(i, name)] for i in axes], axis=1)

    out = {name: col(name, range(3)) for name in ("p", "v", "a")}
    out.update({name: col(name, range(2)) for name in ("s", "sd", "c", "cd", "cdd")})
    return out
