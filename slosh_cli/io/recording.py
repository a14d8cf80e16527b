"""Depth recordings: reading the three supported layouts, writing the project's own.

1. Project folder (written by ``slosh synth``)::

       intrinsics.json   Open3D PinholeCameraIntrinsic JSON: width, height,
                         intrinsic_matrix (9 numbers, column-major [fx,0,0, 0,fy,0, cx,cy,1])
       frames.csv        header "t,file": capture time (s), path of a 16-bit PNG relative to the folder
       recording.yaml    optional: depth_scale (units per metre, default 1000),
                         roi: {circle: [cx, cy, r]} (pixels), container: {radius: m, fill: m}, source

2. TUM RGB-D folder: ``depth.txt`` with "timestamp filename" lines (``#`` comments), 16-bit PNGs,
   depth scale 5000; intrinsics from ``--intrinsics FILE`` or an ``intrinsics.json`` in the folder.

3. RealSense ``.bag`` (ROS 1) or ``.db3`` (ROS 2, rosbag2), read with librealsense's playback
   (:mod:`slosh_cli.io.realsense`).

Each opens as a frame source (:mod:`slosh_cli.io.frame_source`); which one is decided here, by
:func:`open_recording`, and nowhere else. Depth PNGs are decoded with
``cv2.imread(..., cv2.IMREAD_UNCHANGED)``; an image that is not 16-bit single-channel is an
error; an unreadable one is reported as ``None`` (skipped and counted).
"""

from __future__ import annotations

import contextlib
import math
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from slosh_cli.core.identify.camera import Intrinsics
from slosh_cli.errors import InputError, shown
from slosh_cli.io.csv_table import parse_number
from slosh_cli.io.frame_source import (
    DEPTH_SCALE_RANGE,
    FrameSource,
    PngFrames,
    ordered_frames,
    read_depth_png,
)
from slosh_cli.io.input_file import read_text, require_regular
from slosh_cli.io.intrinsics_file import intrinsics_json, read_intrinsics
from slosh_cli.io.yaml_doc import dump_yaml, finite_number, read_yaml




# ----------------------------------------------------------------------------- PNG frames
def encode_depth_png(img: np.ndarray) -> bytes:
    import cv2

    ok, buf = cv2.imencode(".png", np.ascontiguousarray(img, dtype=np.uint16))
    if not ok:  # pragma: no cover
        raise InputError("PNG encoding failed")
    return buf.tobytes()


# ----------------------------------------------------------------------------- layouts
def _yaml(path: Path) -> dict:
    _, doc = read_yaml(path, "recording.yaml")
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise InputError("recording.yaml must be a mapping", path=str(path))
    return doc


def _roi_from_yaml(doc: dict, path: str) -> tuple[float, float, float] | None:
    roi = doc.get("roi")
    if roi is None:
        return None
    circle = roi.get("circle") if isinstance(roi, dict) else None
    if (not isinstance(circle, list) or len(circle) != 3
            or not all(finite_number(x) is not None for x in circle)):
        raise InputError("roi must be {circle: [cx, cy, r]} in pixels", path=path, field="roi")
    if circle[2] <= 0:
        raise InputError(f"roi radius must be > 0 pixels, got {circle[2]}", path=path, field="roi")
    return float(circle[0]), float(circle[1]), float(circle[2])


def _container_from_yaml(doc: dict, path: str) -> dict[str, float] | None:
    cont = doc.get("container")
    if cont is None:
        return None
    if not isinstance(cont, dict) or not all(
            (finite_number(cont.get(k)) or 0) > 0 for k in ("radius", "fill")):
        raise InputError("container must be {radius: m, fill: m} with both > 0", path=path,
                         field="container")
    return {"radius": float(cont["radius"]), "fill": float(cont["fill"])}


