"""Stage `report`: the navigation studies' reports, from stage outputs only.

    python -m pipeline.stages.report
        reads  evaluations/*/seed*/{episodes.csv,summary.json}, evaluations/generalisation/seed*/,
               models/*/seed*/{phases,quality}.json (training), data/scenes/*.h5 (attributes, maps,
               distances), data/splits/*.json (targets, for novelty)
        writes reports/table1.{csv,md}, reports/table1_other_reading.csv, reports/figure4.{csv,png},
               reports/absolute.md, reports/learning_curves.{csv,png}, reports/novelty.{csv,png},
               reports/generalisation.{csv,md,png}, reports/trajectories.png,
               reports/metrics.json, reports/index.md
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import h5py
import numpy as np
import pandas as pd

from pipeline import report as rp
from pipeline.metrics import INTERVAL_SHORT, INTERVALS, table1
from pipeline.io import atomic_path, write_json
from pipeline.params import ConfigError, get, load_params
from pipeline.stages.common import cli


READINGS = {"cap": "a failed trial counts at the step cap (as the study most likely counted)",
            "successes": "over successful trials only (read beside the failed trials)"}


def read_records(eval_dir: Path, schedules: Sequence[str], seeds: Sequence[int]) -> pd.DataFrame:
    frames = []
    for sched in list(schedules) + list(rp.REFERENCES):
        for seed in (seeds if sched not in rp.REFERENCES else [0]):
            path = eval_dir / sched / f"seed{seed}" / "episodes.csv"
            if not path.exists():
                stage = f"evaluate_reference@{sched}" if sched in rp.REFERENCES else f"evaluate@{sched}-{seed}"
                raise ConfigError(f"{path}: missing; run `dvc repro {stage}`")
            frames.append(read_episodes(path))
    return pd.concat(frames, ignore_index=True)


def read_episodes(path: Path) -> pd.DataFrame:
    """One evaluation stage's ``episodes.csv``, refused in one line (file, column, row) when it is
    unreadable, lacks a column, or holds a non-number or a negative step count."""
    from pipeline.metrics import RECORD_COLUMNS

    try:
        df = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as e:
        raise ConfigError(f"{path}: not a readable CSV ({str(e).strip().splitlines()[0]}); "
                          "rerun its evaluate stage") from e
    missing = [c for c in RECORD_COLUMNS if c not in df.columns]
    if missing:
        raise ConfigError(f"{path}: lacks column(s) {', '.join(missing)}; expected {', '.join(RECORD_COLUMNS)}")
    for col in ("steps", "shortest", "start", "target", "seed"):
        values = pd.to_numeric(df[col], errors="coerce")
        bad = np.flatnonzero(values.isna().to_numpy() | (values < 0).to_numpy())
        if bad.size:
            raise ConfigError(f"{path}: column {col}, row {int(bad[0]) + 2}: {df[col].iloc[bad[0]]!r} is not a "
                              "whole number >= 0")
    return df


def read_summaries(eval_dir: Path, schedules: Sequence[str], seeds: Sequence[int]) -> pd.DataFrame:
    """One row per evaluation stage's summary.json (wall time, agent-steps, training phases)."""
    rows = []
    for sched in list(schedules) + list(rp.REFERENCES):
        for seed in (seeds if sched not in rp.REFERENCES else [0]):
            path = eval_dir / sched / f"seed{seed}" / "summary.json"
            if path.exists():
                rows.append({"schedule": sched, "seed": seed, **json.loads(path.read_text())})
    return pd.DataFrame(rows)


def read_training(models_dir: Path, schedules: Sequence[str], seeds: Sequence[int]) -> pd.DataFrame:
    """One row per trained model: its phases.json phases and its quality.json monitor (read from
    the train stages' outputs; the evaluate stage does not depend on them, so their wall-clock
    figures never make an evaluation rerun)."""
    rows = []
    for sched in schedules:
        for seed in seeds:
            d = models_dir / sched / f"seed{seed}"
            row: dict[str, Any] = {"schedule": sched, "seed": seed}
            if (d / "phases.json").exists():
                data = json.loads((d / "phases.json").read_text())
                row["train_phases"] = data["phases"] if isinstance(data, dict) else data
            if (d / "quality.json").exists():
                row["train_quality"] = json.loads((d / "quality.json").read_text())
            rows.append(row)
    return pd.DataFrame(rows)


def training_phases(summaries: pd.DataFrame) -> pd.DataFrame:
    """Training wall time and end state per phase, one row per (schedule, seed, phase)."""
    rows = []
    for s in summaries.itertuples():
        phases = getattr(s, "train_phases", None)  # NaN for the reference policies
        for i, ph in enumerate(phases if isinstance(phases, list) else []):
            rows.append({"schedule": s.schedule, "seed": s.seed, "phase": i,
                         **{k: v for k, v in ph.items() if not isinstance(v, (dict, list))}})
    return pd.DataFrame(rows)


