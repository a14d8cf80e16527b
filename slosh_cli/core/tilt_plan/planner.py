"""``slosh plan --orientation tilt``: the minimum-time motion whose container axis follows the
liquid, within the tilt limit and the robot's joint limits (design and figures: docs/plan.md,
"Tilt compensation").

Per stop-to-stop segment the QP of :mod:`slosh_cli.core.tilt_plan.segment_qp` gives the pivot,
the container's axis and the liquid's linear pendulum on a coarse step; the fewest samples that
are feasible is the segment's time. The segments are chained (the liquid's state carried), the
heading turned by a smoothstep, the whole refined to the output step exactly, turned into
container poses (:mod:`slosh_cli.core.tilt_plan.orientation`) and joints (damped least-squares
IK along the samples, :mod:`slosh_cli.core.robot.pose_ik`). Two outer loops correct what the
QP only approximates:

* the liquid: the QP's pendulum is linear, and at the 15-30 deg the liquid swings to, the
  nonlinear one (:mod:`slosh_cli.core.liquid.nonlinear`) differs from it by degrees. Since the
  container's rotation does not move the liquid (only through the damping relative to it,
  which is tiny), the container's axis is corrected by that difference, ``c + (s_nl - s)``:
  the liquid-to-container offset is then the QP's, ``|s - c|``, for the nonlinear liquid too
  (``alpha_rel <= atan|s - c|``). The correction fades out near each stop, so the nonlinear
  ``alpha_rel`` (:mod:`slosh_cli.core.tilt_plan.pendulum`, damping relative to the container)
  is checked against ``alpha_lim (1 - margin)`` and, if above, the QP's angle lowered by the
  ratio; the tilt limit likewise, the correction adding to the tilt;
* the joints: the container's angular rate and acceleration per axis stand in for the wrist's
  limits; if a joint's velocity or acceleration exceeds its limit, the QP's rate (velocity) or
  rate acceleration, pivot acceleration and jerk (acceleration) limits are scaled down by the
  ratio and the plan repeated. A plan that still breaks a limit is refused.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from slosh_cli.core.certify.orientation import axis_tilt_vectors
from slosh_cli.core.liquid.model import LiquidModel, simulate_linear
from slosh_cli.core.min_time.passage import passage_fractions
from slosh_cli.core.paths import TaskLimits, Waypoint, task_targets
from slosh_cli.core.robot.model import RobotModel
from slosh_cli.core.robot.pose_ik import track_poses
from slosh_cli.core.tilt_plan import segment_qp as qp
from slosh_cli.core.tilt_plan.orientation import (
    axes_from_tangents,
    axes_from_tilt_vectors,
    tilt_rotations,
)
from slosh_cli.core.tilt_plan.pendulum import angular_velocity, simulate_relative
from slosh_cli.core.tilt_plan.sampling import refine, yaw_profile, yaw_time
from slosh_cli.errors import InfeasibleError, KinematicsError, ModelError

DEFAULT_TILT_DEG = 30.0
"""Default largest container tilt from the vertical (path key ``limits.tilt_deg``)."""


VERTICAL_SHARE = 0.02
"""Largest vertical acceleration, as a share of g, of a segment that moves sideways: the QP's
linear pendulum leaves out that ``a_z`` scales gravity (``w^2 (1 + a_z / g)``)."""

SIDEWAYS_MIN = 1e-3
"""m: a segment moves sideways (and gets :data:`VERTICAL_SHARE`) if its horizontal travel is
longer. A start read from the joints' kinematics is off the waypoints' column by ~1e-8 m, and
a lift from it is no sideways move: limiting it to 0.02 g made a 0.15 m lift take 1.9 s
instead of 0.5 s. Below 1 mm (the arrival tolerance) the horizontal slosh is a fraction of a
degree, and the planner's nonlinear check (with ``a_z``) still bounds it."""


