"""Stage `datasets@<scene>-<seed>`: behavioural-cloning samples over the training targets of one
seed's split.

    python -m pipeline.stages.datasets --scene bathroom_02 --seed 0
        -> data/datasets/seed0/bathroom_02.npz    history (M, 4), target, optimal bits, form (indices, no features)
        -> data/datasets/seed0/bathroom_02.json   counts per form

Both history forms of Kim's section 4.5 (see :mod:`pipeline.nav.datasets`); predecessors along
optimal paths are drawn with a numpy Generator seeded from ``train.datasets_seed + seed`` and the
scene.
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
                               "samples": len(ds),  # no wall time: a rebuild keeps its bytes
                               **{f"samples_{f}": int((ds.form == i).sum()) for i, f in enumerate(FORMS)}}
    write_json(report, summary)
    return ds


@cli
def main(argv: list[str] | None = None) -> int:
    args, params = scene_stage_args(__doc__, argv, seed={"type": int, "default": 0})
    n, k = args.scene, args.seed
    t0 = time.perf_counter()
    ds = run(n, scene_file(n), expert_file(n), split_file(n, k), int(get(params, "train.datasets_seed")) + k,
             dataset_file(n, k), dataset_file(n, k, suffix=".json"))
    print(f"datasets {n} seed {k}: {len(ds)} samples ({', '.join(FORMS)}), {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