def scene_facts(scene_dir: Path, names: Sequence[str]) -> pd.DataFrame:
    rows = []
    for name in names:
        with h5py.File(scene_dir / f"{name}.h5", "r") as fh:
            rows.append({"scene": name, "states": int(fh["graph"].shape[0]),
                         "feature_dim": int(fh["resnet_feature"].shape[2]),
                         "source": str(fh.attrs.get("source", "?")), "encoder": str(fh.attrs.get("encoder", "?")),
                         "build_seconds": float(fh.attrs.get("build_seconds", float("nan")))})
    return pd.DataFrame(rows)


def novelty_table(data_dir: Path, names: Sequence[str]) -> pd.DataFrame:
    """``scene, target, novelty`` for every evaluation target of the splits (see
    :func:`pipeline.report.novelty`)."""
    from pipeline.splits import Split

    rows = []
    for name in names:
        split = Split.from_dict(json.loads((data_dir / "splits" / f"{name}.json").read_text()))
        with h5py.File(data_dir / "scenes" / f"{name}.h5", "r") as fh:
            dist = fh["shortest_path_distance"][()]
        rows += [{"scene": name, "target": t, "novelty": d}
                 for t, d in rp.novelty(dist, split.train_targets, split.eval_targets).items()]
    return pd.DataFrame(rows, columns=["scene", "target", "novelty"])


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


def run(params: Mapping[str, Any], root: Path, out: Path) -> dict[str, Any]:
    t0 = time.perf_counter()
    names = list(get(params, "scenes.names"))
    schedules = list(get(params, "train.schedule_names"))
    seeds = [int(s) for s in get(params, "train.seeds")]
    if "drl1" not in schedules:
        raise ConfigError("Table 1 is normalised by schedule 'drl1', which is not in schedules")
    order = schedules + list(rp.REFERENCES)
    records = read_records(root / "evaluations", schedules, seeds)
    reading = str(get(params, "report.failures"))
    other = "successes" if reading == "cap" else "cap"
    interval = str(get(params, "report.interval"))
    if interval not in INTERVALS:
        raise ConfigError(f"report.interval: {interval!r}; valid: {', '.join(INTERVALS)}")
    n_boot = int(get(params, "report.bootstrap"))
    table = table1(records, "drl1", interval=interval, n_boot=n_boot, seed=0, order=order, failures=reading)
    table_other = table1(records, "drl1", interval=interval, n_boot=n_boot, seed=0, order=order, failures=other)
    fig4 = rp.figure4_data(records, interval=interval, n_boot=n_boot, failures=reading)
    claims = rp.claims(table, records.groupby("schedule")["seed"].nunique().to_dict())
    summaries = read_summaries(root / "evaluations", schedules, seeds)
    training = read_training(root / "models", schedules, seeds)
    phases = training_phases(training)
    curves = rp.curves_data(training)
    facts = scene_facts(root / "data/scenes", names)
    nov = rp.novelty_data(records[records.schedule.isin(schedules)], novelty_table(root / "data", names))
    gen_frames = []
    traces: list[dict] = []
    for seed in seeds:
        gdir = root / "evaluations/generalisation" / f"seed{seed}"
        if (gdir / "episodes.csv").exists():
            gen_frames.append(pd.read_csv(gdir / "episodes.csv").assign(seed=seed))
            if seed == seeds[0]:
                traces = json.loads((gdir / "traces.json").read_text())
    if not gen_frames:
        raise FileNotFoundError("evaluations/generalisation/seed*/episodes.csv: missing; run `dvc repro generalise`")
    gen = pd.concat(gen_frames, ignore_index=True)

    staging = out / ".report.tmp"
    with atomic_path(staging, directory=True) as tmp:
        table.to_csv(tmp / "table1.csv", float_format="%.2f")
        t1_md = rp.table1_markdown(table)
        other_md = rp.table1_markdown(table_other)
        table_other.to_csv(tmp / "table1_other_reading.csv", float_format="%.2f")
        (tmp / "table1.md").write_text(
            "# Table 1: unseen targets, normalised so that DRL 1 = 100\n\n"
            f"Failures: {READINGS[reading]} (`report.failures: {reading}`).\n\n" + t1_md +
            f"\n## The other reading: {READINGS[other]}\n\n" + other_md)
        t1_md = (f"Failures: {READINGS[reading]} (`report.failures: {reading}`).\n\n" + t1_md +
                 f"\nThe other reading, {READINGS[other]}:\n\n" + other_md)
        rp.plot_figure4(fig4, order, tmp / "figure4.png", INTERVAL_SHORT[interval])
        fig4.to_csv(tmp / "figure4.csv", index=False, float_format="%.3f")
        nov.to_csv(tmp / "novelty.csv", index=False, float_format="%.4f")
        rp.plot_novelty(nov, schedules, tmp / "novelty.png")
        nov_md = rp.novelty_markdown(nov, schedules)
        abs_md = rp.absolute_markdown(records, order)
        (tmp / "absolute.md").write_text("# Absolute numbers per schedule\n\n" + abs_md)
        curves.to_csv(tmp / "learning_curves.csv", index=False, float_format="%.4f")
        rp.plot_curves_vs_time(curves, schedules, int(get(params, "train.monitor.max_steps")),
                               tmp / "learning_curves.png")
        gen_md = ""
        if len(gen):
            from pipeline.generalisation import generalisation_table

            gt = generalisation_table(gen)
            gt.to_csv(tmp / "generalisation.csv", float_format="%.3f")
            gen_md = gt.to_markdown(floatfmt=".3f") + "\n"
            (tmp / "generalisation.md").write_text("# Generalisation of the DRL model\n\n" + gen_md)
            plot_generalisation(gen, tmp / "generalisation.png")
            if traces:
                plot_trajectories(traces, root / "data/scenes", tmp / "trajectories.png")
        metrics = {
            "table1_average_steps": {s: round(float(table.loc[s, "mean"]), 2) for s in table.index
                                     if np.isfinite(table.loc[s, "mean"])},
            "success_rate": records.groupby("schedule")["success"].mean().round(4).to_dict(),
            "claims_reproduced": int(sum(c["verdict"] == "reproduced" for c in claims)),
            "claims_total": len(claims),
        }
        write_json(tmp / "metrics.json", metrics)
        index = render_index(params, facts, phases, summaries, t1_md, abs_md, claims, gen_md, len(gen) > 0,
                             bool(traces), time.perf_counter() - t0, has_curves=len(curves) > 0, nov_md=nov_md)
        (tmp / "index.md").write_text(index)
    # Everything is written; now move the files into reports/ (which also holds other stages'
    # folders, so the stage's outputs are files, not the folder).
    for f in sorted(staging.iterdir()):
        f.replace(out / f.name)
    staging.rmdir()
    return {"claims": claims, "table": table}


