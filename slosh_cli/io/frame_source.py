"""The frame-source protocol: what every recording format gives the identification.

A frame source is an opened recording: its capture timestamps, the camera's intrinsics, the
depth scale and ``read(i)``, the raw depth image of frame ``i``. The pipeline
(:mod:`slosh_cli.core.identify.pipeline`) only ever sees this; which format a recording is in
matters to the code that opens it (:func:`slosh_cli.io.recording.open_recording`) and nowhere
else. ``read_window(i, window)`` is the part of a frame the identification needs once it knows
its ROI (a PNG need not be decoded in full for it: :mod:`slosh_cli.io.png_rows`).

Three implementations cover the formats: :class:`PngFrames` (one 16-bit PNG file per frame,
decoded when read: the project folder and TUM RGB-D), :class:`PngBlobFrames` (16-bit PNGs held in
memory, decoded when read: a RealSense ``.db3``) and :class:`ArrayFrames` (frames already decoded
into memory, as a sequentially played container such as a RealSense ``.bag`` is).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable, Protocol, runtime_checkable

import numpy as np

from slosh_cli.core.identify.camera import Intrinsics
from slosh_cli.errors import InputError

Window = tuple[int, int, int, int]     # rows y0:y1, columns x0:x1 of an image


@runtime_checkable
class FrameSource(Protocol):
    """An opened depth recording (see the module docstring)."""

    kind: str                                  # format name, as reported ("folder", "tum", "bag")
    path: str                                  # what the user named: for messages
    intrinsics: Intrinsics
    depth_scale: float                         # depth units per metre
    t: np.ndarray                              # (N,) capture timestamps, s, strictly increasing
    roi: tuple[float, float, float] | None     # a disc of liquid surface the recording names, px
    container: dict[str, float] | None         # {radius, fill} in m, if the recording says
    unreadable_reason: str                     # how a frame that ``read`` returns None is counted
    out_of_order: tuple[int, str]              # frames dropped for their timestamps, the first

    def __len__(self) -> int: ...

    def read(self, i: int) -> np.ndarray | None:
        """Raw depth of frame ``i``, (height, width) uint16 in units of 1/depth_scale m (0: no
        data); None if the frame cannot be decoded (it is skipped and counted); InputError if it
        is not a depth image of the intrinsics' size."""

    def read_window(self, i: int, window: Window) -> np.ndarray | None:
        """Rows ``y0:y1``, columns ``x0:x1`` of frame ``i``: what ``read(i)[y0:y1, x0:x1]``
        gives (None and errors as ``read``)."""


def check_shape(img: np.ndarray, k: Intrinsics, path: str | None) -> np.ndarray:
    """``img`` if it has the intrinsics' size; InputError naming ``path`` otherwise."""
    if img.shape != (k.height, k.width):
        raise InputError(f"image is {img.shape[1]}x{img.shape[0]} pixels, the intrinsics say "
                         f"{k.width}x{k.height}", path=path)
    return img


DEPTH_SCALE_RANGE = (1.0, 1e6)
"""Depth units per metre a recording may have: 1 m to 1 um per unit (cameras write 1000, mm,
or 10000; TUM 5000): outside it a value is a typo, and every depth would be out of range."""


MAX_FRAME_INTERVAL = 0.5
"""Largest median time between frames accepted, s: a liquid sloshing at omega_n >= 5 rad/s
(a 1.3 s period; tank theory gives 10-30 rad/s for cups and beakers) needs at least 2 frames per
period, and a recording whose timestamps are in ms read as s is 30 s between frames."""


MAX_OUT_OF_ORDER = (2, 0.01)
"""At most this many frames (count, or share of the frames if larger) may have a timestamp not
after an earlier frame's: such a frame (a frame delivered twice, a clock corrected by a
millisecond) is dropped, counted and warned, the rest is identified. More means a broken clock
(a reader that stamps the playback position instead of the capture time made 34 of 236), and the
recording is refused."""


def _longest_increasing(t: np.ndarray) -> np.ndarray:
    """Mask of a longest strictly increasing subsequence of ``t`` (patience sorting, O(n log n));
    of equally long ones, the one ending earliest at every length (ties keep earlier frames)."""
    import bisect

    tails: list[float] = []          # smallest last value of an increasing run of each length
    tail_idx: list[int] = []
    prev = np.full(t.size, -1, dtype=np.int64)
    for k, v in enumerate(t.tolist()):
        j = bisect.bisect_left(tails, v)
        if j == len(tails):
            tails.append(v)
            tail_idx.append(k)
        elif v < tails[j]:
            tails[j], tail_idx[j] = v, k
        else:
            continue                 # equal to that tail: a repeat, the earlier frame stays
        prev[k] = tail_idx[j - 1] if j > 0 else -1
    keep = np.zeros(t.size, dtype=bool)
    k = tail_idx[-1] if tail_idx else -1
    while k >= 0:
        keep[k] = True
        k = prev[k]
    return keep


