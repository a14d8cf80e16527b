"""The path file of ``slosh plan`` (YAML).

Schema (SI unless the key says ``_deg``)::

    robot: irb140                 # or {urdf: robot.urdf, flange: tool0}  (path relative to this file)
    tool: {xyz: [0, 0, 0.10], rpy_deg: [180, 0, 0]}   # container frame w.r.t. the flange; z must point up
                                  # optional payload for the RAPID tooldata: mass_kg: 0.6 (kg),
                                  # cog_m: [0, 0, 0.08] (centre of gravity on the flange, m;
                                  # default the container frame origin); without mass_kg the
                                  # module assumes 1 kg and says so
    start_deg: [0, 20, 10, 0, 60, 0]                   # joints at rest; the container must be upright
    waypoints:                    # container frame origin in the base frame (m), heading (deg)
      - {xyz: [0.45, 0.25, 0.40], yaw_deg: 0}          # yaw_deg optional: keep the previous heading
      - {xyz: [0.45, -0.25, 0.40], pass: false, name: drop}   # pass: true = do not stop here
    limits: {velocity: 1.0, acceleration: 5.0, jerk: 100.0,  # m/s, m/s^2, m/s^3 (each axis x, y, z)
             yaw_velocity_deg: 90, yaw_acceleration_deg: 360}  # deg/s, deg/s^2 (yaw_jerk_deg optional,
                                                               # default 10 x yaw_acceleration_deg / s)
                                  # tilt_deg: 30 -- largest container tilt from vertical with
                                  # `slosh plan --orientation tilt` (deg, optional, default 30)
    joint_acceleration_deg: [500, 500, 500, 1000, 1000, 1500]  # optional, deg/s^2 (default: robot's)
    sample_time: 0.004            # optional, s (default 0.004, the IRC5/EGM cycle)
    liquid: {omega_n: 22.7, xi: 0.008}   # or  model: model.yaml  (a `slosh model`/`identify` file)
    alpha_lim_deg: 15             # optional; --alpha-lim overrides; omit for no limit
    # optional planner settings
    margin: 0.05                  # planning limit = alpha_lim (1 - margin)
    settle_time: 0.5              # s of hold simulated (and written) after the last stop
    pass_radius: 0.005            # m, see slosh_cli.core.reactive.reference.OtgReference
    pass_speed: 0.5               # share of the velocity limit at pass-through waypoints

Errors name the file, the line and the key. The last waypoint must be a stop; every waypoint must
be reachable upright (checked with inverse kinematics, seeded from the previous waypoint's joints).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from slosh_cli.budget import check_plan_cycles
from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.paths import TaskLimits, Waypoint, reachable_limits, vertical_held
from slosh_cli.core.reactive.planner import PlanOptions
from slosh_cli.core.robot.model import RobotModel, Tool
from slosh_cli.core.robot.model import SINGULAR_CONDITION
from slosh_cli.core.robot.reach import solve_upright_ik
from slosh_cli.core.tilt_plan.planner import DEFAULT_TILT_DEG
from slosh_cli.errors import InputError, KinematicsError, shown
from slosh_cli.io.csv_table import parse_number
from slosh_cli.io.input_file import require_regular
from slosh_cli.io.model_file import ModelFile, model_from_mapping, read_model
from slosh_cli.io.robot_file import format_tool, load_robot
from slosh_cli.io.yaml_doc import finite_number, read_yaml

START_TILT_TOL_DEG = 0.1
"""Largest container tilt accepted at the start configuration, deg."""

_KEYS = {"robot", "tool", "start_deg", "waypoints", "limits", "joint_acceleration_deg", "sample_time",
         "liquid", "model", "alpha_lim_deg", "margin", "settle_time", "pass_radius", "pass_speed"}
_LIMIT_KEYS = {"velocity", "acceleration", "jerk", "yaw_velocity_deg", "yaw_acceleration_deg", "yaw_jerk_deg",
               "tilt_deg"}


@dataclass
class PathSpec:
    """A validated path file (SI inside; angles rad)."""

    robot: RobotModel
    robot_label: str
    flange: str | None
    tool: Tool
    q0: np.ndarray
    waypoints: list[Waypoint]
    limits: TaskLimits
    dt: float
    liquid: LiquidModel
    alpha_lim: float
    settings: dict[str, float] = field(default_factory=dict)
    path: str = ""
    tool_mass: float | None = None
    tool_cog: tuple[float, float, float] | None = None
    liquid_file: ModelFile | None = None
    """The liquid with its standard errors and provenance (``--robust K`` reads them)."""
    tilt_max: float = math.radians(DEFAULT_TILT_DEG)
    """The largest container tilt from vertical allowed by ``--orientation tilt``, rad."""

    def start_task(self) -> np.ndarray:
        """The container's (x, y, z, yaw) at the start joints (m, rad)."""
        fs = self.robot.frame_state(self.q0)
        return np.array([*fs.position, fs.yaw])

    def with_reachable_limits(self, jerk_limited: bool = True) -> PathSpec:
        """This path with the limits no motion of it can come near lowered, for the solvers
        (core/paths.reachable_limits); itself if none is."""
        limits = reachable_limits(self.limits, self.waypoints, self.start_task(), jerk_limited)
        return self if limits is self.limits else dataclasses.replace(self, limits=limits)

    def with_vertical_held(self) -> PathSpec:
        """This path with its vertical acceleration limit at most what the liquid can follow
        (core/paths.vertical_held); itself if it is."""
        limits = vertical_held(self.limits)
        return self if limits is self.limits else dataclasses.replace(self, limits=limits)

    def meta(self) -> dict[str, str]:
        """Trajectory CSV metadata so that ``slosh verify`` re-checks with the same models."""
        out = {"robot": self.robot_label}
        if self.flange:
            out["flange"] = self.flange
        out["tool"] = format_tool(self.tool)
        if self.tool_mass is not None:
            out["tool_mass_kg"] = f"{self.tool_mass:g}"
        if self.tool_cog is not None:
            out["tool_cog_m"] = ",".join(f"{v:g}" for v in self.tool_cog)
        out["omega_n"] = f"{self.liquid.omega_n:.9g}"
        out["xi"] = f"{self.liquid.xi:.9g}"
        if math.isfinite(self.alpha_lim):
            out["alpha_lim_deg"] = f"{math.degrees(self.alpha_lim):.9g}"
        out["sample_time"] = f"{self.dt:g}"
        return out


