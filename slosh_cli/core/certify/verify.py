"""The certificate: an upper bound of the sloshing angle over [t0, infinity) under both models.

How the bound is obtained (for the interpolated input of :mod:`slosh_cli.core.certify.pivot`,
zero after the last sample — the same input for both models):

1. The input's pieces (the sample intervals, then the rest after the last sample) are
   evaluated on a grid that subdivides each so that no step exceeds
   ``T_n / points_per_period``; the rest is simulated for ``after_periods`` natural periods.
2. Linear model: exact at the grid points (:mod:`.linear_response`). Nonlinear model: DOP853
   (rtol 1e-9), continuous inside each piece, restarted at each breakpoint.
3. Between grid points: the chord bounds of :mod:`slosh_cli.core.liquid.bounds` (for the
   nonlinear angle also beyond 90 deg); the largest amount they add is reported
   (``margin``).
4. After the simulated rest: linear, the free ellipse bounded by the largest singular value of
   its coefficients; nonlinear, the turning-angle bound of the free damped spherical pendulum
   (exact at a turning point), the free swing simulated on until that bound is below the
   simulated maximum. What the closed-form bound adds above the simulated maximum is reported
   (``after_margin``).

The reported ``alpha_max`` is the larger of the during-motion bound and the after-rest bound.
Nothing is certified after a trajectory that does not end at rest.

With the container's orientation (``rotations``) and a container that tilts or turns, the angle
certified is ``alpha_rel``, between the surface and the container's axis (:mod:`.tilted`,
docs/tilt.md); an upright container that does not turn takes the upright path unchanged.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PPoly

from slosh_cli.core.certify.orientation import END_RATE_TOL, container_orientation
from slosh_cli.core.certify.pivot import (
    END_SPEED_TOL,
    end_slope_bound,
    evaluation_grid,
    interval_inputs,
    pivot_motion,
    rest_extended,
)
from slosh_cli.core.certify.resolution import varying_resolution
from slosh_cli.core.certify.tilted import (
    TiltedInput,
    linear_relative,
    nonlinear_relative_upper,
    relative_angles,
)
from slosh_cli.core.liquid.bounds import (
    angle_between_samples_bound,
    between_samples_bound,
    linear_after_rest_bound,
    nonlinear_after_rest_bound,
)
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.liquid.nonlinear import acceleration_rhs, simulate_nonlinear, sloshing_angle
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import ModelError

__all__ = [
    "END_JOINT_SPEED_TOL",
    "END_SPEED_TOL",
    "MAX_FREE_PERIODS",
    "Certificate",
    "ModelCertificate",
    "certify",
]

END_JOINT_SPEED_TOL = 1e-3
"""A joint faster than this at the last sample (rad/s, from the qd columns): not at rest."""
START_SPEED_TOL = 1e-2
"""A container faster than this at the first sample (m/s) is a log cut while it moves, and is not
certified; 10x the end's threshold, as the start's speed is estimated without the end's
third-difference bound (core/certify/pivot.py _edge_speed)."""
START_JOINT_SPEED_TOL = 1e-2
"""The same for a joint's speed column at the first sample, rad/s (0.57 deg/s)."""
MAX_FREE_PERIODS = 400.0
"""Longest free swing the nonlinear after-rest bound simulates, in natural periods."""


@dataclass(frozen=True)
class ModelCertificate:
    """Result for one model. Angles in rad, times in s.

    ``margin``: the most the between-points bound adds above the larger end value of an
    interval; ``after_margin``: what the closed-form after-rest bound adds above the simulated
    maximum after rest (0 when the simulated maximum dominates).
    """

    name: str
    alpha_max: float
    t_max: float
    phase: str
    during_bound: float
    after_bound: float | None
    margin: float
    after_margin: float
    t: np.ndarray = field(repr=False)
    alpha: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        if self.phase not in ("during", "after"):
            raise ModelError(f"phase must be 'during' or 'after', got {self.phase!r}")
        if not self.alpha_max >= self.during_bound - 1e-15:
            raise ModelError("alpha_max must bound the during-motion maximum")


