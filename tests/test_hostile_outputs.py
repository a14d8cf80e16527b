"""Class C of hostile input: outputs and inputs are never lost.

A failed run leaves every output as it was (all are staged and committed together); an output
that names an input, or another output, is refused; devices and FIFOs are written directly,
symlinks followed; write failures are reported; modes follow the umask or the file replaced;
Ctrl-C during identify ends cleanly. Each test fails on the code before the fix.
"""

from __future__ import annotations

import os
import shutil
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import invoke

from slosh_cli.errors import InputError
from slosh_cli.io import outputs

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"
MODEL = ("--radius", "0.035", "--fill", "0.08")


def _one_error(r) -> str:
    errors = [ln for ln in r.stderr.splitlines() if ln.startswith("error: ")]
    assert len(errors) == 1 and "Traceback" not in r.stderr, r.stderr
    return errors[0]


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


# ----------------------------------------------------------------------------- staging
def test_a_failing_second_output_leaves_the_first_untouched(tmp_path):
    """plan -o good.csv --rapid missing/t.mod wrote good.csv, then failed."""
    good = tmp_path / "good.csv"
    good.write_text("yesterday's trajectory\n")
    r = invoke("plan", DATA / "sample_path.yaml", "-o", good, "--rapid", tmp_path / "no" / "t.mod")
    assert r.exit_code == 2 and "does not exist" in _one_error(r) and "--rapid" in r.stderr
    assert good.read_text() == "yesterday's trajectory\n" and _leftovers(tmp_path) == []


def test_outputs_are_committed_together_or_not_at_all(tmp_path):
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("old a")
    with pytest.raises(RuntimeError), outputs.run() as run:
        run.stage(a, b"new a")
        run.stage(b, b"new b")
        raise RuntimeError("the command failed after staging")
    assert a.read_text() == "old a" and not b.exists() and _leftovers(tmp_path) == []
    with outputs.run() as run:
        run.stage(a, b"new a")
        run.stage(b, b"new b")
        assert a.read_text() == "old a"          # nothing replaced before the commit
    assert a.read_text() == "new a" and b.read_text() == "new b"


@pytest.mark.slow
def test_identify_failing_plot_keeps_the_model(tmp_path):
    """identify -o m.yaml --plot /proc/p.png left m.yaml written."""
    model = tmp_path / "m.yaml"
    model.write_text("omega_n: 1.0\nxi: 0.1\n")
    r = invoke("identify", DATA / "sample_recording", "-o", model, "--plot", "/proc/p.png",
               "--jobs", "1")
    assert r.exit_code == 2 and "/proc/p.png" in _one_error(r)
    assert model.read_text() == "omega_n: 1.0\nxi: 0.1\n" and _leftovers(tmp_path) == []


# ----------------------------------------------------------------------------- inputs
def test_plan_output_equal_to_its_input_is_refused(tmp_path):
    p = tmp_path / "p.yaml"
    shutil.copy(DATA / "sample_path.yaml", p)
    before = p.read_bytes()
    r = invoke("plan", p, "-o", p)
    assert r.exit_code == 2 and "input" in _one_error(r) and p.read_bytes() == before


def test_verify_plot_over_the_trajectory_is_refused(tmp_path):
    t = tmp_path / "t.csv"
    shutil.copy(DATA / "sample_traj.csv", t)
    before = t.read_bytes()
    r = invoke("verify", t, "--plot", t)
    assert r.exit_code == 2 and "--plot" in _one_error(r) and t.read_bytes() == before


def test_identify_output_into_the_recording_is_refused(tmp_path):
    rec = tmp_path / "rec"
    shutil.copytree(DATA / "sample_recording", rec)
    before = (rec / "frames.csv").read_bytes()
    r = invoke("identify", rec, "-o", rec / "frames.csv", "--jobs", "1")
    assert r.exit_code == 2 and "input" in _one_error(r)
    assert (rec / "frames.csv").read_bytes() == before


def test_an_input_reached_through_a_hard_link_or_symlink_is_refused(tmp_path):
    t = tmp_path / "t.csv"
    shutil.copy(DATA / "sample_traj.csv", t)
    os.link(t, tmp_path / "hard.png")
    os.symlink(t, tmp_path / "soft.png")
    before = t.read_bytes()
    for alias in ("hard.png", "soft.png"):
        r = invoke("verify", t, "--plot", tmp_path / alias)
        assert r.exit_code == 2 and "input" in _one_error(r), alias
    assert t.read_bytes() == before


def test_a_model_file_named_by_the_path_file_is_an_input(tmp_path):
    model = tmp_path / "m.yaml"
    shutil.copy(DATA / "sample_model.yaml", model)
    p = tmp_path / "p.yaml"
    p.write_text((DATA / "sample_path.yaml").read_text().replace(
        "liquid: {omega_n: 22.7, xi: 0.008}", "model: m.yaml"))
    before = model.read_bytes()
    r = invoke("plan", p, "-o", model)
    assert r.exit_code == 2 and "input" in _one_error(r) and model.read_bytes() == before


def test_two_outputs_on_one_file_are_refused(tmp_path):
    r = invoke("plan", DATA / "sample_path.yaml", "-o", tmp_path / "x", "--plot", tmp_path / "x")
    assert r.exit_code == 2 and "--output and --plot name the same file" in _one_error(r)
    assert not (tmp_path / "x").exists()


# ----------------------------------------------------------------------------- special files
def test_dev_null_stays_a_device():
    r = invoke("model", *MODEL, "-o", "/dev/null")
    assert r.exit_code == 0 and stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_a_full_device_is_reported():
    r = invoke("model", *MODEL, "-o", "/dev/full")
    assert r.exit_code == 2 and "No space left" in _one_error(r) and "wrote" not in r.stderr


