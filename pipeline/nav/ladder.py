"""The coverage ladder's table and figure (:mod:`pipeline.nav.coverage` defines the rungs; stage
``coverage_report@<seed>``): success on unseen targets per rung and schedule, split by how many steps
the nearest training target lies from the unseen one."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd

NEAR_BANDS = ((1, 2, "1-2"), (3, 5, "3-5"), (6, None, "6+"))
"""steps from the nearest training target to an unseen one, the bands the ladder splits success by"""


def in_band(records: pd.DataFrame, lo: int, hi: int | None) -> pd.DataFrame:
    """The trials whose unseen target's nearest training target is ``lo``..``hi`` steps away
    (``hi`` None: no upper bound)."""
    near = records["nearest"]
    return records[(near >= lo) & (near <= (np.inf if hi is None else hi))]


def ladder_table(records: pd.DataFrame, *, cap: int, short_cap: int) -> pd.DataFrame:
    """One row per (rung, schedule) of ``records`` (the coverage stages' trials: columns rung,
    schedule, seed, scene, target, start, steps, success, shortest, nearest, train_targets) and
    one per reference policy (rung ``-``, no nearest): training targets per scene (min-max),
    success at the cap and within ``short_cap`` steps, mean steps over the shortest path (a
    failure at the cap), SPL, the share of (scene, target) pairs reached within 2x the shortest
    path (median over starts), and success per band of :data:`NEAR_BANDS` with its pairs."""
    from pipeline.nav.metrics import path_ratio, per_target, spl

    rows = []
    for (rung, schedule), g in records.groupby(["rung", "schedule"], sort=False):
        ok = g["success"].astype(bool)
        row: dict[str, Any] = {
            "T": rung, "schedule": schedule,
            "training targets / scene": (f"{int(g['train_targets'].min())}-{int(g['train_targets'].max())}"
                                         if g["train_targets"].notna().any() else "-"),
            "success": float(ok.mean()),
            f"within {short_cap}": float((ok & (g["steps"] <= short_cap)).mean()),
            "steps / shortest": float(path_ratio(g.assign(steps=np.where(ok, g["steps"], cap))).mean()),
            "SPL": float(spl(g).mean()),
            "pairs <= 2x": float(per_target(g)["pair_within"].mean()),
        }
        for lo, hi, label in NEAR_BANDS:
            sub = in_band(g, lo, hi)
            row[f"success, nearest {label}"] = float(sub["success"].mean()) if len(sub) else float("nan")
            row[f"pairs, nearest {label}"] = int(sub.groupby(["scene", "target"]).ngroups)
        rows.append(row)
    return pd.DataFrame(rows)


def _pct(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{100 * x:.1f} %"


def ladder_markdown(table: pd.DataFrame, *, cap: int, short_cap: int, seconds: Mapping[str, float],
                    heldout: Mapping[str, float]) -> str:
    """The ladder as a markdown table (percentages; each band's success with its pairs), with the
    held-out BC accuracy (mean over scenes) and training seconds of each (rung, schedule) from
    ``heldout`` and ``seconds`` (keyed ``"<rung>/<schedule>"``)."""
    head = ["T", "schedule", "training targets / scene", f"success (cap {cap:,})", f"within {short_cap}",
            "steps / shortest", "SPL", "pairs <= 2x", *[f"nearest {b[2]}" for b in NEAR_BANDS], "held-out BC acc",
            "train s"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, r in table.iterrows():
        bands = [f"{_pct(r[f'success, nearest {b[2]}'])} ({int(r[f'pairs, nearest {b[2]}'])})"
                 if r[f"pairs, nearest {b[2]}"] else "-" for b in NEAR_BANDS]
        key = f"{r['T']}/{r['schedule']}"
        sec, acc = seconds.get(key), heldout.get(key)
        cells = [str(r["T"]), str(r["schedule"]), str(r["training targets / scene"]), _pct(r["success"]),
                 _pct(r[f"within {short_cap}"]), f"{r['steps / shortest']:,.1f}", f"{r['SPL']:.3f}",
                 _pct(r["pairs <= 2x"]), *bands, "-" if acc is None else _pct(acc),
                 "-" if sec is None else f"{sec:,.0f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_ladder(records: pd.DataFrame, reference: pd.DataFrame | None, path: Path, *, cap: int) -> None:
    """Success on unseen targets against training targets per scene (median over scenes, log
    scale), one panel per schedule: all targets, and each band of the nearest training target's
    distance; the reference policy (the random walk on the same trials) as a dashed line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    schedules = list(dict.fromkeys(records["schedule"]))
    fig, axes = plt.subplots(1, len(schedules), figsize=(4.2 * len(schedules), 3.6), squeeze=False, sharey=True)
    for ax, schedule in zip(axes[0], schedules):
        g = records[records["schedule"] == schedule]
        per_rung = g.groupby("rung", sort=False)
        x = {rung: float(d.groupby("scene")["train_targets"].first().median()) for rung, d in per_rung}
        rungs = sorted(x, key=x.get)
        xs = [x[r] for r in rungs]
        ax.plot(xs, [100 * per_rung.get_group(r)["success"].mean() for r in rungs], "k-o", label="all unseen targets")
        for lo, hi, label in NEAR_BANDS:
            subs = [in_band(per_rung.get_group(r), lo, hi) for r in rungs]
            ys = [100 * sub["success"].mean() if len(sub) else np.nan for sub in subs]
            line, = ax.plot(xs, ys, "--s", alpha=0.8, label=f"nearest training target {label} steps")
            for xv, yv, sub in zip(xs, ys, subs):  # how many (scene, target) pairs each point stands for
                pairs = sub.groupby(["scene", "target"]).ngroups
                if pairs:
                    ax.annotate(str(pairs), (xv, yv), textcoords="offset points", xytext=(4, 3), fontsize=6,
                                color=line.get_color())
        if reference is not None and len(reference):
            ax.axhline(100 * reference["success"].astype(bool).mean(), color="grey", ls=":", label="random walk")
        ax.set_xscale("log")
        ax.set_title(f"{schedule} (numbers: unseen (scene, target) pairs)", fontsize=9)
        ax.set_xlabel("training targets per scene (median over scenes)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(f"success on unseen targets (%, cap {cap:,})")
    axes[0][0].set_ylim(-2, 102)
    axes[0][-1].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