@dataclass(frozen=True)
class TiltOptions:
    """How to plan (SI; angles rad).

    Attributes:
        dt: output sample step, s.
        alpha_lim: the limit of ``alpha_rel`` (inf: none; the container then still follows the
            liquid as far as the tilt allows, which costs no time).
        tilt_max: the largest container tilt from the vertical.
        margin: the plan keeps the nonlinear ``alpha_rel`` below ``alpha_lim (1 - margin)``.
        lp_step: the QP's step, s (a multiple of ``dt``).
        wrist_share: the QP's first angular rate and acceleration limits, as shares of the
            smallest wrist joint (4-6) limits.
        settle_time: s of hold written after the last stop.
        pass_radius: m, how close a pass-through point is passed (distance).
        max_time: the longest segment searched, s.
        iterations: rounds of the correction loops.
        blend: s at each stop over which the container's axis correction for the nonlinear
            liquid fades out (the container is upright at rest at every stop).
        time_cap: s; the plan is abandoned (:class:`NotFaster`) once it cannot arrive before
            this (e.g. an upright plan's motion time: the tilt plan is only worth its planning
            if it is faster). The segments are searched up to what is left of it, and rounds
            only lower the limits, so a later round is no faster.
    """

    dt: float = 0.004
    alpha_lim: float = math.radians(15.0)
    tilt_max: float = math.radians(DEFAULT_TILT_DEG)
    margin: float = 0.005
    lp_step: float = 0.008
    wrist_share: float = 1.0
    settle_time: float = 0.5
    pass_radius: float = 0.005
    max_time: float = 20.0
    iterations: int = 8
    blend: float = 0.1
    time_cap: float = math.inf

    def __post_init__(self) -> None:
        if not 0.0 < self.tilt_max < math.radians(80.0):
            raise ModelError(f"the tilt limit must be in (0, 80) deg, got "
                             f"{math.degrees(self.tilt_max):g} deg", param="tilt_max")


class NotFaster(Exception):
    """The tilt plan cannot arrive before ``TiltOptions.time_cap`` (not an error: the caller
    keeps the plan that set the cap)."""


@dataclass(frozen=True)
class TiltPlan:
    """A tilt-compensated plan (SI; angles rad).

    Attributes:
        t, position, rotation, q, qd, velocity, acceleration, yaw: per sample; ``rotation``
            (N, 3, 3) the container frame in the base frame from the joints' kinematics.
        alpha_rel: the nonlinear angle between the liquid and the container axis, per sample.
        tilt: the container's tilt from the vertical, per sample.
        stop_samples: the sample of arrival at each stop (waypoint index -> sample).
        segment_times: the duration of each stop-to-stop segment, s.
        motion_time: arrival at the last stop, s.
        joint_velocity_ratio, joint_acceleration_ratio: per joint, the largest over its limit.
        iterations: plans computed; planning_time: their wall-clock time, s.
        planner: ``"qp"`` (this module) or ``"flat"`` (:mod:`slosh_cli.core.tilt_plan.flat`).
        time_scale: the flat reference's slow-down (1 for the QP's plans).
    """

    t: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    yaw: np.ndarray
    alpha_rel: np.ndarray
    tilt: np.ndarray
    stop_samples: dict[int, int]
    segment_times: tuple[float, ...]
    motion_time: float
    joint_velocity_ratio: np.ndarray
    joint_acceleration_ratio: np.ndarray
    iterations: int
    planning_time: float
    planner: str = "qp"
    time_scale: float = 1.0


@dataclass(frozen=True)
class _Scales:
    alpha: float = 1.0
    tilt: float = 1.0
    vel: float = 1.0
    acc: float = 1.0
    wrist: float = 1.0     # the wrist stand-in's angular acceleration and jerk only


def joint_rates(q: np.ndarray, dt: float) -> np.ndarray:
    """Joint velocities (N, nq) of joints sampled every ``dt`` s, by central differences; zero
    at the first and last sample (a plan starts and ends at rest)."""
    qd = np.gradient(q, dt, axis=0)
    qd[0] = qd[-1] = 0.0
    return qd


