"""Decode the depth frames of a recording in threads and hand them to the identification pipeline.

Decoding is the per-frame cost (a 512x424 16-bit PNG of noisy depth is ~120 kB of deflate,
~2.8 ms to decode); the plane of a frame's few thousand ROI points is microseconds when all
frames are fitted at once (:mod:`slosh_cli.core.identify.plane_batch`). OpenCV and zlib decode
without the GIL, so a pool of threads decodes in parallel without the start-up of worker
processes (each would import numpy, OpenCV and open3d again). Until the ROI is known the frames
are kept whole (the reference frames first, then the others from the start, up to
``PREFETCH_BYTES``); then only the window around the ROI and its ring is decoded (for a PNG,
the rows down to its last only: :mod:`slosh_cli.io.png_rows`) and only their pixels are kept.
Frames that cannot be decoded are skipped and counted; a frame that is not a 16-bit depth image
of the intrinsics' size is an input error (the first such frame in the record is reported).
:func:`pipeline_frames` hands all this to the pipeline as its
:class:`~slosh_cli.core.identify.pipeline.Frames`, with the ROI search in the helper process if
one is given (:mod:`slosh_cli.io.surface_process`).
"""

from __future__ import annotations

import os
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Callable

import numpy as np

from slosh_cli.core.identify.pipeline import Frames
from slosh_cli.core.identify.plane_fit import FrameResults, FrameTask, measure_frames
from slosh_cli.errors import InputError
from slosh_cli.io.frame_source import FrameSource

PREFETCH_BYTES = 384 * 2**20    # whole frames decoded ahead while the ROI is being found


def default_threads() -> int:
    return max(1, os.cpu_count() or 1)


