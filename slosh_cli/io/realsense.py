"""Intel RealSense recordings, read and written with librealsense's own Python bindings
(``pyrealsense2``): ROS 1 ``.bag`` (what librealsense up to 2.57 records) and ROS 2 / rosbag2
``.db3`` (what 2.58 and later record), depth only or with other streams.

Reading opens the file as a librealsense device: the depth stream, its intrinsics (the
stream's profile) and the depth scale (the depth sensor's ``depth_units`` option, metres per
unit) come from it. The frames of a ``.db3`` are then taken as stored, PNG-compressed, with the
capture timestamps librealsense stored beside them (:mod:`slosh_cli.io.realsense_db3`; decoded
later in the identification's threads, which librealsense's one playback thread was the
bottleneck of). A ``.bag``, or a ``.db3`` laid out otherwise, is played back without real-time
pacing (``playback.set_real_time(False)``: every frame is delivered, none dropped, as fast as it
can be read), keeping per depth frame its own capture timestamp (``frame.get_timestamp()``, ms),
never the playback position; read sequentially (it cannot be read at random) into memory and
handed on as an :class:`~slosh_cli.io.frame_source.ArrayFrames`.

Writing records frames through a librealsense software device and its recorder
(``rs.recorder``), so the file is exactly what librealsense writes for a camera; which container
it writes is librealsense's choice (its 2.58+ recorder writes ``.db3`` only).

librealsense can log to the console; stdout is silenced while it runs (so ``--json`` stays one
object) and its own log level is left as the user set it (``LRS_LOG_LEVEL``).
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np

from slosh_cli.core.identify.camera import Intrinsics
from slosh_cli.errors import InputError
from slosh_cli.io.frame_source import (
    DEPTH_SCALE_RANGE,
    ArrayFrames,
    PngBlobFrames,
    ordered_frames,
)
from slosh_cli.io.realsense_db3 import check_complete, depth_payloads
from slosh_cli.io.intrinsics_file import read_intrinsics

SUFFIXES = (".bag", ".db3")
# a capture-clock origin for written recordings (ms): a camera's global time is of this order
T0_MS = 1.7e12
_PLAYBACK_TIMEOUT_S = 600.0


def rs_module(path: str | Path | None = None):
    """``pyrealsense2``, or an InputError saying what to install."""
    try:
        import pyrealsense2 as rs
    except ImportError as exc:
        raise InputError(
            "reading or writing RealSense recordings (.bag, .db3) needs pyrealsense2, which "
            f"could not be imported ({exc}); install it with 'pip install pyrealsense2' (wheels "
            "for Linux x86_64 and Windows), elsewhere build librealsense with its Python "
            "bindings (BUILD_PYTHON_BINDINGS=ON)", path=None if path is None else str(path)
        ) from exc
    return rs


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """File descriptor 1 goes to /dev/null for the duration (C++ libraries print to it
    directly, past ``sys.stdout``)."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def _label(path: Path) -> str:
    return "RealSense bag" if path.suffix.lower() == ".bag" else "RealSense .db3 recording"


def _depth_streams(rs, dev) -> list[tuple[object, object, int]]:
    """(sensor, profile, the sensor's index) of every z16 depth stream of a played-back
    device."""
    found = []
    for s_index, sensor in enumerate(dev.query_sensors()):
        for p in sensor.get_stream_profiles():
            if p.stream_type() == rs.stream.depth and p.format() == rs.format.z16:
                found.append((sensor, p, s_index))
    return found


def _choose(rs, dev, path: Path, stream_index: int | None):
    streams = _depth_streams(rs, dev)
    if not streams:
        others = sorted({f"{p.stream_type()} {p.format()}".replace("stream.", "").replace(
            "format.", "") for s in dev.query_sensors() for p in s.get_stream_profiles()})
        raise InputError("the recording holds no z16 depth stream (it has: "
                         f"{', '.join(others) or 'no streams'})", path=str(path))
    indices = [p.stream_index() for _, p, _ in streams]
    if stream_index is not None:
        if stream_index not in indices:
            raise InputError(f"no depth stream with index {stream_index}; the recording's "
                             f"depth stream{'s have' if len(indices) > 1 else ' has'} index "
                             f"{', '.join(map(str, sorted(indices)))}", path=str(path),
                             field="--stream-index")
        return streams[indices.index(stream_index)]
    if len(streams) > 1:
        raise InputError(f"the recording has {len(streams)} depth streams (index "
                         f"{', '.join(map(str, sorted(indices)))}); choose one with --stream-index",
                         path=str(path), field="--stream-index")
    return streams[0]


