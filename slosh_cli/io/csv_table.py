"""A numeric CSV table with ``# key: value`` metadata lines: the shared reader of slosh's CSVs.

Every problem is reported with the file, the 1-based line and the column name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slosh_cli.errors import InputError


@dataclass
class Table:
    path: str
    columns: list[str]
    data: np.ndarray                  # (N, ncol) float
    lines: np.ndarray                 # (N,) 1-based line number of each row
    header_line: int
    meta: dict[str, str] = field(default_factory=dict)
    meta_lines: dict[str, int] = field(default_factory=dict)

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)].copy()

    def require_increasing(self, name: str) -> None:
        col = self.column(name)
        bad = np.nonzero(np.diff(col) <= 0)[0]
        if bad.size:
            k = int(bad[0]) + 1
            raise InputError(f"time must be strictly increasing: {col[k]:g} after {col[k - 1]:g}",
                             path=self.path, line=int(self.lines[k]), field=name)


def read_table(path: str | Path, min_rows: int = 2) -> Table:
    """Read a numeric CSV: metadata lines, then one header row, then numbers only."""
    path = str(path)
    p = Path(path)
    if p.is_dir():
        raise InputError("is a folder, expected a CSV file", path=path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise InputError("file not found", path=path) from exc
    except UnicodeDecodeError as exc:
        raise InputError("not a text file (expected UTF-8 CSV)", path=path) from exc
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", path=path) from exc
    meta: dict[str, str] = {}
    meta_lines: dict[str, int] = {}
    columns: list[str] | None = None
    header_line = 0
    rows: list[list[float]] = []
    lines: list[int] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            body = line[1:].strip()
            if columns is None and ":" in body:
                key, _, value = body.partition(":")
                meta[key.strip()] = value.strip()
                meta_lines[key.strip()] = lineno
            continue
        cells = [c.strip() for c in line.split(",")]
        if columns is None:
            columns = cells
            header_line = lineno
            dup = {c for c in columns if columns.count(c) > 1}
            if dup:
                raise InputError(f"duplicate column(s) {', '.join(sorted(dup))}", path=path, line=lineno)
            if any(c == "" for c in columns):
                raise InputError("empty column name in the header", path=path, line=lineno)
            continue
        if len(cells) != len(columns):
            raise InputError(f"has {len(cells)} values, the header has {len(columns)} columns",
                             path=path, line=lineno)
        row = []
        for name, cell in zip(columns, cells):
            try:
                val = float(cell)
            except ValueError:
                raise InputError(f"'{cell}' is not a number", path=path, line=lineno, field=name) from None
            if not math.isfinite(val):
                raise InputError(f"'{cell}' is not finite (NaN and inf are not allowed)",
                                 path=path, line=lineno, field=name)
            row.append(val)
        rows.append(row)
        lines.append(lineno)
    if columns is None:
        raise InputError("empty file: expected a header row and data rows", path=path)
    if len(rows) < min_rows:
        raise InputError(f"has {len(rows)} data row(s), needs at least {min_rows}", path=path)
    return Table(path=path, columns=columns, data=np.array(rows, dtype=float), lines=np.array(lines),
                 header_line=header_line, meta=meta, meta_lines=meta_lines)