@dataclass(frozen=True)
class Certificate:
    linear: ModelCertificate
    nonlinear: ModelCertificate
    alpha_lim: float | None
    motion_start: float
    motion_end: float
    ends_at_rest: bool
    max_tilt: float | None
    warnings: tuple[str, ...] = ()
    end_tilt: float | None = None
    """The container's tilt at the last sample (held after it), rad; None without orientation."""
    starts_at_rest: bool = True
    """False: the container moves at the first sample, so the liquid's state there is unknown and
    nothing is certified (a log that starts mid-motion: the liquid may already slosh)."""
    relative: bool = False
    """True: the angles are alpha_rel, to the container's axis (it tilts or turns); False: to the
    vertical (an upright container: the same angle)."""

    @property
    def models(self) -> dict[str, ModelCertificate]:
        return {"linear": self.linear, "nonlinear": self.nonlinear}

    def model_passed(self, name: str) -> bool | None:
        """False if the trajectory does not start and end at rest (the liquid's state at the
        first sample is unknown; nothing is certified after the last), else whether the model
        stays within the limit; None without a limit."""
        if not (self.ends_at_rest and self.starts_at_rest):
            return False
        if self.alpha_lim is None:
            return None
        return bool(self.models[name].alpha_max <= self.alpha_lim)

    @property
    def passed(self) -> bool | None:
        """True if both models stay within the limit for all time; False if either can exceed it
        or the trajectory does not start and end at rest; None (at rest at both ends) without a
        limit."""
        results = [self.model_passed(n) for n in ("linear", "nonlinear")]
        if False in results:
            return False
        return None if None in results else True


def worse_of(a: Certificate, b: Certificate) -> Certificate:
    """A certificate that holds for both of two readings of one file (its position columns and
    the forward kinematics of its joints): per model the one with the larger maximum (each
    bounds its input for all time), at rest only where both are, the warnings of both."""
    def pick(x: ModelCertificate, y: ModelCertificate) -> ModelCertificate:
        return x if x.alpha_max >= y.alpha_max else y

    tilts = [v for v in (a.max_tilt, b.max_tilt) if v is not None]
    return dataclasses.replace(
        a, linear=pick(a.linear, b.linear), nonlinear=pick(a.nonlinear, b.nonlinear),
        motion_start=min(a.motion_start, b.motion_start),
        motion_end=max(a.motion_end, b.motion_end), ends_at_rest=a.ends_at_rest and b.ends_at_rest,
        starts_at_rest=a.starts_at_rest and b.starts_at_rest,
        max_tilt=max(tilts) if tilts else None,
        warnings=tuple(dict.fromkeys(a.warnings + b.warnings)))


def _rest_at_start(traj: Trajectory, motion, warnings: list[str]) -> bool:
    """Whether the container is still at the first sample: the models start with the liquid at
    rest there (an assumption no file can prove: a log cut at a standstill inside a motion looks
    the same), and a container that moves there shows a log cut while moving. Looser than the
    end's test, which must bound the speed (the rest after the last sample is certified): a
    motion that starts on its first sample with a jerk is at rest there."""
    moving = motion.start_speed > START_SPEED_TOL
    if moving:
        warnings.append(f"the container may move at up to {motion.start_speed:.3g} m/s at the "
                        f"first sample (its speed there and what its digits allow; still is <= "
                        f"{START_SPEED_TOL:.2g} m/s): the liquid's state there is unknown, so "
                        "nothing is certified (a log must start before the motion, with digits "
                        "fine enough for its rate)")
    if traj.qd is not None:
        k = int(np.argmax(np.abs(traj.qd[0])))
        if abs(traj.qd[0, k]) > START_JOINT_SPEED_TOL:
            moving = True
            warnings.append(f"joint {k + 1} moves at {np.degrees(traj.qd[0, k]):.3g} deg/s at the "
                            f"first sample (still is <= {np.degrees(START_JOINT_SPEED_TOL):.2g} "
                            "deg/s): the liquid's state there is unknown, so nothing is certified")
    return not moving