def ordered_frames(t: np.ndarray, path: str, lines: Iterable[int] | None, name: str,
                   allowed: int | None = None) -> tuple[np.ndarray, tuple[int, str]]:
    """The indices of the frames kept in time order, and (how many were dropped, where the first
    was: its line, or its frame counted from 1 if ``lines`` is None).

    A frame is kept if its timestamp is after every earlier frame's, unless more frames are in
    time order without one (the longest strictly increasing subsequence: a frame stamped far
    ahead is dropped alone, not every frame after it). InputError if a timestamp
    is not finite, if more than ``allowed`` frames are dropped (default: MAX_OUT_OF_ORDER), or
    if the frames kept are too far apart (MAX_FRAME_INTERVAL)."""
    lines = None if lines is None else list(lines)
    nonfinite = np.nonzero(~np.isfinite(t))[0]
    if nonfinite.size:
        k = int(nonfinite[0])
        raise InputError(f"timestamp {t[k]} is not a number" + ("" if lines is not None else
                                                                 f" (frame {k + 1})"),
                         path=path, line=None if lines is None else lines[k], field=name)
    keep = np.ones(t.size, dtype=bool)     # not after every earlier frame: dropped
    keep[1:] = t[1:] > np.maximum.accumulate(t)[:-1]
    most = _longest_increasing(t)
    if most.sum() > keep.sum():            # a frame stamped far ahead hid the ones after it
        keep = most
    bad = np.nonzero(~keep)[0]
    if allowed is None:
        allowed = max(MAX_OUT_OF_ORDER[0], int(MAX_OUT_OF_ORDER[1] * t.size))
    first = ""
    if bad.size:
        k = int(bad[0])
        first = f"line {lines[k]}" if lines is not None else f"frame {k + 1}"
        if bad.size > allowed:
            where = "" if lines is not None else f" (frame {k + 1}, counted from 1)"
            raise InputError(f"timestamps must be strictly increasing: {t[k]:.6f} after "
                             f"{np.max(t[:k]):.6f}{where}; {bad.size} of {t.size} frames are not "
                             f"after an earlier one (at most {allowed} are dropped)",
                             path=path, line=None if lines is None else lines[k], field=name)
    kept = t[keep]
    if kept.size > 2 and float(np.median(np.diff(kept))) > MAX_FRAME_INTERVAL:
        step = float(np.median(np.diff(kept)))
        raise InputError(f"the frames are {step:.4g} s apart (median; {1 / step:.3g} frames/s): "
                         f"a depth camera records 5 to 100 frames/s, and a sloshing liquid needs "
                         f"more than {1 / MAX_FRAME_INTERVAL:g}; timestamps are read as seconds "
                         "(in ms or us?)", path=path, field=name)
    return np.nonzero(keep)[0], (int(bad.size), first)


def read_depth_png(path: str, k: Intrinsics | None = None) -> np.ndarray | None:
    """Decode a 16-bit depth PNG file. ``None`` if unreadable/corrupt; InputError if not
    16-bit, or (``k`` given) if its header says another size than the intrinsics'."""
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError:
        return None
    return decode_depth_png(data, path, k)


def _depth_image(img: np.ndarray | None, path: str | None) -> np.ndarray | None:
    """A decoded image if it is 16-bit grey; None stays None (corrupt); InputError otherwise."""
    if img is None:
        return None
    if img.dtype != np.uint16 or img.ndim != 2:
        chans = 1 if img.ndim == 2 else img.shape[2]
        raise InputError(f"not a 16-bit single-channel depth image (got {img.dtype}, {chans} "
                         "channel(s)); depth PNGs must be 16-bit grey", path=path)
    return img


