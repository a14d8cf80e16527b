"""The trajectory CSV: the contract between ``slosh plan``, ``slosh verify`` and other tools.

Layout::

    # robot: irb140                 optional metadata lines "# key: value" before the header;
    # tool: 0,0,0.1,180,0,0         verify takes them as defaults, flags override them
    # omega_n: 22.7
    # xi: 0.008
    # alpha_lim_deg: 15
    t_s,x_m,y_m,z_m,yaw_deg,q1_deg,...,q6_deg,qd1_degps,...,alpha_deg
    0.000000,0.522216910,0.000000000,0.335289340,0.000,...

Columns are ``name_unit``. Known names and their units:

=============  ==========================  ==========================================
name           units                       meaning
=============  ==========================  ==========================================
t              s, ms                       time, strictly increasing (required)
x, y, z        m, mm                       container frame origin in the robot base frame
yaw            deg, rad                    container heading about the vertical
q1 ... qN      deg, rad                    joint positions (IRC5: deg)
qd1 ... qdN    degps, radps                joint velocities
vx, vy, vz     mps, mmps                   container velocity (used for the end conditions)
ax, ay, az     mps2, mmps2                 container acceleration (used as the model input)
alpha          deg, rad                    a predicted sloshing angle (informational)
tilt           deg, rad                    container tilt from vertical (informational)
qw,qx,qy,qz    (none: dimensionless)       orientation of the container frame in the base frame
=============  ==========================  ==========================================

The orientation is a unit quaternion, scalar first (``q`` and ``-q`` are the same rotation),
the rotation of the container frame in the robot base frame; its z axis is the container's axis,
pointing up out of the liquid when upright. All four columns or none; a row is normalised
where a quaternion of norm within ``QUAT_NORM_TOL`` of 1 lies within half a printed step
(:func:`slosh_cli.core.certify.resolution.column_resolution`) of each component; any other is
refused with its line.

A file needs ``t`` and either all of ``x, y, z`` or the joints ``q1 .. qN``. Metadata keys
slosh knows: robot, flange, tool (x,y,z[,roll,pitch,yaw] in m and deg), omega_n (rad/s), xi,
alpha_lim_deg, sample_time (s), acceleration_hold (linear | zoh), source. Others are kept.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import InputError, ModelError, shown
from slosh_cli.io.atomic import atomic_write_text
from slosh_cli.io.csv_table import Table, parse_number, parse_table, read_table
from slosh_cli.io.text_line import meta_line

_UNITS = {
    "time": {"s": 1.0, "ms": 1e-3},
    "length": {"m": 1.0, "mm": 1e-3},
    "angle": {"deg": np.pi / 180.0, "rad": 1.0},
    "angvel": {"degps": np.pi / 180.0, "radps": 1.0},
    "vel": {"mps": 1.0, "mmps": 1e-3},
    "acc": {"mps2": 1.0, "mmps2": 1e-3},
}
_FIXED = {"t": "time", "x": "length", "y": "length", "z": "length", "yaw": "angle",
          "vx": "vel", "vy": "vel", "vz": "vel", "ax": "acc", "ay": "acc", "az": "acc",
          "alpha": "angle", "tilt": "angle"}
_JOINT = re.compile(r"^(q|qd)([1-9][0-9]*)$")
_QUAT = ("qw", "qx", "qy", "qz")
"""The orientation columns: dimensionless, written without a unit suffix."""
QUAT_NORM_TOL = 1e-6
"""A quaternion row whose norm is farther than this from 1 is refused (not normalised)."""


@dataclass(frozen=True)
class TrajectoryFile:
    traj: Trajectory
    meta: dict[str, str] = field(default_factory=dict)
    meta_lines: dict[str, int] = field(default_factory=dict)
    path: str = ""
    lines: np.ndarray | None = None
    """1-based line of each sample (for messages)."""
    columns: dict[str, str] = field(default_factory=dict)
    """Quantity name (t, x, ax, q3, ...) -> the file's column name (t_s, x_mm, ax_mps2, q3_deg)."""

    def line_of(self, index: int) -> int | None:
        return None if self.lines is None else int(self.lines[index])

    def require_joints(self, n: int, what: str) -> np.ndarray:
        """The joint positions (N, n), rad; InputError naming the file if it has none or another
        number of joint columns (an IRC5's robot has 6 axes: a missing column was written as
        0 deg by the RAPID and EGM outputs)."""
        q = self.traj.q
        if q is None:
            raise InputError(f"{what} needs joint positions ({', '.join(f'q{i}_deg' for i in range(1, n + 1))})",
                             path=self.path, field="q1_deg")
        if q.shape[1] != n:
            have = ", ".join(self.columns.get(f"q{i}", f"q{i}") for i in range(1, q.shape[1] + 1))
            raise InputError(f"{what} needs {n} joint columns (q1_deg ... q{n}_deg), the file has "
                             f"{q.shape[1]} ({have})", path=self.path, field=f"q{min(q.shape[1], n) + 1}_deg"
                             if q.shape[1] < n else f"q{q.shape[1]}_deg")
        return q

    def meta_float(self, key: str) -> float | None:
        """A numeric metadata value, or None if absent; InputError naming the line if not a number."""
        if key not in self.meta:
            return None
        val = parse_number(self.meta[key].strip())
        if val is None:
            raise InputError(f"metadata '{key}' must be a number, got '{shown(self.meta[key])}'",
                             path=self.path, line=self.meta_lines.get(key), field=key)
        if not np.isfinite(val):
            raise InputError(f"metadata '{key}' must be finite", path=self.path,
                             line=self.meta_lines.get(key), field=key)
        return val


