"""Certify a trajectory file as read (``io.traj_csv.TrajectoryFile``): its joints through the
robot's kinematics, its columns checked against each other, then the certificate of
``core/certify/verify.py``. ``slosh verify``, ``slosh stream`` (the executed log) and
``slosh rapid`` certify through here, so every command certifies a file the same way."""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from slosh_cli import budget
from slosh_cli.errors import InputError

_AXES = "xyz"
FK_MISMATCH_TOL = 1e-3
"""Position columns farther than this (m) from the joints' forward kinematics contradict them."""
SAME_MOTION_M = 1e-7
"""Position columns within this (m) of the joints' forward kinematics are the same motion (a
plan's columns: 5e-10); farther (up to FK_MISMATCH_TOL) and without acceleration columns, which
would drive the models instead, both are certified and the worse is reported: 0.5 mm of noise on
the columns changed the nonlinear maximum by 1.8 % against the joints' reading."""
FK_ROTATION_TOL = 1e-3
"""Quaternion columns farther than this (rad) from the joints' forward kinematics contradict
them (0.057 deg; the columns are printed to 1e-12)."""

AFTER_PERIODS = 3.0
"""Natural periods of free oscillation simulated after the motion (certify's default)."""


def certify_file(tf, model, lim_rad, robot=None, flange=None, tool=None, points_per_period=50,
                 position_noise=0.0):
    """The certificate of a read trajectory file (``io.traj_csv.TrajectoryFile``) and the joints'
    limit violations (None when the file has no joints or no robot is known).

    Joint-only files go through the robot's forward kinematics (flags, else the file's metadata);
    position and joint columns that describe different motions, and velocity or acceleration
    columns that contradict the positions, are refused (InputError). ``slosh stream`` and
    ``slosh rapid`` certify through here too, so every command certifies a file the same way.
    """
    from slosh_cli.core.certify.verify import certify

    t, positions, rotations = tf.traj, tf.traj.position, tf.traj.rotation
    violations = fk_other = None
    robot_spec = robot or tf.meta.get("robot")
    if t.q is not None and robot_spec:
        t, positions, rotations, fk_other, violations = _joint_reading(tf, robot_spec, flange, tool)
    elif positions is None:
        raise InputError("joint-only trajectory: give --robot (irb140 or FILE.urdf) and --tool, or "
                         "'# robot:' and '# tool:' metadata lines", path=tf.path, field="robot")
    _check_columns(tf, positions, position_noise)
    budget.check_eval_points(t.t, model.period, points_per_period, AFTER_PERIODS, tf.path)
    # time from the first sample: Unix-epoch stamps (1.7e9 s) leave the integrator no digits
    t0 = float(t.t[0])
    shifted = dataclasses.replace(t, t=t.t - t0)

    def certified(pos):
        return certify(shifted, model, lim_rad, positions=pos, rotations=rotations,
                       points_per_period=points_per_period, after_periods=AFTER_PERIODS)

    cert = certified(positions)
    if fk_other is not None:
        # position columns and joints (within FK_MISMATCH_TOL) are two readings of the motion,
        # which differ in the accelerations a spline through them has: bound both
        from slosh_cli.core.certify.verify import worse_of

        cert = worse_of(cert, certified(fk_other))
    return FileCertificate(cert, violations, t0, shifted, positions, rotations, fk_other)


def _joint_reading(tf, robot_spec, flange, tool):
    """A joint file's motion through the robot's forward kinematics: (the trajectory, with the
    joints' rounding as its positions' steps for a joint-only file; the positions certified;
    the rotations; the kinematics' positions where they are a second reading of the position
    columns, else None; the joint-limit violations)."""
    from slosh_cli.core.certify.joint_limits import joint_limit_violations
    from slosh_cli.core.certify.resolution import kinematic_steps
    from slosh_cli.io.robot_file import load_robot, parse_tool

    t = tf.traj
    try:
        tool_obj = parse_tool(tool or tf.meta.get("tool", "0,0,0"))
    except InputError as exc:   # blame the flag, or the file's line
        if tool:
            raise InputError(exc.message, field="--tool") from exc
        raise InputError(exc.message, path=tf.path, line=tf.meta_lines.get("tool"),
                         field="tool") from exc
    rob = load_robot(robot_spec, tool_obj, flange or tf.meta.get("flange"))
    if rob.nq != t.q.shape[1]:
        raise InputError(f"the file has {t.q.shape[1]} joint columns, robot '{robot_spec}' has "
                         f"{rob.nq} joints", path=tf.path, field="q")
    fk_pos, fk_rot = rob.positions(t.q)
    positions, fk_other = t.position, None
    if positions is None:
        positions = fk_pos
        if t.steps and "q" in t.steps:   # what the joints' rounding moves the container
            t = dataclasses.replace(t, steps={**t.steps, "position": kinematic_steps(
                rob, t.q, t.steps["q"])})
    else:
        _check_fk(tf, fk_pos, robot_spec)
        if t.acceleration is None and np.max(np.abs(fk_pos - positions)) > SAME_MOTION_M:
            fk_other = fk_pos
    if t.rotation is not None:
        _check_fk_rotation(tf, fk_rot, robot_spec)
    violations = joint_limit_violations(t.t, t.q, t.qd, rob.limits, t.steps)
    return t, positions, fk_rot, fk_other, violations


