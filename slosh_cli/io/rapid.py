"""RAPID modules (ABB IRC5) for a planned joint trajectory: a ``MoveAbsJ ... \\T:=`` replay that
fits into a cell, and the robot side of EGM streaming (:mod:`slosh_cli.io.rapid_egm`).

The replay module (points chosen by :mod:`slosh_cli.core.execute.replay_points`)::

    MODULE <name>_mod
      ! what was certified (model, alpha_max, limit), the points, what was merged or dropped
      LOCAL CONST num n_points := N;
      LOCAL CONST jointtarget jt{N} := [[[j1,...,j6],[9E9,9E9,9E9,9E9,9E9,9E9]], ...];   ! deg
      LOCAL CONST num dur{N} := [0, 0.048, ...];    ! s, time of the move *to* point i
      LOCAL CONST bool at_stop{N} := [TRUE, FALSE, ...];   ! a planned stop: fine
      LOCAL CONST num dwell{N} := [0, ...];         ! s waited after arriving at point i
      LOCAL CONST num start_tol := 0.1;             ! deg
      LOCAL PERS tooldata <name>_tool := [TRUE,[[x,y,z],[q1,q2,q3,q4]],[mass,[cx,cy,cz],[1,0,0,0],0,0,0]];
      PROC <name>()
        ! start guard: CJointT() against jt{1}; a message and Stop instead of a joint move
        FOR i FROM 2 TO n_points DO
          IF at_stop{i} THEN
            MoveAbsJ jt{i}, v1000 \\T:=dur{i}, fine, <name>_tool;
            IF dwell{i} > 0 WaitTime dwell{i};
          ELSE
            MoveAbsJ jt{i}, v1000 \\T:=dur{i}, z1, <name>_tool;
          ENDIF
        ENDFOR
      ENDPROC
    ENDMODULE

Every datum is ``LOCAL``: only the procedure is global, under a name of the caller's choice, so
the module loads beside a cell's own main module. The controller's path planner still chooses
the speed profile inside each move and blends inside the zones: the certificate is for the
sampled trajectory, which EGM (``slosh stream``) executes as it is.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from slosh_cli.core.execute.replay_points import ReplayPoints
from slosh_cli.core.robot.model import Tool
from slosh_cli.errors import InputError
from slosh_cli.io.rapid_names import (
    MODULE_NAMES,
    NAME_MAX,
    PREDEFINED_NAMES,
    PREDEFINED_PATTERNS,
    RESERVED_WORDS,
    check_name,
    name_from_file,
)
from slosh_cli.io.text_line import one_line

DEFAULT_TOOL_MASS_KG = 1.0
"""Payload assumed when the path file gives no ``tool.mass_kg`` (with a warning): 1 kg."""

RATED_PAYLOAD_KG = {"irb140": 6.0}
"""Handling capacity of the built-in robots, kg (ABB, IRB 140 product specification: 6 kg): a
tooldata mass above it overloads the axes, and is refused."""
MAX_COG_M = 1.0
"""Largest distance of a tooldata's centre of gravity from tool0 for the built-in robots, m: the
IRB 140's load diagram ends within 0.3 m; a metre is a typo (mm for m), not a tool. (A URDF
robot's payload and reach are its own: not checked.)"""


def payload_problem(mass: float | None, cog, robot: str) -> str | None:
    """What is wrong with a tooldata payload (``mass`` kg, ``cog`` (3,) m on tool0) for
    ``robot`` (a built-in name or a URDF), or None."""
    cap = RATED_PAYLOAD_KG.get(robot)
    if mass is not None and cap is not None and mass > cap:
        return (f"tool mass {mass:g} kg is above the {robot}'s rated payload of {cap:g} kg: "
                "the controller would be overloaded (give the container's mass in kg)")
    if cog is not None and cap is not None and float(np.linalg.norm(cog)) > MAX_COG_M:
        return (f"the tool's centre of gravity is {float(np.linalg.norm(cog)):g} m from tool0 "
                f"(at most {MAX_COG_M:g} m; cog_m is in metres)")
    return None


ZONE = "z1"
"""Zone of the moving points (1 mm): blends the replay's corners, never at a stop."""

START_TOL_DEG = 0.1
"""Largest joint offset from the first point at which the procedure starts, deg."""

