"""Depth frames whose PNG is damaged but of the right size: skipped and counted as unreadable,
without a word from libpng. libpng (OpenCV's PNG decoder) writes its errors to file descriptor 2
itself, past Python's ``sys.stderr``, so only a subprocess shows them; the check that keeps it
silent is :func:`slosh_cli.io.png_rows.intact`, made before OpenCV decodes a frame whole."""

import json
import os
import shutil
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "data" / "sample_recording"
# spread over the record: the shake, the decay, the reference frames near the end (decoded
# whole) and the others (their band decoded first: io/frame_fit.py)
CORRUPT = (3, 30, 60, 120, 180, 250, 290, 295)


def _chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    out, pos = [], 8
    while pos < len(data):
        length, kind = struct.unpack_from(">I4s", data, pos)
        out.append((kind, data[pos + 8:pos + 8 + length]))
        pos += 12 + length
    return out


def _png(chunks: list[tuple[bytes, bytes]]) -> bytes:
    return b"\x89PNG\r\n\x1a\n" + b"".join(
        struct.pack(">I", len(p)) + k + p + struct.pack(">I", zlib.crc32(k + p)) for k, p in chunks)


def _with_idat(data: bytes, stream: bytes) -> bytes:
    """``data`` with its pixel stream replaced by ``stream``, cut into IDAT chunks of the
    lengths ``data`` has (the rest in the last one), their CRCs recomputed."""
    cs = _chunks(data)
    at = [i for i, (k, _) in enumerate(cs) if k == b"IDAT"]
    out, pos = list(cs), 0
    for j, i in enumerate(at):
        end = pos + len(cs[i][1]) if j + 1 < len(at) else len(stream)
        out[i] = (b"IDAT", stream[pos:end])
        pos = end
    return _png(out)


def corrupt_idat(data: bytes, seed: int) -> bytes:
    """The PNG file ``data`` with bytes of its deflate stream overwritten so that inflating it
    fails; the signature, the size, the chunks' lengths and CRCs all still valid."""
    stream = b"".join(p for k, p in _chunks(data) if k == b"IDAT")
    rows = 4 * (1 + 2 * int.from_bytes(data[16:20], "big"))    # the first 4 rows' bytes
    rng = np.random.default_rng(seed)
    for _ in range(100):
        z = bytearray(stream)
        at = int(rng.integers(2, 40))
        z[at:at + 16] = rng.integers(0, 256, 16, dtype=np.uint8).tobytes()
        try:   # broken within the first rows: also for a run that inflates the ROI's rows only
            zlib.decompressobj().decompress(bytes(z), rows)
        except zlib.error:
            return _with_idat(data, bytes(z))
    raise AssertionError("no corruption found that breaks the deflate stream")


def identify(rec: Path, *extra: str) -> tuple[subprocess.CompletedProcess, dict]:
    out = subprocess.run([sys.executable, "-m", "slosh_cli", "identify", str(rec), "--json",
                          "--quiet", *extra], capture_output=True, text=True, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    return out, (json.loads(out.stdout) if out.returncode == 0 else {})


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    """(the sample recording copied, the copy with the CORRUPT frames' IDAT broken)."""
    root = tmp_path_factory.mktemp("corrupt")
    clean, bad = root / "clean", root / "bad"
    shutil.copytree(SAMPLE, clean)
    shutil.copytree(SAMPLE, bad)
    files = sorted((bad / "depth").glob("*.png"))
    for i in CORRUPT:
        data = files[i].read_bytes()
        broken = corrupt_idat(data, seed=i)
        assert len(broken) == len(data) and broken[:24] == data[:24]
        files[i].write_bytes(broken)
    return clean, bad


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_corrupt_idat_frames_are_silent_and_counted(recordings, jobs):
    clean, bad = recordings
    ref, ref_s = identify(clean, "--jobs", jobs)
    assert ref.returncode == 0 and ref_s["frames_unreadable"] == 0, ref.stderr
    out, s = identify(bad, "--jobs", jobs)
    assert out.returncode == 0, out.stderr
    assert "libpng" not in out.stderr and out.stderr == "", out.stderr[:500]
    assert s["frames_total"] == ref_s["frames_total"]
    assert s["frames_unreadable"] == len(CORRUPT)
    assert s["reject_reasons"].get("unreadable or corrupt PNG") == len(CORRUPT)
    assert s["omega_n"] == pytest.approx(ref_s["omega_n"], rel=0.005)
    assert s["xi"] == pytest.approx(ref_s["xi"], rel=0.1)


def test_damaged_pngs_decode_to_none_silently(tmp_path):
    """Each kind of damage libpng reports (as an error or a warning) on fd 2: None from the
    decoder (the frame then counts as unreadable, in a folder or in a .db3, whose compressed
    depth messages are PNGs decoded by the same function), with nothing on stderr; the intact
    frame decodes as OpenCV decodes it."""
    data = sorted((SAMPLE / "depth").glob("*.png"))[10].read_bytes()
    stream = b"".join(p for k, p in _chunks(data) if k == b"IDAT")
    raw = zlib.decompress(stream)
    cases = {
        "idat": corrupt_idat(data, seed=1),
        "truncated": data[:len(data) // 2],
        "no_iend": data[:-12],
        "crc": data[:60] + bytes([data[60] ^ 0xFF]) + data[61:],      # in the first IDAT
        "adler32": _with_idat(data, stream[:-2] + bytes([stream[-2] ^ 0xFF]) + stream[-1:]),
        "short_stream": _with_idat(data, zlib.compress(raw[:-100])),
        "long_stream": _with_idat(data, zlib.compress(raw + b"\0" * 100)),
        "extra_data": _with_idat(data, stream + zlib.compress(b"x")),
        "filter_type": _with_idat(data, zlib.compress(b"\x07" + raw[1:])),
    }
    for name, blob in cases.items():
        (tmp_path / f"{name}.png").write_bytes(blob)
    (tmp_path / "intact.png").write_bytes(data)
    code = (
        "import sys, glob, os, cv2, numpy as np\n"
        "from slosh_cli.io.frame_source import decode_depth_png\n"
        "for f in sorted(glob.glob(os.path.join(sys.argv[1], '*.png'))):\n"
        "    data = open(f, 'rb').read()\n"
        "    img = decode_depth_png(data, f)\n"
        "    ok = (np.array_equal(img, cv2.imdecode(np.frombuffer(data, np.uint8), -1))\n"
        "          if f.endswith('intact.png') else img is None)\n"
        "    print(os.path.basename(f), ok)\n")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True,
                         text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT),
                                                   "OPENCV_LOG_LEVEL": "OFF"}, timeout=60)
    assert out.returncode == 0, out.stderr
    lines = dict(line.split() for line in out.stdout.splitlines())
    assert lines == {f"{n}.png": "True" for n in [*cases, "intact"]}, out.stdout
    assert out.stderr == "", out.stderr[:500]
