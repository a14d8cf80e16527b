"""Plan a path with either method of ``slosh plan``: tracking the certified minimum-time reference
(``optimal``, the default: the fastest plan ``slosh verify`` certifies), or the reactive controller
on its own generator (``reactive``, the paper's online scheme).

:func:`run_plan` takes the path problem (what ``slosh_cli.io.path_file.read_path`` returns: the
robot and its start, the waypoints, the task limits, the liquid, the sample time, the angle
limit and the path's planner settings), builds the planner options, plans the optimal reference
if asked to (:func:`slosh_cli.core.min_time.certified_reference.certified_plan`), runs
:func:`slosh_cli.core.reactive.planner.plan` and returns the plan with a report of the reference.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.paths import TaskLimits, Waypoint
from slosh_cli.core.reactive.planner import PlanOptions, PlanResult, plan, tracked_limits
from slosh_cli.core.robot.model import RobotModel
from slosh_cli.errors import ModelError

METHODS = ("reactive", "optimal")
OPTIMAL_MARGIN = 0.005
"""Planning margin of the ``optimal`` method (the QP's cone at alpha_lim (1 - 0.5 %)), unless the
path sets one: the reference is itself certified below the QP's angle, so the QP's cone only
needs a small margin (the reactive generator's 5 % covers what it cannot predict)."""


class PlanProblem(Protocol):
    """A path to plan (SI; angles rad): what ``slosh_cli.io.path_file.PathSpec`` holds."""

    @property
    def robot(self) -> RobotModel: ...

    @property
    def q0(self) -> np.ndarray: ...

    @property
    def waypoints(self) -> list[Waypoint]: ...

    @property
    def limits(self) -> TaskLimits: ...

    @property
    def liquid(self) -> LiquidModel: ...

    @property
    def dt(self) -> float: ...

    @property
    def alpha_lim(self) -> float: ...

    @property
    def settings(self) -> Mapping[str, float]: ...


@dataclass(frozen=True)
class RunOptions:
    """How to plan.

    Attributes:
        mode: the planner's mode (``consistent`` or ``paper``).
        cone: the QP's cone (``envelope`` or ``tight``).
        method: ``optimal`` (default) or ``reactive``.
        alpha_lim: overrides the problem's angle limit, rad (None: keep it).
        progress: called with a short status text at each step of a long plan (the CLI shows
            it on a terminal); None: silent.
        box: a box of liquids (``slosh_cli.core.certify.robust.ParamBox``) the plan must pass
            the robust certificate for (``optimal`` only; docs/robust.md, "Plans").
    """

    mode: str = "consistent"
    cone: str = "tight"
    method: str = "optimal"
    alpha_lim: float | None = None
    progress: Callable[[str], None] | None = field(default=None, compare=False, repr=False)
    box: object | None = None

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ModelError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if self.box is not None and self.method != "optimal":
            raise ModelError("a plan for a box of liquids needs the optimal method")


@dataclass(frozen=True)
class ReferenceLegRecord:
    """One leg of the optimal reference.

    Attributes:
        waypoint: the index of the stop it ends at.
        duration: its duration, s.
        joint_time_scale: the time scale of what bound in joint space (1: the joints did not).
    """

    waypoint: int
    duration: float
    joint_time_scale: float

    @property
    def joint_limited(self) -> bool:
        return bool(self.joint_time_scale < 1.0)


@dataclass(frozen=True)
class ReferenceReport:
    """What the optimal reference was and how closely the QP followed it (SI; angles rad).

    Attributes:
        planned_alpha: the angle its legs were planned for.
        certified: its certified maximum (nan: not certified, no angle limit).
        time: its motion time if tracked exactly, s.
        legs: one record per leg.
        deviation: the largest distance between the container and the reference, m.
        liquids: the further liquids it was planned for (a robust plan's grid).
        robust: its robust certificate (``RobustCertificate``; a robust plan), else None.
    """

    planned_alpha: float
    certified: float
    time: float
    legs: tuple[ReferenceLegRecord, ...]
    deviation: float
    liquids: tuple[LiquidModel, ...] = ()
    robust: object | None = None


@dataclass(frozen=True)
class PlanRun:
    """A plan and, with the ``optimal`` method, the report of its reference."""

    plan: PlanResult
    reference: ReferenceReport | None = None


def planner_options(problem: PlanProblem, opts: RunOptions) -> PlanOptions:
    """The planner options of a run: the problem's sample time, angle limit (unless overridden)
    and settings; the ``optimal`` method's margin unless the path sets one."""
    settings = dict(problem.settings)
    if opts.method == "optimal":
        settings.setdefault("margin", OPTIMAL_MARGIN)
    alpha_lim = problem.alpha_lim if opts.alpha_lim is None else opts.alpha_lim
    return PlanOptions(dt=problem.dt, alpha_lim=alpha_lim, mode=opts.mode, cone=opts.cone,
                       **settings)


def run_plan(problem: PlanProblem, opts: RunOptions = RunOptions()) -> PlanRun:
    """Plan ``problem`` (see the module docstring).

    With ``method="optimal"`` the QP tracks the minimum-time container trajectory
    (:mod:`slosh_cli.core.min_time.optimal_reference`) and the run carries its report, whose
    ``deviation`` is the largest distance (m) between the container and that reference.
    """
    popts = planner_options(problem, opts)
    if opts.method != "optimal":
        _say(opts, "simulating the reactive controller")
        res = plan(problem.robot, problem.q0, problem.waypoints, problem.limits, problem.liquid,
                   popts)
        return PlanRun(res)
    from slosh_cli.core.min_time.certified_reference import CertifyOptions, optimal_reference

    # the QP guards the path's limits; its reference leaves it room to correct (GEN_FILL)
    reference = optimal_reference(problem.robot, problem.q0, problem.waypoints,
                                  tracked_limits(problem.limits), problem.liquid, popts,
                                  CertifyOptions(box=opts.box), progress=opts.progress)
    _say(opts, "simulating the controller along the reference")
    # the QP's cone guards the liquids the reference was planned for (a robust plan's grid)
    popts = replace(popts, liquids=reference.plan.liquids)
    res = plan(problem.robot, problem.q0, problem.waypoints, problem.limits, problem.liquid,
               popts, reference=reference)
    legs = tuple(ReferenceLegRecord(leg.stop, leg.n * problem.dt, float(c))
                 for leg, c in zip(reference.legs, reference.scales))
    report = ReferenceReport(planned_alpha=reference.planned_alpha,
                             certified=reference.certified, time=reference.planned_time,
                             legs=legs, deviation=reference.max_deviation,
                             liquids=reference.plan.liquids, robust=reference.plan.robust)
    return PlanRun(res, report)


def _say(opts: RunOptions, message: str) -> None:
    if opts.progress is not None:
        opts.progress(message)
