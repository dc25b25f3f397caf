"""The navigation study's report: Table 1, Figure 4 and the claims, from evaluation records only.

Pure functions from DataFrames to DataFrames, text and figures; the report stage
(:mod:`pipeline.stages.report`) reads the stage outputs and writes files.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from pipeline.common.params import get
from pipeline.nav.algorithms.registry import ALGORITHMS
from pipeline.nav.metrics import BASELINE, STAT_LABELS, STATS, normalised, paired_log_ratio, per_target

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
          "il1_drl1": "IL 1 + DRL 1", "dagger1": "DAgger 1 (beyond the study)", "dagger2": "DAgger 2 (beyond the study)",
          "il1_dagger1": "IL 1 + DAgger 1 (beyond the study)", "random": "random policy",
          "oracle": "shortest path (oracle)"}


def label(schedule: str) -> str:
    return LABELS.get(schedule, schedule)


def _cell(row: pd.Series, stat: str) -> str:
    v, lo, hi = row[stat], row[f"{stat}_lo"], row[f"{stat}_hi"]
    if not np.isfinite(v):
        return "n/a"
    return f"{v:.1f} [{lo:.1f}, {hi:.1f}]"


CAP_MARK = " ‡"


def table1_markdown(table: pd.DataFrame) -> str:
    """Our Table 1 (mean [95% interval] over seeds) with the study's value beside each cell, the
    interval method and any zero DRL 1 values (``table.attrs``) written under it."""
    head = "| schedule | seeds | " + " | ".join(f"{STAT_LABELS[s]} (ours) | (study)" for s in STATS) + \
        " | failed trials |"
    sep = "|" + "---|" * (3 + 2 * len(STATS))
    lines = [head, sep]
    bound = table.attrs.get("cap_bound")
    bound = bound if isinstance(bound, pd.DataFrame) else pd.DataFrame()
    for sched, row in table.iterrows():
        study = STUDY_TABLE1.get(sched)
        cells = []
        for i, stat in enumerate(STATS):
            flag = CAP_MARK if stat in bound.columns and sched in bound.index and bound.loc[sched, stat] >= 0.5 else ""
            cells += [_cell(row, stat) + flag, f"{study[i]:.1f}" if study else "-"]
        fr = row.get("failure_rate", float("nan"))
        n = row.get("seeds", float("nan"))
        lines.append(f"| {label(sched)} | {int(n) if np.isfinite(n) else 0} | " + " | ".join(cells) +
                     (f" | {fr:.1%} |" if np.isfinite(fr) else " | - |"))
    notes = []
    if table.attrs.get("interval"):
        notes.append(f"Intervals: {table.attrs['interval']}; \"n/a\" where there is no value, "
                     "[nan, nan] where one seed gives no interval.")
    if len(bound) and (bound >= 0.5).to_numpy().any():
        notes.append(f"{CAP_MARK.strip()}: in at least half of the (seed, scene) pairs, the schedule's or DRL 1's value "
                     "in this column is set by the step cap (for Maximum, one of the targets failed more than half "
                     "its trials; for the other columns, more than half of the targets did), so the cell measures "
                     "failures at the cap, not path lengths (cap / cap = 100).")
    zero = table.attrs.get("zero_denominators") or []
    if zero:
        notes.append("DRL 1's value is 0, so these (seed, scene, column) cells are left out rather than divided by: "
                     + ", ".join(f"({k}, {c}, {st})" for k, c, st in zero) + ".")
    return "\n".join(lines) + "\n" + ("\n" + "\n\n".join(notes) + "\n" if notes else "")


def figure4_data(records: pd.DataFrame, baseline: str = BASELINE, *, interval: str = "t", n_boot: int = 500,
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


# -- generalisation against novelty -----------------------------------------------------------
def novelty(distance: np.ndarray, train_targets: Sequence[int], eval_targets: Sequence[int]) -> dict[int, int]:
    """For every evaluation target, the steps from the nearest training target to it
    (``distance[i, j]`` = steps from i to j; -1 when no training target reaches it)."""
    d = np.asarray(distance)[np.asarray(list(train_targets), dtype=int)][:, np.asarray(list(eval_targets), dtype=int)]
    d = np.where(d < 0, np.iinfo(np.int64).max, d.astype(np.int64)).min(axis=0)
    return {int(t): int(v) if v != np.iinfo(np.int64).max else -1 for t, v in zip(eval_targets, d)}


def lookalike_of(features: np.ndarray, distance: np.ndarray, train_targets: Sequence[int],
                 eval_targets: Sequence[int]) -> dict[int, tuple[int, float, int]]:
    """For every evaluation target, the training target whose features point most nearly the
    same way (the one a policy that knows its training targets would take it for): that state,
    their cosine and the steps from it to the evaluation target (-1: unreachable or no training
    target)."""
    from pipeline.scenes.lookalikes import most_alike

    evals = np.asarray(list(eval_targets), dtype=int)
    alike, cosine = most_alike(features, evals, np.asarray(list(train_targets), dtype=int))
    d = np.asarray(distance)
    return {int(t): (int(a), float(c), int(d[a, t]) if a >= 0 else -1) for t, a, c in zip(evals, alike, cosine)}


def novelty_data(records: pd.DataFrame, novelty_table: pd.DataFrame) -> pd.DataFrame:
    """One row per (schedule, seed, scene, target): mean episode length over the mean shortest
    path (failures at the cap), success rate and, where the records have ``final_distance``, the
    median distance from the target at which failed trials ended, beside the target's novelty
    columns; ``novelty_table`` has ``scene``, ``target``, ``novelty`` (and possibly its look-alike
    columns) and, when splits differ per seed, ``seed``."""
    keys4 = ["schedule", "seed", "scene", "target"]
    g = records.groupby(keys4, sort=True)
    per = g.agg(steps=("steps", "mean"), shortest=("shortest", "mean"), success_rate=("success", "mean")).reset_index()
    per["ratio"] = per["steps"] / per["shortest"].clip(lower=1.0)
    if "final_distance" in records.columns:
        failed = records[~records["success"].astype(bool)].groupby(keys4)["final_distance"].median()
        per = per.merge(failed.rename("failed_final_distance").reset_index(), on=keys4, how="left")
    keys = [k for k in ("seed", "scene", "target") if k in novelty_table.columns]
    return per.merge(novelty_table, on=keys, how="left", validate="many_to_one")


def novelty_markdown(data: pd.DataFrame, order: Sequence[str]) -> str:
    """Mean length / shortest path per schedule in bands of novelty, with the number of
    (target, seed) pairs in each band."""
    bands = [(0, 2, "1-2"), (3, 5, "3-5"), (6, 10, "6-10"), (11, 10**9, "> 10")]
    d = data[data.novelty >= 0]
    lines = []
    if d.novelty.nunique() == 1:
        n = int(d.novelty.iloc[0])
        lines += [f"Every unseen target is {n} step{'s' if n != 1 else ''} from a training target here, so this axis "
                  "does not vary (with every other state a training target, it cannot); the look-alike's "
                  "distance, below, does.", ""]
    lines += _banded_rows(d, order, "novelty", bands, "ratio", "{:.2f}")
    return "\n".join(lines) + "\n"


def _banded_rows(d: pd.DataFrame, order: Sequence[str], axis: str, bands, value: str, fmt: str) -> list[str]:
    """A Markdown table: per schedule, the mean of ``value`` in each band ``(lo, hi, name)`` of
    ``axis`` with the number of rows in it, and Spearman's rank correlation of the two."""
    lines = ["| schedule | " + " | ".join(f"{b[2]} steps" for b in bands) + " | Spearman rho |",
             "|---|" + "---|" * (len(bands) + 1)]
    for sched in [s for s in order if s in set(d.schedule)]:
        x = d[d.schedule == sched]
        cells = []
        for lo, hi, _ in bands:
            y = x[(x[axis] >= lo) & (x[axis] <= hi)]
            cells.append(f"{fmt.format(y[value].mean())} (n={len(y)})" if len(y) else "-")
        rho = x[axis].rank().corr(x[value].rank()) if len(x) > 2 else float("nan")
        lines.append(f"| {label(sched)} | " + " | ".join(cells) + f" | {rho:.2f} |")
    return lines


