"""slosh identify on RealSense recordings written by librealsense's own recorder from a software
device: ROS 1 .bag (fixtures written once by pyrealsense2 2.57, scripts/make_realsense_fixtures.sh)
and rosbag2 .db3 (written here by the installed pyrealsense2), depth only or with colour; the
frames' capture timestamps, intrinsics and depth scale; bad input."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from slosh_cli.core.synth.render import SynthConfig, prepare
from slosh_cli.io.alpha_csv import read_alpha_csv

rs = pytest.importorskip("pyrealsense2")

W, XI = 22.7, 0.02
DATA = Path(__file__).parent / "data" / "realsense"
# the fixtures' render (scripts/make_realsense_fixtures.sh)
FIXTURE = SynthConfig(omega_n=W, xi=XI, duration=3.5, distance=0.9, seed=5)
CROP = ["--crop", "234,178,44,56"]


def run(*args):
    from click.testing import CliRunner

    from slosh_cli.cli.main import main

    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def identify(path, *extra):
    r = run("identify", path, "--json", "--quiet", "--jobs", 1, *extra)
    assert r.exit_code == 0, r.stderr
    return json.loads(r.stdout)


@pytest.fixture(scope="module")
def db3(tmp_path_factory):
    """The fixtures' render as a .db3 (depth only), and the same render as a folder."""
    d = tmp_path_factory.mktemp("rs")
    common = ["--omega-n", W, "--xi", XI, "--duration", 3.5, "--distance", 0.9, *CROP,
              "--seed", 5, "--quiet"]
    r = run("synth", d / "rec.db3", *common)
    assert r.exit_code == 0, r.stderr
    r = run("synth", d / "folder", *common)
    assert r.exit_code == 0, r.stderr
    return d / "rec.db3", d / "folder"


@pytest.mark.parametrize("name", ["synth_depth.bag", "synth_depth_colour.bag"])
def test_bag_from_librealsense_recorder(name, tmp_path):
    """A legacy .bag, depth only (which Open3D's reader refuses) or with a colour stream: the
    truth within 0.5 % (omega_n) and 15 % (xi) on 3.5 s, the frames' own timestamps."""
    alpha = tmp_path / "a.csv"
    s = identify(DATA / name, "--alpha-out", alpha)
    assert s["format"] == "bag"
    assert s["omega_n"] == pytest.approx(W, rel=0.005)
    assert s["xi"] == pytest.approx(XI, rel=0.15)
    scene = prepare(FIXTURE)
    assert s["frames_total"] == s["frames_with_plane"] == len(scene.t)
    # the capture times of the render (jittered, frames dropped), not a playback clock
    t = read_alpha_csv(alpha).t
    assert np.abs(t - (scene.t - scene.t[0])).max() < 2e-6


def test_db3_matches_the_folder(db3):
    """The same frames as a .db3 written by librealsense and as a folder of PNGs identify the
    same (timestamps to 1 us, depth scale from the sensor's depth units)."""
    rec, folder = db3
    a, b = identify(rec), identify(folder)
    assert a["format"] == "db3" and b["format"] == "folder"
    assert a["omega_n"] == pytest.approx(b["omega_n"], rel=1e-5)
    assert a["xi"] == pytest.approx(b["xi"], rel=1e-4)
    assert a["frames_total"] == b["frames_total"] and a["roi"] == b["roi"]
    assert a["omega_n"] == pytest.approx(W, rel=0.005) and a["xi"] == pytest.approx(XI, rel=0.15)


def test_db3_with_colour(tmp_path):
    out = tmp_path / "c.db3"
    r = run("synth", out, "--omega-n", W, "--xi", XI, "--duration", 3.5, "--distance", 0.9, *CROP,
            "--seed", 5, "--with-colour", "--quiet")
    assert r.exit_code == 0, r.stderr
    s = identify(out)
    assert s["omega_n"] == pytest.approx(W, rel=0.005)


