"""The navigation study's report: Table 1, Figure 4 and the claims, from evaluation records only.

Pure functions from DataFrames to DataFrames, text and figures; the report stage
(:mod:`pipeline.stages.report`) reads the stage outputs and writes files.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from pipeline.metrics import STAT_LABELS, STATS, normalised, per_target

# The study's Table 1 (normalised so that DRL 1 = 100): max, min, average, standard deviation.
STUDY_TABLE1 = {
    "drl1": (100.0, 100.0, 100.0, 100.0),
    "il1": (239.6, 38.4, 282.2, 447.7),
    "drl2": (115.9, 81.6, 98.5, 147.9),
    "il2": (135.6, 20.1, 71.6, 203.6),
    "drl1_il1": (274.5, 24.4, 290.2, 609.9),
    "il1_drl1": (93.2, 80.6, 112.8, 99.2),
}
LABELS = {"drl1": "DRL 1", "il1": "IL 1", "drl2": "DRL 2", "il2": "IL 2", "drl1_il1": "DRL 1 + IL 1",
          "il1_drl1": "IL 1 + DRL 1", "random": "random policy", "oracle": "shortest path (oracle)"}
REFERENCES = ("random", "oracle")


def label(schedule: str) -> str:
    return LABELS.get(schedule, schedule)


def _cell(row: pd.Series, stat: str) -> str:
    v, lo, hi = row[stat], row[f"{stat}_lo"], row[f"{stat}_hi"]
    if not np.isfinite(v):
        return "n/a"
    return f"{v:.1f} [{lo:.1f}, {hi:.1f}]"


def table1_markdown(table: pd.DataFrame) -> str:
    """Our Table 1 (mean [95% interval] over seeds) with the study's value beside each cell, the
    interval method and any zero DRL 1 values (``table.attrs``) written under it."""
    head = "| schedule | seeds | " + " | ".join(f"{STAT_LABELS[s]} (ours) | (study)" for s in STATS) + \
        " | failed trials |"
    sep = "|" + "---|" * (3 + 2 * len(STATS))
    lines = [head, sep]
    for sched, row in table.iterrows():
        study = STUDY_TABLE1.get(sched)
        cells = []
        for i, stat in enumerate(STATS):
            cells += [_cell(row, stat), f"{study[i]:.1f}" if study else "-"]
        fr = row.get("failure_rate", float("nan"))
        n = row.get("seeds", float("nan"))
        lines.append(f"| {label(sched)} | {int(n) if np.isfinite(n) else 0} | " + " | ".join(cells) +
                     (f" | {fr:.1%} |" if np.isfinite(fr) else " | - |"))
    notes = []
    if table.attrs.get("interval"):
        notes.append(f"Intervals: {table.attrs['interval']}; \"n/a\" where there is no value, "
                     "[nan, nan] where one seed gives no interval.")
    zero = table.attrs.get("zero_denominators") or []
    if zero:
        notes.append("DRL 1's value is 0, so these (seed, scene, column) cells are left out rather than divided by: "
                     + ", ".join(f"({k}, {c}, {st})" for k, c, st in zero) + ".")
    return "\n".join(lines) + "\n" + ("\n" + "\n\n".join(notes) + "\n" if notes else "")


def figure4_data(records: pd.DataFrame, baseline: str = "drl1", *, interval: str = "t", n_boot: int = 500,
                 seed: int = 0, failures: str = "cap") -> pd.DataFrame:
    """Per (scene, schedule): average steps over DRL 1's in the same seed and scene (x 100), mean
    over seeds with the same 95% interval as Table 1, and the number of failed (scene, target)
    pairs (mean over seeds)."""
    core = normalised(records, baseline, interval=interval, n_boot=n_boot, seed=seed, failures=failures)
    fails = per_target(records).groupby(["schedule", "scene", "seed"])["pair_failed"].sum()
    fails = fails.groupby(["schedule", "scene"]).mean()
    rows = []
    for i, sched in enumerate(core["schedules"]):
        for c, scene in enumerate(core["scenes"]):
            v, lo, hi = core["per_scene"][i, c]
            rows.append({"schedule": sched, "scene": scene, "norm_avg_steps": v, "lo": lo, "hi": hi,
                         "failed_pairs": fails.get((sched, scene), 0.0), "seeds": core["seeds_used"][sched]})
    return pd.DataFrame(rows)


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


# -- generalisation against novelty -----------------------------------------------------------
def novelty(distance: np.ndarray, train_targets: Sequence[int], eval_targets: Sequence[int]) -> dict[int, int]:
    """For every evaluation target, the steps from the nearest training target to it
    (``distance[i, j]`` = steps from i to j; -1 when no training target reaches it)."""
    d = np.asarray(distance)[np.asarray(list(train_targets), dtype=int)][:, np.asarray(list(eval_targets), dtype=int)]
    d = np.where(d < 0, np.iinfo(np.int64).max, d.astype(np.int64)).min(axis=0)
    return {int(t): int(v) if v != np.iinfo(np.int64).max else -1 for t, v in zip(eval_targets, d)}


def novelty_data(records: pd.DataFrame, novelty_table: pd.DataFrame) -> pd.DataFrame:
    """One row per (schedule, seed, scene, target): mean episode length over the mean shortest
    path (failures at the cap) beside the target's novelty; ``novelty_table`` has ``scene``,
    ``target``, ``novelty`` and, when splits differ per seed, ``seed``."""
    g = records.groupby(["schedule", "seed", "scene", "target"], sort=True)
    per = g.agg(steps=("steps", "mean"), shortest=("shortest", "mean"), success_rate=("success", "mean")).reset_index()
    per["ratio"] = per["steps"] / per["shortest"].clip(lower=1.0)
    keys = [k for k in ("seed", "scene", "target") if k in novelty_table.columns]
    return per.merge(novelty_table, on=keys, how="left", validate="many_to_one")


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


def novelty_markdown(data: pd.DataFrame, order: Sequence[str]) -> str:
    """Mean length / shortest path per schedule in bands of novelty, with the number of
    (target, seed) pairs in each band."""
    bands = [(0, 2, "1-2"), (3, 5, "3-5"), (6, 10, "6-10"), (11, 10**9, "> 10")]
    d = data[data.novelty >= 0]
    lines = ["| schedule | " + " | ".join(f"{b[2]} steps" for b in bands) + " | Spearman rho |",
             "|---|" + "---|" * (len(bands) + 1)]
    for sched in [s for s in order if s in set(d.schedule)]:
        x = d[d.schedule == sched]
        cells = []
        for lo, hi, _ in bands:
            y = x[(x.novelty >= lo) & (x.novelty <= hi)]
            cells.append(f"{y.ratio.mean():.2f} (n={len(y)})" if len(y) else "-")
        rho = x["novelty"].rank().corr(x["ratio"].rank()) if len(x) > 2 else float("nan")
        lines.append(f"| {label(sched)} | " + " | ".join(cells) + f" | {rho:.2f} |")
    return "\n".join(lines) + "\n"


def _interval(table: pd.DataFrame, sched: str, stat: str) -> tuple[float, float, float] | None:
    if sched not in table.index:
        return None
    r = table.loc[sched]
    return float(r[stat]), float(r[f"{stat}_lo"]), float(r[f"{stat}_hi"])


VERDICT_RULE = (
    "Verdicts: **reproduced** when our 95% intervals of the two schedules are separated in the "
    "study's direction, **not reproduced** when they are separated the other way, **inconclusive** "
    "when they overlap (or a schedule has a single seed); for \"close to\", reproduced when our "
    "interval lies within 15% of DRL 1, not reproduced when it lies wholly outside, else inconclusive.")


def verdict(a: tuple[float, float, float], b: tuple[float, float, float], *, less: bool, seeds_ok: bool = True) -> str:
    """Three-way verdict of the claim "a < b" (``less``) or "a > b" from (value, lo, hi) intervals."""
    if not seeds_ok:
        return "inconclusive"
    below, above = a[2] < b[1], a[1] > b[2]  # a's interval wholly below / above b's
    if (below and less) or (above and not less):
        return "reproduced"
    if below or above:
        return "not reproduced"
    return "inconclusive"


def close_verdict(v: tuple[float, float, float], *, target: float = 100.0, tol: float = 0.15) -> str:
    """Three-way verdict of "v is within ``tol`` of ``target``" from a (value, lo, hi) interval."""
    lo, hi = target * (1 - tol), target * (1 + tol)
    if lo <= v[1] and v[2] <= hi:
        return "reproduced"
    if v[2] < lo or v[1] > hi:
        return "not reproduced"
    return "inconclusive"


def claims(table: pd.DataFrame, seeds: Mapping[str, int] | None = None) -> list[dict[str, str]]:
    """Each claim of the study, with our numbers beside the study's and a three-way verdict
    (:data:`VERDICT_RULE`), or "not run"."""
    seeds = seeds or {}

    def compare(a: str, b: str, stat: str, text: str, study: str, less: bool = True) -> dict[str, str]:
        ia, ib = _interval(table, a, stat), _interval(table, b, stat)
        if ia is None or ib is None:
            return {"claim": text, "study": study, "ours": "-", "verdict": "not run"}
        ok = min(seeds.get(a, 2), seeds.get(b, 2)) >= 2
        ours = f"{label(a)} {ia[0]:.1f} [{ia[1]:.1f}, {ia[2]:.1f}] vs {label(b)} {ib[0]:.1f} [{ib[1]:.1f}, {ib[2]:.1f}]"
        return {"claim": text, "study": study, "ours": ours, "verdict": verdict(ia, ib, less=less, seeds_ok=ok)}

    out = [
        compare("il2", "drl2", "mean", "IL 2 beats DRL 2 in average steps", "71.6 vs 98.5"),
        compare("il1", "drl1", "mean", "IL 1 is worse than DRL 1", "282.2 vs 100", less=False),
        compare("drl1_il1", "drl1", "mean", "DRL 1 + IL 1 is worse than DRL 1", "290.2 vs 100", less=False),
    ]
    close = _interval(table, "il1_drl1", "mean")
    text = "IL 1 + DRL 1 is close to DRL 1 (within 15%)"
    if close is None:
        out.append({"claim": text, "study": "112.8 vs 100", "ours": "-", "verdict": "not run"})
    else:
        ok = seeds.get("il1_drl1", 2) >= 2
        out.append({"claim": text, "study": "112.8 vs 100", "ours": f"{close[0]:.1f} [{close[1]:.1f}, {close[2]:.1f}]",
                    "verdict": close_verdict(close) if ok else "inconclusive"})
    out.append(compare("il2", "drl2", "min", "IL's minimum steps are far below DRL's (IL 2 vs DRL 2)", "20.1 vs 81.6"))
    out.append(compare("il1", "drl1", "min", "IL's minimum steps are far below DRL's (IL 1 vs DRL 1)", "38.4 vs 100"))
    return out


def claims_markdown(rows: Sequence[Mapping[str, str]]) -> str:
    lines = ["| claim of the study | study | ours (mean [95% interval]) | verdict |", "|---|---|---|---|"]
    lines += [f"| {r['claim']} | {r['study']} | {r['ours']} | **{r['verdict']}** |" for r in rows]
    return "\n".join(lines) + "\n\n" + VERDICT_RULE + "\n"


def absolute_markdown(records: pd.DataFrame, order: Sequence[str]) -> str:
    """Absolute numbers per schedule: average steps, success rate, SPL, failed pairs (mean over
    seeds, with the range across seeds)."""
    from pipeline.metrics import summary

    s = summary(records)
    lines = ["| schedule | average steps | success rate | SPL | failed target pairs |", "|---|---|---|---|---|"]
    for sched in [o for o in order if o in s.index]:
        r = s.loc[sched]

        def f(col, fmt):
            return f"{fmt.format(r[(col, 'mean')])} ({fmt.format(r[(col, 'min')])}-{fmt.format(r[(col, 'max')])})"

        lines.append(f"| {label(sched)} | {f('avg_steps', '{:.1f}')} | {f('success_rate', '{:.1%}')} | "
                     f"{f('spl', '{:.3f}')} | {f('failed_pairs', '{:.1f}')} |")
    return "\n".join(lines) + "\n"


# -- evaluation versus training time -------------------------------------------------------------
CURVE_PROBES = (("train", "training targets"), ("unseen", "unseen targets"))


def curves_data(summaries: pd.DataFrame) -> pd.DataFrame:
    """Long table of the training monitors carried by the evaluation summaries: one row per
    (schedule, seed, measurement, probe, scene) with frames, training seconds and the ratio
    mean length / shortest path (scene ``mean``: mean over scenes), and the random walk's ratio."""
    rows = []
    for s in summaries.itertuples():
        q = getattr(s, "train_quality", None)
        if not isinstance(q, dict):
            continue
        rw = q.get("random_walk", {})
        for rec in q.get("records", []):
            for probe, _ in CURVE_PROBES:
                keys = [(f"{probe}/ratio", "mean")] + [(k, k.rsplit("/", 1)[1]) for k in rec
                                                       if k.startswith(f"{probe}/ratio/")]
                for key, scene in keys:
                    if key in rec:
                        rows.append({"schedule": s.schedule, "seed": s.seed, "frames": rec["frames"],
                                     "seconds": rec["seconds"], "phase": rec["phase"], "algorithm": rec["algorithm"],
                                     "probe": probe, "scene": scene, "ratio": rec[key],
                                     "random_walk": rw.get(key, np.nan)})
    cols = ["schedule", "seed", "frames", "seconds", "phase", "algorithm", "probe", "scene", "ratio", "random_walk"]
    return pd.DataFrame(rows, columns=cols)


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
