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
is dominated by cap x failure rate; ``successes`` averages the successful trials only, to be read beside the failure rate: a
target that either schedule never reached drops out of both sides' statistics for that scene, so
a schedule and DRL 1 are compared over the same targets.

Across seeds, normalisation stays within a seed: seed k of a schedule is divided by seed k of
DRL 1 on the same scene (the same evaluation targets and starts), the ratios are averaged over
scenes, and a cell is the mean of those per-seed values. A zero (or missing) DRL 1 value is never
divided by: that (seed, scene) drops out of the cell and the table names it
(``table.attrs["zero_denominators"]``).

The 95% interval (``interval``) is never a percentile bootstrap over a handful of seeds (with 3
seeds that is the seed range):

* ``t`` (the default): a Student-t interval over the per-seed values, n - 1 degrees of freedom.
  With 3 seeds its half-width is 4.30 standard errors; with one seed there is no interval.
* ``bootstrap``: a paired hierarchical bootstrap. Each resample draws seeds with replacement and,
  within each drawn seed and scene, that scene's evaluation targets with replacement (the same draw
  for every schedule, so numerator and denominator see the same targets); the cell is recomputed
  from the resampled per-target averages. It includes target-sampling variance, but resampling 5
  targets biases the maximum, minimum and standard deviation columns downward.
"""

from __future__ import annotations

import warnings
from typing import Sequence

import numpy as np
import pandas as pd

BASELINE = "drl1"
"""the schedule Table 1 and Figure 4 are normalised by (DRL 1 = 100)"""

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
    d = df.assign(ok_steps=df["steps"].where(df["success"].astype(bool)),
                  over_shortest=path_ratio(df))
    g = d.groupby(["schedule", "seed", "scene", "target"], sort=True)
    out = g.agg(avg_steps=("steps" if failures == "cap" else "ok_steps", "mean"), success_rate=("success", "mean"),
                trials=("steps", "size"), median_over_shortest=("over_shortest", "median")).reset_index()
    out["pair_failed"] = out["success_rate"] < 0.5  # more than 50% of the trials failed
    out["pair_within"] = out["median_over_shortest"] <= PAIR_WITHIN
    return out


PAIR_WITHIN = 2.0
"""a (target, scene) pair is reached "within 2x" when the median over its starts of steps / shortest
path is at most this (a failed trial counts at the cap, so more than half failing is never within)"""


def path_ratio(df: pd.DataFrame) -> pd.Series:
    """Steps over the shortest path, per episode (a failure at the cap; a shortest path of 0 as 1)."""
    return pd.Series(df["steps"].to_numpy(dtype=float) / np.maximum(df["shortest"].to_numpy(dtype=float), 1.0),
                     index=df.index)


def scene_stats(df: pd.DataFrame, failures: str = "cap") -> pd.DataFrame:
    """Max / min / mean / std over targets of the per-target average steps, per
    (schedule, seed, scene), targets without a value (no success, ``failures="successes"``) left
    out; the standard deviation is the population one (ddof = 0). The values Table 1 divides (it
    computes them with the same two functions, :func:`_target_grid` and :func:`_over_targets`)."""
    scheds, seeds, scenes, grid = _target_grid(df, failures)
    stats = _over_targets(grid)
    rows = [{"schedule": s, "seed": k, "scene": c, **dict(zip(STATS, map(float, stats[i, j, m])))}
            for i, s in enumerate(scheds) for j, k in enumerate(seeds) for m, c in enumerate(scenes)
            if np.isfinite(grid[i, j, m]).any()]
    return pd.DataFrame(rows, columns=["schedule", "seed", "scene", *STATS])


INTERVALS = {
    "t": "Student-t 95% interval over seeds (n - 1 degrees of freedom), DRL 1 = 100 within each seed and scene",
    "bootstrap": "paired hierarchical bootstrap 95% interval (seeds, then targets within each seed and scene), "
                 "DRL 1 = 100 within each seed and scene",
}

INTERVAL_SHORT = {"t": "95% t-interval over seeds", "bootstrap": "95% hierarchical bootstrap (seeds, targets)"}


def _target_grid(df: pd.DataFrame, failures: str) -> tuple[list[str], list, list[str], np.ndarray]:
    """Per-target average steps as an array [schedule, seed, scene, target slot] (NaN where a
    schedule has no value); slots number the targets of each (seed, scene) in id order."""
    pt = per_target(df, failures)
    scheds, seeds, scenes = (sorted(pt[c].unique()) for c in ("schedule", "seed", "scene"))
    slot = pt.groupby(["seed", "scene"])["target"].rank(method="dense").astype(int) - 1
    grid = np.full((len(scheds), len(seeds), len(scenes), int(slot.max()) + 1 if len(pt) else 0), np.nan)
    grid[pt["schedule"].map({s: i for i, s in enumerate(scheds)}).to_numpy(),
         pt["seed"].map({s: i for i, s in enumerate(seeds)}).to_numpy(),
         pt["scene"].map({s: i for i, s in enumerate(scenes)}).to_numpy(), slot.to_numpy()] = pt["avg_steps"].to_numpy()
    return scheds, seeds, scenes, grid


def _over_targets(grid: np.ndarray) -> np.ndarray:
    """STATS over the last (target) axis, NaNs left out: [..., target] -> [..., 4]."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN slices give NaN, as they should
        return np.stack([np.nanmax(grid, -1), np.nanmin(grid, -1), np.nanmean(grid, -1), np.nanstd(grid, -1)], -1)