class FrameReader:
    """Decodes a source's frames in ``threads`` threads (1: in the calling thread)."""

    def __init__(self, source: FrameSource, threads: int | None = None) -> None:
        self.source = source
        self.threads = max(1, threads or default_threads())
        self._ex = ThreadPoolExecutor(self.threads) if self.threads > 1 else None
        # whole frames ahead of the ROI on one thread: the ROI search's process (importing
        # open3d meanwhile) keeps a core of its own, and the ROI comes no later
        self._ahead = ThreadPoolExecutor(1) if self.threads > 1 else None
        self._whole: dict[int, Future] = {}

    def __enter__(self) -> "FrameReader":
        return self

    def __exit__(self, *exc) -> bool:
        for ex in (self._ahead, self._ex):
            if ex is not None:
                ex.shutdown(wait=True, cancel_futures=True)
        return False

    def _read(self, i: int):
        """("ok", image or None) or ("error", InputError): in a thread, errors travel back."""
        try:
            return ("ok", self.source.read(i))
        except InputError as exc:
            return ("error", exc)

    def _submit(self, fn: Callable, *args, ahead: bool = False) -> Future:
        ex = self._ahead if ahead else self._ex
        if ex is not None:
            return ex.submit(fn, *args)
        fut: Future = Future()
        fut.set_result(fn(*args))
        return fut

    def prefetch(self, first: list[int]) -> None:
        """Start decoding ``first``, then the other frames from the start, whole (as many as
        PREFETCH_BYTES hold; all in the calling thread's turn if there is no pool: ``first``
        only)."""
        k = self.source.intrinsics
        n = len(self.source)
        seen = set(first)
        if self._ex is None:
            order = list(first)
        else:
            ahead = max(len(first), PREFETCH_BYTES // max(2 * k.width * k.height, 1))
            order = (list(first) + [i for i in range(n) if i not in seen])[:ahead]
        for i in order:
            if i not in self._whole:
                self._whole[i] = self._submit(self._read, i, ahead=i not in seen)

    def image(self, i: int) -> np.ndarray | None:
        """Frame ``i`` whole (None: unreadable); InputError if it is not a depth image."""
        fut = self._whole.get(i) or self._submit(self._read, i)
        self._whole[i] = fut
        kind, value = fut.result()
        if kind == "error":
            raise value
        return value

    def pixels(self, task: FrameTask, on_progress: Callable[[int], None] | None = None,
               step: int = 24) -> tuple[np.ndarray, np.ndarray | None, list[str]]:
        """The raw depths of the task's ROI (N, M) and ring (N, K) pixels in every frame and
        the reason each unreadable frame is skipped ("" if read)."""
        n = len(self.source)
        rays, ring = task.rays, task.ring
        roi = np.zeros((n, rays.size), dtype=np.uint16)
        ring_px = None if ring is None else np.zeros((n, ring.size), dtype=np.uint16)
        unreadable = [""] * n
        errors: dict[int, InputError] = {}

        def keep(i: int, result) -> None:
            kind, img = result
            if kind == "error":
                errors[i] = img
            elif img is None:
                unreadable[i] = self.source.unreadable_reason
            else:
                roi[i] = img[rays.rows, rays.cols]
                if ring_px is not None:
                    ring_px[i] = img[ring.rows, ring.cols]

        window, rows, cols = _window(task)

        def read_keep(i: int) -> None:
            try:
                img = self.source.read_window(i, window)
            except InputError as exc:
                errors[i] = exc
                return
            if img is None:
                unreadable[i] = self.source.unreadable_reason
                return
            band = img[rows, cols]
            roi[i] = band[:rays.size]
            if ring_px is not None:
                ring_px[i] = band[rays.size:]

        futures = []
        for i in range(n):
            whole = self._whole.pop(i, None)
            if whole is not None and whole.cancel():   # not started: decode the window only
                whole = None
            futures.append((i, whole) if whole is not None else
                           (None, self._submit(read_keep, i)))
        told = 0
        for j, (i, fut) in enumerate(futures):
            res = fut.result()
            if i is not None:
                keep(i, res)
            if on_progress and ((j + 1) % step == 0 or j + 1 == n):
                on_progress(j + 1 - told)
                told = j + 1
        if errors:
            raise errors[min(errors)]
        return roi, ring_px, unreadable


def _window(task: FrameTask) -> tuple[tuple[int, int, int, int], np.ndarray, np.ndarray]:
    """The smallest window (y0, y1, x0, x1) that holds the task's ROI and ring pixels, and
    their rows and columns in it (the ROI's first)."""
    sets = [task.rays] + ([task.ring] if task.ring is not None else [])
    rows = np.concatenate([r.rows for r in sets])
    cols = np.concatenate([r.cols for r in sets])
    y0, x0 = int(rows.min()), int(cols.min())
    return (y0, int(rows.max()) + 1, x0, int(cols.max()) + 1), rows - y0, cols - x0


def fit_frames(reader: FrameReader, task: FrameTask,
               on_progress: Callable[[int], None] | None = None) -> FrameResults:
    """Measure every frame of the reader's source (the planes of the ROI, the ring's depths)."""
    roi, ring, unreadable = reader.pixels(task, on_progress)
    return measure_frames(roi, ring, unreadable, reader.source.depth_scale, task)


def read_reference(reader: FrameReader, indices: list[int]) -> list[np.ndarray]:
    """The readable frames among ``indices`` (decoded first; the other frames follow in the
    background); InputError if none is."""
    reader.prefetch(indices)
    images = [img for img in (reader.image(i) for i in indices) if img is not None]
    if not images:
        src = reader.source
        gone = set(src.missing()) if hasattr(src, "missing") else set()
        if any(src.files[i] in gone for i in indices):
            first = next(f for f in src.files if f in gone)
            raise InputError(f"frame files not found: '{first}' and {len(gone) - 1} more of the "
                             f"{len(src.files)} listed (paths are relative to the recording "
                             "folder)", path=src.path)
        raise InputError("none of the reference frames near the end of the record could be read "
                         "(corrupt PNGs?)", path=src.path)
    return images


def pipeline_frames(reader: FrameReader, surface=None) -> Frames:
    """The identification pipeline's view of the reader's source; the ROI search in
    ``surface`` (a :class:`~slosh_cli.io.surface_process.SurfaceProcess`) if given, else
    here."""
    from slosh_cli.core.identify.roi import find_surface

    src = reader.source

    def find(depth_m, k):
        if surface is not None:
            return surface.find_surface(depth_m, k)
        from slosh_cli.io.surface_process import single_threaded_ransac

        single_threaded_ransac()
        return find_surface(depth_m, k)

    return Frames(src.t, src.intrinsics, src.depth_scale,
                  reference=lambda indices: read_reference(reader, indices),
                  fit_planes=lambda task, progress: fit_frames(reader, task, progress),
                  find_surface=find)


__all__ = ["FrameReader", "fit_frames", "read_reference", "pipeline_frames", "default_threads"]
