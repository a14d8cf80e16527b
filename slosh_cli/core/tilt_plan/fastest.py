"""``slosh plan --orientation tilt``: the fastest of the upright plan and two tilted ones.

Tilting is a permission, not an obligation: an upright container is a tilt of 0, inside every
``limits.tilt_deg``, and ``alpha_rel`` of an upright container is the upright plan's ``alpha``.
So the upright plan (the default certified minimum-time method, :func:`run_plan`) is a feasible
answer of the tilt problem, and a tilted plan only has to beat it. Two tilt planners are tried,
each with the best motion time so far as its cap (``TiltOptions.time_cap``; abandoned as soon as
it cannot arrive earlier, which also spares its planning where it would lose): first the flat
reference (:mod:`slosh_cli.core.tilt_plan.flat`, one time scale, seconds to plan), then the
segment QP (:mod:`slosh_cli.core.tilt_plan.planner`). Measured in BENCHMARKS.md, "Tilt
compensation": upright wins where the joints bind it already, the QP on most other rows, the
flat reference where the joints bind the QP's rounds hardest.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

from slosh_cli.core.plan_run import PlanRun, RunOptions, run_plan
from slosh_cli.core.tilt_plan.flat import plan_flat
from slosh_cli.core.tilt_plan.planner import NotFaster, TiltOptions, TiltPlan, plan_tilt
from slosh_cli.errors import InfeasibleError, KinematicsError


@dataclass(frozen=True)
class OrientationChoice:
    """The plans and which one is kept.

    Attributes:
        upright: the upright plan (None: it is infeasible; a tilt plan is kept).
        tilt: the fastest tilt plan, kept (its ``planner`` says which; None: every tilt
            planner was abandoned as not faster, or infeasible, and the upright plan is kept).
        tilt_note: why the other tilt planners' plans were not kept.
    """

    upright: PlanRun | None
    tilt: TiltPlan | None
    tilt_note: str = ""

    @property
    def upright_time(self) -> float:
        return math.nan if self.upright is None else float(self.upright.plan.motion_time)


def fastest_orientation(problem, tilt_opts: TiltOptions, run_opts: RunOptions,
                        progress: Callable[[str], None] | None = None) -> OrientationChoice:
    """Plan upright, then the flat and the QP tilt plans, each capped by the best so far; keep
    the fastest (the upright plan on a tie).

    Raises:
        InfeasibleError, KinematicsError: no orientation has a plan (the reasons are said).
    """
    upright, up_note = None, ""
    try:
        upright = run_plan(problem, replace(run_opts, progress=_prefixed(progress, "upright")))
    except InfeasibleError as exc:
        up_note = str(exc)
    best_time = math.inf if upright is None else float(upright.plan.motion_time)
    best, notes, failures = None, [], []
    for planner, label in ((plan_flat, "flat reference"), (plan_tilt, "tilt QP")):
        opts = replace(tilt_opts, time_cap=best_time)
        try:
            plan = planner(problem.robot, problem.q0, problem.waypoints, problem.limits,
                           problem.liquid, opts, progress=_prefixed(progress, label))
        except NotFaster as exc:
            notes.append(f"{label}: {exc}")
            continue
        except (InfeasibleError, KinematicsError) as exc:
            notes.append(f"{label}: {exc}")
            failures.append(exc)
            continue
        if plan.motion_time >= best_time:
            notes.append(f"{label}: {plan.motion_time:.3f} s, not faster than {best_time:.3f} s")
            continue
        best, best_time = plan, plan.motion_time
    if best is None and upright is None:
        exc = failures[-1] if failures else InfeasibleError("no plan")
        raise type(exc)(f"{'; '.join(notes)}; upright: {up_note}") from exc
    if best is None:
        return OrientationChoice(upright, None, "; ".join(notes) + " (the upright plan's time)")
    return OrientationChoice(upright, best, "; ".join(notes))


def _prefixed(progress: Callable[[str], None] | None, label: str):
    if progress is None:
        return None
    return lambda message: progress(f"{label}: {message}")


__all__ = ["OrientationChoice", "fastest_orientation"]
