"""Reading an input file: what every reader of the tool needs, in one place.

* the path names a readable file, not a folder;
* the file is at most ``max_bytes`` long (every format here is small; the bound keeps a wrong
  file, or ``/dev/zero``, from taking the machine's memory);
* the text is UTF-8, a leading byte-order mark ignored (Windows editors write one), no NUL bytes
  (a binary file is named as such, not parsed);
* the file is noted as an input of the run (:func:`slosh_cli.io.outputs.note_input`), so that no
  output of the same run may replace it.

Files that a file *lists* (the frames of a recording) must be regular files
(:func:`require_regular`): opening a FIFO blocks until someone writes to it, so a FIFO among
them would hang the reader; a file named on the command line may be a pipe (``<(cat f)``), and
``-`` is the standard input, as for ``cat`` (``slosh plan ... -o /dev/stdout | ... | slosh verify -``).
"""

from __future__ import annotations

import os
import stat
import sys
from pathlib import Path

from slosh_cli.errors import InputError
from slosh_cli.io.outputs import note_input

STDIN = "-"
"""The name of the standard input among input files."""

MAX_TEXT_BYTES = 256 * 1024 * 1024
"""Largest text input read (a trajectory CSV of an hour at 250 Hz is about 150 MB)."""


def read_text(path: str | os.PathLike, what: str, max_bytes: int = MAX_TEXT_BYTES) -> str:
    """The text of an input file, with InputError naming the file for every failure.

    Args:
        path: the file.
        what: what it is, for messages ("path file", "trajectory CSV", ...).
        max_bytes: the largest size accepted.
    """
    path = str(path)
    if path == STDIN:
        return decode_text(_read_stdin(what, max_bytes), path, what)
    if Path(path).is_dir():
        raise InputError(f"is a folder, expected a {what}", path=path)
    try:
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except FileNotFoundError as exc:
        raise InputError(f"{what} not found", path=path) from exc
    except OSError as exc:
        raise InputError(f"cannot read the {what}: {exc.strerror or exc}", path=path) from exc
    if len(data) > max_bytes:
        raise InputError(f"{what} is larger than {max_bytes // (1024 * 1024)} MiB; a {what} is "
                         "far smaller (wrong file?)", path=path)
    note_input(path)
    return decode_text(data, path, what)


def _read_stdin(what: str, max_bytes: int) -> bytes:
    if sys.stdin is None or sys.stdin.isatty():
        raise InputError(f"'-' reads the {what} from the standard input, which is a terminal "
                         "here; pipe the file in or give its name", path=STDIN)
    data = sys.stdin.buffer.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise InputError(f"{what} on the standard input is larger than "
                         f"{max_bytes // (1024 * 1024)} MiB (wrong input?)", path=STDIN)
    return data


def decode_text(data: bytes, path: str, what: str) -> str:
    """UTF-8 text without a byte-order mark; InputError naming the line of a bad byte."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputError(f"not a text file: byte 0x{data[exc.start]:02x} is not UTF-8 (a "
                         f"{what} is UTF-8 text)", path=path, line=line) from None
    nul = text.find("\0")
    if nul >= 0:
        raise InputError(f"not a text file: a NUL byte (a {what} is UTF-8 text)", path=path,
                         line=text.count("\n", 0, nul) + 1)
    return text


def require_regular(path: str, what: str, listing: str | None = None, line: int | None = None,
                    missing_ok: bool = False) -> os.stat_result | None:
    """InputError unless ``path`` is a regular file (named at ``listing:line`` if given); its
    stat, or None if it is missing and ``missing_ok``."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        if missing_ok:
            return None
        raise InputError(f"{what} '{path}' not found", path=listing, line=line) from None
    except OSError as exc:
        raise InputError(f"cannot read {what} '{path}': {exc.strerror}", path=listing,
                         line=line) from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file (FIFO, device?)"
        raise InputError(f"{what} '{path}' is {kind}; expected a file", path=listing, line=line)
    note_input(path, st)
    return st
