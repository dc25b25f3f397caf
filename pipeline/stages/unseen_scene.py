"""Stage `unseen_scene@<seed>`: train on every scene but one, run on the one never seen.

    python -m pipeline.stages.unseen_scene --seed 0
        reads  data/scenes, data/splits/seed<seed>, data/experts, data/datasets/seed<seed>
        writes evaluations/unseen_scene/seed<seed>/episodes.csv  one row per trial on the held-out scene:
                                                               each trained head, a fresh head, the random walk
               evaluations/unseen_scene/seed<seed>/summary.json  success at every cap, per policy
               evaluations/unseen_scene/seed<seed>/model.pt      the network, trained on every scene of
                                                               scenes.names but unseen_scene.scene

``unseen_scene.schedule`` (a schedule of ``schedules``) trains from seed ``<seed>`` with the train
stage's settings, on split ``<seed>`` of the other scenes; the held-out scene's split gives the
trials (:mod:`pipeline.nav.unseen_scene`). Everything is validated before training starts. With
one scene in ``scenes.names`` there is nothing to train on: summary.json says so and nothing else is written.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from pipeline.common.cli import cli, set_threads
from pipeline.common.io import atomic_path, write_json
from pipeline.common.layout import (EXPERTS, SCENES, dataset_file, evaluation_dir, expert_file, resume_file, scene_file,
                                    split_dir, split_file)
from pipeline.common.params import ConfigError, get, load_params
from pipeline.nav.datasets import read_bc_dataset
from pipeline.nav.evaluation import load_scenes
from pipeline.nav.inputs import load_scene_set
from pipeline.nav.model import save_model
from pipeline.nav.schedule import parse_schedule, train_config
from pipeline.nav.train import run_schedule
from pipeline.nav.unseen_scene import NAME, check_unseen_scene, unseen_scene_records, unseen_scene_summary


def run(seed: int, params: dict[str, Any], *, root: Path = Path(".")) -> dict[str, Any]:
    held, trained = check_unseen_scene(params)
    cfg = get(params, NAME)
    if not trained:
        why = f"scenes.names holds only {held}: no other scene to train on"
        with atomic_path(evaluation_dir(NAME, seed, root), directory=True) as tmp:
            write_json(tmp / "summary.json", {"held_out": held, "seed": seed, "skipped": why})
        return {"held": held, "skipped": why}
    tcfg = train_config(get(params, "train"))
    schedule = parse_schedule(str(cfg["schedule"]), {**get(params, "schedules")[cfg["schedule"]], "scenes": trained},
                              frames_per_unit=tcfg.frames_per_unit, samples_per_unit=tcfg.samples_per_unit,
                              all_scenes=trained)
    for n in [*trained, held]:
        need = [scene_file(n, root), split_file(n, seed, root), expert_file(n, root)]
        for path in need + ([dataset_file(n, seed, root)] if n != held else []):
            if not path.exists():
                raise ConfigError(f"{path}: not found; run `dvc repro` for the stages before {NAME}")
    t0 = time.perf_counter()
    scenes = load_scene_set(trained, root / SCENES, split_dir(seed, root), root / EXPERTS)
    bc_data = [read_bc_dataset(dataset_file(n, seed, root)) for n in trained]
    result = run_schedule(schedule, scenes, bc_data, tcfg, seed, resume_path=resume_file(NAME, seed, root))
    train_s = time.perf_counter() - t0
    model = result.model.eval()
    [(scene, split)] = load_scenes([held], root / SCENES, split_dir(seed, root))
    t1 = time.perf_counter()
    records = unseen_scene_records(model, scene, split, caps=[int(c) for c in cfg["caps"]], seed=int(cfg["seed"]))
    eval_s = time.perf_counter() - t1
    summary = unseen_scene_summary(records)
    with atomic_path(evaluation_dir(NAME, seed, root), directory=True) as tmp:
        records.to_csv(tmp / "episodes.csv", index=False)
        save_model(tmp / "model.pt", model, {"schedule": schedule.name, "seed": seed, "scenes": trained,
                                             "held_out": held})
        write_json(tmp / "summary.json", {
            "schedule": schedule.name, "seed": seed, "held_out": held, "trained_on": trained,
            "caps": sorted(int(c) for c in cfg["caps"]), "train_seconds": round(train_s, 1),
            "evaluate_seconds": round(eval_s, 1),
            "policies": {p: {k: _plain(v) for k, v in row.items()} for p, row in summary.to_dict(orient="index").items()}})
    resume_file(NAME, seed, root).unlink(missing_ok=True)
    return {"held": held, "summary": summary, "train_s": train_s, "eval_s": eval_s}


def _plain(v: Any) -> Any:
    """A summary value as JSON: numpy numbers as Python ones, floats to 6 places, NaN as null."""
    v = v.item() if hasattr(v, "item") else v
    if isinstance(v, float):
        return None if v != v else round(v, 6)
    return v


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--params", default="params.yaml")
    args = parser.parse_args(argv)
    set_threads()
    params = load_params(args.params)
    r = run(args.seed, params)
    if "skipped" in r:
        print(f"{NAME} seed {args.seed}: not run: {r['skipped']}")
        return 0
    cap = max(get(params, f"{NAME}.caps"))
    for policy, row in r["summary"].iterrows():
        print(f"{NAME} {r['held']} seed {args.seed}: {policy}: success {row[f'success_{cap}']:.1%} within {cap:,} steps")
    print(f"{NAME}: trained in {r['train_s']:.0f} s, evaluated in {r['eval_s']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
