"""Robot kinematics: the built-in IRB 140 against its DH table, Jacobians by finite differences."""

import numpy as np
import pytest

from slosh_cli.core.robot.model import RobotModel, Tool, rpy_matrix
from slosh_cli.errors import InputError, KinematicsError
from slosh_cli.io.robot_file import load_robot, parse_tool

# Standard DH in ABB joint values (ARTE robots/ABB/IRB140/parameters.m; reference/irb140-irc5.md)
DH_D = [0.352, 0, 0, 0.380, 0, 0.065]
DH_A = [0.070, 0.360, 0, 0, 0, 0]
DH_ALPHA = np.radians([-90, 0, -90, 90, -90, 0])
DH_OFFSET = np.radians([0, -90, 0, 0, 0, 180])


def dh_fk(q):
    T = np.eye(4)
    for i in range(6):
        th = q[i] + DH_OFFSET[i]
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(DH_ALPHA[i]), np.sin(DH_ALPHA[i])
        T = T @ np.array([[ct, -st * ca, st * sa, DH_A[i] * ct],
                          [st, ct * ca, -ct * sa, DH_A[i] * st],
                          [0, sa, ca, DH_D[i]], [0, 0, 0, 1]])
    return T


@pytest.fixture(scope="module")
def irb140():
    return load_robot("irb140")


def random_q(robot, rng, n):
    lim = robot.limits
    return rng.uniform(lim.q_min * 0.9, lim.q_max * 0.9, size=(n, robot.nq))


def test_home_pose_matches_abb(irb140):
    fs = irb140.frame_state(np.zeros(6))
    assert np.allclose(fs.position, [0.515, 0.0, 0.712], atol=1e-12)
    assert np.allclose(fs.rotation[:, 2], [1, 0, 0], atol=1e-12)  # tool0 z along base +x


def test_pose_matches_dh_table_at_random_q(irb140, rng):
    qs = random_q(irb140, rng, 50)
    # DH's last frame and tool0 differ by a constant rotation: calibrate it at q = 0
    r_off = dh_fk(np.zeros(6))[:3, :3].T @ irb140.frame_state(np.zeros(6)).rotation
    for q in qs:
        fs = irb140.frame_state(q)
        T = dh_fk(q)
        assert np.allclose(fs.position, T[:3, 3], atol=1e-10)
        assert np.allclose(fs.rotation, T[:3, :3] @ r_off, atol=1e-10)


def test_limits_from_reference(irb140):
    lim = irb140.limits
    assert np.allclose(np.degrees(lim.q_min), [-180, -90, -230, -200, -115, -400])
    assert np.allclose(np.degrees(lim.q_max), [180, 110, 50, 200, 115, 400])
    assert np.allclose(np.degrees(lim.v_max), [200, 200, 260, 360, 360, 450])


def _log_so3(r):
    c = np.clip((np.trace(r) - 1) / 2, -1, 1)
    th = np.arccos(c)
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return w * (0.5 if th < 1e-12 else th / (2 * np.sin(th)))


def test_jacobian_matches_finite_differences(rng):
    robot = load_robot("irb140", Tool((0.02, -0.01, 0.1), (180, 0, 30)))
    h = 1e-6
    for q in random_q(robot, rng, 10):
        fs = robot.frame_state(q)
        num = np.zeros((6, 6))
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            p1, p0 = robot.frame_state(q + dq), robot.frame_state(q - dq)
            num[:3, i] = (p1.position - p0.position) / (2 * h)
            num[3:, i] = _log_so3(p1.rotation @ p0.rotation.T) / (2 * h)
        assert np.allclose(fs.jacobian, num, atol=1e-7)


def test_jdot_qdot_matches_finite_differences(rng):
    robot = load_robot("irb140", Tool((0.0, 0.0, 0.1), (180, 0, 0)))
    h = 1e-6
    for q in random_q(robot, rng, 10):
        v = rng.normal(size=6)
        fs = robot.frame_state(q, v)
        # d/dt (J(q) v) along q(t) = q + t v, v constant
        jp = robot.frame_state(q + h * v).jacobian @ v
        jm = robot.frame_state(q - h * v).jacobian @ v
        num = (jp - jm) / (2 * h)
        # pinocchio's classical acceleration also contains omega x v for the linear part, which
        # is exactly the time derivative of the world-frame point velocity: compare directly
        assert np.allclose(fs.jdot_qdot, num, atol=1e-6)


def test_tool_makes_the_sample_start_upright():
    robot = load_robot("irb140", parse_tool("0,0,0.10,180,0,0"))
    fs = robot.frame_state(np.radians([0, 20, 10, 0, 60, 0]))
    assert fs.tilt < 1e-12
    assert np.allclose(fs.rotation[:, 2], [0, 0, 1], atol=1e-12)


def test_rpy_convention():
    # URDF: R = Rz(y) Ry(p) Rx(r)
    r = rpy_matrix(np.radians([90, 0, 0]))
    assert np.allclose(r @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    r = rpy_matrix(np.radians([0, 0, 90]))
    assert np.allclose(r @ [1, 0, 0], [0, 1, 0], atol=1e-15)


def test_bad_robot_inputs(tmp_path):
    with pytest.raises(InputError, match="unknown robot"):
        load_robot("irb9999")
    urdf = tmp_path / "r.urdf"
    urdf.write_text("<robot name='x'><link name='a'/></robot>")
    with pytest.raises(InputError, match="flange"):
        load_robot(str(urdf))
    from importlib import resources
    xml = resources.files("slosh_cli.robots").joinpath("irb140.urdf").read_text()
    with pytest.raises(KinematicsError, match="no frame 'nope'.*tool0"):
        RobotModel(xml, "nope")
    with pytest.raises(InputError, match="3 or 6 numbers"):
        parse_tool("1,2")
    with pytest.raises(InputError, match="x,y,z"):
        parse_tool("a,b,c")
