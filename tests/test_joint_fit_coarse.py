"""The joint fit of a leg done on the coarse step first (core/min_time/optimal_legs.py
``_coarse_fit``): the fine fit starts from the coarse one's limits. It must give legs within the
joint limits that are not slower than fitting on the fine step alone, with fewer fine SOCPs.

Measured on bench/paths/lift_move_lower.yaml, one build at 15 deg (its lift and lowering are
limited by the joints' velocity): legs of 105 + 238 + 107 samples with the coarse fit, 106 + 238
+ 108 without, from 18 fine-step SOCPs instead of 22."""

from pathlib import Path

import numpy as np

import slosh_cli.core.min_time.optimal_legs as ol
from slosh_cli.core.min_time.joint_fit import JOINT_FILL, _joint_ratios
from slosh_cli.io.path_file import read_path

PATH = Path(__file__).resolve().parents[1] / "bench" / "paths" / "lift_move_lower.yaml"


def _legs(monkeypatch, coarse: bool):
    spec = read_path(PATH)
    fine_searches = []
    search = ol.min_time_segment

    def counted(p0, p1, liquid, vel, acc, alpha, dt, seg):
        res = search(p0, p1, liquid, vel, acc, alpha, dt, seg)
        if dt == spec.dt:
            fine_searches.append(res.n_solves)
        return res

    monkeypatch.setattr(ol, "min_time_segment", counted)
    if not coarse:
        monkeypatch.setattr(ol, "_coarse_fit", lambda *a: (None, None))
    fs = spec.robot.frame_state(spec.q0)
    start = np.array([*fs.position, fs.yaw])
    plan = ol.plan_legs(spec.waypoints, start, spec.limits, spec.liquid, np.radians(15 * 0.995),
                        ol.LegOptions(dt=spec.dt), robot=spec.robot, q0=spec.q0)
    return spec, plan, sum(fine_searches)


def test_the_coarse_fit_is_not_slower_and_needs_fewer_fine_socps(monkeypatch):
    spec, with_coarse, n_with = _legs(monkeypatch, True)
    monkeypatch.undo()
    _, without, n_without = _legs(monkeypatch, False)
    assert any(s < 1.0 for s in with_coarse.scales)  # the joints bind: the fit is exercised
    for a, b in zip(with_coarse.legs, without.legs):
        assert a.n <= b.n, ([x.n for x in with_coarse.legs], [x.n for x in without.legs])
    assert n_with < n_without
    q = spec.q0
    for leg in with_coarse.legs:   # every leg within the fill of the joint limits
        r_v, r_a, q = _joint_ratios(spec.robot, q, leg, spec.dt)
        assert max(r_v, r_a) <= JOINT_FILL * (1 + 1e-9)
