"""``slosh ros``: export a joint trajectory as trajectory_msgs/JointTrajectory (YAML, MCAP bag)."""

from __future__ import annotations

import click

from slosh_cli.cli.common import EXIT_OK, emit_json, info
from slosh_cli.cli.options import OutputFile


@click.command()
@click.argument("traj", type=click.Path(dir_okay=False))
@click.option("--yaml", "yaml_path", type=OutputFile(), default=None,
              help="Write the message as YAML (the layout of 'ros2 topic echo').")
@click.option("--mcap", "mcap_path", type=OutputFile(), default=None,
              help="Write a one-file rosbag2 (MCAP storage) with the message on /slosh/joint_trajectory.")
@click.option("--frame-id", default="", help="header.frame_id of the message.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--quiet", is_flag=True, help="No progress lines on stderr.")
def ros(traj, yaml_path, mcap_path, frame_id, as_json, quiet):
    """Export the joint trajectory TRAJ (CSV) as a ROS trajectory_msgs/JointTrajectory.

    Joints joint_1..joint_6 (ROS-Industrial ABB names), rad, rad/s, rad/s^2, time_from_start.
    Execute it as it is (e.g. with a joint trajectory controller): MoveIt's time
    parameterisation (TOTG, Ruckig smoothing) would re-time it and void the certificate.
    """
    from slosh_cli.io import outputs
    from slosh_cli.io.ros_export import joint_trajectory, write_mcap, write_yaml
    from slosh_cli.io.traj_csv import read_trajectory

    if yaml_path is None and mcap_path is None:
        raise click.UsageError("give --yaml OUT.yaml and/or --mcap OUT.mcap")
    tf = read_trajectory(traj)
    from slosh_cli.cli.rapid_cmd import IRC5_AXES
    from slosh_cli.errors import InputError

    robot = tf.meta.get("robot", "irb140").strip()
    if robot == "irb140":   # a URDF robot's joints are its own (joint_1 ... joint_N)
        tf.require_joints(IRC5_AXES, "a JointTrajectory of the IRB 140 (joint_1 ... joint_6)")

    try:
        msg = joint_trajectory(tf.traj, frame_id)
    except InputError as exc:
        raise InputError(exc.message, path=traj, field=exc.field) from exc
    from slosh_cli.cli.rapid_cmd import certificate_lines

    # warns as rapid does (not certified, joints out of range); the YAML's comment says it too
    cert = certificate_lines(tf, "the YAML's comment says so" if yaml_path else "exported as is")
    if yaml_path:
        from slosh_cli.io.text_line import one_line

        # one comment line per line of this text: the file's name escaped (it may hold a newline)
        write_yaml(yaml_path, msg, f"trajectory_msgs/msg/JointTrajectory from {one_line(traj)} (slosh ros)\n"
                                   "execute as is: re-timing (MoveIt TOTG, Ruckig smoothing) voids the certificate\n"
                                   + "\n".join(one_line(c) for c in cert))
    if mcap_path:
        write_mcap(mcap_path, msg)
    outputs.commit()
    summary = {"points": len(msg["points"]), "joint_names": msg["joint_names"],
               "duration_s": float(tf.traj.t[-1] - tf.traj.t[0]), "yaml": yaml_path, "mcap": mcap_path}
    if as_json:
        emit_json(summary)
    else:
        info(f"{len(msg['points'])} points, {summary['duration_s']:.3f} s -> "
             + ", ".join(p for p in (yaml_path, mcap_path) if p), quiet)
    return EXIT_OK
