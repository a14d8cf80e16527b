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


# --- the guess from the coarse step (LegLimits.guessed) -------------------------------------

def test_guessed_limits_that_leave_the_joints_free_are_raised():
    """A leg planned with guessed limits that uses 80 % of the fill is planned again with
    what the guess lowered raised by 0.98 * fill / r (capped at GUESS_RAISE); a leg near the
    fill is kept as it is."""
    from slosh_cli.core.min_time import joint_fit as jf

    guess = LegLimits(TaskLimits(np.full(4, 0.5), np.full(4, 5.0), np.full(4, 100.0)), 0.7,
                      guessed=True)
    # velocity lowered by the guess, used at 80 %: raised; acceleration at the task limit: kept
    up_v, up_a = jf._raise(guess, TASK, 0.8 * 0.97, 0.5, 0.97)
    assert up_v == pytest.approx(0.98 / 0.8) and up_a == 1.0
    assert jf._raise(guess, TASK, 0.99 * 0.97, 0.5, 0.97) == (1.0, 1.0)
    assert jf._raise(guess, TASK, 0.1, 0.1, 0.97) == (jf.GUESS_RAISE, 1.0)
    # an earlier build's own limits (not a guess) are never raised
    assert jf._raise(LegLimits(guess.limits, 0.7), TASK, 0.1, 0.1, 0.97) == (1.0, 1.0)


def test_a_coarse_leg_is_replayed_on_the_fine_step_as_held_accelerations():
    """_fine_samples: the positions and velocities between a coarse leg's samples are those of
    its held accelerations (exact for constant acceleration), its own samples unchanged."""
    from types import SimpleNamespace

    from slosh_cli.core.min_time.joint_fit import _fine_samples

    rng = np.random.default_rng(3)
    h, n, sub = 0.016, 12, 4
    acc = np.vstack([rng.normal(size=(n, 4)), np.zeros((1, 4))])
    vel = np.vstack([np.zeros((1, 4)), np.cumsum(acc[:-1] * h, axis=0)])
    pos = np.zeros((n + 1, 4))
    for k in range(n):
        pos[k + 1] = pos[k] + vel[k] * h + 0.5 * acc[k] * h * h
    leg = SimpleNamespace(position=pos, velocity=vel, acceleration=acc,
                          solution=SimpleNamespace(dt=h))
    p, v = _fine_samples(leg, sub)
    assert p.shape == (n * sub + 1, 4)
    np.testing.assert_allclose(p[::sub], pos, atol=1e-12)
    np.testing.assert_allclose(v[::sub], vel, atol=1e-12)
    # the fine samples' own finite differences are the held accelerations
    a_fine = np.diff(v, axis=0) / (h / sub)
    np.testing.assert_allclose(a_fine, np.repeat(acc[:-1], sub, axis=0), atol=1e-9)
    p1, v1 = _fine_samples(leg, 1)
    assert p1 is pos and v1 is vel
