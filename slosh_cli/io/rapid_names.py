"""The RAPID identifiers of a generated module: what the procedure may be called (ABB's
identifier rules, reserved words, the names the modules use, the IRC5's predefined names) and
the default name from the output file. The modules themselves: :mod:`slosh_cli.io.rapid` and
:mod:`slosh_cli.io.rapid_egm`."""

from __future__ import annotations

import re

from slosh_cli.errors import InputError
from slosh_cli.io.text_line import one_line

IDENT_MAX = 32
"""Longest RAPID identifier (ABB, Technical reference manual - RAPID kernel: identifiers)."""
SUFFIXES = ("_mod", "_tool")
"""What the writers append to the procedure name: the module, the tooldata."""
NAME_MAX = IDENT_MAX - max(len(s) for s in SUFFIXES)
"""Longest procedure name (27): ``<name>_tool`` must still be an identifier."""
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")

RESERVED_WORDS = frozenset("""
    ALIAS AND BACKWARD CASE CONNECT CONST DEFAULT DIV DO ELSE ELSEIF ENDFOR ENDFUNC ENDIF
    ENDMODULE ENDPROC ENDRECORD ENDTEST ENDTRAP ENDWHILE ERROR EXIT FALSE FOR FROM FUNC GOTO IF
    INOUT LOCAL MOD MODULE NOSTEPIN NOT NOVIEW OR PERS PROC RAISE READONLY RECORD RETRY RETURN
    STEP SYSMODULE TASK TEST THEN TO TRAP TRUE TRYNEXT UNDO VAR VIEWONLY WHILE WITH XOR
""".split())
"""RAPID's reserved words, which no identifier may be (RAPID is case-insensitive: compared in
upper case). ABB's list (Technical reference manual - RAPID kernel, "Reserved words"), which
also holds every keyword of the grammar the tests check modules with (rapidchecker's
``RESERVED_WORD``, rapidchecker/parser/tokens.py in the venv: TASK among them;
tests/test_output_text_safety.py checks this list against it)."""

MODULE_NAMES = frozenset(n.upper() for n in """
    num bool jointtarget tooldata egmident egm_minmax
    MoveAbsJ WaitTime TPWrite Stop CJointT Abs
    EGMReset EGMGetId EGMSetupUC EGMActJoint EGMRunJoint
    v1000 fine z1 ROB_1 EGM_STOP_HOLD ERRNO ERR_UDPUC_COMM
    n_points jt dur at_stop dwell start_tol now off i jt_start run_time conv egm_id
    main
""".split())
"""Names the modules of io/rapid.py and io/rapid_egm.py use, which the procedure's name must not
shadow or repeat: data types, instructions, functions and predefined data (ABB, Technical
reference manual - RAPID Instructions, Functions and Data types), the modules' own data and
variables, and ``main`` (the cell's own entry procedure, beside which the module loads)."""