def joint_use(qd: np.ndarray, wl, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Per sample, the joints' velocity (N, nq) and, per step, acceleration (N - 1, nq) over
    their limits (``wl``: :class:`slosh_cli.core.robot.model.JointLimits`)."""
    return np.abs(qd) / wl.v_max, np.abs(np.diff(qd, axis=0)) / (wl.a_max * dt)


@dataclass(frozen=True)
class _Excess:
    """Per sample, each limit's use as a ratio (> 1: exceeded): joint velocity (N, 6) and
    acceleration (N - 1, 6), ``alpha_rel`` over its goal (N,), the axis's tilt over its limit
    (N,)."""

    velocity: np.ndarray
    acceleration: np.ndarray
    alpha: np.ndarray
    tilt: np.ndarray

    @staticmethod
    def of(qd: np.ndarray, alpha: np.ndarray, e_c: np.ndarray, wl, opts: TiltOptions,
           goal: float) -> "_Excess":
        r_alpha = alpha / goal if math.isfinite(opts.alpha_lim) else np.zeros(len(alpha))
        r_v, r_a = joint_use(qd, wl, opts.dt)
        return _Excess(velocity=r_v, acceleration=r_a, alpha=r_alpha,
                       tilt=np.linalg.norm(e_c, axis=1) / opts.tilt_max)

    def within(self, k0: int, k1: int) -> "_Excess":
        """The samples k0..k1 (inclusive)."""
        return _Excess(self.velocity[k0:k1 + 1], self.acceleration[k0:k1],
                       self.alpha[k0:k1 + 1], self.tilt[k0:k1 + 1])

    def ok(self) -> bool:
        return bool(self.velocity.max() <= 1.0 and self.acceleration.max() <= 1.0
                    and self.alpha.max() <= 1.0 and self.tilt.max() <= 1.0)


def _spans(stops: dict[int, int], n: int) -> list[tuple[int, int]]:
    """Samples (first, last) of each segment; the last one keeps the hold after its stop (the
    liquid's swing there is what that segment left)."""
    ends = sorted(stops.values())
    starts = [0, *ends[:-1]]
    ends[-1] = n - 1
    return list(zip(starts, ends))


def _rescaled(sc: _Scales, e: _Excess) -> _Scales:
    """A segment's limits lowered by what its samples exceeded (unchanged if nothing): the
    angle's and the tilt's share by the ratio, a wrist joint's acceleration by the container's
    turning, another joint's by the pivot's acceleration and jerk, a velocity by all speeds.
    Each segment is corrected on its own, so a segment that kept its limits is not slowed for
    another's sake (lift_move_lower's lift for its lowering)."""
    r_alpha, r_tilt = float(e.alpha.max()), float(e.tilt.max())
    r_v, r_a = e.velocity.max(axis=0), e.acceleration.max(axis=0)
    if r_alpha > 1.0:
        sc = replace(sc, alpha=sc.alpha * 0.995 / r_alpha)
    if r_tilt > 1.0:
        sc = replace(sc, tilt=sc.tilt / (1.005 * r_tilt))
    if r_v.max() > 1.0:
        sc = replace(sc, vel=sc.vel / (1.01 * float(r_v.max())))
    if r_a.max() > 1.0 and int(np.argmax(r_a)) >= 3:
        # a wrist joint: the container's turning is too quick, the pivot may stay as fast
        sc = replace(sc, wrist=sc.wrist / (1.01 * float(r_a.max())))
    elif r_a.max() > 1.0:
        sc = replace(sc, acc=sc.acc / (1.01 * float(r_a.max())))
    return sc


def _carried_alpha(scales: list[_Scales], per_seg: list[_Excess], lead: int) -> list[_Scales]:
    """An ``alpha_rel`` excess in the first ``lead`` samples of a segment (the blend after its
    start stop, where the container comes out of upright) is mostly the swing the segment before
    left at its stop: that one's angle is lowered by the ratio too."""
    out = list(scales)
    for j in range(1, len(per_seg)):
        a = per_seg[j].alpha
        if a.max() > 1.0 and int(np.argmax(a)) < lead:
            sc = out[j - 1]
            out[j - 1] = replace(sc, alpha=min(sc.alpha, scales[j - 1].alpha * 0.995 / float(a.max())))
    return out


def _segments(waypoints: list[Waypoint], targets: np.ndarray):
    """(stop index, end target, [(pass-through index, target)]) per stop-to-stop segment."""
    out, vias = [], []
    for i, (wp, tg) in enumerate(zip(waypoints, targets)):
        if wp.pass_through:
            vias.append((i, tg))
        else:
            out.append((i, tg, vias))
            vias = []
    return out


def _limits(limits: TaskLimits, robot: RobotModel, opts: TiltOptions, sc: _Scales) -> qp.SegmentLimits:
    wl = robot.limits
    rate = opts.wrist_share * float(np.min(wl.v_max[3:6])) * sc.vel
    rate_acc = opts.wrist_share * float(np.min(wl.a_max[3:6])) * sc.acc * sc.wrist
    tan_alpha = math.tan(min(opts.alpha_lim * (1.0 - opts.margin) * sc.alpha, opts.tilt_max))
    return qp.SegmentLimits(
        velocity=np.asarray(limits.velocity[:3]) * sc.vel,
        acceleration=np.asarray(limits.acceleration[:3]) * sc.acc,
        jerk=np.asarray(limits.jerk[:3]) * sc.acc,
        tan_tilt=math.tan(opts.tilt_max * sc.tilt), tan_alpha=tan_alpha, rate=rate, rate_acc=rate_acc,
        rate_jerk=rate_acc / (4 * opts.lp_step), pass_radius=opts.pass_radius)


def _passages(pts: np.ndarray, slim: qp.SegmentLimits, opts: TiltOptions) -> np.ndarray:
    """Shares of the segment's time at which it passes its interior points: the time-optimal
    timing along them (:func:`slosh_cli.core.min_time.passage.passage_fractions`, as the
    upright plan uses), with the quasi-static angle of a container tilted to its limit and the
    liquid at its angle to it; shares of the length if that timing fails. Shares of the length
    ignore that a motion from rest covers its first metres slowly: on the arc benchmark path they
    made the tilt plan slower than the upright one."""
    if len(pts) < 3:
        return np.zeros(0)
    angle = min(opts.tilt_max + opts.alpha_lim, math.radians(80.0))
    f = passage_fractions(pts, slim.velocity, slim.acceleration, angle)
    if f is not None:
        return f
    length = np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))
    return length[:-1] / length[-1]


