"""A training run's inputs, read from the stage outputs: each scene's features and moves
(``data/scenes``), its training targets (the split) and the expert's distances to them
(``data/experts``), as the :class:`~pipeline.nav.env.SceneSet` the trainers step."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Sequence

import numpy as np

from pipeline.common.params import ConfigError
from pipeline.nav.env import NavScene, SceneSet


def load_scene_set(names: Sequence[str], scenes_dir: Path, splits_dir: Path, experts_dir: Path) -> SceneSet:
    """Scenes with their training targets (from the split) and distances (from the experts)."""
    from pipeline.scenes.contract import read_scene
    from pipeline.scenes.experts import read_table

    out = []
    for name in names:
        scene = read_scene(scenes_dir / f"{name}.h5", load_observation=False, check_distances=False)
        split = json.loads((splits_dir / f"{name}.json").read_text())
        table = read_table(experts_dir / f"{name}.h5")
        row = {int(g): i for i, g in enumerate(table.targets)}
        train = np.asarray(split["train_targets"], np.int64)
        missing = [int(g) for g in train if int(g) not in row]
        if missing:
            raise ConfigError(f"{experts_dir / (name + '.h5')}: lacks training targets {missing[:5]}; rerun experts")
        out.append(NavScene.from_scene(scene, train, table.distance[[row[int(g)] for g in train]]))
    return SceneSet(out)