STRING_MAX = 80
"""Longest RAPID string value (ABB, RAPID kernel: string constants hold up to 80 characters)."""

@dataclass(frozen=True)
class ToolData:
    """The RAPID ``tooldata``: TCP offset on tool0 (m, rotation as URDF rpy deg), payload mass
    (kg) and centre of gravity on tool0 (m); ``assumed`` if the mass was not given."""

    tool: Tool
    mass: float = DEFAULT_TOOL_MASS_KG
    cog: tuple[float, float, float] | None = None
    assumed: bool = True

    def rapid(self) -> str:
        from scipy.spatial.transform import Rotation

        x, y, z = (1000 * v for v in self.tool.xyz)
        qx, qy, qz, qw = Rotation.from_matrix(self.tool.rotation).as_quat()
        if qw < 0:
            qx, qy, qz, qw = -qx, -qy, -qz, -qw
        cx, cy, cz = (1000 * v for v in (self.cog if self.cog is not None else self.tool.xyz))
        return (f"[TRUE,[[{_n(x)},{_n(y)},{_n(z)}],[{_q(qw)},{_q(qx)},{_q(qy)},{_q(qz)}]],"
                f"[{_n(self.mass)},[{_n(cx)},{_n(cy)},{_n(cz)}],[1,0,0,0],0,0,0]]")


def _n(v: float) -> str:
    """A length (mm) or a mass (kg) as RAPID reads it: 9 significant digits (``:g``'s 6 rounded
    1234567.8 mm to 1.23457e+06), and a mass that rounds to 0 keeps its value (0 would be no
    payload)."""
    text = f"{round(v, 4) + 0.0:.9g}"
    return text if float(text) != 0.0 or v == 0.0 else f"{v:.9g}"


def _q(v: float) -> str:
    return f"{round(v, 9) + 0.0:.9g}"


def rapid_comment(text: str) -> str:
    """A ``!`` comment line's text: a comment runs to the end of the line, so free text (a file
    name, a metadata value) must hold no line break; ASCII only (io/text_line.py)."""
    return one_line(text, ascii_only=True)


def rapid_string(text: str) -> str:
    """``text`` as a RAPID string literal, quotes included: ``"`` and ``\\`` written twice,
    every other character outside printable ASCII as its ISO 8859-1 code ``\\hh`` (RAPID's
    character set; ``?`` beyond it), at most STRING_MAX characters (RAPID kernel: strings)."""
    out = []
    for ch in text:
        o = ord(ch)
        if ch in '"\\':
            out.append(ch * 2)
        elif 0x20 <= o < 0x7f:
            out.append(ch)
        else:
            out.append(f"\\{o:02X}" if o < 0x100 else "?")
    if len(text) > STRING_MAX:
        raise InputError(f"a RAPID string holds at most {STRING_MAX} characters, got {len(text)}: "
                         f"'{one_line(text[:40], ascii_only=True)}...'")
    return '"' + "".join(out) + '"'


def jointtarget(q_deg: np.ndarray) -> str:
    if len(q_deg) > 6:
        raise InputError(f"RAPID jointtargets hold 6 robot axes, the trajectory has {len(q_deg)}")
    q6 = np.zeros(6)
    q6[:len(q_deg)] = np.round(q_deg, 4) + 0.0  # no "-0.0000"
    return f"[[{','.join(f'{v:.4f}' for v in q6)}],[9E9,9E9,9E9,9E9,9E9,9E9]]"


def _array(values: list[str], per_line: int, indent: str = "    ") -> list[str]:
    lines = []
    for k in range(0, len(values), per_line):
        chunk = ",".join(values[k:k + per_line])
        lines.append(f"{indent}{chunk}{',' if k + per_line < len(values) else ''}")
    return lines


def start_guard(name: str, first: str) -> list[str]:
    """Lines of a procedure body: stop with a message unless CJointT() is at ``first`` (a
    jointtarget datum) within start_tol on every axis."""
    lines = ["    now := CJointT();"]
    for ax in range(1, 7):
        d = f"Abs(now.robax.rax_{ax} - {first}.robax.rax_{ax})"
        lines.append(f"    IF {d} > off off := {d};")
    lines += ["    IF off > start_tol THEN",
              f"      TPWrite {rapid_string(f'{name}: not at the first point; largest joint offset (deg)')}"
              "\\Num:=off;",
              f"      TPWrite {rapid_string(f'{name}: move there, container upright, then start again')};",
              "      Stop;",
              "      RETURN;",
              "    ENDIF"]
    return lines


