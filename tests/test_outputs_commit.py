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
    with pytest.raises(InputError, match="no output was changed") as exc:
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


def test_a_fifo_nobody_reads_is_an_error_not_a_hang(tmp_path):
    fifo = tmp_path / "out.fifo"
    os.mkfifo(fifo)
    outs = OutputSet()
    outs.claim(fifo, "--output")
    outs.stage(fifo, b"data\n", "--output")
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
