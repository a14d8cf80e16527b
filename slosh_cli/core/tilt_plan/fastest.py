"""``slosh plan --orientation tilt``: the faster of the tilt-compensated and the upright plan.

Tilting is a permission, not an obligation: an upright container is a tilt of 0, inside every
``limits.tilt_deg``, and ``alpha_rel`` of an upright container is the upright plan's ``alpha``.
So the upright plan (the default certified minimum-time method, :func:`run_plan`) is a feasible
answer of the tilt problem, and the tilt planner only has to beat it: it is run with the
upright motion time as its cap (``TiltOptions.time_cap``) and abandoned as soon as it cannot
arrive earlier, which also spares its planning where it would lose (measured in BENCHMARKS.md,
"Tilt compensation": upright wins at 10-15 deg on most benchmark paths and on paths with
vertical segments).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

from slosh_cli.core.plan_run import PlanRun, RunOptions, run_plan
from slosh_cli.core.tilt_plan.planner import NotFaster, TiltOptions, TiltPlan, plan_tilt
from slosh_cli.errors import InfeasibleError, KinematicsError


@dataclass(frozen=True)
class OrientationChoice:
    """Both plans and which one is kept.

    Attributes:
        upright: the upright plan (None: it is infeasible; the tilt plan is kept).
        tilt: the tilt plan, kept (None: abandoned as not faster, or infeasible: ``tilt_note``
            says why, and the upright plan is kept).
    """

    upright: PlanRun | None
    tilt: TiltPlan | None
    tilt_note: str = ""

    @property
    def upright_time(self) -> float:
        return math.nan if self.upright is None else float(self.upright.plan.motion_time)


def fastest_orientation(problem, tilt_opts: TiltOptions, run_opts: RunOptions,
                        progress: Callable[[str], None] | None = None) -> OrientationChoice:
    """Plan upright, then tilted with the upright motion time as the cap; keep the faster.

    Raises:
        InfeasibleError, KinematicsError: neither orientation has a plan (the tilt plan's
            reason is raised).
    """
    upright, up_note = None, ""
    try:
        upright = run_plan(problem, replace(run_opts, progress=_prefixed(progress, "upright")))
    except InfeasibleError as exc:
        up_note = str(exc)
    cap = math.inf if upright is None else float(upright.plan.motion_time)
    try:
        tilt = plan_tilt(problem.robot, problem.q0, problem.waypoints, problem.limits,
                         problem.liquid, replace(tilt_opts, time_cap=cap),
                         progress=_prefixed(progress, "tilt"))
    except NotFaster as exc:
        return OrientationChoice(upright, None, f"{exc}, the upright plan's time")
    except (InfeasibleError, KinematicsError) as exc:
        if upright is None:
            raise type(exc)(f"{exc}; upright: {up_note}") from exc
        return OrientationChoice(upright, None, str(exc))
    if upright is not None and tilt.motion_time >= cap:
        return OrientationChoice(upright, None, f"the tilted motion takes "
                                 f"{tilt.motion_time:.3f} s, the upright one {cap:.3f} s")
    return OrientationChoice(upright, tilt)


def _prefixed(progress: Callable[[str], None] | None, label: str):
    if progress is None:
        return None
    return lambda message: progress(f"{label}: {message}")


__all__ = ["OrientationChoice", "fastest_orientation"]
