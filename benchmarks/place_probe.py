"""Where does a trained network put each unseen target? Its place read-out, its fusion-layer match, and walls.

  python benchmarks/place_probe.py /tmp/bc_sweep/b1024                       # one bc_sweep variant
  python benchmarks/place_probe.py /tmp/bc_sweep/b1024 /tmp/bc_sweep/b1024-nbr1 --summary

Reads one or more variant directories written by ``benchmarks/bc_sweep.py`` (``model.pt``,
``splits/``, ``episodes.csv``, ``params.yaml``) and prints, for every unseen target of the split:

- ``wall``: whether the target view faces a wall or a piece of furniture from half a cell (its
  forward move is blocked), so that the picture is a close-up of one surface;
- the variant's success on it (100 starts, the cap) and the median over starts of steps / shortest;
- ``read-out error``: the siamese embedding of the target view (the layer on the view four times,
  what the fusion layer reads of a target) read out linearly to its location (ridge regression
  fitted on the *training* targets' states of its scene, never on the unseen ones), in metres from
  where the view was taken; beside it the median error over the training states it was fitted on;
- ``fusion match``: the training target whose target half of the fusion layer is most like this
  target's (cosine) and how many moves it lies from the target: the place a policy that generalises
  by likeness heads for.

``--summary`` prints one line per variant instead: success and median ratio over the wall-facing
targets and over the others. ``--views PNG`` draws the wall-facing unseen targets of the given
variants' splits side by side (the committed ``benchmarks/wall_closeups.png``: seed 0's and seed 1's). Not a test; seconds to run. The numbers it gave:
``benchmarks/bc_sweep.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.attractor_probe import PolicyField  # noqa: E402
from benchmarks.temper_probe import Run  # noqa: E402

RIDGE = 1e-2
"""the ridge penalty of the place read-out (on embeddings of a few hundred units)"""


def target_rows(run: Run):
    """One row per unseen target: scene, target, wall, success, ratio, read-out error, its training
    median, fusion match and its moves."""
    import numpy as np
    import pandas as pd

    from pipeline.scenes.graph import distances_to

    model = run.model(1.0)
    episodes = pd.read_csv(run.dir / "episodes.csv")
    episodes["ratio"] = episodes["steps"] / episodes["shortest"]
    rows = []
    for name in run.names:
        scene, split = run.scenes[name], run.splits[name]
        field = PolicyField(model, run.names.index(name), scene.features(0).astype(np.float32))
        emb, half = field.embedding.astype(np.float64), field.target.double().numpy()
        theta = np.deg2rad(scene.rotation.astype(np.float64))
        place = np.column_stack([scene.location.astype(np.float64), np.cos(theta), np.sin(theta)])
        train = np.asarray(split.train_targets, np.int64)
        x = np.column_stack([emb, np.ones(len(emb))])
        coef = np.linalg.solve(x[train].T @ x[train] + RIDGE * np.eye(x.shape[1]), x[train].T @ place[train])
        err = np.linalg.norm((x @ coef)[:, :2] - place[:, :2], axis=1)
        unit = half / np.maximum(np.linalg.norm(half, axis=1, keepdims=True), 1e-12)
        of_scene = episodes[episodes["scene"] == name]
        for t in split.eval_targets:
            moves = distances_to(scene.graph, np.array([t]))[0]
            cos = unit[train] @ unit[t]
            match = int(train[np.argmax(cos)])
            trials = of_scene[of_scene["target"] == t]
            rows.append({"scene": name, "target": int(t), "wall": bool(scene.graph[t, 0] < 0),
                         "success": float(trials["success"].mean()), "ratio": float(trials["ratio"].median()),
                         "read-out error m": float(err[t]), "training median m": float(np.median(err[train])),
                         "fusion match": match, "its moves": int(moves[match]), "cosine": float(cos.max())})
    return pd.DataFrame(rows)


def draw_wall_targets(runs: list[Run], out: Path) -> None:
    """The views of the wall-facing unseen targets of ``runs``' splits (each split once), in one row."""
    import numpy as np
    from PIL import Image

    from pipeline.scenes.contract import read_scene

    views, seen = [], set()
    for run in runs:
        seed = int(run.summary["seed"])
        for name in run.names:
            split = run.splits[name]
            if (name, seed) in seen:
                continue
            seen.add((name, seed))
            walls = [t for t in split.eval_targets if run.scenes[name].graph[t, 0] < 0]
            if walls:
                obs = read_scene(run.scene_dir / f"{name}.h5", load_observation=True, check_distances=False).observation
                views += [np.asarray(obs[t]) for t in walls]
                print(f"seed {seed} {name}: {', '.join(map(str, walls))}")
    if not views:
        raise SystemExit("no unseen target faces a wall in these splits")
    gap = np.full((views[0].shape[0], 8, 3), 255, np.uint8)
    row = np.concatenate([x for v in views for x in (v, gap)][:-1], axis=1)
    Image.fromarray(row).resize((row.shape[1] * 2 // 3, row.shape[0] * 2 // 3)).save(out, optimize=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path, help="bc_sweep variant directories")
    ap.add_argument("--summary", action="store_true", help="one line per variant: wall-facing targets against the rest")
    ap.add_argument("--views", type=Path, help="draw the wall-facing unseen targets' views to this PNG and stop")
    args = ap.parse_args(argv)
    if args.views:
        draw_wall_targets([Run(d, ROOT / "data" / "scenes") for d in args.runs], args.views)
        return 0
    lines = []
    for run_dir in args.runs:
        table = target_rows(Run(run_dir, ROOT / "data" / "scenes"))
        if not args.summary:
            print(f"## {run_dir}\n")
            print(table.to_markdown(index=False, floatfmt=".2f"), "\n")
        wall, other = table[table["wall"]], table[~table["wall"]]
        lines.append(f"| {run_dir.name} | {len(wall)} | {100 * wall['success'].mean():.1f} % | "
                     f"{wall['ratio'].median():.1f} | {wall['read-out error m'].median():.2f} | "
                     f"{len(other)} | {100 * other['success'].mean():.1f} % | {other['ratio'].median():.1f} | "
                     f"{other['read-out error m'].median():.2f} |")
    print("| variant | wall-facing targets | success | median ratio | read-out error m | other targets | success "
          "| median ratio | read-out error m |")
    print("|---|---|---|---|---|---|---|---|---|")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
