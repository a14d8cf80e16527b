"""A sampled trajectory of the container (and optionally of the robot joints)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from slosh_cli.errors import ModelError


@dataclass(frozen=True)
class Trajectory:
    """Samples of a motion. All SI: s, m, rad, m/s, m/s^2, rad/s.

    Attributes:
        t: sample times, (N,), strictly increasing.
        position: container frame origin in the base frame, (N, 3), or None (then ``q`` is needed).
        yaw: container heading about the vertical, (N,), or None.
        q: joint positions, (N, nq), or None.
        qd: joint velocities, (N, nq), or None.
        velocity: container velocity, (N, 3), or None.
        acceleration: container acceleration, (N, 3), or None. How it is interpolated between
            samples is ``acc_hold``: ``"linear"`` or ``"zoh"`` (held from each sample to the next).
        alpha: a prediction of the sloshing angle at the samples (e.g. the planner's), (N,), rad.
        tilt: container tilt from vertical, (N,), rad, if known (informational).
        rotation: the container frame's orientation in the base frame, (N, 3, 3) rotation
            matrices, if known (its z axis is the container's axis); what verify certifies
            ``alpha_rel`` against.
        steps: for samples read from a file, per array name (``t``, ``position``, ``yaw``,
            ``q``, ``qd``, ``velocity``, ``acceleration``) the step each of its columns is
            printed with, SI (each value exact to half of it; found from the text by the reader,
            :func:`slosh_cli.core.certify.resolution.column_resolution`); None, or a name
            missing: inferred from the values (:func:`slosh_cli.core.certify.resolution.steps_of`).
    """

    t: np.ndarray
    position: np.ndarray | None = None
    yaw: np.ndarray | None = None
    q: np.ndarray | None = None
    qd: np.ndarray | None = None
    velocity: np.ndarray | None = None
    acceleration: np.ndarray | None = None
    alpha: np.ndarray | None = None
    tilt: np.ndarray | None = None
    acc_hold: str = "linear"
    rotation: np.ndarray | None = None
    steps: Mapping[str, np.ndarray] | None = field(default=None, compare=False, hash=False)

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or t.size < 2:
            raise ModelError("a trajectory needs at least 2 samples")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ModelError("trajectory time must be finite and strictly increasing")
        object.__setattr__(self, "t", t)
        n = t.size
        for name, width in (("position", 3), ("velocity", 3), ("acceleration", 3), ("q", None),
                            ("qd", None), ("yaw", 0), ("alpha", 0), ("tilt", 0)):
            val = getattr(self, name)
            if val is None:
                continue
            val = np.asarray(val, dtype=float)
            ok = val.shape[0] == n and (val.ndim == 1 if width == 0 else val.ndim == 2)
            if ok and width not in (0, None):
                ok = val.shape[1] == width
            if not ok:
                raise ModelError(f"trajectory '{name}' has shape {val.shape}, expected {n} samples")
            if not np.all(np.isfinite(val)):
                raise ModelError(f"trajectory '{name}' has non-finite values")
            object.__setattr__(self, name, val)
        if self.rotation is not None:
            rot = np.asarray(self.rotation, dtype=float)
            if rot.shape != (n, 3, 3) or not np.all(np.isfinite(rot)):
                raise ModelError(f"trajectory 'rotation' has shape {rot.shape}, expected ({n}, 3, 3)")
            object.__setattr__(self, "rotation", rot)
        if self.position is None and self.q is None:
            raise ModelError("a trajectory needs container positions or joint positions")
        if self.acc_hold not in ("linear", "zoh"):
            raise ModelError(f"acc_hold must be 'linear' or 'zoh', got {self.acc_hold!r}")

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def n(self) -> int:
        return int(self.t.size)
