"""Robot descriptions: the built-in IRB 140 or any URDF file, plus a tool offset."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

from slosh_cli.core.robot.model import RobotModel, Tool
from slosh_cli.errors import InputError, KinematicsError, shown
from slosh_cli.io.csv_table import parse_numbers
from slosh_cli.io.input_file import read_text
from slosh_cli.io.native_output import captured_stderr

BUILTIN = {"irb140": ("irb140.urdf", "tool0")}
"""Built-in robots: name -> (URDF shipped in slosh_cli/robots, flange frame)."""


def load_robot(spec: str, tool: Tool = Tool(), flange: str | None = None,
               acc_limits_deg: list[float] | None = None) -> RobotModel:
    """Build a robot from a built-in name or a URDF path.

    Args:
        spec: ``irb140`` or a path to a ``.urdf`` file.
        tool: container frame relative to the flange.
        flange: flange frame name (required for a URDF file; ``tool0`` for built-ins).
        acc_limits_deg: joint acceleration limits, deg/s^2 (default: the robot's documented default).
    """
    if spec in BUILTIN:
        fname, default_flange = BUILTIN[spec]
        xml = resources.files("slosh_cli.robots").joinpath(fname).read_text(encoding="utf-8")
        flange = flange or default_flange
        name = spec
    else:
        p = Path(spec)
        if not spec.strip() or (p.suffix.lower() != ".urdf" and not p.exists()):
            raise InputError(f"unknown robot '{spec}': use one of {', '.join(BUILTIN)} or a .urdf file",
                             field="robot")
        xml = read_text(p, "URDF file", 64 * 1024 * 1024)
        if flange is None:
            raise InputError("a URDF robot needs the flange frame name (--flange or robot.flange)",
                             path=spec, field="flange")
        name = spec
    acc = None if acc_limits_deg is None else np.radians(np.asarray(acc_limits_deg, dtype=float))
    try:
        with captured_stderr() as said:   # urdfdom prints its parse errors itself
            return RobotModel(xml, flange, tool, acc_limits=acc, name=name)
    except KinematicsError as exc:
        detail = said.first_line()
        raise InputError(f"{exc}" + (f" (urdfdom: {shown(detail, 120)})" if detail else ""),
                         path=None if spec in BUILTIN else spec, field="robot") from exc


def parse_tool(text: str) -> Tool:
    """Parse a tool flag ``X,Y,Z[,ROLL,PITCH,YAW]`` (m, deg)."""
    vals = parse_numbers(text.strip().rstrip(","))
    if vals is None:
        raise InputError(f"tool must be 'x,y,z[,roll,pitch,yaw]' in m and deg, got '{shown(text)}'",
                         field="tool")
    if len(vals) not in (3, 6):
        raise InputError(f"tool must have 3 or 6 numbers (x,y,z m [,roll,pitch,yaw deg]), got {len(vals)}",
                         field="tool")
    try:
        return Tool(tuple(vals[:3]), tuple(vals[3:]) if len(vals) == 6 else (0.0, 0.0, 0.0))
    except KinematicsError as exc:
        raise InputError(str(exc), field="tool") from exc


def format_tool(tool: Tool) -> str:
    """Inverse of parse_tool."""
    return ",".join(f"{v:g}" for v in (*tool.xyz, *tool.rpy_deg))