def _plan_motion(start: np.ndarray, waypoints, limits: TaskLimits, liquid: LiquidModel,
                 slims: list[qp.SegmentLimits], opts: TiltOptions, hints: list[int] | None):
    """The chained segments (``slims``: the limits of each) refined to ``dt``: dict of arrays,
    stop samples, segment times, samples per segment."""
    sub = max(1, int(round(opts.lp_step / opts.dt)))
    h = sub * opts.dt
    targets = task_targets(waypoints, start)
    pos, yaw0, liq0 = start[:3], float(start[3]), np.zeros(4)
    parts, stops, seg_times, counts = [], {}, [], []
    k0 = 0
    for j, (stop, tg, vias) in enumerate(_segments(waypoints, targets)):
        slim = slims[j]
        pts = np.vstack([pos, *[v[:3] for _, v in vias], tg[:3]])
        dist = np.abs(np.diff(pts, axis=0)).sum(axis=0)
        t_kin = max(float(d / slim.velocity[i]) for i, d in enumerate(dist))
        t_min = max(t_kin, yaw_time(tg[3] - yaw0, limits.velocity[3], limits.acceleration[3]))

        seg_lim = slim
        if float(np.hypot(*dist[:2])) > SIDEWAYS_MIN:
            # the QP's pendulum ignores the vertical acceleration (it scales gravity): keep it
            # small while the container moves sideways
            acc = slim.acceleration.copy()
            acc[2] = min(acc[2], VERTICAL_SHARE * liquid.g)
            seg_lim = replace(slim, acceleration=acc)
        fracs = _passages(pts, seg_lim, opts)    # the timing within the limits the QP keeps

        def solve(n, _p=pos, _tg=tg, _liq=liq0, _vias=vias, _f=fracs, _lim=seg_lim):
            via = [(int(round(f * n)), v[:3]) for f, (_, v) in zip(_f, _vias)]
            return qp.solve_segment(liquid, _p, _tg[:3], _liq, _lim, n, h, via)

        n_lo = int(math.ceil(t_min / h))
        if hints is not None:
            n_lo = max(n_lo, int(0.97 * hints[j]))
        n_cap = int(opts.max_time / h)
        left = opts.time_cap - sum(seg_times)
        capped = math.isfinite(left) and left / h < n_cap
        if capped:
            n_cap = int(math.floor(left / h + 1e-9))
        try:
            if n_cap < max(n_lo, 2):
                raise ValueError("no room left")
            n, sol = qp.min_samples(solve, n_lo, n_cap)
        except ValueError:
            if capped:
                raise NotFaster(f"the tilted motion to {waypoints[stop].name} cannot arrive "
                                f"before {opts.time_cap:.3f} s") from None
            raise InfeasibleError(f"no tilt-compensated motion to {waypoints[stop].name} within "
                                  f"{opts.max_time:g} s") from None
        fine = refine(sol, liquid, sub)
        fine["yaw"] = yaw_profile(yaw0, float(tg[3]), n * sub)
        parts.append({k: v[:-1] for k, v in fine.items()})
        k0 += n * sub
        stops[stop] = k0
        seg_times.append(n * h)
        counts.append(n)
        pos, yaw0 = tg[:3], float(tg[3])
        liq0 = np.concatenate([sol.s[-1], sol.sd[-1]])
        last = fine
    # the last sample, then the hold: the liquid swings freely, the container rests upright
    n_hold = int(round(opts.settle_time / opts.dt))
    end = {k: v[-1:] for k, v in last.items()}
    parts.append(end)
    out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    for k in out:
        out[k] = np.concatenate([out[k], np.repeat(out[k][-1:], n_hold, axis=0)])
    out["a"][-n_hold:] = 0.0
    out["v"][-n_hold:] = 0.0
    return out, stops, tuple(seg_times), counts