LOOKALIKE_BANDS = [(0, 2, "1-2"), (3, 7, "3-7"), (8, 15, "8-15"), (16, 10**9, "> 15")]


def lookalike_markdown(data: pd.DataFrame, order: Sequence[str]) -> str:
    """Success rate per schedule in bands of the look-alike's distance (steps from the training
    target most like the unseen target to it), with the number of (target, seed) pairs; rho:
    Spearman's rank correlation of that distance and the success rate."""
    d = data[data.lookalike_distance >= 0]
    lines = _banded_rows(d, order, "lookalike_distance", LOOKALIKE_BANDS, "success_rate", "{:.1%}")
    targets = d.drop_duplicates([c for c in ("seed", "scene", "target") if c in d.columns])
    twins = int((targets.lookalike_cosine >= TWIN_COSINE).sum())
    lines += ["", f"Look-alike cosines of the unseen targets: {targets.lookalike_cosine.min():.3f} to "
              f"{targets.lookalike_cosine.max():.3f}. " +
              (f"No unseen target has a twin (a look-alike at cosine >= {TWIN_COSINE}: one picture to the network), "
               "so Table 1 without twin targets is Table 1." if not twins else
               f"{twins} of {len(targets)} target-seed pairs have a twin (cosine >= {TWIN_COSINE}: one picture to "
               "the network); no image-goal policy can be expected to tell them from their twin.")]
    return "\n".join(lines) + "\n"


