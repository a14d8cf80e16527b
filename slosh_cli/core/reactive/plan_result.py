"""What a plan returns: the trajectory and its figures, one record per stop (arrival time, error
there, overshoot beyond it) and, in ``consistent`` mode, one per leg (how its generator limits
were made consistent)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.core.reactive.slosh_scale import LegShaping
from slosh_cli.core.trajectory import Trajectory


@dataclass(frozen=True)
class StopRecord:
    """One stop of a planned motion (SI).

    Attributes:
        waypoint: the stop's waypoint index.
        arrived: whether the container reached it (within max(tolerance, 1 mm)).
        time: arrival time, s (None if it never got there).
        error: distance from the stop at that time, m (None if it never got there).
        overshoot: the largest excursion beyond the stop along the direction it was approached
            from, m (None if it never got there).
    """

    waypoint: int
    arrived: bool
    time: float | None = None
    error: float | None = None
    overshoot: float | None = None


@dataclass(frozen=True)
class LegRecord:
    """How ``consistent`` mode made one leg's generator limits consistent.

    Attributes:
        shaping: the slosh shaping (acceleration scale, jerk choice, dry run).
        time_scale: the joint time scale c of the leg's base limits (1: the joints fit).
        joint_velocity_ratio, joint_acceleration_ratio: the largest joint velocity and
            acceleration over their limits in the last joint dry run.
    """

    shaping: LegShaping
    time_scale: float
    joint_velocity_ratio: float
    joint_acceleration_ratio: float


@dataclass(frozen=True)
class PlanResult:
    """The planned trajectory and its figures (SI; angles rad).

    Attributes:
        trajectory: the simulated motion (joints, container, predicted alpha, tilt).
        motion_time: time of arrival at the last stop (the end if not arrived), s.
        alpha_max: the largest predicted sloshing angle (linear model).
        after_motion_bound: the cone's free-oscillation bound at the end of the motion.
        cone_active_share: share of the cycles of the motion with the cone active.
        solve_times, cycle_times, cycle_cpu_times: per cycle, the QP time, the controller
            cycle's wall-clock and its thread CPU time, s.
        fallbacks: cycles solved without the task limit rows.
        restarts: times the generator restarted from the actual state.
        arrived: whether the last stop was reached within ``max_time``.
        stops: one record per stop.
        legs: one record per leg in ``consistent`` mode with its own generator (else empty).
        tilt_max: the largest container tilt.
        bound, cone_active, targets: per sample, the cone's bound and whether it was active;
            the waypoint task targets (N, 4).
        reference_samples: per cycle, the reference position and velocity (8,) tracked.
    """

    trajectory: Trajectory
    motion_time: float
    alpha_max: float
    after_motion_bound: float
    cone_active_share: float
    solve_times: np.ndarray
    cycle_times: np.ndarray
    cycle_cpu_times: np.ndarray
    fallbacks: int
    restarts: int
    arrived: bool
    stops: tuple[StopRecord, ...]
    legs: tuple[LegRecord, ...]
    tilt_max: float
    bound: np.ndarray
    cone_active: np.ndarray
    targets: np.ndarray
    reference_samples: np.ndarray


def stop_report(traj: Trajectory, targets: np.ndarray, pass_through: list[bool], tg: np.ndarray,
                start: np.ndarray, tol: float, motion_end: int | None) -> tuple[StopRecord, ...]:
    """Per stop: arrival time, error there, overshoot along the approach direction (m).

    The overshoot is the largest excursion beyond the stop along the direction it was approached
    from (the previous waypoint to the stop), from the start of the leg until the next leg starts
    (for the last stop: until the end of the trajectory, settling included).

    Args:
        tg: per sample, the index of the waypoint the reference was heading for.
        tol: the arrival tolerance of the position, m.
        motion_end: the sample of arrival at the last stop (None: not arrived).
    """
    out = []
    prev = np.asarray(start[:3], dtype=float)
    pos = traj.position
    n = len(pos)
    for i, wp in enumerate(targets):
        if pass_through[i]:
            prev = wp[:3]
            continue
        idx = np.where(tg == i)[0]
        last = i == len(targets) - 1
        if idx.size == 0 or (motion_end is None and (last or idx[-1] + 1 >= n - 1)):
            out.append(StopRecord(i, False))
            prev = wp[:3]
            continue
        k_arr = motion_end if last else int(idx[-1])
        seg = pos[idx[0]:(n if last else k_arr + 1)]
        d = wp[:3] - prev
        dn = np.linalg.norm(d)
        over = float(max(0.0, np.max((seg - wp[:3]) @ (d / dn)))) if dn > 1e-9 else 0.0
        err = float(np.linalg.norm(pos[k_arr] - wp[:3]))
        out.append(StopRecord(i, bool(err <= max(tol, 1e-3)), float(traj.t[k_arr]), err, over))
        prev = wp[:3]
    return tuple(out)
