"""Robot kinematics of the container frame, through pinocchio.

The container frame is the robot's flange frame (``tool0`` for the built-in IRB 140) composed
with a fixed tool offset. "Upright" means the container frame's z axis is along world +z.
The container frame origin is the equivalent pendulum's pivot: put it on the container's axis.

All quantities are SI (m, rad, s) and expressed in the robot base frame (= world).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slosh_cli.errors import KinematicsError

DEFAULT_ACC_DEG = (500.0, 500.0, 500.0, 1000.0, 1000.0, 1500.0)
"""Default joint acceleration limits of the IRB 140, deg/s^2.

ABB publishes none; these are an assumption (about 8.7 rad/s^2 on the main axes, in the range
of what the robot reaches in normal motion), overridable everywhere.
"""


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrix of URDF roll-pitch-yaw angles (rad): R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = np.asarray(rpy, dtype=float)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


@dataclass(frozen=True)
class Tool:
    """Container frame relative to the flange frame: translation (m) and URDF rpy (deg)."""

    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("xyz", "rpy_deg"):
            val = np.asarray(getattr(self, name), dtype=float)
            if val.shape != (3,) or not np.all(np.isfinite(val)):
                raise KinematicsError(f"tool {name} must be 3 finite numbers, got {getattr(self, name)}")
            object.__setattr__(self, name, tuple(float(v) for v in val))

    @property
    def rotation(self) -> np.ndarray:
        return rpy_matrix(np.radians(self.rpy_deg))


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits in rad, rad/s, rad/s^2 (arrays of length nq)."""

    q_min: np.ndarray
    q_max: np.ndarray
    v_max: np.ndarray
    a_max: np.ndarray

    def __post_init__(self) -> None:
        arrays = [np.asarray(getattr(self, k), dtype=float) for k in ("q_min", "q_max", "v_max", "a_max")]
        n = arrays[0].shape
        if any(a.shape != n for a in arrays):
            raise KinematicsError("joint limit arrays must all have the same length")
        if np.any(arrays[0] >= arrays[1]):
            raise KinematicsError("joint limits need q_min < q_max for every joint")
        if np.any(~(arrays[2] > 0)) or np.any(~(arrays[3] > 0)):
            raise KinematicsError("joint velocity and acceleration limits must be > 0")
        for k, a in zip(("q_min", "q_max", "v_max", "a_max"), arrays):
            a.setflags(write=False)
            object.__setattr__(self, k, a)


@dataclass(frozen=True)
class FrameState:
    """Container frame at one joint state.

    Attributes:
        position: origin in the base frame, (3,), m.
        rotation: orientation, (3, 3).
        jacobian: (6, nq), rows = [linear velocity; angular velocity], world-aligned axes.
        jdot_qdot: (6,), classical acceleration at zero joint acceleration (J-dot q-dot).
        velocity: (6,), J q-dot.
    """

    position: np.ndarray
    rotation: np.ndarray
    jacobian: np.ndarray
    jdot_qdot: np.ndarray
    velocity: np.ndarray

    @property
    def tilt(self) -> float:
        """Angle between the container z axis and world +z, rad."""
        return float(np.arccos(np.clip(self.rotation[2, 2], -1.0, 1.0)))

    @property
    def yaw(self) -> float:
        """Heading of the container frame's x axis about world z, rad (meaningful when upright)."""
        return float(np.arctan2(self.rotation[1, 0], self.rotation[0, 0]))

    @property
    def task_condition(self) -> float:
        """Condition number of the Jacobian the controller inverts (every row: the task x, y, z,
        yaw and the upright rows); above SINGULAR_CONDITION the pose is singular."""
        return float(np.linalg.cond(self.jacobian))


SINGULAR_CONDITION = 1e6
"""A pose whose task Jacobian (:attr:`FrameState.task_condition`) is worse conditioned than
this is singular: the controller's step would need unbounded joint rates."""


