"""Measured sloshing angle CSV (written by ``slosh identify --alpha-out``, read by
``slosh verify --measured``).

Format: comma separated, optional ``# key: value`` metadata lines first, then a header::

    t_s,tilt_a_deg,tilt_b_deg,alpha_deg
    0.0000,0.012,-0.004,0.0126
    ...

``tilt_a_deg``/``tilt_b_deg`` are the surface tilt about two orthogonal axes perpendicular to the
rest normal (degrees); ``alpha_deg`` is the tilt magnitude. Reading needs ``t_s`` and either
``alpha_deg`` or both tilt columns.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slosh_cli.errors import InputError
from slosh_cli.io.atomic import atomic_write_text
from slosh_cli.io.csv_table import read_table
from slosh_cli.io.text_line import meta_line


@dataclass(frozen=True)
class MeasuredAlpha:
    t: np.ndarray            # s
    alpha_deg: np.ndarray    # deg
    tilt_deg: np.ndarray | None = None   # (N, 2) deg


def write_alpha_csv(path: str | Path, t: np.ndarray, tilt_deg: np.ndarray,
                    meta: dict[str, str] | None = None) -> None:
    """Write per-frame tilt components (N, 2) in degrees, and their magnitude."""
    tilt_deg = np.asarray(tilt_deg, dtype=float)
    alpha = np.hypot(tilt_deg[:, 0], tilt_deg[:, 1])
    lines = [meta_line(k, v) for k, v in (meta or {}).items()]   # one line each (io/text_line.py)
    lines.append("t_s,tilt_a_deg,tilt_b_deg,alpha_deg")
    for tk, (a, b), al in zip(np.asarray(t, dtype=float), tilt_deg, alpha):
        lines.append(f"{tk:.6f},{a:.6f},{b:.6f},{al:.6f}")
    atomic_write_text(path, "\n".join(lines) + "\n")


def read_alpha_csv(path: str | Path) -> MeasuredAlpha:
    """Read a measured-alpha CSV. Raises InputError with file/line/column."""
    table = read_table(path)
    cols = table.columns
    if "t_s" not in cols:
        raise InputError(f"needs a 't_s' column; found {', '.join(cols)}", path=str(path), line=table.header_line)
    t = table.column("t_s")
    table.require_increasing("t_s")
    if "alpha_deg" in cols:
        alpha = table.column("alpha_deg")
    elif "tilt_a_deg" in cols and "tilt_b_deg" in cols:
        alpha = np.hypot(table.column("tilt_a_deg"), table.column("tilt_b_deg"))
    else:
        raise InputError("needs 'alpha_deg' or both 'tilt_a_deg' and 'tilt_b_deg' columns",
                         path=str(path), line=table.header_line)
    tilt = None
    if "tilt_a_deg" in cols and "tilt_b_deg" in cols:
        tilt = np.stack([table.column("tilt_a_deg"), table.column("tilt_b_deg")], axis=1)
    return MeasuredAlpha(t=t, alpha_deg=alpha, tilt_deg=tilt)
