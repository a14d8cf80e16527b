"""One cycle of the reactive anti-spilling controller (paper Section II, with the corrections of docs/physics-notes.md).

State: joints (q, q-dot) and the linear model's slosh state S (2x2: [[tau_x, tau_y], [tau_x',
tau_y']]). Task x = (x, y, z, yaw) of the container frame; J_up = rows (vx, vy, vz, wz) of the
world-aligned container Jacobian, J_dw = rows (wx, wy).

Each cycle, given the generator's next reference (x_ref, x-dot_ref), the QP over the joint
accelerations u is::

    min 1/2 u' H u + g' u                      cost (5), H and g as printed (cost / T^2)
    J_dw u = (w_des - J_dw q-dot) / T - (J-dot q-dot)_dw     upright (physics notes 4): the world x/y
                                               angular velocity after the step is w_des, a small
                                               correction that rotates the container axis back to
                                               vertical (time constant ``tilt_time_constant``)
    u_inf <= u <= u_sup                        joint invariant-set bounds (notes 7)
    +-J_up u <= (x-dot_max -+ (J_up + T J-dot_up) q-dot) / T     task velocity (notes 5)
    +-J_up u <= x-dd_max -+ (J-dot q-dot)_up                      task acceleration (notes 5)
    anti-spill cone(s) on the free oscillation after one sample   (notes 6, core/liquid/cone.py)

solved with clarabel; then q, q-dot are integrated with (3) and S is propagated with the exact ZOH
model using the container's actual horizontal acceleration over the step,
``(v_xy(q1, q-dot1) - v_xy(q0, q-dot0)) / T``.

Fallback when the QP is infeasible or the solver fails: solve again without the task velocity and
acceleration rows (the generator already respects those limits; the joint, upright and anti-spill
constraints stay). If that fails too, :class:`InfeasibleError` is raised: the controller never
returns a step that breaks the slosh, joint or upright constraints.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from slosh_cli.core.conic import Block, clarabel_cones, solved, stack
from slosh_cli.core.liquid.cone import SloshCone
from slosh_cli.core.liquid.model import LiquidModel, discretise
from slosh_cli.core.paths import TaskLimits, unwrap_near
from slosh_cli.core.robot.joint_bounds import joint_acc_bounds
from slosh_cli.core.robot.model import RobotModel
from slosh_cli.errors import InfeasibleError, ModelError

UP = [0, 1, 2, 5]
DW = [3, 4]


@dataclass(frozen=True)
class ControllerConfig:
    """Tuning of the QP.

    Attributes:
        dt: sample time, s.
        alpha: bound of the anti-spill cone, rad (``inf``: no cone).
        cone: ``envelope`` (paper) or ``tight`` (core/liquid/cone.py).
        w_pos, w_vel: weights Q_p = w_pos / dt^2 I and Q_v = w_vel I (position error is compared
            with the velocity error times dt).
        yaw_weight: weight of the yaw rows relative to the position rows (rad vs m).
        tilt_time_constant: time constant of the upright drift correction, s.
        reg: Tikhonov regularisation of H (relative), picks the smallest u in a null space.
        liquids: further liquids whose cone must hold too (a robust plan's grid,
            core/min_time/liquid_grid.py): one cone and one slosh state each, linear for each
            fixed (omega_n, xi), so the QP stays convex.
    """

    dt: float
    alpha: float = float("inf")
    cone: str = "envelope"
    w_pos: float = 1.0
    w_vel: float = 1.0
    yaw_weight: float = 1.0
    tilt_time_constant: float = 0.08
    reg: float = 1e-7
    liquids: tuple[LiquidModel, ...] = ()

    def __post_init__(self) -> None:
        if not self.dt > 0:
            raise ModelError(f"sample time must be > 0 s, got {self.dt}")
        if not self.alpha > 0:
            raise ModelError(f"alpha limit must be > 0, got {self.alpha}")


@dataclass(frozen=True)
class StepInfo:
    """What one cycle did: the command, whether the cone was active, the QP time, the fallback."""

    u: np.ndarray
    cone_active: bool
    solve_s: float
    fallback: bool
    bound: float


class QpData(NamedTuple):
    """One cycle's QP in clarabel's form: cost ``1/2 x' P x + q' x`` (``p`` dense, its upper
    triangle used), the stacked constraint rows, and the joint bounds the rows enforce."""

    p: np.ndarray
    q: np.ndarray
    rows: Block
    u_inf: np.ndarray
    u_sup: np.ndarray


def _padded(a: np.ndarray, nx: int) -> np.ndarray:
    """Rows on the joint accelerations, with zero columns for the cone's auxiliaries."""
    if a.shape[1] == nx:
        return a
    out = np.zeros((a.shape[0], nx))
    out[:, :a.shape[1]] = a
    return out


