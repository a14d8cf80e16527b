"""Decode the depth frames of a recording and fit the surface plane of each, in parallel.

Frames are split into chunks handed to a process pool (``concurrent.futures`` with the
``forkserver`` start method, see :class:`FramePool`): each worker gets its piece of the frame
source (:meth:`~slosh_cli.io.frame_source.FrameSource.part`), reads its frames and fits the
planes (:mod:`slosh_cli.core.identify.plane_fit`); only the small per-frame results travel back.
Frames that cannot be decoded are skipped and counted; a frame that is not a 16-bit depth image
of the intrinsics' size is an input error. :func:`pipeline_frames` hands all this to the
identification pipeline as its :class:`~slosh_cli.core.identify.pipeline.Frames`.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import sys
import threading
import weakref
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from typing import Callable

import numpy as np

from slosh_cli.core.identify.pipeline import Frames
from slosh_cli.core.identify.plane_fit import FrameResults, FrameTask, RoiRays, measure_frame
from slosh_cli.core.identify.roi import find_surface
from slosh_cli.errors import InputError
from slosh_cli.io.frame_source import FrameSource

_ACTIVE: "weakref.WeakSet[FramePool]" = weakref.WeakSet()
"""The pools open in this process (for abort_all)."""


def _worker_init() -> None:
    # Ctrl-C reaches the whole process group; only the parent handles it (it shuts the pool down
    # cleanly), so a worker must not die with a KeyboardInterrupt traceback of its own
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _single_threaded()


def _single_threaded() -> None:
    try:
        import cv2

        cv2.setNumThreads(1)
        import open3d as o3d

        o3d.utility.set_max_threads(1)
        o3d.utility.random.seed(0)
    except Exception:  # pragma: no cover - optional tuning only
        pass


def _noop(x):
    return x


def _children_of(pid: int, command: str | None = None) -> list[int]:
    """The live child processes of ``pid`` (Linux /proc; none known elsewhere), those whose
    command line contains ``command`` if given."""
    out = []
    with contextlib.suppress(OSError):
        for entry in os.listdir("/proc"):
            if not entry.isdigit():
                continue
            try:
                with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) != pid or fields[0] == "Z":
                continue
            if command is not None:
                try:
                    with open(f"/proc/{entry}/cmdline", "rb") as fh:
                        if command.encode() not in fh.read():
                            continue
                except OSError:
                    continue
            out.append(int(entry))
    return out


def abort_all() -> None:
    """Terminate the processes of every pool of this process (the CLI's Ctrl-C handler, which
    then ends the process: nothing is waited for)."""
    for pool in list(_ACTIVE):
        pool._abort(kill_only=True)


class FramePool:
    """A process pool whose workers come from a clean process: the ``forkserver`` start method
    (a fresh server that imports open3d and OpenCV once, then forks the workers), so no worker
    inherits the parent's OpenMP/OpenCV thread state (forking after OpenMP has run can hang).
    Started early, in a thread, so the server's imports overlap the parent's own work."""

    def __init__(self, jobs: int | None = None) -> None:
        self.jobs = max(1, jobs or os.cpu_count() or 1)
        self._ex: ProcessPoolExecutor | None = None
        self._starter: threading.Thread | None = None
        self._started = threading.Event()       # the starter thread has finished
        self._start_error: BaseException | None = None

    def __enter__(self) -> "FramePool":
        _ACTIVE.add(self)
        if self.jobs > 1:
            self._starter = threading.Thread(target=self._start, daemon=True)
            self._starter.start()
        else:   # in-process (keeping its Ctrl-C): single-threaded RANSAC too, so results match
            self._started.set()   # the workers' exactly
            _single_threaded()
        return self

    def _start(self) -> None:
        try:
            self._start_pool()
        except BaseException as exc:   # raised in the main thread by _ready, not printed here
            self._start_error = exc
        finally:
            self._started.set()

    def _start_pool(self) -> None:
        # SIGINT blocked in this (starter) thread: the forkserver it spawns inherits the mask
        # through exec and passes it to every worker, so neither the server while it imports
        # open3d nor a worker before its initializer dies of a Ctrl-C meant for the parent.
        # The resource tracker is started first: starting it unblocks SIGINT in the calling
        # thread again (multiprocessing/resource_tracker.py, ensure_running).
        from multiprocessing import resource_tracker

        resource_tracker.ensure_running()
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        methods = mp.get_all_start_methods()
        if "forkserver" in methods:
            ctx = mp.get_context("forkserver")
            ctx.set_forkserver_preload(["slosh_cli.io.pool_child", "slosh_cli.io.frame_fit",
                                        "cv2", "open3d"])
        else:  # pragma: no cover - Windows/macOS without forkserver
            ctx = mp.get_context("spawn")
        self._ex = ProcessPoolExecutor(self.jobs, mp_context=ctx, initializer=_worker_init)
        for _ in range(self.jobs):   # start the workers now
            self._ex.submit(_noop, 0)

    def _ready(self) -> None:
        # an Event, not Thread.join: a join interrupted by Ctrl-C marks the thread as stopped
        # although it still runs (threading.py, _wait_for_tstate_lock), and _abort must know
        self._started.wait()
        if self._start_error is not None:
            err, self._start_error = self._start_error, None
            raise err

    def __exit__(self, exc_type, exc, tb) -> bool:
        _ACTIVE.discard(self)
        if exc_type is None:
            self._ready()
            if self._ex is not None:
                self._ex.shutdown(wait=True)
        else:
            self._abort()
        return False

    def _abort(self, kill_only: bool = False) -> None:
        """Stop the pool at once (Ctrl-C, an error): nothing waits for chunks already queued,
        nor for a pool still starting (the starter thread may be waiting for the forkserver's
        imports while holding the executor's lock). Every process the forkserver has forked is
        terminated, registered with the executor or not yet (a worker blocks for ever on its
        call queue once the parent is gone: the other workers hold that pipe open too), then
        the forkserver itself; the workers ignore SIGINT (see _worker_init), SIGTERM ends them.
        A starter still blocked is left behind (a daemon thread; the interpreter exits without
        it). ``kill_only`` (from a signal handler, which may have interrupted this thread
        inside the executor's lock): terminate the processes, wait for nothing, take no lock."""
        forkserver = sys.modules.get("multiprocessing.forkserver")   # no import in a handler
        starting = not self._started.is_set()
        server = getattr(getattr(forkserver, "_forkserver", None), "_forkserver_pid", None)
        servers = {server} if server else set()
        servers |= set(_children_of(os.getpid(), "multiprocessing.forkserver"))  # pid not yet kept
        procs = list((getattr(self._ex, "_processes", None) or {}).values())
        doomed = {pid for s in servers for pid in _children_of(s)} | {p.pid for p in procs if p.pid}
        for pid in doomed | servers:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGTERM)
        if kill_only:
            return
        if starting and not self._started.wait(timeout=1.0):
            return
        self._start_error = None
        if self._ex is not None:
            self._ex.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.join(timeout=10)

    def call(self, fn, *args):
        """Run ``fn(*args)`` in a worker (keeps heavy imports out of the parent)."""
        self._ready()
        if self._ex is None:
            return fn(*args)
        return self._ex.submit(fn, *args).result()

    def map(self, fn, args: list):
        self._ready()
        if self._ex is None:
            return map(fn, args)
        return self._ex.map(fn, args)


def _fit_one(source: FrameSource, i: int, task: FrameTask) -> tuple:
    try:
        img = source.read(i)
    except InputError as exc:
        return ("error", str(exc))
    if img is None:
        return ("unreadable", source.unreadable_reason)
    f, ring = measure_frame(img, source.depth_scale, task)
    return ("ok" if f.ok else "skip", f, ring)


def _fit_chunk(job) -> list[tuple]:
    first, part, task = job
    try:  # RANSAC's random stream depends on the chunk, not on which worker runs it
        import open3d as o3d

        o3d.utility.random.seed(int(first))
    except Exception:  # pragma: no cover
        pass
    return [_fit_one(part, i, task) for i in range(len(part))]


def fit_frames(source: FrameSource, task: FrameTask, pool: FramePool | None = None,
               on_progress: Callable[[int], None] | None = None, chunk: int = 24
               ) -> FrameResults:
    """Measure every frame of ``source`` (:func:`~slosh_cli.core.identify.plane_fit.measure_frame`),
    in ``pool`` if given. Raises InputError on a frame that is not a depth image of the
    intrinsics' size (naming the file)."""
    n = len(source)
    window, local = _windowed(task, source.intrinsics.height, source.intrinsics.width)
    jobs = [(i, source.part(i, min(i + chunk, n), window), local) for i in range(0, n, chunk)]
    results: list[tuple] = []
    runner = pool.map if pool is not None else (lambda fn, a: map(fn, a))
    for job, res in zip(jobs, runner(_fit_chunk, jobs)):
        results.extend(res)
        if on_progress:
            on_progress(len(job[1]))
    normals = np.full((n, 3), np.nan)
    centroids = np.full((n, 3), np.nan)
    rms = np.full(n, np.nan)
    npts = np.zeros(n, dtype=int)
    ninl = np.zeros(n, dtype=int)
    ring = None if task.ring is None else np.zeros((n, task.ring.size), dtype=np.uint16)
    reasons = [""] * n
    unreadable = np.zeros(n, dtype=bool)
    for i, r in enumerate(results):
        if r[0] == "error":
            raise InputError(r[1])
        if r[0] == "unreadable":
            reasons[i] = r[1]
            unreadable[i] = True
            continue
        f, ring_i = r[1], r[2]
        rms[i], npts[i], ninl[i] = f.rms, f.n_points, f.n_inliers
        if ring is not None:
            ring[i] = ring_i
        if f.ok:
            normals[i], centroids[i] = f.normal, f.centroid
        else:
            reasons[i] = f.reason
    return FrameResults(normals, rms, npts, reasons, unreadable, centroids, ninl, ring)


def _windowed(task: FrameTask, height: int, width: int) -> tuple[tuple, FrameTask]:
    """The smallest window (at least 8x8 pixels) that holds the task's pixels, and the task in
    the window's coordinates."""
    sets = [task.rays] + ([task.ring] if task.ring is not None and task.ring.size else [])
    rows = np.concatenate([r.rows for r in sets])
    cols = np.concatenate([r.cols for r in sets])
    if rows.size == 0:
        return (0, height, 0, width), task

    def span(lo: int, hi: int, size: int) -> tuple[int, int]:
        grow = max(0, 8 - (hi - lo))
        lo = max(0, lo - grow)
        return lo, min(size, max(hi, lo + 8))

    y0, y1 = span(int(rows.min()), int(rows.max()) + 1, height)
    x0, x1 = span(int(cols.min()), int(cols.max()) + 1, width)

    def shift(r: RoiRays | None) -> RoiRays | None:
        return None if r is None else RoiRays(r.rows - y0, r.cols - x0, r.xr, r.yr)

    return (y0, y1, x0, x1), FrameTask(shift(task.rays), shift(task.ring), task.params)


def read_reference(source: FrameSource, indices: list[int]) -> list[np.ndarray]:
    """The readable frames among ``indices``; InputError if none is."""
    images = [img for img in (source.read(i) for i in indices) if img is not None]
    if not images:
        raise InputError("none of the reference frames near the end of the record could be read "
                         "(corrupt PNGs?)", path=source.path)
    return images


def pipeline_frames(source: FrameSource, pool: FramePool | None = None) -> Frames:
    """The identification pipeline's view of ``source``: reference frames read here, the planes
    and the automatic ROI computed in ``pool``'s workers."""
    find = find_surface if pool is None else partial(pool.call, find_surface)
    return Frames(source.t, source.intrinsics, source.depth_scale,
                  reference=partial(read_reference, source),
                  fit_planes=lambda task, progress: fit_frames(source, task, pool=pool,
                                                               on_progress=progress),
                  find_surface=find)