def _rest_at_end(traj: Trajectory, motion) -> tuple[bool, list[str]]:
    msgs = []
    if motion.end_speed > END_SPEED_TOL:
        msgs.append(f"the container may still move at up to {motion.end_speed:.3g} m/s at the last sample "
                    f"(from the {motion.end_speed_source}; at rest is <= {END_SPEED_TOL:.2g} m/s)")
    if traj.yaw is not None and traj.rotation is None and traj.t.size > 1:
        # a heading column turning at the end: the robot still moves (the orientation's own
        # check covers files with the full rotation)
        yaw = np.asarray(traj.yaw, dtype=float)[:, None]
        rate = end_slope_bound(traj.t, yaw, varying_resolution(
            yaw, traj.steps.get("yaw") if traj.steps else None))
        if rate > END_RATE_TOL:
            msgs.append(f"the container may still turn about the vertical at up to "
                        f"{np.degrees(rate):.3g} deg/s at the last sample (at rest is <= "
                        f"{np.degrees(END_RATE_TOL):.2g} deg/s)")
    if traj.qd is not None:
        k = int(np.argmax(np.abs(traj.qd[-1])))
        if abs(traj.qd[-1, k]) > END_JOINT_SPEED_TOL:
            msgs.append(f"joint {k + 1} still turns at {np.degrees(traj.qd[-1, k]):.3g} deg/s at the "
                        f"last sample (at rest is <= {np.degrees(END_JOINT_SPEED_TOL):.2g} deg/s)")
    return not msgs, [m + ": nothing can be certified after the trajectory" for m in msgs]


def _turning_motion(motion, orient, ends_at_rest: bool, warnings: list[str]):
    """The motion's span widened by the container's turning, and whether it ends at rest (a
    container still turning at the last sample does not)."""
    rate, rate_tol = orient.end_rate()
    if rate > rate_tol:
        ends_at_rest = False
        warnings.append(f"the container may still turn at up to {np.degrees(rate):.3g} deg/s at the last "
                        f"sample (at rest is <= {np.degrees(rate_tol):.2g} deg/s): nothing can be "
                        "certified after the trajectory")
    span = orient.turning_span()
    if span is not None:  # turning is motion too
        if motion.motion_end > motion.motion_start:
            span = (min(span[0], motion.motion_start), max(span[1], motion.motion_end))
        motion = dataclasses.replace(motion, motion_start=span[0], motion_end=span[1])
    return motion, ends_at_rest


def _linear(model: LiquidModel, grid, a_start, a_end, after_from: float | None):
    from slosh_cli.core.certify.linear_response import linear_on_grid

    states = linear_on_grid(model, grid, a_start[:, :2], a_end[:, :2])
    tau, tau_d = states[:, 0, :], states[:, 1, :]
    w2, cd, inv_l = model.omega_n**2, 2 * model.xi * model.omega_n, 1.0 / model.length
    # tau'' on each interval at its two ends, from the interval's own input (one-sided values)
    dd = np.stack([np.linalg.norm(a_start[:, :2] * inv_l - cd * tau_d[:-1] - w2 * tau[:-1], axis=1),
                   np.linalg.norm(a_end[:, :2] * inv_l - cd * tau_d[1:] - w2 * tau[1:], axis=1)], axis=1)
    mag = np.linalg.norm(tau, axis=1)
    upper, margin = between_samples_bound(mag, dd, grid)
    after = after_margin = None
    if after_from is not None:
        simulated = float(np.max(upper[grid[:-1] >= after_from - 1e-12], initial=0.0))
        closed = linear_after_rest_bound(model, tau[-1], tau_d[-1])
        after, after_margin = max(simulated, closed), max(0.0, closed - simulated)
    return mag, upper, margin, after, after_margin


