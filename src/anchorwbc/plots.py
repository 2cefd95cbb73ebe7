"""Figures of the paper, drawn from run logs (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_stand(a: dict[str, np.ndarray], target: np.ndarray, path: str | Path) -> Path:
    """Fig. 3: (a) V (9) and ‖y1 − y2‖ over time, (b) CoM components y1, y2, y3 vs target."""
    t = a["t"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), constrained_layout=True)
    ax = axes[0, 0]
    ax.plot(t, a["V"], label="V (9)")
    ax.set_ylabel("V [m²]")
    ax.set_title("(a) storage function and output error")
    ax2 = ax.twinx()
    ax2.plot(t, 100 * a["output_error"], color="C1", label="‖y1 − y2‖")
    ax2.set_ylabel("‖y1 − y2‖ [cm]", color="C1")
    ax.legend(loc="upper right")
    for k, name in enumerate("xyz"):
        ax = axes.flat[k + 1]
        ax.plot(t, a["y1"][:, k], label="y1 (true CoM)")
        ax.plot(t, a["y2"][:, k], "--", label="y2 (CoM model)")
        ax.plot(t, a["y3"][:, k], ":", label="y3 (LIP)")
        ax.axhline(target[k], color="k", lw=0.8, alpha=0.5, label="target")
        ax.set_ylabel(f"CoM {name} [m]")
        ax.set_xlabel("t [s]")
        if k == 0:
            ax.legend(fontsize=8)
    axes[1, 0].set_title("(b) CoM components")
    fig.suptitle("Standing CoM regulation (paper Fig. 3)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
