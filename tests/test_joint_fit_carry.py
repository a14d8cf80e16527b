"""The carried-over joint scaling of the optimal reference's legs (core/min_time/joint_fit.py):
a leg that cannot be planned with an earlier build's limits within the cap is planned again from
the task limits; without a carried scaling the planner's InfeasibleError is not swallowed."""

import numpy as np
import pytest

from slosh_cli.core.min_time.joint_fit import CARRY_SAMPLES, LegLimits, carried_cap, fit_leg
from slosh_cli.core.paths import TaskLimits
from slosh_cli.errors import InfeasibleError

TASK = TaskLimits(np.full(4, 1.0), np.full(4, 5.0), np.full(4, 100.0))
SLOW = LegLimits(TaskLimits(np.full(4, 0.5), np.full(4, 2.0), np.full(4, 30.0)), 0.7)


def test_cap_is_two_percent_or_two_samples():
    assert carried_cap(10) == 10 + CARRY_SAMPLES
    assert carried_cap(400) == 408


def test_carried_limits_that_do_not_fit_fall_back_to_the_task_limits():
    calls = []

    def plan_one(lim, carried):
        calls.append((lim, carried))
        if carried:
            raise InfeasibleError("longer than the cap")
        return "leg"

    leg, ll, _ = fit_leg(plan_one, TASK, SLOW, None, None, 0.004, 0.97, "w")
    assert leg == "leg" and ll.limits is TASK and ll.scale == 1.0
    assert [c for _, c in calls] == [True, False] and calls[0][0] is SLOW.limits


def test_carried_limits_that_fit_are_kept():
    leg, ll, _ = fit_leg(lambda lim, carried: lim, TASK, SLOW, None, None, 0.004, 0.97, "w")
    assert leg is SLOW.limits and ll == SLOW


def test_infeasible_without_carried_limits_propagates():
    def plan_one(lim, carried):
        raise InfeasibleError("no leg")

    with pytest.raises(InfeasibleError):
        fit_leg(plan_one, TASK, None, None, None, 0.004, 0.97, "w")
