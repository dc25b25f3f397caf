"""The study's metrics, as small pure functions over per-episode records.

Records are a pandas DataFrame with one row per evaluation episode and the columns
``schedule, seed, scene, target, start, steps, success, shortest``. A trial that does not reach
the target within the step cap is a failure and counts with ``steps`` = the cap (the study stops
the trial there), so a failure always raises the average; the success rate is reported beside.

Table 1 of the study, per schedule and scene, over the scene's unseen targets:

1. per target, the average number of steps over its start states;
2. over the targets, the maximum, the minimum, the average and the standard deviation of (1);
3. each divided by DRL 1's value for that scene, times 100;
4. averaged over scenes.

How failures count is a choice the study does not state (``failures``): ``cap`` (the default, as
Zhu's evaluation averages) counts a failed trial at the step cap, so with failures present a cell
is dominated by cap x failure rate; ``successes`` averages the successful trials only (a target
with no success drops out of that scene's statistics), to be read beside the failure rate.

Across seeds, a cell is the mean over seeds of the per-seed statistic (step 2), normalised by
DRL 1's seed-mean; the 95% interval is a percentile bootstrap that resamples each schedule's
seeds independently (DRL 1's denominator included).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

STATS = ("max", "min", "mean", "std")
STAT_LABELS = {"max": "Maximum Steps", "min": "Minimum Steps", "mean": "Average Steps", "std": "Standard Deviation"}
RECORD_COLUMNS = ("schedule", "seed", "scene", "target", "start", "steps", "success", "shortest")


def check_records(df: pd.DataFrame) -> None:
    missing = [c for c in RECORD_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"evaluation records lack columns {missing}; expected {list(RECORD_COLUMNS)}")


FAILURE_READINGS = ("cap", "successes")


def per_target(df: pd.DataFrame, failures: str = "cap") -> pd.DataFrame:
    """Average steps, success rate and failure flag per (schedule, seed, scene, target); with
    ``failures="successes"`` the average is over successful trials only (NaN if there are none)."""
    check_records(df)
    if failures not in FAILURE_READINGS:
        raise ValueError(f"report.failures: {failures!r}; valid: {', '.join(FAILURE_READINGS)}")
    d = df.assign(ok_steps=df["steps"].where(df["success"].astype(bool)))
    g = d.groupby(["schedule", "seed", "scene", "target"], sort=True)
    out = g.agg(avg_steps=("steps" if failures == "cap" else "ok_steps", "mean"), success_rate=("success", "mean"),
                trials=("steps", "size")).reset_index()
    out["pair_failed"] = out["success_rate"] < 0.5  # more than 50% of the trials failed
    return out


def scene_stats(df: pd.DataFrame, failures: str = "cap") -> pd.DataFrame:
    """Max / min / mean / std over targets of the per-target average steps, per
    (schedule, seed, scene), targets without a value (no success, ``failures="successes"``) left
    out. The standard deviation is the population one (ddof = 0)."""
    pt = per_target(df, failures)
    g = pt.groupby(["schedule", "seed", "scene"], sort=True)["avg_steps"]
    return g.agg(max="max", min="min", mean="mean",
                 std=lambda x: float(np.std(x.dropna(), ddof=0)) if x.notna().any() else float("nan")).reset_index()


def _normalised_table(stats: pd.DataFrame, baseline: str) -> pd.DataFrame:
    """Seed-mean per (schedule, scene), divided by the baseline's seed-mean, x 100, scene-averaged."""
    means = stats.groupby(["schedule", "scene"])[list(STATS)].mean()
    if baseline not in means.index.get_level_values(0):
        raise ValueError(f"the baseline schedule '{baseline}' has no evaluation records")
    base = means.xs(baseline, level="schedule")
    norm = means.div(base, level="scene") * 100.0
    return norm.groupby(level="schedule").mean()


def table1(df: pd.DataFrame, baseline: str = "drl1", *, n_boot: int = 1000, seed: int = 0,
           order: Sequence[str] | None = None, failures: str = "cap") -> pd.DataFrame:
    """The study's Table 1 with bootstrap intervals: one row per schedule, columns
    ``<stat>``, ``<stat>_lo``, ``<stat>_hi`` for stat in max, min, mean, std, and
    ``failure_rate`` (the share of failed trials, mean over seeds and scenes)."""
    stats = scene_stats(df, failures)
    point = _normalised_table(stats, baseline)
    rng = np.random.default_rng(seed)
    seeds = {s: np.array(sorted(stats.loc[stats.schedule == s, "seed"].unique())) for s in stats.schedule.unique()}
    boots = []
    by_sched_seed = {k: v for k, v in stats.groupby(["schedule", "seed"])}
    for _ in range(n_boot):
        parts = []
        for sched, ss in seeds.items():
            pick = rng.choice(ss, size=ss.size, replace=True)
            for i, s in enumerate(pick):
                part = by_sched_seed[(sched, s)].copy()
                part["seed"] = i
                parts.append(part)
        boots.append(_normalised_table(pd.concat(parts), baseline))
    boot = pd.concat(boots, keys=range(n_boot), names=["boot"])
    lo = boot.groupby(level="schedule").quantile(0.025)
    hi = boot.groupby(level="schedule").quantile(0.975)
    table = point.copy()
    for stat in STATS:
        table[f"{stat}_lo"] = lo[stat]
        table[f"{stat}_hi"] = hi[stat]
    fr = (1.0 - df["success"].astype(float)).groupby([df["schedule"], df["seed"], df["scene"]]).mean()
    table["failure_rate"] = fr.groupby(level=["schedule", "scene"]).mean().groupby(level="schedule").mean()
    if order is not None:
        table = table.reindex([s for s in order if s in table.index])
    return table


def spl(df: pd.DataFrame) -> pd.Series:
    """Success weighted by (normalised inverse) path length, per episode:
    ``success * shortest / max(steps, shortest)``."""
    steps = df["steps"].to_numpy(dtype=float)
    shortest = df["shortest"].to_numpy(dtype=float)
    return pd.Series(df["success"].to_numpy(dtype=float) * shortest / np.maximum(np.maximum(steps, shortest), 1.0),
                     index=df.index)


def summary(df: pd.DataFrame) -> pd.DataFrame:
    """Absolute numbers per schedule: average steps, success rate, SPL, failed pairs; mean and
    min/max over seeds."""
    check_records(df)
    d = df.assign(spl=spl(df))
    per_seed = d.groupby(["schedule", "seed"]).agg(avg_steps=("steps", "mean"), success_rate=("success", "mean"),
                                                    spl=("spl", "mean"))
    failed = per_target(df).groupby(["schedule", "seed"])["pair_failed"].sum()
    per_seed["failed_pairs"] = failed
    return per_seed.groupby(level="schedule").agg(["mean", "min", "max"])


def bootstrap_ci(values: Sequence[float], *, n_boot: int = 2000, seed: int = 0, level: float = 0.95) -> tuple[float, float, float]:
    """Mean and percentile-bootstrap interval of ``values`` (e.g. one number per seed)."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        raise ValueError("bootstrap_ci needs at least one value")
    rng = np.random.default_rng(seed)
    means = rng.choice(x, size=(n_boot, x.size), replace=True).mean(axis=1)
    a = (1 - level) / 2
    return float(x.mean()), float(np.quantile(means, a)), float(np.quantile(means, 1 - a))
