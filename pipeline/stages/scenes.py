"""Stage `scenes@<name>`: build one scene dump, data/scenes/<name>.h5, from the configured source,
and record how long it took in data/scene_builds/<name>.json (outside the dump, whose bytes then
depend only on the scene).

    python -m pipeline.stages.scenes --scene bathroom_02
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Mapping

from pipeline.common.cli import cli, scene_stage_args, set_threads
from pipeline.common.io import write_json
from pipeline.common.layout import SCENE_BUILDS, SCENES
from pipeline.common.params import get
from pipeline.scenes.contract import write_scene
from pipeline.scenes.sources.registry import build_scene


def run(name: str, scenes_cfg: Mapping[str, Any], encoder_cfg: Mapping[str, Any], out: Path, *,
        progress: bool = False, builds_dir: Path | None = None) -> dict[str, Any]:
    """Build, validate and write scene ``name`` (and, with ``builds_dir``, its build summary there);
    return that summary. Nothing is written on error."""
    names = list(scenes_cfg.get("names", []))
    if name not in names:
        from pipeline.common.params import ConfigError

        raise ConfigError(f"scene '{name}' is not in scenes.names; valid: {', '.join(names)}")
    t0 = time.perf_counter()
    scene = build_scene(name, scenes_cfg, encoder_cfg, progress=progress)
    seconds = round(time.perf_counter() - t0, 3)
    write_scene(out, scene)
    summary = {"scene": name, "num_states": scene.num_states, "feature_dim": scene.feature_dim, "seconds": seconds}
    if builds_dir is not None:
        write_json(Path(builds_dir) / f"{name}.json", summary)
    return summary


@cli
def main(argv: list[str] | None = None) -> int:
    args, params = scene_stage_args(__doc__, argv, out_dir={"type": Path, "default": SCENES},
                                    builds_dir={"type": Path, "default": SCENE_BUILDS})
    set_threads()
    summary = run(args.scene, get(params, "scenes"), get(params, "encoder"), args.out_dir / f"{args.scene}.h5",
                  progress=True, builds_dir=args.builds_dir)
    print(f"scene {summary['scene']}: {summary['num_states']} states, D = {summary['feature_dim']}, "
          f"{summary['seconds']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
