"""Stage `generalise@<seed>`: the re-implementation study's evaluations of one DRL model.

    python -m pipeline.stages.generalise --seed 0
        reads  models/nav/<generalisation.schedule>/seed<seed>/model.pt, data/scenes/*.h5, data/splits/seed<seed>/*.json
        writes evaluations/generalisation/seed<seed>/episodes.csv  per-episode logs (length, return,
                                                                    initial and final shortest distance)
               evaluations/generalisation/seed<seed>/traces.json   a few trajectories (state ids) to draw
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from pipeline.common.cli import cli, set_threads
from pipeline.common.io import atomic_path, write_json
from pipeline.common.layout import SCENES, generalisation_dir, model_dir, split_dir
from pipeline.common.params import build_dataclass, get, load_params
from pipeline.nav.env import EnvConfig
from pipeline.nav.evaluation import check_compatible, load_scenes
from pipeline.nav.generalisation import generalisation_records, traces


def run(model_path: Path, scenes, cfg, out_dir: Path, env: EnvConfig | None = None) -> dict:
    from pipeline.nav.model import load_model

    if not model_path.exists():
        raise FileNotFoundError(f"no trained model at {model_path}; the generalisation study needs "
                                f"generalisation.schedule's train stage")
    model = load_model(model_path)
    model.eval()
    for scene, _ in scenes:
        check_compatible(model, scene.name, scene.feature_dim)
    seed = int(cfg["seed"])
    t0 = time.perf_counter()
    records = generalisation_records(model, scenes, targets_per_category=int(cfg["targets_per_category"]),
                                     starts_per_target=int(cfg["starts_per_target"]),
                                     max_steps=int(cfg["max_steps"]), seed=seed,
                                     short_caps=[int(c) for c in cfg.get("short_caps", [])],
                                     **({"env": env} if env is not None else {}))
    tr = traces(model, scenes, int(cfg["traces_per_scene"]), int(cfg["max_steps"]), seed)
    wall = time.perf_counter() - t0
    with atomic_path(out_dir, directory=True) as tmp:
        records.to_csv(tmp / "episodes.csv", index=False)
        (tmp / "traces.json").write_text(json.dumps(tr))
        write_json(tmp / "summary.json", {"episodes": int(len(records)), "wall_seconds": round(wall, 2)})
    return {"episodes": len(records), "wall": wall}


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--params", default="params.yaml")
    args = parser.parse_args(argv)
    set_threads()
    params = load_params(args.params)
    cfg = get(params, "generalisation")
    scenes = load_scenes(list(get(params, "scenes.names")), SCENES, split_dir(args.seed))
    model_path = model_dir(str(cfg["schedule"]), args.seed) / "model.pt"
    env = build_dataclass(EnvConfig, get(params, "train.env"), "train.env")
    r = run(model_path, scenes, cfg, generalisation_dir(args.seed), env)
    print(f"generalisation seed {args.seed}: {r['episodes']} episodes in {r['wall']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
