"""The printed resolution of a column (core/certify/resolution.py): every value parsed from a
printed column is within half the returned step of the number that was printed, for fixed
decimals, significant digits (C printf's %g, C++ ostream's default) and full precision; and a
trajectory printed with significant digits verifies as the same trajectory printed in full."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import invoke
from hypothesis import given, settings
from hypothesis import strategies as st

from slosh_cli.core.certify.resolution import column_resolution, varying_resolution

FORMATS = ([f"%.{n}f" for n in range(3, 10)] + [f"%.{n}g" for n in range(3, 11)] + ["%.15g"]
           + [f"%.{n}e" for n in range(2, 10)] + ["repr"])


def _printed(values: np.ndarray, fmt: str) -> np.ndarray:
    if fmt == "repr":
        return np.array([float(repr(float(v))) for v in values])
    return np.array([float(fmt % v) for v in values])


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(fmt=st.sampled_from(FORMATS), seed=st.integers(0, 2**32 - 1),
       decades=st.integers(0, 6), n=st.integers(2, 200), scale_exp=st.integers(-4, 2))
def test_every_value_is_within_half_a_step_of_what_was_printed(fmt, seed, decades, n, scale_exp):
    # measured data: continuous values across up to `decades` decades, both signs, some zeros
    rng = np.random.default_rng(seed)
    true = 10.0 ** (scale_exp - rng.uniform(0, decades, n)) * rng.choice([-1, 1], n)
    true[rng.uniform(size=n) < 0.05] = 0.0
    parsed = _printed(true, fmt)
    step = column_resolution(parsed)
    # half a step of the decimal, plus the double's own rounding of the printed decimal
    eps = np.finfo(float).eps
    assert np.all(np.abs(parsed - true) <= 0.5 * step + eps * np.abs(true) + 1e-300), (fmt, step)


@pytest.mark.parametrize("fmt, expected", [
    ("%.6f", 1e-6), ("%.9f", 1e-9), ("%.3f", 1e-3),
    ("%.6g", 1e-6),       # values up to 0.6 and down to 1e-5: the large values' step
    ("%.4e", 1e-5),
])
def test_the_step_is_the_printers(fmt, expected):
    rng = np.random.default_rng(3)
    v = np.concatenate([rng.uniform(0.1, 0.6, 400), rng.uniform(1e-5, 1e-4, 40)])
    assert column_resolution(_printed(v, fmt)) == pytest.approx(expected, rel=1e-12)


def test_short_numbers_and_integers_are_not_coarse_printers():
    assert column_resolution(np.array([1.0, 0.9])) == pytest.approx(0.1)   # one decimal
    assert column_resolution(np.array([0.0, 1.0, 2.0])) == 1e-3            # integers say nothing
    assert column_resolution(np.zeros(4)) == 1e-3
    # a held short value beside a motion printed to 9 decimals: the motion's step
    held = np.array([0.45] * 100 + [0.249999936, 0.123456789])
    assert column_resolution(held) == pytest.approx(1e-9)
    assert list(varying_resolution(np.array([[1.0, 0.5], [1.0, 0.25]]))) == [0.0, 0.01]


def test_tiny_and_full_precision_values():
    assert column_resolution(np.array([3.5e-307, 8.7e-306])) < 1e-300       # no overflow
    rng = np.random.default_rng(0)
    full = rng.uniform(-1, 1, 50)
    assert column_resolution(full) <= 1e-14      # read as 15 digits: DBL_DIG (%.15g)
    dbl_dig = np.array([float(f"{v:.15g}") for v in rng.uniform(0.45, 1.2, 200)])
    assert column_resolution(dbl_dig) == pytest.approx(1e-14)   # 15 digits of values >= 1


def _write(path, header_lines, columns, data, fmt, formats=None):
    """``fmt`` for every column, except those named in ``formats``."""
    fmts = [(formats or {}).get(c, fmt) for c in columns]
    with open(path, "w") as f:
        f.write("\n".join(header_lines) + "\n" + ",".join(columns) + "\n")
        for row in data:
            f.write(",".join(f % v for f, v in zip(fmts, row)) + "\n")


@pytest.mark.parametrize("fmt", ["%.6g", "%.7g"])
def test_a_plan_printed_with_significant_digits_verifies_as_printed_in_full(tmp_path, fmt):
    # slosh plan's CSV (positions, velocities, accelerations at 250 Hz), rewritten as a C++
    # logger would: before, %.6g was refused (the velocity and acceleration columns' small values
    # near the stops set a step of 1e-10 for the whole column)
    plan = tmp_path / "plan.csv"
    r = invoke("plan", "data/sample_path.yaml", "--alpha-lim", "15", "-o", plan)
    assert r.exit_code == 0, r.output
    lines = plan.read_text().splitlines()
    header = [ln for ln in lines if ln.startswith("#")]
    columns = lines[len(header)].split(",")
    data = np.loadtxt(plan, delimiter=",", comments="#", skiprows=len(header) + 1)
    printed = tmp_path / "g.csv"
    # the heading in degrees to 6 digits (1e-3 deg near 180) cannot show the container stopped
    # turning at 250 Hz (tests/test_resolution.py::test_a_heading_printed_too_coarsely...)
    _write(printed, header, columns, data, fmt, {"yaw_deg": "%.7g"})
    full = invoke("verify", plan, "--json")
    short = invoke("verify", printed, "--json")
    assert full.exit_code == 0 and short.exit_code == 0, short.output
    a, b = json.loads(full.output), json.loads(short.output)
    for model in ("linear", "nonlinear"):
        assert b["models"][model]["alpha_max_deg"] == pytest.approx(
            a["models"][model]["alpha_max_deg"], abs=0.05)


def test_a_heading_printed_too_coarsely_for_its_rate_cannot_show_a_rest(tmp_path):
    """The heading in degrees with 6 significant digits (``%.6g``: 180 to 1e-3 deg) at 250 Hz:
    its last three rows allow 0.5 deg/s, above the rest threshold (0.057 deg/s), so nothing is
    certified after the trajectory (exit 1, said why). Read as the radians it becomes, the
    column looked exact and passed; its step is found in the file's unit now."""
    plan = tmp_path / "plan.csv"
    assert invoke("plan", "data/sample_path.yaml", "--alpha-lim", "15", "-o", plan).exit_code == 0
    lines = plan.read_text().splitlines()
    header = [ln for ln in lines if ln.startswith("#")]
    columns = lines[len(header)].split(",")
    data = np.loadtxt(plan, delimiter=",", comments="#", skiprows=len(header) + 1)
    printed = tmp_path / "g.csv"
    _write(printed, header, columns, data, "%.9g", {"yaw_deg": "%.6g"})
    r = invoke("verify", printed)
    assert r.exit_code == 1
    assert "may still turn about the vertical at up to 0.5 deg/s" in r.output


