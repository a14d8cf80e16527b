"""The joint reference streamed to the robot: the planned samples, evaluated at any time.

The robot asks for a reference every controller cycle at its own clock, which need not fall on
the plan's samples (a lost or late message shifts the next one). Between samples the reference
is the cubic Hermite interpolant of the planned positions and velocities: C1, exact at the
samples, and its derivative is the velocity that goes with the position (a linear interpolation
of q would contradict the qd sent beside it). Before the first sample the first is held, after
the last the last, both at zero speed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import ModelError


@dataclass(frozen=True)
class JointReference:
    """One reference: joint positions (rad) and velocities (rad/s) at plan time ``tau`` (s)."""

    q: np.ndarray
    qd: np.ndarray
    tau: float


@dataclass(frozen=True)
class JointPlan:
    """Planned joint samples (SI): times (N,) from 0, positions and velocities (N, nq)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    _spline: CubicHermiteSpline = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        t, q, qd = (np.asarray(a, dtype=float) for a in (self.t, self.q, self.qd))
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
            raise ModelError("a joint plan needs at least 2 samples at strictly increasing times")
        if q.shape != (t.size, q.shape[1] if q.ndim == 2 else -1) or qd.shape != q.shape:
            raise ModelError(f"joint plan shapes disagree: t {t.shape}, q {q.shape}, qd {qd.shape}")
        for name, val in (("t", t), ("q", q), ("qd", qd)):
            object.__setattr__(self, name, val)
        object.__setattr__(self, "_spline", CubicHermiteSpline(t, q, qd, axis=0))

    @classmethod
    def from_trajectory(cls, traj: Trajectory) -> JointPlan:
        """The joint part of a trajectory, its time shifted to start at 0.

        Without velocities, they are the finite-difference derivative of the positions."""
        if traj.q is None:
            raise ModelError("streaming needs joint positions (q1..qN columns)")
        qd = traj.qd if traj.qd is not None else np.gradient(traj.q, traj.t, axis=0)
        return cls(t=traj.t - traj.t[0], q=traj.q, qd=qd)

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    @property
    def nq(self) -> int:
        return int(self.q.shape[1])

    def at(self, tau: float) -> JointReference:
        """The reference at plan time ``tau`` (held at the ends, zero speed outside the plan)."""
        if tau <= 0.0:
            return JointReference(self.q[0].copy(), np.zeros(self.nq), float(tau))
        if tau >= self.t[-1]:
            return JointReference(self.q[-1].copy(), np.zeros(self.nq), float(tau))
        return JointReference(self._spline(tau), self._spline(tau, 1), float(tau))

    def positions(self, tau: np.ndarray) -> np.ndarray:
        """Reference positions at many times (held at the ends), (len(tau), nq)."""
        tau = np.clip(np.asarray(tau, dtype=float), self.t[0], self.t[-1])
        return self._spline(tau)
