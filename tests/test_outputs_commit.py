"""The outputs of a run appear all together or not at all (slosh_cli/io/outputs.py): a rename
that fails puts back every output already renamed, byte-identical; a FIFO nobody reads is an
error, not a wait for ever."""

import os
import threading

import pytest

from slosh_cli.errors import InputError
from slosh_cli.io.outputs import OutputSet


def _staged(tmp_path, names):
    outs = OutputSet()
    for name in names:
        outs.claim(tmp_path / name, f"--{name}")
        outs.stage(tmp_path / name, f"new {name}\n".encode(), f"--{name}")
    return outs


def test_a_failed_rename_puts_back_the_outputs_already_renamed(tmp_path):
    (tmp_path / "a.csv").write_text("old a\n")
    os.chmod(tmp_path / "a.csv", 0o640)
    before = os.stat(tmp_path / "a.csv")
    outs = _staged(tmp_path, ["a.csv", "b.mod", "c.yaml"])
    (tmp_path / "c.yaml").mkdir()                  # becomes a folder while the run goes on
    (tmp_path / "c.yaml" / "x").write_text("x")
    with pytest.raises(InputError, match="no file output was changed") as exc:
        outs.commit()
    assert exc.value.field == "--c.yaml"
    after = os.stat(tmp_path / "a.csv")
    assert (tmp_path / "a.csv").read_text() == "old a\n" and after.st_ino == before.st_ino
    assert after.st_mode == before.st_mode
    assert not (tmp_path / "b.mod").exists()       # new: removed again
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "c.yaml"]   # no leftovers


def test_a_commit_replaces_every_output_and_leaves_nothing_beside_them(tmp_path):
    (tmp_path / "a.csv").write_text("old a\n")
    outs = _staged(tmp_path, ["a.csv", "b.mod"])
    outs.commit()
    assert (tmp_path / "a.csv").read_text() == "new a.csv\n"
    assert (tmp_path / "b.mod").read_text() == "new b.mod\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.mod"]


def _staged_fifo(path):
    os.mkfifo(path)
    outs = OutputSet()
    outs.claim(path, "--output")
    outs.stage(path, b"data\n", "--output")
    return outs


def test_a_fifo_nobody_reads_is_an_error_not_a_hang(tmp_path, monkeypatch):
    monkeypatch.setattr("slosh_cli.io.outputs.FIFO_WAIT_S", 0.3)
    outs = _staged_fifo(tmp_path / "out.fifo")
    done = []
    worker = threading.Thread(target=lambda: done.append(_commit_error(outs)), daemon=True)
    worker.start()
    worker.join(10)
    assert done and "no program reads from this FIFO" in done[0]


def _commit_error(outs) -> str:
    try:
        outs.commit()
    except InputError as exc:
        return str(exc)
    return ""


def test_a_fifo_whose_reader_comes_late_is_written(tmp_path):
    fifo = tmp_path / "late.fifo"
    outs = _staged_fifo(fifo)
    got = []

    def reader():
        import time

        time.sleep(0.5)
        with open(fifo, "rb") as fh:
            got.append(fh.read())

    worker = threading.Thread(target=reader, daemon=True)
    worker.start()
    outs.commit()
    worker.join(10)
    assert got == [b"data\n"]


def test_a_sticky_folder_gets_no_link_to_another_users_file(tmp_path, monkeypatch):
    """In a sticky folder (/tmp) a hard link to another user's file could not be removed again:
    such a file is not kept (it goes last), and nothing is left beside it."""
    from slosh_cli.io import outputs as mod

    target = tmp_path / "theirs.csv"
    target.write_text("theirs\n")
    st = os.stat(target)
    real_stat = os.stat

    class Fake:   # the folder sticky, the file another user's
        def __init__(self, s, uid, mode):
            self._s, self.st_uid, self.st_mode = s, uid, mode

        def __getattr__(self, name):
            return getattr(self._s, name)

    def fake_stat(path, *a, **k):
        s = real_stat(path, *a, **k)
        if os.fspath(path) == str(target):
            return Fake(s, st.st_uid + 4242, s.st_mode)
        if os.fspath(path) == str(tmp_path):
            return Fake(s, s.st_uid + 4242, s.st_mode | 0o1000)
        return s

    t = mod._Target(str(target), "--output", str(target), False)
    monkeypatch.setattr(mod.os, "stat", fake_stat)
    assert mod._keep(t) is mod._UNKEPT
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["theirs.csv"]


def test_a_ctrl_c_during_the_renames_puts_every_target_back(tmp_path, monkeypatch):
    """A Ctrl-C that arrives while the renames run is deferred to their end (cli/main.py); the
    run then ends with exit 130, and every target is as it was (it was: all replaced)."""
    from slosh_cli.io import outputs as mod

    (tmp_path / "a.csv").write_text("old a\n")
    outs = _staged(tmp_path, ["a.csv", "b.mod"])
    monkeypatch.setitem(mod._INTERRUPT, "pending", True)
    with pytest.raises(KeyboardInterrupt):
        outs.commit()
    assert (tmp_path / "a.csv").read_text() == "old a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv"]
    assert mod._INTERRUPT["pending"] is False