PREDEFINED_NAMES = frozenset(n.upper() for n in """
    MoveL MoveJ MoveC MoveAbsJ MoveExtJ MoveLDO MoveJDO MoveCDO MoveLSync MoveJSync MoveCSync
    SearchL SearchC SearchExtJ TriggL TriggJ TriggC StartMove StopMove StorePath RestoPath
    ClearPath ConfJ ConfL SingArea VelSet AccSet PathAccLim WorldAccLim GripLoad MechUnitLoad
    ActUnit DeactUnit EOffsOn EOffsOff EOffsSet PDispOn PDispOff PDispSet
    Set Reset SetDO SetAO SetGO PulseDO InvertDO WaitDI WaitDO WaitAI WaitAO WaitGI WaitGO
    WaitUntil WaitTime WaitRob WaitSyncTask Stop Break ExitCycle Exit Return Load UnLoad
    TPWrite TPErase TPReadFK TPReadNum TPShow UIMsgBox UINumEntry ErrWrite ErrLog ErrRaise
    Incr Decr Add Clear ClkReset ClkStart ClkStop ClkRead IDelete IDisable IEnable ISignalDI
    ISignalDO ITimer Open Close Write WriteBin WriteStrBin ReadNum ReadStr CallByVar
    Abs Sqrt Sin Cos Tan ASin ACos ATan ATan2 Exp Pow Round Trunc Dim Present Offs RelTool
    CRobT CJointT CPos CTool CWobj CalcJointT CalcRobT DefFrame DefDFrame Distance OrientZYX
    EulerZYX PoseInv PoseMult PoseVect NumToStr StrToVal ValToStr StrLen StrPart StrFind
    GetTime CDate CTime DInput DOutput AInput AOutput GInput GOutput TestDI OpMode RunMode
    tool0 wobj0 load0 fine vmax pi reg1 reg2 reg3 reg4 reg5 clock1 high low edge
    bool num dnum string byte pos orient pose confdata robtarget jointtarget robjoint extjoint
    speeddata zonedata tooldata wobjdata loaddata intnum errnum signaldi signaldo signalai
    signalao signalgi signalgo clock iodev triggdata stoppointdata
    EGMActJoint EGMActPose EGMActMove EGMRunJoint EGMRunPose EGMMoveL EGMMoveC EGMSetupUC
    EGMSetupAI EGMSetupAO EGMSetupGI EGMSetupLTAPP EGMReset EGMGetId EGMGetState EGMStop
    EGMStreamStart EGMStreamStop EGMWaitCond egmident egmstate egmframetype egm_minmax
    EGM_STOP_HOLD EGM_STOP_RAMP_DOWN EGM_FRAME_BASE EGM_FRAME_TOOL EGM_FRAME_WOBJ EGM_FRAME_WORLD
    EGM_FRAME_JOINT
""".split())
"""Predefined names of the IRC5 (ABB, Technical reference manual - RAPID Instructions,
Functions and Data types): the procedure is global, so one of these names would hide the
system's routine or datum in every module of the task (a cell's main module calling MoveL
would call the replay). Not the whole manual: its common motion, I/O, flow, arithmetic and
pendant routines, the predefined data and the data types; with :data:`PREDEFINED_PATTERNS`."""
PREDEFINED_PATTERNS = re.compile(r"(V\d+|Z\d+|ERR_\w+)", re.IGNORECASE)
"""Families of predefined names: speeddata v5 ... v7000, zonedata z0 ... z200, the error
numbers ERR_... (the EGM option's names are listed above: a name such as egm_pour is free)."""


_VALID_NAME = (f"a RAPID identifier of at most {NAME_MAX} characters (a letter, then letters, "
               "digits or _), in any case neither a RAPID reserved word (PROC, IF, TRUE, ...) nor "
               "a name the module uses (num, MoveAbsJ, at_stop, ...), nor a predefined RAPID "
               "name (MoveL, SetDO, tool0, v1000, z10, ...)")


def check_name(name: str, field: str = "--name") -> str:
    """A RAPID identifier for the procedure, and the identifiers made from it (the module adds
    ``_mod`` and the tool ``_tool``): InputError on ``field`` saying what is valid."""
    shown_name = one_line(name, ascii_only=True)
    if not _NAME.fullmatch(name) or len(name) > NAME_MAX:
        raise InputError(f"the procedure name must be {_VALID_NAME}, got '{shown_name}'", field=field)
    for ident in (name, *(name + s for s in SUFFIXES)):
        word = ident.upper()   # RAPID is case-insensitive: PROC, Proc and proc are one word
        predefined = word in PREDEFINED_NAMES or PREDEFINED_PATTERNS.fullmatch(word)
        if word in RESERVED_WORDS or word in MODULE_NAMES or predefined:
            what = ("a RAPID reserved word" if word in RESERVED_WORDS else
                    "a name the module uses" if word in MODULE_NAMES else
                    "a predefined RAPID name (a global procedure would hide it in every module)")
            made = "" if ident == name else f" (the name makes '{ident}')"
            raise InputError(f"'{ident}' is {what}{made}; the procedure name must be {_VALID_NAME}",
                             field=field)
    return name


def name_from_file(path: str) -> str:
    """``out/traj.mod`` -> ``slosh_traj`` (the default procedure name)."""
    from pathlib import Path

    stem = re.sub(r"[^A-Za-z0-9_]", "_", Path(path).stem)
    return ("slosh_" + stem)[:NAME_MAX].rstrip("_") or "slosh_traj"


__all__ = ["IDENT_MAX", "MODULE_NAMES", "NAME_MAX", "PREDEFINED_NAMES", "PREDEFINED_PATTERNS",
           "RESERVED_WORDS", "SUFFIXES", "check_name", "name_from_file"]