def plan_tilt(robot: RobotModel, q0: np.ndarray, waypoints: list[Waypoint], limits: TaskLimits,
              liquid: LiquidModel, opts: TiltOptions,
              progress: Callable[[str], None] | None = None) -> TiltPlan:
    """Plan (see the module docstring).

    Raises:
        NotFaster: no motion arriving before ``opts.time_cap``.
        InfeasibleError: no motion within the limits (which limit is said), e.g. a joint's
            velocity or acceleration still exceeded after the correction rounds.
        KinematicsError: a pose along the motion out of the robot's reach.
    """
    wall = time.perf_counter()
    fs = robot.frame_state(q0)
    start = np.array([*fs.position, fs.yaw])
    wl = robot.limits
    n_seg = len(_segments(waypoints, task_targets(waypoints, start)))
    scales, hints = [_Scales()] * n_seg, None
    goal = opts.alpha_lim * (1.0 - opts.margin)
    for it in range(1, opts.iterations + 1):
        if progress is not None:
            progress(f"tilt plan, round {it}")
        slims = [_limits(limits, robot, opts, sc) for sc in scales]
        m, stops, seg_times, hints = _plan_motion(start, waypoints, limits, liquid, slims, opts,
                                                  hints)
        t = np.arange(len(m["p"])) * opts.dt
        axes, e_c = _corrected_axes(liquid, t, m, stops, opts.blend)
        rot = tilt_rotations(axes, m["yaw"])
        q = track_poses(robot, q0, m["p"], rot)
        qd = joint_rates(q, opts.dt)
        _, alpha_nl = simulate_relative(liquid, t, m["a"], axes, angular_velocity(t, rot))
        alpha_lin = np.linalg.norm(simulate_linear(liquid, t, m["a"][:, :2])[:, 0, :] - e_c,
                                   axis=1)
        alpha = np.maximum(alpha_nl, alpha_lin)
        excess = _Excess.of(qd, alpha, e_c, wl, opts, goal)
        r_v, r_a = excess.velocity.max(axis=0), excess.acceleration.max(axis=0)
        in_range = np.all(q >= wl.q_min) and np.all(q <= wl.q_max)
        if progress is not None:
            progress(f"tilt plan, round {it}: {sum(seg_times):.3f} s, alpha_rel "
                     f"{math.degrees(float(alpha.max())):.2f} deg, joints x{r_v.max():.2f} velocity, "
                     f"x{r_a.max():.2f} acceleration")
        spans = _spans(stops, len(t))
        per_seg = [excess.within(a, b) for a, b in spans]
        if all(e.ok() for e in per_seg):
            break       # a joint out of its range is refused below: the rounds would not move it
        scales = [_rescaled(sc, e) for sc, e in zip(scales, per_seg)]
        scales = _carried_alpha(scales, per_seg, int(round(opts.blend / opts.dt)))
    else:
        _refuse(r_v, r_a, alpha, float(excess.tilt.max()), opts, it)
    if not in_range:
        raise KinematicsError("the tilted motion takes a joint out of its range")
    pos, rot_fk = robot.positions(q)
    return TiltPlan(t=t, position=pos, rotation=rot_fk, q=q, qd=qd, velocity=m["v"],
                    acceleration=m["a"], yaw=m["yaw"], alpha_rel=alpha,
                    tilt=np.arccos(np.clip(rot_fk[:, 2, 2], -1.0, 1.0)), stop_samples=stops,
                    segment_times=seg_times, motion_time=float(t[max(stops.values())]),
                    joint_velocity_ratio=r_v, joint_acceleration_ratio=r_a, iterations=it,
                    planning_time=time.perf_counter() - wall)