def _placed(a: np.ndarray, n: int, off: int, nx: int) -> np.ndarray:
    """A cone's rows over [u, its aux] with its auxiliaries moved to columns ``off..``."""
    out = np.zeros((a.shape[0], nx), dtype=a.dtype)
    out[:, :n] = a[:, :n]
    out[:, off:off + a.shape[1] - n] = a[:, n:]
    return out


@lru_cache(maxsize=8)
def _joint_matrix(n: int, nx: int) -> np.ndarray:
    a = _padded(np.vstack([np.eye(n), -np.eye(n)]), nx)
    a.setflags(write=False)
    return a


_TASK_ROWS = np.tile(np.arange(4), 4)
_TASK_SIGN = np.repeat([1.0, -1.0, 1.0, -1.0], 4)[:, None]


def upright_rows(fs, qd: np.ndarray, dt: float, tilt_time_constant: float, nx: int) -> Block:
    """The upright equality: the world x/y angular velocity after the step is w_des, a small
    correction that rotates the container axis back to vertical."""
    jdw = fs.jacobian[DW]
    zc = fs.rotation[:, 2]
    w_des = np.array([zc[1], -zc[0]]) / tilt_time_constant  # (z x e_z)_xy
    return Block(_padded(jdw, nx), (w_des - jdw @ qd) / dt - fs.jdot_qdot[DW], (("zero", 2),))


def joint_rows(u_inf: np.ndarray, u_sup: np.ndarray, nx: int) -> Block:
    """The joint invariant-set bounds ``u_inf <= u <= u_sup`` (core/robot/joint_bounds.py)."""
    n = u_inf.shape[0]
    return Block(_joint_matrix(n, nx), np.concatenate([u_sup, -u_inf]), (("nonneg", 2 * n),))


def task_rows(ju: np.ndarray, v_pred: np.ndarray, jdqu: np.ndarray, limits: TaskLimits | None,
              dt: float, nx: int) -> Block:
    """Task velocity and acceleration: ``+-J_up u <= (x-dot_max -+ v_pred) / T`` with
    ``v_pred = (J_up + T J-dot_up) q-dot``, and ``+-J_up u <= x-dd_max -+ (J-dot q-dot)_up``.
    ``limits=None``: the same rows relaxed (the fallback), so the sparsity stays."""
    a = _padded(ju[_TASK_ROWS] * _TASK_SIGN, nx)                  # (J, -J, J, -J)
    if limits is None:
        return Block(a, np.full(16, 1e6), (("nonneg", 16),))
    vmax, amax = limits.velocity, limits.acceleration
    b = np.concatenate([(vmax - v_pred) / dt, (vmax + v_pred) / dt, amax - jdqu, amax + jdqu])
    return Block(a, b, (("nonneg", 16),))


