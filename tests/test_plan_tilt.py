"""`slosh plan --orientation tilt`: arrival without overshoot, joint limits, the tilt limit,
alpha_rel within the limit by an independent pendulum (tests/reference_plan_tilt.py), the CSV's
orientation columns against the joints' forward kinematics; and the pieces it is built of."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from reference_plan_tilt import alpha_rel_from_poses
from slosh_cli.cli.main import main
from slosh_cli.core.tilt_plan.orientation import axes_from_tangents, tilt_rotations
from slosh_cli.io.robot_file import load_robot
from slosh_cli.io.traj_csv import matrix_quaternions, read_trajectory
from slosh_cli.core.robot.model import Tool

ROOT = Path(__file__).resolve().parents[1]
STRAIGHT = ROOT / "bench" / "paths" / "straight.yaml"
ALPHA_DEG = 5.0


def run(args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def tilted(tmp_path_factory):
    d = tmp_path_factory.mktemp("tilt")
    out, mod = d / "traj.csv", d / "traj.mod"
    r = run(["plan", STRAIGHT, "--alpha-lim", ALPHA_DEG, "--orientation", "tilt", "-o", out,
             "--rapid", mod, "--json", "--quiet"])
    return r, out, mod


@pytest.mark.slow
def test_tilt_plan_arrives_without_overshoot(tilted):
    r, out, _ = tilted
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout)
    target = np.array(yaml.safe_load(STRAIGHT.read_text())["waypoints"][-1]["xyz"])
    tf = read_trajectory(out)
    pos = tf.traj.position
    k = int(np.searchsorted(tf.traj.t, summary["motion_time_s"] - 1e-9))
    # at rest on the stop within 1 mm from the arrival on, no excursion beyond it
    assert np.all(np.linalg.norm(pos[k:] - target, axis=1) <= 1e-3)
    d = target - pos[0]
    assert np.max((pos - target) @ (d / np.linalg.norm(d))) <= 1e-6
    assert summary["stops"][0]["arrived"]


@pytest.mark.slow
def test_tilt_plan_keeps_joint_and_tilt_limits(tilted):
    _, out, _ = tilted
    tf = read_trajectory(out)
    robot = load_robot("irb140", Tool((0, 0, 0.1), (180, 0, 0)))
    lim = robot.limits
    q, dt = tf.traj.q, float(tf.traj.t[1] - tf.traj.t[0])
    assert np.all(q >= lim.q_min) and np.all(q <= lim.q_max)
    qd = np.gradient(q, dt, axis=0)           # from the joints, not the written qd
    assert np.all(np.abs(qd) <= lim.v_max * (1 + 1e-3))
    assert np.all(np.abs(np.diff(qd, axis=0)) <= lim.a_max * dt * 1.02)
    _, rot = robot.positions(q)
    tilt = np.degrees(np.arccos(np.clip(rot[:, 2, 2], -1, 1)))
    assert tilt.max() <= 30.0 + 1e-6
    assert tilt.max() > ALPHA_DEG          # it does tilt: beyond what upright would allow
    assert tilt[-1] < 1e-6                 # upright at the end


@pytest.mark.slow
def test_tilt_plan_alpha_rel_within_limit_by_independent_pendulum(tilted):
    _, out, _ = tilted
    tf = read_trajectory(out)
    robot = load_robot("irb140", Tool((0, 0, 0.1), (180, 0, 0)))
    pos, rot = robot.positions(tf.traj.q)
    quat = matrix_quaternions(rot)
    # 2 s after the end: the free oscillation after arrival counts too
    _, alpha, _ = alpha_rel_from_poses(tf.traj.t, pos, quat, 22.7, 0.008,
                                       t_end=tf.traj.t[-1] + 2.0)
    assert np.degrees(alpha.max()) <= ALPHA_DEG * 1.005
    # against the upright container the same motion would spill: the tilt is what keeps it in
    up = np.tile([1.0, 0, 0, 0], (len(pos), 1))
    _, alpha_up, _ = alpha_rel_from_poses(tf.traj.t, pos, up, 22.7, 0.008)
    assert np.degrees(alpha_up.max()) > 1.5 * ALPHA_DEG


@pytest.mark.slow
def test_tilt_csv_orientation_matches_forward_kinematics(tilted):
    _, out, mod = tilted
    tf = read_trajectory(out)
    assert tf.columns.get("qw") == "qw" and tf.traj.rotation is not None
    robot = load_robot("irb140", Tool((0, 0, 0.1), (180, 0, 0)))
    pos, rot = robot.positions(tf.traj.q)
    assert np.max(np.abs(tf.traj.rotation - rot)) <= 1e-6
    assert np.max(np.abs(tf.traj.position - pos)) <= 1e-6
    assert "MoveAbsJ" in mod.read_text()


def test_tilt_refuses_a_joint_limit_it_cannot_keep():
    from slosh_cli.core.tilt_plan.planner import TiltOptions, plan_tilt
    from slosh_cli.errors import InfeasibleError
    from slosh_cli.io.path_file import read_path

    spec = read_path(STRAIGHT, alpha_lim_deg=10)
    robot = load_robot("irb140", Tool((0, 0, 0.1), (180, 0, 0)),
                       acc_limits_deg=[50, 50, 50, 100, 100, 150])   # 10x below the default
    # one round: no slowing down allowed, so the joint limit is what it must report
    with pytest.raises(InfeasibleError, match=r"joint \d's acceleration limit is exceeded"):
        plan_tilt(robot, spec.q0, spec.waypoints, spec.limits, spec.liquid,
                  TiltOptions(dt=spec.dt, alpha_lim=spec.alpha_lim, iterations=1,
                              wrist_share=8.0))


def test_tilt_deg_key_is_validated(tmp_path):
    doc = yaml.safe_load(STRAIGHT.read_text())
    doc["limits"]["tilt_deg"] = 95
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(doc))
    r = run(["plan", p, "--orientation", "tilt", "-o", tmp_path / "t.csv"])
    assert r.exit_code == 2 and "tilt_deg" in r.stderr


@settings(max_examples=50, deadline=None)
@given(st.floats(-0.7, 0.7), st.floats(-0.7, 0.7), st.floats(-math.pi, math.pi))
def test_tilt_rotation_has_the_axis_and_keeps_the_heading(cx, cy, yaw):
    c = np.array([[cx, cy]])
    z = axes_from_tangents(c)
    r = tilt_rotations(z, np.array([yaw]))
    assert np.allclose(r[0] @ r[0].T, np.eye(3), atol=1e-12)
    assert np.allclose(r[0][:, 2], z[0], atol=1e-12)
    # minimal rotation: the rotation from upright is about a horizontal axis, so the frame's
    # x axis projected on the horizontal keeps the heading when the tilt is along it
    if abs(cy) < 1e-12 and abs(yaw) < 1e-12:
        assert abs(r[0][1, 0]) < 1e-12


@settings(max_examples=50, deadline=None)
@given(st.floats(-1.2, 1.2), st.floats(-1.2, 1.2))
def test_axes_from_tilt_vectors_inverts_axis_tilt_vectors(ex, ey):
    from slosh_cli.core.certify.orientation import axis_tilt_vectors
    from slosh_cli.core.tilt_plan.orientation import axes_from_tilt_vectors

    e = np.array([[ex, ey]])
    z = axes_from_tilt_vectors(e)
    assert abs(np.linalg.norm(z[0]) - 1.0) < 1e-12
    tilt = np.arctan2(np.hypot(z[0, 0], z[0, 1]), z[0, 2])   # (arccos loses small angles)
    assert tilt == pytest.approx(np.hypot(ex, ey), abs=1e-12)  # the tilt angle is |e|
    assert np.allclose(axis_tilt_vectors(z), e, atol=1e-12)


def test_the_tilt_plan_does_not_jump_with_the_rounding_of_its_input():
    """The segment QP's optimum is unique, so a change of the problem at the rounding level
    gives the same plan (the LP before it returned another vertex of its optimal face, and the
    planner's rounds then made another plan: straight at 10 deg 0.984 s or 1.024 s with the
    pendulum computed in another order of the same operations). Here: the liquid's natural
    frequency changed by 1e-12."""
    from dataclasses import replace as dc_replace

    from slosh_cli.cli.plan_tilt import tilt_options
    from slosh_cli.core.tilt_plan.planner import plan_tilt
    from slosh_cli.io.path_file import read_path

    spec = read_path(STRAIGHT, alpha_lim_deg=10)
    plans = [plan_tilt(spec.robot, spec.q0, spec.waypoints, spec.limits, liquid,
                       tilt_options(spec))
             for liquid in (spec.liquid, dc_replace(spec.liquid,
                                                     omega_n=spec.liquid.omega_n * (1 + 1e-12)))]
    assert plans[0].motion_time == plans[1].motion_time
    assert plans[0].iterations == plans[1].iterations
    assert np.max(np.abs(plans[0].q - plans[1].q)) <= 1e-6


# --- --orientation tilt keeps the upright plan where that is faster (core/tilt_plan/fastest.py)

SMALL_PATH = """robot: irb140
tool: {xyz: [0, 0, 0.10], rpy_deg: [180, 0, 0]}
start_deg: [0, 20, 10, 0, 60, 0]
waypoints:
  - {xyz: [0.45, -0.15, 0.40]}
