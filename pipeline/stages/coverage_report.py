"""Stage `coverage_report@<seed>`: the coverage ladder's table and figure, from its stage outputs only.

    python -m pipeline.stages.coverage_report --seed 0
        reads  data/coverage/seed<seed>/T<rung>/<schedule>/{episodes.csv,summary.json}, every rung and
               schedule of `coverage`; evaluations/random/seed<seed>/episodes.csv (the random walk, same trials)
        writes reports/coverage/seed<seed>/ladder.md, ladder.csv, ladder.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd

from pipeline.common.cli import cli
from pipeline.common.io import atomic_path, write_text
from pipeline.common.layout import evaluation_dir
from pipeline.common.params import ConfigError, get, load_params
from pipeline.nav.coverage import NAME, check_coverage, parse_rung, report_dir, rung_dir, rung_label
from pipeline.nav.ladder import ladder_markdown, ladder_table, plot_ladder

REFERENCE = "random"


def run(seed: int, params: Mapping[str, Any], out: Path, root: Path = Path(".")) -> pd.DataFrame:
    check_coverage(params)
    cfg = get(params, NAME)
    cap, short = int(get(params, "evaluation.max_steps")), int(cfg["short_cap"])
    frames, seconds, heldout = [], {}, {}
    for rung in cfg["rungs"]:
        for schedule in cfg["schedules"]:
            d = rung_dir(seed, rung, schedule, root)
            if not (d / "episodes.csv").exists():
                raise ConfigError(f"{d}/episodes.csv: missing; run `dvc repro {NAME}@{seed}-{rung}-{schedule}`")
            frames.append(pd.read_csv(d / "episodes.csv", dtype={"rung": str}))
            summary = json.loads((d / "summary.json").read_text())
            key = f"{rung_label(parse_rung(rung))}/{schedule}"
            seconds[key] = float(summary["train_seconds"])
            heldout[key] = float(np.mean(list(summary["heldout_accuracy"].values())))
    records = pd.concat(frames, ignore_index=True)
    ref_path = evaluation_dir(REFERENCE, seed, root) / "episodes.csv"
    reference = pd.read_csv(ref_path) if ref_path.exists() else None
    rows = records
    if reference is not None:
        rows = pd.concat([records, reference.assign(schedule="random walk", rung="-", nearest=float("nan"),
                                                    train_targets=float("nan"))], ignore_index=True)
    table = ladder_table(rows, cap=cap, short_cap=short)
    text = "\n".join([
        f"# The coverage ladder, seed {seed}", "",
        "Success on the split's unseen targets against the number of training targets per scene (`coverage`): "
        "each rung trains the schedule with the train stage's settings on that many training targets per scene "
        "(nested draws from the states that are not evaluation targets) and is scored on the same unseen targets "
        f"and starts, stochastic policy, cap {cap:,} steps. \"nearest k\": success on the unseen targets whose "
        "nearest training target is k steps away (their (scene, target) pairs in brackets). \"steps / shortest\": "
        "mean over trials, a failure counted at the cap. \"pairs <= 2x\": (scene, target) pairs whose median over "
        "starts is within twice the shortest path. \"held-out BC acc\": the greedy action's agreement with the expert "
        "on samples of the unseen targets, mean over scenes. The random walk ran the same trials (evaluate_reference)." +
        ("" if reference is not None else f" ({ref_path} was not found: no random-walk row.)"), "",
        ladder_markdown(table, cap=cap, short_cap=short, seconds=seconds, heldout=heldout),
        "![coverage ladder](ladder.png)", ""])
    with atomic_path(out, directory=True) as tmp:
        write_text(tmp / "ladder.md", text)
        table.to_csv(tmp / "ladder.csv", index=False)
        plot_ladder(records, reference, tmp / "ladder.png", cap=cap)
    return table


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--params", default="params.yaml")
    args = parser.parse_args(argv)
    out = report_dir(args.seed)
    table = run(args.seed, load_params(args.params), out)
    print(f"wrote {out}/ladder.md ({len(table)} rows)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