def nonlinear_atol(linear_max: float) -> float:
    """The nonlinear integration's absolute tolerance on n for a swing of about ``linear_max``
    rad (the linear model's maximum): 1e-11 down to swings of 0.1 rad, then in proportion, to
    1e-6 rad at least. An absolute error of 1e-11 is 0.3 % of a 3e-9 rad swing, and the
    certificate must not fall below the truth at any amplitude."""
    return 1e-11 * min(1.0, max(float(linear_max), 1e-6) / 0.1)


def _nonlinear_upper(model: LiquidModel, y, a_start, a_end, grid):
    """Angle bounds per interval, n'' at each interval's ends from its own input."""
    n, nd = y[:, :3], y[:, 3:]
    n_dd = np.stack([acceleration_rhs(model, n[:-1], nd[:-1], a_start),
                     acceleration_rhs(model, n[1:], nd[1:], a_end)], axis=1)
    return angle_between_samples_bound(n, n_dd, grid)


def _nonlinear_free_bound(model: LiquidModel, y_end: np.ndarray, simulated_max: float, h: float,
                          chunk_periods: float = 3.0,
                          rot_end: np.ndarray | None = None,
                          atol: float = 1e-11) -> tuple[float, float]:
    """(bound for all time after ``y_end`` with the pivot at rest, what its closed form adds).

    The turning-angle bound (:func:`nonlinear_after_rest_bound`) is exact at a turning point of
    the swing and above the next maximum elsewhere (by what damping takes before it). The free
    swing is simulated on, chunk by chunk (step ``h``, the same between-points bound as during
    the motion), until the bound at the end of the simulated swing is below its simulated
    maximum, or for at most ``MAX_FREE_PERIODS``: max(simulated, bound at the end) is valid for
    all later time.

    ``rot_end``: the orientation a tilted container holds after rest; the angle is then
    ``alpha_rel`` and the closed form the turning angle plus the container's tilt (triangle
    inequality on the sphere: the swing hangs about the vertical).
    """
    best = simulated_max
    y = np.asarray(y_end, dtype=float)
    tilt = 0.0 if rot_end is None else float(np.arctan2(np.hypot(rot_end[0, 2], rot_end[1, 2]),
                                                        rot_end[2, 2]))

    def closed(state):
        return min(np.pi, nonlinear_after_rest_bound(model, state[:3], state[3:]) + tilt)

    bound = closed(y)
    chunk = chunk_periods * model.period
    rest = PPoly(np.zeros((1, 1, 3)), np.array([0.0, chunk]))
    w = model.omega_n
    periods = 0.0
    while (bound > best or periods == 0.0) and periods < MAX_FREE_PERIODS:
        # the arc per step at most w h: a swing of energy eps (per L^2) moves at most
        # sqrt(2 eps) (near the top up to 2 w, twice a small swing's speed)
        eps = 0.5 * float(y[3:] @ y[3:]) + w * w * (1.0 - y[2] / np.linalg.norm(y[:3]))
        step = h * min(1.0, w / np.sqrt(max(2.0 * eps, 1e-300)))
        grid = np.linspace(0.0, chunk, int(np.ceil(chunk / step)) + 1)
        zero = np.zeros((grid.size - 1, 3))
        ys = simulate_nonlinear(model, rest, grid, state0=y, atol=atol)
        if rot_end is None:
            up = _nonlinear_upper(model, ys, zero, zero, grid)[0]
        else:
            rots = np.broadcast_to(rot_end, (grid.size, 3, 3))
            up = nonlinear_relative_upper(model, ys, zero, zero, grid, rots, zero)[0]
        best = max(best, float(np.max(up)))
        y = ys[-1]
        bound = closed(y)
        periods += chunk_periods
    return max(best, bound), max(0.0, bound - best)


