"""A RAPID module (ABB IRC5) that replays a planned joint trajectory with ``MoveAbsJ ... \\T:=``.

Layout (see ``docs/plan.md``)::

    MODULE SloshTraj
      ! header comments: source, robot, tool, sample spacing, motion time
      CONST num n_points := N;
      CONST jointtarget jt{N} := [[[j1,...,j6],[9E9,9E9,9E9,9E9,9E9,9E9]], ...];   ! deg
      CONST num dur{N} := [0, 0.048, ...];     ! s, time of the move *to* point i
      PROC main()
        MoveAbsJ jt{1}, v100, fine, tool0;                     ! go to the start and stop there
        FOR i FROM 2 TO n_points - 1 DO
          MoveAbsJ jt{i}, v1000 \\T:=dur{i}, z1, tool0;        ! blended, timed
        ENDFOR
        MoveAbsJ jt{n_points}, v1000 \\T:=dur{n_points}, fine, tool0;
      ENDPROC
    ENDMODULE

Decimation: the 4 ms controller samples are far too dense for RAPID (controller error 50078), so
one point is kept every ``spacing`` seconds (default 0.048 s = 12 samples at 4 ms), plus every
stop's arrival sample and the last sample of the motion. ``\\T`` is the time between consecutive
kept points, so the total time is the planned motion time. RAPID interpolates between the points
with its own profile; stream the full-rate trajectory with EGM where that matters.
"""

from __future__ import annotations

import re

import numpy as np

from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import InputError

DEFAULT_SPACING = 0.048
"""Default time between RAPID points, s."""


def decimate(t: np.ndarray, spacing: float, keep: list[int] | None = None, end: int | None = None) -> np.ndarray:
    """Indices of the samples kept: one every ``spacing`` s, plus ``keep`` and the last (``end``)."""
    if not spacing > 0:
        raise InputError(f"RAPID point spacing must be > 0 s, got {spacing}", field="--rapid-spacing")
    end = len(t) - 1 if end is None else int(end)
    idx = [0]
    for i in range(1, end + 1):
        if t[i] - t[idx[-1]] >= spacing - 1e-9:
            idx.append(i)
    idx = set(idx) | {end} | {k for k in (keep or []) if 0 <= k <= end}
    return np.array(sorted(idx))


def rapid_module(traj: Trajectory, spacing: float = DEFAULT_SPACING, keep: list[int] | None = None,
                 end: int | None = None, name: str = "SloshTraj", comments: list[str] | None = None) -> str:
    """The text of the RAPID module (see the module docstring)."""
    if traj.q is None:
        raise InputError("a RAPID module needs joint positions in the trajectory")
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,31}", name):
        raise InputError(f"RAPID module name must be an identifier (letter, then letters/digits/_), got '{name}'")
    idx = decimate(traj.t, spacing, keep, end)
    if idx.size < 2:
        raise InputError("the trajectory is too short for a RAPID module (needs 2 points)")
    q = np.degrees(traj.q[idx])
    nq = q.shape[1]
    if nq > 6:
        raise InputError(f"RAPID jointtargets hold 6 robot axes, the robot has {nq}")
    q6 = np.zeros((len(idx), 6))
    q6[:, :nq] = np.round(q, 4) + 0.0  # no "-0.0000"
    dur = np.concatenate([[0.0], np.diff(traj.t[idx])])
    n = len(idx)
    lines = [f"MODULE {name}"]
    for c in comments or []:
        lines.append(f"  ! {c}")
    lines += [f"  ! {n} points, one every {spacing:g} s (plus stops), motion time {traj.t[idx[-1]] - traj.t[idx[0]]:.3f} s",
              "  ! joint values in deg; dur{i} = time of the move to point i in s",
              f"  CONST num n_points := {n};",
              f"  CONST jointtarget jt{{{n}}} := ["]
    for k in range(n):
        vals = ",".join(f"{v:.4f}" for v in q6[k])
        sep = "," if k < n - 1 else ""
        lines.append(f"    [[{vals}],[9E9,9E9,9E9,9E9,9E9,9E9]]{sep}")
    lines.append("  ];")
    lines.append(f"  CONST num dur{{{n}}} := [")
    for k0 in range(0, n, 10):
        chunk = ",".join(f"{d:.4f}" for d in dur[k0:k0 + 10])
        lines.append(f"    {chunk}{',' if k0 + 10 < n else ''}")
    lines.append("  ];")
    lines += ["  PROC main()",
              "    MoveAbsJ jt{1}, v100, fine, tool0;",
              "    FOR i FROM 2 TO n_points - 1 DO",
              "      MoveAbsJ jt{i}, v1000 \\T:=dur{i}, z1, tool0;",
              "    ENDFOR",
              "    MoveAbsJ jt{n_points}, v1000 \\T:=dur{n_points}, fine, tool0;",
              "  ENDPROC",
              "ENDMODULE"]
    return "\n".join(lines) + "\n"


def parse_rapid(text: str) -> tuple[np.ndarray, np.ndarray]:
    """Joint targets (N, 6) deg and durations (N,) s of a module written by :func:`rapid_module`."""
    jt = re.findall(r"\[\[([-0-9.,eE]+)\],\[9E9", text)
    q = np.array([[float(v) for v in row.split(",")] for row in jt])
    m = re.search(r"CONST num dur\{\d+\} := \[(.*?)\];", text, re.S)
    dur = np.array([float(v) for v in m.group(1).replace("\n", "").split(",")]) if m else np.array([])
    return q, dur
