"""The scene look report writes a map and a view strip, for MiniWorld and layout-less dumps."""

from __future__ import annotations

import numpy as np
import torch

from pipeline.scenes.contract import Scene, read_scene, write_scene
from pipeline.scenes.graph import all_pairs_distances
from pipeline.scenes.look import pick_views, render_scene_look
from pipeline.scenes.sources import miniworld as ms

torch.set_num_threads(1)

PNG = b"\x89PNG\r\n\x1a\n"


def _corridor_scene() -> Scene:
    """A THOR-like dump without layout: 3 cells in a row (x = 0, 0.5, 1.0), 4 headings each."""
    n_cells = 3
    loc = np.repeat(np.array([[0.5 * i, 0.0] for i in range(n_cells)], np.float32), 4, axis=0)
    rot = np.tile(np.array([0, 90, 180, 270]), n_cells)
    g = np.full((4 * n_cells, 4), -1, np.int64)
    for c in range(n_cells):
        for h in range(4):
            s = 4 * c + h
            g[s, 1], g[s, 2] = 4 * c + (h - 1) % 4, 4 * c + (h + 1) % 4
            if h == 0 and c + 1 < n_cells:
                g[s, 0], g[4 * (c + 1), 3] = 4 * (c + 1), s
            if h == 2 and c > 0:
                g[s, 0], g[4 * (c - 1) + 2, 3] = 4 * (c - 1) + 2, s
    rng = np.random.default_rng(0)
    obs = rng.integers(0, 256, size=(4 * n_cells, 12, 16, 3), dtype=np.uint8)
    return Scene(obs, rng.normal(size=(4 * n_cells, 1, 4)).astype(np.float32), loc, rot, g,
                 all_pairs_distances(g), {"source": "test"}, "corridor")


def _is_png(path) -> bool:
    return path.exists() and path.read_bytes()[:8] == PNG


def test_look_from_a_layoutless_dump(tmp_path):
    scene = _corridor_scene()
    write_scene(tmp_path / "corridor.h5", scene)
    back = read_scene(tmp_path / "corridor.h5")
    paths = render_scene_look(back, None, tmp_path / "look", num_views=4)
    assert _is_png(paths["map"]) and _is_png(paths["views"]) and _is_png(paths["lookalikes"])
    assert paths["map"].name == "corridor_map.png"
    assert not [p for p in (tmp_path / "look").iterdir() if p.name.endswith(".tmp")]


def test_look_from_a_miniworld_dump_uses_the_stored_layout(tmp_path):
    r = ms.enumerate_scene(ms.TINY_SPEC, seed=0, image_size=(32, 32), name="tiny")
    from pipeline.scenes.encoders import get_encoder

    enc = get_encoder("random_cnn", dim=4)
    scene = Scene(r.observation, enc.encode(r.observation), r.location, r.rotation, r.graph,
                  all_pairs_distances(r.graph), {**r.attrs, **enc.attrs}, "tiny")
    write_scene(tmp_path / "tiny.h5", scene)
    back = read_scene(tmp_path / "tiny.h5")
    paths = render_scene_look(back, None, tmp_path / "look")
    assert _is_png(paths["map"]) and _is_png(paths["views"])
    views = pick_views(back, 8)
    assert len(set(views.tolist())) == 8
    assert len({tuple(back.location[s]) for s in views}) >= 6  # spread over cells


def test_map_arrows_point_where_forward_moves_go_in_either_heading_convention():
    from pipeline.scenes.look import heading_vectors
    from pipeline.scenes.sources.grid import grid_graph

    free = np.ones((3, 4), dtype=bool)
    free[1, 2] = False
    _, grid_loc, grid_rot, grid_g = grid_graph(free)  # AI2-THOR's headings: 0 faces +y, 90 faces +x
    tiny = ms.enumerate_scene(ms.TINY_SPEC, seed=3, image_size=(16, 16))  # counter-clockwise from +x
    for loc, rot, graph in ((grid_loc, grid_rot, grid_g), (tiny.location, tiny.rotation, tiny.graph)):
        face = heading_vectors(loc, rot, graph)
        ahead = np.flatnonzero(graph[:, 0] >= 0)
        step = loc[graph[ahead, 0]] - loc[ahead]
        step = step / np.linalg.norm(step, axis=1, keepdims=True)
        assert ahead.size > 10 and np.allclose(np.einsum("ij,ij->i", face[ahead], step), 1.0, atol=1e-6)
    # the two conventions differ: the grid's state facing 90 degrees looks along +x
    assert np.allclose(heading_vectors(grid_loc, grid_rot, grid_g)[1], [1.0, 0.0], atol=1e-9)
    assert np.allclose(heading_vectors(tiny.location, tiny.rotation, tiny.graph)[1], [0.0, 1.0], atol=1e-9)


def test_the_most_alike_pairs_are_found_with_their_distance(tmp_path):
    """Two states given one direction of features (state 0 and state 4: a twin, 1 forward move
    apart) come first, at cosine 1, with their distance; the sheet is written."""
    import dataclasses

    import pytest

    from pipeline.scenes.graph import distances_to
    from pipeline.scenes.look import most_alike_pairs, render_lookalike_pairs

    scene = _corridor_scene()
    f = scene.resnet_feature.copy()
    f[4] = 2.0 * f[0]
    scene = dataclasses.replace(scene, resnet_feature=f)
    d = distances_to(scene.graph, [0, 4])  # [0, s]: s -> 0; [1, s]: s -> 4
    (i, j, c, moves), *rest = most_alike_pairs(scene, 3)
    assert (i, j) == (0, 4) and c == pytest.approx(1.0)
    assert moves == min(int(d[1, 0]), int(d[0, 4])) == 1
    assert len(rest) == 2 and all(r[2] < c for r in rest)
    far = most_alike_pairs(scene, 50, min_moves=3)
    assert far and all(m >= 3 or m == -1 for *_, m in far) and (0, 4) not in [(a, b) for a, b, *_ in far]
    assert [p[2] for p in far] == sorted((p[2] for p in far), reverse=True)
    assert _is_png(render_lookalike_pairs(scene, tmp_path / "pairs.png"))
