"""Intel RealSense recordings (``.bag``), read with ``open3d.t.io.RSBagReader``: its own
intrinsics, depth scale and timestamps. The frames are read sequentially into memory (a bag
cannot be read at random) and handed on as an :class:`~slosh_cli.io.frame_source.ArrayFrames`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterator

import numpy as np

from slosh_cli.core.identify.camera import Intrinsics
from slosh_cli.errors import InputError
from slosh_cli.io.frame_source import ArrayFrames, check_increasing
from slosh_cli.io.intrinsics_file import read_intrinsics


def _open(path: Path):
    import open3d as o3d

    reader = o3d.t.io.RSBagReader()
    try:
        with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
            ok = reader.open(str(path))
    except Exception as exc:
        raise InputError(f"cannot open RealSense bag: {exc}", path=str(path)) from exc
    if not ok:
        raise InputError("cannot open RealSense bag (not a valid .bag file?)", path=str(path))
    return reader


def _frames(reader) -> Iterator[tuple[float, np.ndarray]]:
    """(timestamp s, uint16 depth) for each frame of an opened bag."""
    while not reader.is_eof():
        frame = reader.next_frame()
        ts = reader.get_timestamp() * 1e-6
        depth = np.asarray(frame.depth.to_legacy() if hasattr(frame.depth, "to_legacy")
                           else frame.depth)
        if depth.ndim == 3:
            depth = depth[..., 0]
        if depth.size:
            yield ts, depth.astype(np.uint16, copy=False)
    reader.close()


def read_bag(path: Path, intrinsics: str | None, depth_scale: float | None) -> ArrayFrames:
    """Every depth frame of a RealSense .bag, in memory; InputError if it holds none or the
    timestamps do not strictly increase."""
    reader = _open(path)
    md = reader.metadata
    if intrinsics is not None:
        k = read_intrinsics(intrinsics)
    else:
        m = np.asarray(md.intrinsics.intrinsic_matrix)
        k = Intrinsics(int(md.width), int(md.height), float(m[0, 0]), float(m[1, 1]),
                       float(m[0, 2]), float(m[1, 2]))
    scale = float(depth_scale) if depth_scale is not None else float(md.depth_scale)
    stamps, images = [], []
    for ts, img in _frames(reader):
        stamps.append(ts)
        images.append(img)
    if not stamps:
        raise InputError("the bag holds no depth frames", path=str(path))
    t = np.array(stamps)
    check_increasing(t, str(path), None, "timestamp")
    return ArrayFrames("bag", str(path), k, scale, t, images, meta={"source": "RealSense bag"})


__all__ = ["read_bag"]