TWIN_COSINE = 0.99  # a look-alike this close is one picture to the network (the scenes' twin check)


def hard_targets(data: pd.DataFrame, trained: Sequence[str], reference: str = "random",
                 below: float = 0.9) -> pd.DataFrame:
    """The unseen targets on which the trained schedules, on average, reach the target in fewer
    than ``below`` of their trials, hardest first: ``seed, scene, target, success_rate`` (mean
    over ``trained``), ``ended`` (median over them of where failed trials ended, when known),
    ``shortest``, the look-alike columns, and ``reference`` (that policy's success rate)."""
    keys = ["seed", "scene", "target"]
    t = data[data.schedule.isin(trained)]
    agg = {"success_rate": ("success_rate", "mean")}
    if "failed_final_distance" in t.columns:
        agg["ended"] = ("failed_final_distance", "median")
    per = t.groupby(keys).agg(**agg).reset_index()
    cols = [c for c in ("shortest", "lookalike", "lookalike_cosine", "lookalike_distance") if c in data.columns]
    per = per.merge(data.groupby(keys)[cols].first().reset_index(), on=keys, how="left")
    ref = data[data.schedule == reference].set_index(keys)["success_rate"].rename("reference")
    per = per.merge(ref.reset_index(), on=keys, how="left")
    return per[per.success_rate < below].sort_values(["success_rate", "scene", "target"]).reset_index(drop=True)


def hard_targets_markdown(hard: pd.DataFrame, reference: str = "random", below: float = 0.9) -> str:
    """The rows of :func:`hard_targets` (called with the same ``reference`` and ``below``) as a
    table: the target, its look-alike (state, cosine, steps from it), the trained schedules' mean
    success and where their failed trials ended, and the ``reference`` policy's success on the
    same trials."""
    if not len(hard):
        return f"No unseen target is reached in fewer than {below:.0%} of the trained schedules' trials.\n"
    lines = [f"The unseen targets the trained schedules reach in fewer than {below:.0%} of their trials (mean over "
             "the schedules), hardest first:", "",
             "| seed | scene | target | shortest path | look-alike: state, cosine, steps from it | trained: success "
             "| failed trials ended (steps from the target, median) | " + label(reference) + ": success |",
             "|---|---|---|---|---|---|---|---|"]
    for r in hard.itertuples(index=False):
        ended = getattr(r, "ended", float("nan"))
        lines.append(f"| {r.seed} | {r.scene} | {r.target} | {r.shortest:.1f} | {r.lookalike}, {r.lookalike_cosine:.3f}, "
                     f"{r.lookalike_distance} | {r.success_rate:.1%} | {'-' if not np.isfinite(ended) else f'{ended:.0f}'} | "
                     f"{'-' if not np.isfinite(r.reference) else f'{r.reference:.1%}'} |")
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


