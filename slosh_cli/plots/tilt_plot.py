"""The tilt plan's figure: the liquid's angle to the container axis (alpha_rel) and the
container's tilt from the vertical against time, with the limit."""

from __future__ import annotations

import math

import numpy as np

from slosh_cli.plots import figure_bytes, new_figure


def tilt_figure(t: np.ndarray, alpha_rel: np.ndarray, tilt: np.ndarray, alpha_lim: float,
                motion_time: float, title: str = "", path: str = "plot.png") -> bytes:
    """The figure's bytes, in the format of ``path``'s name (:func:`slosh_cli.plots.plot_format`;
    the CLI writes them atomically with its other outputs)."""
    fig, ax = new_figure(1, 1, figsize=(9, 4))
    ax.plot(t, np.degrees(alpha_rel), color="tab:blue", lw=1.3,
            label=f"alpha_rel, liquid to container axis (max {math.degrees(alpha_rel.max()):.2f} deg)")
    ax.plot(t, np.degrees(tilt), color="tab:green", lw=1.0, ls="--",
            label=f"container tilt (max {math.degrees(tilt.max()):.1f} deg)")
    if math.isfinite(alpha_lim):
        ax.axhline(math.degrees(alpha_lim), color="goldenrod", lw=1.5,
                   label=f"limit {math.degrees(alpha_lim):g} deg")
    ax.axvline(motion_time, color="black", ls=":", lw=0.8, label="end of motion")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("deg (nonlinear pendulum)")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    return figure_bytes(fig, path, 110)