def _within_seed(grid: np.ndarray, b: int) -> np.ndarray:
    """Each schedule's STATS over targets [schedule, seed, scene, stat] divided by the baseline's
    over the same targets (those both have a value for: under ``failures="successes"`` a target
    either never reached drops out of both sides, so the two are compared on one set of targets),
    of the same seed and scene, x 100; NaN where that value is zero or missing (never divided by)."""
    mine, base = _paired_over_targets(grid, grid[b:b + 1])
    ok = base > 0
    return np.where(ok, mine / np.where(ok, base, 1.0), np.nan) * 100.0


def _paired_over_targets(grid: np.ndarray, other: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_over_targets` of ``grid`` and of ``other`` (broadcast against it), both over the
    targets where both have a value. Under the cap reading every target has one, so this is
    :func:`_over_targets` of each."""
    other = np.broadcast_to(other, grid.shape)
    both = np.isfinite(grid) & np.isfinite(other)
    return _over_targets(np.where(both, grid, np.nan)), _over_targets(np.where(both, other, np.nan))


def _resampled(grid: np.ndarray, n_boot: int, seed: int):
    """The paired hierarchical bootstrap: ``n_boot`` resamples of ``grid`` [schedule, seed, scene,
    target], each drawing the seeds with replacement, then within each drawn seed and scene its
    targets with replacement; every schedule gets the same draws (they were trained and evaluated on
    the same seeds, scenes and targets). With a single seed it resamples which targets were drawn."""
    rng = np.random.default_rng(seed)
    n_seed, n_scene = grid.shape[1], grid.shape[2]
    valid = [[np.flatnonzero(~np.isnan(grid[:, k, c]).all(0)) for c in range(n_scene)] for k in range(n_seed)]
    for _ in range(n_boot):
        g = np.full_like(grid, np.nan)
        for kk, k in enumerate(rng.integers(0, n_seed, size=n_seed)):
            for c in range(n_scene):
                v = valid[k][c]
                if v.size:
                    g[:, kk, c, :v.size] = grid[:, k, c, v[rng.integers(0, v.size, size=v.size)]]
        yield g


def _quantile_interval(draws: np.ndarray, level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """The percentile interval of bootstrap ``draws`` over their first axis (NaN draws left out)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        lo, hi = np.nanquantile(draws, [0.5 - level / 2, 0.5 + level / 2], axis=0)
    return lo, hi


def _nanmean(x: np.ndarray, axis: int) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(x, axis=axis)


def t_interval(values: Sequence[float], level: float = 0.95) -> tuple[float, float, float]:
    """Mean and Student-t interval of ``values`` (NaNs left out); no interval (NaN, NaN) for
    fewer than two values."""
    from scipy import stats as st

    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return float("nan"), float("nan"), float("nan")
    m = float(x.mean())
    if x.size < 2:
        return m, float("nan"), float("nan")
    half = float(st.t.ppf(0.5 + level / 2, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size))
    return m, m - half, m + half


def normalised(df: pd.DataFrame, baseline: str = BASELINE, *, interval: str = "t", n_boot: int = 1000, seed: int = 0,
               failures: str = "cap") -> dict:
    """The core of Table 1 and Figure 4: within-seed normalised values with intervals.

    Returns ``schedules``, ``scenes``, ``seeds_used`` (per schedule, seeds with a value),
    ``table`` [schedule, stat, (value, lo, hi)] (scene-averaged), ``per_scene`` [schedule, scene,
    (value, lo, hi)] of the average-steps column, and ``zero_denominators`` [(seed, scene, stat)]."""
    if interval not in INTERVALS:
        raise ValueError(f"report.interval: {interval!r}; valid: {', '.join(INTERVALS)}")
    scheds, seeds, scenes, grid = _target_grid(df, failures)
    if baseline not in scheds:
        raise ValueError(f"the baseline schedule '{baseline}' has no evaluation records")
    b = scheds.index(baseline)
    stats = _over_targets(grid)                                   # [sched, seed, scene, stat]
    zero = [(seeds[k], scenes[c], STATS[j]) for k, c, j in zip(*np.nonzero(stats[b] == 0))]
    ratio = _within_seed(grid, b)                                 # [sched, seed, scene, stat]
    per_seed = _nanmean(ratio, 2)                                 # [sched, seed, stat]
    table = np.full((len(scheds), len(STATS), 3), np.nan)
    per_scene = np.full((len(scheds), len(scenes), 3), np.nan)
    if interval == "t":
        for i in range(len(scheds)):
            for j in range(len(STATS)):
                table[i, j] = t_interval(per_seed[i, :, j])
            for c in range(len(scenes)):
                per_scene[i, c] = t_interval(ratio[i, :, c, STATS.index("mean")])
    else:
        draws_t = np.empty((n_boot, len(scheds), len(STATS)))
        draws_s = np.empty((n_boot, len(scheds), grid.shape[2]))
        for r, g in enumerate(_resampled(grid, n_boot, seed)):
            rr = _within_seed(g, b)
            draws_t[r] = _nanmean(_nanmean(rr, 2), 1)
            draws_s[r] = _nanmean(rr[..., STATS.index("mean")], 1)
        table[..., 0] = _nanmean(per_seed, 1)
        table[..., 1], table[..., 2] = _quantile_interval(draws_t)
        per_scene[..., 0] = _nanmean(ratio[..., STATS.index("mean")], 1)
        per_scene[..., 1], per_scene[..., 2] = _quantile_interval(draws_s)
    seeds_used = {s: int(np.isfinite(per_seed[i, :, STATS.index("mean")]).sum()) for i, s in enumerate(scheds)}
    return {"schedules": scheds, "scenes": scenes, "seeds_used": seeds_used, "table": table,
            "per_scene": per_scene, "zero_denominators": zero}


def cap_bound_share(df: pd.DataFrame, baseline: str = BASELINE, failures: str = "cap") -> pd.DataFrame:
    """Per schedule and Table 1 column, the share of (seed, scene) pairs whose cell is set by the
    step cap rather than by the policy: the schedule's or the baseline's statistic is, for the
    maximum, over a set of targets one of which failed (more than half its trials, so its average
    is above half the cap), for the other columns, over targets more than half of which failed.
    Such a ratio compares two caps (cap / cap = 100), not two policies. All zero under
    ``failures="successes"``, which leaves failed trials out."""
    pt = per_target(df, failures)
    scheds = sorted(pt["schedule"].unique())
    if failures != "cap" or baseline not in scheds:
        return pd.DataFrame(0.0, index=pd.Index(scheds, name="schedule"), columns=list(STATS))
    share = pt.groupby(["schedule", "seed", "scene"])["pair_failed"].agg(["any", "mean"])
    bound = pd.DataFrame({stat: share["any"] if stat == "max" else share["mean"] > 0.5 for stat in STATS})
    base = bound.xs(baseline, level="schedule")  # [seed, scene] -> the baseline's flags, beside every row
    pairs = bound.index.droplevel("schedule")
    either = bound.to_numpy() | base.reindex(pairs, fill_value=False).to_numpy(dtype=bool)
    return pd.DataFrame(either, index=bound.index, columns=bound.columns).groupby(level="schedule").mean()


def table1(df: pd.DataFrame, baseline: str = BASELINE, *, interval: str = "t", n_boot: int = 1000, seed: int = 0,
           order: Sequence[str] | None = None, failures: str = "cap") -> pd.DataFrame:
    """The study's Table 1 with 95% intervals (``interval``, see the module docstring): one row per
    schedule, columns ``<stat>``, ``<stat>_lo``, ``<stat>_hi`` for stat in max, min, mean, std,
    ``seeds`` (seeds with a value) and ``failure_rate`` (the share of failed trials, mean over seeds
    and scenes). ``attrs``: ``interval`` (the method, in words) and ``zero_denominators``."""
    core = normalised(df, baseline, interval=interval, n_boot=n_boot, seed=seed, failures=failures)
    table = pd.DataFrame(index=pd.Index(core["schedules"], name="schedule"))
    for j, stat in enumerate(STATS):
        table[stat] = core["table"][:, j, 0]
    for j, stat in enumerate(STATS):
        table[f"{stat}_lo"] = core["table"][:, j, 1]
        table[f"{stat}_hi"] = core["table"][:, j, 2]
    table["seeds"] = pd.Series(core["seeds_used"])
    fr = (1.0 - df["success"].astype(float)).groupby([df["schedule"], df["seed"], df["scene"]]).mean()
    table["failure_rate"] = fr.groupby(level=["schedule", "scene"]).mean().groupby(level="schedule").mean()
    if order is not None:
        table = table.reindex([s for s in order if s in table.index])
    table.attrs["interval"] = INTERVALS[interval]
    table.attrs["zero_denominators"] = core["zero_denominators"]
    table.attrs["cap_bound"] = cap_bound_share(df, baseline, failures).reindex(table.index)
    return table


def spl(df: pd.DataFrame) -> pd.Series:
    """Success weighted by (normalised inverse) path length, per episode:
    ``success * shortest / max(steps, shortest)``."""
    steps = df["steps"].to_numpy(dtype=float)
    shortest = df["shortest"].to_numpy(dtype=float)
    return pd.Series(df["success"].to_numpy(dtype=float) * shortest / np.maximum(np.maximum(steps, shortest), 1.0),
                     index=df.index)


def summary(df: pd.DataFrame) -> pd.DataFrame:
    """Absolute numbers per schedule: average steps, success rate, SPL, failed pairs and the share
    of pairs reached within 2x the shortest path (:data:`PAIR_WITHIN`); mean and min/max over seeds."""
    check_records(df)
    d = df.assign(spl=spl(df))
    per_seed = d.groupby(["schedule", "seed"]).agg(avg_steps=("steps", "mean"), success_rate=("success", "mean"),
                                                    spl=("spl", "mean"))
    pairs = per_target(df).groupby(["schedule", "seed"])
    per_seed["failed_pairs"] = pairs["pair_failed"].sum()
    per_seed["pairs_within"] = pairs["pair_within"].mean()
    return per_seed.groupby(level="schedule").agg(["mean", "min", "max"])


# -- the log scale (report.aggregation: geometric) -----------------------------------------------
AGGREGATIONS = ("arithmetic", "geometric")
"""``arithmetic``: Table 1 as the study computes it (ratios to DRL 1 averaged, t-interval over
seeds; claims by non-overlapping intervals); ``geometric``: ratios on the log scale and paired claims"""

GEOMETRIC_INTERVALS = {
    "t": "geometric mean over seeds of each seed's mean over scenes of log(schedule / DRL 1), Student-t 95% "
         "interval over seeds on the log scale (n - 1 degrees of freedom), shown as ratios x 100",
    "bootstrap": "geometric mean over seeds of each seed's mean over scenes of log(schedule / DRL 1), paired "
                 "hierarchical bootstrap 95% interval of it (seeds, then targets within each seed and scene) on the "
                 "log scale, shown as ratios x 100",
}


def _log(x: np.ndarray) -> np.ndarray:
    """log of ``x``, NaN where it is missing or not positive (a log ratio needs both sides > 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(x > 0, np.log(np.where(x > 0, x, 1.0)), np.nan)


def _log_ratios(grid: np.ndarray, b: int) -> np.ndarray:
    """log(schedule's stat / baseline's stat) [schedule, seed, scene, stat], both over the targets
    both have a value for (:func:`_paired_over_targets`)."""
    mine, base = _paired_over_targets(grid, grid[b:b + 1])
    return _log(mine) - _log(base)


def _paired_log_differences(grid: np.ndarray, b: int) -> np.ndarray:
    """Per seed, the mean over scenes of log(schedule's stat / schedule ``b``'s) [schedule, seed, stat]."""
    return _nanmean(_log_ratios(grid, b), 2)


def _log_cells(grid: np.ndarray, b: int, interval: str, n_boot: int, seed: int) -> np.ndarray:
    """(mean, lo, hi) over seeds of :func:`_paired_log_differences` [schedule, stat, 3], the interval by
    ``interval`` (:data:`GEOMETRIC_INTERVALS`)."""
    if interval not in GEOMETRIC_INTERVALS:
        raise ValueError(f"report.interval: {interval!r}; valid: {', '.join(GEOMETRIC_INTERVALS)}")
    per_seed = _paired_log_differences(grid, b)
    if interval == "t":
        return np.array([[t_interval(per_seed[i, :, j]) for j in range(per_seed.shape[2])]
                         for i in range(per_seed.shape[0])]).reshape(per_seed.shape[0], per_seed.shape[2], 3)
    draws = np.stack([_nanmean(_paired_log_differences(g, b), 1) for g in _resampled(grid, n_boot, seed)])
    cells = np.empty(per_seed.shape[:1] + per_seed.shape[2:] + (3,))
    cells[..., 0] = _nanmean(per_seed, 1)
    cells[..., 1], cells[..., 2] = _quantile_interval(draws)
    return cells


def paired_log_ratio(df: pd.DataFrame, a: str, b: str, stat: str = "mean", *, failures: str = "cap",
                     interval: str = "t", n_boot: int = 1000, seed: int = 0) -> tuple[float, float, float, int]:
    """The paired comparison of schedules ``a`` and ``b``: for each seed, the mean over scenes of
    log(a's ``stat`` / b's ``stat``) on the same seed and scene (both trained and evaluated on the
    same split, and over the targets both have a value for), then the mean over seeds and its 95%
    interval (``interval``: Student-t over seeds, or the paired hierarchical bootstrap of seeds and
    targets), and the number of seeds. exp() of the three is the geometric-mean ratio a / b and its
    interval."""
    scheds, _, _, grid = _target_grid(df, failures)
    if a not in scheds or b not in scheds:
        return float("nan"), float("nan"), float("nan"), 0
    pair = grid[[scheds.index(a), scheds.index(b)]]
    m, lo, hi = _log_cells(pair, 1, interval, n_boot, seed)[0, STATS.index(stat)]
    n = int(np.isfinite(_paired_log_differences(pair, 1)[0, :, STATS.index(stat)]).sum())
    return float(m), float(lo), float(hi), n


def geometric_table1(df: pd.DataFrame, baseline: str = BASELINE, *, order: Sequence[str] | None = None,
                     failures: str = "cap", interval: str = "t", n_boot: int = 1000, seed: int = 0) -> pd.DataFrame:
    """Table 1 on the log scale, in :func:`table1`'s columns: each cell 100 x exp of the mean over
    seeds of :func:`paired_log_ratio` against ``baseline``, its interval likewise (``interval``,
    :data:`GEOMETRIC_INTERVALS`; the bootstrap draws once for every schedule); ``seeds``: seeds
    with a value; ``failure_rate`` as in :func:`table1`. ``attrs``: ``interval`` (the method) and
    ``dropped``: the (schedule, seed, scene, stat) cells left out for a missing or zero value on
    either side, which :func:`table1` names only for the baseline's zeros."""
    scheds, seeds, scenes, grid = _target_grid(df, failures)
    if baseline not in scheds:
        raise ValueError(f"the baseline schedule '{baseline}' has no evaluation records")
    b = scheds.index(baseline)
    stats = _over_targets(grid)
    diff = _log_ratios(grid, b)                                   # [sched, seed, scene, stat]
    per_seed = _nanmean(diff, 2)                                  # [sched, seed, stat]
    table = pd.DataFrame(index=pd.Index(scheds, name="schedule"))
    cells = _log_cells(grid, b, interval, n_boot, seed)           # [sched, stat, (mean, lo, hi)]
    for j, stat in enumerate(STATS):
        table[stat] = 100.0 * np.exp(cells[:, j, 0])
    for j, stat in enumerate(STATS):
        table[f"{stat}_lo"] = 100.0 * np.exp(cells[:, j, 1])
        table[f"{stat}_hi"] = 100.0 * np.exp(cells[:, j, 2])
    table["seeds"] = np.isfinite(per_seed[:, :, STATS.index("mean")]).sum(1)
    fr = (1.0 - df["success"].astype(float)).groupby([df["schedule"], df["seed"], df["scene"]]).mean()
    table["failure_rate"] = fr.groupby(level=["schedule", "scene"]).mean().groupby(level="schedule").mean()
    present = np.isfinite(stats)
    dropped = [(scheds[i], seeds[k], scenes[c], STATS[j]) for i, k, c, j in zip(*np.nonzero(np.isnan(diff)))
               if present[i, k, c].any() and present[b, k, c].any()]
    if order is not None:
        table = table.reindex([s for s in order if s in table.index])
    table.attrs["interval"] = GEOMETRIC_INTERVALS[interval]
    table.attrs["dropped"] = dropped
    table.attrs["cap_bound"] = cap_bound_share(df, baseline, failures).reindex(table.index)
    return table
