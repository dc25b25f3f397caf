"""Stage `splits@<name>`: seeded unseen evaluation targets, start states and training targets.

    python -m pipeline.stages.splits --scene bathroom_02   # -> data/splits/bathroom_02.json
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from pipeline.common.cli import cli, scene_stage_args
from pipeline.common.io import write_json
from pipeline.common.layout import scene_file, split_file
from pipeline.common.params import get
from pipeline.common.seeding import derive_seed
from pipeline.nav.splits import Split, make_split
from pipeline.scenes.contract import read_scene


def run(scene_path: Path, cfg: Mapping[str, Any], out: Path) -> Split:
    from pipeline.scenes.lookalikes import lookalikes

    scene = read_scene(scene_path, load_observation=False, check_distances=False)
    threshold = cfg.get("exclude_lookalikes")
    not_eval = () if threshold is None else \
        [int(s) for s in lookalikes(scene.features(), float(threshold)).has_twin.nonzero()[0]]
    split = make_split(
        scene.graph,
        scene=scene.name,
        seed=derive_seed(int(cfg["seed"]), scene.name),
        num_eval_targets=int(cfg["num_eval_targets"]),
        num_starts=int(cfg["num_starts"]),
        num_train_targets=cfg["num_train_targets"],
        not_eval=not_eval,
    )
    write_json(out, split.to_dict())
    return split


@cli
def main(argv: list[str] | None = None) -> int:
    args, params = scene_stage_args(__doc__, argv)
    split = run(scene_file(args.scene), get(params, "splits"), split_file(args.scene))
    print(f"split {args.scene}: {len(split.train_targets)} training targets, eval targets {split.eval_targets}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