class _Lines:
    """Line numbers of keys (top level, limits, liquid) and waypoint items, from the YAML nodes."""

    def __init__(self, text: str) -> None:
        self.top: dict[str, int] = {}
        self.sub: dict[tuple[str, str], int] = {}
        self.items: dict[str, list[int]] = {}
        try:
            root = yaml.compose(text)
        except yaml.YAMLError:
            return
        if not isinstance(root, yaml.MappingNode):
            return
        for k, v in root.value:
            key = str(k.value)
            self.top[key] = k.start_mark.line + 1
            if isinstance(v, yaml.MappingNode):
                for k2, _ in v.value:
                    self.sub[(key, str(k2.value))] = k2.start_mark.line + 1
            if isinstance(v, yaml.SequenceNode):
                self.items[key] = [it.start_mark.line + 1 for it in v.value]

    def item(self, key: str, i: int) -> int | None:
        lines = self.items.get(key, [])
        return lines[i] if i < len(lines) else self.top.get(key)


def _num(val: Any, what: str, err, positive: bool = False, nonneg: bool = False) -> float:
    num = finite_number(val)
    if num is None:
        quoted = isinstance(val, str) and parse_number(val.strip()) is not None
        got = f"the text '{shown(val)}' (a quoted number: unquote it)" if quoted else shown(val)
        raise err(f"{what} must be a finite number, got {got}")
    if positive and not num > 0:
        raise err(f"{what} must be > 0, got {num:g}")
    if nonneg and num < 0:
        raise err(f"{what} must be >= 0, got {num:g}")
    return num


def _vec(val: Any, n: int, what: str, err) -> np.ndarray:
    if not isinstance(val, (list, tuple)) or len(val) != n:
        raise err(f"{what} must be a list of {n} numbers, got {val!r}")
    return np.array([_num(v, what, err) for v in val])


MAX_JOINT_ACC_DEG = 1e6
"""Largest joint acceleration limit accepted, deg/s^2: 100x what an industrial arm's joints do
(the IRB 140's default, core/robot/model.py: hundreds of deg/s^2); 1e300 made the controller's
QP fail to arrive and the run blame the limits after 60 s of simulation."""

