"""Stage `splits@<name>-<seed>`: seeded unseen evaluation targets, start states and training
targets, one split per training seed (seed k of every schedule uses split k, drawn with
``splits.seed + k``; paired splits put the draw of targets inside every interval over seeds).

    python -m pipeline.stages.splits --scene bathroom_02 --seed 0   # -> data/splits/seed0/bathroom_02.json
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


def run(scene_path: Path, cfg: Mapping[str, Any], out: Path, seed: int = 0) -> Split:
    """Split ``seed`` of one scene: drawn with ``cfg["seed"] + seed``, so split 0 is the one a
    single-seed run always used."""
    from pipeline.scenes.lookalikes import lookalikes

    scene = read_scene(scene_path, load_observation=False, check_distances=False)
    threshold = cfg.get("exclude_lookalikes")
    not_eval = () if threshold is None else \
        [int(s) for s in lookalikes(scene.features(), float(threshold)).has_twin.nonzero()[0]]
    split = make_split(
        scene.graph,
        scene=scene.name,
        seed=derive_seed(int(cfg["seed"]) + int(seed), scene.name),
        num_eval_targets=int(cfg["num_eval_targets"]),
        num_starts=int(cfg["num_starts"]),
        num_train_targets=cfg["num_train_targets"],
        not_eval=not_eval,
    )
    write_json(out, split.to_dict())
    return split


@cli
def main(argv: list[str] | None = None) -> int:
    args, params = scene_stage_args(__doc__, argv, seed={"type": int, "default": 0})
    split = run(scene_file(args.scene), get(params, "splits"), split_file(args.scene, args.seed), args.seed)
    print(f"split {args.scene} seed {args.seed}: {len(split.train_targets)} training targets, "
          f"eval targets {split.eval_targets}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
