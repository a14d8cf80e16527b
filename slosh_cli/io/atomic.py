"""Writing an output file: the calls every writer uses.

The bytes are staged in the command's run and replace the target only when the whole command has
succeeded (:mod:`slosh_cli.io.outputs`: temporary file beside the target, rename at the end;
devices and FIFOs written directly); outside a command, at once, in the same way. A failed or
interrupted run never leaves a partial file and never clobbers a good one.
"""

from __future__ import annotations

import contextlib
import io
import os
from typing import IO, Iterator

from slosh_cli.io import outputs


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w", encoding: str = "utf-8",
                 newline: str | None = "\n") -> Iterator[IO]:
    """A file-like buffer; what was written to it is staged for ``path`` when the block ends
    without an error.

    Raises:
        InputError: the target cannot be used or the write fails (see io/outputs.py).
    """
    outputs.claim(path)                   # check the target before the caller does the work
    buf: IO = io.BytesIO() if "b" in mode else io.StringIO(newline=newline)
    yield buf
    data = buf.getvalue()
    outputs.write_bytes(path, data if isinstance(data, bytes) else data.encode(encoding))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    outputs.write_bytes(path, data)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    outputs.write_text(path, text)


def atomic_write_all(files: list[tuple]) -> None:
    """Write each ``(path, content)`` whose path and content are given (str: text, bytes: as
    is), in order: a command's outputs, staged until ``outputs.commit()``. A list, not a dict:
    two outputs given the same path must reach the output set, which refuses them."""
    for path, content in files:
        if path is None or content is None:
            continue
        if isinstance(content, bytes):
            atomic_write_bytes(path, content)
        else:
            atomic_write_text(path, content)
