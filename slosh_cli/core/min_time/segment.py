"""Minimum rest-to-rest time of one container move under the linear slosh model (a lower bound).

For ``N`` samples of ``dt`` the container acceleration is held constant on each sample
(zero-order hold, ``a_k`` on ``[k dt, (k+1) dt)``); position, velocity and the pendulum state
``s = (tau, tau')`` per horizontal axis are then *linear* in the accelerations (exact ZOH
discretisation, :func:`slosh_cli.core.liquid.discretise`). The constraints are

* rest at the start (``p_0 = p0``, ``v_0 = 0``, ``s_0 = 0``) and at arrival (``p_N = p1``,
  ``v_N = 0``, acceleration zero from then on);
* task limits, **per axis** by default (``|v_i| <= v_max_i``, ``|a_i| <= a_max_i``, the box of
  the paper's (4d)/(4e)); ``limit_mode="norm"`` uses ``|v| <= v_max``, ``|a| <= a_max`` instead.
  Velocity is linear between samples, so the sampled limits hold in continuous time;
* ``|tau_k| <= alpha_lim`` at every sample (a 3-D second-order cone on the tilt vector), and,
  with ``substeps = m > 1``, also at ``m - 1`` evenly spaced instants inside each sample;
* at arrival, the maximum of the free oscillation that follows, ``max_t |tau(t)|``, is at most
  ``alpha_lim``. With ``terminal="tight"`` (default) the damped free response is bounded at 64
  instants of its first damped period, where its maximum lies (``cone.damped_rows``): a
  condition every motion that keeps the limit meets (a lower bound must not ask more); the
  motion found may swing up to ``cone.damped_excess`` above the limit after arrival (0.2 % at
  xi = 0.008). The undamped bound (the largest singular value of the
  coefficient matrix) asks more as soon as xi > 0: with xi = 0.6 it gave 1.10 s where a motion
  of 1.09 s certifies. ``terminal="frobenius"`` is the paper's sum of squares
  ``||C||_F <= alpha_lim`` (more conservative: a bound for planners with the paper's cone only).
  A later segment's free initial swing is any state whose damped free response keeps the limit
  (the same instants).

That is a convex SOCP (clarabel). Feasibility is monotone in ``N`` (appending a zero-acceleration
sample after arrival keeps every constraint), so the smallest feasible ``N`` is found by
bisection, starting from the analytic minimum time without the slosh constraint (a lower bound
on ``N dt``). Joint limits and the vertical-acceleration coupling of the nonlinear model are
ignored, so ``N dt`` is a lower bound on the rest-to-rest time of any planner that respects the
same task limits and the sampled tilt limit (``slosh bound``, which adds the path's jerk limit,
``jerk=``, and for a segment after the first lets the initial swing be chosen, ``s0_free=``). The tilt between samples is not
constrained unless ``substeps > 1``; ``MinTimeResult.alpha_max_continuous`` reports it.

For a *reference* to track (``slosh plan --method optimal``, ``core.optimal_reference``) the
options add what a robot and the real liquid need, each keeping the problem convex: a jerk
limit, the free-oscillation bound after every sample (the reactive QP's cone), the vertical
acceleration in a second slosh model, pass-through points, and an initial oscillation.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, replace

import numpy as np

from slosh_cli.core.liquid.cone import MIN_TIME_KINDS, ConeKind, cone_kind
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.min_time.rollout import feasible, free_max, rollout
from slosh_cli.core.min_time.socp import Segment, SegmentSocp
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import InfeasibleError, ModelError

LIMIT_MODES = ("axis", "norm")
TERMINAL_MODES = MIN_TIME_KINDS
SAMPLE_BOUNDS = ("tilt", *MIN_TIME_KINDS)


def trapezoid_time(distance: float, v_max: float, a_max: float) -> float:
    """Analytic minimum rest-to-rest time over ``distance`` with |v| <= v_max, |a| <= a_max.

    Bang-bang (triangle) if the velocity limit is not reached, trapezoid otherwise.
    """
    d = abs(float(distance))
    if d == 0.0:
        return 0.0
    if not (v_max > 0 and a_max > 0):
        raise ModelError(f"limits must be > 0, got v_max={v_max}, a_max={a_max}")
    if d <= v_max**2 / a_max:
        return 2.0 * np.sqrt(d / a_max)
    return d / v_max + v_max / a_max


@dataclass(frozen=True)
class MinTimeResult:
    """The minimum-time container motion of one segment, sampled at ``dt``.

    Attributes:
        time: minimum rest-to-rest time ``n * dt``, s.
        n: number of samples (steps) of the motion.
        dt: sample time, s.
        t: sample times ``0 .. n dt``, (n+1,).
        position, velocity: container position and velocity at the samples, (n+1, 3).
        acceleration: ZOH acceleration, ``acceleration[k]`` held on ``[t_k, t_k+1)``;
            the last row (after arrival) is zero, (n+1, 3).
        tilt: predicted tilt vector ``tau`` (linear model) at the samples, (n+1, 2), rad.
        alpha: predicted sloshing angle ``|tau|`` at the samples, (n+1,), rad.
        tilt_rate: ``tau'`` at the samples, (n+1, 2), rad/s (``[tilt[-1], tilt_rate[-1]]`` is
            the slosh state at arrival, the ``s0`` of a following segment).
        alpha_free_max: the largest angle of the free (damped) oscillation after arrival, rad
            (:func:`slosh_cli.core.min_time.rollout.free_max`).
        alpha_max_continuous: max of ``|tau(t)|`` over the motion evaluated on a fine grid
            (20 points per sample) and after arrival (``alpha_free_max``), rad.
        lower_bound_time: the analytic minimum time without slosh constraint, s.
        solve_time: wall time of all SOCP solves, s.
        n_solves: number of SOCPs the search asked for (a speculative one it then did not need
            is not counted, :func:`search`).
    """

    time: float
    n: int
    dt: float
    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    tilt: np.ndarray
    alpha: np.ndarray
    tilt_rate: np.ndarray
    alpha_free_max: float
    alpha_max_continuous: float
    lower_bound_time: float
    solve_time: float
    n_solves: int

    def __post_init__(self) -> None:
        n1 = self.n + 1
        for name, shape in (("t", (n1,)), ("position", (n1, 3)), ("velocity", (n1, 3)),
                            ("acceleration", (n1, 3)), ("tilt", (n1, 2)), ("alpha", (n1,)),
                            ("tilt_rate", (n1, 2))):
            val = np.asarray(getattr(self, name), dtype=float)
            if val.shape != shape:
                raise ModelError(f"MinTimeResult.{name} has shape {val.shape}, expected {shape}")
            val.setflags(write=False)
            object.__setattr__(self, name, val)

    def to_trajectory(self) -> Trajectory:
        """The container motion as a :class:`Trajectory` (acceleration held, ``acc_hold='zoh'``)."""
        return Trajectory(t=self.t, position=self.position, velocity=self.velocity,
                          acceleration=self.acceleration, alpha=self.alpha, acc_hold="zoh")


@dataclass(frozen=True, eq=False)
class SegmentOptions:
    """How one segment is searched and what it must respect besides the task limits.

    Attributes:
        limit_mode: ``"axis"`` (box, default) or ``"norm"``.
        terminal: the arrival condition, a cone kind in the minimum-time spelling
            (:data:`slosh_cli.core.liquid.cone.MIN_TIME_KINDS`): ``"tight"`` (largest singular
            value, default) or ``"frobenius"`` (the paper's envelope).
        substeps: also constrain the tilt at ``substeps - 1`` instants inside each sample.
        max_time: give up (InfeasibleError) if no motion of at most this duration exists, s.
        via: optional pass-through points (K, 3), m, passed (not stopped at) in this order.
            Each is passed at a fixed fraction of the motion (``via_fractions``, default: its
            share of the polyline's length), so with via points the problem stays convex but
            the time is the minimum *for that timing*, not over all timings. The analytic
            start of the bisection (straight line) stays a lower bound.
        via_fractions: (K,) increasing numbers in (0, 1).
        s0: initial slosh state (2, 2) ``[[tau_x, tau_y], [tau_x', tau_y']]`` (default: rest),
            e.g. the residual oscillation of the previous segment. Feasibility stays monotone
            in N (a zero-acceleration sample appended after arrival keeps every constraint).
        min_samples: the motion lasts at least this many samples (e.g. for a slower yaw).
        jerk: optional per-axis jerk limit, m/s^3, on the steps of the held acceleration
            (``|a_k - a_(k-1)| <= jerk dt``, from and back to zero); makes the trajectory
            trackable by a robot (``slosh bound`` applies the path's unless ``--no-jerk``).
        sample_bound: what is bounded at every sample: ``"tilt"`` (``|tau_k| <= alpha_lim``, the
            bound's definition) or a cone kind (``"tight"``, ``"frobenius"`` or a
            :class:`slosh_cli.core.liquid.cone.ConeKind`): the free-oscillation bound after
            every sample, as the reactive QP's cone does; that makes a reference the
            controller's cone never has to clip, and implies the terminal condition.
        vertical: also constrain the model with the vertical acceleration, which the paper's
            linear model drops: ``tau'' + 2 xi w tau' + (w^2 + a_z / L) tau = a_xy / L`` (the
            effective gravity is ``g + a_z``, as in the nonlinear pendulum). Both models' tilt
            and free-oscillation bounds are then constrained (a second slosh state block). To
            stay convex the vertical motion is planned first for each N (the gentlest
            rest-to-rest profile within the limits, a small QP) and fixed; the horizontal SOCP
            has exact time-varying ZOH dynamics for it. Off for the bound (paper model, z free).
            The result's ``tilt``/``alpha`` are the paper model's (what the planner's QP uses).
            A level segment (heights within :data:`VERTICAL_MIN`) is planned without it.
        s0_free: the initial slosh state is a variable, any state whose free oscillation stays
            <= alpha_lim (the arrival condition of a previous segment): the best state a
            previous segment could leave, so the time is a lower bound for a segment that
            follows another without waiting (``slosh bound``); ``s0`` is then ignored and the
            result's ``tilt[0]``, ``tilt_rate[0]`` are the chosen state. Not with ``vertical``.
        n_hint: a guess of the smallest feasible N (e.g. the N of an earlier build of the same
            move with slightly different limits): the search brackets outwards from it by
            doubling steps instead of growing from the analytic minimum, which takes fewer SOCPs
            when the guess is close. The result is the same smallest feasible N either way
            where feasibility is monotone in N; with via points (passed at sample
            round(share N)) it is not exactly, and a search from elsewhere may end on another
            feasible N (checked like any other by the exact rollout).
        liquids: further liquids (a robust plan's or bound's grid of (omega_n, xi)) whose
            tilt and free-oscillation constraints must hold too, each with its own slosh state
            (paper model, no vertical acceleration); the time is then the minimum for all of
            them at once.
        liquids_s0: their initial slosh states (default: rest; with ``s0_free`` each is free
            within its own free-oscillation cone).
        workers: SOCPs solved at once by the search (:func:`search`): 1 is sequential; 2 (the
            default, for a two-core machine) also solves the probe the search would ask for
            next, so the same N is found in fewer rounds of solves.
    """

    limit_mode: str = "axis"
    terminal: str = "tight"
    substeps: int = 1
    max_time: float = 60.0
    via: np.ndarray | None = None
    via_fractions: np.ndarray | None = None
    s0: np.ndarray | None = None
    min_samples: int = 1
    jerk: float | np.ndarray | None = None
    sample_bound: str | ConeKind = "tilt"
    vertical: bool = False
    s0_free: bool = False
    n_hint: int | None = None
    liquids: tuple[LiquidModel, ...] = ()
    liquids_s0: tuple[np.ndarray, ...] | None = None
    workers: int = 2

    def __post_init__(self) -> None:
        if self.limit_mode not in LIMIT_MODES:
            raise ModelError(f"limit_mode must be one of {LIMIT_MODES}, got {self.limit_mode!r}")
        if not isinstance(self.sample_bound, ConeKind) and self.sample_bound not in SAMPLE_BOUNDS:
            raise ModelError(f"sample_bound must be one of {SAMPLE_BOUNDS}, "
                             f"got {self.sample_bound!r}")
        if self.terminal not in TERMINAL_MODES:
            raise ModelError(f"terminal must be one of {TERMINAL_MODES}, got {self.terminal!r}")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ModelError(f"substeps must be an integer >= 1, got {self.substeps}")
        if self.s0_free and self.vertical:
            raise ModelError("s0_free is not supported with vertical=True")


def _as3(value, name: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (3,)).copy()
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ModelError(f"{name} limits must be finite and > 0, got {value}")
    return arr


def _segment(p0, p1, model: LiquidModel, velocity, acceleration, alpha_lim: float, dt: float,
             opts: SegmentOptions) -> Segment:
    """The move validated and in arrays (ModelError naming what is wrong)."""
    p0 = np.asarray(p0, dtype=float).reshape(-1)
    p1 = np.asarray(p1, dtype=float).reshape(-1)
    if p0.shape != (3,) or p1.shape != (3,) or not (np.all(np.isfinite(p0)) and np.all(np.isfinite(p1))):
        raise ModelError("p0 and p1 must be 3 finite coordinates (m)")
    if not (np.isfinite(dt) and dt > 0):
        raise ModelError(f"dt must be > 0 s, got {dt}")
    if np.isnan(alpha_lim) or alpha_lim < 0:
        raise ModelError(f"alpha_lim must be >= 0 rad (inf for no limit), got {alpha_lim}")
    v_max, a_max = _as3(velocity, "velocity"), _as3(acceleration, "acceleration")
    j_max = None if opts.jerk is None else _as3(opts.jerk, "jerk")
    if j_max is not None:
        # |a_k+1 - a_k| <= 2 a_max already: a larger jerk limit cannot bind, but its huge
        # coefficient (1e12 m/s^3 x dt) ruins the solver's scaling. The same problem, clipped.
        j_max = np.minimum(j_max, 2.0 * np.asarray(a_max, dtype=float) / float(dt))
    if opts.limit_mode == "norm" and (np.ptp(v_max) > 0 or np.ptp(a_max) > 0):
        raise ModelError("limit_mode='norm' takes one scalar velocity and acceleration limit")
    via = np.zeros((0, 3)) if opts.via is None else np.asarray(opts.via, dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(via)):
        raise ModelError("via points must be finite (m)")
    fractions = opts.via_fractions
    if fractions is None:
        chord = np.linalg.norm(np.diff(np.vstack([p0, via, p1]), axis=0), axis=1)
        total = float(chord.sum())
        fractions = (np.cumsum(chord)[:-1] / total if total > 0
                     else np.linspace(0, 1, len(via) + 2)[1:-1])
    fractions = np.asarray(fractions, dtype=float).reshape(-1)
    if fractions.shape[0] != via.shape[0] or np.any(fractions <= 0) or \
            np.any(fractions >= 1) or np.any(np.diff(fractions) <= 0):
        raise ModelError("via_fractions must be one increasing number in (0, 1) per via point")
    s0 = np.zeros((2, 2)) if opts.s0 is None else np.asarray(opts.s0, dtype=float)
    if s0.shape != (2, 2) or not np.all(np.isfinite(s0)):
        raise ModelError("s0 must be a finite (2, 2) slosh state [[tau_x, tau_y], [tau_x', tau_y']]")
    sample = None if opts.sample_bound == "tilt" else cone_kind(opts.sample_bound, MIN_TIME_KINDS)
    liquids = tuple(opts.liquids)
    extra_s0 = (tuple(np.zeros((2, 2)) for _ in liquids) if opts.liquids_s0 is None
                else tuple(np.asarray(x, dtype=float) for x in opts.liquids_s0))
    if len(extra_s0) != len(liquids) or any(x.shape != (2, 2) or not np.all(np.isfinite(x))
                                            for x in extra_s0):
        raise ModelError("liquids_s0 must hold one finite (2, 2) slosh state per liquid")
    return Segment(p0=p0, p1=p1, model=model, v_max=v_max, a_max=a_max, j_max=j_max,
                   alpha_lim=float(alpha_lim), dt=float(dt), limit_mode=opts.limit_mode,
                   terminal=cone_kind(opts.terminal, MIN_TIME_KINDS), sample_bound=sample,
                   substeps=int(opts.substeps), via=via, via_fractions=fractions, s0=s0,
                   vertical=bool(opts.vertical) and _moves_vertically(p0, p1, via),
                   s0_free=bool(opts.s0_free),
                   liquids=liquids, liquids_s0=extra_s0)


VERTICAL_MIN = 1e-6
"""m: a segment whose start, via points and end differ in height by at most this is planned
as level (``vertical`` off: the paper model alone, z free between its ends). A path's start is
the forward kinematics of its ``start_deg``, which misses a waypoint's height by 3e-8 to 4e-8 m
on the benchmark paths; that used to plan a vertical motion of 4e-8 m (a QP per SOCP) and
constrain a second slosh model seeing its ~1e-6 m/s^2, identical to the first to a part in
1e7 -- a second state block, its cones, in every SOCP (SOCPs a third smaller without it). A
micrometre over a leg of 50 ms is a vertical acceleration of ~2e-3 m/s^2 (a quarter-thousandth
of g); the certificate (`slosh verify`) is computed on the final motion with its real vertical
acceleration either way."""


def _moves_vertically(p0: np.ndarray, p1: np.ndarray, via: np.ndarray) -> bool:
    """Whether the segment's heights (start, via points, end) differ by more than VERTICAL_MIN."""
    z = np.concatenate([[p0[2], p1[2]], via[:, 2]])
    return bool(np.ptp(z) > VERTICAL_MIN)


def min_time_segment(p0, p1, model: LiquidModel, velocity, acceleration, alpha_lim: float,
                     dt: float = 0.01, options: SegmentOptions | None = None,
                     **changes) -> MinTimeResult:
    """Minimum rest-to-rest time from ``p0`` to ``p1`` (see the module docstring).

    Args:
        p0, p1: container start and goal positions, (3,), m.
        model: the liquid's linear model.
        velocity, acceleration: task limits, m/s and m/s^2: a scalar or one per axis
            (``limit_mode="axis"``), a scalar bound on the norm (``"norm"``).
        alpha_lim: sloshing-angle limit, rad (``inf``: no slosh constraint).
        dt: sample time, s.
        options: the search's options (default :class:`SegmentOptions`).
        changes: fields of ``options`` to change for this call, e.g. ``terminal="frobenius"``.

    Raises:
        ModelError: invalid parameters. InfeasibleError: no feasible motion within max_time.
    """
    opts = options if options is not None else SegmentOptions()
    if changes:
        opts = replace(opts, **changes)
    seg = _segment(p0, p1, model, velocity, acceleration, alpha_lim, dt, opts)
    delta = seg.p1 - seg.p0
    v_max, a_max = seg.v_max, seg.a_max
    if seg.limit_mode == "axis":
        t_lo = max(trapezoid_time(delta[i], v_max[i], a_max[i]) for i in range(3))
    else:
        t_lo = trapezoid_time(float(np.linalg.norm(delta)), v_max[0], a_max[0])
    n_lo = max(1 + len(seg.via), int(opts.min_samples), int(np.ceil(t_lo / seg.dt - 1e-9)))
    n_cap = int(np.floor(opts.max_time / seg.dt + 1e-9))
    if n_lo > n_cap:
        raise InfeasibleError(f"the move needs at least {t_lo:.3f} s with the task limits alone, "
                              f"more than max_time = {opts.max_time} s")
    socp = SegmentSocp(seg)
    t_start = _time.perf_counter()

    def solution(n: int):
        sol = socp.solve(n)
        return sol if sol is not None and feasible(seg, sol[0], sol[1], n, sol[2]) else None

    lo, hi, cache = search(solution, n_lo, n_cap, opts.n_hint, opts.workers)
    if hi is None:
        raise InfeasibleError(
            f"no rest-to-rest motion of at most {opts.max_time} s from "
            f"{np.round(seg.p0, 4).tolist()} to {np.round(seg.p1, 4).tolist()} keeps "
            f"alpha <= {np.degrees(seg.alpha_lim):.3g} deg with these limits")
    acc, s0, _ = cache[hi]
    solve_time = _time.perf_counter() - t_start
    pos, vel, tilt, rate, s, amax_c = rollout(model, seg.p0, acc, seg.dt, s0=s0)
    free = free_max(model, s)
    alpha = np.linalg.norm(tilt, axis=1)
    acc_full = np.vstack([acc, np.zeros((1, 3))])
    return MinTimeResult(time=hi * seg.dt, n=hi, dt=seg.dt, t=np.arange(hi + 1) * seg.dt,
                         position=pos, velocity=vel, acceleration=acc_full, tilt=tilt,
                         alpha=alpha, tilt_rate=rate, alpha_free_max=free,
                         alpha_max_continuous=max(amax_c, float(alpha.max()), free),
                         lower_bound_time=t_lo, solve_time=solve_time, n_solves=len(cache))


def _bisect(solution, lo: int, hi: int) -> tuple[int, int]:
    """Narrow (infeasible ``lo``, feasible ``hi``) to neighbours."""
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if solution(mid) is None:
            lo = mid
        else:
            hi = mid
    return lo, hi


def _sequential(solution, n_lo: int, n_cap: int, hint: int | None) -> tuple[int, int | None]:
    """The search: :func:`_bracket`, then bisection (``hi`` None: nothing up to ``n_cap``)."""
    lo, hi = _bracket(solution, n_lo, n_cap, hint)
    return (lo, None) if hi is None else _bisect(solution, lo, hi)


class _Unknown(Exception):
    """The search replayed on known answers needs the answer for ``n``."""

    def __init__(self, n: int) -> None:
        super().__init__(n)
        self.n = n


def _next_probe(known: dict, n_lo: int, n_cap: int, hint: int | None) -> int | None:
    """The N the sequential search asks for next, given the answers ``known`` (None: done)."""
    def ask(n: int):
        if n not in known:
            raise _Unknown(n)
        return known[n]

    try:
        _sequential(ask, n_lo, n_cap, hint)
    except _Unknown as need:
        return need.n
    return None


def search(solution, n_lo: int, n_cap: int, hint: int | None,
           workers: int = 2) -> tuple[int, int | None, dict]:
    """The smallest feasible N of :func:`_sequential` (lo, hi, and the solutions by N that the
    search asked for), with ``workers - 1`` SOCPs solved speculatively beside each one it asks
    for: the probe it would ask for next if this one got the same answer again (the first:
    feasible with a hint, infeasible without; the other answer's if that would end the search).
    While it brackets the search steps through runs of the same answer, so the guess is mostly
    right; while it bisects it is right about half the time, and bisecting up from the analytic
    minimum it meets runs of "infeasible" too (the arc at 5 deg: 11 rounds instead of 15, the
    other benchmark rows 1-4 fewer, bench/bench_plan_time.py). clarabel releases the GIL while
    it solves, so on two cores a right guess saves a round; the answers are the same function of
    N either way, so the result is the sequential search's exactly (a wrong guess costs CPU time
    only). An error in a speculative solve is raised only if the search then asks for that N."""
    done: dict[int, object] = {}

    def answer(n: int):
        got = done[n]
        if isinstance(got, BaseException):
            raise got
        return got

    if workers < 2:
        def probe(n: int):
            if n not in done:
                done[n] = solution(n)
            return done[n]
        lo, hi = _sequential(probe, n_lo, n_cap, hint)
        return lo, hi, done
    from concurrent.futures import ThreadPoolExecutor

    def caught(n: int):
        try:
            return solution(n)
        except Exception as exc:  # kept until (unless) the search asks for this N
            return exc

    asked: set[int] = set()
    last_ok = hint is not None  # first guess: an earlier length fits, the analytic minimum not
    with ThreadPoolExecutor(max_workers=workers - 1) as pool:
        while (n := _next_probe({k: done[k] for k in asked}, n_lo, n_cap, hint)) is not None:
            if n not in done:
                known = {k: done[k] for k in asked}
                # guess the answer the search got last (it steps through runs of the same
                # answer while bracketing); the other one if that guess would end the search
                order = ("feasible", None) if last_ok else (None, "feasible")
                guesses = [_next_probe({**known, n: v}, n_lo, n_cap, hint) for v in order]
                spec = [g for g in guesses if g is not None and g not in done][:workers - 1]
                futures = {g: pool.submit(caught, g) for g in spec}
                done[n] = solution(n)
                for g, fut in futures.items():
                    done[g] = fut.result()
            asked.add(n)
            last_ok = answer(n) is not None
    lo, hi = _sequential(answer, n_lo, n_cap, hint)
    return lo, hi, {k: done[k] for k in asked}


DOWN_STEPS = 5
"""Feasible steps below a hint (1, 2, 4, 8, 16 samples) before the search bisects from the
bottom. The arc at 5 deg, whose coarse hint is 15 samples long (448 for 433), needs 4; with 3
the rest was 9 bisection steps up from the analytic minimum (23 % more samples solved on the
critical path; every other benchmark row searches the same either way)."""


def _bracket(solution, n_lo: int, n_cap: int, hint: int | None) -> tuple[int, int | None]:
    """(lo, hi): ``lo`` known infeasible (or below ``n_lo``), ``hi`` feasible (None: nothing up
    to ``n_cap`` is). Without a hint: grow from ``n_lo`` by 1.5x; with one: step outwards from it
    by 1, 2, 4, ... samples (down while feasible, up while not). Downwards at most
    :data:`DOWN_STEPS` steps: a hint still feasible 31 samples below is far too long (a coarse
    fit of lift_move_lower's lowering at 5 deg once gave 276 samples for a leg of 105), and the
    rest is bisected from ``n_lo`` up, on SOCPs shorter than the hint's instead of longer ones."""
    if hint is None or not n_lo <= hint <= n_cap:
        lo, hi = n_lo - 1, n_lo
        while solution(hi) is None:
            lo = hi
            if hi >= n_cap:
                return lo, None
            hi = min(n_cap, max(hi + 1, int(np.ceil(hi * 1.5))))
        return lo, hi
    step = 1
    if solution(hint) is not None:
        hi = hint
        while True:
            if step >= 2 ** DOWN_STEPS:
                return n_lo - 1, hi
            probe = max(n_lo - 1, hi - step)
            if probe < n_lo or solution(probe) is None:
                return probe, hi
            hi, step = probe, 2 * step
    lo = hint
    while lo < n_cap:
        probe = min(n_cap, lo + step)
        if solution(probe) is not None:
            return lo, probe
        lo, step = probe, 2 * step
    return lo, None
