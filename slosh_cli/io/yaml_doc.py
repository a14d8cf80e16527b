"""Reading a YAML file with errors that name the file and line (shared by the YAML formats)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from slosh_cli.errors import InputError


def read_yaml(path: str | Path, what: str) -> tuple[str, Any]:
    """The text and the parsed document of a YAML file.

    Args:
        path: the file.
        what: what the file is, for messages ("model file", "path file", ...).

    Raises:
        InputError: not found, unreadable, or not valid YAML (with the line of the problem).
    """
    path = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise InputError(f"{what} not found", path=path) from exc
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} is not a UTF-8 text file", path=path) from exc
    except OSError as exc:
        raise InputError(f"cannot read the {what}: {exc.strerror}", path=path) from exc
    try:
        return text, yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        raise InputError(f"not valid YAML: {getattr(exc, 'problem', exc)}", path=path,
                         line=None if mark is None else mark.line + 1) from exc