# (first, second, column, claim, the study's numbers, the study says first < second)
CLAIMS = (
    ("il2", "drl2", "mean", "IL 2 beats DRL 2 in average steps", "71.6 vs 98.5", True),
    ("il1", "drl1", "mean", "IL 1 is worse than DRL 1", "282.2 vs 100", False),
    ("drl1_il1", "drl1", "mean", "DRL 1 + IL 1 is worse than DRL 1", "290.2 vs 100", False),
    ("il1_drl1", "drl1", "mean", "IL 1 + DRL 1 is close to DRL 1 (within 15%)", "112.8 vs 100", None),
    ("il2", "drl2", "min", "IL's minimum steps are far below DRL's (IL 2 vs DRL 2)", "20.1 vs 81.6", True),
    ("il1", "drl1", "min", "IL's minimum steps are far below DRL's (IL 1 vs DRL 1)", "38.4 vs 100", True),
)
"""The study's claims, in :func:`claims`' order; ``None``: "close to" (within 15%)"""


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

    out = []
    for a, b, stat, text, study, less in CLAIMS:
        if less is not None:
            out.append(compare(a, b, stat, text, study, less=less))
            continue
        close = _interval(table, a, stat)
        if close is None:
            out.append({"claim": text, "study": study, "ours": "-", "verdict": "not run"})
        else:
            ok = seeds.get(a, 2) >= 2
            out.append({"claim": text, "study": study, "ours": f"{close[0]:.1f} [{close[1]:.1f}, {close[2]:.1f}]",
                        "verdict": close_verdict(close) if ok else "inconclusive"})
    return out


INTERVAL_PHRASES = {"t": "a Student-t interval over seeds",
                    "bootstrap": "a paired hierarchical bootstrap interval (seeds, then targets within each seed and "
                                 "scene)"}
"""each ``report.interval`` method in words, for the log scale's table and claims"""


def paired_rule(interval: str = "t") -> str:
    """The paired verdicts' rule, in words, for the interval method ``interval``."""
    return ("Verdicts, paired: for each seed, the mean over scenes of log(first / second schedule) on the same "
            f"seed, scene and targets; {INTERVAL_PHRASES[interval]}, 95%, of their mean, shown as the "
            "geometric-mean ratio first / second [interval]. **reproduced** when the interval lies wholly on the study's side of 1, "
            "**not reproduced** when wholly on the other side, **inconclusive** when it holds 1 or there are fewer "
            "than two seeds (one seed's interval covers which targets were drawn, not how training varies: one "
            "DRL seed moved by 21 points of success between two CPUs); for \"close to\", reproduced when it lies "
            "within [0.85, 1.15], not reproduced when wholly outside, else inconclusive.")


def paired_claims(records: pd.DataFrame, *, failures: str = "cap", interval: str = "t",
                  n_boot: int = 1000) -> list[dict[str, str]]:
    """Each claim with a paired verdict (:func:`paired_rule`) from
    :func:`pipeline.nav.metrics.paired_log_ratio`, or "not run"."""
    out = []
    for a, b, stat, text, study, less in CLAIMS:
        m, lo, hi, n = paired_log_ratio(records, a, b, stat, failures=failures, interval=interval, n_boot=n_boot)
        if n == 0:
            out.append({"claim": text, "study": study, "ours": "-", "verdict": "not run"})
            continue
        ratio = tuple(math.exp(x) for x in (m, lo, hi))
        ours = f"{label(a)} / {label(b)} = {ratio[0]:.2f} [{ratio[1]:.2f}, {ratio[2]:.2f}] ({n} seed{'s' if n > 1 else ''})"
        if n < 2:
            v = "inconclusive"
        elif less is None:  # the ratio's interval against the band 1 +- 15%
            v = close_verdict(ratio, target=1.0)
        else:  # the log ratio's interval against the point 0
            v = verdict((m, lo, hi), (0.0, 0.0, 0.0), less=less)
        out.append({"claim": text, "study": study, "ours": ours, "verdict": v})
    return out