class FileCertificate(NamedTuple):
    """What :func:`certify_file` gives: the certificate (its times from the file's first sample,
    ``t0`` s), the joint-limit violations (None: not checked), and the input it certified."""

    cert: object
    violations: list | None
    t0: float
    traj: object            # the file's trajectory, times from its first sample
    positions: np.ndarray   # container positions certified (from the columns or the kinematics)
    rotations: np.ndarray | None
    other_positions: np.ndarray | None = None   # the joints' reading, certified too


def _check_fk(tf, fk_pos, robot_spec) -> None:
    """Position columns and joint columns that describe different motions: refuse."""
    dist = np.linalg.norm(fk_pos - tf.traj.position, axis=1)
    k = int(np.argmax(dist))
    if dist[k] > FK_MISMATCH_TOL:
        cols = ", ".join(tf.columns[a] for a in _AXES)
        raise InputError(f"the position columns ({cols}) are {dist[k] * 1000:.1f} mm from the forward "
                         f"kinematics of the joint columns on robot '{robot_spec}' at t = {tf.traj.t[k]:g} s "
                         f"(at most {FK_MISMATCH_TOL * 1000:g} mm); check --robot/--tool/--flange or the file",
                         path=tf.path, line=tf.line_of(k), field=tf.columns["x"])


def _check_fk_rotation(tf, fk_rot, robot_spec) -> None:
    """Quaternion columns and joint columns that describe different orientations: refuse."""
    rel = np.einsum("kji,kjl->kil", tf.traj.rotation, fk_rot)
    angle = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0))
    k = int(np.argmax(angle))
    if angle[k] > FK_ROTATION_TOL:
        raise InputError(f"the orientation columns (qw, qx, qy, qz) are {math.degrees(angle[k]):.3f} deg "
                         f"from the forward kinematics of the joint columns on robot '{robot_spec}' at "
                         f"t = {tf.traj.t[k]:g} s (at most {math.degrees(FK_ROTATION_TOL):.3f} deg); "
                         "check --robot/--tool/--flange or the file",
                         path=tf.path, line=tf.line_of(k), field="qw")


def _check_columns(tf, positions, position_noise) -> None:
    """Velocity or acceleration columns that contradict the positions: refuse (exit 2)."""
    from slosh_cli.core.certify.consistency import (
        ColumnSteps,
        acceleration_discrepancy,
        velocity_discrepancy,
    )

    t = tf.traj
    steps = ColumnSteps.of_trajectory(t, own_positions=positions is t.position)
    found = []
    if t.acceleration is not None:
        found.append(("a", acceleration_discrepancy(t.t, positions, t.acceleration, t.acc_hold,
                                                    position_noise, steps)))
    if t.velocity is not None:
        found.append(("v", velocity_discrepancy(t.t, positions, t.velocity, t.acceleration,
                                                t.acc_hold, position_noise, steps)))
    for prefix, d in found:
        if d is None:
            continue
        unit = "m/s^2" if d.quantity == "acceleration" else "m/s"
        cols = ", ".join(tf.columns[prefix + a] for a in _AXES)
        src = ", ".join(tf.columns[a] for a in _AXES) if t.position is not None else "the joints' forward kinematics"
        what = (f"second difference on samples {d.span:.3g} s apart" if d.quantity == "acceleration"
                else f"difference over {d.span:.3g} s")
        raise InputError(f"the {d.quantity} columns ({cols}) contradict the positions ({src}): at "
                         f"t = {t.t[d.index]:g} s along {_AXES[d.axis]} the positions' {what} gives "
                         f"{d.implied:.6g} {unit}, the columns "
                         + ("" if d.stride == 1 else "averaged over it ")
                         + f"{d.given:.6g} {unit} (tolerance "
                         f"{d.tolerance:.3g} {unit}: printed resolution, --position-noise-m, interpolation)",
                         path=tf.path, line=tf.line_of(d.index), field=tf.columns[prefix + _AXES[d.axis]])
