"""A band of rows of a 16-bit greyscale PNG, decoded without the rest of the image.

Once the ROI is known, identify needs a few dozen rows of each 512x424 depth frame. A PNG's
pixels are one deflate stream, row after row, each row prefixed by its filter type (PNG
specification, W3C 2003, sections 9 and 10): the stream must be inflated up to the last row
needed (``zlib.decompressobj().decompress(data, max_length)`` stops there; zlib releases the
GIL meanwhile), but not beyond, and a row filtered with "None" or "Sub" depends on no other row,
so only the band itself is reconstructed ("Sub" adds the byte two to the left: a cumulative sum
of each byte lane modulo 256). OpenCV writes every row of a 16-bit grey PNG with "Sub" (what
`slosh synth` and ``cv2.imwrite`` produce). Anything else - another colour type or bit depth,
interlacing, a row of the band with the "Up", "Average" or "Paeth" filter, a chunk whose CRC
does not match, a stream that ends early - gives None, and the caller decodes the whole file
with OpenCV, which then decides whether it is readable (tests/test_identify_fast_paths.py
compares the two).

:func:`intact` is the check made before OpenCV decodes a frame whole: libpng, which OpenCV
decodes PNGs with, writes a line such as ``libpng error: IDAT: invalid distance too far back``
to the process's stderr (file descriptor 2, past Python) for every damaged frame, from the
decoding threads (:mod:`slosh_cli.io.frame_fit`), where redirecting fd 2 around each call
would race, and one redirect around the whole decoding would also swallow what the tool itself
writes on fd 2 meanwhile (the Ctrl-C line of ``_interrupted`` in slosh_cli/cli/main.py). zlib
and the chunk walk here are silent, so a frame they find damaged is reported as unreadable
without calling libpng at all.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _chunks(data: bytes) -> tuple[tuple | None, list[memoryview]] | None:
    """(IHDR fields, IDAT payloads) of a PNG whose chunks' CRCs all match; None otherwise."""
    if data[:8] != _SIGNATURE:
        return None
    view = memoryview(data)
    pos, n = 8, len(data)
    ihdr, idat = None, []
    while pos + 12 <= n:
        length, kind = struct.unpack_from(">I4s", data, pos)
        end = pos + 12 + length
        if end > n or zlib.crc32(view[pos + 4:pos + 8 + length]) != \
                struct.unpack_from(">I", data, pos + 8 + length)[0]:
            return None
        if kind == b"IHDR" and length == 13:
            ihdr = struct.unpack_from(">IIBBBBB", data, pos + 8)
        elif kind == b"IDAT":
            idat.append(view[pos + 8:pos + 8 + length])
        elif kind == b"IEND":
            return ihdr, idat
        pos = end
    return None


_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}          # by colour type (PNG specification, 11.2.2)
_DEPTHS = {0: (1, 2, 4, 8, 16), 2: (8, 16), 3: (1, 2, 4, 8), 4: (8, 16), 6: (8, 16)}
_ADAM7 = ((0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2),
          (0, 1, 1, 2))                               # passes: x0, y0, dx, dy (section 8.2)


def intact(data: bytes) -> bool:
    """Whether the PNG file's bytes ``data`` are whole: every chunk complete with its CRC, up
    to IEND; a valid IHDR; the IDAT stream inflating without error to exactly the image's
    size, with nothing after it; every row's filter type 0-4. What libpng reports for a
    damaged file (as an error, or as a warning for a damaged ancillary chunk or surplus data)
    fails here, at the cost of one inflate (~1.8 ms for a 512x424 depth frame)."""
    found = _chunks(data)
    if found is None or found[0] is None or not found[1]:
        return False
    (width, height, depth, colour, compression, method, interlace), idat = found
    if (not width or not height or depth not in _DEPTHS.get(colour, ())
            or (compression, method) != (0, 0) or interlace > 1):
        return False
    bits = depth * _CHANNELS[colour]
    rows = []                                         # (rows, bytes per row) of each pass
    for x0, y0, dx, dy in (_ADAM7 if interlace else ((0, 0, 1, 1),)):
        w, h = (width - x0 + dx - 1) // dx, (height - y0 + dy - 1) // dy
        if w > 0 and h > 0:
            rows.append((h, 1 + (w * bits + 7) // 8))
    size = sum(h * stride for h, stride in rows)
    inflater = zlib.decompressobj()
    try:
        raw = inflater.decompress(b"".join(idat), size + 1)
    except zlib.error:
        return False
    if len(raw) != size or not inflater.eof or inflater.unused_data:
        return False
    starts, pos = [], 0                               # bounded by len(raw) now
    for h, stride in rows:
        starts.append(pos + stride * np.arange(h))
        pos += h * stride
    return bool(np.all(np.frombuffer(raw, np.uint8)[np.concatenate(starts)] <= 4))


def read_band(data: bytes, y0: int, y1: int, x0: int, x1: int) -> np.ndarray | None:
    """Rows ``y0:y1``, columns ``x0:x1`` (uint16) of the PNG file's bytes ``data``, or None
    when this shortcut does not apply (see the module docstring)."""
    found = _chunks(data)
    if found is None or found[0] is None:
        return None
    (width, height, depth, colour, _, _, interlace), idat = found
    if (depth, colour, interlace) != (16, 0, 0) or not (0 <= y0 < y1 <= height
                                                         and 0 <= x0 < x1 <= width):
        return None
    stride = 1 + 2 * width
    try:
        raw = zlib.decompressobj().decompress(b"".join(idat), y1 * stride)
    except zlib.error:
        return None
    if len(raw) < y1 * stride:
        return None
    rows = np.frombuffer(raw, np.uint8, count=(y1 - y0) * stride,
                         offset=y0 * stride).reshape(y1 - y0, stride)
    filt = rows[:, 0]
    if np.any(filt > 1):
        return None
    band = rows[:, 1:1 + 2 * x1].reshape(y1 - y0, x1, 2)
    band = np.where((filt == 1)[:, None, None], np.cumsum(band, axis=1, dtype=np.uint8), band)
    band = band[:, x0:]
    return (band[..., 0].astype(np.uint16) << 8) | band[..., 1]


__all__ = ["intact", "read_band"]
