"""Stage `experts@<name>`: shortest distances and optimal-action sets, checked against the dump.

    python -m pipeline.stages.experts --scene bathroom_02
        -> data/experts/bathroom_02.h5    datasets targets (N,), distance (N, N), optimal_actions (N, N)
        -> data/experts/bathroom_02.json  validation report
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from pipeline.common.cli import cli, scene_stage_args
from pipeline.common.io import write_json
from pipeline.common.layout import expert_file, scene_file
from pipeline.common.params import ConfigError, get
from pipeline.scenes.contract import read_scene
from pipeline.scenes.experts import compute_experts, summarise, write_table


def run(scene_path: Path, all_pairs_max_states: int, out: Path, report: Path) -> dict[str, Any]:
    """The all-pairs table of one scene: every state is a target, so one table serves the split
    of every seed (splits differ per seed, the expert does not). A scene above
    ``all_pairs_max_states`` states is refused before anything is written."""
    # The BFS check against the dump happens once, in compute_experts, not again on load.
    scene = read_scene(scene_path, load_observation=False, check_distances=False)
    if scene.num_states > all_pairs_max_states:
        raise ConfigError(f"experts.all_pairs_max_states: {all_pairs_max_states}; {scene_path} has "
                          f"{scene.num_states} states, and the expert table holds every pair (about "
                          f"{scene.num_states ** 2 * 5 / 2**30:.1f} GiB); raise the limit to at least {scene.num_states}")
    table = compute_experts(scene, all_pairs_max_states=all_pairs_max_states, source=str(scene_path))
    # No wall time in the report: a rebuild keeps its bytes, so the stages after it stay current.
    summary = {"scene": scene.name, **summarise(table), "mode": "all_pairs",
               "verified_against_dump": scene.distance is not None}
    write_table(out, table, {"scene": scene.name, "mode": summary["mode"]})
    write_json(report, summary)
    return summary


@cli
def main(argv: list[str] | None = None) -> int:
    args, params = scene_stage_args(__doc__, argv)
    n = args.scene
    t0 = time.perf_counter()
    s = run(scene_file(n), int(get(params, "experts.all_pairs_max_states")), expert_file(n),
            expert_file(n, suffix=".json"))
    print(f"experts {args.scene}: {s['num_targets']} targets x {s['num_states']} states ({s['mode']}), "
          f"max distance {s['max_distance']}, {time.perf_counter() - t0:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