@pytest.mark.parametrize("rate_hz, decimals", [(100, 10), (250, 6)])
def test_round_values_printed_with_many_decimals_are_read_with_them(tmp_path, rate_hz, decimals):
    """A bang-bang move whose samples are round numbers (0.03 m/s steps at 100 Hz, 3 m/s^2)
    printed with fixed decimals: the values alone look like 2 decimals (0.03, 0.0), the text has
    ``decimals``. Read from the values, the zero velocity rows at the end allowed 8.7 mm/s and
    the zero rows at the start 87 mm/s (exit 1, "may still move"; "starts_at_rest": false); read
    from the text they are zero to 5e-11 (exit 0)."""
    h, a = 1.0 / rate_hz, 3.0
    n_acc = int(round(0.3 / h))
    acc = np.concatenate([np.zeros(20), np.full(n_acc, a), np.full(n_acc, -a), np.zeros(150)])
    vel = np.concatenate([[0.0], np.cumsum(acc[:-1]) * h])
    pos = 0.5 + np.concatenate([[0.0], np.cumsum(0.5 * (vel[:-1] + vel[1:])) * h])
    t = np.arange(acc.size) * h
    path = tmp_path / "zoh.csv"
    fx = f"%.{decimals}f"
    with open(path, "w") as f:
        f.write("# omega_n: 20\n# xi: 0.01\n# acceleration_hold: zoh\n")
        f.write("t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,ax_mps2,ay_mps2,az_mps2\n")
        for row in zip(t, pos, vel, acc):
            f.write(f"{row[0]:.4f},{fx % row[1]},0,0.5,{fx % row[2]},0,0,{row[3]:.6f},0,0\n")
    r = invoke("verify", path, "--json")
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["starts_at_rest"] is True