MIN_MOTION_POINTS = 64
"""Grid points over the sampled part at least: the between-points bound adds ~h^2 |s''| / 4,
which for a motion shorter than a natural period (a few samples) is of the order of the swing
itself when h is the sample step (6-38 % above the truth for moves of 3-6 samples); with 64
points those moves are certified within 0.4 % of the independent reference
(tests/test_verify_differential.py, test_a_motion_of_a_few_samples_is_bounded_tightly)."""


def _grid_steps(x: np.ndarray, h: float, t_last: float) -> np.ndarray:
    """The largest grid step per input piece: ``h``, and over the sampled part (up to
    ``t_last``) also at most its duration / MIN_MOTION_POINTS."""
    span = t_last - float(x[0])
    fine = min(h, span / MIN_MOTION_POINTS) if span > 0 else h
    return np.where(x[:-1] < t_last - 1e-12, fine, h)


def _finish(name, grid, alpha, upper, margin, motion_end, after, after_margin) -> ModelCertificate:
    during_mask = grid[1:] <= motion_end + 1e-12
    during = float(np.max(upper[during_mask], initial=0.0))
    if after is not None and after > during:
        idx = np.nonzero(grid >= motion_end)[0]
        phase, best = "after", after
    else:
        idx = np.nonzero(grid <= motion_end + 1e-12)[0]
        phase, best = "during", during if after is None else max(during, after)
    k = int(idx[np.argmax(alpha[idx])])
    return ModelCertificate(name, best, float(grid[k]), phase, during, after, margin,
                            0.0 if after_margin is None else after_margin, grid, alpha)


MIN_SAMPLES_PER_PERIOD = 8
"""Fewer samples per natural period than this are warned: the certificate is of the motion the
file describes (a spline through its samples, or its acceleration columns), and a robot's own
interpolation between samples that far apart may excite the liquid differently (a resonant
cosine sampled 2.5 times per period certified at 23.3 deg where the cosine itself reaches
27.9 deg)."""


def _sampling_warning(t: np.ndarray, pos: np.ndarray, model: LiquidModel,
                      warnings: list[str]) -> None:
    """The warning of MIN_SAMPLES_PER_PERIOD, on the steps in which the container moves (a
    rest may be sampled as sparsely as a file likes)."""
    moving = np.any(np.abs(np.diff(pos, axis=0)) > 1e-9, axis=1)
    if not moving.any():
        return
    step = float(np.max(np.diff(t)[moving]))
    per = model.period / step
    if per < MIN_SAMPLES_PER_PERIOD:
        warnings.append(f"samples up to {step:.4g} s apart: {per:.1f} per natural period of the "
                        f"liquid ({model.period:.4g} s); what is certified is the motion between "
                        "them that the file describes (a spline through them), which a robot "
                        f"interpolating them otherwise need not make: sample at "
                        f"{model.period / MIN_SAMPLES_PER_PERIOD:.3g} s or finer")