def _depth_scale(rs, sensor, path: Path, depth_scale: float | None) -> float:
    if depth_scale is not None:
        return float(depth_scale)
    if sensor.supports(rs.option.depth_units):
        # a 32-bit float option: read as the shortest decimal that is that float32
        # (0.001, not 0.0010000000475), so that 1 mm units give 1000 units per metre exactly
        units = float(np.format_float_positional(
            np.float32(sensor.get_option(rs.option.depth_units))))
        lo, hi = DEPTH_SCALE_RANGE
        if units > 0 and lo <= 1.0 / units <= hi:
            return 1.0 / units
        raise InputError(f"the depth sensor's depth units are {units:g} m, outside {1 / hi:g} to "
                         f"{1 / lo:g} m (1 mm: 0.001); give --depth-scale UNITS_PER_M (1000 for 1 mm "
                         "units)", path=str(path), field="depth_units")
    raise InputError("the depth sensor records no depth units; give --depth-scale "
                     "UNITS_PER_M (1000 for 1 mm units)", path=str(path), field="depth_units")


def _play(rs, dev, sensor, profile, path: Path) -> tuple[list[float], list[np.ndarray]]:
    """Every frame of ``profile``: capture timestamps (ms) and copies of the images."""
    playback = dev.as_playback()
    playback.set_real_time(False)
    done = threading.Event()
    playback.set_status_changed_callback(
        lambda status: done.set() if status == rs.playback_status.stopped else None)
    stamps: list[float] = []
    images: list[np.ndarray] = []

    def on_frame(frame) -> None:
        stamps.append(float(frame.get_timestamp()))
        images.append(np.array(frame.get_data(), dtype=np.uint16, copy=True))

    sensor.open(profile)
    try:
        sensor.start(on_frame)
        finished = done.wait(_PLAYBACK_TIMEOUT_S)
        sensor.stop()
    finally:
        sensor.close()
    if not finished:
        raise InputError(f"playback did not finish within {_PLAYBACK_TIMEOUT_S:.0f} s",
                         path=str(path))
    return stamps, images


def read_realsense(path: Path, intrinsics: str | None, depth_scale: float | None,
                   stream_index: int | None = None) -> ArrayFrames:
    """Every depth frame of a RealSense .bag or .db3, in memory, with its capture timestamp;
    InputError if the file cannot be played, holds no depth frame, has several depth streams and
    no ``stream_index``, or its timestamps do not strictly increase."""
    rs = rs_module(path)
    if path.suffix.lower() == ".db3":
        check_complete(path)
    with quiet_stdout():
        try:
            dev = rs.context().load_device(str(path))
        except RuntimeError as exc:
            raise InputError(f"cannot open {_label(path)}: {exc}", path=str(path)) from exc
        sensor, profile, s_index = _choose(rs, dev, path, stream_index)
        vp = profile.as_video_stream_profile()
        if intrinsics is not None:
            k = read_intrinsics(intrinsics)
        else:
            ki = vp.get_intrinsics()
            try:
                k = Intrinsics(int(ki.width), int(ki.height), float(ki.fx), float(ki.fy),
                               float(ki.ppx), float(ki.ppy))
            except Exception as exc:  # ModelError: a stream without usable intrinsics
                raise InputError(f"the depth stream's intrinsics are not usable ({exc}); give "
                                 "--intrinsics FILE", path=str(path)) from exc
        scale = _depth_scale(rs, sensor, path, depth_scale)
        stored = None
        if path.suffix.lower() == ".db3":   # the stored frames, decoded in the fit's threads
            stored = depth_payloads(path, s_index, int(profile.stream_index()))
        if stored is None:
            stamps, images = _play(rs, dev, sensor, profile, path)
        else:
            stamps, images, encoding = stored
    if len(stamps) == 0:
        raise InputError("the recording holds no depth frames", path=str(path))
    t = np.asarray(stamps) * 1e-3
    keep, dropped = ordered_frames(t, str(path), None, "timestamp")
    t, images = t[keep], [images[i] for i in keep]
    kind = path.suffix.lower().lstrip(".")
    meta = {"source": f"RealSense {path.suffix.lower()}",
            "stream_index": int(profile.stream_index())}
    if stored is not None and encoding == "png":
        return PngBlobFrames(kind, str(path), k, scale, t, images, meta=meta, out_of_order=dropped)
    return ArrayFrames(kind, str(path), k, scale, t, images, meta=meta, out_of_order=dropped)


