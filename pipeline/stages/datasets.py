"""Stage `datasets@<scene>`: behavioural-cloning samples over the scene's training targets.

    python -m pipeline.stages.datasets --scene bathroom_02
        -> data/datasets/bathroom_02.npz    history (M, 4), target, optimal bits, form (indices, no features)
        -> data/datasets/bathroom_02.json   counts per form

Both history forms of Kim's section 4.5 (see :mod:`pipeline.nav.datasets`); predecessors along
optimal paths are drawn with a numpy Generator seeded from ``train.datasets_seed`` and the scene.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from pipeline.common.cli import cli, scene_stage_args
from pipeline.common.io import write_json
from pipeline.common.layout import dataset_file, expert_file, scene_file, split_file
from pipeline.common.params import get
from pipeline.common.seeding import derive_seed
from pipeline.nav.datasets import FORMS, BCDataset, build_bc_dataset, write_bc_dataset
from pipeline.scenes.contract import read_scene


def run(scene: str, scene_path: Path, expert_path: Path, split_path: Path, seed: int, out: Path, report: Path) -> BCDataset:
    t0 = time.perf_counter()
    split = json.loads(Path(split_path).read_text())
    with h5py.File(expert_path, "r") as fh:
        targets = fh["targets"][()].astype(np.int64)
        distance = fh["distance"][()]
        bits = fh["optimal_actions"][()]
    n = distance.shape[1]
    succ = read_scene(scene_path, load_observation=False, check_distances=False).graph
    ds = build_bc_dataset(scene, succ, targets, distance, bits, np.asarray(split["train_targets"], np.int64),
                          np.random.default_rng(derive_seed(seed, "datasets", scene)))
    eval_targets = set(int(g) for g in split["eval_targets"])
    leak = eval_targets & set(np.unique(ds.target).tolist())
    assert not leak, f"evaluation targets {sorted(leak)} appear in the BC data"
    write_bc_dataset(out, ds)
    summary: dict[str, Any] = {"scene": scene, "num_states": int(n), "num_train_targets": len(split["train_targets"]),
                               "samples": len(ds), "seconds": round(time.perf_counter() - t0, 3),
                               **{f"samples_{f}": int((ds.form == i).sum()) for i, f in enumerate(FORMS)}}
    write_json(report, summary)
    return ds


@cli
def main(argv: list[str] | None = None) -> int:
    args, params = scene_stage_args(__doc__, argv)
    n = args.scene
    ds = run(n, scene_file(n), expert_file(n), split_file(n), int(get(params, "train.datasets_seed")), dataset_file(n),
             dataset_file(n, suffix=".json"))
    print(f"datasets {args.scene}: {len(ds)} samples ({', '.join(FORMS)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
