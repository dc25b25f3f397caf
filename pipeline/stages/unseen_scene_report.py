"""Stage `unseen_scene_report`: the unseen-scene test's table, from its stage outputs only.

    python -m pipeline.stages.unseen_scene_report
        reads  evaluations/unseen_scene/seed<k>/{episodes.csv,summary.json} for every seed of train.seeds
        writes reports/unseen_scene.md
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Mapping

from pipeline.common.cli import cli
from pipeline.common.io import write_text
from pipeline.common.layout import NAV_REPORTS
from pipeline.common.params import get, load_params
from pipeline.nav.unseen_scene import INTRO, NAME, check_unseen_scene, read_unseen_scene, unseen_scene_markdown


def run(params: Mapping[str, Any], root: Path = Path(".")) -> str:
    held, trained = check_unseen_scene(dict(params))
    unseen, skipped = read_unseen_scene(root, [int(s) for s in get(params, "train.seeds")])
    cfg = get(params, NAME)
    return "\n".join([
        "# The unseen-scene test", "", INTRO, "",
        f"Trained: `{cfg['schedule']}` on {', '.join(trained) or 'no scene'}, with the train stage's settings; "
        f"held out: {held} (`unseen_scene`). Trials run to {max(cfg['caps']):,} steps, scored at every cap.", "",
        unseen_scene_markdown(unseen, held, skipped=skipped)])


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
