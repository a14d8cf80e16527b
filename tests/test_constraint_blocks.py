"""The QP's and the SOCP's constraint blocks, checked without solving: evaluated at a motion
integrated independently, each family's slack is what its constraint means physically."""

import numpy as np
import pytest

from slosh_cli.core.conic import margins, stack
from slosh_cli.core.liquid.cone import ConeKind
from slosh_cli.core.liquid.model import LiquidModel, simulate_linear
from slosh_cli.core.min_time import socp_blocks
from slosh_cli.core.min_time.segment import SegmentOptions, _segment, min_time_segment
from slosh_cli.core.min_time.socp import SegmentSocp
from slosh_cli.core.paths import TaskLimits
from slosh_cli.core.reactive.controller import (
    DW,
    UP,
    Controller,
    ControllerConfig,
    joint_rows,
    task_rows,
    upright_rows,
)
from slosh_cli.core.robot.model import Tool
from slosh_cli.io.robot_file import load_robot

GLASS = LiquidModel(22.7, 0.008)
DT = 0.004


@pytest.fixture(scope="module")
def robot():
    return load_robot("irb140", Tool((0, 0, 0.1), (180, 0, 0)))


@pytest.mark.parametrize("kind", ["envelope", "tight"])
def test_controller_blocks_mean_what_they_constrain(robot, kind):
    """At random joint accelerations u: the upright rows' slack is (w_des - w_next) / T, the
    task velocity rows' (v_max -+ v_next) / T, with w_next, v_next the container's velocities
    after integrating the step through the robot's kinematics (first order in T); the joint rows'
    slack is the distance to the joint bounds; the cone rows hold exactly when the cone's bound
    of the free oscillation after the step is <= alpha."""
    lim = TaskLimits.from_scalars(1.0, 5.0, 100.0, np.radians(90), np.radians(360))
    alpha = np.radians(5.0)
    ctrl = Controller(robot, GLASS, lim, ControllerConfig(DT, alpha, kind),
                      np.radians([0, 20, 10, 0, 60, 0]))
    ctrl.qd = np.radians([20.0, -10, 15, 5, -10, 30])
    ctrl.fs = robot.frame_state(ctrl.q, ctrl.qd)
    ctrl.slosh = np.array([[0.03, -0.01], [0.2, 0.4]])
    qp = ctrl.build(ctrl.task_position(), ctrl.task_velocity())
    n, nx = robot.nq, qp.p.shape[0]
    fs = ctrl.fs
    up = upright_rows(fs, ctrl.qd, DT, ctrl.cfg.tilt_time_constant, nx)
    jr = joint_rows(qp.u_inf, qp.u_sup, nx)
    tr = task_rows(fs.jacobian[UP], fs.jacobian[UP] @ ctrl.qd + DT * fs.jdot_qdot[UP],
                   fs.jdot_qdot[UP], lim, DT, nx)
    cone = ctrl.cone.rows(ctrl.slosh, fs.jdot_qdot[:2], fs.jacobian[:2])
    whole = stack([up, jr, tr, cone])
    np.testing.assert_array_equal(whole.a, qp.rows.a)
    np.testing.assert_array_equal(whole.b, qp.rows.b)
    rng = np.random.default_rng(4)
    zc = fs.rotation[:, 2]
    w_des = np.array([zc[1], -zc[0]]) / ctrl.cfg.tilt_time_constant
    for _ in range(5):
        u = rng.normal(scale=2.0, size=n)
        q1 = ctrl.q + DT * ctrl.qd + 0.5 * DT * DT * u
        qd1 = ctrl.qd + DT * u
        v1 = robot.frame_state(q1, qd1).velocity
        x = np.concatenate([u, np.zeros(nx - n)])
        # first order in T: the velocities after the step to O(T^2) / T = O(T)
        np.testing.assert_allclose((up.b - up.a @ x) * DT, w_des - v1[DW], atol=20 * DT * DT)
        s_task = (tr.b - tr.a @ x)[:8] * DT
        vmax = lim.velocity
        np.testing.assert_allclose(s_task, np.concatenate([vmax - v1[UP], vmax + v1[UP]]),
                                   atol=20 * DT * DT)
        np.testing.assert_allclose(jr.b - jr.a @ x, np.concatenate([qp.u_sup - u, u - qp.u_inf]),
                                   atol=1e-12)
        c = ctrl.cone.coefficients(ctrl.slosh, fs.jdot_qdot[:2] + fs.jacobian[:2] @ u)
        x[n:] = ctrl.cone.kind.aux(c)
        holds = np.min(margins(cone.b - cone.a @ x, cone.cones)) >= -1e-12
        assert holds == (ctrl.cone.bound(c) <= alpha)


def test_socp_families_at_an_exact_rollout():
    """A minimum-time solution rolled out exactly (position, velocity and the slosh state of
    every sample): the dynamics equalities hold to rounding, the tilt cones' slack
    is alpha - |tau_k|, the free-oscillation cones hold, and with a smaller limit exactly the
    samples above it break."""
    p0, p1 = [0.4, 0.0, 0.3], [0.45, 0.3, 0.3]
    lim = np.radians(8.0)
    opts = SegmentOptions(jerk=100.0, sample_bound="tight")
    r = min_time_segment(p0, p1, GLASS, 1.0, 3.0, lim, DT, opts)
    n = r.n
    acc = r.acceleration[:-1]
    st = simulate_linear(GLASS, r.t, r.acceleration[:, :2], hold="zoh")   # (n+1, 2, 2)
    seg = _segment(p0, p1, GLASS, 1.0, 3.0, lim, DT, opts)
    lay, fams = SegmentSocp(seg).families(n)
    x = np.zeros(lay.nvar)
    k3 = np.arange(n + 1)[:, None]
    x[lay.a(np.arange(n)[:, None], np.arange(3))] = acc
    x[lay.v(k3, np.arange(3))] = r.velocity
    x[lay.p(k3, np.arange(3))] = r.position
    for j, (m, ax) in enumerate([(0, 0), (1, 0), (0, 1), (1, 1)]):
        x[lay.s(0, np.arange(n + 1), j)] = st[:, m, ax]
    c = np.stack([st[1:, 0, :], (st[1:, 1, :] + GLASS.xi * GLASS.omega_n * st[1:, 0, :])
                  / GLASS.omega_d], axis=-1)
    x[lay.aux[0]:lay.aux[0] + 2 * n] = ConeKind.TIGHT.aux(c).reshape(-1)
    slack = {name: blk.b - blk.a @ x for name, blk in fams.items()}
    for name in ("initial slosh", "dynamics"):  # the rollout is these recurrences
        assert np.max(np.abs(slack[name])) <= 1e-12, name
    # the solver's arrival, checked to the feasibility tolerance of min_time_segment
    assert np.max(np.abs(slack["boundary"])) <= 1e-6
    tilt = np.linalg.norm(st[1:, 0, :], axis=1)
    np.testing.assert_allclose(margins(slack["tilt cones 0"], fams["tilt cones 0"].cones),
                               lim - tilt, atol=1e-12)
    assert np.min(margins(slack["free cones 0"], fams["free cones 0"].cones)) >= -1e-6 * lim
    assert np.min(margins(slack["jerk"], fams["jerk"].cones)) >= -1e-6
    # the tilt family for a smaller limit: negative exactly where the tilt exceeds it
    small = 0.8 * float(tilt.max())
    blk = socp_blocks.tilt_cones(lay, 0, small, [[] for _ in range(n)])
    broken = margins(blk.b - blk.a @ x, blk.cones) < 0
    np.testing.assert_array_equal(broken, tilt > small)
    assert broken.any()
