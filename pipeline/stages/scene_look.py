"""Stage `scene_look@<name>`: reports/scenes/<name>/, a top-down map, a strip of views and the
scene's most alike pairs of views.

    python -m pipeline.stages.scene_look --scene bathroom_02
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pipeline.common.cli import cli
from pipeline.common.io import atomic_path
from pipeline.common.layout import SCENE_LOOKS, scene_file
from pipeline.scenes.contract import read_scene


def run(scene_path: Path, out_dir: Path) -> list[Path]:
    from pipeline.scenes.look import render_scene_look

    scene = read_scene(scene_path, check_distances=False)
    with atomic_path(out_dir, directory=True) as tmp:
        render_scene_look(scene, None, tmp)
    return sorted(out_dir.iterdir())


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scene", required=True)
    args = parser.parse_args(argv)
    files = run(scene_file(args.scene), SCENE_LOOKS / args.scene)
    print(f"scene look {args.scene}: {', '.join(p.name for p in files)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
