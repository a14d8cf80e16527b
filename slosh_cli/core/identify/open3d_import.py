"""``import open3d`` without its plotly viewer: the one way slosh loads open3d.

``import open3d`` runs ``open3d/visualization/__init__.py``, which imports
``open3d.visualization.draw_plotly`` and with it dash, plotly, pydantic and werkzeug: ~0.55 s of
the ~1.3 s the import takes on this machine, for a web viewer slosh never opens. On the
automatic ROI's critical path of ``slosh identify`` (docs/identify.md, "Speed") that is a third
of a 10 s recording's run. So before the first import a stand-in for that one module is put in
``sys.modules``: its three functions (``get_plotly_fig``, ``draw_plotly``,
``draw_plotly_server``, the names ``open3d.visualization`` takes from it) load the real module
when first called and forward the call, so a caller who wants the viewer still gets it.
Everything else of open3d is the real one.
"""

from __future__ import annotations

import importlib
import sys
import types

_PLOTLY = "open3d.visualization.draw_plotly"
_NAMES = ("get_plotly_fig", "draw_plotly", "draw_plotly_server")


def _forward(name: str):
    def call(*args, **kwargs):
        mod = sys.modules.get(_PLOTLY)
        if getattr(mod, "_slosh_stand_in", False):
            del sys.modules[_PLOTLY]          # the real module, now that it is wanted
            mod = importlib.import_module(_PLOTLY)
        return getattr(mod, name)(*args, **kwargs)

    call.__name__ = name
    call.__doc__ = f"open3d.visualization.{name}, loaded on first call (slosh_cli/core/identify/open3d_import.py)."
    return call


def import_open3d():
    """The ``open3d`` module, imported without loading its plotly viewer until it is used."""
    if "open3d" not in sys.modules and _PLOTLY not in sys.modules:
        stand_in = types.ModuleType(_PLOTLY, "stand-in until first use (slosh_cli)")
        stand_in._slosh_stand_in = True
        for name in _NAMES:
            setattr(stand_in, name, _forward(name))
        sys.modules[_PLOTLY] = stand_in
    import open3d

    return open3d
