"""One cycle of the reactive anti-spilling controller (paper Section II, with the ERRATA fixes).

State: joints (q, q-dot) and the linear model's slosh state S (2x2: [[tau_x, tau_y], [tau_x',
tau_y']]). Task x = (x, y, z, yaw) of the container frame; J_up = rows (vx, vy, vz, wz) of the
world-aligned container Jacobian, J_dw = rows (wx, wy).

Each cycle, given the generator's next reference (x_ref, x-dot_ref), the QP over the joint
accelerations u is::

    min 1/2 u' H u + g' u                      cost (5), H and g as printed (cost / T^2)
    J_dw u = (w_des - J_dw q-dot) / T - (J-dot q-dot)_dw     upright (ERRATA 4): the world x/y
                                               angular velocity after the step is w_des, a small
                                               correction that rotates the container axis back to
                                               vertical (time constant ``tilt_time_constant``)
    u_inf <= u <= u_sup                        joint invariant-set bounds (ERRATA 7)
    +-J_up u <= (x-dot_max -+ (J_up + T J-dot_up) q-dot) / T     task velocity (ERRATA 5)
    +-J_up u <= x-dd_max -+ (J-dot q-dot)_up                      task acceleration (ERRATA 5)
    anti-spill cone(s) on the free oscillation after one sample   (ERRATA 6, slosh_cone.py)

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

import numpy as np
import scipy.sparse as sp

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
        cone: ``envelope`` (paper) or ``tight``.
        w_pos, w_vel: weights Q_p = w_pos / dt^2 I and Q_v = w_vel I (position error is compared
            with the velocity error times dt).
        yaw_weight: weight of the yaw rows relative to the position rows (rad vs m).
        tilt_time_constant: time constant of the upright drift correction, s.
        reg: Tikhonov regularisation of H (relative), picks the smallest u in a null space.
    """

    dt: float
    alpha: float = float("inf")
    cone: str = "envelope"
    w_pos: float = 1.0
    w_vel: float = 1.0
    yaw_weight: float = 1.0
    tilt_time_constant: float = 0.08
    reg: float = 1e-7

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
        """Fixed sparsity (dense blocks) so every cycle only updates the data vectors."""
        n = self.robot.nq
        n_aux = 0 if self.cone is None else self.cone.n_aux
        self._nx = nx = n + n_aux
        cone_rows = 0 if self.cone is None else (5 if self.cone.kind == "envelope" else 7)
        self._m = m = 2 + 2 * n + 16 + cone_rows
        self._a = np.zeros((m, nx))
        self._a[2:2 + n, :n] = np.eye(n)
        self._a[2 + n:2 + 2 * n, :n] = -np.eye(n)
        self._b = np.zeros(m)
        cl = self._cl
        self._cones = [cl.ZeroConeT(2), cl.NonnegativeConeT(2 * n + 16)]
        if self.cone is not None:
            if self.cone.kind == "envelope":
                self._cones.append(cl.SecondOrderConeT(5))
            else:
                self._cones += [cl.SecondOrderConeT(3), cl.SecondOrderConeT(3), cl.NonnegativeConeT(1)]
        self._p = np.zeros((nx, nx))
        p_mask = np.zeros((nx, nx), dtype=bool)
        p_mask[:n, :n] = np.triu(np.ones((n, n), dtype=bool))
        # structural pattern of A: Jacobian rows dense, identity blocks diagonal, cone rows as built
        a_mask = np.zeros((m, nx), dtype=bool)
        a_mask[0:2, :n] = True
        a_mask[2:2 + 2 * n, :n] = np.vstack([np.eye(n, dtype=bool)] * 2)
        a_mask[2 + 2 * n:2 + 2 * n + 16, :n] = True
        if self.cone is not None:
            c0 = 2 + 2 * n + 16
            if self.cone.kind == "envelope":
                a_mask[c0 + 1:c0 + 5, :n] = True
            else:
                a_mask[c0 + 1:c0 + 3, :n] = True
                a_mask[c0 + 4:c0 + 6, :n] = True
                a_mask[c0, n] = a_mask[c0 + 3, n + 1] = True
                a_mask[c0 + 6, n:] = True
        # indices in CSC order (by column, then row)
        pc, pr = np.nonzero(p_mask.T)
        self._p_rows, self._p_cols = pr, pc
        ac, ar = np.nonzero(a_mask.T)
        self._a_rows, self._a_cols = ar, ac
        self._p_csc = sp.csc_matrix(p_mask.astype(float))
        self._a_csc = sp.csc_matrix(a_mask.astype(float))
        assert self._p_csc.nnz == pr.size and self._a_csc.nnz == ar.size
        self._q = np.zeros(nx)
        self._eye = np.eye(n)
        self._solver = None

    def _solve(self, ref_pos: np.ndarray, ref_vel: np.ndarray, with_task_rows: bool):
        cfg, dt, fs, n = self.cfg, self.dt, self.fs, self.robot.nq
        jac, jdq = fs.jacobian, fs.jdot_qdot
        ju, jdqu = jac[UP], jdq[UP]
        vu = ju @ self.qd
        x = self.task_position()
        r_p = ref_pos - x - dt * vu - 0.5 * dt * dt * jdqu
        r_v = ref_vel - vu - dt * jdqu
        hq = 0.25 * dt * dt * self._qp + self._qv
        h = ju.T @ (hq[:, None] * ju)
        h += (cfg.reg * max(h.trace(), 1e-12)) * self._eye
        a, b = self._a, self._b
        self._p[:n, :n] = h
        self._q[:n] = ju.T @ (-0.5 * self._qp * r_p - (1.0 / dt) * self._qv * r_v)
        # upright equality (ERRATA 4): world x/y angular velocity after the step = w_des
        zc = fs.rotation[:, 2]
        w_des = np.array([zc[1], -zc[0]]) / cfg.tilt_time_constant  # (z x e_z)_xy
        jdw = jac[DW]
        a[0:2, :n] = jdw
        b[0:2] = (w_des - jdw @ self.qd) / dt - jdq[DW]
        # joint bounds (ERRATA 7)
        lim = self.robot.limits
        u_inf, u_sup = joint_acc_bounds(self.q, self.qd, lim.q_min, lim.q_max, lim.v_max,
                                        lim.a_max, dt)
        b[2:2 + n] = u_sup
        b[2 + n:2 + 2 * n] = -u_inf
        # task velocity and acceleration rows (ERRATA 5); relaxed (huge b) in the fallback
        r0 = 2 + 2 * n
        a[r0:r0 + 4, :n] = ju
        a[r0 + 4:r0 + 8, :n] = -ju
        a[r0 + 8:r0 + 12, :n] = ju
        a[r0 + 12:r0 + 16, :n] = -ju
        if with_task_rows:
            vmax, amax = self.limits.velocity, self.limits.acceleration
            pv = vu + dt * jdqu
            b[r0:r0 + 4] = (vmax - pv) / dt
            b[r0 + 4:r0 + 8] = (vmax + pv) / dt
            b[r0 + 8:r0 + 12] = amax - jdqu
            b[r0 + 12:r0 + 16] = amax + jdqu
        else:
            b[r0:r0 + 16] = 1e6
        if self.cone is not None:
            self.cone.fill(a[r0 + 16:], b[r0 + 16:], self.slosh, jdq[:2], jac[:2])
        p_data = self._p[self._p_rows, self._p_cols]
        a_data = a[self._a_rows, self._a_cols]
        t_qp = time.perf_counter()
        if self._solver is None:  # set up once (symbolic factorisation); then only data updates
            self._p_csc.data[:] = p_data
            self._a_csc.data[:] = a_data
            self._solver = self._cl.DefaultSolver(self._p_csc, self._q, self._a_csc, b,
                                                  self._cones, self._settings)
        else:
            self._solver.update(P=p_data, q=self._q, A=a_data, b=b)
        sol = self._solver.solve()
        self.last_qp_s = time.perf_counter() - t_qp
        status = str(sol.status)
        ok = status in ("Solved", "AlmostSolved")
        return ok, np.array(sol.x[:n]) if ok else None, (u_inf, u_sup), status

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
            c = self.cone.coefficients(self.slosh, fs0.jdot_qdot[:2] + fs0.jacobian[:2] @ u)
            bound = self.cone.bound(c)
            active = bound >= self.cone.alpha * (1.0 - 1e-3)
        self.q = self.q + dt * self.qd + 0.5 * dt * dt * u
        self.qd = self.qd + dt * u
        self.fs = self.robot.frame_state(self.q, self.qd)
        self.yaw = unwrap_near(self.fs.yaw, self.yaw)
        a_xy = (self.fs.velocity[:2] - fs0.velocity[:2]) / dt
        self.slosh = self.disc.phi @ self.slosh + np.outer(self.disc.gamma0, a_xy)
        return StepInfo(u=u, cone_active=active, solve_s=solve_s, fallback=fallback, bound=bound)