@dataclass(frozen=True)
class PngFrames:
    """A recording of one 16-bit PNG per frame (decoded with OpenCV when read)."""

    kind: str
    path: str
    intrinsics: Intrinsics
    depth_scale: float
    t: np.ndarray
    files: list[str]                                   # absolute PNG paths, one per timestamp
    roi: tuple[float, float, float] | None = None
    container: dict[str, float] | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    unreadable_reason: str = "unreadable or corrupt PNG"
    out_of_order: tuple[int, str] = (0, "")       # (ordered_frames)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def missing(self) -> list[str]:
        """The listed frame files that are not there (skipped and counted as unreadable)."""
        import os

        return [f for f in self.files if not os.path.exists(f)]

    def read(self, i: int) -> np.ndarray | None:
        img = read_depth_png(self.files[i], self.intrinsics)
        if img is None:
            return None
        return check_shape(img, self.intrinsics, self.files[i])

    def read_window(self, i: int, window: Window) -> np.ndarray | None:
        try:
            with open(self.files[i], "rb") as fh:
                data = fh.read()
        except OSError:
            data = b""
        return png_window(data, self.intrinsics, window, lambda: self.read(i))


def png_window(data: bytes, k: Intrinsics, window: Window, whole) -> np.ndarray | None:
    """The window of a PNG frame: its band decoded alone where it can be (:func:`png_band`),
    else cut from ``whole()``, the frame decoded in full (None: unreadable)."""
    band = png_band(data, k, window)
    if band is not None:
        return band
    img = whole()
    return None if img is None else img[window[0]:window[1], window[2]:window[3]]


def png_band(data: bytes, k: Intrinsics, window: Window) -> np.ndarray | None:
    """The window of a 16-bit PNG of the intrinsics' size decoded without the rest of it
    (:mod:`slosh_cli.io.png_rows`), or None: decode it whole instead (anything else - another
    size, a filter the shortcut does not take - then gets the whole decoder's errors)."""
    from slosh_cli.io.png_rows import read_band

    if data[16:24] != k.width.to_bytes(4, "big") + k.height.to_bytes(4, "big"):
        return None
    y0, y1, x0, x1 = window
    return read_band(data, y0, y1, x0, x1)


def decode_depth_png(data: bytes, path: str | None, k: Intrinsics | None = None) -> np.ndarray | None:
    """A 16-bit depth PNG in memory, decoded (None if corrupt; InputError if not 16-bit grey or,
    with ``k``, if its header claims another size: checked before decoding, so that a header
    claiming gigapixels is an input error, not an allocation)."""
    import cv2

    from slosh_cli.io.png_rows import intact as png_intact

    if k is not None and data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR":
        w, h = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
        if (w, h) != (k.width, k.height):
            raise InputError(f"image is {w}x{h} pixels, the intrinsics say {k.width}x{k.height}",
                             path=path)
    if data[:8] == b"\x89PNG\r\n\x1a\n" and not png_intact(data):
        return None        # damaged: libpng would say so on fd 2 (see io/png_rows.py)
    try:
        img = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_UNCHANGED)
    except cv2.error:      # e.g. a size OpenCV refuses: corrupt, as an undecodable file is
        return None
    return _depth_image(img, path)


@dataclass(frozen=True)
class PngBlobFrames:
    """A recording whose frames are 16-bit PNGs held in memory, decoded when read (a RealSense
    ``.db3``'s compressed depth messages, :mod:`slosh_cli.io.realsense_db3`)."""

    kind: str
    path: str
    intrinsics: Intrinsics
    depth_scale: float
    t: np.ndarray
    blobs: list[bytes]
    roi: tuple[float, float, float] | None = None
    container: dict[str, float] | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    unreadable_reason: str = "corrupt compressed frame"
    out_of_order: tuple[int, str] = (0, "")       # (ordered_frames)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def read(self, i: int) -> np.ndarray | None:
        img = decode_depth_png(self.blobs[i], self.path, self.intrinsics)
        return None if img is None else check_shape(img, self.intrinsics, self.path)

    def read_window(self, i: int, window: Window) -> np.ndarray | None:
        return png_window(self.blobs[i], self.intrinsics, window, lambda: self.read(i))


@dataclass(frozen=True)
class ArrayFrames:
    """A recording whose frames are already decoded (uint16 arrays, one per timestamp)."""

    kind: str
    path: str
    intrinsics: Intrinsics
    depth_scale: float
    t: np.ndarray
    images: list[np.ndarray]
    roi: tuple[float, float, float] | None = None
    container: dict[str, float] | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    unreadable_reason: str = "unreadable frame"
    out_of_order: tuple[int, str] = (0, "")       # (ordered_frames)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def read(self, i: int) -> np.ndarray | None:
        return check_shape(self.images[i], self.intrinsics, None)

    def read_window(self, i: int, window: Window) -> np.ndarray | None:
        y0, y1, x0, x1 = window
        return self.read(i)[y0:y1, x0:x1]


__all__ = ["FrameSource", "Window", "PngFrames", "ArrayFrames", "read_depth_png", "check_shape",
           "ordered_frames"]