def _suggest(name: str) -> str:
    """A column name with its default unit, for messages (``z`` -> ``z_m``)."""
    m = _JOINT.match(name)
    kind = ("angle" if m.group(1) == "q" else "angvel") if m else _FIXED[name]
    return f"{name}_{next(iter(_UNITS[kind]))}"


def _parse_columns(table: Table) -> dict[str, tuple[str, float]]:
    """Column name -> (quantity name, factor to SI). Rejects unknown names and units."""
    out = {}
    for col in table.columns:
        if col in _QUAT:
            out[col] = (col, 1.0)
            continue
        name, sep, unit = col.rpartition("_")
        if not sep:
            raise InputError(f"column '{col}' has no unit: write it as name_unit (e.g. t_s, x_m, q1_deg)",
                             path=table.path, line=table.header_line, field=col)
        m = _JOINT.match(name)
        kind = ("angle" if m.group(1) == "q" else "angvel") if m else _FIXED.get(name)
        if kind is None:
            raise InputError(f"unknown column '{col}'; known: t, x, y, z, yaw, q1..qN, qd1..qdN, "
                             "vx, vy, vz, ax, ay, az, alpha, tilt (each with a unit suffix), "
                             "qw, qx, qy, qz (no suffix)",
                             path=table.path, line=table.header_line, field=col)
        if unit not in _UNITS[kind]:
            raise InputError(f"unknown unit '{unit}' for '{name}'; valid: {', '.join(_UNITS[kind])}",
                             path=table.path, line=table.header_line, field=col)
        if name in out:
            # the same quantity twice (y_m and y_mm, or y_m twice): which one would be meant?
            raise InputError(f"columns '{out[name][0]}' and '{col}' give the same quantity '{name}'; "
                             "keep one of them", path=table.path, line=table.header_line, field=col)
        out[name] = (col, _UNITS[kind][unit])
    return out


def _rotations(table: Table, cols: dict, path: str) -> np.ndarray | None:
    """The quaternion columns as rotation matrices (N, 3, 3), or None without them."""
    present = [c for c in _QUAT if c in cols]
    if not present:
        return None
    if len(present) != 4:
        missing = [c for c in _QUAT if c not in cols]
        raise InputError(f"the orientation needs all of qw, qx, qy, qz; missing {', '.join(missing)}",
                         path=path, line=table.header_line, field=missing[0])
    quat = np.stack([table.column(c) for c in _QUAT], axis=1)
    norm = np.linalg.norm(quat, axis=1)
    from slosh_cli.core.certify.resolution import column_resolution

    # exact to its printed digits, as every column: refused only where no unit quaternion lies
    # within half a printed step of every component (the box's nearest and farthest norms)
    half = 0.5 * np.array([column_resolution(quat[:, i], table.step(c))
                           for i, c in enumerate(_QUAT)])
    near = np.linalg.norm(np.maximum(np.abs(quat) - half, 0.0), axis=1)
    far = np.linalg.norm(np.abs(quat) + half, axis=1)
    bad = np.nonzero((far < 1.0 - QUAT_NORM_TOL) | (near > 1.0 + QUAT_NORM_TOL))[0]
    if bad.size:
        k = int(bad[0])
        raise InputError(f"the quaternion (qw, qx, qy, qz) has norm {norm[k]:.9g}; a unit quaternion "
                         f"is needed (norm within {QUAT_NORM_TOL:.0e} of 1, each component to half "
                         f"its column's printed step)", path=path, line=int(table.lines[k]),
                         field="qw")
    return quaternion_matrices(quat / norm[:, None])


