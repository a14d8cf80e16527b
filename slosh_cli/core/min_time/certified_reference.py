"""The certified optimal reference of ``slosh plan --method optimal``.

:class:`slosh_cli.core.min_time.optimal_reference.OptimalReference` plans the minimum-time legs for one
angle; this module picks that angle so that the reference's own container motion, run through
the certificate ``slosh verify`` issues (:func:`slosh_cli.core.certify.verify.certify`), stays below the
planning limit: the linear SOCP of the legs does not see the nonlinear pendulum's extra tilt at
large angles, nor its amplitude-dependent period over chained legs.
"""

from __future__ import annotations

import numpy as np

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.min_time.optimal_reference import OptimalReference
from slosh_cli.core.paths import TaskLimits, Waypoint
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import InfeasibleError


def reference_trajectory(ref: OptimalReference) -> Trajectory:
    """The reference's container motion, all legs back to back, as a ZOH :class:`Trajectory`
    (what the QP is asked to track; certified by :func:`slosh_cli.core.certify.verify.certify`)."""
    pos = [ref.legs[0].position[:1, :3]]
    vel = [ref.legs[0].velocity[:1, :3]]
    acc = []
    for leg in ref.legs:
        pos.append(leg.position[1:, :3])
        vel.append(leg.velocity[1:, :3])
        acc.append(leg.acceleration[:-1, :3])
    acc.append(np.zeros((1, 3)))
    p = np.vstack(pos)
    return Trajectory(t=np.arange(p.shape[0]) * ref.dt, position=p, velocity=np.vstack(vel),
                      acceleration=np.vstack(acc), acc_hold="zoh")


def _next_angle(tried: list[tuple[float, float]], target: float) -> float:
    """The next planning angle from the (planned, certified) pairs tried so far, all certified
    above ``target``: the ratio rule after one try, then the secant through the last two (within
    [0.8, 0.999] x the last planned angle; the ratio rule squared if the secant is not sane)."""
    a1, c1 = tried[-1]
    ratio = target / c1
    if len(tried) == 1:
        return 0.999 * a1 * ratio
    a0, c0 = tried[-2]
    nxt = a1 * ratio * ratio
    if c1 != c0 and (c1 - c0) * (a1 - a0) > 0:  # certified grows with the planned angle
        nxt = a1 + (target - c1) * (a1 - a0) / (c1 - c0)
    return float(np.clip(0.999 * nxt, 0.8 * a1, 0.999 * a1))


def optimal_reference(robot, q0: np.ndarray, waypoints: list[Waypoint], limits: TaskLimits,
                      liquid: LiquidModel, opts, ref_margin: float = 0.005, attempts: int = 6,
                      **kwargs) -> OptimalReference:
    """The reference for ``plan(..., reference=...)``: start from the robot at ``q0``, the
    planner options' ``dt`` and arrival tolerance, joint-consistent legs, and a *certified*
    angle: the reference's own container motion, run through the certificate ``slosh verify``
    issues (:func:`slosh_cli.core.certify.verify.certify`: linear and nonlinear model, between samples,
    after arrival), stays at or below ``target = opts.alpha_plan (1 - ref_margin)``.

    The legs are first planned for ``target`` itself (the SOCP constrains the linear model with
    and without the vertical acceleration at the samples and half-way); if the certificate
    exceeds it (the nonlinear pendulum tilts a little more at large angles), the legs are
    re-planned for a smaller angle (``alpha target / certified``, then the secant through the
    last two tries; at most ``attempts`` builds), starting from the joint scaling the previous
    build found. The QP's own
    cone, ``opts.alpha_plan``, is then above the reference, so the QP never has to clip it (a
    clipped reference near a stop cannot brake in time: the overshoot of issue 4).
    ``OptimalReference.certified`` holds the certified maximum (rad) and ``planned_alpha`` the
    angle the legs were planned for.
    """
    from slosh_cli.core.certify.verify import certify

    fs = robot.frame_state(np.asarray(q0, dtype=float))
    start = np.array([*fs.position, fs.yaw])
    cone = "envelope" if opts.mode == "paper" else opts.cone
    target = opts.alpha_plan * (1.0 - ref_margin)
    alpha = target
    start_limits = None
    tried: list[tuple[float, float]] = []  # (planned, certified)
    for _ in range(attempts):
        ref = OptimalReference(waypoints, start, limits, liquid, opts.dt, alpha,
                               tol=opts.tol, max_time=opts.max_time, cone=cone, robot=robot,
                               q0=q0, start_limits=start_limits, **kwargs)
        ref.planned_alpha = alpha
        if not np.isfinite(target):
            ref.certified = float("nan")
            return ref
        cert = certify(reference_trajectory(ref), liquid)
        ref.certified = max(cert.linear.alpha_max, cert.nonlinear.alpha_max)
        if ref.certified <= target:
            return ref
        tried.append((alpha, ref.certified))
        start_limits = ref.leg_limits  # the joint scaling found carries over (a smaller angle needs less)
        alpha = _next_angle(tried, target)
    raise InfeasibleError(
        f"the optimal reference could not be made to certify below {np.degrees(target):.3f} deg "
        f"(last: {np.degrees(ref.certified):.3f} deg planned for {np.degrees(alpha):.3f} deg)")
