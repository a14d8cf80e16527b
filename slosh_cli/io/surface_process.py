"""The automatic ROI search in a process of its own, so that importing open3d overlaps decoding.

The ROI search (:func:`slosh_cli.core.identify.roi.find_surface`) uses open3d's RANSAC, and
importing open3d costs ~0.45 s of CPU (without its plotly viewer:
:mod:`slosh_cli.core.identify.open3d_import`), mostly inside one C call (loading the library and
registering its bindings) that holds the GIL throughout: a thread importing it would stall the
threads that decode the frames (they need the GIL between frames). A process forked at the start
imports it on the other core instead while the parent decodes, then finds the surface on the
reference image the parent sends and returns the ROI. It is forked before the parent starts any
thread or imports OpenCV (forking a process whose other threads may hold locks, or that has run
OpenMP code, can leave the child hung: so never after open3d has run in the parent), and it
says nothing on the terminal (its stdout and stderr go to /dev/null unless ``SLOSH_DEBUG``):
library chatter would break ``--json``. Ctrl-C reaches the whole process group; the child
ignores SIGINT and the parent terminates it (:func:`abort_all`); if the parent dies, the child
reads the end of its pipe and exits.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import traceback
import weakref

import numpy as np

from slosh_cli.errors import IdentificationError

_ACTIVE: "weakref.WeakSet[SurfaceProcess]" = weakref.WeakSet()
"""The helper processes open in this process (for abort_all)."""


_FORK_BLOCKED = frozenset({signal.SIGINT, signal.SIGTERM})
"""Blocked across the fork until the child has its own dispositions: the child inherits the
parent's handler (cli/main.py), which writes ``error: aborted`` on the terminal it still shares.
SIGTERM too: the parent's abort_all sends it, possibly before the child has got this far."""


def _quiet_child() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)      # the parent handles Ctrl-C
    signal.signal(signal.SIGTERM, signal.SIG_DFL)     # the parent's handler is inherited
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _FORK_BLOCKED)
    if not os.environ.get("SLOSH_DEBUG"):
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.dup2(null, 2)
        os.close(null)


def single_threaded_ransac() -> None:
    """open3d's RANSAC on one thread, seeded: the same ROI in every run and in either process."""
    from slosh_cli.core.identify.open3d_import import import_open3d

    o3d = import_open3d()
    o3d.utility.set_max_threads(1)
    o3d.utility.random.seed(0)


def _serve(conn, parent_end) -> None:
    parent_end.close()
    _quiet_child()
    try:
        single_threaded_ransac()
        from slosh_cli.core.identify.roi import find_surface

        while True:
            msg = conn.recv()
            if msg is None:
                return
            try:
                conn.send(("ok", find_surface(*msg)))
            except IdentificationError as exc:
                conn.send(("error", str(exc)))
    except EOFError:     # the parent has gone
        return
    except BaseException:   # a bug: the parent raises it
        with contextlib.suppress(OSError, ValueError):
            conn.send(("bug", traceback.format_exc()))


class SurfaceProcess:
    """A forked process that imports open3d at once and finds the liquid surface on request."""

    def __init__(self) -> None:
        ctx = mp.get_context("fork")
        self._conn, child_end = ctx.Pipe()
        # the child must not run the parent's handler before it has set its own
        old = signal.pthread_sigmask(signal.SIG_BLOCK, _FORK_BLOCKED)
        try:
            self._proc = ctx.Process(target=_serve, args=(child_end, self._conn), daemon=True)
            self._proc.start()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
        child_end.close()
        _ACTIVE.add(self)

    def find_surface(self, depth_m: np.ndarray, k):
        """:func:`~slosh_cli.core.identify.roi.find_surface` in the child."""
        try:
            self._conn.send((depth_m, k))
            kind, value = self._conn.recv()
        except (EOFError, OSError) as exc:
            raise RuntimeError("the ROI search process ended unexpectedly") from exc
        if kind == "error":
            raise IdentificationError(value)
        if kind == "bug":
            raise RuntimeError(f"the ROI search failed:\n{value}")
        return value

    def close(self) -> None:
        _ACTIVE.discard(self)
        with contextlib.suppress(OSError, ValueError):
            self._conn.send(None)
        self._conn.close()
        self._proc.join(timeout=5)
        if self._proc.is_alive():
            self.kill()
            self._proc.join(timeout=5)

    def kill(self) -> None:
        """Terminate the child now (no waiting: also from a signal handler)."""
        pid = self._proc.pid
        if pid:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGTERM)

    def __enter__(self) -> "SurfaceProcess":
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None:
            self.close()
        else:
            _ACTIVE.discard(self)
            self.kill()
            self._proc.join(timeout=5)
        return False


def abort_all() -> None:
    """Terminate every helper process of this process (the CLI's Ctrl-C handler, which then
    ends the process: nothing is waited for)."""
    for helper in list(_ACTIVE):
        helper.kill()


__all__ = ["SurfaceProcess", "abort_all", "single_threaded_ransac"]
