"""Camera intrinsics files: Open3D's PinholeCameraIntrinsic JSON (``width``, ``height``,
``intrinsic_matrix``: 9 numbers, column-major ``[fx,0,0, 0,fy,0, cx,cy,1]``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from slosh_cli.core.identify.camera import Intrinsics
from slosh_cli.errors import InputError, shown
from slosh_cli.io.input_file import read_text
from slosh_cli.io.yaml_doc import finite_number


def read_intrinsics(path: str | Path) -> Intrinsics:
    """Read an Open3D PinholeCameraIntrinsic JSON file."""
    path = str(path)
    text = read_text(path, "intrinsics file (Open3D PinholeCameraIntrinsic JSON: width, height, "
                     "intrinsic_matrix)", 1024 * 1024)
    try:
        doc = json.loads(text, object_pairs_hook=_unique_keys, parse_int=_int_or_float)
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON: {exc.msg}", path=path, line=exc.lineno) from None
    except ValueError as exc:
        raise InputError(str(exc), path=path) from None
    except RecursionError:
        raise InputError("not accepted: nested too deeply", path=path) from None
    if not isinstance(doc, dict):
        raise InputError("expected a JSON object with width, height, intrinsic_matrix", path=path)
    for key in ("width", "height", "intrinsic_matrix"):
        if key not in doc:
            raise InputError(f"missing key '{key}'", path=path, field=key)
    m = doc["intrinsic_matrix"]
    if (not isinstance(m, list) or len(m) != 9
            or not all(finite_number(x) is not None for x in m)):
        raise InputError("intrinsic_matrix must be 9 numbers, column-major "
                         "[fx,0,0, 0,fy,0, cx,cy,1]", path=path, field="intrinsic_matrix")
    w, h = doc["width"], doc["height"]
    for key, v in (("width", w), ("height", h)):
        if not (type(v) is int and 0 < v <= MAX_PIXELS):   # bool is an int in Python: not here
            raise InputError(f"{key} must be a whole number of pixels, 1 to {MAX_PIXELS}, got "
                             f"{shown(v)}", path=path, field=key)
    try:
        return Intrinsics(int(w), int(h), float(m[0]), float(m[4]), float(m[6]), float(m[7]))
    except Exception as exc:  # ModelError from validation
        raise InputError(str(exc), path=path, field="intrinsic_matrix") from exc


MAX_PIXELS = 100_000
"""Largest image width or height accepted, pixels (depth cameras have under 2000)."""


def _int_or_float(digits: str) -> int | float:
    """A JSON integer: an int, or a float when it has more digits than any camera value (Python
    refuses to convert integers of over 4300 digits, with a message about sys limits)."""
    return int(digits) if len(digits) <= 18 else float(digits)


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object whose keys are unique (``json`` keeps the last of two silently)."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"key '{shown(key)}' is given twice; keep one")
        out[key] = value
    return out


def intrinsics_json(k: Intrinsics) -> str:
    doc = {"width": k.width, "height": k.height,
           "intrinsic_matrix": [k.fx, 0.0, 0.0, 0.0, k.fy, 0.0, k.cx, k.cy, 1.0]}
    return json.dumps(doc, indent=2) + "\n"


__all__ = ["read_intrinsics", "intrinsics_json"]