limits: {velocity: 1.0, acceleration: 3.0, jerk: 100.0, yaw_velocity_deg: 90, yaw_acceleration_deg: 360}
sample_time: 0.004
liquid: {omega_n: 22.7, xi: 0.008}
alpha_lim_deg: 10
"""


def test_the_tilt_plan_gives_up_when_it_cannot_beat_its_cap():
    """TiltOptions.time_cap: a cap below what the task limits allow raises NotFaster before any
    LP is solved (the segment search never looks beyond what is left of the cap)."""
    from slosh_cli.core.tilt_plan import segment_qp
    from slosh_cli.core.tilt_plan.planner import NotFaster, TiltOptions, plan_tilt
    from slosh_cli.io.path_file import read_path

    spec = read_path(STRAIGHT, alpha_lim_deg=10)
    calls = []
    solve = segment_qp.solve_segment
    segment_qp.solve_segment = lambda *a, **k: calls.append(1) or solve(*a, **k)
    try:
        with pytest.raises(NotFaster, match="cannot arrive before 0.500 s"):
            plan_tilt(spec.robot, spec.q0, spec.waypoints, spec.limits, spec.liquid,
                      TiltOptions(dt=spec.dt, alpha_lim=spec.alpha_lim, time_cap=0.5))
    finally:
        segment_qp.solve_segment = solve
    assert calls == []      # 0.5 s is below the 0.7 s the velocity and acceleration need


def test_orientation_tilt_keeps_the_upright_plan_when_that_is_faster(tmp_path, monkeypatch):
    """The upright plan that wins is written with the orientation columns (the joints' forward
    kinematics), says so in the CSV and the JSON, and verifies."""
    from slosh_cli.core.tilt_plan import fastest
    from slosh_cli.core.tilt_plan.planner import NotFaster

    def not_faster(*args, **kwargs):
        raise NotFaster(f"cannot arrive before {args[5].time_cap:.3f} s")

    monkeypatch.setattr(fastest, "plan_tilt", not_faster)
    monkeypatch.setattr(fastest, "plan_flat", not_faster)
    p = tmp_path / "path.yaml"
    p.write_text(SMALL_PATH)
    out = tmp_path / "traj.csv"
    r = run(["plan", p, "--orientation", "tilt", "-o", out, "--json", "--quiet"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["orientation"] == "tilt" and doc["plan_orientation"] == "upright"
    assert doc["upright_motion_time_s"] == doc["motion_time_s"]
    assert "flat reference: cannot arrive before" in doc["tilt_plan_note"]
    assert "tilt QP: cannot arrive before" in doc["tilt_plan_note"]
    assert ("# orientation: tilt (the upright plan is kept: flat reference: cannot arrive before"
            in out.read_text())
    tf = read_trajectory(out)
    assert tf.traj.rotation is not None
    robot = load_robot("irb140", Tool((0, 0, 0.1), (180, 0, 0)))
    _, rot = robot.positions(tf.traj.q)
    assert np.max(np.abs(tf.traj.rotation - rot)) <= 1e-6
    assert np.max(np.arccos(np.clip(rot[:, 2, 2], -1, 1))) <= np.radians(0.1)   # upright
    v = run(["verify", out, "--json"])
    assert v.exit_code == 0, v.output


def test_orientation_tilt_with_the_reactive_method_is_a_usage_error(tmp_path):
    p = tmp_path / "path.yaml"
    p.write_text(SMALL_PATH)
    out = tmp_path / "traj.csv"
    r = CliRunner().invoke(main, ["plan", str(p), "--orientation", "tilt", "--method", "reactive",
                                  "-o", str(out)])
    assert r.exit_code == 2 and "--method reactive" in r.stderr
    assert not out.exists()


def test_a_lift_from_a_start_off_its_column_by_rounding_is_not_slowed():
    """A start from the joints' kinematics is ~1e-8 m off the waypoint's column; the lift is
    still vertical: the vertical acceleration limit of a sideways move (VERTICAL_SHARE, 0.02 g)
    must not apply (it made the 0.15 m lift of lift_move_lower take 1.856 s). The jerk-limited
    rest-to-rest time of 0.15 m at 5 m/s^2 and 100 m/s^3 is 2 sqrt(d / a) + a / j = 0.396 s;
    the planner's joint rounds may lower the limits by a few per cent (0.416 s measured)."""
    from slosh_cli.core.tilt_plan.planner import TiltOptions, plan_tilt
    from slosh_cli.io.path_file import read_path

    spec = read_path(ROOT / "bench" / "paths" / "lift_move_lower.yaml", alpha_lim_deg=5)
    start = spec.robot.frame_state(spec.q0).position
    off = math.hypot(*(start[:2] - spec.waypoints[0].position[:2]))
    assert 0.0 < off < 1e-6          # the case this test is about
    tp = plan_tilt(spec.robot, spec.q0, spec.waypoints[:1], spec.limits, spec.liquid,
                   TiltOptions(dt=spec.dt, alpha_lim=spec.alpha_lim))
    assert tp.segment_times[0] <= 1.2 * 0.396, tp.segment_times


