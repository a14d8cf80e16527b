"""Reading a YAML file strictly, with errors that name the file and line (every YAML the tool reads).

What PyYAML's ``safe_load`` alone would let through, and this reader refuses or fixes:

* **a key given twice** in one mapping: PyYAML keeps the last silently (a path file with two
  ``limits:`` blocks would run with the second). Refused, naming both lines.
* **YAML 1.1 scalars**: ``1.0e12`` and ``1e-3`` are strings there, ``1_000``, ``0:30``
  (sexagesimal 30) and ``017`` (octal 15) numbers, ``yes``/``no``/``on``/``off`` booleans, dates
  timestamps. The numbers, booleans and nulls of the YAML 1.2 core schema are used instead
  (https://yaml.org/spec/1.2.2/#1032-tag-resolution): ``1e12`` is a float, ``017`` is 17, and
  ``1_000``, ``0:30``, ``yes`` and dates stay strings (which the formats then refuse as "not a
  number"/"not true or false").
* **an alias bomb**: a few lines of nested anchors can stand for billions of values (the
  "billion laughs"). The values the document expands to are counted on the node graph before
  anything is built and a document of more than :data:`MAX_VALUES` is refused, as is an alias
  that contains itself.
* **a file that is not text**, too large, or nested too deeply for the parser.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from slosh_cli.errors import InputError
from slosh_cli.io.input_file import read_text

MAX_VALUES = 200_000
"""Largest number of values (scalars, lists, mappings) a YAML document may expand to; a path
file with a thousand waypoints has about 15 000."""

MAX_BYTES = 16 * 1024 * 1024
"""Largest YAML file read."""

_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT = re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$")
_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_NULL = re.compile(r"^(?:~|null|Null|NULL|)$")
_TAG = "tag:yaml.org,2002:"


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 core scalars and duplicate keys refused."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, int] = {}
            for key_node, _ in node.value:
                if key_node.tag == _TAG + "merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.get(key)
                except TypeError:       # an unhashable key: PyYAML reports it itself
                    continue
                line = key_node.start_mark.line + 1
                if first is not None:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key '{key}' is given twice (lines {first} and {line}); "
                        "keep one", key_node.start_mark)
                seen[key] = line
        return super().construct_mapping(node, deep)

    def construct_yaml_int(self, node):
        value = self.construct_scalar(node)
        if not _INT.match(value):
            raise yaml.constructor.ConstructorError(None, None, f"'{value}' is not an integer",
                                                    node.start_mark)
        if value.startswith(("0o", "0x")):
            return int(value[2:], 8 if value[1] == "o" else 16)
        return int(value, 10)

    def construct_yaml_float(self, node):
        value = self.construct_scalar(node)
        if not (_FLOAT.match(value) or _INT.match(value)):
            raise yaml.constructor.ConstructorError(None, None, f"'{value}' is not a number",
                                                    node.start_mark)
        low = value.lower()
        if low.endswith((".inf", ".nan")):
            return float(low.replace(".", ""))
        return float(value)


def finite_number(val: Any) -> float | None:
    """``val`` as a float if it is a finite number of a parsed document, else None.

    A boolean is not a number here (``True`` is an ``int`` to Python: ``depth_scale: true`` would
    be 1), and neither is an integer too large for a float (YAML and JSON integers have no size
    limit: ``float(10**400)`` raises OverflowError).
    """
    if isinstance(val, bool) or not isinstance(val, (int, float)):
        return None
    try:
        num = float(val)
    except OverflowError:
        return None
    return num if math.isfinite(num) else None


_StrictLoader.yaml_implicit_resolvers = {
    ch: [(tag, rx) for tag, rx in resolvers
         if tag not in {_TAG + t for t in ("bool", "int", "float", "null", "timestamp")}]
    for ch, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_StrictLoader.add_implicit_resolver(_TAG + "bool", _BOOL, list("tTfF"))
_StrictLoader.add_implicit_resolver(_TAG + "int", _INT, list("-+0123456789"))
_StrictLoader.add_implicit_resolver(_TAG + "float", _FLOAT, list("-+0123456789."))
_StrictLoader.add_implicit_resolver(_TAG + "null", _NULL, ["~", "n", "N", ""])
_StrictLoader.add_constructor(_TAG + "int", _StrictLoader.construct_yaml_int)
_StrictLoader.add_constructor(_TAG + "float", _StrictLoader.construct_yaml_float)


@dataclass(frozen=True)
class YamlDoc:
    """A parsed YAML file: its text, the data, and the node graph (for line numbers)."""

    path: str
    text: str
    data: Any
    root: yaml.Node | None

    def line(self, *keys: str | int) -> int | None:
        """1-based line of the value at ``keys`` (mapping keys, list indices), or of the
        deepest part of that path that exists; None if not even the first exists."""
        node, line = self.root, None
        for key in keys:
            nxt = None
            if isinstance(node, yaml.MappingNode):
                for k, v in node.value:
                    if isinstance(k, yaml.ScalarNode) and k.value == str(key):
                        line, nxt = k.start_mark.line + 1, v
            elif isinstance(node, yaml.SequenceNode) and isinstance(key, int):
                if 0 <= key < len(node.value):
                    nxt = node.value[key]
                    line = nxt.start_mark.line + 1
            if nxt is None:
                return line
            node = nxt
        return line


def _expanded_size(root: yaml.Node, limit: int) -> int:
    """The number of values ``root`` expands to, aliases followed; ValueError beyond ``limit`` or
    for an alias that contains itself. Linear in the number of distinct nodes."""
    sizes: dict[int, int] = {}
    active: set[int] = set()

    def size(node: yaml.Node) -> int:
        nid = id(node)
        if nid in sizes:
            return sizes[nid]
        if nid in active:
            raise ValueError("an alias refers to a value that contains it")
        active.add(nid)
        if isinstance(node, yaml.SequenceNode):
            total = 1 + sum(size(c) for c in node.value)
        elif isinstance(node, yaml.MappingNode):
            total = 1 + sum(size(k) + size(v) for k, v in node.value)
        else:
            total = 1
        active.discard(nid)
        if total > limit:
            raise ValueError(f"the document expands to more than {limit} values (aliases of "
                             "aliases?); a slosh file needs far fewer")
        sizes[nid] = total
        return total

    return size(root)


def read_yaml_doc(path: str | Path, what: str) -> YamlDoc:
    """Read and parse a YAML file strictly (see the module docstring).

    Args:
        path: the file.
        what: what the file is, for messages ("model file", "path file", ...).

    Raises:
        InputError: not found, unreadable, not text, not valid YAML, a duplicate key or an
            alias bomb, with the line of the problem where there is one.
    """
    path = str(path)
    text = read_text(path, what, MAX_BYTES)
    loader = None
    try:
        loader = _StrictLoader(text)     # checks the characters already (ReaderError)
        root = loader.get_single_node()
        if root is not None:
            _expanded_size(root, MAX_VALUES)
            data = loader.construct_document(root)
        else:
            data = None
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, exc.position) + 1
        raise InputError(f"not valid YAML: character #x{exc.character:04x} is not allowed in "
                         "YAML text", path=path, line=line) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        raise InputError(f"not valid YAML: {problem}", path=path,
                         line=None if mark is None else mark.line + 1) from None
    except ValueError as exc:
        raise InputError(f"not accepted: {exc}", path=path) from None
    except RecursionError:
        raise InputError(f"not accepted: the {what} is nested too deeply", path=path) from None
    finally:
        if loader is not None:
            loader.dispose()
    return YamlDoc(path, text, data, root)


class _StrictDumper(yaml.SafeDumper):
    """SafeDumper that quotes every string a YAML 1.1 *or* a YAML 1.2 reader would take for
    something else (``1e3``, ``yes``, ``1_000``): what the tool writes reads back as written,
    here and in other tools."""


_StrictDumper.yaml_implicit_resolvers = {
    ch: list(yaml.SafeDumper.yaml_implicit_resolvers.get(ch, []))
    + list(_StrictLoader.yaml_implicit_resolvers.get(ch, []))
    for ch in set(yaml.SafeDumper.yaml_implicit_resolvers) | set(_StrictLoader.yaml_implicit_resolvers)}


def dump_yaml(data: Any, **kwargs) -> str:
    """YAML text of ``data`` that :func:`read_yaml_doc` (and a YAML 1.1 reader) reads back equal.
    ``kwargs`` go to ``yaml.dump`` (default ``sort_keys=False``)."""
    kwargs.setdefault("sort_keys", False)
    return yaml.dump(data, Dumper=_StrictDumper, **kwargs)


def read_yaml(path: str | Path, what: str) -> tuple[str, Any]:
    """The text and the parsed data of a YAML file (see :func:`read_yaml_doc`)."""
    doc = read_yaml_doc(path, what)
    return doc.text, doc.data