def certify(traj: Trajectory, model: LiquidModel, alpha_lim: float | None = None,
            positions: np.ndarray | None = None, rotations: np.ndarray | None = None,
            points_per_period: int = 50, after_periods: float = 3.0) -> Certificate:
    """Certify the maximum sloshing angle of a trajectory under the linear and nonlinear models.

    Args:
        traj: the trajectory (container positions in ``traj.position`` unless ``positions``).
        model: the liquid.
        alpha_lim: the limit, rad, or None.
        positions: container positions (N, 3) if not in ``traj`` (e.g. from forward kinematics).
        rotations: container orientations (N, 3, 3) (the container frame in the base frame), if
            known: a container that tilts or turns is certified by ``alpha_rel``.
        points_per_period: evaluation density, points per natural period (>= 8).
        after_periods: rest simulated after the motion and after the last sample, in natural
            periods, before the closed-form after-rest bounds take over.
    """
    if points_per_period < 8:
        raise ModelError("points_per_period must be >= 8")
    if alpha_lim is not None and not alpha_lim > 0:
        raise ModelError(f"alpha_lim must be > 0, got {alpha_lim}")
    pos = traj.position if positions is None else np.asarray(positions, dtype=float)
    if pos is None or pos.shape != (traj.n, 3):
        raise ModelError("certify needs container positions (N, 3)")
    motion = pivot_motion(traj, pos)
    ends_at_rest, warnings = _rest_at_end(traj, motion)
    starts_at_rest = _rest_at_start(traj, motion, warnings)
    _sampling_warning(traj.t, pos, model, warnings)
    orient = max_tilt = end_tilt = None
    if rotations is not None:
        orient = container_orientation(traj.t, rotations)
        max_tilt, end_tilt = orient.max_tilt, orient.end_tilt
        if orient.upright_and_still:
            orient = None  # the upright path, unchanged
    if orient is not None:
        motion, ends_at_rest = _turning_motion(motion, orient, ends_at_rest, warnings)
    t_last = float(traj.t[-1])
    motion_end = motion.motion_end if ends_at_rest else t_last
    t_stop = max(t_last, motion_end) + after_periods * model.period if ends_at_rest else t_last
    acc = rest_extended(motion, t_stop)
    h = model.period / points_per_period
    grid = evaluation_grid(acc.x, _grid_steps(acc.x, h, t_last))
    a_start, a_end = interval_inputs(acc, grid)
    after_from = motion_end if ends_at_rest else None
    tin = None if orient is None else TiltedInput(orient, grid)
    # -- linear model (horizontal acceleration only, as eq. 10)
    if tin is None:
        lin_parts = _linear(model, grid, a_start, a_end, after_from)
    else:
        lin_parts = linear_relative(model, grid, a_start, a_end, tin, after_from)
    lin = _finish("linear", grid, *lin_parts[:3], motion_end, *lin_parts[3:])
    # -- nonlinear model (full 3-D pivot acceleration; damping relative to the container)
    atol = nonlinear_atol(lin.alpha_max)
    if tin is None:
        y = simulate_nonlinear(model, acc, grid, atol=atol)
        alpha = sloshing_angle(y[:, :3])
        up_alpha, _ = _nonlinear_upper(model, y, a_start, a_end, grid)
    else:
        y = simulate_nonlinear(model, acc, grid, omega=tin.piece_omegas(acc.x), atol=atol)
        alpha = relative_angles(y, tin.rot)
        up_alpha, _ = nonlinear_relative_upper(model, y, a_start, a_end, grid, tin.rot, tin.omega)
    used = grid[1:] <= t_last + 1e-12  # after the last sample the free swing is simulated again
    nl_margin = float(np.max((up_alpha - np.maximum(alpha[:-1], alpha[1:]))[used], initial=0.0))
    after_nl = after_nl_margin = None
    if ends_at_rest:
        # simulated up to the last sample on the grid; from there the free swing is simulated
        # again with a step that also resolves a fast large swing (the grid's tail is for the curve)
        k_last = int(np.searchsorted(grid, t_last - 1e-12))
        rest_iv = (grid[:-1] >= motion_end - 1e-12) & (grid[1:] <= t_last + 1e-12)
        simulated = float(np.max(up_alpha[rest_iv], initial=0.0))
        after_nl, after_nl_margin = _nonlinear_free_bound(
            model, y[k_last], simulated, h, rot_end=None if orient is None else orient.rot[-1],
            atol=atol)
    nl = _finish("nonlinear", grid, alpha, up_alpha, nl_margin, motion_end, after_nl, after_nl_margin)
    return Certificate(linear=lin, nonlinear=nl, alpha_lim=alpha_lim, motion_start=motion.motion_start,
                       motion_end=motion_end, ends_at_rest=ends_at_rest, max_tilt=max_tilt,
                       warnings=tuple(warnings), end_tilt=end_tilt, relative=tin is not None,
                       starts_at_rest=starts_at_rest)
