"""Stage `experts@<name>`: shortest distances and optimal-action sets, checked against the dump.

    python -m pipeline.stages.experts --scene bathroom_02
        -> data/experts/bathroom_02.h5    datasets targets (T,), distance (T, N), optimal_actions (T, N)
        -> data/experts/bathroom_02.json  validation report
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.common.cli import cli, scene_stage_args
from pipeline.common.io import write_json
from pipeline.common.layout import expert_file, scene_file, split_file
from pipeline.common.params import get
from pipeline.scenes.contract import read_scene
from pipeline.scenes.experts import compute_experts, summarise, write_table


def run(scene_path: Path, split_path: Path, all_pairs_max_states: int, out: Path, report: Path) -> dict[str, Any]:
    t0 = time.perf_counter()
    # The BFS check against the dump happens once, in compute_experts, not again on load.
    scene = read_scene(scene_path, load_observation=False, check_distances=False)
    split = json.loads(Path(split_path).read_text())
    needed = np.array(sorted(set(split["train_targets"]) | set(split["eval_targets"])), dtype=np.int64)
    table = compute_experts(scene, needed, all_pairs_max_states=all_pairs_max_states, source=str(scene_path))
    missing = np.setdiff1d(needed, table.targets)
    assert missing.size == 0, f"expert table lacks targets {missing[:5]}"
    summary = {"scene": scene.name, **summarise(table),
               "mode": "all_pairs" if scene.num_states <= all_pairs_max_states else "per_target",
               "verified_against_dump": scene.distance is not None,
               "seconds": round(time.perf_counter() - t0, 3)}
    write_table(out, table, {"scene": scene.name, "mode": summary["mode"]})
    write_json(report, summary)
    return summary


@cli
def main(argv: list[str] | None = None) -> int:
    args, params = scene_stage_args(__doc__, argv)
    n = args.scene
    s = run(scene_file(n), split_file(n), int(get(params, "experts.all_pairs_max_states")), expert_file(n),
            expert_file(n, suffix=".json"))
    print(f"experts {args.scene}: {s['num_targets']} targets x {s['num_states']} states ({s['mode']}), "
          f"max distance {s['max_distance']}, {s['seconds']:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
