"""Stage `coverage@<seed>-<rung>-<schedule>`: one rung of the coverage ladder (opt-in, `coverage.seeds`).

    python -m pipeline.stages.coverage --seed 0 --rung 20 --schedule il1
        reads  data/scenes, data/experts, data/splits/seed<seed> (the evaluation targets and starts)
        writes data/coverage/seed<seed>/T<rung>/<schedule>/episodes.csv   one row per unseen-target trial,
                                                                       with the nearest training target's distance
               data/coverage/seed<seed>/T<rung>/<schedule>/splits/       the rung's split of every scene
               data/coverage/seed<seed>/T<rung>/<schedule>/summary.json  success, held-out BC accuracy, seconds
               data/coverage/seed<seed>/T<rung>/<schedule>/model.pt      the network

``<rung>`` training targets per scene (a whole number, a fraction of the non-evaluation states,
or None: every one; :mod:`pipeline.nav.coverage`) train the schedule from seed ``<seed>`` with the
train stage's settings (BC samples drawn as the datasets stage draws them); the network is then
evaluated as the evaluate stage evaluates (split ``<seed>``'s unseen targets and starts, the
evaluation cap and seed). Everything is validated before training starts.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.common.cli import cli, set_threads
from pipeline.common.io import atomic_path, write_json
from pipeline.common.layout import EXPERTS, SCENES, expert_file, resume_file, scene_file, split_file
from pipeline.common.params import ConfigError, get, load_params
from pipeline.common.seeding import derive_seed
from pipeline.nav.algorithms.bc import optimal_action_rate
from pipeline.nav.coverage import (NAME, check_coverage, nearest_training_target, parse_rung, rung_dir, rung_label,
                                   rung_split)
from pipeline.nav.datasets import build_bc_dataset
from pipeline.nav.evaluation import unseen_trials
from pipeline.nav.inputs import load_scene_set
from pipeline.nav.model import save_model
from pipeline.nav.schedule import parse_schedule, train_config
from pipeline.nav.splits import Split
from pipeline.nav.train import run_schedule
from pipeline.scenes.contract import read_scene
from pipeline.scenes.experts import read_table


def run(seed: int, rung_arg: str, schedule_name: str, params: dict[str, Any], *, root: Path = Path(".")) -> dict[str, Any]:
    rungs = check_coverage(params)
    rung = parse_rung(rung_arg)
    if rung not in rungs:
        raise ConfigError(f"--rung {rung_arg}: not one of coverage.rungs {get(params, f'{NAME}.rungs')}")
    if schedule_name not in get(params, f"{NAME}.schedules"):
        raise ConfigError(f"--schedule {schedule_name}: not one of coverage.schedules {get(params, f'{NAME}.schedules')}")
    names = list(get(params, "scenes.names"))
    tcfg = train_config(get(params, "train"))
    schedule = parse_schedule(schedule_name, get(params, "schedules")[schedule_name],
                              frames_per_unit=tcfg.frames_per_unit, samples_per_unit=tcfg.samples_per_unit,
                              all_scenes=names)
    for n in names:
        for path in (scene_file(n, root), split_file(n, seed, root), expert_file(n, root)):
            if not path.exists():
                raise ConfigError(f"{path}: not found; run `dvc repro` for the stages before {NAME}")
    ecfg = get(params, "evaluation")
    datasets_seed = int(get(params, "train.datasets_seed")) + int(seed)
    scenes, splits = {}, {}
    for n in names:  # every rung's split first: a rung a scene cannot hold is refused before anything is written
        scenes[n] = read_scene(scene_file(n, root), load_observation=False, check_distances=False)
        base = Split.from_dict(json.loads(split_file(n, seed, root).read_text()))
        splits[n] = rung_split(base, scenes[n].num_states, rung, seed)
    out = rung_dir(seed, rung_arg, schedule_name, root)
    with atomic_path(out, directory=True) as tmp:
        (tmp / "splits").mkdir()
        bc_data, tables = [], {}
        for n in names:
            scene, split = scenes[n], splits[n]
            write_json(tmp / "splits" / f"{n}.json", split.to_dict())
            table = read_table(expert_file(n, root))
            # the datasets stage's draw, over this rung's training targets
            bc_data.append(build_bc_dataset(n, scene.graph, table.targets, table.distance, table.optimal_actions,
                                            np.asarray(split.train_targets, np.int64),
                                            np.random.default_rng(derive_seed(datasets_seed, "datasets", n))))
            tables[n] = table
        train_set = load_scene_set(names, root / SCENES, tmp / "splits", root / EXPERTS)
        t0 = time.perf_counter()
        resume = resume_file(f"{NAME}-T{rung_arg}-{schedule_name}", seed, root)
        result = run_schedule(schedule, train_set, bc_data, tcfg, seed, resume_path=resume)
        train_s = time.perf_counter() - t0
        model = result.model.eval()
        t1 = time.perf_counter()
        frames, heldout = [], {}
        for i, n in enumerate(names):
            scene, split = scenes[n], splits[n]
            # the evaluate stage's trials, so a rung equal to the split's own trains and scores the same ones
            trials = unseen_trials(model, scene, split, schedule=schedule_name, seed=seed, eval_seed=int(ecfg["seed"]),
                                   max_steps=int(ecfg["max_steps"]))
            batch = trials.batch
            near = nearest_training_target(scene.graph, split)
            frames.append(pd.DataFrame({
                "schedule": schedule_name, "seed": int(seed), "rung": rung_label(rung), "scene": n, "target": batch.target,
                "start": batch.start, "steps": batch.steps, "success": batch.success, "shortest": trials.shortest,
                "nearest": [near[int(t)] for t in batch.target], "train_targets": len(split.train_targets)}))
            held = build_bc_dataset(n, scene.graph, tables[n].targets, tables[n].distance, tables[n].optimal_actions,
                                    np.asarray(split.eval_targets, np.int64),
                                    np.random.default_rng(tcfg.monitor.seed)).select_forms(list(tcfg.bc.forms))
            heldout[n] = optimal_action_rate(model, train_set, held, i)
        eval_s = time.perf_counter() - t1
        records = pd.concat(frames, ignore_index=True)
        records.to_csv(tmp / "episodes.csv", index=False)
        save_model(tmp / "model.pt", model, {"schedule": schedule_name, "seed": seed, "rung": rung_arg})
        summary = {
            "schedule": schedule_name, "seed": int(seed), "rung": rung_label(rung),
            "train_targets": {n: len(splits[n].train_targets) for n in names},
            "success_rate": round(float(records["success"].mean()), 6),
            "heldout_accuracy": {n: round(float(v), 6) for n, v in heldout.items()},
            "train_seconds": round(train_s, 1), "evaluate_seconds": round(eval_s, 1),
            "phases": [{k: p[k] for k in ("algorithm", "frames", "updates", "wall_seconds") if k in p}
                       for p in result.phases]}
        write_json(tmp / "summary.json", summary)
    resume.unlink(missing_ok=True)
    return summary


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rung", required=True, help="training targets per scene: a whole number, a fraction, None")
    parser.add_argument("--schedule", required=True)
    parser.add_argument("--params", default="params.yaml")
    args = parser.parse_args(argv)
    set_threads()
    s = run(args.seed, args.rung, args.schedule, load_params(args.params))
    print(f"{NAME} seed {args.seed} T={args.rung} {args.schedule}: success {s['success_rate']:.1%} on unseen targets, "
          f"trained {s['train_seconds']:.0f} s, evaluated {s['evaluate_seconds']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
