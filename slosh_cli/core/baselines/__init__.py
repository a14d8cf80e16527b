"""Peer methods the planners are compared with: input shaping (ZV, ZVD) and TOPP-RA with the
quasi-static tilt rule.

Contract: each returns a sampled :class:`slosh_cli.core.trajectory.Trajectory` that verify can
certify; they are baselines, not certified planners.
"""

from slosh_cli.core.baselines.shaping import (
    Shaper,
    residual_vibration,
    shape_signal,
    shape_trajectory,
    zv,
    zvd,
)
from slosh_cli.core.baselines.toppra import ToppraResult, toppra_segment

__all__ = [
    "Shaper",
    "zv",
    "zvd",
    "residual_vibration",
    "shape_signal",
    "shape_trajectory",
    "ToppraResult",
    "toppra_segment",
]
