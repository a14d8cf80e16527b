"""The robot side of ``slosh stream``: a RAPID module that hands the robot to EGM joint mode.

Needs the RobotWare option 689-1 *Externally Guided Motion* (RobotWare 6) and a transmission
protocol (System parameters > Communication > Transmission Protocol; type UDPUC) whose remote
address is the PC running ``slosh stream`` and whose remote port is its ``--port`` (6510 by
default); the EGM configuration (``"default"`` in Motion > External Motion Interface Data)
carries the position correction gain and filter of the joint mode.

::

    PROC <name>()
      ! start guard: CJointT() against the trajectory's first sample, message and Stop otherwise
      EGMReset egm_id;
      EGMGetId egm_id;
      EGMSetupUC ROB_1, egm_id, "default", "UCdevice" \\Joint \\CommTimeout:=1;
      EGMActJoint egm_id \\Tool:=<name>_tool \\J1:=conv ... \\J6:=conv \\LpFilter:=100 \\SampleRate:=4
                  \\MaxPosDeviation:=... \\MaxSpeedDeviation:=...;
      EGMRunJoint egm_id, EGM_STOP_HOLD \\J1 \\J2 \\J3 \\J4 \\J5 \\J6 \\CondTime:=run_time \\RampInTime:=0.05;
      EGMReset egm_id;
    ERROR
      IF ERRNO = ERR_UDPUC_COMM THEN ... (the PC stopped answering: EGM stops and holds)

Settings (after ABB's EGM samples and ``abb_motion_program_exec``'s EGM module): convergence
window ±0.1° per joint (the start tolerance of ``slosh stream``), 100 Hz low-pass filter, 4 ms
sample rate, 0.05 s ramp-in (``slosh stream`` holds the first sample 0.1 s, longer than it); the
largest position deviation covers the plan's whole excursion from its first sample, the largest
speed deviation 1.5 times its fastest joint. ``\\CondTime`` bounds the EGM motion: the motion
time plus the holds of ``slosh stream`` and a second. ``EGM_STOP_HOLD``: the robot stays where
EGM leaves it.
"""

from __future__ import annotations

import math

import numpy as np

from slosh_cli.io.rapid import (
    START_TOL_DEG,
    ToolData,
    check_name,
    jointtarget,
    rapid_comment,
    rapid_string,
    start_guard,
)

CONVERGENCE_DEG = 0.1
LP_FILTER_HZ = 100
RAMP_IN_S = 0.05
SAMPLE_RATE_MS = 4


def egm_module(q_deg: np.ndarray, qd_deg: np.ndarray, duration: float, name: str, tool: ToolData,
               header: list[str], hold_s: float, device: str = "UCdevice", config: str = "default") -> str:
    """The EGM module's text for joints ``q_deg`` (N, nq) and speeds ``qd_deg`` of a plan of
    ``duration`` s; ``hold_s`` is the time ``slosh stream`` holds the first and last samples."""
    check_name(name)
    excursion = float(np.max(np.abs(q_deg - q_deg[0])))
    max_pos = math.ceil(excursion + 10.0)
    max_speed = math.ceil(max(10.0, 1.5 * float(np.max(np.abs(qd_deg)))))
    run_time = math.ceil(10 * (duration + hold_s + 1.0)) / 10
    lines = [f"MODULE {name}_mod"]
    lines += [f"  ! {rapid_comment(c)}" for c in header]
    lines += ["  ! Executes the trajectory over EGM joint streaming: run 'slosh stream TRAJ.csv' on the PC first.",
              "  ! Needs RobotWare option 689-1 Externally Guided Motion, and the transmission protocol",
              f"  ! \"{rapid_comment(device)}\" (UDPUC) pointed at the PC's address and the port of slosh "
              "stream (6510).",
              f"  LOCAL CONST jointtarget jt_start := {jointtarget(q_deg[0])};",
              f"  LOCAL CONST num start_tol := {START_TOL_DEG:g};",
              f"  LOCAL CONST num run_time := {run_time:g};",
              f"  LOCAL CONST egm_minmax conv := [-{CONVERGENCE_DEG:g},{CONVERGENCE_DEG:g}];",
              f"  LOCAL PERS tooldata {name}_tool := {tool.rapid()};",
              "  LOCAL VAR egmident egm_id;",
              f"  PROC {name}()",
              "    VAR jointtarget now;",
              "    VAR num off := 0;"]
    lines += start_guard(name, "jt_start")
    lines += ["    EGMReset egm_id;",
              "    EGMGetId egm_id;",
              f"    EGMSetupUC ROB_1, egm_id, {rapid_string(config)}, {rapid_string(device)} \\Joint "
              "\\CommTimeout:=1;",
              f"    EGMActJoint egm_id \\Tool:={name}_tool \\J1:=conv \\J2:=conv \\J3:=conv \\J4:=conv "
              f"\\J5:=conv \\J6:=conv \\LpFilter:={LP_FILTER_HZ} \\SampleRate:={SAMPLE_RATE_MS} "
              f"\\MaxPosDeviation:={max_pos} \\MaxSpeedDeviation:={max_speed};",
              "    EGMRunJoint egm_id, EGM_STOP_HOLD \\J1 \\J2 \\J3 \\J4 \\J5 \\J6 \\CondTime:=run_time "
              f"\\RampInTime:={RAMP_IN_S:g};",
              "    EGMReset egm_id;",
              "  ERROR",
              "    IF ERRNO = ERR_UDPUC_COMM THEN",
              f"      TPWrite {rapid_string(f'{name}: EGM timeout, no answer from slosh stream; held')};",
              "      EGMReset egm_id;",
              "      RETURN;",
              "    ENDIF",
              "  ENDPROC",
              "ENDMODULE"]
    return "\n".join(lines) + "\n"
