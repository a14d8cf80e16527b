"""Decode the depth frames of a recording and fit the surface plane of each, in parallel.

Frames are split into chunks handed to a process pool (``concurrent.futures`` with the
``forkserver`` start method, see :class:`FramePool`). Each worker decodes
its PNGs with OpenCV and fits the planes (:mod:`slosh_cli.core.identify.plane_fit`); only the small per-frame
results travel back. Unreadable/corrupt PNGs are skipped and counted; a PNG that is not 16-bit
or not of the intrinsics' size is an input error.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import threading
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from slosh_cli.core.identify.plane_fit import (
    FrameFit,
    PlaneFitParams,
    RoiRays,
    fit_depth,
)
from slosh_cli.errors import InputError
from slosh_cli.io.recording import read_depth_png

UNREADABLE = "unreadable or corrupt PNG"


@dataclass(frozen=True)
class FrameResults:
    normals: np.ndarray        # (N, 3), NaN where no plane
    rms: np.ndarray            # (N,) m
    n_points: np.ndarray       # (N,)
    reasons: list[str]         # "" where ok

    @property
    def ok(self) -> np.ndarray:
        return np.all(np.isfinite(self.normals), axis=1)

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for r in self.reasons:
            if r:
                key = r.split(" (")[0].split(":")[0]
                out[key] = out.get(key, 0) + 1
        return out


_STATE: dict = {}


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
        if exc_type is None:
            self._ready()
            if self._ex is not None:
                self._ex.shutdown(wait=True)
        else:
            self._abort()
        return False

    def _abort(self) -> None:
        """Stop the pool at once (Ctrl-C, an error): nothing waits for chunks already queued,
        nor for a pool still starting (the starter thread may be waiting for the forkserver's
        imports while holding the executor's lock): the forkserver and the workers are
        terminated (the workers ignore SIGINT, see _worker_init; SIGTERM ends them); a starter
        still blocked is left behind (a daemon thread; the interpreter exits without it)."""
        from multiprocessing import forkserver

        starting = not self._started.is_set()
        server = getattr(getattr(forkserver, "_forkserver", None), "_forkserver_pid", None)
        if starting and server:
            with contextlib.suppress(OSError):
                os.kill(server, signal.SIGTERM)
        procs = list((getattr(self._ex, "_processes", None) or {}).values())
        for proc in procs:
            with contextlib.suppress(Exception):
                proc.terminate()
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


def _fit_one(item, rays, scale, params, shape) -> tuple:
    if isinstance(item, str):
        try:
            img = read_depth_png(item)
        except InputError as exc:
            return ("error", str(exc))
        if img is None:
            return ("skip", UNREADABLE)
        if img.shape != shape:
            return ("error", f"{item}: image is {img.shape[1]}x{img.shape[0]} pixels, the "
                             f"intrinsics say {shape[1]}x{shape[0]}")
    else:
        img = item
    f: FrameFit = fit_depth(img, rays, scale, params)
    if f.ok:
        return ("ok", f.normal, f.rms, f.n_points)
    return ("skip", f.reason, f.rms, f.n_points)


def _fit_chunk(task) -> list[tuple]:
    first, items, rays, scale, params, shape = task
    try:  # RANSAC's random stream depends on the chunk, not on which worker runs it
        import open3d as o3d

        o3d.utility.random.seed(int(first))
    except Exception:  # pragma: no cover
        pass
    return [_fit_one(it, rays, scale, params, shape) for it in items]


def fit_frames(items: Sequence, rays: RoiRays, scale: float, shape: tuple[int, int],
               params: PlaneFitParams = PlaneFitParams(), pool: FramePool | None = None,
               on_progress: Callable[[int], None] | None = None, chunk: int = 24) -> FrameResults:
    """Fit every frame (a PNG path or a uint16 array), in ``pool`` if given. Raises InputError
    on a non-16-bit or wrongly sized image (naming the file)."""
    n = len(items)
    tasks = [(i, items[i:i + chunk], rays, scale, params, shape) for i in range(0, n, chunk)]
    results: list[tuple] = []
    runner = pool.map if pool is not None else (lambda fn, a: map(fn, a))
    for task, res in zip(tasks, runner(_fit_chunk, tasks)):
        results.extend(res)
        if on_progress:
            on_progress(len(task[1]))
    normals = np.full((n, 3), np.nan)
    rms = np.full(n, np.nan)
    npts = np.zeros(n, dtype=int)
    reasons = [""] * n
    for i, r in enumerate(results):
        if r[0] == "error":
            raise InputError(r[1])
        if r[0] == "ok":
            normals[i], rms[i], npts[i] = r[1], r[2], r[3]
        else:
            reasons[i] = r[1]
            if len(r) > 2:
                rms[i], npts[i] = r[2], r[3]
    return FrameResults(normals, rms, npts, reasons)
