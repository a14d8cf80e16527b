"""``import toppra`` without matplotlib: the one way slosh loads toppra.

``toppra.algorithm.algorithm`` and ``toppra.parametrizer`` import ``matplotlib.pyplot`` at module
level, for plotting helpers slosh never calls; loading matplotlib and pyplot is 0.6-1.1 s of a
``slosh plan`` on this machine (measured: importing toppra after numpy, scipy and clarabel,
1.1 / 0.6 / 0.7 s with matplotlib against 0.01-0.02 s without), on a run that should plan in
seconds (docs/plan.md, "Planning time"). So for the duration of toppra's import, stand-ins for
``matplotlib`` and ``matplotlib.pyplot`` are put in ``sys.modules``, and removed right after:
the ``plt`` that toppra keeps loads the real pyplot on first use and forwards to it, and any
later ``import matplotlib`` (slosh's own plots) gets the real package. If matplotlib is already
loaded, nothing is replaced (the same pattern as
:mod:`slosh_cli.core.identify.open3d_import`).
"""

from __future__ import annotations

import importlib
import sys
import types

_MPL, _PLT = "matplotlib", "matplotlib.pyplot"


class _LazyPyplot(types.ModuleType):
    """``matplotlib.pyplot`` loaded on the first attribute access."""

    _slosh_stand_in = True

    def __getattr__(self, name: str):
        if sys.modules.get(_PLT) is self:     # asked while toppra is still being imported
            raise AttributeError(name)
        return getattr(importlib.import_module(_PLT), name)


def import_toppra():
    """The ``toppra`` package with ``toppra.algorithm`` and ``toppra.constraint`` loaded."""
    if "toppra.algorithm" in sys.modules or _MPL in sys.modules:
        return _load()
    plt = _LazyPyplot(_PLT, "stand-in until first use (slosh_cli)")
    mpl = types.ModuleType(_MPL, "stand-in while toppra is imported (slosh_cli)")
    mpl.pyplot = plt
    sys.modules[_MPL], sys.modules[_PLT] = mpl, plt
    try:
        return _load()
    finally:
        if sys.modules.get(_PLT) is plt:
            del sys.modules[_PLT]
        if sys.modules.get(_MPL) is mpl:
            del sys.modules[_MPL]


def _load():
    import toppra
    import toppra.algorithm  # noqa: F401  (the modules slosh uses)
    import toppra.constraint  # noqa: F401

    return toppra
