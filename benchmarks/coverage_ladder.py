"""Coverage ladder: success on unseen targets against the number of training targets per scene.

  git worktree add /tmp/ladder HEAD && cd /tmp/ladder && ln -s /path/to/.venv .venv
  python benchmarks/coverage_ladder.py --ladder 5 null 20 80 --schedules il1 \
      --override scenes.miniworld.wall_panels=true --out /tmp/ladder_out
  python benchmarks/coverage_ladder.py --table /tmp/ladder_out   # the markdown table of what ran

Run it in a scratch checkout (a worktree or clone): for each rung T it composes ``params.yaml``
with ``splits.num_train_targets=T`` (and the ``--override`` keys), runs the stage shells
(splits, experts, datasets for every scene; train and evaluate for each schedule, seed 0) in
place, and copies each evaluation and split into ``<out>/T<T>/``. Scene dumps are built once if
``data/scenes`` lacks them. The evaluation targets are drawn before the training targets, so
every rung is scored on the same unseen targets. The random walk is evaluated once.

The table: success at the 10,000-step cap and within 500 steps, mean steps over the shortest path
(a failure counts at the cap), SPL, the share of (scene, target) pairs whose median over starts is
within 2x the shortest path, and success split by how many steps the nearest training target is
from the unseen one. Results and what they decided: ``benchmarks/coverage_ladder.md``. Not a test.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

NEAR_BANDS = ((1, 2, "1-2"), (3, 5, "3-5"), (6, 10**9, "6+"))


def _stage(*args: str) -> None:
    subprocess.run([sys.executable, "-m", *args], check=True, stdout=subprocess.DEVNULL)


def run_ladder(ladder: list[str], schedules: list[str], overrides: list[str], out: Path) -> None:
    from pipeline.common.layout import SCENES
    from pipeline.common.params import get, load_params

    for rung in ladder:
        print(f"T = {rung}", flush=True)
        # drl1 is named so that the checks accept the schedule list (Table 1 normalises by it);
        # it is never trained here.
        names = ",".join(dict.fromkeys(["drl1", *schedules]))
        _stage("pipeline.config", *overrides, f"splits.num_train_targets={rung}", "train.seeds=[0]",
               f"train.schedule_names=[{names}]", "generalisation.schedule=drl1")
        scenes = list(get(load_params(), "scenes")["names"])
        for scene in scenes:
            if not (SCENES / f"{scene}.h5").exists():
                _stage("pipeline.stages.scenes", "--scene", scene)
            for stage in ("splits", "experts", "datasets"):
                _stage(f"pipeline.stages.{stage}", "--scene", scene)
        dest = out / f"T{rung}"
        dest.mkdir(parents=True, exist_ok=True)
        for scene in scenes:
            shutil.copy(Path("data/splits/seed0") / f"{scene}.json", dest / f"{scene}.json")
        for schedule in schedules:
            t0 = time.perf_counter()
            _stage("pipeline.stages.train", "--schedule", schedule, "--seed", "0")
            t1 = time.perf_counter()
            _stage("pipeline.stages.evaluate", "--schedule", schedule, "--seed", "0")
            t2 = time.perf_counter()
            shutil.copytree(Path("evaluations") / schedule / "seed0", dest / schedule, dirs_exist_ok=True)
            shutil.copy(Path("models/nav") / schedule / "seed0" / "phases.json", dest / schedule / "phases.json")
            (dest / schedule / "seconds.json").write_text(json.dumps({"train": t1 - t0, "evaluate": t2 - t1}))
            print(f"  {schedule}: train {t1 - t0:.0f} s, evaluate {t2 - t1:.0f} s", flush=True)
    if not (out / "random").exists():
        _stage("pipeline.stages.evaluate", "--schedule", "random", "--seed", "0")
        shutil.copytree(Path("evaluations") / "random" / "seed0", out / "random")


def _nearest_training_target(out: Path, rung: str, scenes_dir: Path) -> dict[tuple[str, int], tuple[int, int]]:
    """(scene, unseen target) -> (steps from the nearest training target to it, training targets)."""
    from pipeline.scenes.contract import read_scene
    from pipeline.scenes.graph import distances_to

    near = {}
    for path in sorted((out / f"T{rung}").glob("*.json")):
        split = json.loads(path.read_text())
        graph = read_scene(scenes_dir / f"{path.stem}.h5", load_observation=False, check_distances=False).graph
        train = np.asarray(split["train_targets"])
        for target in split["eval_targets"]:
            steps = distances_to(graph, [int(target)])[0]  # from every state to the target
            near[(path.stem, int(target))] = (int(steps[train].min()), int(train.size))
    return near


def scores(episodes: pd.DataFrame, cap: int) -> dict[str, float]:
    steps = np.where(episodes.success, episodes.steps, cap)
    per_pair = pd.Series(steps / episodes.shortest).groupby([episodes.scene, episodes.target]).median()
    return {
        "success %": 100 * episodes.success.mean(),
        "within 500 %": 100 * (episodes.success & (episodes.steps <= 500)).mean(),
        "steps / shortest": float((steps / episodes.shortest).mean()),
        "SPL": float(np.where(episodes.success, episodes.shortest / np.maximum(episodes.steps, episodes.shortest),
                              0).mean()),
        "pairs <= 2x %": 100 * float((per_pair <= 2).mean()),
    }


def table(out: Path, scenes_dir: Path, cap: int = 10_000) -> str:
    rows = []
    for rung_dir in sorted(out.glob("T*"), key=lambda p: (p.name != "Tnull", p.name)):
        rung = rung_dir.name[1:]
        near = _nearest_training_target(out, rung, scenes_dir)
        counts = sorted({n for _, n in near.values()})
        for sched_dir in sorted(p for p in rung_dir.iterdir() if p.is_dir()):
            ep = pd.read_csv(sched_dir / "episodes.csv")
            ep["near"] = [near[(s, int(t))][0] for s, t in zip(ep.scene, ep.target)]
            row = {"T": rung, "training targets / scene": f"{counts[0]}-{counts[-1]}", "schedule": sched_dir.name,
                   **scores(ep, cap)}
            for lo, hi, label in NEAR_BANDS:
                sub = ep[(ep.near >= lo) & (ep.near <= hi)]
                row[f"success, nearest {label} steps"] = (
                    f"{100 * sub.success.mean():.1f} % ({sub.groupby(['scene', 'target']).ngroups})" if len(sub) else "-")
            seconds = sched_dir / "seconds.json"
            if seconds.exists():
                row["train s"] = round(json.loads(seconds.read_text())["train"])
            rows.append(row)
    if (out / "random").exists():
        rows.append({"T": "-", "schedule": "random walk", **scores(pd.read_csv(out / "random" / "episodes.csv"), cap)})
    return pd.DataFrame(rows).round(3).to_markdown(index=False)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ladder", nargs="+", default=["5", "20", "80", "null"],
                    help="values of splits.num_train_targets (whole numbers, fractions, null)")
    ap.add_argument("--schedules", nargs="+", default=["il1"])
    ap.add_argument("--override", nargs="*", default=[], help="more pipeline.config overrides for every rung")
    ap.add_argument("--out", type=Path, default=Path("/tmp/coverage_ladder"))
    ap.add_argument("--table", type=Path, help="print the table of the runs in this folder and exit")
    ap.add_argument("--scenes-dir", type=Path, default=Path("data/scenes"), help="the dumps the runs used")
    args = ap.parse_args(argv)
    if args.table:
        print(table(args.table, args.scenes_dir))
        return 0
    run_ladder(args.ladder, args.schedules, args.override, args.out)
    print(table(args.out, args.scenes_dir))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
