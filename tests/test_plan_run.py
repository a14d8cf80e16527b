"""Planned trajectories on a straight and a curved path.

Tolerances: joint limits exactly (1e-9 relative for rounding); container tilt <= 0.1 deg;
alpha_max of `slosh verify`'s nonlinear model <= alpha_lim + 0.05 deg (the planner plans to
alpha_lim (1 - 5 %), which covers the ZOH-vs-spline and linear-vs-nonlinear differences); arrival
within 1 mm and overshoot <= 1 mm at every stop.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from slosh_cli.core.certify.verify import certify
from slosh_cli.core.paths import TaskLimits
from slosh_cli.core.plan_run import RunOptions, run_plan
from slosh_cli.core.reactive.otg import TaskOtg
from slosh_cli.core.reactive.planner import GEN_FILL
from slosh_cli.io.path_file import read_path

PATHS = Path(__file__).resolve().parents[1] / "bench" / "paths"
CONSISTENT_ENVELOPE = RunOptions(mode="consistent", cone="envelope", method="reactive")
ALPHA = 10.0
VERIFY_TOL_DEG = 0.05


@pytest.fixture(scope="module")
def planned():
    out = {}
    for name in ("straight", "arc"):
        spec = read_path(PATHS / f"{name}.yaml", alpha_lim_deg=ALPHA)
        out[name] = (spec, run_plan(spec, CONSISTENT_ENVELOPE).plan)
    return out


@pytest.mark.parametrize("name", ["straight", "arc"])
def test_limits_tilt_arrival_and_verify(planned, name):
    spec, res = planned[name]
    tr, lim = res.trajectory, spec.robot.limits
    assert res.arrived and res.fallbacks == 0
    assert np.all(tr.q >= lim.q_min) and np.all(tr.q <= lim.q_max)
    assert np.all(np.abs(tr.qd) <= lim.v_max * (1 + 1e-9))
    acc = np.diff(tr.qd, axis=0) / spec.dt
    assert np.all(np.abs(acc) <= lim.a_max * (1 + 1e-6))
    assert math.degrees(np.max(tr.tilt)) <= 0.1
    for stop in res.stops:
        assert stop.arrived and stop.error <= 1e-3 and stop.overshoot <= 1e-3
    assert math.degrees(res.alpha_max) <= ALPHA
    cert = certify(tr, spec.liquid, math.radians(ALPHA))
    assert math.degrees(cert.nonlinear.alpha_max) <= ALPHA + VERIFY_TOL_DEG
    assert math.degrees(cert.linear.alpha_max) <= ALPHA + VERIFY_TOL_DEG
    assert cert.nonlinear.after_bound is not None and cert.nonlinear.after_bound <= math.radians(ALPHA)
    # the predicted alpha after the last stop decays and never exceeds the limit
    k_end = int(round(res.motion_time / spec.dt))
    assert np.all(tr.alpha[k_end:] <= math.radians(ALPHA))
    assert res.after_motion_bound <= math.radians(ALPHA)


def test_infinite_limit_reproduces_plain_generator_tracking():
    """No alpha limit, task limits the joints can follow: the container follows the open-loop
    ruckig trajectory (at the generator's share GEN_FILL of the task limits) from start to stop."""
    spec = read_path(PATHS / "straight.yaml", alpha_lim_deg=math.inf)
    spec.limits = TaskLimits.from_scalars(1.0, 2.0, 30.0, math.radians(90), math.radians(360))
    res = run_plan(spec, CONSISTENT_ENVELOPE).plan
    assert res.arrived and res.restarts <= 1  # only the first call starts the generator
    assert res.legs[0].time_scale == 1.0 and res.legs[0].shaping.acc_scale == 1.0
    gen = TaskLimits(spec.limits.velocity * GEN_FILL, spec.limits.acceleration * GEN_FILL, spec.limits.jerk)
    start = np.array([*res.trajectory.position[0], res.trajectory.yaw[0]])
    target = np.array([*spec.waypoints[0].position, res.targets[0, 3]])
    otg = TaskOtg(spec.dt, gen)
    x, v, a = start, np.zeros(4), np.zeros(4)
    ref = [x]
    for _ in range(5000):
        s = otg.step(x, v, a, target)
        x, v, a = s.position, s.velocity, s.acceleration
        ref.append(x)
        if s.finished:
            break
    ref = np.array(ref)
    k_end = int(round(res.motion_time / spec.dt))
    assert abs(k_end - (len(ref) - 1)) <= 1
    n = min(len(ref), k_end + 1)
    dev = np.max(np.linalg.norm(res.trajectory.position[:n] - ref[:n, :3], axis=1))
    assert dev < 1e-5


def test_a_lower_limit_gives_a_longer_motion(planned):
    spec15 = read_path(PATHS / "straight.yaml", alpha_lim_deg=15.0)
    t15 = run_plan(spec15, CONSISTENT_ENVELOPE).plan.motion_time
    t10 = planned["straight"][1].motion_time
    spec_inf = read_path(PATHS / "straight.yaml", alpha_lim_deg=math.inf)
    t_inf = run_plan(spec_inf, CONSISTENT_ENVELOPE).plan.motion_time
    assert t_inf < t15 < t10


def test_the_paper_scheme_circles_where_the_consistent_generator_arrives(planned):
    """With the published scheme (user task limits, one-sample cone) the container
    does not settle at the stop; the consistent generator arrives without overshoot (above)."""
    from slosh_cli.core.reactive.planner import PlanOptions, plan

    spec = read_path(PATHS / "straight.yaml", alpha_lim_deg=ALPHA)
    opts = PlanOptions(dt=spec.dt, alpha_lim=spec.alpha_lim, mode="paper", max_time=4.0)
    res = plan(spec.robot, spec.q0, spec.waypoints, spec.limits, spec.liquid, opts)
    assert not res.arrived
    target = spec.waypoints[0].position
    dist = np.linalg.norm(res.trajectory.position - target, axis=1)
    assert dist[-1] > 1e-3  # still away from the stop after 4 s (the consistent plan needs 1.43 s)
    assert planned["straight"][1].motion_time < 1.5


def test_joint_limited_leg_without_slosh_limit_arrives_without_overshoot():
    """The diagonal benchmark path with no angle limit: the joints, not the liquid, limit the
    move (joint 3 at 5 m/s^2). One joint dry run underestimated what the scaled leg needs and
    joint 3 saturated while braking (1.45 mm overshoot); the dry run is repeated until the leg
    fits. Overshoot <= 1 um, no joint acceleration above 95 % of its limit."""
    spec = read_path(PATHS / "diagonal.yaml", alpha_lim_deg=float("inf"))
    res = run_plan(spec, CONSISTENT_ENVELOPE).plan
    assert res.arrived and res.fallbacks == 0
    assert all(s.overshoot <= 1e-6 for s in res.stops)
    acc = np.abs(np.diff(res.trajectory.qd, axis=0)) / spec.dt
    assert np.max(acc / spec.robot.limits.a_max) <= 0.95