class RobotModel:
    """A serial robot from URDF text, with a container frame on its flange.

    Args:
        urdf_xml: URDF document as a string (the core reads no files: see ``slosh_cli.io``).
        flange: name of the URDF link/frame the tool is mounted on.
        tool: container frame relative to the flange.
        acc_limits: joint acceleration limits, rad/s^2 (default: DEFAULT_ACC_DEG when nq = 6,
            else 5 rad/s^2 per joint).
        name: label used in files (``irb140`` or the URDF's path).
    """

    def __init__(self, urdf_xml: str, flange: str, tool: Tool = Tool(),
                 acc_limits: np.ndarray | None = None, name: str = "robot") -> None:
        import pinocchio as pin  # local: keep importing the core cheap

        self._pin = pin
        try:
            self.model = pin.buildModelFromXML(urdf_xml)
        except Exception as exc:  # pinocchio raises plain RuntimeError/ValueError
            raise KinematicsError(f"cannot build a robot model from the URDF: {exc}") from exc
        if not self.model.existFrame(flange):
            frames = [f.name for f in self.model.frames if f.name not in ("universe", "root_joint")]
            raise KinematicsError(f"no frame '{flange}' in the URDF; frames: {', '.join(frames)}")
        if self.model.nq != self.model.nv:
            raise KinematicsError("only robots with revolute/prismatic joints are supported (nq == nv)")
        self.name = name
        self.flange = flange
        self.tool = tool
        fid = self.model.getFrameId(flange)
        parent = self.model.frames[fid]
        placement = parent.placement * pin.SE3(tool.rotation, np.asarray(tool.xyz, dtype=float))
        self.frame_id = self.model.addFrame(
            pin.Frame("slosh_container", parent.parentJoint, fid, placement, pin.FrameType.OP_FRAME))
        self.data = self.model.createData()
        nq = self.model.nq
        if acc_limits is None:
            acc_limits = np.radians(DEFAULT_ACC_DEG) if nq == 6 else np.full(nq, 5.0)
        acc_limits = np.asarray(acc_limits, dtype=float)
        if acc_limits.shape != (nq,):
            raise KinematicsError(f"need {nq} joint acceleration limits, got {acc_limits.size}")
        v_max = np.asarray(self.model.velocityLimit, dtype=float)
        if np.any(~(v_max > 0)):
            raise KinematicsError("every joint needs a velocity limit > 0 in the URDF (<limit velocity=...>)")
        self.limits = JointLimits(q_min=np.asarray(self.model.lowerPositionLimit, dtype=float),
                                  q_max=np.asarray(self.model.upperPositionLimit, dtype=float),
                                  v_max=v_max, a_max=acc_limits)

    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @property
    def joint_names(self) -> list[str]:
        return [str(n) for n in self.model.names[1:]]

    def frame_state(self, q: np.ndarray, v: np.ndarray | None = None) -> FrameState:
        """Pose, Jacobian and J-dot q-dot of the container frame at (q, v)."""
        pin = self._pin
        q = np.asarray(q, dtype=float)
        v = np.zeros(self.nq) if v is None else np.asarray(v, dtype=float)
        if q.shape != (self.nq,) or v.shape != (self.nq,):
            raise KinematicsError(f"need {self.nq} joint values, got q {q.shape}, v {v.shape}")
        model, data, fid = self.model, self.data, self.frame_id
        pin.forwardKinematics(model, data, q, v, np.zeros(self.nq))
        pin.updateFramePlacement(model, data, fid)
        rf = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        jac = pin.computeFrameJacobian(model, data, q, fid, rf)
        acc = pin.getFrameClassicalAcceleration(model, data, fid, rf)
        oMf = data.oMf[fid]
        return FrameState(position=np.array(oMf.translation), rotation=np.array(oMf.rotation),
                          jacobian=np.array(jac), jdot_qdot=np.array(acc.vector), velocity=jac @ v)

    def positions(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Container positions (N, 3) and rotations (N, 3, 3) for joint samples q (N, nq)."""
        pin = self._pin
        q = np.atleast_2d(np.asarray(q, dtype=float))
        if q.shape[1] != self.nq:
            raise KinematicsError(f"need {self.nq} joint values per sample, got {q.shape[1]}")
        pos = np.empty((q.shape[0], 3))
        rot = np.empty((q.shape[0], 3, 3))
        for k, qk in enumerate(q):
            pin.framesForwardKinematics(self.model, self.data, qk)
            oMf = self.data.oMf[self.frame_id]
            pos[k] = oMf.translation
            rot[k] = oMf.rotation
        return pos, rot