def render_index(params, facts, phases, ev, t1_md, abs_md, claims, gen_md, has_gen, has_traces, report_s, *,
                 has_curves: bool = False, nov_md: str = "") -> str:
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
        desc = " -> ".join(f"{p['algorithm']} {_budget(p)}" for p in spec["phases"])
        lines.append(f"| {rp.label(sched)} | {desc} | {walls} | {_phase_ends(ph)} |")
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
    lines += ["", "## Table 1", "", "Mean over seeds [95% interval], each seed normalised per scene so that DRL 1's same "
              "seed = 100, then averaged over scenes; the study's value beside each cell; the interval method is "
              "named under each table.", "",
              t1_md, "![Figure 4](figure4.png)", "", "## Claims of the study", "", rp.claims_markdown(claims),
              "(The study's prose swaps the two mixed orders; its table is the reference used here.)", "",
              "## Absolute numbers", "", abs_md]
    if nov_md:
        lines += ["## Generalisation against novelty", "",
                  "Each unseen target's distance from the nearest training target of its scene (steps from that "
                  "training target to it), against the mean episode length over the mean shortest path on it "
                  "(failures at the cap). A method that generalises stays flat; one that memorises rises with "
                  "the distance. Cells: mean ratio (number of target-seed pairs); rho: Spearman's rank "
                  "correlation of distance and ratio.", "", nov_md, "![novelty](novelty.png)", ""]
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
    lines += [f"- {n}: [map](scenes/{n}/{n}_map.png), [views](scenes/{n}/{n}_views.png)" for n in facts.scene]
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


def _unit_line(params: Mapping[str, Any], phases: pd.DataFrame) -> str:
    """What one budget unit is here, in frames, updates and measured seconds, beside the study's hour."""
    fpu = int(get(params, "train.frames_per_unit"))
    spu = get(params, "train.samples_per_unit") or fpu

    def measured(algorithm: str) -> str:
        if not len(phases) or "budget_frames" not in phases:
            return ""
        ph = phases[(phases.algorithm == algorithm) & (phases.budget_frames == (fpu if algorithm == "drl" else spu))]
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


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--params", default="params.yaml")
    args = parser.parse_args(argv)
    params = load_params(args.params)
    r = run(params, Path("."), Path("reports"))
    for c in r["claims"]:
        print(f"{c['verdict']:>16}: {c['claim']} ({c['ours']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
