"""Figures of ``slosh identify``: the fit (components, model, residuals) and the ROI preview."""

from __future__ import annotations


import numpy as np

from slosh_cli.io.atomic import atomic_write_bytes


def _save(fig, path: str) -> None:
    from slosh_cli.plots import figure_bytes

    atomic_write_bytes(path, figure_bytes(fig, path, 110))


def plot_fit(path: str, t: np.ndarray, tilt_deg: np.ndarray, used: np.ndarray,
             t_model: np.ndarray, model_deg: np.ndarray, region: tuple[float, float],
             title: str) -> None:
    """Measured tilt components, the fitted damped sinusoids and the residuals (deg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    names = ("tilt a", "tilt b")
    for j, ax in enumerate(axes[:2]):
        ax.axvspan(region[0], region[1], color="0.92", label="fitted region")
        ax.plot(t, tilt_deg[:, j], ".", ms=2.5, color="C0", label="measured")
        ax.plot(t_model, model_deg[:, j], "-", lw=1.0, color="C3", label="fitted model")
        ax.set_ylabel(f"{names[j]} (deg)")
    axes[0].legend(loc="upper right", fontsize=8)
    fit_at = np.stack([np.interp(t[used], t_model, model_deg[:, j]) for j in range(2)], axis=1)
    res = tilt_deg[used] - fit_at
    axes[2].plot(t[used], res[:, 0], ".", ms=2.5, label="a")
    axes[2].plot(t[used], res[:, 1], ".", ms=2.5, label="b")
    axes[2].axhline(0, color="k", lw=0.5)
    axes[2].set_ylabel("residual (deg)")
    axes[2].set_xlabel("time since first frame (s)")
    axes[2].legend(loc="upper right", fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def plot_preview(path: str, depth_m: np.ndarray, roi: tuple[float, float, float] | None, title: str,
                 mask: np.ndarray | None = None,
                 ellipse: tuple[float, float, float, float, float] | None = None) -> None:
    """A depth frame with the ROI drawn on it: the disc given, or the automatic region's outline
    (and the ellipse fitted to it, dashed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = np.where(depth_m > 0, depth_m, np.nan)
    if roi is not None:
        cx, cy, r = roi
    else:
        rows, cols = np.nonzero(mask)
        cx, cy = float(cols.mean()), float(rows.mean())
        r = 0.5 * max(np.ptp(cols) + 1, np.ptp(rows) + 1)
    pad = max(4 * r, 40)
    win = d[int(max(cy - pad, 0)):int(cy + pad) + 1, int(max(cx - pad, 0)):int(cx + pad) + 1]
    lo, hi = (np.nanpercentile(win, [1, 99]) if np.isfinite(win).any() else (None, None))
    fig, ax = plt.subplots(figsize=(7, 6))
    im = ax.imshow(d, cmap="viridis", vmin=lo, vmax=hi)
    fig.colorbar(im, ax=ax, label="depth (m)")
    if roi is not None:
        ax.add_patch(plt.Circle((cx, cy), r, fill=False, color="r", lw=1.5))
    else:
        from matplotlib.patches import Ellipse

        ax.contour(mask.astype(float), levels=[0.5], colors="r", linewidths=1.5)
        if ellipse is not None:
            ex, ey, a, b, ang = ellipse
            ax.add_patch(Ellipse((ex, ey), 2 * a, 2 * b, angle=ang, fill=False, color="w",
                                 lw=1.0, ls="--"))
    ax.plot([cx], [cy], "r+")
    ax.set_xlim(max(cx - pad, -0.5), min(cx + pad, d.shape[1] - 0.5))
    ax.set_ylim(min(cy + pad, d.shape[0] - 0.5), max(cy - pad, -0.5))
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
