"""Executed against planned joint motion: how far the robot was from the plan.

Two figures: the largest joint deviation at the same plan time (what the robot did against what
was certified, lag included), and the same after the constant delay that fits best (the lag
alone shifts the motion in time, which changes nothing in the sloshing, so what remains is the
distortion of the motion's shape).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.core.execute.reference import JointPlan

DELAY_STEP = 0.0005
"""Resolution of the delay search, s."""


@dataclass(frozen=True)
class Deviation:
    """Largest |q_executed - q_planned| (rad) over all joints and its joint (0-based) and time (s);
    ``delay`` (s) the best constant delay and ``shifted`` the largest deviation after it."""

    max_abs: float
    joint: int
    t: float
    delay: float
    shifted: float


def _max_dev(plan: JointPlan, t: np.ndarray, q: np.ndarray, delay: float) -> tuple[float, int, int]:
    err = np.abs(q - plan.positions(t - delay))
    k, j = np.unravel_index(int(np.argmax(err)), err.shape)
    return float(err[k, j]), int(j), int(k)


def deviation(plan: JointPlan, t: np.ndarray, q: np.ndarray, max_delay: float = 0.1) -> Deviation:
    """Compare executed joints ``q`` (M, nq) at plan times ``t`` (M,) with the plan."""
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if q.shape != (t.size, plan.nq):
        raise ValueError(f"executed joints have shape {q.shape}, expected ({t.size}, {plan.nq})")
    dev, j, k = _max_dev(plan, t, q, 0.0)
    delays = np.arange(0.0, max_delay + DELAY_STEP / 2, DELAY_STEP)
    shifted = [_max_dev(plan, t, q, d)[0] for d in delays]
    i = int(np.argmin(shifted))
    return Deviation(max_abs=dev, joint=j, t=float(t[k]), delay=float(delays[i]), shifted=float(shifted[i]))