class Controller:
    """The per-cycle QP and the state it integrates (see the module docstring)."""

    def __init__(self, robot: RobotModel, liquid: LiquidModel, limits: TaskLimits,
                 config: ControllerConfig, q0: np.ndarray) -> None:
        import clarabel  # local: keep the core import cheap

        self._cl = clarabel
        self.robot = robot
        self.liquid = liquid
        self.limits = limits
        self.cfg = config
        self.dt = config.dt
        self.disc = discretise(liquid, config.dt)
        self.cone = (SloshCone(liquid, config.dt, config.alpha, config.cone)
                     if np.isfinite(config.alpha) else None)
        # a robust plan's further liquids: their own cone and slosh state each
        self.extra_cones = ([SloshCone(m, config.dt, config.alpha, config.cone)
                             for m in config.liquids] if self.cone is not None else [])
        self.extra_slosh = [np.zeros((2, 2)) for _ in self.extra_cones]
        self.q = np.asarray(q0, dtype=float).copy()
        self.qd = np.zeros(robot.nq)
        self.slosh = np.zeros((2, 2))
        self.fs = robot.frame_state(self.q, self.qd)
        self.yaw = self.fs.yaw
        w = np.array([1.0, 1.0, 1.0, config.yaw_weight])
        self._qp = w * config.w_pos / config.dt**2
        self._qv = w * config.w_vel
        s = clarabel.DefaultSettings()
        s.verbose = False
        s.max_iter = 100
        s.max_threads = 1
        s.presolve_enable = False  # keep the row structure fixed for data updates
        self._settings = s
        self._layout()

    # -- state ---------------------------------------------------------------------------------
    def task_position(self) -> np.ndarray:
        return np.array([*self.fs.position, self.yaw])

    def task_velocity(self) -> np.ndarray:
        return self.fs.velocity[UP].copy()

    @property
    def tilt(self) -> float:
        return self.fs.tilt

    # -- one cycle -----------------------------------------------------------------------------
    def _layout(self) -> None:
        """The fixed sparsity of A and P (the union of the blocks' patterns), so that every cycle
        only updates the data vectors of one clarabel solver."""
        n = self.robot.nq
        cones = [] if self.cone is None else [self.cone, *self.extra_cones]
        self._aux0 = list(n + np.cumsum([0] + [c.n_aux for c in cones])[:-1])
        self._nx = nx = n + sum(c.n_aux for c in cones)
        u_cols = np.zeros((1, nx), dtype=bool)
        u_cols[0, :n] = True
        joints = np.zeros((2 * n, nx), dtype=bool)
        joints[:, :n] = np.vstack([np.eye(n, dtype=bool)] * 2)
        patterns = [np.repeat(u_cols, 2, axis=0),     # upright: J_dw
                    joints,                            # joints: +-I
                    np.repeat(u_cols, 16, axis=0)]     # task velocity and acceleration: +-J_up
        for cone, off in zip(cones, self._aux0):
            patterns.append(_placed(cone.pattern(n), n, off, nx))
        a_mask = np.vstack(patterns)
        p_mask = np.zeros((nx, nx), dtype=bool)
        p_mask[:n, :n] = np.triu(np.ones((n, n), dtype=bool))
        # indices in CSC order (by column, then row)
        pc, pr = np.nonzero(p_mask.T)
        self._p_rows, self._p_cols = pr, pc
        ac, ar = np.nonzero(a_mask.T)
        self._a_rows, self._a_cols = ar, ac
        self._a_mask = a_mask
        self._p_csc = sp.csc_matrix(p_mask.astype(float))
        self._a_csc = sp.csc_matrix(a_mask.astype(float))
        assert self._p_csc.nnz == pr.size and self._a_csc.nnz == ar.size
        self._eye = np.eye(n)
        self._solver = None

    def build(self, ref_pos: np.ndarray, ref_vel: np.ndarray,
              with_task_rows: bool = True) -> QpData:
        """This cycle's QP (see the module docstring), without solving it."""
        cfg, dt, fs, n, nx = self.cfg, self.dt, self.fs, self.robot.nq, self._nx
        jac, jdq = fs.jacobian, fs.jdot_qdot
        ju, jdqu = jac[UP], jdq[UP]
        vu = ju @ self.qd
        x = self.task_position()
        r_p = ref_pos - x - dt * vu - 0.5 * dt * dt * jdqu
        r_v = ref_vel - vu - dt * jdqu
        hq = 0.25 * dt * dt * self._qp + self._qv
        h = ju.T @ (hq[:, None] * ju)
        h += (cfg.reg * max(h.trace(), 1e-12)) * self._eye
        p = np.zeros((nx, nx))
        p[:n, :n] = h
        q = np.zeros(nx)
        q[:n] = ju.T @ (-0.5 * self._qp * r_p - (1.0 / dt) * self._qv * r_v)
        lim = self.robot.limits
        u_inf, u_sup = joint_acc_bounds(self.q, self.qd, lim.q_min, lim.q_max, lim.v_max,
                                        lim.a_max, dt)
        blocks = [upright_rows(fs, self.qd, dt, cfg.tilt_time_constant, nx),
                  joint_rows(u_inf, u_sup, nx),
                  task_rows(ju, vu + dt * jdqu, jdqu, self.limits if with_task_rows else None,
                            dt, nx)]
        if self.cone is not None:
            states = [self.slosh, *self.extra_slosh]
            for cone, st, off in zip([self.cone, *self.extra_cones], states, self._aux0):
                r = cone.rows(st, jdq[:2], jac[:2])
                blocks.append(Block(_placed(r.a, n, off, nx), r.b, r.cones))
        return QpData(p=p, q=q, rows=stack(blocks), u_inf=u_inf, u_sup=u_sup)

    def _solve(self, ref_pos: np.ndarray, ref_vel: np.ndarray, with_task_rows: bool):
        qp = self.build(ref_pos, ref_vel, with_task_rows)
        p_data = qp.p[self._p_rows, self._p_cols]
        a_data = qp.rows.a[self._a_rows, self._a_cols]
        b = qp.rows.b
        t_qp = time.perf_counter()
        if self._solver is None:  # set up once (symbolic factorisation); then only data updates
            if np.any(qp.rows.a[~self._a_mask]):
                raise AssertionError("a constraint block left the controller's fixed sparsity")
            self._p_csc.data[:] = p_data
            self._a_csc.data[:] = a_data
            self._solver = self._cl.DefaultSolver(self._p_csc, qp.q, self._a_csc, b,
                                                  clarabel_cones(qp.rows.cones), self._settings)
        else:
            self._solver.update(P=p_data, q=qp.q, A=a_data, b=b)
        sol = self._solver.solve()
        self.last_qp_s = time.perf_counter() - t_qp
        ok = solved(sol.status)
        return ok, np.array(sol.x[:self.robot.nq]) if ok else None, (qp.u_inf, qp.u_sup), sol.status

    def step(self, ref_pos: np.ndarray, ref_vel: np.ndarray) -> StepInfo:
        """Solve the QP for the reference one sample ahead, integrate, propagate the slosh."""
        t0 = time.perf_counter()
        ok, u, (u_inf, u_sup), status = self._solve(ref_pos, ref_vel, True)
        fallback = False
        if not ok:
            fallback = True
            ok, u, (u_inf, u_sup), status2 = self._solve(ref_pos, ref_vel, False)
            if not ok:
                raise InfeasibleError(
                    f"the controller's QP is infeasible ({status}; without the task limits: "
                    f"{status2}) at joints {np.round(np.degrees(self.q), 2).tolist()} deg")
        solve_s = time.perf_counter() - t0
        u = np.clip(u, u_inf, u_sup)  # solver tolerance only (1e-8 scale)
        fs0, dt = self.fs, self.dt
        bound, active = 0.0, False
        if self.cone is not None:
            a_pred = fs0.jdot_qdot[:2] + fs0.jacobian[:2] @ u
            bound = max(cone.bound(cone.coefficients(st, a_pred)) for cone, st in
                        zip([self.cone, *self.extra_cones], [self.slosh, *self.extra_slosh]))
            active = bound >= self.cone.alpha * (1.0 - 1e-3)
        self.q = self.q + dt * self.qd + 0.5 * dt * dt * u
        self.qd = self.qd + dt * u
        self.fs = self.robot.frame_state(self.q, self.qd)
        self.yaw = unwrap_near(self.fs.yaw, self.yaw)
        a_xy = (self.fs.velocity[:2] - fs0.velocity[:2]) / dt
        self.slosh = self.disc.phi @ self.slosh + np.outer(self.disc.gamma0, a_xy)
        self.extra_slosh = [cone.step(st, a_xy) for cone, st in
                            zip(self.extra_cones, self.extra_slosh)]
        return StepInfo(u=u, cone_active=active, solve_s=solve_s, fallback=fallback, bound=bound)