PASS_POINT_GAP = 1e-4
"""m: a pass-through waypoint this close to the point before or after it passes nowhere new."""


def _check_pass_points(waypoints: list[Waypoint], start: np.ndarray, path, lines) -> None:
    """A pass-through waypoint must lie apart from its neighbours (the point before it: the
    previous waypoint or the start, and the next waypoint): the timing through the points
    passes each at its own time, and two at one place have none (the planners' passage shares
    are then not increasing)."""
    points = [start, *(w.position for w in waypoints)]
    for i, w in enumerate(waypoints):
        if not w.pass_through:
            continue
        for j, where in ((i, "before"), (i + 2, "after")):
            if np.linalg.norm(np.asarray(w.position) - points[j]) <= PASS_POINT_GAP:
                other = "the start" if j == 0 else waypoints[j - 1].name
                raise InputError(
                    f"{w.name} (pass: true) is at the position of {other}, the point {where} "
                    f"it (within {1000 * PASS_POINT_GAP:g} mm): a pass-through point must lie "
                    "elsewhere; remove it (a stop at the same place turns there)",
                    path=path, line=lines.item("waypoints", i), field=f"waypoints[{i + 1}]")


def _other_turn(robot, q_seed, xyz, yaw: float) -> str:
    """What to say when the heading is reachable turning the other way round (the plan turns
    the shortest way: a wrist near its range's end, joint 6 at 360 deg, cannot turn on by 90)."""
    lim = robot.limits
    for j in (5, 3):                       # joint 6, then joint 4: a turn of 2 pi the other way
        for shift in (-2 * math.pi, 2 * math.pi):
            seed = np.array(q_seed, dtype=float)
            seed[j] += shift
            if not lim.q_min[j] <= seed[j] <= lim.q_max[j]:
                continue
            try:
                solve_upright_ik(robot, seed, xyz, yaw)
            except KinematicsError:
                continue
            return (f"; the pose is reached with joint {j + 1} turned the other way round, "
                    "which a plan does only through a waypoint between (the heading turns the "
                    "shortest way to each)")
    return ""