def test_json_stdout_is_one_object(db3):
    """Nothing from librealsense on stdout (checked at the file-descriptor level)."""
    p = subprocess.run([sys.executable, "-m", "slosh_cli", "identify", str(db3[0]), "--json",
                        "--quiet", "--jobs", "1"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["format"] == "db3"
    assert p.stderr == ""


def _two_depth_streams(path: Path, frames: list[np.ndarray], t: np.ndarray) -> None:
    """A .db3 with two depth streams: index 0 a flat, still surface, index 1 ``frames``."""
    h, w = frames[0].shape
    dev = rs.software_device()
    sensor = dev.add_sensor("Stereo Module")
    sensor.add_read_only_option(rs.option.depth_units, 0.001)
    profiles = []
    for index in (0, 1):
        k = rs.intrinsics()
        k.width, k.height, k.fx, k.fy = w, h, 365.0, 365.0
        k.ppx, k.ppy, k.model, k.coeffs = 21.5, 27.5, rs.distortion.none, [0.0] * 5
        vs = rs.video_stream()
        vs.type, vs.fmt, vs.index, vs.uid = rs.stream.depth, rs.format.z16, index, index
        vs.width, vs.height, vs.fps, vs.bpp, vs.intrinsics = w, h, 30, 2, k
        profiles.append(sensor.add_video_stream(vs).as_video_stream_profile())
    recorder = rs.recorder(str(path), dev)
    sensor.open(profiles)
    sensor.start(rs.frame_queue(4))
    for i, img in enumerate(frames):
        for p, data in zip(profiles, (np.full_like(img, 900), img)):
            f = rs.software_video_frame()
            f.pixels, f.bpp, f.stride = data, 2, w * 2
            f.timestamp, f.domain = 1e3 * t[i], rs.timestamp_domain.global_time
            f.frame_number, f.profile = i, p
            sensor.on_video_frame(f)
    sensor.stop()
    sensor.close()
    del recorder


@pytest.fixture(scope="module")
def two_streams(db3, tmp_path_factory):
    """The fixtures' render as depth stream 1 of a .db3 beside a still stream 0."""
    if not hasattr(rs, "software_device"):
        pytest.skip("needs a software device")
    from slosh_cli.io.recording import open_recording

    src = open_recording(db3[1])
    out = tmp_path_factory.mktemp("two") / "two.db3"
    try:
        _two_depth_streams(out, [src.read(i) for i in range(len(src))], src.t)
    except RuntimeError as exc:   # pragma: no cover - a recorder that writes .bag only
        pytest.skip(f"this pyrealsense2 cannot record .db3: {exc}")
    return out


def test_stream_index(two_streams):
    out = two_streams
    r = run("identify", out, "--json")
    assert r.exit_code == 2 and "2 depth streams" in r.stderr and "--stream-index" in r.stderr
    s = identify(out, "--stream-index", 1)
    assert s["omega_n"] == pytest.approx(W, rel=0.005)
    r = run("identify", out, "--stream-index", 7)
    assert r.exit_code == 2 and "no depth stream with index 7" in r.stderr


def test_bad_realsense_files(tmp_path):
    bad = tmp_path / "x.db3"
    bad.write_bytes(b"not a database")
    r = run("identify", bad, "--json")
    assert r.exit_code == 2 and "cannot open RealSense .db3" in r.stderr and r.stdout == ""
    r = run("identify", DATA / "synth_depth.bag", "--depth-scale", -1)
    assert r.exit_code == 2 and "'--depth-scale': -1 is out of range" in r.stderr


@pytest.mark.parametrize("keep_topics, drop_topic, named", [
    # only /file_version left: librealsense crashed (segmentation fault) on opening it
    ("name = '/file_version'", None, "/device_0/info"),
    # a stream's description gone: librealsense hung on opening it
    (None, "/device_0/sensor_0/Depth_0/info", "/device_0/sensor_0/Depth_0/info"),
    # an option's value gone (its description kept): librealsense hung
    (None, "/device_0/sensor_0/option/Depth_Units/value", "Depth_Units/value"),
])
def test_incomplete_db3_is_refused_before_librealsense_opens_it(db3, tmp_path, keep_topics,
                                                                  drop_topic, named):
    """A .db3 missing the description messages librealsense reads when it opens a file is one
    error line (exit 2) naming what is missing, never a crash or a hang of the process."""
    import shutil
    import sqlite3

    bad = tmp_path / "cut.db3"
    shutil.copy(db3[0], bad)
    con = sqlite3.connect(bad)
    if keep_topics:
        con.execute(f"DELETE FROM messages WHERE topic_id NOT IN "
                    f"(SELECT id FROM topics WHERE {keep_topics})")
    else:
        con.execute("DELETE FROM messages WHERE topic_id IN (SELECT id FROM topics WHERE name = ?)",
                    (drop_topic,))
        con.execute("DELETE FROM topics WHERE name = ?", (drop_topic,))
    con.commit()
    con.close()
    before = bad.read_bytes()
    p = subprocess.run([sys.executable, "-m", "slosh_cli", "identify", str(bad), "--json"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "not a complete RealSense recording" in lines[0], p.stderr
    assert named in lines[0] and str(bad) in lines[0] and p.stdout == ""
    assert bad.read_bytes() == before


def test_db3_without_a_frame_says_so(db3, tmp_path):
    """A .db3 whose recorder was stopped before the first frame (its depth stream described, no
    frame, no device description) was called 'not a complete RealSense recording'."""
    import shutil
    import sqlite3

    bad = tmp_path / "empty.db3"
    shutil.copy(db3[0], bad)
    con = sqlite3.connect(bad)
    con.execute("DELETE FROM messages WHERE topic_id NOT IN (SELECT id FROM topics WHERE "
                "name = '/file_version' OR name LIKE '%/Depth_0/info')")
    con.commit()
    con.close()
    r = run("identify", bad, "--json")
    assert r.exit_code == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "holds no depth frame" in lines[0] and str(bad) in lines[0]


def test_stream_index_on_a_folder(db3):
    r = run("identify", db3[1], "--stream-index", 0)
    assert r.exit_code == 2 and "RealSense recordings" in r.stderr


def test_without_pyrealsense2(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyrealsense2", None)
    r = run("identify", DATA / "synth_depth.bag", "--json")
    assert r.exit_code == 2 and "needs pyrealsense2" in r.stderr
    assert "pip install pyrealsense2" in r.stderr and r.stdout == ""


def test_colour_only_recording(tmp_path):
    out = tmp_path / "colour.db3"
    dev = rs.software_device()
    cam = dev.add_sensor("RGB Camera")
    vs = rs.video_stream()
    vs.type, vs.fmt, vs.index, vs.uid = rs.stream.color, rs.format.rgb8, 0, 0
    vs.width, vs.height, vs.fps, vs.bpp = 16, 12, 30, 3
    k = rs.intrinsics()
    k.width, k.height, k.fx, k.fy, k.ppx, k.ppy = 16, 12, 20.0, 20.0, 8.0, 6.0
    k.model, k.coeffs = rs.distortion.none, [0.0] * 5
    vs.intrinsics = k
    profile = cam.add_video_stream(vs).as_video_stream_profile()
    try:
        recorder = rs.recorder(str(out), dev)
    except RuntimeError as exc:   # pragma: no cover - a recorder that writes .bag only
        pytest.skip(f"this pyrealsense2 cannot record .db3: {exc}")
    cam.open(profile)
    cam.start(rs.frame_queue(4))
    f = rs.software_video_frame()
    f.pixels, f.bpp, f.stride = np.zeros((12, 16, 3), np.uint8), 3, 48
    f.timestamp, f.domain, f.frame_number, f.profile = 1.0, rs.timestamp_domain.global_time, 0, \
        profile
    cam.on_video_frame(f)
    cam.stop()
    cam.close()
    del recorder
    r = run("identify", out)
    assert r.exit_code == 2 and "holds no z16 depth stream (it has: color rgb8)" in r.stderr


def test_synth_realsense_options(tmp_path):
    r = run("synth", tmp_path / "a.db3", "--omega-n", W, "--xi", XI, "--duration", 0.2,
            "--with-roi")
    assert r.exit_code == 2 and "--with-roi needs a folder recording" in r.stderr
    r = run("synth", tmp_path / "b", "--omega-n", W, "--xi", XI, "--duration", 0.2,
            "--with-colour")
    assert r.exit_code == 2 and "RealSense output" in r.stderr
    assert not (tmp_path / "a.db3").exists() and not (tmp_path / "b").exists()
    bag = tmp_path / "c.bag"
    r = run("synth", bag, "--omega-n", W, "--xi", XI, "--duration", 0.2, *CROP, "--quiet")
    if r.exit_code == 0:          # pyrealsense2 2.57 or older: it records .bag
        from slosh_cli.io.recording import open_recording

        assert open_recording(bag).kind == "bag" and len(open_recording(bag)) >= 6
    else:                         # 2.58+: refused, nothing left behind
        assert "cannot record a .bag file" in r.stderr and "2.57 and earlier .bag" in r.stderr
        assert list(tmp_path.iterdir()) == []


def _played(path: Path, stream_index: int | None = None):
    """The recording as librealsense's own playback delivers it (the stored-frame shortcut of
    io/realsense_db3.py switched off)."""
    from unittest import mock

    from slosh_cli.io import realsense

    with mock.patch.object(realsense, "depth_payloads", lambda *a: None):
        return realsense.read_realsense(path, None, None, stream_index)


def _same_frames(a, b) -> None:
    assert len(a) == len(b) and a.intrinsics == b.intrinsics and a.depth_scale == b.depth_scale
    np.testing.assert_array_equal(a.t, b.t)
    for i in range(len(a)):
        np.testing.assert_array_equal(a.read(i), b.read(i))
        np.testing.assert_array_equal(a.read_window(i, (5, 30, 3, 40)), b.read(i)[5:30, 3:40])


def test_db3_stored_frames_are_the_playbacks(db3, tmp_path):
    """The .db3's frames as stored (PNG payloads, the timestamps librealsense stored beside
    them) are exactly what librealsense's playback delivers: every pixel, every timestamp; also
    with a colour stream beside them."""
    from slosh_cli.io.frame_source import PngBlobFrames
    from slosh_cli.io.realsense import read_realsense

    stored = read_realsense(db3[0], None, None)
    assert isinstance(stored, PngBlobFrames)
    _same_frames(stored, _played(db3[0]))
    out = tmp_path / "c.db3"
    r = run("synth", out, "--omega-n", W, "--xi", XI, "--duration", 1.0, "--distance", 0.9,
            *CROP, "--seed", 6, "--with-colour", "--quiet")
    assert r.exit_code == 0, r.stderr
    _same_frames(read_realsense(out, None, None), _played(out))


def test_db3_stored_frames_of_a_second_depth_stream(two_streams):
    from slosh_cli.io.realsense import read_realsense

    for index in (0, 1):
        _same_frames(read_realsense(two_streams, None, None, index),
                     _played(two_streams, index))


def test_db3_laid_out_otherwise_is_played_back(db3, tmp_path):
    """A .db3 whose depth topic is not where librealsense 2.58 puts it: depth_payloads says
    None (the caller then plays it back)."""
    import shutil
    import sqlite3

    from slosh_cli.io.realsense_db3 import depth_payloads

    assert depth_payloads(db3[0], 0, 0) is not None
    moved = tmp_path / "moved.db3"
    shutil.copy(db3[0], moved)
    con = sqlite3.connect(moved)
    con.execute("UPDATE topics SET name = name || '_x' WHERE name LIKE '%compressedDepth'")
    con.commit()
    con.close()
    assert depth_payloads(moved, 0, 0) is None
    assert depth_payloads(db3[0], 3, 0) is None
    assert depth_payloads(tmp_path / "missing.db3", 0, 0) is None


def _edit_db3(src: Path, dst: Path, topic_suffix: str, edit) -> None:
    """A copy of ``src`` whose messages on the topic ending in ``topic_suffix`` are replaced by
    ``edit(index, message)`` (deserialised and serialised with rosbags' typestore)."""
    import shutil
    import sqlite3

    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    shutil.copy(src, dst)
    con = sqlite3.connect(dst)
    (tid, kind), = con.execute("SELECT id, type FROM topics WHERE name LIKE ?",
                               (f"%{topic_suffix}",)).fetchall()
    rows = con.execute("SELECT id, data FROM messages WHERE topic_id = ? ORDER BY timestamp, id",
                       (tid,)).fetchall()
    for i, (mid, data) in enumerate(rows):
        msg = edit(i, ts.deserialize_cdr(data, kind))
        con.execute("UPDATE messages SET data = ? WHERE id = ?",
                    (bytes(ts.serialize_cdr(msg, kind)), mid))
    con.commit()
    con.close()


def test_db3_stored_frames_hostile(db3, tmp_path):
    """Stored frames that are not what librealsense wrote: a corrupt PNG payload is a frame
    skipped and counted; a repeated capture timestamp is one error line naming the file (exit
    2), as the playback reports it."""
    from dataclasses import replace

    import numpy as np_

    def corrupt(i, msg):
        if i != 20:
            return msg
        data = np_.array(msg.data, copy=True)
        data[60:200] ^= 0xFF                       # inside the PNG's deflate stream
        return replace(msg, data=data)

    bad_png = tmp_path / "png.db3"
    _edit_db3(db3[0], bad_png, "compressedDepth", corrupt)
    s = identify(bad_png)
    assert s["frames_unreadable"] == 1 and s["frames_total"] == identify(db3[0])["frames_total"]

    def repeat(i, msg):
        if i == 10:   # frame 11 takes frame 10's capture time
            prev = _STAMPS[9]
            return replace(msg, data=msg.data.replace(_stamp(msg.data), prev))
        _STAMPS.append(_stamp(msg.data))
        return msg

    _STAMPS: list[str] = []
    bad_t = tmp_path / "t.db3"
    _edit_db3(db3[0], bad_t, "image/metadata", repeat)
    r = run("identify", bad_t, "--json", "--jobs", 1)
    assert r.exit_code == 0, r.stderr   # the repeated frame dropped, counted and named
    s_t = json.loads(r.stdout)
    assert s_t["frames_out_of_order"] == 1 and s_t["frames_total"] == s["frames_total"]
    assert "(the first: frame 11)" in r.stderr and str(bad_t) in r.stderr


def _stamp(text: str) -> str:
    return next(p for p in text.split(";") if p.startswith("timestamp="))


def test_db3_stored_frames_review_cases(db3, tmp_path):
    """(In process: ``--jobs 1``, as the other tests here, since librealsense's threads are
    running in this process and the ROI helper is forked; slosh itself forks it first.)
    Found by review: messages rosbags cannot deserialise (e.g. a newer writer's zstd
    compression) fall back to librealsense's playback instead of an internal error; a '#' in
    the path is part of the file name (read-only, nothing created beside it); a timestamp that
    is not a number is one error line (exit 2); a payload whose PNG header claims another size
    than the stream's is one error line, not an allocation."""
    import shutil
    import sqlite3
    from dataclasses import replace

    from slosh_cli.io.realsense_db3 import depth_payloads

    # a message cut short: rosbags' SerdeError -> None -> playback (which then reports it)
    cut = tmp_path / "cut.db3"
    shutil.copy(db3[0], cut)
    con = sqlite3.connect(cut)
    (tid,), = con.execute("SELECT id FROM topics WHERE name LIKE '%compressedDepth'").fetchall()
    (mid,), = con.execute("SELECT min(id) FROM messages WHERE topic_id = ?", (tid,)).fetchall()
    con.execute("UPDATE messages SET data = ? WHERE id = ?", (b"\x00\x01\x00\x00\x05", mid))
    con.commit()
    con.close()
    assert depth_payloads(cut, 0, 0) is None
    r = run("identify", cut, "--json", "--jobs", 1)
    assert r.exit_code in (0, 2) and "internal error" not in r.stderr

    # '#' in a folder name
    odd = tmp_path / "a#b"
    odd.mkdir()
    shutil.copy(db3[0], odd / "r.db3")
    assert depth_payloads(odd / "r.db3", 0, 0) is not None
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["a#b", "cut.db3"])

    def nan_at(i, msg):
        return replace(msg, data=msg.data.replace(_stamp(msg.data), "timestamp=nan")) \
            if i == 7 else msg

    bad_t = tmp_path / "nan.db3"
    _edit_db3(db3[0], bad_t, "image/metadata", nan_at)
    r = run("identify", bad_t, "--json", "--jobs", 1)
    # the stored frames refuse it; librealsense's playback then gives what it gives, never a
    # NaN timestamp accepted silently
    assert r.exit_code in (0, 2) and "internal error" not in r.stderr
    if r.exit_code == 0:
        assert json.loads(r.stdout)["frames_total"] == identify(db3[0])["frames_total"]

    def huge(i, msg):
        if i != 3:
            return msg
        data = np.array(msg.data, copy=True)
        data[12 + 16:12 + 24] = np.frombuffer((40000).to_bytes(4, "big") * 2, dtype=np.uint8)
        return replace(msg, data=data)

    big = tmp_path / "big.db3"
    _edit_db3(db3[0], big, "compressedDepth", huge)
    r = run("identify", big, "--json", "--jobs", 1)
    assert r.exit_code == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "40000x40000" in lines[0] and "intrinsics" in lines[0]


def test_nan_timestamps_in_a_folder_are_an_input_error(tmp_path):
    from slosh_cli.io.frame_source import ordered_frames
    from slosh_cli.errors import InputError

    with pytest.raises(InputError, match="not a number"):
        ordered_frames(np.array([0.0, 0.1, np.nan, 0.3]), "x.csv", [2, 3, 4, 5], "t")
    with pytest.raises(InputError, match="not a number"):
        ordered_frames(np.array([0.0, np.inf]), "x.db3", None, "timestamp")


def test_frames_out_of_time_order_are_dropped_up_to_a_share():
    """A frame not after every earlier one is dropped (a repeat, a stamp 1 ms back; one far
    ahead is dropped alone), up to max(2, 1 %) of them; more is refused."""
    from slosh_cli.errors import InputError
    from slosh_cli.io.frame_source import ordered_frames

    t = np.arange(100) / 30.0
    rep = t.copy()
    rep[40] = rep[39]                     # delivered twice
    back = t.copy()
    back[60] = back[59] - 1e-3            # a clock corrected by 1 ms
    for bad, k in ((rep, 40), (back, 60)):
        keep, (n, first) = ordered_frames(bad, "x.db3", None, "timestamp")
        assert n == 1 and first == f"frame {k + 1}" and k not in keep and keep.size == 99
    two = t.copy()
    two[[10, 70]] = two[[9, 69]]
    keep, (n, first) = ordered_frames(two, "x.csv", range(2, 102), "t")
    assert n == 2 and first == "line 12"
    ahead = t.copy()
    ahead[50] = t[53] + 1e-4              # it alone is dropped, not the 3 frames it hides
    keep, (n, first) = ordered_frames(ahead, "x.csv", range(2, 102), "t")
    assert n == 1 and first == "line 52" and 50 not in keep
    three = t.copy()
    three[[10, 20, 30]] = three[[9, 19, 29]]   # 3 repeats of 100: a broken clock
    with pytest.raises(InputError, match="3 of 100 frames") as exc:
        ordered_frames(three, "x.csv", range(2, 102), "t")
    assert exc.value.line == 12
    long = np.arange(1000) / 30.0
    long[100:110] = long[99]              # 10 of 1000: 1 %
    assert ordered_frames(long, "x.db3", None, "timestamp")[1][0] == 10
    keep, _ = ordered_frames(t, "x.db3", None, "timestamp")
    assert keep.size == 100


def test_depth_units_outside_any_camera_are_refused(tmp_path):
    # a .db3 whose depth sensor says 1e30 m per unit: every depth out of range, and the message
    # was "could not find the liquid surface"; the folder's depth_scale was range-checked already
    from slosh_cli.core.identify.camera import Intrinsics
    from slosh_cli.io.realsense import write_realsense

    k = Intrinsics(64, 48, 60.0, 60.0, 32.0, 24.0)
    frames = [(i / 30, np.full((48, 64), 800, np.uint16)) for i in range(10)]
    p = tmp_path / "u.db3"
    write_realsense(p, k, frames, depth_scale=1e-30, fps=30)
    r = run("identify", str(p), "--quiet")
    assert r.exit_code == 2, r.output
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith(f"error: {p}, field 'depth_units'") and "--depth-scale" in line, line


def test_one_frame_stamped_far_ahead_is_dropped_alone():
    """A first frame stamped 100 s ahead hid every frame after it (all refused, naming frame
    2); the most frames in time order are kept instead."""
    from slosh_cli.io.frame_source import ordered_frames

    t = np.arange(200) / 30.0
    t[0] = 100.0
    keep, (n, first) = ordered_frames(t, "x.db3", None, "timestamp")
    assert n == 1 and first == "frame 1" and keep[0] == 1 and keep.size == 199
