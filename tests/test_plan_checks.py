"""The last check of a plan (core/reactive/checks.py) and the exit codes it leads to.

A joint limit broken by the planned trajectory is a bug (the controller's QP enforces the joint
limits by construction): InternalCheckError, exit 3. An angle limit the plan cannot keep is a
failed request: InfeasibleError, exit 2. Each case breaks one quantity of a real plan by a
stated amount and checks that exactly that is reported; nothing is written.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import invoke

from slosh_cli.core.plan_run import PlanRun, RunOptions, run_plan
from slosh_cli.core.reactive.checks import check_plan
from slosh_cli.errors import InfeasibleError, InternalCheckError
from slosh_cli.io.path_file import read_path

STRAIGHT = Path(__file__).resolve().parents[1] / "bench" / "paths" / "straight.yaml"
ALPHA_DEG = 10.0


@pytest.fixture(scope="module")
def planned():
    spec = read_path(STRAIGHT, alpha_lim_deg=ALPHA_DEG)
    return spec, run_plan(spec, RunOptions()).plan


def _check(spec, res):
    check_plan(res, spec.robot.limits, spec.dt, spec.alpha_lim, [w.name for w in spec.waypoints])


def _with_joints(res, q=None, qd=None):
    traj = dataclasses.replace(res.trajectory, **{k: v for k, v in (("q", q), ("qd", qd))
                                                  if v is not None})
    return dataclasses.replace(res, trajectory=traj)


def test_the_plan_itself_passes(planned):
    spec, res = planned
    _check(spec, res)


def test_a_joint_out_of_range_is_an_internal_error(planned):
    spec, res = planned
    q = res.trajectory.q.copy()
    q[len(q) // 2, 0] = spec.robot.limits.q_max[0] + 1e-6  # 1 urad beyond: above the 1e-9 slack
    with pytest.raises(InternalCheckError, match="range"):
        _check(spec, _with_joints(res, q=q))


def test_a_joint_velocity_above_its_limit_is_an_internal_error(planned):
    spec, res = planned
    qd = res.trajectory.qd.copy()
    k = int(np.argmax(np.abs(qd[:, 0])))
    qd[k, 0] = np.sign(qd[k, 0]) * spec.robot.limits.v_max[0] * (1 + 1e-4)
    with pytest.raises(InternalCheckError, match="velocity"):
        _check(spec, _with_joints(res, qd=qd))


def test_a_joint_acceleration_above_its_limit_is_an_internal_error(planned):
    spec, res = planned
    lim = spec.robot.limits
    qd = res.trajectory.qd.copy()
    # at rest at the start: one velocity step of twice a_max dt, still far below v_max
    qd[1, 0] = qd[0, 0] + 2 * lim.a_max[0] * spec.dt
    assert abs(qd[1, 0]) < lim.v_max[0]
    with pytest.raises(InternalCheckError, match="acceleration"):
        _check(spec, _with_joints(res, qd=qd))


def test_an_angle_above_the_limit_stays_a_failed_request(planned):
    spec, res = planned
    worse = dataclasses.replace(res, alpha_max=math.radians(ALPHA_DEG) * 1.01)
    with pytest.raises(InfeasibleError) as exc:
        _check(spec, worse)
    assert not isinstance(exc.value, InternalCheckError)


def test_the_plan_result_is_frozen(planned):
    _, res = planned
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.motion_time = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.stops[0].arrived = False


def test_cli_exits_3_on_an_internal_check_and_writes_nothing(tmp_path, monkeypatch):
    """A planner bug simulated: the trajectory it returns has its joint velocities scaled to
    1 % above the largest one's limit."""
    from slosh_cli.core import plan_run

    real = plan_run.run_plan

    def buggy(problem, opts):
        run = real(problem, opts)
        qd = run.plan.trajectory.qd
        ratio = np.max(np.abs(qd) / problem.robot.limits.v_max)
        return PlanRun(_with_joints(run.plan, qd=qd * (1.01 / ratio)), run.reference)

    monkeypatch.setattr(plan_run, "run_plan", buggy)
    out, mod = tmp_path / "t.csv", tmp_path / "t.mod"
    r = invoke("plan", STRAIGHT, "--alpha-lim", ALPHA_DEG, "-o", out, "--rapid", mod, "--quiet")
    assert r.exit_code == 3
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: internal error: ")
    assert "joint velocity limit" in lines[0] and "Traceback" not in r.stderr
    assert r.stdout == ""
    assert not out.exists() and not mod.exists()


def test_a_robot_name_that_is_not_built_in_names_the_line(tmp_path):
    """A 300-character robot name gave 'File name too long' without the file, line or field."""
    import yaml

    from conftest import invoke

    sample = Path(__file__).resolve().parents[1] / "data" / "sample_path.yaml"
    doc = yaml.safe_load(sample.read_text())
    for name in ("a" * 300, "irb1400", "robot.urdf"):
        doc["robot"] = name
        p = tmp_path / "p.yaml"
        p.write_text(yaml.safe_dump(doc))
        r = invoke("plan", p, "-o", tmp_path / "o.csv")
        assert r.exit_code == 2 and "field 'robot'" in r.stderr and "not a built-in robot" in r.stderr
        assert "{urdf: FILE, flange: FRAME}" in r.stderr


@pytest.mark.parametrize("name, says", [
    ("wrist_turn_blocked", "joint 6 turned the other way round"),
    ("behind_joint1_limit", "blocked by the limit of joint 1"),
])
def test_a_waypoint_a_joint_limit_blocks_is_not_called_out_of_reach(name, says, tmp_path):
    """Two independent tester's paths: joint 6 at 360 deg asked to turn on by 90 deg, and a
    waypoint behind the robot whose straight line crosses joint 1's range. Both were refused
    as "out of reach ... 0.2 mm / 150 mm away", though both poses are reachable; the message
    now names the joint and what to do."""
    from conftest import invoke

    path = Path(__file__).resolve().parent / "data" / "paths" / f"{name}.yaml"
    r = invoke("plan", path, "-o", tmp_path / "o.csv")
    assert r.exit_code == 2 and says in r.stderr and "out of reach" not in r.stderr
    assert "a waypoint in between" in r.stderr
