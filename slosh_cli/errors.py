"""The exception hierarchy: one base class, a few specific kinds.

Every error the tool raises on purpose is a :class:`SloshError`; the CLI turns it into one line
``error: ...`` and exit code 2, except :class:`InternalCheckError` (a bug: exit code 3). Library
failures are wrapped (``raise ... from exc``).
"""

from __future__ import annotations


class SloshError(Exception):
    """Base class of every error slosh raises on purpose."""


class InputError(SloshError):
    """Bad input: a file, a field, a flag. Says where and what would be valid.

    Args:
        message: what is wrong and what would be valid.
        path: the file, if any.
        line: 1-based line number in that file, if known.
        field: column, key or flag name, if known.
    """

    def __init__(self, message: str, *, path: str | None = None, line: int | None = None,
                 field: str | None = None) -> None:
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        self.field = field
        super().__init__(str(self))

    def __str__(self) -> str:
        where = ""
        if self.path is not None:
            where = self.path
            if self.line is not None:
                where += f":{self.line}"
        if self.field is not None:
            where += (", " if where else "") + f"field '{self.field}'"
        return f"{where}: {self.message}" if where else self.message


class ModelError(SloshError):
    """A physical model or parameter set that cannot be used (e.g. omega_n <= 0).

    Args:
        message: what is wrong.
        param: the parameter at fault (a dataclass field name), if one is; the CLI turns it into
            the flag or file key it came from.
    """

    def __init__(self, message: str, param: str | None = None) -> None:
        self.param = param
        super().__init__(message)


class KinematicsError(SloshError):
    """A robot model that cannot be built, an unknown frame, an unreachable pose."""


class InfeasibleError(SloshError):
    """An optimisation problem (QP/SOCP) that has no solution, or a solver that failed."""


class IdentificationError(SloshError):
    """A recording from which no model can be identified (too short, no oscillation...)."""


class InternalCheckError(SloshError):
    """A result that breaks what the code guarantees by construction (e.g. a planned trajectory
    outside a joint limit the controller enforces): a bug, not bad input. The CLI exits with 3."""


def shown(value: object, limit: int = 60) -> str:
    """``value`` as a message quotes it: a string as is, anything else by its repr, cut to about
    ``limit`` characters (a value from a hostile file may be megabytes long, or a nest of aliases
    whose full repr would never end)."""
    import reprlib

    if isinstance(value, str):
        return value if len(value) <= limit else value[:limit - 5] + "[...]"
    r = reprlib.Repr()
    r.maxstring = r.maxother = limit
    r.maxlist = r.maxtuple = r.maxdict = r.maxset = 8
    r.maxlevel = 3
    text = r.repr(value)
    return text if len(text) <= 2 * limit else text[:2 * limit - 5] + "[...]"