def claims_markdown(rows: Sequence[Mapping[str, str]], rule: str = VERDICT_RULE) -> str:
    lines = ["| claim of the study | study | ours (mean [95% interval]) | verdict |", "|---|---|---|---|"]
    lines += [f"| {r['claim']} | {r['study']} | {r['ours']} | **{r['verdict']}** |" for r in rows]
    return "\n".join(lines) + "\n\n" + rule + "\n"


def absolute_markdown(records: pd.DataFrame, order: Sequence[str]) -> str:
    """Absolute numbers per schedule: average steps, success rate, SPL, failed pairs, pairs within
    2x the shortest path (mean over seeds, with the range across seeds)."""
    from pipeline.nav.metrics import summary

    s = summary(records)
    lines = ["| schedule | average steps | success rate | SPL | failed target pairs | pairs within 2x shortest |",
             "|---|---|---|---|---|---|"]
    for sched in [o for o in order if o in s.index]:
        r = s.loc[sched]

        def f(col, fmt):
            return f"{fmt.format(r[(col, 'mean')])} ({fmt.format(r[(col, 'min')])}-{fmt.format(r[(col, 'max')])})"

        lines.append(f"| {label(sched)} | {f('avg_steps', '{:.1f}')} | {f('success_rate', '{:.1%}')} | "
                     f"{f('spl', '{:.3f}')} | {f('failed_pairs', '{:.1f}')} | {f('pairs_within', '{:.1%}')} |")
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


READINGS = {"cap": "a failed trial counts at the step cap (as the study most likely counted)",
            "successes": "over successful trials only, each schedule and DRL 1 over the targets both reached "
                          "(read beside the failed trials)"}


TABLE1_INTRO = ("Mean over seeds [95% interval], each seed normalised per scene so that DRL 1's same seed = 100, "
                "then averaged over scenes; the study's value beside each cell; the interval method is named under "
                "each table.")


def geometric_intro(interval: str = "t") -> str:
    """Table 1's opening sentence on the log scale, for the interval method ``interval``."""
    return ("Geometric mean over seeds [95% interval] (`report.aggregation: geometric`): for each seed, the "
            f"mean over scenes of log(schedule / DRL 1's same seed and scene), then {INTERVAL_PHRASES[interval]} on "
            "that scale, shown as ratios x 100 (DRL 1 = 100); the study's (arithmetic) value beside each "
            "cell; our arithmetic reading follows. Figure 4 stays arithmetic.")


