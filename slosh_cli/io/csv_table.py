"""A numeric CSV table with ``# key: value`` metadata lines: the shared reader of slosh's CSVs.

Every problem is reported with the file, the 1-based line and the column name.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slosh_cli.errors import InputError, shown
from slosh_cli.io.input_file import read_text


@dataclass
class Table:
    path: str
    columns: list[str]
    data: np.ndarray                  # (N, ncol) float
    lines: np.ndarray                 # (N,) 1-based line number of each row
    header_line: int
    meta: dict[str, str] = field(default_factory=dict)
    meta_lines: dict[str, int] = field(default_factory=dict)
    steps: np.ndarray | None = None   # (ncol,) printed step per column, its unit (printed_exponent)

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)].copy()

    def step(self, name: str) -> float | None:
        """The coarsest step any cell of the column is printed with (``0.0300000000``: 1e-10,
        ``3e-2``: 1e-2, ``7``: 1), in the column's unit; None if unknown."""
        return None if self.steps is None else float(self.steps[self.columns.index(name)])

    def require_increasing(self, name: str) -> None:
        col = self.column(name)
        bad = np.nonzero(np.diff(col) <= 0)[0]
        if bad.size:
            k = int(bad[0]) + 1
            raise InputError(f"time must be strictly increasing: {col[k]:g} after {col[k - 1]:g}",
                             path=self.path, line=int(self.lines[k]), field=name)


_NUMBER = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")
"""A number as a CSV cell writes it: ASCII digits, optional sign, point and exponent. Python's
``float()`` also takes ``1_000``, ``١٢٣`` (non-ASCII digits), surrounding spaces, ``infinity``:
what other CSV tools would not read as that number is refused, not guessed."""
_NON_FINITE = re.compile(r"[-+]?(?:nan|inf|infinity)", re.IGNORECASE)


MAX_MAGNITUDE = 1e15
"""Largest magnitude of a cell: Unix time in ms (1.7e12) fits; 1e308 would overflow the first
difference or square taken of it."""


def parse_number(cell: str) -> float | None:
    """The value of a numeric cell, ``nan`` for NaN/inf spellings (refused by the caller as not
    finite), None if it is not a number."""
    if _NUMBER.fullmatch(cell):
        return float(cell)
    if _NON_FINITE.fullmatch(cell):
        return math.nan
    return None


def parse_numbers(text: str, sep: str = ",") -> list[float] | None:
    """The finite numbers of a flag or metadata value like ``0.1,0,-2`` (spaces around each
    allowed), or None if any is not a finite number as :func:`parse_number` reads it: one reader
    for every comma-separated list the tool takes, so ``1_0``, ``nan`` or ``inf`` mean the same
    (refused) in all of them."""
    vals = [parse_number(cell.strip()) for cell in text.split(sep)]
    if any(v is None or not math.isfinite(v) for v in vals):
        return None
    return vals


def read_table(path: str | Path, min_rows: int = 2) -> Table:
    """Read a numeric CSV: metadata lines, then one header row, then numbers only."""
    return parse_table(read_text(str(path), "CSV file"), str(path), min_rows)


def parse_table(text: str, path: str, min_rows: int = 2) -> Table:
    """:func:`read_table` of text already read (``path`` names it in errors)."""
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
                key = key.strip()
                if key in meta:
                    raise InputError(f"metadata '{shown(key)}' is given twice (lines "
                                     f"{meta_lines[key]} and {lineno}); keep one", path=path,
                                     line=lineno, field=shown(key))
                meta[key] = value.strip()
                meta_lines[key] = lineno
            continue
        cells = [c.strip() for c in line.split(",")]
        if columns is None:
            if len(cells) == 1:   # one name with ';' or tabs in it: another separator
                sep = next((s for s in (";", "\t", "|") if s in line), None)
                if sep is not None:
                    raise InputError(f"the header is separated by {sep!r}, not commas: write the "
                                     "file comma-separated (t_s,x_m,y_m,...), decimals with a "
                                     "point", path=path, line=lineno)
            columns = cells
            header_line = lineno
            _check_header(columns, path, lineno)
            coarsest = [-10**6] * len(columns)
            continue
        if len(cells) != len(columns):
            raise InputError(f"has {len(cells)} values, the header has {len(columns)} columns",
                             path=path, line=lineno)
        row = []
        for j, (name, cell) in enumerate(zip(columns, cells)):
            val = parse_number(cell)
            if val is None:
                raise InputError(f"'{shown(cell)}' is not a number (write digits, an optional "
                                 "sign, point and exponent: -1.5e-3)", path=path, line=lineno,
                                 field=name)
            if not math.isfinite(val):
                raise InputError(f"'{shown(cell)}' is not finite (NaN and inf are not allowed)",
                                 path=path, line=lineno, field=name)
            if abs(val) > MAX_MAGNITUDE:
                raise InputError(f"'{shown(cell)}' is out of range: |value| <= {MAX_MAGNITUDE:g} "
                                 "(in the column's unit)", path=path, line=lineno, field=name)
            row.append(val)
            coarsest[j] = max(coarsest[j], printed_exponent(cell))
        rows.append(row)
        lines.append(lineno)
    if columns is None:
        raise InputError("empty file: expected a header row and data rows", path=path)
    if len(rows) < min_rows:
        raise InputError(f"has {len(rows)} data row(s), needs at least {min_rows}", path=path)
    return Table(path=path, columns=columns, data=np.array(rows, dtype=float), lines=np.array(lines),
                 header_line=header_line, meta=meta, meta_lines=meta_lines,
                 steps=10.0 ** np.array(coarsest, dtype=float))


def printed_exponent(cell: str) -> int:
    """The decimal exponent of the last digit a numeric cell prints: ``0.0300000000`` -10,
    ``1.5e-3`` -4, ``12`` 0, ``1200`` 0. What the text says of the writer's precision, which its
    value alone cannot (0.03 may be printed with 2 decimals or with 10)."""
    mantissa, _, exp = cell.lower().partition("e")
    point = mantissa.find(".")
    decimals = 0 if point < 0 else len(mantissa) - point - 1
    return (int(exp) if exp else 0) - decimals


def _check_header(columns: list[str], path: str, lineno: int) -> None:
    """Column names: none empty, none twice (counted once: a header may be megabytes long)."""
    if any(c == "" for c in columns):
        raise InputError("empty column name in the header", path=path, line=lineno)
    dup = sorted(name for name, n in Counter(columns).items() if n > 1)
    if dup:
        names = ", ".join(shown(d, 30) for d in dup[:5]) + (" ..." if len(dup) > 5 else "")
        raise InputError(f"duplicate column(s) {names}", path=path, line=lineno)
