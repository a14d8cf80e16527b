"""Property-based fuzzing (hypothesis) of the CSV and YAML readers every command relies on.

* Any bytes at all: the reader returns or raises InputError, nothing else, quickly.
* What the tool writes reads back equal (CSV cells at full precision, YAML documents with the
  strings a YAML 1.1 or 1.2 reader would take for numbers or booleans).
* A cell is read as a number exactly when it is written as one (digits, sign, point, exponent),
  and then as Python's float of it; a bad cell is reported at its own line and column.
* A key given twice in a YAML mapping is refused, naming both lines.

Derandomised (the same examples every run); the slow run draws 2000 more.
"""

from __future__ import annotations

import math
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slosh_cli.errors import InputError
from slosh_cli.io.csv_table import parse_number, read_table
from slosh_cli.io.yaml_doc import dump_yaml, read_yaml

FUZZ = settings(derandomize=True, max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])
MORE = settings(derandomize=True, max_examples=2000, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])

_CSV_CHARS = st.sampled_from(list("0123456789.,-+eE_ #:\n\r\tabxyz_ms") + ["nan", "inf", "\ufeff",
                                                                            "\u0661", "\x00"])
csv_like = st.lists(_CSV_CHARS, max_size=400).map("".join)
yaml_like = st.lists(st.sampled_from(list("ab:-[]{},&*!|>'\"#\n ") + ["  ", "1e3", "yes", "~",
                                                                    "<<", "!!python/object",
                                                                    "&a", "*a", "\t"]),
                     max_size=200).map("".join)


def _read(tmp_path, data: bytes, reader):
    p = tmp_path / "fuzz"
    p.write_bytes(data)
    try:
        return reader(p)
    except InputError as exc:
        assert str(exc).startswith(str(p)), exc   # every message names the file
        return exc


# ----------------------------------------------------------------------------- CSV
@FUZZ
@given(data=st.one_of(st.binary(max_size=600), csv_like.map(lambda s: s.encode("utf-8"))))
def test_csv_reader_returns_or_raises_input_error(tmp_path, data):
    _read(tmp_path, data, read_table)


_names = st.from_regex(r"[a-z]{1,3}[0-9]?_[a-z]{1,4}", fullmatch=True)
_finite = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e15, max_value=1e15)


@FUZZ
@given(cols=st.lists(_names, min_size=1, max_size=6, unique=True),
       rows=st.integers(min_value=2, max_value=20), data=st.data())
def test_csv_round_trip_at_full_precision(tmp_path, cols, rows, data):
    values = [[data.draw(_finite) for _ in cols] for _ in range(rows)]
    text = "# source: fuzz\n" + ",".join(cols) + "\n" + "".join(
        ",".join(repr(v) for v in row) + "\n" for row in values)
    (tmp_path / "t.csv").write_text(text)
    table = read_table(tmp_path / "t.csv")
    assert table.columns == cols and table.meta == {"source": "fuzz"}
    assert table.data.tolist() == [[float(v) for v in row] for row in values]


_NUMBER = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")


@FUZZ
@given(cell=st.one_of(st.text(max_size=12), csv_like.filter(lambda s: len(s) < 14),
                      st.floats().map(repr)))
def test_a_cell_is_a_number_exactly_when_written_as_one(cell):
    val = parse_number(cell)
    if _NUMBER.fullmatch(cell):
        assert val == float(cell) or (math.isinf(val) and math.isinf(float(cell)))
    elif re.fullmatch(r"[-+]?(nan|inf|infinity)", cell, re.IGNORECASE):
        assert val is not None and math.isnan(val)     # refused by the reader as not finite
    else:
        assert val is None


@FUZZ
@given(rows=st.integers(min_value=2, max_value=30), data=st.data())
def test_a_bad_cell_is_reported_at_its_line_and_column(tmp_path, rows, data):
    bad_row = data.draw(st.integers(min_value=0, max_value=rows - 1))
    bad_col = data.draw(st.sampled_from(["t_s", "x_m"]))
    bad = data.draw(st.sampled_from(["1_0", "x", "0x1", "--1", "1e", "\u0661", "nan", "1e400"]))
    lines = ["# a: b", "t_s,x_m"]
    for k in range(rows):
        cells = {"t_s": str(k), "x_m": "0.5"}
        if k == bad_row:
            cells[bad_col] = bad
        lines.append(f"{cells['t_s']},{cells['x_m']}")
    (tmp_path / "t.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as err:
        read_table(tmp_path / "t.csv")
    assert err.value.line == bad_row + 3 and err.value.field == bad_col


# ----------------------------------------------------------------------------- YAML
@FUZZ
@given(data=st.one_of(st.binary(max_size=400), yaml_like.map(lambda s: s.encode("utf-8"))))
def test_yaml_reader_returns_or_raises_input_error(tmp_path, data):
    _read(tmp_path, data, lambda p: read_yaml(p, "fuzz file"))


_tricky = st.sampled_from(["1e3", "yes", "no", "on", "off", "1_000", "0:30", "017", "0x1F", "~",
                           "null", ".inf", "2024-01-01", "True", "", "1.", ".5", "+1", "-0"])
_scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12), _finite,
                     st.text(max_size=10), _tricky)
_docs = st.recursive(_scalars, lambda kids: st.one_of(
    st.lists(kids, max_size=4), st.dictionaries(st.one_of(st.text(max_size=6), _tricky), kids,
                                                max_size=4)), max_leaves=20)


@FUZZ
@given(doc=st.dictionaries(st.one_of(st.text(min_size=1, max_size=8), _tricky), _docs,
                           max_size=6))
def test_yaml_written_by_the_tool_reads_back_equal(tmp_path, doc):
    (tmp_path / "d.yaml").write_text(dump_yaml(doc))
    _, back = read_yaml(tmp_path / "d.yaml", "fuzz file")
    assert back == doc


@FUZZ
@given(keys=st.lists(st.from_regex(r"[a-z_]{1,8}", fullmatch=True), min_size=1, max_size=8,
                     unique=True), data=st.data())
def test_a_key_given_twice_is_refused_naming_both_lines(tmp_path, keys, data):
    dup = data.draw(st.sampled_from(keys))
    at = data.draw(st.integers(min_value=0, max_value=len(keys)))
    lines = [f"{k}: {i}" for i, k in enumerate(keys)]
    lines.insert(at, f"{dup}: 99")
    first = next(i for i, ln in enumerate(lines) if ln.startswith(f"{dup}:")) + 1
    second = len(lines) - next(i for i, ln in enumerate(reversed(lines))
                               if ln.startswith(f"{dup}:"))
    (tmp_path / "d.yaml").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=rf"'{dup}' is given twice \(lines {first} and {second}\)"):
        read_yaml(tmp_path / "d.yaml", "fuzz file")


@pytest.mark.slow
@MORE
@given(data=st.one_of(st.binary(max_size=2000), csv_like.map(str.encode),
                      yaml_like.map(str.encode)))
def test_both_readers_on_many_more_inputs(tmp_path, data):
    _read(tmp_path, data, read_table)
    _read(tmp_path, data, lambda p: read_yaml(p, "fuzz file"))
