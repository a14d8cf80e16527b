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
  ``alpha_lim``. With ``terminal="tight"`` (default) this is the largest singular value of the
  2x2 coefficient matrix ``C = [[a, b], [c, d]]`` (axes x cos/sin),
  ``||(a+d, c-b)||/2 + ||(a-d, b+c)||/2`` -- two cones; exact for xi = 0, and an upper bound
  for xi > 0 (the decay only helps). ``terminal="frobenius"`` is the paper's sum of squares
  ``||C||_F <= alpha_lim`` (more conservative).

That is a convex SOCP (clarabel). Feasibility is monotone in ``N`` (appending a zero-acceleration
sample after arrival keeps every constraint), so the smallest feasible ``N`` is found by
bisection, starting from the analytic minimum time without the slosh constraint (a lower bound
on ``N dt``). Joint limits, jerk and the vertical-acceleration coupling of the nonlinear model are
ignored, so ``N dt`` is a lower bound on the rest-to-rest time of any planner that respects the
same task limits and the sampled tilt limit (``slosh bound``). The tilt between samples is not
constrained unless ``substeps > 1``; ``MinTimeResult.alpha_max_continuous`` reports it.

For a *reference* to track (``slosh plan --method optimal``, ``core.optimal_reference``) the
options add what a robot and the real liquid need, each keeping the problem convex: a jerk
limit, the free-oscillation bound after every sample (the reactive QP's cone), the vertical
acceleration in a second slosh model, pass-through points, and an initial oscillation.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from slosh_cli.core.liquid import LiquidModel, discretise
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import InfeasibleError, ModelError

LIMIT_MODES = ("axis", "norm")
TERMINAL_MODES = ("tight", "frobenius")
SAMPLE_BOUNDS = ("tilt", "tight", "frobenius")
_FEAS_TOL = 1e-6  # relative tolerance of the own feasibility check of a solver answer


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
        alpha_free_max: largest singular value of the free-oscillation coefficients at arrival
            (bound on the angle for all later times), rad.
        alpha_max_continuous: max of ``|tau(t)|`` over the motion evaluated on a fine grid
            (20 points per sample) and after arrival (``alpha_free_max``), rad.
        lower_bound_time: the analytic minimum time without slosh constraint, s.
        solve_time: wall time of all SOCP solves, s.
        n_solves: number of SOCPs solved by the bisection.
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


def _as3(value, name: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (3,)).copy()
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ModelError(f"{name} limits must be finite and > 0, got {value}")
    return arr


def vertical_model(model: LiquidModel, a_z: float) -> LiquidModel:
    """The linear model with the vertical acceleration kept (sloshing-physics notes):
    ``tau'' + 2 xi w tau' + (w^2 + a_z / L) tau = a_xy / L``, i.e. the same damping
    coefficient and input gain with the stiffness of the effective gravity ``g + a_z``."""
    if a_z == 0.0:
        return model
    g_eff = model.g + a_z
    if not g_eff > 0:
        raise ModelError(f"a vertical acceleration of {a_z} m/s^2 cancels gravity")
    w_eff = np.sqrt(g_eff / model.length)
    return LiquidModel(float(w_eff), model.xi * model.omega_n / float(w_eff), float(g_eff))


class _Discs:
    """Exact discretisations per vertical acceleration value (cached)."""

    def __init__(self, model: LiquidModel, dt: float, substeps: int) -> None:
        self.model, self.dt, self.substeps = model, dt, substeps
        self._cache: dict[float, tuple] = {}

    def __call__(self, a_z: float = 0.0):
        key = round(float(a_z), 12)
        if key not in self._cache:
            m = vertical_model(self.model, key)
            d = discretise(m, self.dt)
            sub = [discretise(m, self.dt * j / self.substeps) for j in range(1, self.substeps)]
            self._cache[key] = (d, sub)
        return self._cache[key]


def _z_profile(z0: float, z1: float, n: int, dt: float, v_max: float, a_max: float,
               j_max: float | None) -> np.ndarray | None:
    """The gentlest rest-to-rest vertical motion in n samples (least sum of squared ZOH
    accelerations) within the limits, or None if there is none (a small clarabel QP)."""
    import clarabel

    if z1 == z0:
        return np.zeros(n)
    # variables a_0..a_(n-1); v_k = dt sum_(j<k) a_j; z_n - z0 = dt^2 sum_j (n - j - 1/2) a_j
    low = sp.tril(np.ones((n, n)), k=-1, format="csc")[1:] * dt   # v_1..v_(n-1)
    rows = [sp.csc_matrix(np.ones((1, n)) * dt),
            sp.csc_matrix(((n - np.arange(n) - 0.5) * dt * dt)[None, :])]
    b = [0.0, z1 - z0]
    cones = [clarabel.ZeroConeT(2)]
    eye = sp.eye(n, format="csc")
    ineq = [eye, -eye, low, -low]
    bi = [np.full(n, a_max)] * 2 + [np.full(n - 1, v_max)] * 2
    if j_max is not None:
        dmat = sp.diags([np.ones(n + 1), -np.ones(n + 1)], [0, -1], shape=(n + 1, n), format="csc")
        ineq += [dmat, -dmat]
        bi += [np.full(n + 1, j_max * dt)] * 2
    amat = sp.vstack(rows + ineq, format="csc")
    bvec = np.concatenate([b] + bi)
    cones.append(clarabel.NonnegativeConeT(amat.shape[0] - 2))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.max_threads = 1
    sol = clarabel.DefaultSolver(sp.eye(n, format="csc") / a_max**2, np.zeros(n), amat, bvec,
                                 cones, settings).solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return None
    return np.asarray(sol.x)


class _Problem:
    """The SOCP for a fixed number of samples; ``solve(n)`` returns the solution or None."""

    def __init__(self, p0, p1, model, v_max, a_max, alpha_lim, dt, limit_mode, terminal, substeps,
                 via=None, via_fractions=None, s0=None, j_max=None, sample_bound="tilt",
                 vertical=False):
        self.p0, self.p1, self.model = p0, p1, model
        self.vertical = vertical
        self.discs = _Discs(model, dt, substeps)
        self.sample_bound = sample_bound
        self.j_max = j_max
        self.s0 = np.zeros((2, 2)) if s0 is None else s0
        self.via = np.zeros((0, 3)) if via is None else via
        self.via_fractions = np.zeros(0) if via_fractions is None else via_fractions
        self.v_max, self.a_max = v_max, a_max
        self.alpha_lim, self.dt = alpha_lim, dt
        self.limit_mode, self.terminal, self.substeps = limit_mode, terminal, substeps
        self.slosh = np.isfinite(alpha_lim)
        d = discretise(model, dt)
        self.phi, self.gam = d.phi, d.gamma0
        self.sub = [discretise(model, dt * j / substeps) for j in range(1, substeps)]

    def via_indices(self, n: int) -> list[int]:
        """Sample index at which each via point is passed: round(fraction * n), in [1, n-1]."""
        return [int(min(max(round(f * n), 1), max(n - 1, 1))) for f in self.via_fractions]

    def solve(self, n: int):
        import clarabel

        dt, slosh = self.dt, self.slosh
        az = np.zeros(n)
        if self.vertical and slosh:
            az = _z_profile(self.p0[2], self.p1[2], n, dt, self.v_max[2], self.a_max[2],
                            None if self.j_max is None else self.j_max[2])
            if az is None:
                return None
        ia = 0                      # a_k, k < n: ia + 3k + i
        iv = ia + 3 * n             # v_k, k <= n
        ip = iv + 3 * (n + 1)       # p_k
        is_ = ip + 3 * (n + 1)      # s_k: tau_x, tau_x', tau_y, tau_y' (the paper's model)
        # with ``vertical`` a second slosh state block: the model with the vertical acceleration
        blocks = ([is_] + ([is_ + 4 * (n + 1)] if self.vertical else [])) if slosh else []
        it = is_ + 4 * (n + 1) * len(blocks)  # auxiliaries t1, t2 of the tight cones
        n_aux = 0
        if slosh:
            n_aux = (2 if self.terminal == "tight" else 0) if self.sample_bound == "tilt" else \
                (2 * n if self.sample_bound == "tight" else 0)
        nvar = it + n_aux * len(blocks)

        rows, cols, vals, b = [], [], [], []
        r = [0]

        def row(entries, rhs):
            for c, v in entries:
                rows.append(r[0]); cols.append(c); vals.append(v)
            b.append(rhs)
            r[0] += 1

        cones = []
        # --- equalities: boundary conditions and dynamics
        n_eq0 = r[0]
        for i in range(3):
            row([(iv + i, 1.0)], 0.0)
            row([(ip + i, 1.0)], self.p0[i])
            row([(iv + 3 * n + i, 1.0)], 0.0)
            row([(ip + 3 * n + i, 1.0)], self.p1[i])
        for k, w in zip(self.via_indices(n), self.via):
            for i in range(3):
                row([(ip + 3 * k + i, 1.0)], w[i])
        for base in blocks:
            for ax in range(2):
                for m in range(2):
                    row([(base + 2 * ax + m, 1.0)], self.s0[m, ax])
        if self.vertical and slosh:  # the vertical motion is fixed (planned first)
            for k in range(n):
                row([(ia + 3 * k + 2, 1.0)], az[k])
        for k in range(n):
            for i in range(3):
                a = ia + 3 * k + i
                row([(iv + 3 * (k + 1) + i, 1.0), (iv + 3 * k + i, -1.0), (a, -dt)], 0.0)
                row([(ip + 3 * (k + 1) + i, 1.0), (ip + 3 * k + i, -1.0), (iv + 3 * k + i, -dt),
                     (a, -0.5 * dt * dt)], 0.0)
            for bi, base in enumerate(blocks):
                d_k = self.discs(az[k] if bi else 0.0)[0]
                phi, gam = d_k.phi, d_k.gamma0
                for ax in range(2):
                    s0, s1, a = base + 4 * k + 2 * ax, base + 4 * (k + 1) + 2 * ax, ia + 3 * k + ax
                    for m in range(2):
                        row([(s1 + m, 1.0), (s0, -phi[m, 0]), (s0 + 1, -phi[m, 1]),
                             (a, -gam[m])], 0.0)
        cones.append(clarabel.ZeroConeT(r[0] - n_eq0))

        # --- limits
        n0 = r[0]
        if self.limit_mode == "axis":
            for k in range(n):
                for i in range(3):
                    row([(ia + 3 * k + i, 1.0)], self.a_max[i])
                    row([(ia + 3 * k + i, -1.0)], self.a_max[i])
            for k in range(1, n):
                for i in range(3):
                    row([(iv + 3 * k + i, 1.0)], self.v_max[i])
                    row([(iv + 3 * k + i, -1.0)], self.v_max[i])
        if self.j_max is not None:  # |a_k - a_(k-1)| <= j dt, zero before and after
            for k in range(n + 1):
                for i in range(3):
                    ent = ([(ia + 3 * k + i, 1.0)] if k < n else []) + \
                          ([(ia + 3 * (k - 1) + i, -1.0)] if k > 0 else [])
                    jl = self.j_max[i] * dt
                    row(ent, jl)
                    row([(c, -v) for c, v in ent], jl)
        if r[0] > n0:
            cones.append(clarabel.NonnegativeConeT(r[0] - n0))
        if self.limit_mode == "norm":
            for base, lim, ks in ((ia, self.a_max[0], range(n)), (iv, self.v_max[0], range(1, n))):
                for k in ks:
                    row([], lim)
                    for i in range(3):
                        row([(base + 3 * k + i, -1.0)], 0.0)
                    cones.append(clarabel.SecondOrderConeT(4))
        for bi, is_ in enumerate(blocks):
            lim = self.alpha_lim
            it_b = it + bi * n_aux
            for k in range(1, n + 1):  # the initial state is given, not constrained
                row([], lim)
                row([(is_ + 4 * k, -1.0)], 0.0)
                row([(is_ + 4 * k + 2, -1.0)], 0.0)
                cones.append(clarabel.SecondOrderConeT(3))
            for k in range(n):  # inside the samples
                for d in (self.discs(az[k] if bi else 0.0)[1]):
                    row([], lim)
                    for ax in range(2):
                        s0 = is_ + 4 * k + 2 * ax
                        row([(s0, -d.phi[0, 0]), (s0 + 1, -d.phi[0, 1]),
                             (ia + 3 * k + ax, -d.gamma0[0])], 0.0)
                    cones.append(clarabel.SecondOrderConeT(3))
            # free-oscillation coefficients after sample k, linear in s_k
            w, z, wd = self.model.omega_n, self.model.xi, self.model.omega_d

            def lin(*terms):
                out: dict[int, float] = {}
                for sign, dct in terms:
                    for c, v in dct.items():
                        out[c] = out.get(c, 0.0) + sign * v
                return [(c, -v) for c, v in out.items()]

            def free_cone(k: int, kind: str, tvar: int) -> None:
                sk = is_ + 4 * k
                ca = {sk: 1.0}                                    # a = tau_x
                cb = {sk + 1: 1.0 / wd, sk: z * w / wd}           # b = (tau_x' + xi w tau_x)/wd
                cc = {sk + 2: 1.0}                                # c = tau_y
                cd = {sk + 3: 1.0 / wd, sk + 2: z * w / wd}       # d
                if kind == "tight":
                    row([(tvar, 1.0), (tvar + 1, 1.0)], lim)
                    cones.append(clarabel.NonnegativeConeT(1))
                    for tv, e1, e2 in ((tvar, lin((1, ca), (1, cd)), lin((1, cc), (-1, cb))),
                                       (tvar + 1, lin((1, ca), (-1, cd)), lin((1, cb), (1, cc)))):
                        row([(tv, -2.0)], 0.0)
                        row(e1, 0.0)
                        row(e2, 0.0)
                        cones.append(clarabel.SecondOrderConeT(3))
                else:
                    row([], lim)
                    for dct in (ca, cb, cc, cd):
                        row(lin((1, dct)), 0.0)
                    cones.append(clarabel.SecondOrderConeT(5))

            if self.sample_bound == "tilt":
                free_cone(n, self.terminal, it_b)
            else:  # the free-oscillation bound after every sample (implies the terminal one)
                for k in range(1, n + 1):
                    free_cone(k, self.sample_bound, it_b + 2 * (k - 1))

        amat = sp.csc_matrix((vals, (rows, cols)), shape=(r[0], nvar))
        # objective: smoothness (sum of squared acceleration steps, zero before and after)
        diff = sp.diags([np.ones(n + 1), -np.ones(n + 1)], [0, -1], shape=(n + 1, n))
        pa = (diff.T @ diff) / (n * float(np.max(self.a_max)) ** 2)
        pmat = sp.block_diag([sp.kron(pa, sp.eye(3)), sp.csc_matrix((nvar - 3 * n, nvar - 3 * n))])
        pmat = sp.triu(pmat, format="csc")
        b = np.asarray(b)
        x = None
        # a numerical failure is not an infeasibility certificate: retry with more static
        # regularisation of the KKT system (long problems with via points need it)
        for reg in (1e-8, 1e-7, 1e-6):
            settings = clarabel.DefaultSettings()
            settings.verbose = False
            settings.max_iter = 200
            settings.max_threads = 1  # the machine is shared; the problem is small
            settings.static_regularization_constant = reg
            try:
                sol = clarabel.DefaultSolver(pmat, np.zeros(nvar), amat, b, cones, settings).solve()
            except Exception as exc:  # clarabel raises on malformed data
                raise InfeasibleError(f"clarabel failed on the minimum-time SOCP: {exc}") from exc
            status = str(sol.status)
            if status in ("Solved", "AlmostSolved"):
                x = np.asarray(sol.x)
                break
            if status in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
                break
        if x is None:
            return None
        return x[ia:ia + 3 * n].reshape(n, 3)


def _rollout(model, p0, acc, dt, substeps=20, s0=None, vertical=False):
    """Exact ZOH rollout of position, velocity and tilt; also the fine-grid max of |tau|
    (``vertical``: with the vertical acceleration in the slosh model)."""
    n = acc.shape[0]
    vel = np.zeros((n + 1, 3))
    pos = np.zeros((n + 1, 3))
    pos[0] = p0
    vel[1:] = np.cumsum(acc * dt, axis=0)
    for k in range(n):
        pos[k + 1] = pos[k] + vel[k] * dt + 0.5 * acc[k] * dt * dt
    discs = _Discs(model, dt, substeps)
    s = np.zeros((2, 2)) if s0 is None else np.array(s0, dtype=float)  # [tau; tau'] x axes
    tilt = np.zeros((n + 1, 2))
    rate = np.zeros((n + 1, 2))
    tilt[0], rate[0] = s[0], s[1]
    amax_c = 0.0
    for k in range(n):
        a = acc[k, :2]
        d, fine = discs(acc[k, 2] if vertical else 0.0)
        for f in fine:
            amax_c = max(amax_c, float(np.linalg.norm(f.phi[0] @ s + f.gamma0[0] * a)))
        s = d.phi @ s + np.outer(d.gamma0, a)
        tilt[k + 1], rate[k + 1] = s[0], s[1]
    return pos, vel, tilt, rate, s, amax_c


def _free_max(model, s) -> float:
    c = np.stack([s[0], (s[1] + model.xi * model.omega_n * s[0]) / model.omega_d], axis=-1)
    return float(np.linalg.svd(c, compute_uv=False)[0])


def min_time_segment(p0, p1, model: LiquidModel, velocity, acceleration, alpha_lim: float,
                     dt: float = 0.01, *, limit_mode: str = "axis", terminal: str = "tight",
                     substeps: int = 1, max_time: float = 60.0, via=None,
                     via_fractions=None, s0=None, min_samples: int = 1,
                     jerk=None, sample_bound: str = "tilt",
                     vertical: bool = False) -> MinTimeResult:
    """Minimum rest-to-rest time from ``p0`` to ``p1`` (see the module docstring).

    Args:
        p0, p1: container start and goal positions, (3,), m.
        model: the liquid's linear model.
        velocity, acceleration: task limits, m/s and m/s^2: a scalar or one per axis
            (``limit_mode="axis"``), a scalar bound on the norm (``"norm"``).
        alpha_lim: sloshing-angle limit, rad (``inf``: no slosh constraint).
        dt: sample time, s.
        limit_mode: ``"axis"`` (box, default) or ``"norm"``.
        terminal: ``"tight"`` (largest singular value, default) or ``"frobenius"`` (paper).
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
            trackable by a robot. The bound (``slosh bound``) leaves it out.
        sample_bound: what is bounded at every sample: ``"tilt"`` (``|tau_k| <= alpha_lim``, the
            bound's definition) or the free-oscillation bound after every sample, as the
            reactive QP's cone does (``"tight"``: sigma_max, ``"frobenius"``: the paper's
            envelope); the latter makes a reference the controller's cone never has to clip,
            and implies the terminal condition.
        vertical: also constrain the model with the vertical acceleration, which the paper's
            linear model drops: ``tau'' + 2 xi w tau' + (w^2 + a_z / L) tau = a_xy / L`` (the
            effective gravity is ``g + a_z``, as in the nonlinear pendulum). Both models' tilt
            and free-oscillation bounds are then constrained (a second slosh state block). To
            stay convex the vertical motion is planned first for each N (the gentlest
            rest-to-rest profile within the limits, a small QP) and fixed; the horizontal SOCP
            has exact time-varying ZOH dynamics for it. Off for the bound (paper model, z free).
            The result's ``tilt``/``alpha`` are the paper model's (what the planner's QP uses).

    Raises:
        ModelError: invalid parameters. InfeasibleError: no feasible motion within max_time.
    """
    p0 = np.asarray(p0, dtype=float).reshape(-1)
    p1 = np.asarray(p1, dtype=float).reshape(-1)
    if p0.shape != (3,) or p1.shape != (3,) or not (np.all(np.isfinite(p0)) and np.all(np.isfinite(p1))):
        raise ModelError("p0 and p1 must be 3 finite coordinates (m)")
    if limit_mode not in LIMIT_MODES:
        raise ModelError(f"limit_mode must be one of {LIMIT_MODES}, got {limit_mode!r}")
    if sample_bound not in SAMPLE_BOUNDS:
        raise ModelError(f"sample_bound must be one of {SAMPLE_BOUNDS}, got {sample_bound!r}")
    if terminal not in TERMINAL_MODES:
        raise ModelError(f"terminal must be one of {TERMINAL_MODES}, got {terminal!r}")
    if not (np.isfinite(dt) and dt > 0):
        raise ModelError(f"dt must be > 0 s, got {dt}")
    if np.isnan(alpha_lim) or alpha_lim < 0:
        raise ModelError(f"alpha_lim must be >= 0 rad (inf for no limit), got {alpha_lim}")
    if int(substeps) != substeps or substeps < 1:
        raise ModelError(f"substeps must be an integer >= 1, got {substeps}")
    v_max, a_max = _as3(velocity, "velocity"), _as3(acceleration, "acceleration")
    j_max = None if jerk is None else _as3(jerk, "jerk")
    if limit_mode == "norm" and (np.ptp(v_max) > 0 or np.ptp(a_max) > 0):
        raise ModelError("limit_mode='norm' takes one scalar velocity and acceleration limit")
    alpha_lim = float(alpha_lim)
    via = np.zeros((0, 3)) if via is None else np.asarray(via, dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(via)):
        raise ModelError("via points must be finite (m)")
    if via_fractions is None:
        chord = np.linalg.norm(np.diff(np.vstack([p0, via, p1]), axis=0), axis=1)
        total = float(chord.sum())
        via_fractions = (np.cumsum(chord)[:-1] / total if total > 0
                         else np.linspace(0, 1, len(via) + 2)[1:-1])
    via_fractions = np.asarray(via_fractions, dtype=float).reshape(-1)
    if via_fractions.shape[0] != via.shape[0] or np.any(via_fractions <= 0) or \
            np.any(via_fractions >= 1) or np.any(np.diff(via_fractions) <= 0):
        raise ModelError("via_fractions must be one increasing number in (0, 1) per via point")

    s0 = np.zeros((2, 2)) if s0 is None else np.asarray(s0, dtype=float)
    if s0.shape != (2, 2) or not np.all(np.isfinite(s0)):
        raise ModelError("s0 must be a finite (2, 2) slosh state [[tau_x, tau_y], [tau_x', tau_y']]")

    delta = p1 - p0
    if limit_mode == "axis":
        t_lo = max(trapezoid_time(delta[i], v_max[i], a_max[i]) for i in range(3))
    else:
        t_lo = trapezoid_time(float(np.linalg.norm(delta)), v_max[0], a_max[0])
    n_lo = max(1 + len(via), int(min_samples), int(np.ceil(t_lo / dt - 1e-9)))
    n_cap = int(np.floor(max_time / dt + 1e-9))
    if n_lo > n_cap:
        raise InfeasibleError(f"the move needs at least {t_lo:.3f} s with the task limits alone, "
                              f"more than max_time = {max_time} s")
    prob = _Problem(p0, p1, model, v_max, a_max, alpha_lim, float(dt), limit_mode, terminal,
                    int(substeps), via, via_fractions, s0, j_max, sample_bound, vertical)
    t_start = _time.perf_counter()
    n_solves = 0
    cache: dict[int, np.ndarray | None] = {}

    def feasible(n: int):
        nonlocal n_solves
        if n not in cache:
            n_solves += 1
            acc = prob.solve(n)
            cache[n] = acc if acc is not None and _check(acc, n) else None
        return cache[n]

    def _check(acc, n) -> bool:
        pos, vel, tilt, rate, s, _ = _rollout(model, p0, acc, dt, substeps=1, s0=s0)
        tol = _FEAS_TOL
        scale = max(1.0, float(np.max(np.abs(delta))))
        if np.any(np.abs(acc) > a_max * (1 + tol)) if limit_mode == "axis" else \
                np.any(np.linalg.norm(acc, axis=1) > a_max[0] * (1 + tol)):
            return False
        if j_max is not None:
            steps = np.diff(np.vstack([np.zeros(3), acc, np.zeros(3)]), axis=0)
            if np.any(np.abs(steps) > j_max * dt * (1 + tol) + tol * a_max):
                return False
        vnorm = np.abs(vel) / v_max if limit_mode == "axis" else np.linalg.norm(vel, axis=1)[:, None] / v_max[0]
        if np.any(vnorm > 1 + tol):
            return False
        for k, w in zip(prob.via_indices(n), via):
            if np.max(np.abs(pos[k] - w)) > tol * scale:
                return False
        if np.max(np.abs(pos[-1] - p1)) > tol * scale or np.max(np.abs(vel[-1])) > tol * float(np.max(v_max)):
            return False
        if not np.isfinite(alpha_lim):
            return True
        atol = tol * max(alpha_lim, 1e-3)
        for vert in (False, True) if vertical else (False,):
            if vert:
                _, _, tilt, rate, s, _ = _rollout(model, p0, acc, dt, substeps=1, s0=s0,
                                                  vertical=True)
            if np.max(np.linalg.norm(tilt[1:], axis=1)) > alpha_lim + atol:
                return False
            if _free_max(model, s) > alpha_lim + atol:
                return False
            if sample_bound != "tilt":
                c = np.stack([tilt, (rate + model.xi * model.omega_n * tilt) / model.omega_d],
                             axis=-1)
                b = (np.linalg.svd(c[1:], compute_uv=False)[:, 0] if sample_bound == "tight"
                     else np.linalg.norm(c[1:], axis=(1, 2)))
                if np.max(b) > alpha_lim + atol:
                    return False
        return True

    # grow an upper bracket, then bisect
    lo, hi = n_lo - 1, n_lo          # lo: known infeasible (or 0), hi: candidate
    while feasible(hi) is None:
        lo = hi
        if hi >= n_cap:
            raise InfeasibleError(
                f"no rest-to-rest motion of at most {max_time} s from {np.round(p0, 4).tolist()} to "
                f"{np.round(p1, 4).tolist()} keeps alpha <= {np.degrees(alpha_lim):.3g} deg with these limits")
        hi = min(n_cap, max(hi + 1, int(np.ceil(hi * 1.5))))
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if feasible(mid) is None:
            lo = mid
        else:
            hi = mid
    acc = cache[hi]
    solve_time = _time.perf_counter() - t_start
    pos, vel, tilt, rate, s, amax_c = _rollout(model, p0, acc, dt, s0=s0)
    free = _free_max(model, s)
    alpha = np.linalg.norm(tilt, axis=1)
    acc_full = np.vstack([acc, np.zeros((1, 3))])
    return MinTimeResult(time=hi * dt, n=hi, dt=float(dt), t=np.arange(hi + 1) * dt,
                         position=pos, velocity=vel, acceleration=acc_full, tilt=tilt,
                         alpha=alpha, tilt_rate=rate, alpha_free_max=free,
                         alpha_max_continuous=max(amax_c, float(alpha.max()), free),
                         lower_bound_time=t_lo, solve_time=solve_time, n_solves=n_solves)
