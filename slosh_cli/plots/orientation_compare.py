"""alpha_rel against time for the same path planned in each orientation mode (upright, tilt),
as `slosh verify` certifies it: one curve per plan and model, the limit, each plan's end of
motion (BENCHMARKS.md, "Tilt compensation")."""

from __future__ import annotations

import numpy as np

from slosh_cli.plots import new_figure, save_figure

_COLORS = ("0.35", "tab:blue", "tab:green", "tab:red")


def plot_orientations(certs: list[tuple[str, object]], path, alpha_lim: float | None,
                      title: str = "") -> None:
    """Write the figure (PNG, or the format of the name: plots.plot_format).

    Args:
        certs: (label, :class:`slosh_cli.core.certify.verify.Certificate`) per plan.
        path: output file.
        alpha_lim: the limit, rad (None: not drawn).
    """
    fig, ax = new_figure(figsize=(9, 4.5))
    for (label, cert), color in zip(certs, _COLORS):
        for m, ls, lw in ((cert.nonlinear, "-", 1.3), (cert.linear, "--", 0.9)):
            ax.plot(m.t, np.degrees(m.alpha), color=color, ls=ls, lw=lw,
                    label=f"{label}, {m.name} (max {np.degrees(m.alpha_max):.2f} deg)")
        ax.axvline(cert.motion_end, color=color, ls=":", lw=1.0)
    if alpha_lim is not None:
        ax.axhline(np.degrees(alpha_lim), color="goldenrod", lw=1.5,
                   label=f"limit {np.degrees(alpha_lim):g} deg")
    ax.set_xlabel("t (s); dotted: end of each plan's motion")
    ax.set_ylabel("alpha_rel, surface to container axis (deg)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_ylim(bottom=0)
    fig.tight_layout()
    save_figure(fig, path)
