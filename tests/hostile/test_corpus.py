"""The hostile-input corpus (scripts/hostile_corpus.py) through the real CLI.

Every case runs ``python -m slosh_cli ...`` in a subprocess of its own session, so exit codes,
stdout/stderr and signals are real, and asserts what the README promises:

* the exit code is one the case allows (0, 1, 2, 130; never 3, never a signal);
* no traceback (but with ``--debug``); on exit 2 exactly one line starts with ``error:``, the
  last one;
* every file that existed before is byte-identical afterwards (inputs and existing outputs),
  except those the case may write when it succeeds; nothing else appears;
* no temporary file is left (``.NAME.*.tmp``), no process of the session outlives the run;
* the run ends within the case's time bound and its peak memory stays under MAX_RSS_MIB.

The quick cases run by default; all of them with ``-m slow`` (``make test-all``):
``pytest tests/hostile -m "slow or not slow"``.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("hostile_corpus", ROOT / "scripts" / "hostile_corpus.py")
corpus = importlib.util.module_from_spec(_spec)
sys.modules["hostile_corpus"] = corpus       # dataclasses look their module up there
_spec.loader.exec_module(corpus)

MAX_RSS_MIB = 1536
"""Peak resident memory of one run (the CLI process); a normal identify needs a fraction."""


def _snapshot(folder: Path) -> dict[str, str]:
    """Relative path -> digest (regular files), kind (links, FIFOs, folders)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(folder):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            rel = str(p.relative_to(folder))
            if p.is_symlink():
                out[rel] = "link:" + os.readlink(p)
            elif p.is_fifo():
                out[rel] = "fifo"
            elif p.is_dir():
                out[rel] = "dir"
            else:
                out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def _default_sigint() -> None:
    """In the child: SIGINT as a terminal gives it (a pytest-xdist worker ignores it, and a
    Python started with SIGINT ignored never raises KeyboardInterrupt)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _session_alive(sid: int) -> list[int]:
    pids = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            fields = Path(f"/proc/{d}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            pids.append(int(d))
    return pids


def _signal_group(pid: int, sig: int) -> None:
    """Signal the run's process group, if it is still there (a run that ended first has none)."""
    try:
        os.killpg(pid, sig)
    except ProcessLookupError:
        pass


def _run(argv: list[str], cwd: Path, case) -> tuple[int, str, str, float, float]:
    """(exit code or -signal, stdout, stderr, seconds, peak RSS MiB) of one real CLI run."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("SLOSH_DEBUG", None)
    out_path, err_path = cwd.parent / f"{cwd.name}.out", cwd.parent / f"{cwd.name}.err"
    t0 = time.monotonic()
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        proc = subprocess.Popen([sys.executable, "-m", "slosh_cli", *argv], stdout=out,
                                stderr=err, stdin=subprocess.DEVNULL, cwd=cwd, env=env,
                                start_new_session=True, preexec_fn=_default_sigint)
        timers = [threading.Timer(case.max_s, _signal_group, (proc.pid, signal.SIGKILL))]
        if case.interrupt_after is not None:
            timers.append(threading.Timer(case.interrupt_after, _signal_group,
                                          (proc.pid, signal.SIGINT)))
        for timer in timers:
            timer.start()
        _, status, usage = os.wait4(proc.pid, 0)
        for timer in timers:
            timer.cancel()
        proc.returncode = os.waitstatus_to_exitcode(status)
    seconds = time.monotonic() - t0
    deadline = time.monotonic() + 5.0
    while _session_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = _session_alive(proc.pid)
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, f"processes outlived the run: {left}"
    return (proc.returncode, out_path.read_text(errors="replace"),
            err_path.read_text(errors="replace"), seconds, usage.ru_maxrss / 1024)


def _params():
    for case in corpus.cases():
        marks = [] if case.quick else [pytest.mark.slow]
        if case.known:
            marks.append(pytest.mark.xfail(reason=case.known, strict=False))
        yield pytest.param(case, id=case.name, marks=marks)


@pytest.mark.parametrize("case", list(_params()))
def test_hostile_case(case, tmp_path):
    folder = tmp_path / "case"
    argv = corpus.materialise(case, folder)
    before = _snapshot(folder)
    code, out, err, seconds, rss = _run(argv, folder, case)
    report = f"exit {code} in {seconds:.1f} s, {rss:.0f} MiB\nstdout: {out[-1500:]}\nstderr: {err[-3000:]}"

    assert code in case.allowed, report
    if "--debug" not in case.args:          # --debug shows the traceback before the line
        assert "Traceback" not in err and "Traceback" not in out, report
    lines = [ln for ln in err.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("error: ")]
    if code == corpus.BAD:
        assert len(errors) == 1 and lines[-1] == errors[0], report
        assert "internal error" not in errors[0], report
    elif code in (corpus.OK, corpus.LIMIT):
        assert errors == [], report
    after = _snapshot(folder)
    temps = [p for p in after if Path(p).name.endswith(".tmp") and Path(p).name.startswith(".")]
    assert temps == [], report
    may_change = set(case.written) if code in (corpus.OK, corpus.LIMIT) else set()
    for rel, digest in before.items():
        if rel not in may_change and not any(rel.startswith(w + "/") for w in may_change):
            assert after.get(rel) == digest, f"{rel} changed or vanished\n{report}"
    for rel in after.keys() - before.keys():
        assert rel in may_change or any(rel.startswith(w + "/") for w in may_change), \
            f"{rel} appeared\n{report}"
    assert seconds < case.max_s, report
    assert rss < MAX_RSS_MIB, report


def test_the_corpus_is_large_and_covers_every_command():
    names = [c.name for c in corpus.cases()]
    for cmd in ("verify", "plan", "bound", "model", "synth", "identify"):
        assert sum(n.startswith(cmd + "_") for n in names) >= 5, cmd
    assert len(names) >= 100
