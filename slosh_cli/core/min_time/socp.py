"""The minimum-time SOCP for a fixed number of samples (clarabel): variables, build, solve.

Internal to :mod:`slosh_cli.core.min_time.segment` (see its docstring for the formulation): the
variables (:class:`Layout`) are the held accelerations, velocities, positions and slosh states of
every sample; each constraint family (:mod:`slosh_cli.core.min_time.socp_blocks`) is one
:class:`slosh_cli.core.conic.Block`, stacked by :meth:`SegmentSocp.build` and solved by
:func:`solve_socp`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from slosh_cli.core.conic import (
    Block,
    clarabel_cones,
    primal_infeasible,
    quiet_settings,
    solved,
    stack,
)
from slosh_cli.core.liquid.cone import ConeKind, damped_rows, socp_rows
from slosh_cli.core.liquid.discretise_many import discretise_vertical
from slosh_cli.core.liquid.model import LiquidModel, discretise
from slosh_cli.core.min_time import socp_blocks as fam
from slosh_cli.errors import InfeasibleError, ModelError


def vertical_model(model: LiquidModel, a_z: float) -> LiquidModel:
    """The linear model with the vertical acceleration kept (sloshing-physics notes):
    ``tau'' + 2 xi w tau' + (w^2 + a_z / L) tau = a_xy / L``, i.e. the same damping
    coefficient and input gain with the stiffness of the effective gravity ``g + a_z``."""
    if a_z == 0.0:
        return model
    g_eff = model.g + a_z
    if not g_eff > 0:
        raise ModelError(f"a vertical acceleration of {a_z:.4g} m/s^2 cancels gravity "
                         "(the liquid leaves the container)")
    w_eff = np.sqrt(g_eff / model.length)
    return LiquidModel(float(w_eff), model.xi * model.omega_n / float(w_eff), float(g_eff))


@functools.lru_cache(maxsize=256)
def _discretised(model: LiquidModel, dt: float, substeps: int, a_z: float) -> tuple:
    """The step's and the substeps' discretisations of the model at vertical acceleration
    ``a_z``, shared by every SOCP and rollout of a run: a plan builds dozens of them for the
    same few (model, dt) pairs, and each matrix exponential costs milliseconds (scipy's expm
    on a 4x4: ~1 ms, ~5 % of a plan's time before this cache)."""
    m = vertical_model(model, a_z)
    out = [discretise(m, dt), *(discretise(m, dt * j / substeps) for j in range(1, substeps))]
    for d in out:            # shared from here on: read-only
        for arr in (d.phi, d.gamma0, d.gamma1):
            arr.flags.writeable = False
    return out[0], tuple(out[1:])


class _Discs:
    """Exact discretisations per vertical acceleration value (cached)."""

    def __init__(self, model: LiquidModel, dt: float, substeps: int) -> None:
        self.model, self.dt, self.substeps = model, dt, substeps
        self._cache: dict[float, tuple] = {}

    def __call__(self, a_z: float = 0.0):
        key = round(float(a_z), 12)
        if key not in self._cache:
            self._cache[key] = _discretised(self.model, self.dt, self.substeps, key)
        return self._cache[key]

    def many(self, a_z: np.ndarray) -> list[tuple]:
        """``[self(a) for a in a_z]``, with the vertical-acceleration values (each sample's own
        in a moving profile) discretised together in closed form
        (:func:`slosh_cli.core.liquid.discretise_many.discretise_vertical`) rather than by one
        matrix exponential each; zero keeps the cached paper-model discretisation."""
        a_z = np.asarray(a_z, dtype=float)
        moving = a_z != 0.0
        if not np.any(moving):
            return [self(0.0)] * a_z.shape[0]
        az_m = a_z[moving]
        full = discretise_vertical(self.model, self.dt, az_m)
        subs = [discretise_vertical(self.model, self.dt * j / self.substeps, az_m)
                for j in range(1, self.substeps)]
        it = iter([(d, [s[i] for s in subs]) for i, d in enumerate(full)])
        return [next(it) if mv else self(0.0) for mv in moving]


def _z_profile(z0: float, z1: float, n: int, dt: float, v_max: float, a_max: float,
               j_max: float | None, via: tuple[tuple[int, float], ...] = ()) -> np.ndarray | None:
    """The gentlest rest-to-rest vertical motion in n samples (least sum of squared ZOH
    accelerations) within the limits, at the height of each pass-through point ``via`` (sample,
    z) at its sample (the SOCP fixes the point there: a profile that ignored them made a leg
    whose pass-through point is at another height than its ends infeasible at every length), or
    None if there is none (a small clarabel QP)."""
    import clarabel

    if z1 == z0 and all(z == z0 for _, z in via):
        return np.zeros(n)
    # solved in units of the largest height change: a leg that moves 2 um vertically with
    # limits of 1e-3 m/s left the solver's absolute tolerances larger than the displacement,
    # it reported no solution at every length, and the leg grew to seconds
    unit = max([abs(z1 - z0)] + [abs(z - z0) for _, z in via])
    via = tuple((k, (z - z0) / unit) for k, z in via)
    z0, z1, v_max, a_max = 0.0, (z1 - z0) / unit, v_max / unit, a_max / unit
    j_max = None if j_max is None else j_max / unit
    # variables x = [a_0..a_(n-1), v_0..v_n] (sparse): v_(k+1) = v_k + dt a_k, v_0 = v_n = 0,
    # z_n - z0 = sum_k (dt v_k + dt^2/2 a_k)
    nv = 2 * n + 1
    k = np.arange(n)
    dyn = sp.csc_matrix((np.concatenate([np.ones(n), -np.ones(n), -dt * np.ones(n)]),
                         (np.concatenate([k, k, k]), np.concatenate([n + 1 + k, n + k, k]))),
                        shape=(n, nv))
    ends = sp.csc_matrix(([1.0, 1.0], ([0, 1], [n, 2 * n])), shape=(2, nv))
    def disp_to(m: int) -> np.ndarray:   # z_m - z0 as a row over x
        row = np.zeros(nv)
        row[:m], row[n:n + m] = 0.5 * dt * dt, dt
        return row

    disp = sp.csc_matrix(np.vstack([disp_to(n)] + [disp_to(k) for k, _ in via]))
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
    n_eq = n + 3 + len(via)
    bvec = np.concatenate([np.zeros(n + 2), [z1 - z0], [z - z0 for _, z in via]] + bi)
    cones = [clarabel.ZeroConeT(n_eq), clarabel.NonnegativeConeT(amat.shape[0] - n_eq)]
    pmat = sp.block_diag([sp.eye(n) / a_max**2, sp.csc_matrix((n + 1, n + 1))], format="csc")
    sol = clarabel.DefaultSolver(pmat, np.zeros(nv), amat, bvec, cones, quiet_settings()).solve()
    if not solved(sol.status):
        return None
    return unit * np.asarray(sol.x)[:n]


@dataclass(frozen=True)
class Segment:
    """One move, validated, with everything the SOCP is built from (SI; see ``min_time_segment``).

    ``sample_bound`` is None when only the tilt is bounded at the samples (``"tilt"``).
    """

    p0: np.ndarray
    p1: np.ndarray
    model: LiquidModel
    v_max: np.ndarray
    a_max: np.ndarray
    j_max: np.ndarray | None
    alpha_lim: float
    dt: float
    limit_mode: str
    terminal: ConeKind
    sample_bound: ConeKind | None
    substeps: int
    via: np.ndarray
    via_fractions: np.ndarray
    s0: np.ndarray
    vertical: bool
    s0_free: bool
    liquids: tuple[LiquidModel, ...] = ()
    liquids_s0: tuple[np.ndarray, ...] = ()

    @property
    def slosh(self) -> bool:
        return bool(np.isfinite(self.alpha_lim))

    @property
    def free_start(self) -> bool:
        """The initial slosh state is a variable (only meaningful with a slosh limit)."""
        return self.s0_free and self.slosh

    @property
    def damped_arrival(self) -> bool:
        """The arrival (and a free start) bounded as a lower bound must: the damped free
        response at instants (``cone.damped_rows``), not a kind's stricter bound. So for the
        bound's default ``tight`` arrival; ``frobenius`` keeps the paper's cone, and a
        reference's free-oscillation bound after every sample (``sample_bound``) implies it."""
        return self.sample_bound is None and self.terminal is ConeKind.TIGHT

    def blocks(self) -> tuple[tuple[LiquidModel, bool, np.ndarray], ...]:
        """Per slosh state block of the SOCP: its liquid, whether it sees the vertical
        acceleration, and its initial state: the model (and with ``vertical`` the model with
        a_z), then each further liquid of a robust plan (``liquids``, paper model: the slosh
        dynamics are linear in the state for each fixed (omega_n, xi), so every copy keeps the
        problem convex; docs/robust.md, "Plans")."""
        if not self.slosh:
            return ()
        out = [(self.model, False, self.s0)]
        if self.vertical:
            out.append((self.model, True, self.s0))
        out += [(m, False, s) for m, s in zip(self.liquids, self.liquids_s0)]
        return tuple(out)

    def via_indices(self, n: int) -> list[int]:
        """Sample index at which each via point is passed: round(fraction * n), in [1, n-1]."""
        return [int(min(max(round(f * n), 1), max(n - 1, 1))) for f in self.via_fractions]


@dataclass(frozen=True)
class Layout:
    """Columns of the SOCP's variables for n samples: a_k (k < n), v_k, p_k (k <= n), three
    axes each; per slosh model a block of states s_k = (tau_x, tau_x', tau_y, tau_y') (k <= n)
    and the auxiliaries of its free-oscillation cones (a free initial state's rows have none)."""

    n: int
    ia: int
    iv: int
    ip: int
    slosh: tuple[int, ...]
    aux: tuple[int, ...]
    nvar: int

    @classmethod
    def of(cls, seg: Segment, n: int) -> Layout:
        ia, iv, ip = 0, 3 * n, 3 * n + 3 * (n + 1)
        is_ = ip + 3 * (n + 1)
        n_blocks = len(seg.blocks())
        slosh = tuple(is_ + 4 * (n + 1) * b for b in range(n_blocks))
        it = is_ + 4 * (n + 1) * n_blocks
        n_aux = 0
        if seg.slosh and seg.sample_bound is not None:
            n_aux = n * seg.sample_bound.n_aux
        elif seg.slosh and not seg.damped_arrival:
            n_aux = seg.terminal.n_aux
        aux = tuple(it + n_aux * b for b in range(n_blocks))
        return cls(n, ia, iv, ip, slosh, aux, it + n_aux * n_blocks)

    def a(self, k, i):
        return self.ia + 3 * np.asarray(k) + i

    def v(self, k, i):
        return self.iv + 3 * np.asarray(k) + i

    def p(self, k, i):
        return self.ip + 3 * np.asarray(k) + i

    def s(self, block: int, k, j):
        """Column of state component j (0 tau_x, 1 tau_x', 2 tau_y, 3 tau_y') of sample k."""
        return self.slosh[block] + 4 * np.asarray(k) + j


class Socp(NamedTuple):
    """One SOCP in clarabel's form: cost ``1/2 x' P x`` (``p`` upper triangular), the stacked
    constraint rows, and the variables' layout."""

    p: sp.csc_matrix
    rows: Block
    layout: Layout


class SegmentSocp:
    """The SOCPs of one segment, by number of samples (see the module docstring)."""

    def __init__(self, seg: Segment) -> None:
        self.seg = seg
        self.discs = _Discs(seg.model, seg.dt, seg.substeps)
        self._discs = {seg.model: self.discs}

    def discs_of(self, model: LiquidModel) -> _Discs:
        """The (cached) discretisations of one liquid of the segment."""
        if model not in self._discs:
            self._discs[model] = _Discs(model, self.seg.dt, self.seg.substeps)
        return self._discs[model]

    def _az(self, n: int) -> np.ndarray | None:
        """The vertical acceleration per sample the second slosh model sees (None: no motion)."""
        seg = self.seg
        if not (seg.vertical and seg.slosh):
            return np.zeros(n)
        via = tuple((k, float(w[2])) for k, w in zip(seg.via_indices(n), seg.via))
        return _z_profile(seg.p0[2], seg.p1[2], n, seg.dt, seg.v_max[2], seg.a_max[2],
                          None if seg.j_max is None else seg.j_max[2], via)

    def families(self, n: int) -> tuple[Layout, dict[str, Block]] | None:
        """The constraint families for n samples by name, in row order (None if the vertical
        motion alone is infeasible)."""
        seg, lay = self.seg, Layout.of(self.seg, n)
        az = self._az(n)
        if az is None:
            return None
        lim = seg.alpha_lim
        out = {"boundary": fam.boundary(lay, seg.p0, seg.p1),
               "via": fam.via(lay, seg.via_indices(n), seg.via)}
        if not seg.free_start:
            out["initial slosh"] = fam.initial_slosh(lay, [s0 for _, _, s0 in seg.blocks()])
        if seg.vertical and seg.slosh:  # the vertical motion is fixed (planned first)
            out["vertical motion"] = fam.vertical_motion(lay, az)
        # per slosh block the discretisation of every sample (a vertical block sees a_z)
        steps = [self.discs_of(m).many(az if vert else np.zeros(n))
                 for m, vert, _ in seg.blocks()]
        out["dynamics"] = fam.dynamics(lay, seg.dt, [[d for d, _ in st] for st in steps])
        if seg.limit_mode == "axis":
            out["box limits"] = fam.box_limits(lay, seg.v_max, seg.a_max)
        if seg.j_max is not None:
            out["jerk"] = fam.jerk_limits(lay, seg.j_max, seg.dt)
        if seg.limit_mode == "norm":
            out["norm limits"] = fam.norm_limits(lay, seg.v_max[0], seg.a_max[0])
        for b, st in enumerate(steps):
            out[f"tilt cones {b}"] = fam.tilt_cones(lay, b, lim, [inner for _, inner in st])
            out[f"free cones {b}"] = stack(self._free_cones(lay, b))
        return lay, out

    def build(self, n: int) -> Socp | None:
        """The SOCP for n samples: the families stacked, and the objective."""
        got = self.families(n)
        if got is None:
            return None
        lay, fams = got
        return Socp(_smoothness(n, self.seg.a_max, lay.nvar), stack(list(fams.values())), lay)

    def _free_cones(self, lay: Layout, b: int) -> list[Block]:
        """Free-oscillation cones of slosh model b (the paper model's free response: a_z is zero
        once the acceleration is)."""
        seg, n = self.seg, lay.n
        model = seg.blocks()[b][0]
        out = []

        def cones(kind: ConeKind, ks: np.ndarray, aux0: int) -> Block:
            states = lay.s(b, np.asarray(ks)[:, None], np.arange(4)[None, :])
            aux = aux0 + np.arange(len(ks) * kind.n_aux).reshape(len(ks), kind.n_aux)
            return socp_rows(kind, model, seg.alpha_lim, states, aux, lay.nvar)

        def damped(k: int) -> Block:
            states = lay.s(b, np.array([[k]]), np.arange(4)[None, :])
            return damped_rows(model, seg.alpha_lim, states, lay.nvar)

        if seg.free_start:  # any state a previous segment may leave: its free response <= lim
            # (per liquid independently: a relaxation of the states one motion leaves in all)
            out.append(damped(0))
        if seg.damped_arrival:
            out.append(damped(n))
        elif seg.sample_bound is None:
            out.append(cones(seg.terminal, np.array([n]), lay.aux[b]))
        else:  # the free-oscillation bound after every sample (implies the terminal one)
            out.append(cones(seg.sample_bound, np.arange(1, n + 1), lay.aux[b]))
        return out

    def solve(self, n: int):
        """The held accelerations (n, 3), the initial slosh state (2, 2) of the model and those
        of the further liquids (the given ones, or the solver's choice with ``s0_free``), or
        None if infeasible."""
        socp = self.build(n)
        x = None if socp is None else solve_socp(socp)
        if x is None:
            return None
        lay, seg = socp.layout, self.seg
        s0, extra = seg.s0, tuple(seg.liquids_s0)
        if seg.free_start:  # [tau_x, tau_x', tau_y, tau_y'] -> [[tau], [tau']]
            states = [x[c:c + 4].reshape(2, 2).T.copy() for c in lay.slosh]
            s0, extra = states[0], tuple(states[len(states) - len(seg.liquids):])
        return x[lay.ia:lay.ia + 3 * n].reshape(n, 3), s0, extra


def _smoothness(n: int, a_max: np.ndarray, nvar: int) -> sp.csc_matrix:
    """Objective: the sum of squared acceleration steps (zero before and after), scaled."""
    diff = sp.diags([np.ones(n + 1), -np.ones(n + 1)], [0, -1], shape=(n + 1, n))
    pa = (diff.T @ diff) / (n * float(np.max(a_max)) ** 2)
    pmat = sp.block_diag([sp.kron(pa, sp.eye(3)), sp.csc_matrix((nvar - 3 * n, nvar - 3 * n))])
    return sp.triu(pmat, format="csc")


ATTEMPTS = ((1e-7, False), (1e-7, True), (1e-6, True), (1e-8, True))
"""(static regularisation, iterative refinement) of clarabel's tries, in order. The first skips
the KKT solves' iterative refinement: on these banded problems it is a quarter to a third of
the solve time and changes no planned motion time or angle on the benchmark paths (bench/
bench_plan_time.py); a try that neither solves nor proves infeasibility is repeated with it,
then with more or less regularisation (long problems with via points need that)."""


def solve_socp(socp: Socp) -> np.ndarray | None:
    """clarabel's solution, or None if infeasible. A numerical failure is not an infeasibility
    certificate: it is retried (:data:`ATTEMPTS`). A solution is only a candidate either way:
    :func:`slosh_cli.core.min_time.rollout.feasible` re-checks it by simulation."""
    import clarabel

    rows = socp.rows
    cones = clarabel_cones(rows.cones)
    q = np.zeros(socp.layout.nvar)
    for reg, refine in ATTEMPTS:
        settings = quiet_settings(max_iter=200, static_regularization_constant=reg,
                                  iterative_refinement_enable=refine)
        try:
            sol = clarabel.DefaultSolver(socp.p, q, rows.a, rows.b, cones, settings).solve()
        except Exception as exc:  # clarabel raises on malformed data
            raise InfeasibleError(f"clarabel failed on the minimum-time SOCP: {exc}") from exc
        if solved(sol.status):
            return np.asarray(sol.x)
        if primal_infeasible(sol.status):
            return None
    return None