def _open_folder(root: Path, intrinsics: str | None, depth_scale: float | None) -> PngFrames:
    meta = _yaml(root / "recording.yaml") if (root / "recording.yaml").is_file() else {}
    ypath = str(root / "recording.yaml")
    kpath = intrinsics or str(root / "intrinsics.json")
    if intrinsics is None and not (root / "intrinsics.json").is_file():
        raise InputError("missing intrinsics: no intrinsics.json in the recording folder and no "
                         "--intrinsics FILE given", path=str(root))
    k = read_intrinsics(kpath)
    table_path = root / "frames.csv"
    t_arr, files, dropped = _listed_frames(_frames_csv_rows(table_path), table_path, root, "t")
    scale = depth_scale if depth_scale is not None else meta.get("depth_scale", 1000.0)
    lo, hi = DEPTH_SCALE_RANGE
    if not lo <= (finite_number(scale) or 0) <= hi:
        raise InputError(f"depth_scale must be a number of depth units per metre in {lo:g} to "
                         f"{hi:g} (1000: mm), got {shown(scale)}", path=ypath, field="depth_scale")
    return PngFrames("folder", str(root), k, float(scale), t_arr, files,
                     _roi_from_yaml(meta, ypath), _container_from_yaml(meta, ypath), meta,
                     out_of_order=dropped)