def test_a_fifo_output_is_written_into_the_fifo(tmp_path):
    fifo = tmp_path / "f"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    r = invoke("model", *MODEL, "-o", fifo)
    reader.join(timeout=20)
    assert r.exit_code == 0 and stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert b"omega_n:" in got[0]


def test_a_symlink_output_is_followed(tmp_path):
    target = tmp_path / "real.yaml"
    target.write_text("old\n")
    link = tmp_path / "link.yaml"
    link.symlink_to(target)
    r = invoke("model", *MODEL, "-o", link)
    assert r.exit_code == 0 and link.is_symlink() and "omega_n:" in target.read_text()


def test_a_write_failure_is_an_input_error(tmp_path, monkeypatch):
    def fail(fd, data):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", lambda fd: fail(fd, b""))
    with pytest.raises(InputError, match="No space left"):
        outputs.write_text(tmp_path / "x.txt", "data")
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------- modes
def test_a_new_output_follows_the_umask_and_a_replaced_one_keeps_its_mode(tmp_path):
    old = os.umask(0o027)
    try:
        new = tmp_path / "new.yaml"
        assert invoke("model", *MODEL, "-o", new).exit_code == 0
        assert stat.S_IMODE(os.stat(new).st_mode) == 0o640
        kept = tmp_path / "kept.yaml"
        kept.write_text("x")
        os.chmod(kept, 0o604)
        assert invoke("model", *MODEL, "-o", kept).exit_code == 0
        assert stat.S_IMODE(os.stat(kept).st_mode) == 0o604
    finally:
        os.umask(old)


def test_a_synth_folder_follows_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        r = invoke("synth", tmp_path / "s", "--omega-n", "22", "--xi", "0.01", "--duration",
                   "0.2", "--crop", "200,150,40,40", "--quiet")
        assert r.exit_code == 0, r.stderr
        assert stat.S_IMODE(os.stat(tmp_path / "s").st_mode) == 0o755
    finally:
        os.umask(old)


# ----------------------------------------------------------------------------- Ctrl-C
def _default_sigint() -> None:
    """In the child before exec: a test runner's worker may ignore SIGINT (pytest-xdist), and a
    Python started with SIGINT ignored keeps ignoring it; a terminal's slosh does not."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _session_processes(sid: int) -> list[str]:
    """Live (not zombie) processes of a session."""
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                fields = Path(f"/proc/{d}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[3]) == sid and fields[0] != "Z":
                out.append(d)
    return out


# the late interrupts race the run to its end on a loaded machine: slow (make test-all)
@pytest.mark.parametrize("delay, jobs", [(0.4, 2), pytest.param(1.2, 2, marks=pytest.mark.slow),
                                         pytest.param(1.2, 1, marks=pytest.mark.slow)])
def test_ctrl_c_during_identify_exits_130_with_one_line_and_no_orphans(tmp_path, delay, jobs):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    err_path = tmp_path.parent / f"{tmp_path.name}.err"
    with open(err_path, "wb") as err:      # a file, not a pipe: a pipe's EOF waits for every
        p = subprocess.Popen([sys.executable, "-m", "slosh_cli", "identify",   # descendant
                              DATA / "sample_recording", "--jobs", str(jobs), "-o",
                              tmp_path / "m.yaml"], stdout=subprocess.DEVNULL, stderr=err,
                             env=env, start_new_session=True, cwd=tmp_path,
                             preexec_fn=_default_sigint)
        time.sleep(delay)
        os.killpg(p.pid, signal.SIGINT)     # what a terminal's Ctrl-C does: the whole group
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            alive = [(pid, Path(f"/proc/{pid}/cmdline").read_bytes()[:80])
                     for pid in _session_processes(p.pid)]
            os.killpg(p.pid, signal.SIGKILL)
            pytest.fail(f"no exit 30 s after Ctrl-C; alive: {alive}")
    deadline = time.time() + 5
    while _session_processes(p.pid) and time.time() < deadline:
        time.sleep(0.1)
    left = _session_processes(p.pid)
    for pid in left:
        os.kill(int(pid), signal.SIGKILL)
    text = err_path.read_text()
    if p.returncode == 0:                   # finished before the signal (a fast machine)
        pytest.skip(f"identify finished before Ctrl-C: {text}")
    assert p.returncode == 130 and left == [], (p.returncode, left, text)
    assert "Traceback" not in text and text.strip().splitlines()[-1] == "error: aborted"
    assert [ln for ln in text.splitlines() if ln.startswith("error: ")] == ["error: aborted"]
    assert not (tmp_path / "m.yaml").exists() and list(tmp_path.iterdir()) == []


def _report_mask(conn, parent_end) -> None:
    conn.send(sorted(int(s) for s in signal.pthread_sigmask(signal.SIG_BLOCK, [])))


def test_the_roi_helper_starts_with_the_abort_signals_blocked(monkeypatch):
    """Until the forked helper has set its own dispositions it must not run the parent's
    handler, which writes ``error: aborted`` on the terminal they share: the parent's abort
    sends it SIGTERM, possibly at once (a second ``error: aborted`` line, seen on CI)."""
    from slosh_cli.io import surface_process

    monkeypatch.setattr(surface_process, "_serve", _report_mask)
    helper = surface_process.SurfaceProcess()
    try:
        blocked = helper._conn.recv()
    finally:
        helper.kill()
        helper._proc.join(timeout=5)
    assert {int(signal.SIGINT), int(signal.SIGTERM)} <= set(blocked), blocked
    assert signal.SIGTERM not in signal.pthread_sigmask(signal.SIG_BLOCK, [])   # parent restored