def _corrected_axes(liquid: LiquidModel, t: np.ndarray, m: dict, stops: dict[int, int],
                    blend: float) -> tuple[np.ndarray, np.ndarray]:
    """Container axes (N, 3) that keep the QP's liquid-to-container offset ``d = s - c`` for
    both of verify's models (docs/tilt.md): the linear liquid ``tau`` (= the QP's ``s``, the same
    equation) is read as a tilt vector in angles, the nonlinear one is the normal ``n_nl``
    (simulated without the container's rotation, which only enters its tiny relative damping),
    as the tilt vector ``e_nl`` of :func:`axis_tilt_vectors`. Where they differ (by 2 deg at a
    27 deg swing: ``atan(a/g)`` against ``a/g``) the axis is put midway, ``(tau + e_nl)/2 - d``,
    so each model sees ``d`` plus half the difference. A smoothstep window ``w`` (1 inside each
    segment, 0 for ``blend`` s at its stops, where the container comes to rest upright) fades
    from the QP's own axis to that one. Also the axes' tilt vectors (N, 2)."""
    n_nl, _ = simulate_relative(liquid, t, m["a"], axes_from_tangents(m["c"]),
                                np.zeros((len(t), 3)))
    w = np.zeros(len(t))
    k0 = 0
    for k1 in sorted(stops.values()):
        u = (t[k0:k1 + 1] - t[k0]) / max(blend, 1e-9)
        v = (t[k1] - t[k0:k1 + 1]) / max(blend, 1e-9)
        w[k0:k1 + 1] = _smoothstep(np.minimum(np.minimum(u, v), 1.0))
        k0 = k1
    own = axis_tilt_vectors(axes_from_tangents(m["c"]))
    mid = 0.5 * (m["s"] + axis_tilt_vectors(n_nl)) - (m["s"] - m["c"])
    e = (1.0 - w[:, None]) * own + w[:, None] * mid
    return axes_from_tilt_vectors(e), e


def _smoothstep(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return 10 * u**3 - 15 * u**4 + 6 * u**5


def _refuse(r_v: np.ndarray, r_a: np.ndarray, alpha: np.ndarray, tilt_ratio: float,
            opts: TiltOptions, it: int):
    """The limit still exceeded after the rounds, said (InfeasibleError)."""
    if r_v.max() > 1.0:
        j = int(np.argmax(r_v))
        raise InfeasibleError(f"joint {j + 1}'s velocity limit is exceeded {r_v[j]:.3f}x on the "
                              f"tilted motion after {it} rounds of slowing it down")
    if r_a.max() > 1.0:
        j = int(np.argmax(r_a))
        raise InfeasibleError(f"joint {j + 1}'s acceleration limit is exceeded {r_a[j]:.3f}x on "
                              f"the tilted motion after {it} rounds of slowing it down")
    if tilt_ratio > 1.0:
        raise InfeasibleError(f"the container's tilt reaches {tilt_ratio:.3f}x its limit of "
                              f"{math.degrees(opts.tilt_max):g} deg after {it} rounds")
    raise InfeasibleError(f"the liquid's angle to the container reaches "
                          f"{math.degrees(float(alpha.max())):.3f} deg > "
                          f"{math.degrees(opts.alpha_lim):g} deg after {it} rounds")


__all__ = ["TiltOptions", "TiltPlan", "NotFaster", "plan_tilt", "joint_rates", "joint_use",
           "DEFAULT_TILT_DEG", "KinematicsError"]
