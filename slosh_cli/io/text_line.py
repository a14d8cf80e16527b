"""Free text on one line of an output file: the one helper every writer passes it through.

A file name, a metadata value read from a file, a message quoting either: any of them may hold a
newline or another control character. Written raw into a line-structured output, it starts a
new line there: RAPID code after a ``!`` comment (io/rapid.py, io/rapid_egm.py), or a line the
trajectory CSV's reader takes for a header or a data row (io/csv_table.py reads the text with
``str.splitlines``, which also breaks at ``\\r``, ``\\v``, ``\\f``, ``\\x1c``-``\\x1e``, ``\\x85``,
``\\u2028`` and ``\\u2029``). So every such character is written as an escape instead.
"""

from __future__ import annotations

import unicodedata

_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}
_ESCAPED = ("Cc", "Cs", "Zl", "Zp")
"""Unicode categories escaped: controls (C0, DEL, C1), lone surrogates (a file name that is not
UTF-8 reaches Python as ``\\udcXX``; it cannot be encoded as UTF-8), line and paragraph
separators."""


def _escape(ch: str) -> str:
    if ch in _NAMED:
        return _NAMED[ch]
    o = ord(ch)
    return f"\\x{o:02x}" if o < 0x100 else f"\\u{o:04x}" if o < 0x10000 else f"\\U{o:08x}"


def one_line(text: object, ascii_only: bool = False) -> str:
    """``text`` as one line: every control character, lone surrogate and line or paragraph
    separator escaped as Python writes it (``\\n``, ``\\r``, ``\\t``, ``\\x1b``, ``\\u2028``);
    with ``ascii_only`` every other non-ASCII character too (a RAPID module is ISO 8859-1 text,
    where UTF-8 bytes of a character such as U+2005 include the C1 control 0x85).

    One way: no reader unescapes, and a backslash is written as it is (a Windows path reads back
    as it was written)."""
    return "".join(_escape(ch) if unicodedata.category(ch) in _ESCAPED or (ascii_only and ord(ch) > 0x7e)
                   else ch for ch in str(text))


def meta_line(key: object, value: object) -> str:
    """A ``# key: value`` metadata line of slosh's CSVs (io/csv_table.py reads them): key and
    value on one line, and no ``:`` in the key (the reader splits the line at its first ``:``)."""
    key = one_line(key).replace(":", "\\x3a")
    return f"# {key}: {one_line(value)}"


__all__ = ["meta_line", "one_line"]
