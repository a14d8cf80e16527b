"""Figures of core results (matplotlib, Agg backend): PNG, or the format the file's extension
names (PDF, SVG, ...: :func:`plot_format`)."""

def plot_format(fig, path) -> str:
    """The format of a figure saved as ``path``: its extension where matplotlib writes it
    (png, pdf, svg, eps, jpg, tif, webp, ...), else PNG (a name without one, /dev/null, a
    mktemp name, ``plot.png.tmp``)."""
    from pathlib import PurePath

    ext = PurePath(str(path)).suffix.lower().lstrip(".")
    return ext if ext in fig.canvas.get_supported_filetypes() else "png"


def figure_bytes(fig, path, dpi: int) -> bytes:
    """The figure in the format of ``path``'s name, closed."""
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format=plot_format(fig, path), dpi=dpi)
    plt.close(fig)
    return buf.getvalue()


def new_figure(*args, **kwargs):
    """A matplotlib figure on the non-interactive Agg backend (works without a display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kwargs)


def save_figure(fig, path) -> None:
    """Save a figure atomically (PNG, or PDF/SVG by the name) and close it."""
    from slosh_cli.io.atomic import atomic_write_bytes

    atomic_write_bytes(path, figure_bytes(fig, path, 120))
