"""Stage `report`: the navigation studies' reports, from stage outputs only.

    python -m pipeline.stages.report
        reads  evaluations/*/seed*/{episodes.csv,summary.json}, evaluations/generalisation/seed*/,
               evaluations/unseen_scene/seed*/ (the unseen-scene test),
               models/nav/*/seed*/{phases,quality}.json (training), data/scenes/*.h5 (attributes, maps,
               distances, features), data/splits/seed*/*.json (targets, for novelty and look-alikes)
        writes reports/table1.{csv,md}, reports/table1_other_reading.csv, reports/figure4.{csv,png},
               reports/absolute.md, reports/learning_curves.{csv,png}, reports/novelty.{csv,png}, reports/lookalikes.png, reports/hard_targets.png,
               reports/generalisation.{csv,md,png}, reports/trajectories.png,
               reports/metrics.json, reports/index.md
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd

from pipeline.common.cli import cli
from pipeline.common.io import atomic_path, write_json
from pipeline.common.layout import EVALUATIONS, GENERALISATION, MODELS, NAV_REPORTS, SCENES, generalisation_dir
from pipeline.common.params import ConfigError, get, load_params
from pipeline.nav import report as rp
from pipeline.nav.evaluation import REFERENCE_POLICIES
from pipeline.nav.figures import (plot_curves_vs_time, plot_figure4, plot_generalisation, plot_hard_targets,
                                  plot_lookalikes, plot_novelty, plot_trajectories)
from pipeline.nav.metrics import AGGREGATIONS, BASELINE, INTERVAL_SHORT, INTERVALS, geometric_table1, table1
from pipeline.nav.records import (
    novelty_table,
    read_records,
    read_summaries,
    read_training,
    scene_facts,
    training_phases,
)
from pipeline.nav.report import READINGS, render_index
from pipeline.nav.unseen_scene import INTRO, NAME as UNSEEN_SCENE, caps_of, check_unseen_scene, read_unseen_scene, \
    unseen_scene_markdown, with_scene_rows


def run(params: Mapping[str, Any], root: Path, out: Path) -> dict[str, Any]:
    t0 = time.perf_counter()
    names = list(get(params, "scenes.names"))
    schedules = list(get(params, "train.schedule_names"))
    seeds = [int(s) for s in get(params, "train.seeds")]
    if BASELINE not in schedules:
        raise ConfigError(f"train.schedule_names: {schedules!r}; must include '{BASELINE}', the schedule Table 1 is "
                          "normalised by")
    order = schedules + list(REFERENCE_POLICIES)
    records = read_records(root / EVALUATIONS, schedules, seeds)
    reading = str(get(params, "report.failures"))
    other = "successes" if reading == "cap" else "cap"
    interval = str(get(params, "report.interval"))
    if interval not in INTERVALS:
        raise ConfigError(f"report.interval: {interval!r}; valid: {', '.join(INTERVALS)}")
    n_boot = int(get(params, "report.bootstrap"))
    aggregation = str(get(params, "report.aggregation"))
    if aggregation not in AGGREGATIONS:
        raise ConfigError(f"report.aggregation: {aggregation!r}; valid: {', '.join(AGGREGATIONS)}")
    arithmetic = table1(records, BASELINE, interval=interval, n_boot=n_boot, seed=0, order=order, failures=reading)
    fig4 = rp.figure4_data(records, interval=interval, n_boot=n_boot, failures=reading)
    if aggregation == "geometric":  # the log scale leads; the arithmetic table is shown beside it
        table = geometric_table1(records, BASELINE, order=order, failures=reading, interval=interval, n_boot=n_boot)
        table_other = geometric_table1(records, BASELINE, order=order, failures=other, interval=interval,
                                       n_boot=n_boot)
        claims = rp.paired_claims(records, failures=reading, interval=interval, n_boot=n_boot)
    else:
        table = arithmetic
        table_other = table1(records, BASELINE, interval=interval, n_boot=n_boot, seed=0, order=order, failures=other)
        claims = rp.claims(table, records.groupby("schedule")["seed"].nunique().to_dict())
    summaries = read_summaries(root / EVALUATIONS, schedules, seeds)
    training = read_training(root / MODELS, schedules, seeds)
    phases = training_phases(training)
    curves = rp.curves_data(training)
    facts = scene_facts(root, names)
    nov = rp.novelty_data(records[records.schedule.isin(list(schedules) + ["random"])],
                          novelty_table(root, names, seeds))
    gen_frames = []
    traces: list[dict] = []
    for seed in seeds:
        gdir = generalisation_dir(seed, root)
        if (gdir / "episodes.csv").exists():
            gen_frames.append(pd.read_csv(gdir / "episodes.csv").assign(seed=seed))
            if seed == seeds[0]:
                traces = json.loads((gdir / "traces.json").read_text())
    if not gen_frames:
        raise FileNotFoundError(f"{GENERALISATION}/seed*/episodes.csv: missing; run `dvc repro generalise`")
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
        if aggregation == "geometric":
            t1_md += "\nThe arithmetic reading (ratios to DRL 1 averaged, as the study's table):\n\n" + \
                rp.table1_markdown(arithmetic)
            if table.attrs["dropped"]:
                t1_md += ("\nLeft out of the log scale (a value of 0 or none on one side): " +
                          ", ".join(f"({s}, {k}, {c}, {st})" for s, k, c, st in table.attrs["dropped"]) + ".\n")
        plot_figure4(fig4, order, tmp / "figure4.png", INTERVAL_SHORT[interval])
        fig4.to_csv(tmp / "figure4.csv", index=False, float_format="%.3f")
        nov.to_csv(tmp / "novelty.csv", index=False, float_format="%.4f")
        plot_novelty(nov, schedules, tmp / "novelty.png")
        nov_md = rp.novelty_markdown(nov, schedules)
        plot_lookalikes(nov, schedules, tmp / "lookalikes.png")
        hard = rp.hard_targets(nov, schedules)
        alike_md = rp.lookalike_markdown(nov, list(schedules) + ["random"]) + "\n" + rp.hard_targets_markdown(hard)
        if len(hard):
            plot_hard_targets(hard, root / SCENES, tmp / "hard_targets.png")
            alike_md += "\n![the hardest unseen targets and their look-alikes](hard_targets.png)\n"
        abs_md = rp.absolute_markdown(records, order)
        unseen_md = _unseen_scene_section(params, root, records, seeds)
        (tmp / "absolute.md").write_text("# Absolute numbers per schedule\n\n" + abs_md)
        curves.to_csv(tmp / "learning_curves.csv", index=False, float_format="%.4f")
        plot_curves_vs_time(curves, schedules, int(get(params, "train.monitor.max_steps")),
                               tmp / "learning_curves.png")
        gen_md = ""
        if len(gen):
            from pipeline.nav.generalisation import generalisation_table

            gt = generalisation_table(gen)
            gt.to_csv(tmp / "generalisation.csv", float_format="%.3f")
            gen_md = gt.to_markdown(floatfmt=".3f") + "\n"
            (tmp / "generalisation.md").write_text("# Generalisation of the DRL model\n\n" + gen_md)
            plot_generalisation(gen, tmp / "generalisation.png")
            if traces:
                plot_trajectories(traces, root / SCENES, tmp / "trajectories.png")
        metrics = {
            "table1_average_steps": {s: round(float(table.loc[s, "mean"]), 2) for s in table.index
                                     if np.isfinite(table.loc[s, "mean"])},
            "success_rate": records.groupby("schedule")["success"].mean().round(4).to_dict(),
            "claims_reproduced": int(sum(c["verdict"] == "reproduced" for c in claims)),
            "claims_total": len(claims),
        }
        write_json(tmp / "metrics.json", metrics)
        index = render_index(params, facts, phases, summaries, t1_md, abs_md, claims, gen_md, len(gen) > 0,
                             bool(traces), time.perf_counter() - t0, has_curves=len(curves) > 0, nov_md=nov_md,
                             alike_md=alike_md, unseen_md=unseen_md,
                             **({"table_intro": rp.geometric_intro(interval), "claims_rule": rp.paired_rule(interval)}
                                if aggregation == "geometric" else {}))
        (tmp / "index.md").write_text(index)
    # Everything is written; now move the files into reports/ (which also holds other stages'
    # folders, so the stage's outputs are files, not the folder).
    for f in sorted(staging.iterdir()):
        f.replace(out / f.name)
    staging.rmdir()
    return {"claims": claims, "table": table}


def _unseen_scene_section(params: Mapping[str, Any], root: Path, records: pd.DataFrame, seeds: list[int]) -> str:
    """The unseen-scene test's table (stage unseen_scene), with the tested schedule's own evaluation
    on the held-out scene below it: the same network trained with that scene, on the same trials."""
    held, trained = check_unseen_scene(dict(params))
    unseen, skipped = read_unseen_scene(root, seeds)
    cfg = get(params, UNSEEN_SCENE)
    if not skipped:
        own = records[(records.schedule == cfg["schedule"]) & (records.scene == held)]
        unseen = pd.concat([unseen, with_scene_rows(own, f"{rp.label(cfg['schedule'])} trained with the scene, its "
                                                         "own head (evaluate stage)", caps_of(unseen),
                                                   int(get(params, "evaluation.max_steps")))],
                           ignore_index=True)
    return (f"{INTRO} Trained: `{cfg['schedule']}` on {', '.join(trained) or 'no scene'}; held out: {held} "
            f"(`unseen_scene`). The last row is the same schedule trained with {held} (the evaluate stage's "
            "trials, the same targets and starts).\n\n" + unseen_scene_markdown(unseen, held, skipped=skipped))


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--params", default="params.yaml")
    args = parser.parse_args(argv)
    params = load_params(args.params)
    r = run(params, Path("."), NAV_REPORTS)
    for c in r["claims"]:
        print(f"{c['verdict']:>16}: {c['claim']} ({c['ours']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
