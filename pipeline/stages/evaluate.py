"""Stage `evaluate@<schedule>-<seed>`: unseen-target evaluation of one trained model.

    python -m pipeline.stages.evaluate --schedule drl1 --seed 0
        reads  models/<schedule>/seed<seed>/model.pt, data/scenes/*.h5, data/splits/*.json
        writes evaluations/<schedule>/seed<seed>/episodes.csv   one row per episode
               evaluations/<schedule>/seed<seed>/summary.json   success rate, steps, wall time

``--schedule random`` and ``--schedule oracle`` evaluate the reference policies of Table 1 (a
uniformly random walk; the shortest path) under the same protocol, without a model.
Every scene is checked against the model (feature size, heads) before any episode runs.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd
import torch

from pipeline.evaluation import EpisodeBatch, check_compatible, random_walk_episodes, run_episodes
from pipeline.io import atomic_path, write_json
from pipeline.params import get, load_params
from pipeline.scenes.contract import Scene, read_scene
from pipeline.seeding import derive_seed
from pipeline.splits import Split
from pipeline.stages.common import cli, set_threads

REFERENCE_POLICIES = ("random", "oracle")


def _oracle(targets: np.ndarray, starts: np.ndarray, shortest: np.ndarray) -> EpisodeBatch:
    """The shortest-path policy: ``shortest`` steps, always successful where reachable."""
    return EpisodeBatch(targets, starts, shortest.astype(np.int64), shortest >= 0,
                        np.where(shortest >= 0, targets, starts))


def episodes_for(split: Split) -> tuple[np.ndarray, np.ndarray]:
    targets = np.concatenate([[t] * len(split.eval_starts[str(t)]) for t in split.eval_targets]).astype(np.int64)
    starts = np.concatenate([split.eval_starts[str(t)] for t in split.eval_targets]).astype(np.int64)
    return targets, starts


def run(schedule: str, seed: int, scenes: Sequence[tuple[Scene, Split]], *, model_path: Path | None,
        max_steps: int, eval_seed: int, progress: bool = False) -> pd.DataFrame:
    """Per-episode records of one model (or reference policy) on every scene's unseen targets."""
    from pipeline.graph import distances_to

    model = None
    if schedule not in REFERENCE_POLICIES:
        from pipeline.nav.train import load_model

        if model_path is None or not Path(model_path).exists():
            raise FileNotFoundError(f"no trained model at {model_path}; run `dvc repro train@{schedule}-{seed}` first")
        model = load_model(model_path)
        model.eval()
        heads = {scene.name: check_compatible(model, scene.name, scene.feature_dim) for scene, _ in scenes}
    frames = []
    it = scenes
    if progress:
        from tqdm import tqdm

        it = tqdm(scenes, desc=f"evaluate {schedule} seed {seed}", unit="scene")
    for scene, split in it:
        targets, starts = episodes_for(split)
        uniq, inv = np.unique(targets, return_inverse=True)
        dist = distances_to(scene.graph, uniq)
        gen = torch.Generator().manual_seed(derive_seed(eval_seed, schedule, seed, scene.name))
        if schedule == "random":
            batch = random_walk_episodes(scene.graph, targets, starts, max_steps, gen)
        elif schedule == "oracle":
            batch = _oracle(targets, starts, dist[inv, starts])
        else:
            batch = run_episodes(model, heads[scene.name], scene.features(0), scene.graph, targets, starts,
                                 max_steps=max_steps, generator=gen)
        frames.append(pd.DataFrame({
            "schedule": schedule, "seed": int(seed), "scene": scene.name, "target": batch.target,
            "start": batch.start, "steps": batch.steps, "success": batch.success,
            "shortest": dist[inv, starts], "final_distance": dist[inv, batch.final_state],
        }))
    return pd.concat(frames, ignore_index=True)


def load_scenes(names: Sequence[str], scene_dir: Path, split_dir: Path) -> list[tuple[Scene, Split]]:
    import json

    out = []
    for name in names:
        scene = read_scene(scene_dir / f"{name}.h5", load_observation=False, check_distances=False)
        split = Split.from_dict(json.loads((split_dir / f"{name}.json").read_text()))
        out.append((scene, split))
    return out


def write_records(out_dir: Path, records: pd.DataFrame, extra: Mapping[str, Any]) -> None:
    with atomic_path(out_dir, directory=True) as tmp:
        records.to_csv(tmp / "episodes.csv", index=False)
        write_json(tmp / "summary.json", {
            "episodes": int(len(records)), "success_rate": float(records.success.mean()),
            "avg_steps": float(records.steps.mean()), **extra})


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--schedule", required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--params", default="params.yaml")
    args = parser.parse_args(argv)
    set_threads()
    params = load_params(args.params)
    names = list(get(params, "scenes.names"))
    cfg = get(params, "evaluation")
    t0 = time.perf_counter()
    scenes = load_scenes(names, Path("data/scenes"), Path("data/splits"))
    model_path = Path("models") / args.schedule / f"seed{args.seed}" / "model.pt"
    records = run(args.schedule, args.seed, scenes, model_path=model_path, max_steps=int(cfg["max_steps"]),
                  eval_seed=int(cfg["seed"]), progress=True)
    wall = time.perf_counter() - t0
    extra = {"schedule": args.schedule, "seed": args.seed, "wall_seconds": round(wall, 2),
             "agent_steps": int(records.steps.sum())}
    write_records(Path("evaluations") / args.schedule / f"seed{args.seed}", records, extra)
    print(f"evaluate {args.schedule} seed {args.seed}: success {records.success.mean():.1%}, "
          f"avg steps {records.steps.mean():.1f}, {records.steps.sum() / wall:,.0f} agent-steps/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
