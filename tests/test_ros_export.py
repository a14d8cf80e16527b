"""`slosh ros`: JointTrajectory as YAML and as a one-file MCAP rosbag2, read back."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from slosh_cli.core.trajectory import Trajectory
from slosh_cli.io.ros_export import MSGTYPE, TOPIC, read_mcap
from slosh_cli.io.traj_csv import trajectory_to_csv
from tests.conftest import invoke

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def cosine(tmp_path_factory):
    """q_j = a_j (1 - cos w t) / 2 sampled at 4 ms: velocities and accelerations known exactly."""
    t = np.arange(0.0, 1.0 + 1e-9, 0.004)
    a = np.radians([10, -5, 8, 0, 3, 40])
    w = np.pi
    q = np.outer((1 - np.cos(w * t)) / 2, a) + np.radians([0, 20, 10, 0, 60, 0])
    qd = np.outer(w * np.sin(w * t) / 2, a)
    qdd = np.outer(w * w * np.cos(w * t) / 2, a)
    p = tmp_path_factory.mktemp("ros") / "cos.csv"
    p.write_text(trajectory_to_csv(Trajectory(t=t + 2.0, q=q, qd=qd), {"robot": "irb140"}))
    return p, t, q, qd, qdd


def test_yaml_and_mcap_hold_the_same_message(cosine, tmp_path):
    p, t, q, qd, qdd = cosine
    y, m = tmp_path / "t.yaml", tmp_path / "t.mcap"
    r = invoke("ros", p, "--yaml", y, "--mcap", m, "--quiet")
    assert r.exit_code == 0, r.output
    msg = yaml.safe_load(y.read_text())
    assert msg["joint_names"] == [f"joint_{i}" for i in range(1, 7)]
    pos = np.array([pt["positions"] for pt in msg["points"]])
    vel = np.array([pt["velocities"] for pt in msg["points"]])
    acc = np.array([pt["accelerations"] for pt in msg["points"]])
    tfs = np.array([pt["time_from_start"]["sec"] + 1e-9 * pt["time_from_start"]["nanosec"] for pt in msg["points"]])
    np.testing.assert_allclose(tfs, t, atol=1e-9)                 # from the first sample (2 s in the CSV)
    np.testing.assert_allclose(pos, q, atol=1e-9)                 # rad (the CSV has 9 decimals of deg)
    np.testing.assert_allclose(vel, qd, atol=2e-9)
    # accelerations: finite differences of the velocities, second order inside (h^2 w^2/6 |qdd|)
    inner = slice(1, -1)
    assert np.max(np.abs(acc[inner] - qdd[inner])) <= (0.004 * np.pi) ** 2 / 6 * np.max(np.abs(qdd)) * 1.05
    assert np.max(np.abs(acc - qdd)) < 0.02 * np.max(np.abs(qdd))  # one-sided at the ends
    # the bag is one file and holds the same message
    assert m.is_file() and sorted(x.name for x in tmp_path.iterdir()) == ["t.mcap", "t.yaml"]
    back = read_mcap(m)
    assert back["joint_names"] == msg["joint_names"] and len(back["points"]) == len(msg["points"])
    np.testing.assert_array_equal(np.array([pt["positions"] for pt in back["points"]]), pos)
    np.testing.assert_array_equal(np.array([pt["accelerations"] for pt in back["points"]]), acc)
    assert [pt["time_from_start"] for pt in back["points"]] == [pt["time_from_start"] for pt in msg["points"]]


def test_the_bag_is_a_rosbag2_any_reader_opens(cosine, tmp_path):
    from rosbags.rosbag2 import Reader

    m = tmp_path / "t.mcap"
    assert invoke("ros", cosine[0], "--mcap", m, "--quiet").exit_code == 0
    with Reader(m) as reader:
        assert [(c.topic, c.msgtype) for c in reader.connections] == [(TOPIC, MSGTYPE)]
        assert reader.message_count == 1


def test_usage_and_bad_input(cosine, tmp_path):
    r = invoke("ros", cosine[0])
    assert r.exit_code == 2 and "--yaml" in r.stderr
    r = invoke("ros", ROOT / "data" / "sample_traj.csv", "--yaml", tmp_path / "x.yaml")
    assert r.exit_code == 2 and "joint positions" in r.stderr and not (tmp_path / "x.yaml").exists()


def test_times_less_than_a_nanosecond_apart_are_refused(tmp_path):
    """time_from_start is (sec, nanosec): two samples 0.4 ns apart got the same duration, which a
    trajectory controller refuses; the export says which samples instead of writing it."""
    rows = [f"{t},0,20,10,0,60,0" for t in ("0", "1", "2", "2.0000000004", "3")]
    csv = tmp_path / "close.csv"
    csv.write_text("t_s,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n" + "\n".join(rows) + "\n")
    r = invoke("ros", csv, "--yaml", tmp_path / "x.yaml")
    assert r.exit_code == 2, r.output
    (line,) = r.stderr.splitlines()
    assert "samples 3 and 4" in line and "less than 1 ns apart" in line
    assert not (tmp_path / "x.yaml").exists()