def test_a_joint_leaving_its_range_is_said_at_once():
    """A joint range the motion cannot keep is a kinematics error at once (the pose IK keeps
    the joints in range and says which pose it could not reach; a joint still out of range
    after the IK is refused the same way after one round), not rounds of slowing down and a
    message about the angle."""
    import dataclasses

    from slosh_cli.core.tilt_plan.planner import TiltOptions, plan_tilt
    from slosh_cli.errors import KinematicsError
    from slosh_cli.io.path_file import read_path

    spec = read_path(STRAIGHT, alpha_lim_deg=10)
    robot = load_robot("irb140", Tool((0, 0, 0.1), (180, 0, 0)))
    q_min, q_max = robot.limits.q_min.copy(), robot.limits.q_max.copy()
    q_min[0], q_max[0] = spec.q0[0] - 1e-3, spec.q0[0] + 1e-3   # joint 1 may hardly turn
    robot.limits = dataclasses.replace(robot.limits, q_min=q_min, q_max=q_max)
    rounds = []
    with pytest.raises(KinematicsError, match="out of its range|cannot be reached"):
        plan_tilt(robot, spec.q0, spec.waypoints, spec.limits, spec.liquid,
                  TiltOptions(dt=spec.dt, alpha_lim=spec.alpha_lim),
                  progress=lambda m: rounds.append(m) if m.endswith("acceleration") else None)
    assert len(rounds) <= 1


