"""Standard output that cannot be written is the user's environment, not a bug: one error line,
exit 2 (it was exit 3, 'internal error: OSError'); and --json keeps stdout for its one object,
so an output file that is standard output is refused (cli/main.py GuardedStdout,
io/outputs.py)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SLOSH = [sys.executable, "-m", "slosh_cli"]
MODEL = ["model", "--radius", "0.035", "--fill", "0.08"]


def _run(args, **kw):
    return subprocess.run(SLOSH + [str(a) for a in args], capture_output=kw.pop("capture", True),
                          text=True, timeout=120, cwd=ROOT, **kw)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize("args", [MODEL, MODEL + ["--json"],
                                  ["verify", ROOT / "data" / "sample_traj.csv", "--json"]])
def test_a_full_stdout_is_one_error_line_exit_2(args):
    with open("/dev/full", "w") as full:
        p = subprocess.run(SLOSH + [str(a) for a in args], stdout=full, stderr=subprocess.PIPE,
                           text=True, timeout=120, cwd=ROOT)
    assert p.returncode == 2, p.stderr
    assert p.stderr.splitlines() == ["error: cannot write to standard output: No space left on device"]


def test_a_reader_gone_is_one_error_line_exit_2():
    p = subprocess.Popen(SLOSH + ["verify", str(ROOT / "data" / "sample_traj.csv"), "--json"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    p.stdout.close()
    err = p.stderr.read()
    assert p.wait(120) == 2
    assert err.splitlines() == ["error: standard output closed before the output was written "
                                "(its reader has gone)"]


def test_json_and_an_output_on_stdout_are_refused(tmp_path):
    out = tmp_path / "out.txt"
    with open(out, "w") as fh:
        p = subprocess.run(SLOSH + MODEL + ["--json", "-o", "/dev/stdout"], stdout=fh,
                           stderr=subprocess.PIPE, text=True, timeout=120, cwd=ROOT)
    assert p.returncode == 2 and out.read_text() == ""
    lines = p.stderr.splitlines()
    assert len(lines) == 1 and "is the standard output" in lines[0] and "--output" in lines[0]
    with open(out, "w") as fh:   # without --json it is the user's pipe: written
        p = subprocess.run(SLOSH + MODEL + ["-o", "/dev/stdout"], stdout=fh,
                           stderr=subprocess.PIPE, text=True, timeout=120, cwd=ROOT)
    assert p.returncode == 0 and "omega_n:" in out.read_text()


def test_no_matplotlib_chatter_without_a_writable_home(tmp_path):
    """A HOME where matplotlib cannot make its config folder: it logged two lines on stderr."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("MPLCONFIGDIR", "XDG_CONFIG_HOME", "XDG_CACHE_HOME")}
    env["HOME"] = "/dev/null/no-home"
    p = _run(["verify", ROOT / "data" / "sample_traj.csv", "--plot", tmp_path / "a.png", "--json"],
             env=env)
    assert p.returncode == 0 and p.stderr == "" and (tmp_path / "a.png").stat().st_size > 1000


def test_a_plot_is_written_in_the_format_its_name_says(tmp_path):
    """--plot a.pdf and a.svg wrote PNG bytes; now the format the extension names where
    matplotlib writes it, else PNG (a temporary name, a name without an extension)."""
    from conftest import invoke

    traj = ROOT / "data" / "sample_traj.csv"
    for name, magic in (("a.png", b"\x89PNG"), ("a.pdf", b"%PDF"), ("a.SVG", b"<?xml"),
                        ("a.jpg", b"\xff\xd8"), ("plot.png.tmp", b"\x89PNG"), ("plot", b"\x89PNG")):
        r = invoke("verify", traj, "--plot", tmp_path / name)
        assert r.exit_code == 0, r.output
        assert (tmp_path / name).read_bytes().startswith(magic), name
