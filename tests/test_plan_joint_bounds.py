"""Joint acceleration bounds from the invariant set: every state they allow stays stoppable."""

import numpy as np

from slosh_cli.core.robot.joint_bounds import in_viable_set, joint_acc_bounds

DT = 0.004
Q_MIN, Q_MAX = np.array([-1.0, -2.0]), np.array([1.0, 0.5])
V_MAX, A_MAX = np.array([2.0, 3.0]), np.array([5.0, 20.0])


def _random_viable(rng, n):
    out = []
    while len(out) < n:
        q = rng.uniform(Q_MIN, Q_MAX)
        v = rng.uniform(-V_MAX, V_MAX)
        if np.all(in_viable_set(q, v, Q_MIN, Q_MAX, V_MAX, A_MAX, DT)):
            out.append((q, v))
    return out


def test_random_inputs_within_the_bounds_never_leave_the_set():
    rng = np.random.default_rng(0)
    for q, v in _random_viable(rng, 40):
        for _ in range(400):
            lo, hi = joint_acc_bounds(q, v, Q_MIN, Q_MAX, V_MAX, A_MAX, DT)
            assert np.all(lo <= hi + 1e-12)
            assert np.all(lo >= -A_MAX - 1e-12) and np.all(hi <= A_MAX + 1e-12)
            u = rng.uniform(lo, hi)
            q, v = q + DT * v + 0.5 * DT * DT * u, v + DT * u
            assert np.all(in_viable_set(q, v, Q_MIN, Q_MAX, V_MAX, A_MAX, DT, tol=1e-9))


def test_pushing_at_the_upper_bound_stops_at_the_position_limit():
    q, v = np.array([0.0, -1.0]), np.array([0.0, 0.0])
    qs = []
    for _ in range(3000):
        _, hi = joint_acc_bounds(q, v, Q_MIN, Q_MAX, V_MAX, A_MAX, DT)
        q, v = q + DT * v + 0.5 * DT * DT * hi, v + DT * hi
        qs.append(q)
        assert np.all(np.abs(v) <= V_MAX + 1e-9)
    qs = np.array(qs)
    assert np.all(qs <= Q_MAX + 1e-12)
    # it gets there: within the last braking step's margin a T^2 / 8 (+ rounding)
    assert np.all(Q_MAX - qs[-1] <= A_MAX * DT * DT / 8 + 1e-6)
    assert np.all(np.abs(v) < 1e-3)  # at rest there, up to a creeping approach


def test_a_state_outside_the_set_still_gets_usable_bounds():
    q, v = np.array([0.999, 0.0]), np.array([1.9, 0.0])  # cannot stop before q_max = 1
    lo, hi = joint_acc_bounds(q, v, Q_MIN, Q_MAX, V_MAX, A_MAX, DT)
    assert np.all(lo <= hi)
    assert hi[0] == -A_MAX[0]  # collapsed onto full braking