def render_index(params, facts, phases, ev, t1_md, abs_md, claims, gen_md, has_gen, has_traces, report_s, *,
                 has_curves: bool = False, nov_md: str = "", alike_md: str = "", unseen_md: str = "",
                 table_intro: str = TABLE1_INTRO,
                 claims_rule: str = VERDICT_RULE) -> str:
    schedules = list(get(params, "train.schedule_names"))
    seeds = [int(s) for s in get(params, "train.seeds")]
    lines = ["# Imitation vs. reinforcement learning for target-driven navigation: results", ""]
    lines += ["Generated by `dvc repro` from stage outputs only; every number below is recomputed from "
              "`evaluations/` and `data/scenes/`.", ""]
    lines += ["## What was run", ""]
    src = ", ".join(sorted(set(facts.source)))
    enc = ", ".join(sorted(set(facts.encoder)))
    lines += [f"- scene source: **{src}**; encoder: **{enc}** (D = {', '.join(map(str, sorted(set(facts.feature_dim))))})"]
    if "miniworld" in src:
        lines += ["- the scenes are MiniWorld stand-ins named after the study's AI2-THOR scenes, not the THOR scenes "
                  "themselves; the features are EfficientNet-Lite0 ImageNet features, not ResNet-50"]
    lines += [f"- seeds: {seeds}; evaluation: {get(params, 'splits.num_eval_targets')} unseen targets per scene x "
              f"{get(params, 'splits.num_starts')} starts, stochastic policy, cap {get(params, 'evaluation.max_steps')} steps",
              _protocol_line(params),
              _unit_line(params, phases), ""]
    lines += ["| scene | states | D | build (s) |", "|---|---|---|---|"]
    lines += [f"| {r.scene} | {r.states} | {r.feature_dim} | {r.build_seconds:.1f} |" for r in facts.itertuples()]
    lines += ["", "### Schedules and training wall time", ""]
    lines += ["| schedule | phases | wall time per phase, mean over seeds (s) | end of each phase, mean over seeds |",
              "|---|---|---|---|"]
    for sched in schedules:
        spec = get(params, f"schedules.{sched}")
        ph = phases[phases.schedule == sched] if len(phases) else phases
        walls = ph.groupby("phase")["wall_seconds"].mean().round(1).tolist() if len(ph) and "wall_seconds" in ph else []
        desc = " -> ".join(f"{p['algorithm']} {_budget(p)}" + (f" at lr {p['lr']:g}" if p.get("lr") is not None else "")
                           for p in spec["phases"])
        lines.append(f"| {label(sched)} | {desc} | {walls} | {_phase_ends(ph)} |")
    cap = get(params, "train.monitor.max_steps")
    lines += ["", "End of each phase, measured by the training monitor on fixed episodes and samples: `len/sp` is "
              "the stochastic policy's mean episode length over the mean shortest path to the *training* targets "
              f"(cap {cap} steps, a failure counts at the cap), `unseen` the same to the unseen evaluation targets; "
              "BC accuracy is the share of samples whose most likely action is optimal, on the training targets' "
              "samples and on the unseen targets' samples (held out)."]
    if has_curves:
        lines += ["", "### Evaluation versus training time", "",
                  "The study's claim that IL needs less training time, as curves: the monitor's measurements "
                  "during every phase against training seconds (monitoring time excluded).", "",
                  "![evaluation vs training time](learning_curves.png)"]
    if len(ev):
        lines += ["", f"Evaluation: {ev.wall_seconds.sum():.0f} s in all for {int(ev.agent_steps.sum()):,} agent-steps "
                  f"({ev.agent_steps.sum() / max(ev.wall_seconds.sum(), 1e-9):,.0f} agent-steps/s)."]
    lines += ["", "## Table 1", "", table_intro, "",
              t1_md, "![Figure 4](figure4.png)", "", "## Claims of the study", "", claims_markdown(claims, claims_rule),
              "(The study's prose swaps the two mixed orders; its table is the reference used here.)", "",
              "## Absolute numbers", "", abs_md,
              "Pairs within 2x shortest: the share of unseen (scene, target) pairs whose median over starts of "
              "steps / shortest path is at most 2 (a failure counts at the cap).", ""]
    if nov_md:
        lines += ["## Generalisation against novelty", "",
                  "Each unseen target's distance from the nearest training target of its scene (steps from that "
                  "training target to it), against the mean episode length over the mean shortest path on it "
                  "(failures at the cap). A method that generalises stays flat; one that memorises rises with "
                  "the distance. Cells: mean ratio (number of target-seed pairs); rho: Spearman's rank "
                  "correlation of distance and ratio.", "", nov_md, "![novelty](novelty.png)", ""]
    if alike_md:
        lines += ["## Unseen targets and their look-alikes", "",
                  "An unseen target's look-alike is the training target whose features (what the network sees of "
                  "a view) are most like its own: a policy that knows its training targets and takes the unseen "
                  "one for that one walks to it instead. Cells: success rate in bands of the steps from the "
                  "look-alike to the unseen target (number of target-seed pairs); rho: Spearman's rank correlation "
                  "of that distance and the success rate. The random walk, which looks at nothing, is the "
                  "control.", "", alike_md, "![look-alikes](lookalikes.png)", ""]
    if unseen_md:
        lines += ["## A scene the network never saw", "", unseen_md]
    if has_gen:
        lines += ["## Re-implementation study: generalisation of the DRL model", "",
                  f"Model: `{get(params, 'generalisation.schedule')}`; episodes run to {get(params, 'generalisation.max_steps')} "
                  f"steps, also scored at {', '.join(map(str, get(params, 'generalisation').get('short_caps', [])))} "
                  "(`*_<cap>` columns); near targets are 1 and 2 moves (0.5 m, 1 m) from a trained target, same heading; "
                  "`other_scene` is another scene's head on a trained scene.",
                  "", gen_md, "![generalisation](generalisation.png)", ""]
        if has_traces:
            lines += ["![trajectories](trajectories.png)", ""]
    lines += ["## Scenes", ""]
    lines += [f"- {n}: [map](scenes/{n}/{n}_map.png), [views](scenes/{n}/{n}_views.png), "
              f"[most alike views](scenes/{n}/{n}_lookalikes.png)" for n in facts.scene]
    lines += ["", f"_Report built in {report_s:.1f} s._", ""]
    return "\n".join(lines)


