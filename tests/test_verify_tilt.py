"""verify on tilted and turning containers: alpha_rel, the angle between the liquid surface and
the container's axis (docs/tilt.md), against independent references — a static tilt, the
solve_ivp reference of tests/reference_tilt.py (joint files through the IRB 140's DH table), and
MuJoCo's ball-joint pendulum hanging from a turning container (slow)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import invoke
from reference_tilt import (
    container_poses,
    pieces_from_accelerations,
    pieces_from_positions,
    tilted_reference_max,
)
from scipy.spatial.transform import Rotation

from slosh_cli.core.certify.orientation import (
    axis_tilt_vector_dd,
    axis_tilt_vectors,
    container_orientation,
)
from slosh_cli.core.certify.verify import certify
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import InputError
from slosh_cli.io.traj_csv import read_trajectory, write_trajectory

TOOL = "0,0,0.10,180,0,0"
BELOW_TOL = 1e-5          # rad: the certificate may be below the reference by the reference's error
LOOSE = 1.01              # at most 1 % above the reference on these cases
Q_UP = np.radians([0, 20, 10, 0, 60, 0])   # the IRB 140 holding the container upright (tool above)


def _still(n=200, dt=0.004):
    t = np.arange(n) * dt
    return t, Trajectory(t=t, position=np.tile([0.5, 0.0, 0.4], (n, 1)))


@pytest.mark.parametrize("theta_deg, axis", [(0.5, [1, 0, 0]), (15.0, [0, 1, 0]),
                                             (20.0, [1, 1, 0]), (60.0, [-1, 0.3, 0.2])])
def test_a_static_tilt_with_the_liquid_at_rest_reads_the_tilt(glass, theta_deg, axis):
    t, traj = _still()
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    r = Rotation.from_rotvec(axis * math.radians(theta_deg)).as_matrix()
    tilt = math.atan2(math.hypot(r[0, 2], r[1, 2]), r[2, 2])   # a rotation axis with z: less tilt
    cert = certify(traj, glass, None, rotations=np.tile(r, (t.size, 1, 1)))
    assert cert.relative and cert.ends_at_rest
    for m in (cert.linear, cert.nonlinear):
        assert m.alpha_max == pytest.approx(tilt, abs=1e-12)
        assert np.allclose(m.alpha, tilt, atol=1e-12)
    assert cert.max_tilt == pytest.approx(tilt, abs=1e-12)


def test_an_upright_still_orientation_takes_the_upright_path_bit_for_bit(glass):
    t = np.arange(0, 1.0, 0.004)
    s = np.clip(t / 0.6, 0, 1)
    pos = np.stack([0.3 * (10 * s**3 - 15 * s**4 + 6 * s**5), 0 * t, 0 * t + 0.4], axis=1)
    traj = Trajectory(t=t, position=pos)
    plain = certify(traj, glass, None)
    with_rot = certify(traj, glass, None, rotations=np.tile(np.eye(3), (t.size, 1, 1)))
    assert not with_rot.relative
    for name in ("linear", "nonlinear"):
        assert with_rot.models[name].alpha_max == plain.models[name].alpha_max
        assert np.array_equal(with_rot.models[name].alpha, plain.models[name].alpha)


def test_the_axis_tilt_vectors_second_derivative_against_finite_differences(rng):
    for _ in range(20):
        z0 = Rotation.random(random_state=rng.integers(1 << 31)).apply([0, 0, 1.0])
        if z0[2] < 0.2:
            continue
        w = rng.normal(size=3) * 2.0
        h = 1e-4

        def tau(s, z0=z0, w=w):
            return axis_tilt_vectors(Rotation.from_rotvec(w * s).apply(z0)[None])[0]

        fd = (tau(h) - 2 * tau(0.0) + tau(-h)) / h**2
        got = axis_tilt_vector_dd(z0[None], w[None])[0]
        assert got == pytest.approx(np.linalg.norm(fd), rel=1e-5, abs=1e-6)


def test_the_orientation_interpolation_is_slerp_and_holds_after_the_last_sample():
    t = np.array([0.0, 0.1, 0.3])
    r = Rotation.from_rotvec([[0, 0, 0], [0.2, 0, 0], [0.2, 0.3, 0.1]])
    orient = container_orientation(t, r.as_matrix())
    from scipy.spatial.transform import Slerp

    ts = np.array([0.0, 0.03, 0.1, 0.25, 0.3, 0.5])
    want = Slerp(t, r)(np.minimum(ts, 0.3)).as_matrix()
    assert np.allclose(orient.rotations_at(ts), want, atol=1e-12)
    assert np.allclose(orient.omega_at(np.array([0.35])), 0.0)


# -- the CSV contract: qw, qx, qy, qz

def _pose_file(path, t, pos, rot, meta=None):
    write_trajectory(path, Trajectory(t=t, position=pos, rotation=rot),
                     {"omega_n": 22.7, "xi": 0.008, **(meta or {})})
    return path


def test_quaternion_columns_round_trip_and_q_equals_minus_q(tmp_path):
    t, _ = _still(5)
    rot = Rotation.random(5, random_state=3).as_matrix()
    p = _pose_file(tmp_path / "q.csv", t, np.zeros((5, 3)), rot)
    assert "qw,qx,qy,qz" in p.read_text()
    assert np.allclose(read_trajectory(p).traj.rotation, rot, atol=1e-11)
    lines = p.read_text().splitlines()
    head = lines.index(next(x for x in lines if x.startswith("t_s")))
    cols = lines[head].split(",")
    k = cols.index("qw")
    row = lines[head + 2].split(",")
    row[k:k + 4] = [f"{-float(v):.12f}" for v in row[k:k + 4]]          # -q: the same rotation
    lines[head + 2] = ",".join(row)
    p.write_text("\n".join(lines) + "\n")
    assert np.allclose(read_trajectory(p).traj.rotation, rot, atol=1e-11)


def _csv(tmp_path, header, rows):
    p = tmp_path / "f.csv"
    p.write_text(header + "\n" + "\n".join(rows) + "\n")
    return p


def test_quaternion_norm_is_checked_with_the_line(tmp_path):
    hdr = "t_s,x_m,y_m,z_m,qw,qx,qy,qz"
    ok = _csv(tmp_path, hdr, ["0,0,0,0,1.0000005,0,0,0", "1,0,0,0,0,0.6,0.8,0"])
    rot = read_trajectory(ok).traj.rotation
    assert np.allclose(rot[0], np.eye(3), atol=1e-15)                 # normalised
    bad = _csv(tmp_path, hdr, ["0,0,0,0,1,0,0,0", "1,0,0,0,0.9,0,0,0"])
    with pytest.raises(InputError) as e:
        read_trajectory(bad)
    assert e.value.line == 3 and e.value.field == "qw" and "norm 0.9" in str(e.value)
    # a unit quaternion printed to 4 decimals is exact to its digits (norm 1 +- 1e-4): read
    q = np.array([np.cos(0.3), np.sin(0.3) * 0.6, np.sin(0.3) * 0.8, 0.0])
    four = _csv(tmp_path, hdr, ["0,0,0,0," + ",".join(f"{v:.4f}" for v in q),
                                "1,0,0,0," + ",".join(f"{v:.4f}" for v in q)])
    assert abs(np.linalg.norm(np.round(q, 4)) - 1) > 1e-6
    assert read_trajectory(four).traj.rotation.shape == (2, 3, 3)
    part = _csv(tmp_path, "t_s,x_m,y_m,z_m,qw,qx,qy", ["0,0,0,0,1,0,0", "1,0,0,0,1,0,0"])
    with pytest.raises(InputError, match="all of qw, qx, qy, qz; missing qz"):
        read_trajectory(part)
    with pytest.raises(InputError, match="unknown column 'qw_deg'"):
        read_trajectory(_csv(tmp_path, "t_s,x_m,y_m,z_m,qw_deg", ["0,0,0,0,1", "1,0,0,0,1"]))


# -- through the CLI: pose file and joint file, JSON fields

def _static_joint_file(path, dq5_deg, n=100):
    t = np.arange(n) * 0.004
    q = np.tile(Q_UP + np.radians([0, 0, 0, 0, dq5_deg, 0]), (n, 1))
    write_trajectory(path, Trajectory(t=t, q=q), {"robot": "irb140", "tool": TOOL,
                                                  "omega_n": 22.7, "xi": 0.008})
    return path, t, q


def test_static_tilt_through_the_cli_pose_file_and_joint_file(tmp_path):
    theta = 15.0
    t, _ = _still(100)
    rot = np.tile(Rotation.from_euler("y", theta, degrees=True).as_matrix(), (t.size, 1, 1))
    pose = _pose_file(tmp_path / "pose.csv", t, np.tile([0.5, 0, 0.4], (t.size, 1)), rot)
    p_joint, _, q = _static_joint_file(tmp_path / "joint.csv", theta)
    # the joint file's tilt from the DH table (not slosh's kinematics): q5 tilts the container
    _, rot_dh = container_poses(q[:1], [0, 0, 0.1], [180, 0, 0], np.eye(3))
    tilt_dh = math.degrees(math.atan2(math.hypot(rot_dh[0, 0, 2], rot_dh[0, 1, 2]), rot_dh[0, 2, 2]))
    assert tilt_dh == pytest.approx(theta, abs=1e-6)
    for p, want in ((pose, theta), (p_joint, tilt_dh)):
        res = invoke("verify", p, "--json", "--alpha-lim", "16")
        assert res.exit_code == 0, res.output
        r = json.loads(res.stdout)
        assert r["alpha_relative_to"] == "container_axis"
        assert r["max_tilt_deg"] == pytest.approx(want, abs=1e-9)
        assert r["end_tilt_deg"] == pytest.approx(want, abs=1e-9)
        for m in ("linear", "nonlinear"):
            assert r["models"][m]["alpha_rel_max_deg"] == pytest.approx(want, abs=1e-9)
            assert r["models"][m]["alpha_max_deg"] == r["models"][m]["alpha_rel_max_deg"]
    assert json.loads(invoke("verify", pose, "--json").stdout)["orientation_source"] == "qw,qx,qy,qz columns"
    assert json.loads(invoke("verify", p_joint, "--json").stdout)["orientation_source"] == "forward kinematics"
    assert invoke("verify", pose, "--alpha-lim", "14.9").exit_code == 1    # the tilt alone exceeds it
    text = invoke("verify", pose).stdout
    assert "alpha_rel" in text and "max 15.000 deg" in text


def test_quaternions_that_contradict_the_joints_are_refused(tmp_path):
    p, t, q = _static_joint_file(tmp_path / "j.csv", 10.0)
    wrong = np.tile(Rotation.from_euler("y", 12.0, degrees=True).as_matrix(), (t.size, 1, 1))
    write_trajectory(p, Trajectory(t=t, q=q, rotation=wrong), {"robot": "irb140", "tool": TOOL,
                                                              "omega_n": 22.7, "xi": 0.008})
    res = invoke("verify", p)
    assert res.exit_code == 2 and "orientation columns" in res.stderr and "forward kinematics" in res.stderr


def test_robust_with_a_tilted_container_is_refused(tmp_path):
    p, _, _ = _static_joint_file(tmp_path / "j.csv", 10.0)
    model = Path(__file__).resolve().parents[1] / "data" / "sample_model.yaml"
    for extra in (["--model", model, "--robust", "1"], ["--omega-n", "22:23", "--xi", "0.005:0.01"]):
        res = invoke("verify", p, *extra)
        assert res.exit_code == 2, res.output
        assert "upright containers only" in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_robust_with_a_container_turning_about_the_vertical_is_accepted(tmp_path):
    t = np.arange(0, 1.0 + 1e-9, 0.004)
    s = np.clip(t / 0.8, 0, 1)
    q = np.tile(Q_UP, (t.size, 1))
    q[:, 0] += np.radians(30) * (10 * s**3 - 15 * s**4 + 6 * s**5)   # upright, heading turns
    p = tmp_path / "swing.csv"
    write_trajectory(p, Trajectory(t=t, q=q), {"robot": "irb140", "tool": TOOL})
    res = invoke("verify", p, "--omega-n", "22:23", "--xi", "0.005:0.01", "--json")
    assert res.exit_code in (0, 1), res.output
    r = json.loads(res.stdout)
    assert r["alpha_relative_to"] == "container_axis" and "robust" in r


def test_a_container_still_turning_at_the_last_sample_is_not_at_rest(glass):
    t = np.arange(0, 0.5, 0.004)
    rot = Rotation.from_rotvec(np.outer(0.5 * t, [1.0, 0, 0])).as_matrix()   # 0.5 rad/s to the end
    traj = Trajectory(t=t, position=np.zeros((t.size, 3)))
    cert = certify(traj, glass, None, rotations=rot)
    assert not cert.ends_at_rest and any("may still turn" in w for w in cert.warnings)


# -- the IRB 140 tilting the container 15 deg and back while it moves

def _irb140_tilt_move(dt=0.004, duration=2.0, move_s=1.2, q1_deg=40.0, tilt_deg=15.0):
    t = np.arange(0, duration + dt / 2, dt)
    s = np.clip(t / move_s, 0, 1)
    q = np.tile(Q_UP, (t.size, 1))
    q[:, 0] += np.radians(q1_deg) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    q[:, 4] += np.radians(tilt_deg) * np.sin(np.pi * s) ** 2
    return t, q


@pytest.mark.parametrize("q1_deg, tilt_deg, xi", [(40.0, 15.0, 0.008), (-60.0, 25.0, 0.02)])
def test_irb140_tilt_and_back_against_an_independent_fk_and_pendulum(tmp_path, q1_deg, tilt_deg, xi):
    t, q = _irb140_tilt_move(q1_deg=q1_deg, tilt_deg=tilt_deg)
    p = tmp_path / "tilt.csv"
    write_trajectory(p, Trajectory(t=t, q=q), {"robot": "irb140", "tool": TOOL, "omega_n": 22.7, "xi": xi})
    r = json.loads(invoke("verify", p, "--json").stdout)
    pos, rot = container_poses(q, [0, 0, 0.1], [180, 0, 0], np.eye(3))
    pieces = pieces_from_positions(t, pos)
    assert r["max_tilt_deg"] == pytest.approx(tilt_deg, abs=1e-6)
    for kind in ("nonlinear", "linear"):
        truth = math.degrees(tilted_reference_max(22.7, xi, pieces, t, rot, kind=kind))
        ours = r["models"][kind]["alpha_rel_max_deg"]
        assert ours >= truth - math.degrees(BELOW_TOL), (kind, ours, truth)
        assert ours <= LOOSE * truth, (kind, ours, truth)
    # against the vertical (the upright models) the same motion reads far less
    upright = tmp_path / "pos.csv"
    write_trajectory(upright, Trajectory(t=t, position=pos), {"omega_n": 22.7, "xi": xi})
    r_up = json.loads(invoke("verify", upright, "--json").stdout)
    assert r_up["models"]["nonlinear"]["alpha_max_deg"] < r["models"]["nonlinear"]["alpha_max_deg"] - 3.0


def test_joint_file_equals_the_pose_file_with_its_orientation(tmp_path):
    t, q = _irb140_tilt_move()
    p = tmp_path / "j.csv"
    write_trajectory(p, Trajectory(t=t, q=q), {"robot": "irb140", "tool": TOOL, "omega_n": 22.7, "xi": 0.008})
    pos, rot = container_poses(q, [0, 0, 0.1], [180, 0, 0], np.eye(3))
    pose = _pose_file(tmp_path / "p.csv", t, pos, rot)
    rj = json.loads(invoke("verify", p, "--json").stdout)
    rp = json.loads(invoke("verify", pose, "--json").stdout)
    for m in ("linear", "nonlinear"):
        assert rj["models"][m]["alpha_max_deg"] == pytest.approx(rp["models"][m]["alpha_max_deg"], rel=1e-6)


# -- MuJoCo: a ball-joint pendulum hanging from a turning container (slow)

def _bump(T, amp):
    def phi(s):
        s = np.asarray(s, dtype=float)
        u = np.clip(s / T, 0, 1)
        inside = (s >= 0) & (s <= T)
        return amp * np.sin(np.pi * u) ** 2, amp * 2 * np.pi**2 / T**2 * np.cos(2 * np.pi * u) * inside
    return phi


MJ_CASES = {
    # tilt 15 deg about y and back while shoved along x
    "tilt": (22.7, 0.008, [0, 1.0, 0], np.eye(3), _bump(0.8, math.radians(15)), 1.5),
    # an upright container turning 120 deg about its axis and back, the liquid swinging
    "spin": (22.7, 0.02, [0, 0, 1.0], np.eye(3), _bump(0.9, math.radians(120)), 2.0),
    # a container held at 10 deg turning about the vertical: its axis sweeps a cone
    "cone": (30.0, 0.01, [0, 0, 1.0], Rotation.from_euler("y", 10, degrees=True).as_matrix(),
             _bump(1.0, math.radians(180)), 1.0),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", list(MJ_CASES))
def test_mujoco_turning_container_agrees_and_verify_covers_it(case):
    pytest.importorskip("mujoco")
    from reference_mujoco import mujoco_turning_max

    w, xi, axis, r_fixed, phi, amp = MJ_CASES[case]
    axis = np.asarray(axis)
    t = np.arange(0, 1.2 + 1e-9, 0.001)
    acc = np.zeros((t.size, 3))
    acc[:, 0] = np.where(t < 0.5, amp * np.sin(2 * np.pi * t / 0.5), 0.0)
    acc[:, 1] = np.where((t > 0.2) & (t < 0.45), amp * np.sin(2 * np.pi * (t - 0.2) / 0.25), 0.0)
    rot = np.array([Rotation.from_rotvec(axis * phi(s)[0]).as_matrix() @ r_fixed for s in t])
    pieces = pieces_from_accelerations(t, acc)
    mj, turn_err = mujoco_turning_max(w, xi, pieces, axis, phi, r_fixed, tail_periods=3.0)
    assert turn_err < 1e-7
    ref = tilted_reference_max(w, xi, pieces, t, rot, max_tail_periods=3.0)
    assert abs(mj - ref) < math.radians(0.01), (math.degrees(mj), math.degrees(ref))
    traj = Trajectory(t=t, position=np.zeros((t.size, 3)), velocity=np.zeros((t.size, 3)),
                      acceleration=acc)
    cert = certify(traj, LiquidModel(w, xi), None, rotations=rot)
    assert cert.relative
    assert cert.nonlinear.alpha_max >= max(mj, ref) - BELOW_TOL
    # the certificate's simulated curve over the same span (motion + 3 periods) agrees too
    span = cert.nonlinear.t <= t[-1] + 3 * 2 * math.pi / w + 1e-9
    assert abs(float(np.max(cert.nonlinear.alpha[span])) - mj) < math.radians(0.01)


def _random_case(seed):
    rng = np.random.default_rng(seed)
    dt, dur = 0.004, 1.6
    t = np.arange(0, dur + dt / 2, dt)
    win = np.sin(np.pi * np.clip(t / 1.2, 0, 1)) ** 2           # at rest from 1.2 s on
    pos = np.zeros((t.size, 3))
    rv = np.zeros((t.size, 3))
    for _ in range(3):
        f, ph = rng.uniform(0.5, 3.0), rng.uniform(0, 2 * np.pi)
        pos += np.outer(np.sin(2 * np.pi * f * t + ph), rng.normal(size=3) * 0.03)
        f, ph = rng.uniform(0.3, 2.0), rng.uniform(0, 2 * np.pi)
        rv += np.outer(np.sin(2 * np.pi * f * t + ph), rng.normal(size=3) * 0.25)
    pos = pos * win[:, None] ** 2
    hold = rng.normal(size=3) * 0.15 * (rng.uniform() < 0.5)     # half the cases end tilted
    u = np.clip(t / 1.2, 0, 1)
    ramp = u**3 * (10 - 15 * u + 6 * u**2)                        # at rest at both ends
    rot = Rotation.from_rotvec(rv * win[:, None] ** 2 + np.outer(ramp, hold)).as_matrix()
    return t, pos, rot, rng.uniform(10.0, 40.0), rng.uniform(0.005, 0.05)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6))
def test_random_tilting_and_turning_never_below_the_reference(seed):
    t, pos, rot, w, xi = _random_case(seed)
    cert = certify(Trajectory(t=t, position=pos), LiquidModel(w, xi), None, rotations=rot)
    assert cert.relative and cert.ends_at_rest
    pieces = pieces_from_positions(t, pos)
    for kind in ("nonlinear", "linear"):
        truth = tilted_reference_max(w, xi, pieces, t, rot, kind=kind)
        ours = cert.models[kind].alpha_max
        msg = f"seed {seed} {kind}: certified {math.degrees(ours):.5f}, truth {math.degrees(truth):.5f}"
        assert ours >= truth - BELOW_TOL, msg
        assert ours <= LOOSE * truth + 1e-6, msg
