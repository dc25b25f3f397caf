"""Stage `unseen_scene_report`: the unseen-scene test's table, from its stage outputs only.

    python -m pipeline.stages.unseen_scene_report
        reads  evaluations/unseen_scene/seed<k>/{episodes.csv,summary.json} for every seed of train.seeds
        writes reports/unseen_scene.md
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Mapping

import pandas as pd

from pipeline.common.cli import cli
from pipeline.common.io import write_text
from pipeline.common.layout import NAV_REPORTS, evaluation_dir
from pipeline.common.params import get, load_params
from pipeline.nav.unseen_scene import INTRO, NAME, check_unseen_scene, unseen_scene_markdown


def run(params: Mapping[str, Any], root: Path = Path(".")) -> str:
    held, trained = check_unseen_scene(dict(params))
    frames, skipped = [], ""
    for seed in [int(s) for s in get(params, "train.seeds")]:
        d = evaluation_dir(NAME, seed, root)
        if not (d / "summary.json").exists():
            raise FileNotFoundError(f"{d}/summary.json: missing; run `dvc repro {NAME}@{seed}`")
        summary = json.loads((d / "summary.json").read_text())
        if "skipped" in summary:
            skipped = summary["skipped"]
            continue
        frames.append(pd.read_csv(d / "episodes.csv").assign(seed=seed))
    cfg = get(params, NAME)
    table = (unseen_scene_markdown(pd.concat(frames, ignore_index=True), held) if frames
             else unseen_scene_markdown(pd.DataFrame(), held, skipped=skipped or "no seed"))
    return "\n".join([
        "# The unseen-scene test", "", INTRO, "",
        f"Trained: `{cfg['schedule']}` on {', '.join(trained) or 'no scene'}, with the train stage's settings; "
        f"held out: {held} (`unseen_scene`). Trials run to {max(cfg['caps']):,} steps, scored at every cap.", "",
        table])


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--params", default="params.yaml")
    args = parser.parse_args(argv)
    text = run(load_params(args.params))
    write_text(NAV_REPORTS / "unseen_scene.md", text)
    print(f"wrote {NAV_REPORTS / 'unseen_scene.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
