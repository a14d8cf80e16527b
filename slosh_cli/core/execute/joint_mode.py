"""A model of the IRC5's EGM joint mode, for the simulated controller (not a measured model).

Each cycle the controller turns the latest reference (position q_r, speed q̇_r) into a speed
command  v = k_p (q_r - q) + q̇_r : the position correction gain of the motion configuration
(MOC.cfg "Pos Corr Gain", around 20 1/s in public configurations) closes a first-order loop,
the speed reference is fed forward. The command passes a first-order low-pass filter (the
"low pass filter bandwidth", 100 Hz in the same configurations, or EGMActJoint ``\\LpFilter``)
and the joints' speed limits, then moves the joints for one cycle. Without a speed reference
this lags a ramp by 1/k_p (50 ms at 20 1/s). The real controller adds its own servo dynamics and
supervision; the figures of a simulated run say how the streaming behaves, not how an IRB 140 does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slosh_cli.errors import ModelError


@dataclass(frozen=True)
class JointModeParams:
    """Gains (1/s), filter bandwidth (Hz), cycle (s) and per-joint speed limits (rad/s)."""

    v_max: tuple[float, ...]
    kp: float = 20.0
    lp_hz: float = 100.0
    cycle: float = 0.004

    def __post_init__(self) -> None:
        v = np.asarray(self.v_max, dtype=float)
        if v.ndim != 1 or v.size == 0 or not np.all(v > 0):
            raise ModelError(f"joint speed limits must be > 0 rad/s, got {self.v_max}")
        object.__setattr__(self, "v_max", tuple(float(x) for x in v))
        for name in ("kp", "lp_hz", "cycle"):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise ModelError(f"{name} must be > 0, got {getattr(self, name)}")

    @property
    def filter_gain(self) -> float:
        """Share of the step a first-order filter of bandwidth lp_hz moves in one cycle."""
        return 1.0 - math.exp(-2.0 * math.pi * self.lp_hz * self.cycle)


@dataclass(frozen=True)
class JointModeState:
    """Joint positions (rad) and the filtered speed command (rad/s)."""

    q: np.ndarray
    v: np.ndarray


def joint_mode_step(p: JointModeParams, s: JointModeState, q_ref: np.ndarray,
                    qd_ref: np.ndarray) -> JointModeState:
    """One controller cycle toward the reference (q_ref rad, qd_ref rad/s)."""
    v_cmd = p.kp * (np.asarray(q_ref, dtype=float) - s.q) + np.asarray(qd_ref, dtype=float)
    v = s.v + p.filter_gain * (v_cmd - s.v)
    v_max = np.asarray(p.v_max)
    v = np.clip(v, -v_max, v_max)
    return JointModeState(q=s.q + v * p.cycle, v=v)