def _intrinsics(rs, k: Intrinsics):
    ki = rs.intrinsics()
    ki.width, ki.height, ki.fx, ki.fy, ki.ppx, ki.ppy = k.width, k.height, k.fx, k.fy, k.cx, k.cy
    ki.model, ki.coeffs = rs.distortion.none, [0.0] * 5
    return ki


def _stream(rs, kind, fmt, k: Intrinsics, bpp: int, uid: int, fps: int):
    vs = rs.video_stream()
    vs.type, vs.fmt, vs.index, vs.uid = kind, fmt, 0, uid
    vs.width, vs.height, vs.fps, vs.bpp = k.width, k.height, fps, bpp
    vs.intrinsics = _intrinsics(rs, k)
    return vs


def write_realsense(path: str | Path, k: Intrinsics, frames: Iterable[tuple[float, np.ndarray]],
                    depth_scale: float, fps: float, colour: bool = False,
                    name: str = "slosh synth") -> int:
    """Record ``(t s, uint16 depth)`` frames with librealsense's recorder from a software
    device (a depth sensor, and a colour sensor at half the size if ``colour``): written to a
    temporary file beside ``path`` and renamed at the end. Returns the number of frames."""
    out = Path(path)
    rs = rs_module(out)
    if out.exists():
        raise InputError("output exists; choose a new file", path=str(out))
    if not (out.parent if str(out.parent) else Path(".")).is_dir():
        raise InputError(f"output folder '{out.parent}' does not exist", path=str(out))
    tmp = out.with_name(f".{out.stem}.tmp{out.suffix}")
    n = 0
    with quiet_stdout():
        try:
            dev = rs.software_device()
            depth = dev.add_sensor("Stereo Module")
            depth.add_read_only_option(rs.option.depth_units, 1.0 / depth_scale)
            rate = max(1, int(round(fps)))
            dprof = depth.add_video_stream(_stream(rs, rs.stream.depth, rs.format.z16, k, 2, 0,
                                                   rate)).as_video_stream_profile()
            sensors = [(depth, dprof)]
            step = 2 if min(k.width, k.height) >= 16 else 1
            if colour:
                kc = Intrinsics(-(-k.width // step), -(-k.height // step), k.fx / step,
                                k.fy / step, k.cx / step, k.cy / step)
                cam = dev.add_sensor("RGB Camera")
                cprof = cam.add_video_stream(_stream(rs, rs.stream.color, rs.format.rgb8, kc, 3,
                                                     1, rate)).as_video_stream_profile()
                sensors.append((cam, cprof))
            try:
                recorder = rs.recorder(str(tmp), dev)
            except RuntimeError as exc:   # e.g. 2.58+ refuses to write .bag
                version = getattr(rs, "__version__", "this version")
                raise InputError(f"librealsense {version} cannot record a {out.suffix} file "
                                 f"({exc}); 2.58 and later record .db3, 2.57 and earlier .bag",
                                 path=str(out)) from exc
            sink = rs.frame_queue(4)
            for s, p in sensors:
                s.open(p)
                s.start(sink)
            for t, img in frames:
                _push(rs, depth, dprof, img, t, n)
                if colour:
                    grey = np.clip(img[::step, ::step] // 8, 0, 255).astype(np.uint8)
                    _push(rs, cam, cprof, np.repeat(grey[..., None], 3, axis=2), t, n)
                n += 1
            for s, _ in sensors:
                s.stop()
                s.close()
            del recorder            # the recorder writes the file's index when released
            os.replace(tmp, out)
        except BaseException:
            with contextlib.suppress(OSError):
                tmp.unlink()
            raise
    return n


def _push(rs, sensor, profile, img: np.ndarray, t: float, number: int) -> None:
    frame = rs.software_video_frame()
    frame.pixels = np.ascontiguousarray(img)
    frame.bpp = img.itemsize * (img.shape[2] if img.ndim == 3 else 1)
    frame.stride = img.shape[1] * frame.bpp
    frame.timestamp = T0_MS + 1e3 * t
    frame.domain = rs.timestamp_domain.global_time
    frame.frame_number = number
    frame.profile = profile
    sensor.on_video_frame(frame)


__all__ = ["SUFFIXES", "read_realsense", "write_realsense", "rs_module", "quiet_stdout"]