def quaternion_matrices(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of unit quaternions (N, 4), scalar first."""
    w, x, y, z = (quat[:, i] for i in range(4))
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1),
    ], axis=1)


def matrix_quaternions(rot: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4), scalar first and >= 0, of rotation matrices (N, 3, 3)."""
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_matrix(rot).as_quat()
    quat = np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=1)
    return quat * np.where(quat[:, :1] < 0, -1.0, 1.0)


_ARRAYS = {"t": ["t"], "position": ["x", "y", "z"], "yaw": ["yaw"], "velocity": ["vx", "vy", "vz"],
           "acceleration": ["ax", "ay", "az"]}
"""The trajectory's arrays and the columns each is read from (in this order)."""


def read_trajectory(path: str | Path) -> TrajectoryFile:
    """Read and validate a trajectory CSV into SI units."""
    return trajectory_from_table(read_table(str(path)), str(path))


def parse_trajectory(text: str, path: str) -> TrajectoryFile:
    """:func:`read_trajectory` of CSV text already in memory (``path`` names it in errors)."""
    return trajectory_from_table(parse_table(text, path), path)


def trajectory_from_table(table: Table, path: str) -> TrajectoryFile:
    """The validated trajectory of a parsed CSV table (SI units)."""
    cols = _parse_columns(table)

    def get(name: str) -> np.ndarray:
        col, factor = cols[name]
        return table.column(col) * factor

    def group(names: list[str], what: str) -> np.ndarray | None:
        present = [n for n in names if n in cols]
        if not present:
            return None
        if len(present) != len(names):
            missing = [_suggest(n) for n in names if n not in cols]
            raise InputError(f"{what} needs all of {', '.join(names)}; missing {', '.join(missing)}",
                             path=path, line=table.header_line)
        return np.stack([get(n) for n in names], axis=1)

    if "t" not in cols:
        raise InputError("missing the time column 't_s'", path=path, line=table.header_line, field="t_s")
    table.require_increasing(cols["t"][0])
    t = get("t")
    _check_sample_time(t, table, path, cols["t"][0])
    position = group(_ARRAYS["position"], "the container position")
    nq = max([int(m.group(2)) for m in (_JOINT.match(n) for n in cols) if m and m.group(1) == "q"], default=0)
    q = group([f"q{i}" for i in range(1, nq + 1)], "the joint positions") if nq else None
    nqd = max([int(m.group(2)) for m in (_JOINT.match(n) for n in cols) if m and m.group(1) == "qd"], default=0)
    qd = group([f"qd{i}" for i in range(1, nqd + 1)], "the joint velocities") if nqd else None
    if qd is not None and (q is None or qd.shape[1] != q.shape[1]):
        raise InputError("joint velocity columns qd1..qdN need matching joint columns q1..qN",
                         path=path, line=table.header_line)
    if position is None and q is None:
        raise InputError("needs the container position (x_m, y_m, z_m) or joint columns (q1_deg ...)",
                         path=path, line=table.header_line)
    hold = table.meta.get("acceleration_hold", "linear").strip()
    if hold not in ("linear", "zoh"):
        raise InputError(f"acceleration_hold must be 'linear' or 'zoh', got '{hold}'", path=path,
                         line=table.meta_lines.get("acceleration_hold"), field="acceleration_hold")
    try:
        traj = Trajectory(t=t, position=position, yaw=get("yaw") if "yaw" in cols else None, q=q, qd=qd,
                          steps=_printed_steps(table, cols, nq, nqd),
                          velocity=group(_ARRAYS["velocity"], "the container velocity"),
                          acceleration=group(_ARRAYS["acceleration"], "the container acceleration"),
                          alpha=get("alpha") if "alpha" in cols else None,
                          tilt=get("tilt") if "tilt" in cols else None, acc_hold=hold,
                          rotation=_rotations(table, cols, path))
    except ModelError as exc:
        raise InputError(str(exc), path=path) from exc
    return TrajectoryFile(traj=traj, meta=dict(table.meta), meta_lines=dict(table.meta_lines), path=path,
                          lines=np.asarray(table.lines), columns={k: v[0] for k, v in cols.items()})


