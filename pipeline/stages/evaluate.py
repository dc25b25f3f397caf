"""Stage `evaluate@<schedule>-<seed>`: unseen-target evaluation of one trained model.

    python -m pipeline.stages.evaluate --schedule drl1 --seed 0
        reads  models/nav/<schedule>/seed<seed>/model.pt, data/scenes/*.h5, data/splits/seed<seed>/*.json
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

import pandas as pd

from pipeline.common.cli import cli, set_threads
from pipeline.common.io import atomic_path, write_json
from pipeline.common.layout import SCENES, evaluation_dir, model_dir, split_dir
from pipeline.common.params import get, load_params
from pipeline.nav.evaluation import REFERENCE_POLICIES, check_compatible, load_scenes, unseen_trials
from pipeline.nav.splits import Split
from pipeline.scenes.contract import Scene


def run(schedule: str, seed: int, scenes: Sequence[tuple[Scene, Split]], *, model_path: Path | None,
        max_steps: int, eval_seed: int, progress: bool = False) -> pd.DataFrame:
    """Per-episode records of one model (or reference policy) on every scene's unseen targets."""
    model, heads = None, {}
    if schedule not in REFERENCE_POLICIES:
        from pipeline.nav.model import load_model

        if model_path is None or not Path(model_path).exists():
            raise FileNotFoundError(f"no trained model at {model_path}; run `dvc repro train@{schedule}-{seed}` first")
        model = load_model(model_path)
        model.eval()
        heads = {scene.name: check_compatible(model, scene.name, scene.feature_dim) for scene, _ in scenes}
    frames = []
    it = scenes
    if progress:
        from pipeline.common.progress import bar

        it = bar(scenes, desc=f"evaluate {schedule} seed {seed}", unit="scene")
    for scene, split in it:
        trials = unseen_trials(model if model is not None else schedule, scene, split, schedule=schedule, seed=seed,
                               eval_seed=eval_seed, max_steps=max_steps, head=heads.get(scene.name))
        batch = trials.batch
        frames.append(pd.DataFrame({
            "schedule": schedule, "seed": int(seed), "scene": scene.name, "target": batch.target,
            "start": batch.start, "steps": batch.steps, "success": batch.success,
            "shortest": trials.shortest, "final_distance": trials.final_distance,
        }))
    return pd.concat(frames, ignore_index=True)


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
    scenes = load_scenes(names, SCENES, split_dir(args.seed))  # seed k: split k, the one it trained on
    model_path = model_dir(args.schedule, args.seed) / "model.pt"
    records = run(args.schedule, args.seed, scenes, model_path=model_path, max_steps=int(cfg["max_steps"]),
                  eval_seed=int(cfg["seed"]), progress=True)
    wall = time.perf_counter() - t0
    extra = {"schedule": args.schedule, "seed": args.seed, "wall_seconds": round(wall, 2),
             "agent_steps": int(records.steps.sum())}
    write_records(evaluation_dir(args.schedule, args.seed), records, extra)
    print(f"evaluate {args.schedule} seed {args.seed}: success {records.success.mean():.1%}, "
          f"avg steps {records.steps.mean():.1f}, {records.steps.sum() / wall:,.0f} agent-steps/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
