"""Scene sources, chosen in config (``scenes.source``): thor, miniworld, grid.

Each source turns a scene name and its config section into a complete, validated
:class:`~pipeline.scenes.contract.Scene`. Rendered sources (miniworld, grid) are passed through
the configured encoder; ``thor`` dumps keep their own ResNet-50 features.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from pipeline.common.params import ConfigError
from pipeline.common.seeding import derive_seed
from pipeline.scenes.contract import Scene, read_scene
from pipeline.scenes.graph import all_pairs_distances


def _encode(observation: np.ndarray, encoder_cfg: Mapping[str, Any], progress: bool) -> tuple[np.ndarray, dict]:
    from pipeline.scenes.encoders import get_encoder

    encoder = get_encoder(encoder_cfg["name"], **dict(encoder_cfg.get("options") or {}))
    feats = encoder.encode(observation, batch_size=int(encoder_cfg.get("batch_size", 64)), progress=progress)
    return feats, dict(encoder.attrs)


def _finish(name, observation, location, rotation, graph, attrs, encoder_cfg, progress) -> Scene:
    feats, enc_attrs = _encode(observation, encoder_cfg, progress)
    merged = {**attrs, **enc_attrs}
    return Scene(
        observation=observation,
        resnet_feature=feats,
        location=location,
        rotation=rotation,
        graph=graph,
        distance=all_pairs_distances(graph),
        attrs=merged,
        name=name,
    )


def build_thor(name: str, cfg: Mapping[str, Any], encoder_cfg: Mapping[str, Any], progress: bool) -> Scene:
    path = Path(cfg["thor"]["dir"]) / f"{name}.h5"
    if not path.exists():
        raise ConfigError(
            f"scenes.source = thor: {path} not found. Put the AI2-THOR dump of '{name}' there "
            "(see README, 'Using real AI2-THOR dumps'), or choose scenes=miniworld"
        )
    scene = read_scene(path, name=name)
    attrs = dict(scene.attrs)
    attrs.setdefault("source", "thor")
    attrs.setdefault("encoder", "as_dumped")
    return Scene(scene.observation, scene.resnet_feature, scene.location, scene.rotation, scene.graph,
                 scene.distance, attrs, name)


def build_grid(name: str, cfg: Mapping[str, Any], encoder_cfg: Mapping[str, Any], progress: bool) -> Scene:
    from pipeline.scenes.sources.grid import enumerate_grid, grid_layout

    grid = cfg["grid"]
    specs = grid["specs"]
    if name not in specs:
        raise ConfigError(f"scenes.grid.specs has no scene '{name}'; valid: {', '.join(sorted(specs))}")
    spec = specs[name]
    seed = derive_seed(int(grid["seed"]), name) % 2**32
    free = grid_layout(int(spec["width"]), int(spec["height"]), float(spec.get("obstacle_fraction", 0.0)),
                       np.random.default_rng(seed))
    obs, loc, rot, graph = enumerate_grid(free, image_size=int(grid.get("image_size", 16)), seed=seed)
    attrs = {"source": "grid", "seed": seed, "width": int(spec["width"]), "height": int(spec["height"])}
    return _finish(name, obs, loc, rot, graph, attrs, encoder_cfg, progress)


def miniworld_panel_style(m: Mapping[str, Any]) -> str:
    """``scenes.miniworld.wall_panels`` as a panel style, or a ConfigError naming the key."""
    from pipeline.scenes.sources import miniworld as mw

    try:
        return mw.panel_style(m.get("wall_panels", False))
    except ValueError as err:
        raise ConfigError(f"scenes.miniworld.wall_panels: {err}") from None


def build_miniworld(name: str, cfg: Mapping[str, Any], encoder_cfg: Mapping[str, Any], progress: bool) -> Scene:
    from pipeline.scenes.sources import miniworld as mw

    if name not in mw.SCENE_SPECS:
        raise ConfigError(f"scenes.source = miniworld has no scene '{name}'; valid: {', '.join(sorted(mw.SCENE_SPECS))}")
    m = cfg["miniworld"]
    rendered = mw.enumerate_scene(
        mw.SCENE_SPECS[name],
        name=name,
        seed=derive_seed(int(m["seed"]), name),
        image_size=tuple(int(v) for v in m["image_size"]),
        fov_deg=float(m["fov_deg"]),
        cam_height=float(m["cam_height"]),
        wall_panels=miniworld_panel_style(m),
        progress=progress,
    )
    attrs = {**dict(rendered.attrs), "source": "miniworld"}
    return _finish(name, rendered.observation, rendered.location, rendered.rotation, rendered.graph, attrs,
                   encoder_cfg, progress)


SOURCES: dict[str, Callable[..., Scene]] = {"thor": build_thor, "miniworld": build_miniworld, "grid": build_grid}


def build_scene(name: str, scenes_cfg: Mapping[str, Any], encoder_cfg: Mapping[str, Any], *, progress: bool = False) -> Scene:
    """Build scene ``name`` from the ``scenes`` config section (``source`` picks the builder)."""
    source = scenes_cfg.get("source")
    if source not in SOURCES:
        raise ConfigError(f"unknown scenes.source '{source}'; valid: {', '.join(sorted(SOURCES))}")
    return SOURCES[source](name, scenes_cfg, encoder_cfg, progress)