def replay_module(q_deg: np.ndarray, pts: ReplayPoints, name: str, tool: ToolData,
                  header: list[str]) -> str:
    """The replay module's text: joints ``q_deg`` (N, nq) of the samples, the chosen points."""
    check_name(name)
    n = pts.n
    if n < 2:
        raise InputError("the trajectory is too short for a RAPID module (needs 2 points)")
    lines = [f"MODULE {name}_mod"]
    lines += [f"  ! {rapid_comment(c)}" for c in header]
    lines += [f"  ! {n} points ({int(pts.fine.sum())} stops: fine; the others {ZONE}), motion time "
              f"{float(np.sum(pts.dur) + np.sum(pts.dwell[:-1])):.3f} s",
              "  ! jt: joints in deg; dur{i}: s, time of the move to point i; dwell{i}: s waited there"]
    lines += [f"  ! {rapid_comment(note)}" for note in pts.notes]
    lines += [f"  LOCAL CONST num n_points := {n};", f"  LOCAL CONST jointtarget jt{{{n}}} := ["]
    lines += _array([jointtarget(q_deg[k]) for k in pts.index], 1)
    lines += ["  ];", f"  LOCAL CONST num dur{{{n}}} := ["]
    lines += _array([f"{d:.4f}" for d in pts.dur], 10)
    # not "stop": RAPID is case-insensitive and module data hides an instruction of the same
    # name (Technical reference manual - RAPID overview, "Scope of data"): the guard's Stop
    lines += ["  ];", f"  LOCAL CONST bool at_stop{{{n}}} := ["]
    lines += _array(["TRUE" if f else "FALSE" for f in pts.fine], 10)
    lines += ["  ];", f"  LOCAL CONST num dwell{{{n}}} := ["]
    lines += _array([f"{d:.4f}" for d in pts.dwell], 10)
    lines += ["  ];", f"  LOCAL CONST num start_tol := {START_TOL_DEG:g};",
              f"  LOCAL PERS tooldata {name}_tool := {tool.rapid()};",
              f"  PROC {name}()", "    VAR jointtarget now;", "    VAR num off := 0;"]
    lines += start_guard(name, "jt{1}")
    lines += ["    IF dwell{1} > 0 WaitTime dwell{1};",
              "    FOR i FROM 2 TO n_points DO",
              "      IF at_stop{i} THEN",
              f"        MoveAbsJ jt{{i}}, v1000 \\T:=dur{{i}}, fine, {name}_tool;",
              "        IF dwell{i} > 0 WaitTime dwell{i};",
              "      ELSE",
              f"        MoveAbsJ jt{{i}}, v1000 \\T:=dur{{i}}, {ZONE}, {name}_tool;",
              "      ENDIF",
              "    ENDFOR",
              "  ENDPROC",
              "ENDMODULE"]
    return "\n".join(lines) + "\n"


def parse_replay(text: str) -> dict[str, np.ndarray]:
    """The data arrays of a module written by :func:`replay_module`: jt (N, 6) deg, dur, stop, dwell."""
    jt = re.findall(r"\[\[([-0-9.,eE]+)\],\[9E9", text)
    out = {"jt": np.array([[float(v) for v in row.split(",")] for row in jt])}
    for key, name, conv in (("dur", "dur", float), ("dwell", "dwell", float),
                            ("stop", "at_stop", lambda v: v == "TRUE")):
        m = re.search(rf"CONST (?:num|bool) {name}\{{\d+\}} := \[(.*?)\];", text, re.DOTALL)
        out[key] = np.array([conv(v.strip()) for v in m.group(1).replace("\n", "").split(",")]) if m else np.array([])
    return out


__all__ = [
    "DEFAULT_TOOL_MASS_KG",
    "START_TOL_DEG",
    "ZONE",
    "ToolData",
    "MODULE_NAMES",
    "PREDEFINED_NAMES",
    "PREDEFINED_PATTERNS",
    "NAME_MAX",
    "RESERVED_WORDS",
    "check_name",
    "jointtarget",
    "name_from_file",
    "parse_replay",
    "rapid_comment",
    "rapid_string",
    "replay_module",
    "start_guard",
]