def _phase_ends(ph: pd.DataFrame) -> str:
    parts = []
    for i, grp in ph.groupby("phase") if len(ph) else []:
        def mean(key: str) -> float:
            return float(grp[key].mean()) if key in grp and grp[key].notna().any() else float("nan")

        bits = []
        if np.isfinite(mean("final_length_ratio")):
            bits.append(f"len/sp {mean('final_length_ratio'):.2f} (unseen {mean('final_unseen_length_ratio'):.2f})")
        if np.isfinite(mean("final_accuracy")):
            acc = f"BC acc {mean('final_accuracy'):.1%}"
            if np.isfinite(mean("final_heldout_accuracy")):
                acc += f" (held out {mean('final_heldout_accuracy'):.1%})"
            bits.append(acc)
        parts.append(f"{i + 1}: " + ", ".join(bits) if bits else f"{i + 1}: -")
    return "; ".join(parts) or "-"


def _protocol_line(params: Mapping[str, Any]) -> str:
    """Which states train and what DRL is rewarded with: the two choices the unseen targets most
    depend on (benchmarks/coverage_ladder.md)."""
    t = get(params, "splits.num_train_targets")
    targets = ("every state that is not an evaluation target (the study's protocol)" if t is None else
               f"a fraction {t} of the other states per scene" if isinstance(t, float) and t < 1 else f"{int(t)} per scene")
    env = get(params, "train.env")
    reward = f"+{env['goal_reward']:g} at the target, {env['step_reward']:g} a step (the study's)"
    if env.get("progress_reward"):
        reward += (f", plus {env['progress_reward']:g} x the steps of distance gained each step (beyond the study: "
                   "Habitat's DistanceToGoalReward, potential-based)")
    if env.get("collision_penalty"):
        reward += f", {env['collision_penalty']:g} per blocked move"
    return f"- training targets: {targets}; DRL reward: {reward}"


def _unit_line(params: Mapping[str, Any], phases: pd.DataFrame) -> str:
    """What one budget unit is here, in frames, updates and measured seconds, beside the study's hour."""
    fpu = int(get(params, "train.frames_per_unit"))
    spu = get(params, "train.samples_per_unit") or fpu

    def measured(algorithm: str) -> str:
        if not len(phases) or "budget_frames" not in phases:
            return ""
        ph = phases[(phases.algorithm == algorithm) & (phases.budget_frames == (fpu if ALGORITHMS[algorithm].unit == "frames" else spu))]
        if not len(ph):
            return ""
        return f", {ph.updates.mean():,.0f} updates, {ph.wall_seconds.mean():,.0f} s on this machine (mean of {len(ph)} phases)"

    return (f"- one budget unit (the study: one hour of training on a GPU): DRL {fpu:,} frames{measured('drl')}; "
            f"IL {int(spu):,} samples{measured('bc')}")


def _budget(phase: Mapping[str, Any]) -> str:
    b = phase.get("budget", {})
    if not isinstance(b, dict):
        return str(b)
    return ", ".join(f"{v} {k[:-1] if v == 1 and k.endswith('s') else k}" for k, v in b.items())
