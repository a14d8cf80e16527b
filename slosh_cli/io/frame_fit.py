"""Decode the depth frames of a recording and fit the surface plane of each, in parallel.

Frames are split into chunks handed to a process pool (``concurrent.futures``; the ``fork``
start method where available, so the workers inherit the imported libraries). Each worker decodes
its PNGs with OpenCV and fits the planes (:mod:`slosh_cli.core.plane_fit`); only the small per-frame
results travel back. Unreadable/corrupt PNGs are skipped and counted; a PNG that is not 16-bit
or not of the intrinsics' size is an input error.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from slosh_cli.core.plane_fit import FrameFit, PlaneFitParams, RoiRays, fit_depth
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


def _init(rays: RoiRays, scale: float, params: PlaneFitParams, shape: tuple[int, int]) -> None:
    _STATE.update(rays=rays, scale=scale, params=params, shape=shape)
    try:
        import cv2

        cv2.setNumThreads(1)
        import open3d as o3d

        o3d.utility.random.seed(0)
    except Exception:  # pragma: no cover - optional tuning only
        pass


def _fit_one(item) -> tuple:
    rays, scale, params, shape = (_STATE["rays"], _STATE["scale"], _STATE["params"], _STATE["shape"])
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


def _fit_chunk(items: Sequence) -> list[tuple]:
    return [_fit_one(it) for it in items]


def fit_frames(items: Sequence, rays: RoiRays, scale: float, shape: tuple[int, int],
               params: PlaneFitParams = PlaneFitParams(), jobs: int | None = None,
               on_progress: Callable[[int], None] | None = None, chunk: int = 24) -> FrameResults:
    """Fit every frame (a PNG path or a uint16 array). Raises InputError on a non-16-bit or
    wrongly sized image (naming the file)."""
    n = len(items)
    jobs = max(1, min(jobs or os.cpu_count() or 1, max(1, n // chunk)))
    chunks = [items[i:i + chunk] for i in range(0, n, chunk)]
    results: list[tuple] = []
    if jobs == 1:
        _init(rays, scale, params, shape)
        for ch in chunks:
            results.extend(_fit_chunk(ch))
            if on_progress:
                on_progress(len(ch))
    else:
        methods = mp.get_all_start_methods()
        ctx = mp.get_context("fork" if "fork" in methods else None)
        with ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_init,
                                 initargs=(rays, scale, params, shape)) as ex:
            for ch, res in zip(chunks, ex.map(_fit_chunk, chunks)):
                results.extend(res)
                if on_progress:
                    on_progress(len(ch))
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
