"""Joint trajectories outside the robot's position or speed limits.

A certificate of a motion the robot cannot make is a wrong answer: verify reports every joint
that leaves its range or exceeds its speed limit (the limits of the robot model, e.g. the URDF's
``<limit lower upper velocity>``). Speeds are the qd columns where given, and always the mean
speed over each sample interval, |q_k+1 - q_k| / h (a lower bound of the peak speed of any motion
through the samples). A value counts as beyond its limit only by more than its own printed
resolution (:func:`.resolution.column_resolution`: half a step for positions and qd, a step over h
for the mean speed) and 1e-9 relative.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from slosh_cli.core.certify.resolution import column_steps
from slosh_cli.core.robot.model import JointLimits


@dataclass(frozen=True)
class JointLimitViolation:
    """The worst excess of one joint over one limit.

    Attributes:
        joint: 1-based joint number.
        kind: "position", "speed" (qd columns) or "mean speed" (between samples).
        value: the joint's value there, rad or rad/s (signed for positions).
        limit: the limit it exceeds, rad or rad/s.
        index: the sample (for "mean speed": the interval's first sample).
    """

    joint: int
    kind: str
    value: float
    limit: float
    index: int


def _worst(kind, values, limit_lo, limit_hi, slack) -> list[JointLimitViolation]:
    out = []
    for j in range(values.shape[1]):
        over = values[:, j] - (limit_hi[j] + slack[j])
        under = (limit_lo[j] - slack[j]) - values[:, j]
        excess = np.maximum(over, under)
        k = int(np.argmax(excess))
        if excess[k] > 0:
            lim = limit_hi[j] if over[k] >= under[k] else limit_lo[j]
            out.append(JointLimitViolation(j + 1, kind, float(values[k, j]), float(lim), k))
    return out


def joint_limit_violations(t: np.ndarray, q: np.ndarray, qd: np.ndarray | None,
                           limits: JointLimits, steps: Mapping[str, np.ndarray] | None = None
                           ) -> tuple[JointLimitViolation, ...]:
    """Every joint that leaves its position range or exceeds its speed limit (worst instance).
    ``steps``: the printed steps of ``q`` and ``qd`` per column as their reader found them
    (``Trajectory.steps``; else inferred from the values)."""
    q = np.asarray(q, dtype=float)
    nq = q.shape[1]
    steps = steps or {}
    q_res = column_steps(q, steps.get("q"))
    rel = 1e-9 * np.maximum(np.abs(limits.q_min), np.abs(limits.q_max))
    found = _worst("position", q, limits.q_min, limits.q_max, 0.5 * q_res + rel)
    if qd is not None:
        qd_res = column_steps(qd, steps.get("qd"))
        found += _worst("speed", np.abs(qd), -np.inf * np.ones(nq), limits.v_max,
                        0.5 * qd_res + 1e-9 * limits.v_max)
    h = np.diff(t)
    if h.size:
        mean = np.abs(np.diff(q, axis=0)) / h[:, None]
        slack = q_res / float(np.min(h)) + 1e-9 * limits.v_max
        found += _worst("mean speed", mean, -np.inf * np.ones(nq), limits.v_max, slack)
    return tuple(sorted(found, key=lambda v: (v.joint, v.kind)))
