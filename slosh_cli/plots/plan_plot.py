"""The plan figure: alpha(t) with the limit, and the joints (cf. the paper's Fig. 6), each against
the unconstrained run (alpha_lim = infinity)."""

from __future__ import annotations

import math

import numpy as np

from slosh_cli.plots import figure_bytes, new_figure


def plan_figure(res, ref, spec, title: str = "", path: str = "plot.png") -> bytes:
    """The figure's bytes, in the format of ``path``'s name (:func:`slosh_cli.plots.plot_format`;
    the CLI writes them atomically with its other outputs)."""
    import matplotlib.pyplot as plt

    fig, axes = new_figure(2, 1, figsize=(9, 7), sharex=True)
    ax = axes[0]
    tr, tu = res.trajectory, ref.trajectory
    ax.plot(tu.t, np.degrees(tu.alpha), color="0.6", lw=1.0, label=f"unconstrained (max {math.degrees(ref.alpha_max):.1f} deg)")
    ax.plot(tr.t, np.degrees(tr.alpha), color="tab:blue", lw=1.3, label=f"planned (max {math.degrees(res.alpha_max):.2f} deg)")
    if math.isfinite(spec.alpha_lim):
        ax.axhline(math.degrees(spec.alpha_lim), color="goldenrod", lw=1.5, label=f"limit {math.degrees(spec.alpha_lim):g} deg")
    ax.axvline(res.motion_time, color="black", ls="--", lw=0.8, label="end of motion")
    ax.set_ylabel("alpha (deg, linear model)")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title)
    ax = axes[1]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j in range(tr.q.shape[1]):
        c = colors[j % len(colors)]
        ax.plot(tu.t, np.degrees(tu.q[:, j]), color=c, lw=0.8, ls=":")
        ax.plot(tr.t, np.degrees(tr.q[:, j]), color=c, lw=1.2, label=f"q{j + 1}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("joints (deg); dotted: unconstrained")
    ax.legend(loc="upper right", fontsize=8, ncol=3)
    fig.tight_layout()
    return figure_bytes(fig, path, 110)