def read_path(path: str | Path, alpha_lim_deg: float | None = None) -> PathSpec:
    """Read, validate and check a path file (robot, start upright, waypoints reachable).

    Args:
        alpha_lim_deg: overrides the file's ``alpha_lim_deg`` (``--alpha-lim``); ``inf`` = none.
    """
    path = str(path)
    text, doc = read_yaml(path, "path file")
    if not isinstance(doc, dict):
        raise InputError("a path file must be a YAML mapping (robot, tool, start_deg, waypoints, "
                         "limits, liquid or model, ...)", path=path)
    lines = _Lines(text)
    base = Path(path).parent

    def err_for(key: str, sub: str | None = None, line: int | None = None):
        ln = line if line is not None else (lines.sub.get((key, sub)) if sub else None) or lines.top.get(key)
        fld = f"{key}.{sub}" if sub else key
        return lambda msg: InputError(msg, path=path, line=ln, field=fld)

    unknown = sorted(set(doc) - _KEYS)
    if unknown:
        raise err_for(unknown[0])(f"unknown key '{unknown[0]}'; known: {', '.join(sorted(_KEYS))}")
    for key in ("robot", "start_deg", "waypoints", "limits"):
        if key not in doc:
            raise InputError(f"missing required key '{key}'", path=path, field=key)

    # robot and tool
    rspec, flange = doc["robot"], None
    if isinstance(rspec, dict):
        if "urdf" not in rspec or not isinstance(rspec["urdf"], str):
            raise err_for("robot")("robot must be 'irb140' or {urdf: FILE, flange: FRAME}")
        flange = rspec.get("flange")
        if not isinstance(flange, str):
            raise err_for("robot")("a URDF robot needs 'flange': the name of the flange frame")
        urdf = Path(rspec["urdf"])
        rlabel = str(urdf if urdf.is_absolute() else base / urdf)
        if path == "-" and not urdf.is_absolute() and not Path(rlabel).exists():
            raise InputError(f"URDF file '{urdf}' not found: a path file read from the standard "
                             "input has no folder, so its relative paths are taken from the "
                             f"current one ({Path.cwd()}); give an absolute path or run from "
                             "the path file's folder", path=path, line=lines.top.get("robot"),
                             field="robot")
        # a file named inside a file must be a regular file: a FIFO would block the read
        # (io/input_file.py; only files named on the command line may be pipes)
        require_regular(rlabel, "URDF file", listing=path, line=lines.top.get("robot"))
    elif isinstance(rspec, str):
        from slosh_cli.io.robot_file import BUILTIN

        if rspec not in BUILTIN:
            raise err_for("robot")(f"robot '{shown(rspec, 40)}' is not a built-in robot "
                                   f"({', '.join(sorted(BUILTIN))}); for another robot give "
                                   "{urdf: FILE, flange: FRAME}")
        rlabel = rspec
    else:
        raise err_for("robot")("robot must be 'irb140' or {urdf: FILE, flange: FRAME}")
    tdoc = doc.get("tool", {}) or {}
    if not isinstance(tdoc, dict) or set(tdoc) - {"xyz", "rpy_deg", "mass_kg", "cog_m"}:
        raise err_for("tool")("tool must be {xyz: [x, y, z] (m), rpy_deg: [roll, pitch, yaw] (deg)}, "
                              "optionally mass_kg (kg) and cog_m: [x, y, z] (m)")
    tool_mass = tool_cog = None
    if tdoc.get("mass_kg") is not None:
        tool_mass = _num(tdoc["mass_kg"], "tool mass_kg", err_for("tool", "mass_kg"), positive=True)
    if tdoc.get("cog_m") is not None:
        tool_cog = tuple(float(v) for v in _vec(tdoc["cog_m"], 3, "tool cog_m", err_for("tool", "cog_m")))
    from slosh_cli.io.rapid import payload_problem

    if (why := payload_problem(tool_mass, tool_cog, rlabel)) is not None:
        raise err_for("tool", "mass_kg" if "mass" in why else "cog_m")(why)
    tool = Tool(tuple(_vec(tdoc.get("xyz", [0, 0, 0]), 3, "tool xyz", err_for("tool", "xyz"))),
                tuple(_vec(tdoc.get("rpy_deg", [0, 0, 0]), 3, "tool rpy_deg", err_for("tool", "rpy_deg"))))
    acc_deg = None
    if doc.get("joint_acceleration_deg") is not None:
        e = err_for("joint_acceleration_deg")
        val = doc["joint_acceleration_deg"]
        if not isinstance(val, list):
            raise e("joint_acceleration_deg must be a list of numbers (deg/s^2), one per joint")
        acc_deg = [_num(v, "joint_acceleration_deg", e, positive=True) for v in val]
        if max(acc_deg, default=0.0) > MAX_JOINT_ACC_DEG:
            raise e(f"joint_acceleration_deg must be at most {MAX_JOINT_ACC_DEG:g} deg/s^2, got "
                    f"{max(acc_deg):g} (an arm's joints accelerate at hundreds to thousands of "
                    "deg/s^2)")
    try:
        robot = load_robot(rlabel, tool, flange, acc_deg)
    except InputError as exc:
        raise InputError(exc.message, path=path, line=lines.top.get("robot"), field="robot") from exc
    if acc_deg is not None and len(acc_deg) != robot.nq:
        raise err_for("joint_acceleration_deg")(f"need {robot.nq} values, got {len(acc_deg)}")

    # start
    q0 = np.radians(_vec(doc["start_deg"], robot.nq, "start_deg", err_for("start_deg")))
    lim = robot.limits
    bad = np.where((q0 < lim.q_min) | (q0 > lim.q_max))[0]
    if bad.size:
        j = int(bad[0])
        raise err_for("start_deg")(f"joint {j + 1} = {np.degrees(q0[j]):g} deg is outside its range "
                                   f"[{np.degrees(lim.q_min[j]):g}, {np.degrees(lim.q_max[j]):g}] deg")
    fs = robot.frame_state(q0)
    if np.degrees(fs.tilt) > START_TILT_TOL_DEG:
        raise err_for("start_deg")(
            f"the container is not upright at the start: its z axis is {np.degrees(fs.tilt):.2f} deg "
            f"from vertical (tolerance {START_TILT_TOL_DEG} deg); fix start_deg or the tool's rpy_deg")
    if fs.task_condition > SINGULAR_CONDITION:
        raise err_for("start_deg")(
            "the start is a singular pose of the robot (its Jacobian's condition number "
            f"{fs.task_condition:.3g}; for the IRB 140 the wrist with q5 = 0, axes 4 and 6 in "
            "line): the controller inverts that Jacobian every cycle and cannot here; start "
            "a few degrees away from it (q5 of 2 deg or more)")

    # limits
    ldoc = doc["limits"]
    if not isinstance(ldoc, dict):
        raise err_for("limits")("limits must be a mapping: velocity, acceleration, jerk, "
                                "yaw_velocity_deg, yaw_acceleration_deg")
    for k in ldoc:
        if k not in _LIMIT_KEYS:
            raise err_for("limits", k)(f"unknown limit '{k}'; known: {', '.join(sorted(_LIMIT_KEYS))}")
    vals = {}
    for k in ("velocity", "acceleration", "jerk", "yaw_velocity_deg", "yaw_acceleration_deg"):
        if k not in ldoc:
            raise err_for("limits")(f"missing limit '{k}'")
        vals[k] = _num(ldoc[k], f"limit '{k}'", err_for("limits", k), positive=True)
    yj = ldoc.get("yaw_jerk_deg")
    yj = None if yj is None else math.radians(_num(yj, "limit 'yaw_jerk_deg'", err_for("limits", "yaw_jerk_deg"),
                                                   positive=True))
    limits = TaskLimits.from_scalars(vals["velocity"], vals["acceleration"], vals["jerk"],
                                     math.radians(vals["yaw_velocity_deg"]),
                                     math.radians(vals["yaw_acceleration_deg"]), yj)
    tilt_deg = DEFAULT_TILT_DEG
    if ldoc.get("tilt_deg") is not None:
        tilt_deg = _num(ldoc["tilt_deg"], "limit 'tilt_deg'", err_for("limits", "tilt_deg"), positive=True)
        if tilt_deg >= 80:
            raise err_for("limits", "tilt_deg")(f"limit 'tilt_deg' must be < 80 deg, got {tilt_deg:g}")
    dt = 0.004
    if doc.get("sample_time") is not None:
        dt = _num(doc["sample_time"], "sample_time", err_for("sample_time"), positive=True)
        if dt > 0.05:
            raise err_for("sample_time")(f"sample_time {dt} s is too long for the controller (<= 0.05 s)")

    # liquid
    if ("liquid" in doc) == ("model" in doc):
        raise InputError("give the liquid either inline (liquid: {omega_n: ..., xi: ...}) or as a "
                         "file (model: model.yaml), exactly one of them", path=path,
                         line=lines.top.get("liquid") or lines.top.get("model"), field="liquid")
    if "liquid" in doc:
        try:
            liquid_file = model_from_mapping(doc["liquid"], path)
        except InputError as exc:
            raise InputError(exc.message, path=path, line=lines.sub.get(("liquid", exc.field or ""))
                             or lines.top.get("liquid"), field=f"liquid.{exc.field}" if exc.field else "liquid") from exc
    else:
        mpath = doc["model"]
        if not isinstance(mpath, str):
            raise err_for("model")("model must be the path of a model file (model.yaml)")
        mp = Path(mpath)
        mp = mp if mp.is_absolute() else base / mp
        if path == "-" and not mp.is_absolute() and not mp.exists():
            raise InputError(f"model file '{mpath}' not found: a path file read from the standard "
                             "input has no folder, so its relative paths are taken from the "
                             f"current one ({Path.cwd()}); give an absolute path or run from "
                             "the path file's folder", path=path, line=lines.top.get("model"),
                             field="model")
        require_regular(str(mp), "model file", listing=path, line=lines.top.get("model"))
        liquid_file = read_model(mp)
    liquid = liquid_file.model

    # alpha limit
    if alpha_lim_deg is not None:
        a_deg = alpha_lim_deg
        if not a_deg > 0:
            raise InputError(f"--alpha-lim must be > 0 deg, got {a_deg}", field="--alpha-lim")
    elif doc.get("alpha_lim_deg") is not None:
        a_deg = _num(doc["alpha_lim_deg"], "alpha_lim_deg", err_for("alpha_lim_deg"), positive=True)
    else:
        a_deg = math.inf
    if math.isfinite(a_deg) and a_deg >= 60:
        msg = f"alpha limit {a_deg:g} deg is outside the small-angle model (< 60 deg)"
        if alpha_lim_deg is not None:   # the flag's value: the file's line is not to blame
            raise InputError(msg, field="--alpha-lim")
        raise InputError(msg, path=path, line=lines.top.get("alpha_lim_deg"), field="alpha_lim_deg")

    # planner settings
    settings = {}
    for k, lo_ok in (("margin", "nonneg"), ("settle_time", "nonneg"), ("pass_radius", "pos"), ("pass_speed", "pos")):
        if doc.get(k) is not None:
            settings[k] = _num(doc[k], k, err_for(k), positive=lo_ok == "pos", nonneg=lo_ok == "nonneg")
    if settings.get("margin", 0) >= 0.5:
        raise err_for("margin")("margin must be < 0.5 (a share of alpha_lim)")
    if not 0 < settings.get("pass_speed", 0.5) <= 1:
        raise err_for("pass_speed")("pass_speed must be in (0, 1]")
    settle = settings.get("settle_time", PlanOptions.settle_time)
    if settle > PlanOptions.max_time:
        raise err_for("settle_time")(f"settle_time {settle:g} s is longer than the "
                                     f"{PlanOptions.max_time:g} s a plan may take; the free "
                                     "oscillation after it is bounded by verify anyway")
    check_plan_cycles(dt, PlanOptions.max_time, settle, path, lines.top.get("sample_time"))

    # waypoints
    wdoc = doc["waypoints"]
    if not isinstance(wdoc, list) or not wdoc:
        raise err_for("waypoints")("waypoints must be a non-empty list of {xyz: [x, y, z], yaw_deg: ...}")
    waypoints: list[Waypoint] = []
    q_seed = q0
    yaw = fs.yaw
    for i, w in enumerate(wdoc):
        ln = lines.item("waypoints", i)
        name = f"waypoint {i + 1}"
        e = lambda msg, _ln=ln, _i=i: InputError(msg, path=path, line=_ln, field=f"waypoints[{_i + 1}]")
        if not isinstance(w, dict) or "xyz" not in w:
            raise e(f"{name} must be a mapping with xyz: [x, y, z] (m), optional yaw_deg, pass, name")
        extra = set(w) - {"xyz", "yaw_deg", "pass", "name"}
        if extra:
            raise e(f"{name}: unknown key '{sorted(extra)[0]}'; known: xyz, yaw_deg, pass, name")
        if w.get("name") is not None:
            name = f"{name} ('{w['name']}')"
        xyz = _vec(w["xyz"], 3, f"{name} xyz", e)
        wyaw = None
        if w.get("yaw_deg") is not None:
            wyaw = math.radians(_num(w["yaw_deg"], f"{name} yaw_deg", e))
            yaw = wyaw
        pas = w.get("pass", False)
        if not isinstance(pas, bool):
            raise e(f"{name}: pass must be true or false, got {pas!r}")
        try:
            q_seed = solve_upright_ik(robot, q_seed, xyz, yaw)
        except KinematicsError as exc:
            raise e(f"{name} at ({', '.join(f'{v:g}' for v in xyz)}) m, yaw "
                    f"{round(math.degrees(yaw), 6):g} deg cannot be reached upright: {exc}"
                    + _other_turn(robot, q_seed, xyz, yaw)) from exc
        waypoints.append(Waypoint(position=xyz, yaw=wyaw, pass_through=pas, name=name))
    if waypoints[-1].pass_through:
        raise InputError("the last waypoint must be a stop (pass: false)", path=path,
                         line=lines.item("waypoints", len(wdoc) - 1), field=f"waypoints[{len(wdoc)}]")
    _check_pass_points(waypoints, np.asarray(fs.position, dtype=float), path, lines)
    return PathSpec(robot=robot, robot_label=rlabel, flange=flange, tool=tool, q0=q0, waypoints=waypoints,
                    limits=limits, dt=dt, liquid=liquid, alpha_lim=math.radians(a_deg), settings=settings,
                    path=path, tool_mass=tool_mass, tool_cog=tool_cog, liquid_file=liquid_file,
                    tilt_max=math.radians(tilt_deg))
