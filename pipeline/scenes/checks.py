"""The scene part of the configuration check: ``validate(params)`` refuses, in one line naming the
key, a scene source, scene name or encoder that the ``scenes`` stage would refuse only once it
runs (after DVC deleted its outputs)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pipeline.common.params import ConfigError, check_choice


def validate(params: dict[str, Any]) -> None:
    from pipeline.scenes.encoders import ENCODERS
    from pipeline.scenes.sources.registry import SOURCES

    scenes = params.get("scenes") or {}
    source = scenes.get("source")
    check_choice(source, tuple(sorted(SOURCES)), "scenes.source")
    names = list(scenes.get("names") or [])
    if len(set(names)) != len(names):
        twice = next(n for n in names if names.count(n) > 1)
        raise ConfigError(f"scenes.names: '{twice}' is listed twice")
    if source == "miniworld":
        from pipeline.scenes.sources.miniworld import SCENE_SPECS

        check_choice(names, tuple(sorted(SCENE_SPECS)), "scenes.names")
        from pipeline.scenes.sources.registry import miniworld_panel_style

        miniworld_panel_style(scenes.get("miniworld") or {})
    elif source == "grid":
        check_choice(names, tuple(sorted((scenes.get("grid") or {}).get("specs") or {})), "scenes.names")
    elif source == "thor":
        folder = Path((scenes.get("thor") or {}).get("dir", "data/thor"))
        absent = [n for n in names if not (folder / f"{n}.h5").is_file()]
        if absent:
            raise ConfigError(f"scenes.names: '{absent[0]}' has no dump {folder / absent[0]}.h5 (scenes.source = thor "
                              "reads the AI2-THOR dumps from scenes.thor.dir; see the README)")
    encoder = params.get("encoder") or {}
    check_choice(encoder.get("name"), tuple(sorted(ENCODERS)), "encoder.name")
    weights = (encoder.get("options") or {}).get("weights")
    if weights and not Path(weights).is_file():
        raise ConfigError(f"encoder.options.weights: {weights} not found; the {encoder.get('name')} "
                          "encoder loads its weights from there (nothing is downloaded)")
