"""The navigation report's figures: Figure 4, novelty, evaluation versus training time, the
generalisation study and example trajectories. Each takes tables the report built and a path."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import h5py
import numpy as np
import pandas as pd

from pipeline.nav.report import CURVE_PROBES, label


def plot_trajectories(traces: list[dict], scene_dir: Path, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenes = sorted({t["scene"] for t in traces})
    fig, axes = plt.subplots(1, max(1, len(scenes)), figsize=(3.2 * max(1, len(scenes)), 3.4), squeeze=False)
    for ax, name in zip(axes[0], scenes):
        with h5py.File(scene_dir / f"{name}.h5", "r") as fh:
            loc = fh["location"][()]
        ax.scatter(loc[:, 0], loc[:, 1], s=6, c="lightgrey")
        for i, t in enumerate(tr for tr in traces if tr["scene"] == name):
            p = loc[np.asarray(t["path"])]
            jitter = 0.04 * (i - 0.5)
            ax.plot(p[:, 0] + jitter, p[:, 1] + jitter, lw=1.2,
                    label=f"{'reached' if t['success'] else 'failed'}: {t['steps']} steps (shortest {t['shortest']})")
            ax.scatter(*loc[t["start"]], c="tab:blue", s=30, zorder=3)
            ax.scatter(*loc[t["target"]], c="tab:green", marker="*", s=80, zorder=3)
        ax.set_title(name, fontsize=9)
        ax.set_aspect("equal")
        ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.05))
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle("DRL trajectories to trained targets (blue: start, green star: target)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)



def plot_generalisation(records: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = records.groupby(["seed", "category"]).agg(success=("success", "mean"), length=("length", "mean"))
    order = [c for c in ["trained", "near_1", "near_2", "other_scene"] if c in table.index.get_level_values(1)]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for ax, col, title in [(axes[0], "success", "success rate"), (axes[1], "length", "average episode length")]:
        per = table[col].unstack("category")[order]
        ax.bar(order, per.mean(), yerr=[per.mean() - per.min(), per.max() - per.mean()], capsize=3,
               color=["tab:green", "tab:orange", "tab:red", "tab:grey"][: len(order)])
        ax.set_title(f"{title} (bars: mean over seeds, whiskers: range)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_figure4(data: pd.DataFrame, order: Sequence[str], path, interval: str = "95% interval") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenes = sorted(data.scene.unique())
    scheds = [s for s in order if s in set(data.schedule)]
    fig, ax = plt.subplots(figsize=(max(8, 1.6 * len(scenes)), 4.5))
    width = 0.8 / max(1, len(scheds))
    colours = plt.get_cmap("tab10")
    for i, sched in enumerate(scheds):
        d = data[data.schedule == sched].set_index("scene").reindex(scenes)
        x = np.arange(len(scenes)) + (i - (len(scheds) - 1) / 2) * width
        y = d["norm_avg_steps"].to_numpy()
        err = np.nan_to_num(np.vstack([y - d["lo"].to_numpy(), d["hi"].to_numpy() - y]))  # no interval: no whisker
        colour = "tab:red" if sched == "il2" else colours(i % 10)
        ax.bar(x, y, width, yerr=err, capsize=2, label=label(sched), color=colour, alpha=0.9)
        for xi, yi, f in zip(x, y, d["failed_pairs"].to_numpy()):
            if f > 0:
                ax.text(xi, yi, "x" * int(np.ceil(f)), ha="center", va="bottom", fontsize=7, color="black")
    ax.axhline(100, color="grey", lw=0.8, ls="--")
    ax.set_xticks(np.arange(len(scenes)), scenes, rotation=15)
    ax.set_ylabel("average steps, DRL 1 = 100")
    ax.set_title(f"Target generalisation: unseen targets (bars: mean over seeds, whiskers: {interval}; "
                 "x = failed target pair)", fontsize=8, wrap=True)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)



def plot_novelty(data: pd.DataFrame, order: Sequence[str], path) -> None:
    """Mean episode length / shortest path on each unseen target against its distance from the
    nearest training target, per schedule: does a method generalise or only memorise?"""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scheds = [s for s in order if s in set(data.schedule)]
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    colours = plt.get_cmap("tab10")
    for i, sched in enumerate(scheds):
        d = data[(data.schedule == sched) & (data.novelty >= 0)]
        jitter = (i - (len(scheds) - 1) / 2) * 0.08
        ax.scatter(d.novelty + jitter, d.ratio, s=8, alpha=0.35, color=colours(i % 10))
        m = d.groupby("novelty")["ratio"].mean()
        ax.plot(m.index + jitter, m.to_numpy(), "-o", ms=3, lw=1.2, color=colours(i % 10), label=label(sched))
    ax.axhline(1.0, color="black", ls=":", lw=1, label="shortest path")
    ax.set_yscale("log")
    ax.set_xlabel("steps from the nearest training target to the unseen target")
    ax.set_ylabel("mean length / shortest path")
    ax.set_title("Generalisation against novelty (dots: one target and seed; lines: mean per distance)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)



def plot_lookalikes(data: pd.DataFrame, order: Sequence[str], path, reference: str = "random") -> None:
    """Left: success rate on each unseen target against the steps from its look-alike (the
    training target whose features are most like it) to it, per schedule, with the ``reference``
    policy (which looks at nothing). Right, where the records say where failed trials ended: that
    distance from the target against the look-alike's; a policy that walks to the look-alike lies
    on the diagonal."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scheds = [s for s in order if s in set(data.schedule)] + ([reference] if reference in set(data.schedule) else [])
    ended = "failed_final_distance" in data.columns
    fig, axes = plt.subplots(1, 2 if ended else 1, figsize=(11.5 if ended else 7.5, 4.2), squeeze=False)
    colours = plt.get_cmap("tab10")
    for i, sched in enumerate(scheds):
        d = data[(data.schedule == sched) & (data.lookalike_distance >= 0)]
        ref = sched == reference
        style = dict(color="black" if ref else colours(i % 10), marker="x" if ref else "o",
                     s=14 if ref else 9, alpha=0.8 if ref else 0.45)
        jitter = (i - (len(scheds) - 1) / 2) * 0.12
        axes[0, 0].scatter(d.lookalike_distance + jitter, d.success_rate, label=label(sched), **style)
        if ended:
            f = d[d.failed_final_distance.notna()]
            axes[0, 1].scatter(f.lookalike_distance + jitter, f.failed_final_distance, **style)
    ax = axes[0, 0]
    ax.set_xlabel("steps from the unseen target's look-alike (most similar training target) to it")
    ax.set_ylabel("success rate (trials reaching the target)")
    ax.set_ylim(-0.03, 1.03)
    ax.set_title("Success on unseen targets (one mark per target and seed)", fontsize=9)
    ax.grid(alpha=0.3)
    if ended:
        ax = axes[0, 1]
        top = float(np.nanmax([data.lookalike_distance.max(), data.failed_final_distance.max(), 1.0]))
        ax.plot([0, top], [0, top], ":", color="grey", lw=1, label="ended at the look-alike's distance")
        ax.set_xlabel("steps from the look-alike to the unseen target")
        ax.set_ylabel("failed trials: median steps from the target at the cap")
        ax.set_title("Where failed trials ended", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), fontsize=8, loc="center left", bbox_to_anchor=(0.995, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def plot_hard_targets(hard: pd.DataFrame, scene_dir: Path, path, k: int = 6) -> None:
    """The ``k`` hardest unseen targets (rows of :func:`pipeline.nav.report.hard_targets`): each
    target's view above its look-alike's, so a reader sees what the network took it for."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = hard.head(k)
    fig, axes = plt.subplots(2, max(1, len(rows)), figsize=(2.3 * max(1, len(rows)), 5.6), squeeze=False)
    for a in axes.flat:
        a.axis("off")
    for col, r in enumerate(rows.itertuples(index=False)):
        with h5py.File(scene_dir / f"{r.scene}.h5", "r") as fh:
            pair = sorted({int(r.target), int(r.lookalike)})
            views = dict(zip(pair, fh["observation"][pair]))  # h5py reads the two views only
        axes[0, col].imshow(views[int(r.target)])
        axes[0, col].set_title(f"{r.scene}\ntarget {r.target}: {r.success_rate:.0%} reached", fontsize=7)
        axes[1, col].imshow(views[int(r.lookalike)])
        axes[1, col].set_title(f"look-alike {r.lookalike}\ncos {r.lookalike_cosine:.3f}, {r.lookalike_distance} steps off",
                               fontsize=7)
    fig.suptitle("The hardest unseen targets (top) and the training target most like each (bottom)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_curves_vs_time(data: pd.DataFrame, order: Sequence[str], cap: int, path) -> None:
    """The study's question "does IL need less training time?" as a picture: mean episode length /
    shortest path on training and unseen targets against training seconds, mean over seeds, one
    column per scene plus the mean; the random walk (same episodes and cap) and the shortest path
    as lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not len(data):  # no monitor ran (train.monitor.points = 0): say so instead of a blank file
        fig, ax = plt.subplots(figsize=(6, 2))
        ax.axis("off")
        ax.text(0.5, 0.5, "no training measurements (train.monitor.points = 0)", ha="center", va="center")
        fig.savefig(path, dpi=100)
        plt.close(fig)
        return
    scenes = [s for s in sorted(data.scene.unique()) if s != "mean"] + ["mean"]
    fig, axes = plt.subplots(len(CURVE_PROBES), len(scenes), figsize=(2.6 * len(scenes), 2.3 * len(CURVE_PROBES) + 0.8),
                             squeeze=False, sharex=True)
    colours = dict(zip(order, plt.get_cmap("tab10").colors))
    for r, (probe, title) in enumerate(CURVE_PROBES):
        for c, scene in enumerate(scenes):
            ax = axes[r][c]
            sub = data[(data.probe == probe) & (data.scene == scene)]
            for sched in order:
                d = sub[sub.schedule == sched]
                if not len(d):
                    continue
                # seeds share the monitoring points' frames; their seconds differ a little: average both
                g = d.groupby("frames").agg(seconds=("seconds", "mean"), ratio=("ratio", "mean")).reset_index()
                ax.plot(g.seconds, g.ratio, color=colours.get(sched), lw=1.2, label=label(sched))
            rw = sub.random_walk.mean() if len(sub) else np.nan
            if np.isfinite(rw):
                ax.axhline(rw, color="grey", ls="--", lw=1, label="random walk")
            ax.axhline(1.0, color="black", ls=":", lw=1, label="shortest path")
            ax.set_yscale("log")
            ax.grid(alpha=0.3, which="both")
            if r == 0:
                ax.set_title(scene if scene != "mean" else "mean over scenes", fontsize=9)
            if c == 0:
                ax.set_ylabel(f"{title}\nlength / shortest", fontsize=8)
            if r == len(CURVE_PROBES) - 1:
                ax.set_xlabel("training seconds", fontsize=8)
            ax.tick_params(labelsize=7)
    handles, labels_ = axes[0][-1].get_legend_handles_labels()
    fig.legend(handles, labels_, loc="lower center", ncol=min(len(labels_), 8), fontsize=8)
    fig.suptitle(f"Stochastic policy during training: mean episode length / shortest path (cap {cap} steps, "
                 f"a failure counts at the cap; mean over seeds)", fontsize=9)
    fig.tight_layout(rect=(0, 0.08, 1, 0.95))
    fig.savefig(path, dpi=100)
    plt.close(fig)
