"""File formats: round trips, and bad input rejected with file/line/field."""


import numpy as np
import pytest

from slosh_cli.core.liquid.model import LiquidModel
from slosh_cli.core.trajectory import Trajectory
from slosh_cli.errors import InputError
from slosh_cli.io.alpha_csv import read_alpha_csv, write_alpha_csv
from slosh_cli.io.atomic import atomic_write_text
from slosh_cli.io.model_file import ModelFile, read_model, write_model
from slosh_cli.io.traj_csv import read_trajectory, write_trajectory

HEADER = "t_s,x_m,y_m,z_m\n"


def write(tmp_path, text, name="traj.csv"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def test_trajectory_round_trip(tmp_path, rng):
    n = 40
    t = np.cumsum(rng.uniform(0.003, 0.005, n))
    traj = Trajectory(t=t, position=rng.normal(size=(n, 3)), yaw=rng.uniform(-3, 3, n),
                      q=rng.uniform(-2, 2, (n, 6)), qd=rng.normal(size=(n, 6)),
                      velocity=rng.normal(size=(n, 3)), acceleration=rng.normal(size=(n, 3)),
                      alpha=rng.uniform(0, 0.2, n), acc_hold="zoh")
    path = tmp_path / "rt.csv"
    write_trajectory(path, traj, {"robot": "irb140", "omega_n": 22.7})
    back = read_trajectory(path)
    assert back.meta["robot"] == "irb140" and back.meta_float("omega_n") == 22.7
    assert back.traj.acc_hold == "zoh"
    assert np.allclose(back.traj.t, t, atol=5e-7)
    for name, tol in (("position", 5e-10), ("q", 1e-10), ("qd", 1e-8), ("velocity", 5e-10),
                      ("acceleration", 5e-10), ("yaw", 1e-7), ("alpha", 1e-7)):
        assert np.allclose(getattr(back.traj, name), getattr(traj, name), atol=tol), name
    assert "q1_deg" in path.read_text().splitlines()[3]


def test_units_are_converted(tmp_path):
    p = write(tmp_path, "t_ms,x_mm,y_mm,z_mm,q1_rad\n0,100,0,0,0.5\n10,200,0,0,0.5\n")
    tf = read_trajectory(p)
    assert np.allclose(tf.traj.t, [0, 0.01])
    assert np.allclose(tf.traj.position[:, 0], [0.1, 0.2])
    assert np.allclose(tf.traj.q[:, 0], 0.5)


@pytest.mark.parametrize("text, match, line", [
    (HEADER + "0,0,0,0\n0.1,0,nan,0\n", "not finite", 3),
    (HEADER + "0,0,0,0\n0.1,0,inf,0\n", "not finite", 3),
    (HEADER + "0,0,0,0\n0.1,0,abc,0\n", "'abc' is not a number", 3),
    (HEADER + "0,0,0,0\n0.1,0,0,0\n0.1,0,0,0\n", "strictly increasing", 4),
    (HEADER + "0,0,0,0\n0.1,0,0\n", "has 3 values", 3),
    ("t_s,x_m,y_m\n0,0,0\n1,0,0\n", "missing z_m", 1),
    ("t_s,x_furlong,y_m,z_m\n0,0,0,0\n1,0,0,0\n", "unknown unit 'furlong'.*valid: m, mm", 1),
    ("t_s,w_m,y_m,z_m\n0,0,0,0\n1,0,0,0\n", "unknown column 'w_m'", 1),
    ("time,x_m,y_m,z_m\n0,0,0,0\n1,0,0,0\n", "no unit", 1),
    ("x_m,y_m,z_m\n0,0,0\n1,0,0\n", "missing the time column", 1),
    ("t_s,yaw_deg\n0,0\n1,0\n", "needs the container position", 1),
    (HEADER + "0,0,0,0\n", "needs at least 2", None),
    ("", "empty file", None),
    ("# robot: irb140\n", "empty file", None),
])
def test_bad_trajectory_files(tmp_path, text, match, line):
    p = write(tmp_path, text)
    with pytest.raises(InputError, match=match) as err:
        read_trajectory(p)
    assert err.value.path == p
    assert err.value.line == line
    assert str(err.value).startswith(p + (f":{line}" if line else ""))


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        read_trajectory(tmp_path / "nope.csv")
    (tmp_path / "b.csv").write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(InputError, match="not a text file"):
        read_trajectory(tmp_path / "b.csv")
    with pytest.raises(InputError, match="is a folder"):
        read_trajectory(tmp_path)


def test_bad_metadata_number(tmp_path):
    p = write(tmp_path, "# omega_n: fast\n" + HEADER + "0,0,0,0\n1,0,0,0\n")
    with pytest.raises(InputError, match="must be a number") as err:
        read_trajectory(p).meta_float("omega_n")
    assert err.value.line == 1


def test_model_file_round_trip(tmp_path):
    mf = ModelFile(model=LiquidModel(22.7, 0.008), omega_n_std=0.05, xi_std=0.001, source="test",
                   extra={"container": {"radius": 0.035, "fill": 0.08}})
    write_model(tmp_path / "m.yaml", mf)
    back = read_model(tmp_path / "m.yaml")
    assert back.model == mf.model
    assert (back.omega_n_std, back.xi_std, back.source) == (0.05, 0.001, "test")
    assert back.extra["container"] == {"radius": 0.035, "fill": 0.08}
    assert "rad/s" in (tmp_path / "m.yaml").read_text()


@pytest.mark.parametrize("text, match", [
    ("xi: 0.01\n", "missing required key 'omega_n'"),
    ("omega_n: 20\n", "missing required key 'xi'"),
    ("omega_n: -3\nxi: 0.01\n", "omega_n must be within 0.1-1000 rad/s"),
    ("omega_n: 20\nxi: 1.5\n", "0 <= xi < 1"),
    ("omega_n: fast\nxi: 0.01\n", "must be a finite number"),
    ("omega_n: .nan\nxi: 0.01\n", "must be a finite number"),
    ("omega_n: 20\nxi: 0.01\nxi_std: -1\n", "xi_std must be >= 0"),
    ("- 1\n- 2\n", "must be a YAML mapping"),
    ("", "empty"),
    ("omega_n: [1\n", "not valid YAML"),
])
def test_bad_model_files(tmp_path, text, match):
    p = tmp_path / "m.yaml"
    p.write_text(text)
    with pytest.raises(InputError, match=match) as err:
        read_model(p)
    assert str(p) in str(err.value)


def test_alpha_csv_round_trip(tmp_path):
    t = np.linspace(0, 1, 31)
    tilt = np.column_stack([np.sin(t), np.cos(t)])
    write_alpha_csv(tmp_path / "a.csv", t, tilt, {"source": "test"})
    back = read_alpha_csv(tmp_path / "a.csv")
    assert np.allclose(back.alpha_deg, np.hypot(tilt[:, 0], tilt[:, 1]), atol=1e-6)
    assert np.allclose(back.tilt_deg, tilt, atol=1e-6)


def test_atomic_write_keeps_the_old_file_on_failure(tmp_path):
    p = tmp_path / "out.txt"
    p.write_text("good")
    with pytest.raises(RuntimeError):
        from slosh_cli.io.atomic import atomic_write
        with atomic_write(p) as fh:
            fh.write("partial")
            raise RuntimeError("boom")
    assert p.read_text() == "good"
    assert [x.name for x in tmp_path.iterdir()] == ["out.txt"]
    with pytest.raises(InputError, match="does not exist"):
        atomic_write_text(tmp_path / "no" / "x.txt", "x")
