"""What every command shares: exit codes, JSON output, progress bars, error conventions.

Exit codes: 0 success; 1 a verification failed (a limit is exceeded); 2 bad input or usage;
3 an internal error (a bug: please report it with the output of ``--debug``); 130 interrupted.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any

import click

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_INPUT = 2
EXIT_INTERNAL = 3
EXIT_ABORTED = 130
"""Interrupted (Ctrl-C, SIGTERM): 128 + SIGINT, as a shell reports it."""


def _jsonable(obj: Any) -> Any:
    import numpy as np  # local: keep `slosh --help` free of heavy imports

    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        # 15 significant digits (C's DBL_DIG): what a computation carries, without the last
        # bits' noise (6.000000000000001 for degrees(radians(6)), 2.2800000000000002 for 570 dt)
        # (not for magnitudes of 1e6 and more: a Unix time, 1.7e9 s, would lose its microseconds)
        if not math.isfinite(f):
            return None
        return f if abs(f) >= 1e6 else float(f"{f:.15g}")
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def emit_json(obj: Any) -> None:
    """Print one JSON object on stdout (non-finite numbers become null)."""
    click.echo(json.dumps(_jsonable(obj), indent=2, allow_nan=False))


def one_line_message(message: str, limit: int = 2000) -> str:
    """A message for stderr (``error:``, ``warning:``, status) on one line, cut to ``limit``
    characters: a file name or a value quoted in it may hold a newline, and a huge value must
    not flood the terminal."""
    text = " ".join(str(message).split())
    return text if len(text) <= limit else text[:limit - 20] + " ... (cut)"


def warn(message: str) -> None:
    """One line ``warning: ...`` on stderr."""
    click.echo(f"warning: {one_line_message(message)}", err=True)


def info(message: str, quiet: bool = False) -> None:
    """A progress/status line on stderr (never on stdout, which may carry JSON), on one line."""
    if not quiet:
        click.echo(one_line_message(message), err=True)


def is_terminal() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def progress(iterable, length: int | None = None, label: str = "", quiet: bool = False):
    """A progress bar on stderr when it is a terminal; the plain iterable otherwise."""
    if quiet or not is_terminal():
        return _NullBar(iterable)
    return click.progressbar(iterable, length=length, label=label, file=sys.stderr)


class StatusLine:
    """One progress line on stderr, rewritten in place while a long step runs (a terminal only:
    nothing when stderr is redirected or with ``--quiet``, never on stdout). Call it with the
    current state; :meth:`clear` erases it before the results are printed."""

    def __init__(self, label: str, quiet: bool = False) -> None:
        self.label = label
        self.enabled = not quiet and is_terminal()
        self._shown = False

    def __call__(self, message: str) -> None:
        if self.enabled:
            click.echo(f"\r\x1b[K{self.label}{message}", err=True, nl=False)
            self._shown = True

    def clear(self) -> None:
        if self._shown:
            click.echo("\r\x1b[K", err=True, nl=False)
            self._shown = False


class _NullBar:
    def __init__(self, iterable):
        self._it = iterable

    def __enter__(self):
        return self._it

    def __exit__(self, *exc):
        return False

    def update(self, n: int) -> None:  # same interface as click's bar
        pass


def fmt(value: float | None, spec: str = ".3f", none: str = "-") -> str:
    """Format a number for a human table."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return none
    return format(value, spec)
