"""The paper's reactive scheme: an online generator, a per-cycle QP with the anti-spill cone,
and the loop that runs them along a path.

Contract: :func:`plan` simulates the controller at its sample time and returns a
:class:`PlanResult` whose trajectory never breaks the slosh, joint or upright constraints (or
raises :class:`slosh_cli.errors.InfeasibleError`); the generator's limits are made consistent with
the slosh limit before the run in ``consistent`` mode.
"""

from slosh_cli.core.reactive.checks import TILT_LIMIT_DEG, check_plan
from slosh_cli.core.reactive.controller import (
    DW,
    UP,
    Controller,
    ControllerConfig,
    StepInfo,
)
from slosh_cli.core.reactive.kin_scale import JointFit, kinematic_leg, time_scaled
from slosh_cli.core.reactive.otg import OtgSample, TaskOtg
from slosh_cli.core.reactive.plan_result import (
    LegRecord,
    PlanResult,
    StopRecord,
    stop_report,
)
from slosh_cli.core.reactive.planner import (
    GEN_FILL,
    KIN_FITS,
    KIN_PASSES,
    MODES,
    RESYNC,
    PlanOptions,
    plan,
)
from slosh_cli.core.reactive.reference import (
    ArrivalTolerance,
    OtgReference,
    Reference,
    ReferenceSource,
    pass_speed_for_distance,
)
from slosh_cli.core.reactive.slosh_scale import (
    JERK_MODES,
    RAMP_PERIODS,
    DryRun,
    LegShaping,
    dry_run,
    leg_ranges,
    shape_limits,
)

__all__ = [
    "check_plan",
    "TILT_LIMIT_DEG",
    "ControllerConfig",
    "StepInfo",
    "Controller",
    "UP",
    "DW",
    "time_scaled",
    "kinematic_leg",
    "JointFit",
    "OtgSample",
    "TaskOtg",
    "PlanOptions",
    "PlanResult",
    "LegRecord",
    "plan",
    "DryRun",
    "LegShaping",
    "dry_run",
    "leg_ranges",
    "shape_limits",
    "StopRecord",
    "stop_report",
    "MODES",
    "JERK_MODES",
    "RAMP_PERIODS",
    "RESYNC",
    "KIN_PASSES",
    "KIN_FITS",
    "GEN_FILL",
    "Reference",
    "ReferenceSource",
    "ArrivalTolerance",
    "pass_speed_for_distance",
    "OtgReference",
]
