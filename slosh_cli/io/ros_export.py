"""A joint trajectory as ROS ``trajectory_msgs/msg/JointTrajectory``: YAML and a one-file MCAP bag.

Joint names ``joint_1`` ... ``joint_6`` as ROS-Industrial's ABB support packages name them;
positions in rad, velocities in rad/s (the CSV's ``qd`` columns, else finite differences of the
positions), accelerations in rad/s^2 (finite differences of the velocities, numpy.gradient),
``time_from_start`` from the first sample. The YAML has the layout ``ros2 topic echo`` prints.
The bag is rosbag2 with the MCAP storage, written with ``rosbags`` (no ROS installation): one
message on ``TOPIC``; the ``.mcap`` file carries its own rosbag2 metadata, so the single file is
the bag (``ros2 bag play traj.mcap``).

Execute the message as it is: MoveIt's time parameterisation (TOTG, Ruckig smoothing) would
re-time it and void the certificate.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import InputError
from slosh_cli.io import outputs
from slosh_cli.io.atomic import atomic_write_text
from slosh_cli.io.text_line import one_line
from slosh_cli.io.yaml_doc import dump_yaml

TOPIC = "/slosh/joint_trajectory"
MSGTYPE = "trajectory_msgs/msg/JointTrajectory"


def _duration(t: float) -> dict:
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def joint_trajectory(traj: Trajectory, frame_id: str = "") -> dict:
    """The message as a plain mapping (header, joint_names, points)."""
    if traj.q is None:
        raise InputError("a JointTrajectory needs joint positions (q1_deg ...)", field="q1_deg")
    t = traj.t - traj.t[0]
    qd = traj.qd if traj.qd is not None else np.gradient(traj.q, t, axis=0)
    qdd = np.gradient(qd, t, axis=0)
    names = [f"joint_{i + 1}" for i in range(traj.q.shape[1])]
    stamps = [_duration(float(tk)) for tk in t]
    ns = np.array([d["sec"] * 1_000_000_000 + d["nanosec"] for d in stamps])
    same = np.nonzero(np.diff(ns) <= 0)[0]
    if same.size:   # a controller refuses a trajectory whose times do not increase
        k = int(same[0])
        raise InputError(f"samples {k + 1} and {k + 2} (t = {traj.t[k]:.10g} and "
                         f"{traj.t[k + 1]:.10g} s) are less than 1 ns apart: ROS durations "
                         "(sec, nanosec) cannot tell them apart; drop one of them", field="t_s")
    points = [{"positions": traj.q[k].tolist(), "velocities": qd[k].tolist(), "accelerations": qdd[k].tolist(),
               "effort": [], "time_from_start": stamps[k]} for k in range(traj.n)]
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id}, "joint_names": names,
            "points": points}


def write_yaml(path: str | Path, msg: dict, comment: str) -> None:
    # each line of the comment a comment line, and the control characters left in a line (a file
    # name may hold ESC or NUL) escaped: YAML readers refuse them even in a comment (io/text_line.py)
    text = "".join(f"# {one_line(line)}\n" for line in comment.splitlines())
    atomic_write_text(path, text + dump_yaml(msg, default_flow_style=None, width=120))


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def _message(store, msg: dict):
    ns = store.types
    Time = ns["builtin_interfaces/msg/Time"]
    Duration = ns["builtin_interfaces/msg/Duration"]
    Header = ns["std_msgs/msg/Header"]
    Point = ns["trajectory_msgs/msg/JointTrajectoryPoint"]
    points = [Point(positions=np.array(p["positions"]), velocities=np.array(p["velocities"]),
                    accelerations=np.array(p["accelerations"]), effort=np.array([], dtype=float),
                    time_from_start=Duration(**p["time_from_start"])) for p in msg["points"]]
    return ns[MSGTYPE](header=Header(stamp=Time(**msg["header"]["stamp"]), frame_id=msg["header"]["frame_id"]),
                       joint_names=list(msg["joint_names"]), points=points)


def write_mcap(path: str | Path, msg: dict) -> None:
    """One MCAP file (rosbag2, storage mcap) holding the message on TOPIC; written atomically."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    outputs.claim(path)
    store = _typestore()
    data = store.serialize_cdr(_message(store, msg), MSGTYPE)
    with tempfile.TemporaryDirectory(prefix="slosh-mcap-") as tmp:   # rosbags writes a folder
        bag = Path(tmp) / "bag"
        with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            conn = writer.add_connection(TOPIC, MSGTYPE, typestore=store)
            writer.write(conn, 0, data)
        # staged with the command's other outputs (io/outputs.py)
        outputs.write_bytes(path, (bag / "bag.mcap").read_bytes())


def read_mcap(path: str | Path) -> dict:
    """The JointTrajectory of a bag written by :func:`write_mcap`, as the mapping of joint_trajectory."""
    from rosbags.rosbag2 import Reader

    store = _typestore()
    with Reader(Path(path)) as reader:
        conns = [c for c in reader.connections if c.topic == TOPIC]
        if not conns:
            raise InputError(f"no {TOPIC} topic in the bag", path=str(path))
        _, _, raw = next(iter(reader.messages(connections=conns)))
    m = store.deserialize_cdr(raw, MSGTYPE)
    return {"header": {"stamp": {"sec": m.header.stamp.sec, "nanosec": m.header.stamp.nanosec},
                       "frame_id": m.header.frame_id},
            "joint_names": list(m.joint_names),
            "points": [{"positions": p.positions.tolist(), "velocities": p.velocities.tolist(),
                        "accelerations": p.accelerations.tolist(), "effort": p.effort.tolist(),
                        "time_from_start": {"sec": p.time_from_start.sec, "nanosec": p.time_from_start.nanosec}}
                       for p in m.points]}
