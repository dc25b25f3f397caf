"""Training curves as in the re-implementation study's Fig. 3: episode length, episode return
and loss against frames, one PNG; phase boundaries are drawn as dotted lines."""

from __future__ import annotations

import os
from typing import Any, Sequence

from pipeline.common.io import atomic_path
from pipeline.nav.algorithms.registry import ALGORITHMS


def plot_curves(path: str | os.PathLike, history: Sequence[dict[str, Any]], phases: Sequence[dict[str, Any]],
                title: str) -> list[str]:
    """Draw the curves to ``path``; returns the legend's labels (one per algorithm drawn)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    panels = (("episode_length", "episode length (DRL)"), ("episode_return", "episode return (DRL)"), ("loss", "loss"))
    for ax, (key, label) in zip(axes, panels):
        for name, algo in ALGORITHMS.items():
            pts = [(r["frames"], r[key]) for r in history if r.get("algorithm") == name and key in r]
            if pts:
                x, y = zip(*pts)
                ax.plot(x, y, color=algo.colour, lw=1, label=algo.label)
        for p in phases[:-1]:
            ax.axvline(p["end_frames"], color="grey", ls=":", lw=1)
        ax.set_xlabel("frames")
        ax.set_title(label)
        ax.grid(alpha=0.3)
        if not ax.lines:
            ax.text(0.5, 0.5, "no DRL phase", ha="center", va="center", transform=ax.transAxes, color="grey")
    handles, labels = axes[2].get_legend_handles_labels()
    if handles:
        axes[2].legend(handles, labels, fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)
    return list(labels)
