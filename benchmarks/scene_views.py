"""How well each scene's views identify their place: side by side for folders of scene dumps.

  python benchmarks/scene_views.py data/scenes /tmp/glyphs/data/scenes   # one table, a block per folder

Per scene (EfficientNet features as the dumps hold them, cosine between two states' features):

- **twins >= 0.99**: share of states with another state at cosine 0.99 or more;
- **far max**: the highest cosine between two states at least ``FAR_MOVES`` moves apart (the pair a
  policy that takes one for the other walks off from);
- **far median**: over states, the median of each state's highest cosine to a state that far;
- **far >= 0.95**: share of states with a state that far at cosine 0.95 or more;
- **nearest view >= 7 moves**: share of states whose most similar other view (the highest cosine)
  lies 7 or more moves away: a target whose view looks more like a place elsewhere than like its
  own surroundings. An image-goal policy that generalises by likeness walks to that place: on
  seed 0's 30 unseen targets (IL 2 with ``train.bc.batch_size=1024``) the 7 targets of this kind
  were the 7 with the highest median steps over the shortest path (17-909x; the other 23: 1.1-15.8x),
  the two never reached among them (``benchmarks/bc_sweep.md``).

Not a test: it reads dumps that a run built. The numbers it gave: ``benchmarks/scene_views.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

NEAR_VIEW_MOVES = 7
"""a state whose most similar other view lies this many moves away or more looks like somewhere else"""


def view_stats(path: Path) -> dict[str, float]:
    from pipeline.scenes.contract import read_scene
    from pipeline.scenes.graph import distances_to
    from pipeline.scenes.look import FAR_MOVES
    from pipeline.scenes.lookalikes import cosines

    scene = read_scene(path, load_observation=False, check_distances=False)
    n = scene.num_states
    d = np.asarray(distances_to(scene.graph, np.arange(n)).T, dtype=np.int64)
    big = np.iinfo(np.int64).max
    moves = np.minimum(np.where(d < 0, big, d), np.where(d.T < 0, big, d.T))
    cos = cosines(scene.features())
    far = np.where(moves >= FAR_MOVES, cos, -np.inf)
    far_best = far.max(axis=1)
    nearest_view = cos.argmax(axis=1)  # cosines() puts -inf on the diagonal: a state's twin (Lookalikes.twin)
    return {
        "scene": path.stem, "states": n,
        "twins >= 0.99 %": 100 * float((cos.max(axis=1) >= 0.99).mean()),
        "max": float(cos.max()),
        "far max": float(far_best.max()),
        "far median": float(np.median(far_best)),
        "far >= 0.95 %": 100 * float((far_best >= 0.95).mean()),
        f"nearest view >= {NEAR_VIEW_MOVES} moves %": 100 * float((moves[np.arange(n), nearest_view] >= NEAR_VIEW_MOVES).mean()),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="+", type=Path, help="folders of scene dumps (<scene>.h5)")
    args = ap.parse_args(argv)
    rows = []
    for folder in args.folders:
        dumps = sorted(folder.glob("*.h5"))
        if not dumps:
            print(f"error: {folder}: no scene dump (*.h5) there", file=sys.stderr)
            return 2
        rows += [{"dumps": str(folder), **view_stats(p)} for p in dumps]
    print(pd.DataFrame(rows).round(3).to_markdown(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
