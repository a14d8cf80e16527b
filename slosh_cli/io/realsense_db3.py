"""The depth frames of a librealsense rosbag2 recording (``.db3``) as stored, without playback.

librealsense's playback decodes each frame in its one playback thread (~3 ms for a 512x424
frame here, ``docs/identify.md`` "Speed"), which made a ``.db3`` the slowest input of
``slosh identify``. The frames are stored PNG-compressed, so this module reads the messages
(SQLite, deserialised with ``rosbags``' typestore) and hands the PNG payloads to the
identification, which decodes only the rows it needs in its own threads as it does for a
folder of PNGs (:class:`slosh_cli.io.frame_source.PngBlobFrames`). The device, the stream, the
intrinsics and the depth units still come from librealsense (:mod:`slosh_cli.io.realsense`).

The layout read is the one librealsense 2.58+ writes (its ``ros2`` writer; checked against its
own playback frame by frame in ``tests/test_identify_realsense.py``), per depth stream ``I`` of
sensor ``S``:

* ``/device_0/sensor_S/Depth_I/image/data/compressedDepth``: ``sensor_msgs/msg/CompressedImage``,
  format ``16UC1; compressedDepth png``: a 12-byte header (compression parameters), then a PNG;
  or ``/device_0/sensor_S/Depth_I/image/data``: ``sensor_msgs/msg/Image``, ``16UC1``/``mono16``;
* ``/device_0/sensor_S/Depth_I/image/metadata``: ``std_msgs/msg/String``, one per frame in the
  same order, ``key=value;`` pairs whose ``timestamp`` is the frame's capture time in ms (what
  ``frame.get_timestamp()`` returns on playback).

Anything else (another layout, a count that does not match, a payload that is not a 16-bit PNG)
gives None, and the caller plays the file back with librealsense instead.

Before librealsense opens a ``.db3`` at all, :func:`check_complete` refuses one that lacks the
description messages librealsense reads when it opens the file: with ``/device_0/info``, a
sensor's ``info`` or any option value missing it crashed (segmentation fault, pyrealsense2
2.58), with a stream's ``Depth_I/info`` or an option's value missing it hung, instead of raising
an error (measured by deleting each topic's messages of a recording it wrote). Corrupted or
truncated messages it does refuse with an error of its own, so they are left to it.
"""

from __future__ import annotations

import re
import sqlite3
from pathlib import Path

import numpy as np

from slosh_cli.errors import InputError

_PNG = b"\x89PNG\r\n\x1a\n"
_HEADER = 12     # compressedDepth's ConfigHeader: format (int32) and two float32 depth params


def stream_topic(sensor: int, stream: int) -> str:
    return f"/device_0/sensor_{sensor}/Depth_{stream}/image"


def depth_payloads(path: Path, sensor: int, stream: int) -> tuple[np.ndarray, list, str] | None:
    """(capture timestamps ms (N,), per frame its PNG bytes or raw uint16 array (height, width),
    ``"png"`` or ``"raw"``) of depth stream ``stream`` of sensor ``sensor``, or None if the file
    is not laid out as the module docstring says."""
    try:
        con = _connect(path)
    except sqlite3.Error:
        return None
    try:
        return _read(con, stream_topic(sensor, stream))
    except Exception:  # noqa: BLE001 - anything unexpected in the stored messages (rosbags'
        # SerdeError, zstd-compressed messages of a newer writer, ...): librealsense plays it
        return None
    finally:
        con.close()


_SENSOR = re.compile(r"^/device_(\d+)/sensor_(\d+)/")
_STREAM = re.compile(r"^(/device_\d+/sensor_\d+/[A-Za-z]+_\d+)/")


def _connect(path: Path) -> sqlite3.Connection:
    """The recording opened read-only, its path as a file URI (a '#' or '?' in it stays part of
    the name)."""
    return sqlite3.connect(Path(path).resolve().as_uri() + "?mode=ro", uri=True)


