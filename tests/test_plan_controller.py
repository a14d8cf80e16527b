"""One QP cycle: upright equality, cone, fallback and the infeasible case."""

import numpy as np
import pytest

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.paths import TaskLimits
from slosh_cli.core.reactive.controller import Controller, ControllerConfig
from slosh_cli.core.robot.model import Tool
from slosh_cli.errors import InfeasibleError
from slosh_cli.io.robot_file import load_robot

Q0 = np.radians([0, 20, 10, 0, 60, 0])


@pytest.fixture(scope="module")
def robot():
    return load_robot("irb140", Tool((0, 0, 0.1), (180, 0, 0)))


def _limits():
    return TaskLimits.from_scalars(1.0, 5.0, 100.0, np.radians(90), np.radians(360))


@pytest.mark.parametrize("cone", ["envelope", "tight"])
def test_step_keeps_upright_and_respects_the_cone(robot, cone):
    alpha = np.radians(5)
    ctrl = Controller(robot, LiquidModel(22.7, 0.008), _limits(), ControllerConfig(0.004, alpha, cone), Q0)
    x0 = ctrl.task_position()
    for k in range(60):  # ask for a violent jump sideways: the cone must hold it back
        ref = x0 + np.array([0.0, 0.05, 0.0, 0.0])
        info = ctrl.step(ref, np.array([0.0, 2.0, 0.0, 0.0]))
        assert info.bound <= alpha * (1 + 1e-5)
        assert np.degrees(ctrl.tilt) < 1e-3
        assert np.linalg.norm(ctrl.fs.velocity[3:5]) < 1e-6  # world x/y angular velocity
    assert info.cone_active


def test_infeasible_cone_raises_instead_of_breaking_the_limit(robot):
    alpha = np.radians(2)
    ctrl = Controller(robot, LiquidModel(22.7, 0.008), _limits(), ControllerConfig(0.004, alpha), Q0)
    ctrl.slosh = np.array([[2 * alpha, 0.0], [0.0, 0.0]])  # already twice over the limit
    with pytest.raises(InfeasibleError, match="infeasible"):
        ctrl.step(ctrl.task_position(), np.zeros(4))


def test_infeasible_task_rows_fall_back_and_keep_the_hard_constraints(robot):
    """Task limits the current motion already breaks (centripetal J-dot q-dot > the acceleration
    limit): the QP without the task rows is used, counted as a fallback; upright and joint
    bounds still hold."""
    tiny = TaskLimits.from_scalars(1.0, 1e-3, 100.0, np.radians(90), np.radians(360))
    ctrl = Controller(robot, LiquidModel(22.7, 0.008), tiny, ControllerConfig(0.004, np.radians(10)), Q0)
    ctrl.qd = np.radians([60.0, 0, 0, 0, 0, -60.0])  # swinging about the base axis
    ctrl.fs = robot.frame_state(ctrl.q, ctrl.qd)
    info = ctrl.step(ctrl.task_position(), ctrl.task_velocity())
    assert info.fallback
    assert np.linalg.norm(ctrl.fs.velocity[3:5]) < 1e-6
    assert np.all(np.abs(info.u) <= robot.limits.a_max + 1e-9)


def test_an_infeasible_cycle_is_said_with_its_place_on_the_path(monkeypatch, tmp_path):
    """The QP's own message names only the joints; the plan's error adds the time, the waypoint
    being approached and the container's position (one line, no output written)."""
    from pathlib import Path

    from conftest import invoke

    DATA = Path(__file__).resolve().parents[1] / "data"

    calls = {"n": 0}
    real_step = Controller.step

    def failing_step(self, ref_pos, ref_vel):
        calls["n"] += 1
        if calls["n"] == 300:
            raise InfeasibleError("the controller's QP is infeasible (test)")
        return real_step(self, ref_pos, ref_vel)

    monkeypatch.setattr(Controller, "step", failing_step)
    out = tmp_path / "t.csv"
    res = invoke("plan", DATA / "sample_path.yaml", "--method", "reactive", "-o", out, "--quiet")
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.exit_code in (1, 2) and len(lines) == 1, res.output
    assert lines[0].startswith(f"error: {DATA / 'sample_path.yaml'}: at t = 1.196 s, on the way to waypoint 1"), lines[0]
    assert "QP is infeasible (test)" in lines[0] and not out.exists()