def test_stop_report_of_a_tilt_plan_counts_only_the_approach():
    """Two stops on one line: the second leg goes on in the approach direction of the first, which
    the report counted as the first stop's overshoot (135 mm on a fuzzed collinear path)."""
    from types import SimpleNamespace

    from slosh_cli.cli.plan_tilt import _stops

    t = np.arange(0, 2.0, 0.01)
    x = np.interp(t, [0, 0.8, 1.0, 1.8, 2.0], [0, 0.1, 0.1, 0.2, 0.2])
    x = x + np.where((t > 0.8) & (t < 0.9), 0.002 * np.sin((t - 0.8) * np.pi / 0.1), 0.0)
    pos = np.column_stack([x, 0 * t, 0 * t])
    plan = SimpleNamespace(t=t, position=pos, stop_samples={0: 90, 2: 199})
    wps = [SimpleNamespace(position=np.array(p), name=n) for p, n in
           (([0.1, 0, 0], "a"), ([0.15, 0, 0], "via"), ([0.2, 0, 0], "b"))]
    rep = _stops(plan, SimpleNamespace(waypoints=wps))
    assert rep[0]["overshoot_m"] == pytest.approx(0.002, abs=1e-4)   # the real one, not 0.1 m
    assert rep[1]["overshoot_m"] == pytest.approx(0.0, abs=1e-12)