def test_the_text_says_how_a_cell_was_printed():
    from slosh_cli.io.csv_table import printed_exponent

    cases = {"0.0300000000": -10, "-0.0000000000": -10, "1.5e-3": -4, "1.23457E+02": -3,
             "12": 0, "1200": 0, ".5": -1, "7.": 0, "3e-2": -2}
    assert {c: printed_exponent(c) for c in cases} == cases
    # the text bounds the step found from the values, never loosens it
    round_values = np.array([0.03, 0.06, 0.0, 0.27])
    assert column_resolution(round_values) == pytest.approx(0.01)
    assert column_resolution(round_values, printed=1e-10) == pytest.approx(1e-10)
    assert column_resolution(round_values, printed=1.0) == pytest.approx(0.01)


def test_integer_cells_in_millimetres_are_exact_to_half_a_millimetre(tmp_path):
    """x_mm printed as integers (800): read from the text, the step was taken as the integers'
    guess (1e-3 of the unit: 1 um), and a container creeping at 20 mm/s over its last rows,
    which the integers cannot show, was certified at rest. The same motion in metres with 3
    decimals was not; now neither is (exit 1, "may still move")."""
    h = 0.01
    t = np.arange(0, 3.0, h)
    s = np.clip((t - 0.2) / 1.0, 0, 1)
    x = 0.5 + 0.3 * s**3 * (10 - 15 * s + 6 * s * s) + np.maximum(t - (t[-1] - 0.025), 0) * 0.02
    for unit, scale, fmt in (("mm", 1000, "%.0f"), ("m", 1, "%.3f")):
        path = tmp_path / f"{unit}.csv"
        z = fmt % (0.5 * scale)
        rows = "".join(f"{ti:.2f},{fmt % (xi * scale)},0,{z}\n" for ti, xi in zip(t, x))
        path.write_text(f"# omega_n: 20\n# xi: 0.01\nt_s,x_{unit},y_{unit},z_{unit}\n{rows}")
        r = invoke("verify", path)
        assert r.exit_code == 1 and "may still move" in r.output, (unit, r.output)


def test_a_joint_file_printed_coarsely_cannot_show_a_rest(tmp_path):
    """Joints printed to 0.01 deg at 250 Hz, joint 1 creeping 0.8 deg/s (7 mm/s at the
    container) over the last rows, which all print the same: the forward kinematics' positions
    were taken as exact, and the file was certified at rest. The joints' rounding now goes
    through the kinematics (|J| times the steps), and the digits cannot show a rest."""
    h = 0.004
    t = np.arange(0, 2.0, h)
    s = np.clip((t - 0.2) / 0.6, 0, 1)
    b = s**3 * (10 - 15 * s + 6 * s * s)
    q0, q1 = np.array([0, 20, 10, 0, 60, 0.0]), np.array([9.9952, 20.5, 9.5, 0, 60, 0])
    q = q0 + b[:, None] * (q1 - q0)
    q[-4:, 0] = 9.9952 + 0.8 * h * np.arange(4)
    path = tmp_path / "q.csv"
    path.write_text("# robot: irb140\n# tool: 0,0,0.1,180,0,0\n# omega_n: 22.7\n# xi: 0.008\n"
                    "t_s," + ",".join(f"q{i}_deg" for i in range(1, 7)) + "\n" + "".join(
                        f"{ti:.3f}," + ",".join(f"{v:.2f}" for v in qi) + "\n"
                        for ti, qi in zip(t, q)))
    r = invoke("verify", path)
    assert r.exit_code == 1 and "may still move" in r.output
    # printed with 9 decimals, the same motion (no creep) is certified at rest
    q[-4:, 0] = 9.9952
    path.write_text("# robot: irb140\n# tool: 0,0,0.1,180,0,0\n# omega_n: 22.7\n# xi: 0.008\n"
                    "t_s," + ",".join(f"q{i}_deg" for i in range(1, 7)) + "\n" + "".join(
                        f"{ti:.3f}," + ",".join(f"{v:.9f}" for v in qi) + "\n"
                        for ti, qi in zip(t, q)))
    assert invoke("verify", path).exit_code == 0
