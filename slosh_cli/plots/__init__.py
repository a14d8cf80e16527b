"""Figures of core results (matplotlib, Agg backend): PNG, or PDF or SVG by the file's name."""

PLOT_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}
"""A plot's format by its file's extension; a name without one (``/dev/null``) is PNG, another
extension is refused when the command line is read (cli/options.py ``PlotFile``)."""


def plot_format(path) -> str:
    from pathlib import PurePath

    return PLOT_FORMATS.get(PurePath(str(path)).suffix.lower(), "png")


def figure_bytes(fig, path, dpi: int) -> bytes:
    """The figure in the format of ``path``'s name, closed."""
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format=plot_format(path), dpi=dpi)
    plt.close(fig)
    return buf.getvalue()


def new_figure(*args, **kwargs):
    """A matplotlib figure on the non-interactive Agg backend (works without a display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kwargs)


def save_png(fig, path) -> None:
    """Save a figure atomically (PNG, or PDF/SVG by the name) and close it."""
    from slosh_cli.io.atomic import atomic_write_bytes

    atomic_write_bytes(path, figure_bytes(fig, path, 120))