def _printed_steps(table: Table, cols: dict, nq: int, nqd: int) -> dict[str, np.ndarray]:
    """Per array of the trajectory, each column's printed step in SI: found in the column's
    unit from its text and values (:func:`slosh_cli.core.certify.resolution.column_resolution`),
    then converted (a degree column's step is not found from its values in radians)."""
    from slosh_cli.core.certify.resolution import column_resolution

    names = {**_ARRAYS, "q": [f"q{i}" for i in range(1, nq + 1)],
             "qd": [f"qd{i}" for i in range(1, nqd + 1)]}
    out = {}
    for array, members in names.items():
        if not members or not all(m in cols for m in members):
            continue
        out[array] = np.array([column_resolution(table.column(cols[m][0]), table.step(cols[m][0]))
                               * cols[m][1] for m in members])
    return out


SAMPLE_TIME_FACTOR = 20.0
"""How far the median step of the time column may be from a ``# sample_time:`` line (s) before
the file is refused as contradicting itself. The line is otherwise informational, so only a
unit error is refused: times in ms under ``t_s`` against ``sample_time: 0.004`` (1000x), not a
file decimated or resampled with the line kept (2-10x)."""


def _check_sample_time(t: np.ndarray, table, path: str, column: str) -> None:
    """Refuse a time column (``column``, already in s) that contradicts the file's own
    ``# sample_time:`` by a unit's factor; a line that is not one number > 0 is not checked."""
    if "sample_time" not in table.meta or t.size < 2:
        return
    dt = parse_number(table.meta["sample_time"].strip())
    if dt is None or not (np.isfinite(dt) and dt > 0):
        return
    step = float(np.median(np.diff(t)))
    if not dt / SAMPLE_TIME_FACTOR <= step <= dt * SAMPLE_TIME_FACTOR:
        raise InputError(f"the time column '{column}' steps by {step:g} s (median) but the file "
                         f"says 'sample_time: {dt:g}' (s): is '{column}' in the unit its name "
                         "says? (or correct the metadata line)", path=path,
                         line=table.meta_lines.get("sample_time"), field="sample_time")


def trajectory_to_csv(traj: Trajectory, meta: dict | None = None) -> str:
    """The CSV text of a trajectory (SI in, deg at the joints, m for positions)."""
    names: list[str] = ["t_s"]
    blocks: list[np.ndarray] = [traj.t[:, None]]
    fmts: list[str] = ["%.6f"]

    def add(cols: list[str], data: np.ndarray, fmt: str) -> None:
        names.extend(cols)
        blocks.append(data.reshape(traj.n, -1))
        fmts.extend([fmt] * len(cols))

    if traj.position is not None:
        add(["x_m", "y_m", "z_m"], traj.position, "%.9f")
    if traj.yaw is not None:
        add(["yaw_deg"], np.degrees(traj.yaw), "%.6f")
    if traj.q is not None:
        add([f"q{i + 1}_deg" for i in range(traj.q.shape[1])], np.degrees(traj.q), "%.9f")
    if traj.qd is not None:
        add([f"qd{i + 1}_degps" for i in range(traj.qd.shape[1])], np.degrees(traj.qd), "%.7f")
    if traj.velocity is not None:
        add(["vx_mps", "vy_mps", "vz_mps"], traj.velocity, "%.9f")
    if traj.acceleration is not None:
        add(["ax_mps2", "ay_mps2", "az_mps2"], traj.acceleration, "%.9f")
    if traj.alpha is not None:
        add(["alpha_deg"], np.degrees(traj.alpha), "%.6f")
    if traj.tilt is not None:
        add(["tilt_deg"], np.degrees(traj.tilt), "%.6f")
    if traj.rotation is not None:
        add(list(_QUAT), matrix_quaternions(traj.rotation), "%.12f")
    meta = dict(meta or {})
    if traj.acceleration is not None:
        meta.setdefault("acceleration_hold", traj.acc_hold)
    # a value may be free text (source: the path file's name): one line each, or the file would
    # not read back (io/text_line.py)
    lines = [meta_line(k, v) for k, v in meta.items()]
    lines.append(",".join(names))
    data = np.hstack(blocks)
    row_fmt = ",".join(fmts)
    lines.extend(row_fmt % tuple(row) for row in data)
    return "\n".join(lines) + "\n"


def write_trajectory(path: str | Path, traj: Trajectory, meta: dict | None = None) -> None:
    """Write a trajectory CSV atomically (temporary file + rename)."""
    atomic_write_text(path, trajectory_to_csv(traj, meta))