def check_complete(path: Path) -> None:
    """InputError unless every description message librealsense needs to open ``path`` is
    there (the module docstring): ``/device_0/info``; per sensor ``S`` its ``info`` and at least
    one option value; per stream its ``info``; per option described its value; every ``info``
    and option ``value`` topic with a message. A file that is not a rosbag2 SQLite database is
    left to librealsense's own error."""
    try:
        con = _connect(path)
        try:
            counts = dict(con.execute(
                "SELECT t.name, COUNT(m.id) FROM topics t LEFT JOIN messages m "
                "ON m.topic_id = t.id GROUP BY t.id"))
        finally:
            con.close()
    except sqlite3.Error:
        return
    missing = _missing(counts)
    frames = any(c for n, c in counts.items() if n.endswith(("/image/data", "/compressedDepth")))
    opened = any(c for n, c in counts.items() if "/Depth_" in n and n.endswith("/info"))
    if missing and opened and not frames:   # the stream described, then stopped: no frame
        raise InputError(
            "the recording holds no depth frame (only " + ", ".join(sorted(counts)[:3])
            + (" ..." if len(counts) > 3 else "") + "): the recorder was stopped before the "
            "first frame arrived, or the camera sent none; record it again", path=str(path))
    if missing:
        more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
        raise InputError(
            "not a complete RealSense recording (cut off, or edited?): no message on "
            + ", ".join(missing[:3]) + more + "; record it again (a .db3 that "
            "'rs-record' or realsense-viewer finished writing)", path=str(path))


def _missing(counts: dict[str, int]) -> list[str]:
    """The description topics without a message, sorted by name."""
    need = {"/device_0/info"}
    valued = {n.split("/option/")[0] for n, c in counts.items()
              if c and "/option/" in n and n.endswith("/value")}   # sensors with an option value
    for name in counts:
        if (m := _SENSOR.match(name)):
            base = f"/device_{m[1]}/sensor_{m[2]}"
            need.add(f"{base}/info")
            if base not in valued:
                need.add(f"{base}/option/<any>/value")
        if (m := _STREAM.match(name)) and "/option/" not in name:
            need.add(f"{m[1]}/info")
        if name.endswith("/info") or (name.endswith("/value") and "/option/" in name):
            need.add(name)
        if "/option/" in name and name.endswith("/description"):  # an option is read as both
            need.add(name.removesuffix("/description") + "/value")
    return sorted(n for n in need if not counts.get(n))


def _read(con: sqlite3.Connection, base: str):
    from rosbags.typesys import Stores, get_typestore

    topics = {name: (tid, kind) for tid, name, kind in
              con.execute("SELECT id, name, type FROM topics")}
    meta = topics.get(f"{base}/metadata")
    if meta is None:
        return None
    if f"{base}/data/compressedDepth" in topics:
        tid, kind = topics[f"{base}/data/compressedDepth"]
        fmt = "png"
    elif f"{base}/data" in topics:
        tid, kind = topics[f"{base}/data"]
        fmt = "raw"
    else:
        return None
    ts = get_typestore(Stores.ROS2_HUMBLE)
    msgs = [ts.deserialize_cdr(d, kind) for (d,) in con.execute(
        "SELECT data FROM messages WHERE topic_id = ? ORDER BY timestamp, id", (tid,))]
    stamps = [_timestamp(ts.deserialize_cdr(d, meta[1]).data) for (d,) in con.execute(
        "SELECT data FROM messages WHERE topic_id = ? ORDER BY timestamp, id", (meta[0],))]
    if not msgs or len(stamps) != len(msgs) or any(s is None for s in stamps):
        return None
    payloads = [_png(m) if fmt == "png" else _raw(m) for m in msgs]
    if any(p is None for p in payloads):
        return None
    return np.asarray(stamps, dtype=float), payloads, fmt


def _timestamp(text: str) -> float | None:
    for pair in text.split(";"):
        key, _, value = pair.partition("=")
        if key.strip() == "timestamp":
            stamp = float(value)
            return stamp if np.isfinite(stamp) else None
    return None


def _png(msg) -> bytes | None:
    if not msg.format.startswith("16UC1") or "compressedDepth png" not in msg.format:
        return None
    data = bytes(msg.data)
    return data[_HEADER:] if data[_HEADER:_HEADER + 8] == _PNG else None


def _raw(msg) -> np.ndarray | None:
    if msg.encoding not in ("16UC1", "mono16") or msg.step != 2 * msg.width:
        return None
    img = np.frombuffer(bytes(msg.data), dtype=">u2" if msg.is_bigendian else "<u2")
    return img.reshape(msg.height, msg.width).astype(np.uint16)


__all__ = ["check_complete", "depth_payloads", "stream_topic"]
