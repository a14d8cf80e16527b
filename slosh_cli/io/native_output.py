"""Output that compiled libraries write to the process's stderr (file descriptor 2) themselves.

urdfdom, for one, prints ``Error: ... at line 243 in model.cpp`` before pinocchio raises; that
text bypasses Python's ``sys.stderr`` and would break the tool's one-line errors. Around such a
call fd 2 is pointed at a temporary file; what the library wrote is returned, for the caller to
put into its own message (or drop).
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from typing import Iterator


class Captured:
    """What was written to fd 2 inside :func:`captured_stderr` (``text``, after the block)."""

    def __init__(self) -> None:
        self.text = ""

    def first_line(self) -> str:
        """The first line of the library's message, without its ``Error:`` prefix."""
        for line in self.text.splitlines():
            line = line.strip()
            if line and not line.startswith("at line "):
                return line.removeprefix("Error:").strip()
        return ""


@contextlib.contextmanager
def captured_stderr() -> Iterator[Captured]:
    """Capture fd 2 for the duration of the block (not thread-safe: fd 2 is the process's)."""
    out = Captured()
    with contextlib.suppress(AttributeError, ValueError, OSError):
        sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.text = tmp.read(64 * 1024).decode("utf-8", errors="replace")