def _frames_csv_rows(table_path: Path):
    """(line, time cell, file cell) of a project folder's frames.csv (header ``t,file``)."""
    header = False
    for lineno, raw in enumerate(read_text(table_path, "frames.csv").splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = [_unquoted(c.strip()) for c in line.split(",")]
        if not header:
            if cells != ["t", "file"]:
                raise InputError(f"header must be 't,file', got '{shown(line)}'", path=str(table_path),
                                 line=lineno)
            header = True
            continue
        if len(cells) != 2:
            raise InputError("expected 2 values: t,file", path=str(table_path), line=lineno)
        yield lineno, cells[0], cells[1]


def _unquoted(cell: str) -> str:
    """A CSV cell without the double quotes a spreadsheet puts around it (``"depth/0.png"``)."""
    return cell[1:-1].strip() if len(cell) >= 2 and cell[0] == cell[-1] == '"' else cell


def _depth_txt_rows(listing: Path):
    """(line, time cell, file cell) of a TUM RGB-D depth.txt (``timestamp filename`` per line)."""
    for lineno, raw in enumerate(read_text(listing, "depth.txt").splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.split()
        if len(parts) < 2:
            raise InputError("expected 'timestamp filename'", path=str(listing), line=lineno)
        yield lineno, parts[0], parts[1]


def _listed_frames(rows, listing: Path, root: Path, field: str
                   ) -> tuple[np.ndarray, list[str], tuple[int, str]]:
    """Timestamps (s) and frame paths from (line, time cell, file cell) rows, in time order, and
    the frames dropped for their timestamps (``frame_source.ordered_frames``); InputError naming
    the line if a timestamp is bad, none is listed or too many are out of order."""
    t, files, lines, found = [], [], [], 0
    for lineno, t_cell, f_cell in rows:
        t.append(_timestamp(t_cell, listing, lineno, field))
        frame = str(root / f_cell)
        # a missing or corrupt frame is skipped and counted later; a FIFO would block the decoder
        found += require_regular(frame, "frame", str(listing), lineno, missing_ok=True) is not None
        files.append(frame)
        lines.append(lineno)
    if not t:
        raise InputError("no frames listed", path=str(listing))
    if not found:
        raise InputError(f"none of the {len(files)} listed frame files exists (the first: "
                         f"'{shown(files[0], 200)}'; paths are relative to the recording folder)",
                         path=str(listing), line=lines[0])
    t_arr = np.array(t)
    keep, dropped = ordered_frames(t_arr, str(listing), lines, field)
    return t_arr[keep], [files[i] for i in keep], dropped


def _timestamp(cell: str, path: Path, lineno: int, field: str) -> float:
    """A frame timestamp (s) from a listing cell; InputError naming the line if not finite."""
    tv = parse_number(cell)
    if tv is None:
        raise InputError(f"'{shown(cell)}' is not a timestamp (a number of seconds)", path=str(path),
                         line=lineno, field=field)
    if not math.isfinite(tv):
        raise InputError("timestamp is not finite", path=str(path), line=lineno, field=field)
    return tv


def _open_tum(root: Path, intrinsics: str | None, depth_scale: float | None) -> PngFrames:
    if intrinsics is None:
        if not (root / "intrinsics.json").is_file():
            raise InputError("missing intrinsics: a TUM RGB-D folder needs --intrinsics FILE (Open3D "
                             "PinholeCameraIntrinsic JSON) or an intrinsics.json in the folder",
                             path=str(root))
        intrinsics = str(root / "intrinsics.json")
    k = read_intrinsics(intrinsics)
    listing = root / "depth.txt"
    t_arr, files, dropped = _listed_frames(_depth_txt_rows(listing), listing, root, "timestamp")
    scale = 5000.0 if depth_scale is None else float(depth_scale)
    return PngFrames("tum", str(root), k, scale, t_arr, files, meta={"source": "TUM RGB-D"},
                     out_of_order=dropped)


def open_recording(path: str | Path, intrinsics: str | None = None,
                   depth_scale: float | None = None, stream_index: int | None = None
                   ) -> FrameSource:
    """Open a recording in any of the supported formats as a frame source. ``intrinsics`` (an
    Open3D PinholeCameraIntrinsic JSON file) and ``depth_scale`` (units per metre) override the
    recording's own; ``stream_index`` chooses among a RealSense recording's depth streams."""
    root = Path(path)
    if depth_scale is not None and not depth_scale > 0:
        raise InputError(f"depth scale must be > 0 units per metre, got {depth_scale}",
                         field="--depth-scale")
    if not root.exists():
        raise InputError("recording not found", path=str(root))
    if root.is_file() and root.suffix.lower() in (".bag", ".db3"):
        from slosh_cli.io.realsense import read_realsense

        return read_realsense(root, intrinsics, depth_scale, stream_index)
    if stream_index is not None:
        raise InputError("--stream-index applies to RealSense recordings (.bag, .db3) only",
                         path=str(root), field="--stream-index")
    if root.is_dir():
        if (root / "frames.csv").is_file():
            return _open_folder(root, intrinsics, depth_scale)
        if (root / "depth.txt").is_file():
            return _open_tum(root, intrinsics, depth_scale)
        raise InputError("not a recording: expected frames.csv (project layout) or depth.txt "
                         "(TUM RGB-D) in the folder, or a RealSense .bag or .db3 file",
                         path=str(root))
    raise InputError("not a recording: expected a folder (frames.csv or depth.txt) or a "
                     "RealSense .bag or .db3 file", path=str(root))


# ----------------------------------------------------------------------------- writing
def write_recording(out_dir: str | Path, intrinsics: Intrinsics,
                    frames: Iterable[tuple[float, np.ndarray]], meta: dict[str, Any]) -> int:
    """Write a project-layout recording into ``out_dir`` (which must not exist or be empty):
    filled in a temporary folder beside it, which replaces it when the command has succeeded
    (io/outputs.py). Returns the number of frames."""
    from slosh_cli.io import outputs

    with contextlib.ExitStack() as stack:
        run = outputs.current() or stack.enter_context(outputs.run())
        tmp = run.stage_folder(out_dir)
        try:
            return _fill_recording(tmp, intrinsics, frames, meta)
        except OSError as exc:
            raise InputError(f"cannot write: {exc.strerror or exc}", path=str(out_dir)) from exc


def _fill_recording(tmp: Path, intrinsics: Intrinsics, frames: Iterable[tuple[float, np.ndarray]],
                    meta: dict[str, Any]) -> int:
    (tmp / "depth").mkdir()
    rows = ["t,file"]
    n = 0
    for t, img in frames:
        name = f"depth/{n:06d}.png"
        (tmp / name).write_bytes(encode_depth_png(img))
        rows.append(f"{t:.6f},{name}")
        n += 1
    (tmp / "frames.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    (tmp / "intrinsics.json").write_text(intrinsics_json(intrinsics), encoding="utf-8")
    header = "# slosh recording metadata (depth_scale: units per metre; roi in pixels; m)\n"
    (tmp / "recording.yaml").write_text(header + dump_yaml(meta),
                                        encoding="utf-8")
    return n

__all__ = ["open_recording", "read_depth_png", "read_intrinsics", "write_recording",
           "encode_depth_png", "intrinsics_json"]
