"""alpha(t) of both models against the limit, the end of motion marked (cf. the paper's Fig. 8)."""

from __future__ import annotations

import numpy as np

from slosh_cli.plots import new_figure, save_figure


def plot_verify(cert, path, measured=None, title: str = "") -> None:
    """Write the verification plot (PNG, or the format of the name: plots.plot_format).

    Args:
        cert: a :class:`slosh_cli.core.certify.verify.Certificate`.
        path: output file.
        measured: optional :class:`slosh_cli.io.alpha_csv.MeasuredAlpha` drawn on top.
    """
    fig, ax = new_figure(figsize=(9, 4.5))
    for m, style in ((cert.linear, dict(color="tab:blue", lw=1.2)),
                     (cert.nonlinear, dict(color="tab:orange", lw=1.0, ls="--"))):
        ax.plot(m.t, np.degrees(m.alpha), label=f"{m.name} model (max {np.degrees(m.alpha_max):.2f} deg)", **style)
        if m.after_bound is not None:
            t_after = m.t[m.t >= cert.motion_end]
            ax.plot(t_after, np.full_like(t_after, np.degrees(m.after_bound)), color=style["color"], lw=0.8,
                    ls=":", label=f"{m.name}: bound after rest")
    if measured is not None:
        ax.plot(measured.t, measured.alpha_deg, color="tab:red", lw=1.0, label="measured")
    if cert.alpha_lim is not None:
        ax.axhline(np.degrees(cert.alpha_lim), color="goldenrod", lw=1.5, label=f"limit {np.degrees(cert.alpha_lim):g} deg")
    ax.axvline(cert.motion_end, color="black", ls="--", lw=1.0, label="end of motion")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("alpha_rel, surface to container axis (deg)" if getattr(cert, "relative", False)
                  else "sloshing angle alpha (deg)")
    verdict = {True: "PASS", False: "FAIL", None: "no limit"}[cert.passed]
    ax.set_title(f"{title}  [{verdict}]" if title else verdict)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_ylim(bottom=0)
    fig.tight_layout()
    save_figure(fig, path)
