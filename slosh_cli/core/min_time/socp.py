"""The minimum-time SOCP for a fixed number of samples (clarabel) and the exact ZOH rollout.

Internal to :mod:`slosh_cli.core.min_time.segment` (see its docstring for the formulation): variables
are the held accelerations, velocities, positions and slosh states of every sample; equalities
are the exact ZOH dynamics; cones are the tilt and free-oscillation bounds.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from slosh_cli.core.liquid.model import LiquidModel, discretise
from slosh_cli.errors import InfeasibleError, ModelError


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
    # variables x = [a_0..a_(n-1), v_0..v_n] (sparse): v_(k+1) = v_k + dt a_k, v_0 = v_n = 0,
    # z_n - z0 = sum_k (dt v_k + dt^2/2 a_k)
    nv = 2 * n + 1
    k = np.arange(n)
    dyn = sp.csc_matrix((np.concatenate([np.ones(n), -np.ones(n), -dt * np.ones(n)]),
                         (np.concatenate([k, k, k]), np.concatenate([n + 1 + k, n + k, k]))),
                        shape=(n, nv))
    ends = sp.csc_matrix(([1.0, 1.0], ([0, 1], [n, 2 * n])), shape=(2, nv))
    disp = sp.csc_matrix(np.concatenate([np.full(n, 0.5 * dt * dt), np.full(n, dt), [0.0]])[None, :])
    eye_a = sp.hstack([sp.eye(n), sp.csc_matrix((n, n + 1))], format="csc")
    eye_v = sp.hstack([sp.csc_matrix((n - 1, n + 1)), sp.eye(n - 1), sp.csc_matrix((n - 1, 1))],
                      format="csc")
    ineq = [eye_a, -eye_a, eye_v, -eye_v]
    bi = [np.full(n, a_max)] * 2 + [np.full(n - 1, v_max)] * 2
    if j_max is not None:
        dmat = sp.diags([np.ones(n + 1), -np.ones(n + 1)], [0, -1], shape=(n + 1, n), format="csc")
        dmat = sp.hstack([dmat, sp.csc_matrix((n + 1, n + 1))], format="csc")
        ineq += [dmat, -dmat]
        bi += [np.full(n + 1, j_max * dt)] * 2
    amat = sp.vstack([dyn, ends, disp] + ineq, format="csc")
    bvec = np.concatenate([np.zeros(n + 2), [z1 - z0]] + bi)
    cones = [clarabel.ZeroConeT(n + 3), clarabel.NonnegativeConeT(amat.shape[0] - n - 3)]
    pmat = sp.block_diag([sp.eye(n) / a_max**2, sp.csc_matrix((n + 1, n + 1))], format="csc")
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.max_threads = 1
    sol = clarabel.DefaultSolver(pmat, np.zeros(nv), amat, bvec, cones, settings).solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return None
    return np.asarray(sol.x)[:n]


class _Problem:
    """The SOCP for a fixed number of samples; ``solve(n)`` returns the solution or None."""

    def __init__(self, p0, p1, model, v_max, a_max, alpha_lim, dt, limit_mode, terminal, substeps,
                 via=None, via_fractions=None, s0=None, j_max=None, sample_bound="tilt",
                 vertical=False, s0_free=False):
        if s0_free and vertical:
            raise ModelError("a free initial slosh state is not supported with the vertical model")
        self.s0_free = bool(s0_free) and bool(np.isfinite(alpha_lim))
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
        """The held accelerations (n, 3) and the initial slosh state (2, 2) (the given one, or
        the solver's choice with ``s0_free``), or None if infeasible."""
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
        i_free = it + n_aux * len(blocks)  # auxiliaries of the initial state's cone (s0_free)
        nvar = i_free + (2 if self.s0_free else 0)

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
        for base in blocks if not self.s0_free else []:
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

            if self.s0_free:  # any state a previous segment may leave: free oscillation <= lim
                free_cone(0, "tight", i_free)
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
        for reg in (1e-7, 1e-6, 1e-8):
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
        s0 = self.s0
        if self.s0_free:
            s0 = x[is_:is_ + 4].reshape(2, 2).T.copy()  # [tau_x, tau_x', tau_y, tau_y'] -> [[tau], [tau']]
        return x[ia:ia + 3 * n].reshape(n, 3), s0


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
