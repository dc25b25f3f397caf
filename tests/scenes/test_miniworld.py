"""MiniWorld scenes: enumeration of a tiny room into the contract, graph laws, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from pipeline.scenes.contract import Scene, validate_scene
from pipeline.scenes.graph import all_pairs_distances
from pipeline.scenes.lookalikes import pixel_twins
from pipeline.scenes.sources import miniworld as ms

torch.set_num_threads(1)

SIZE = (48, 48)


@pytest.fixture(scope="module")
def tiny():
    return ms.enumerate_scene(ms.TINY_SPEC, seed=3, image_size=SIZE, fov_deg=90.0, cam_height=1.5, name="tiny")


def test_state_count_is_free_cells_times_four(tiny):
    cells = tiny.layout.free_cells
    # 4 x 3 room, one 1-cell crate -> 11 free cells
    assert len(cells) == 11
    assert tiny.num_states == 44 == ms.TINY_SPEC.expected_states
    assert tiny.observation.shape == (44, *SIZE, 3) and tiny.observation.dtype == np.uint8
    assert tiny.location.dtype == np.float32 and tiny.rotation.dtype == np.int64
    # every location is a cell centre on the 0.5 m grid; every cell has all 4 headings
    assert np.allclose((tiny.location - 0.25) / 0.5, np.round((tiny.location - 0.25) / 0.5))
    for k in range(11):
        assert sorted(tiny.rotation[4 * k : 4 * k + 4].tolist()) == [0, 90, 180, 270]
        assert (tiny.location[4 * k : 4 * k + 4] == tiny.location[4 * k]).all()


def test_crate_cell_is_not_free(tiny):
    (obj,) = tiny.layout.objects
    x0, y0, w, d = obj.cells
    crate = {(x0 + i, y0 + j) for i in range(w) for j in range(d)}
    free = {tuple(c) for c in tiny.layout.free_cells.tolist()}
    assert not (crate & free)
    assert len(free | crate) == 12


def test_views_are_distinct(tiny):
    flat = tiny.observation.reshape(tiny.num_states, -1).astype(np.int16)
    diff = np.abs(flat[:, None, :] - flat[None, :, :]).sum(-1)
    off = ~np.eye(tiny.num_states, dtype=bool)
    assert (diff[off] > 0).all()


def test_graph_laws(tiny):
    g, loc, rot = tiny.graph, tiny.location, tiny.rotation
    n = len(g)
    ids = np.arange(n)
    # turns always succeed; four rights and four lefts are the identity; right then left too
    assert (g[:, 1] >= 0).all() and (g[:, 2] >= 0).all()
    r4 = ids.copy()
    for _ in range(4):
        r4 = g[r4, 1]
    assert (r4 == ids).all()
    assert (g[g[:, 1], 2] == ids).all() and (g[g[:, 2], 1] == ids).all()
    # right turns clockwise: heading - 90; left: heading + 90
    assert ((rot[g[:, 1]] - rot) % 360 == 270).all()
    assert ((rot[g[:, 2]] - rot) % 360 == 90).all()
    for s in range(n):
        h = math.radians(rot[s])
        step = np.array([math.cos(h), math.sin(h)]) * 0.5
        f, b = g[s, 0], g[s, 3]
        if f >= 0:
            assert rot[f] == rot[s]
            assert np.allclose(loc[f] - loc[s], step, atol=1e-6)
            assert g[f, 3] == s  # forward then backward returns
        if b >= 0:
            assert np.allclose(loc[b] - loc[s], -step, atol=1e-6)
            assert g[b, 0] == s
    # walls block: a state at the west wall facing west cannot move forward
    west = np.flatnonzero((np.isclose(loc[:, 0], 0.25)) & (rot == 180))
    assert len(west) and (g[west, 0] == -1).all()


def test_fits_the_contract(tiny):
    from pipeline.scenes.encoders import get_encoder

    enc = get_encoder("random_cnn", dim=8)
    scene = Scene(tiny.observation, enc.encode(tiny.observation), tiny.location, tiny.rotation, tiny.graph,
                  all_pairs_distances(tiny.graph), {**tiny.attrs, **enc.attrs}, "tiny")
    validate_scene(scene)
    assert (scene.distance >= 0).all()  # one connected component
    assert tiny.attrs["source"] == "miniworld" and tiny.attrs["seed"] == 3
    assert "not the THOR scene" in tiny.attrs["note"]
    for v in tiny.attrs.values():
        assert isinstance(v, (str, int, float))


def test_deterministic_per_seed(tiny):
    again = ms.enumerate_scene(ms.TINY_SPEC, seed=3, image_size=SIZE, fov_deg=90.0, cam_height=1.5, name="tiny")
    assert np.array_equal(again.observation, tiny.observation)
    assert np.array_equal(again.graph, tiny.graph)
    assert again.attrs["layout_json"] == tiny.attrs["layout_json"]


def test_wall_panels_remove_a_default_scenes_pixel_twins_and_keep_its_states():
    spec, seed = ms.SCENE_SPECS["bathroom_02"], 7
    plain = ms.enumerate_scene(spec, seed=seed, image_size=SIZE, name="bathroom_02")
    panelled = ms.enumerate_scene(spec, seed=seed, image_size=SIZE, wall_panels=True, name="bathroom_02")
    # facing a wall whose texture repeats every metre: identical pictures a period apart
    assert pixel_twins(plain.observation).sum() >= 10
    assert not pixel_twins(panelled.observation).any()
    # the same rooms, furniture, states and moves: only the views change
    assert plain.attrs["layout_json"] == panelled.attrs["layout_json"]
    assert np.array_equal(plain.graph, panelled.graph) and np.array_equal(plain.rotation, panelled.rotation)
    assert "wall_panels" not in plain.attrs
    assert panelled.attrs["wall_panels"] == len(panelled.layout.wall_segments)
    again = ms.enumerate_scene(spec, seed=seed, image_size=SIZE, wall_panels=True, name="bathroom_02")
    assert np.array_equal(again.observation, panelled.observation)
    # glyphs: other pictures on the same walls, no twin either, the style recorded
    glyphs = ms.enumerate_scene(spec, seed=seed, image_size=SIZE, wall_panels="glyphs", name="bathroom_02")
    assert not pixel_twins(glyphs.observation).any()
    assert glyphs.attrs["layout_json"] == plain.attrs["layout_json"] and np.array_equal(glyphs.graph, plain.graph)
    assert glyphs.attrs["wall_panel_style"] == "glyphs" and "wall_panel_style" not in panelled.attrs
    changed = np.abs(glyphs.observation.astype(int) - panelled.observation.astype(int)).reshape(len(glyphs.graph), -1)
    assert (changed.max(axis=1) > 0).mean() > 0.9  # nearly every view shows some wall


def test_panel_style_reads_booleans_and_refuses_other_values():
    assert [ms.panel_style(v) for v in (True, False, None, "glyphs", "stripes", "none")] == [
        "stripes", "none", "none", "glyphs", "stripes", "none"]
    with pytest.raises(ValueError, match="found 'plaid'; valid: none, stripes, glyphs"):
        ms.panel_style("plaid")
    with pytest.raises(ValueError, match="found 1"):
        ms.panel_style(1)


def test_glyph_panels_vary_in_kind_from_tile_to_tile():
    lay = ms.build_layout(ms.SCENE_SPECS["living_room_03"], np.random.default_rng(0))
    panels = ms.panel_textures(lay.wall_segments, np.random.default_rng(0), "glyphs")
    h = round((ms.PANEL_TOP - ms.PANEL_BOTTOM) * ms.PANEL_PX_PER_M)
    for img, seg in zip(panels, lay.wall_segments):
        assert img.dtype == np.uint8 and img.shape == (h, round(float(np.linalg.norm(seg[1] - seg[0]))
                                                                * ms.PANEL_PX_PER_M), 3)
    # a tile is not one colour per column (as a stripe is): its rows differ
    width, step = ms.PANEL_PX_PER_M // 2, ms.PANEL_PX_PER_M // 8
    windows = [img[:, x:x + width] for img in panels for x in range(0, img.shape[1] - width + 1, step)]
    assert len(windows) > 200
    assert len({w.tobytes() for w in windows}) == len(windows)
    rows_differ = np.array([np.any(w[10:-10] != w[10:11], axis=(1, 2)).mean() for w in windows])
    assert rows_differ.min() > 0.1 and np.median(rows_differ) > 0.5  # every window has a shape or a pattern
    stripes = ms.panel_textures(lay.wall_segments, np.random.default_rng(0), "stripes")
    assert all(not np.any(s[3:-3] != s[3:4]) for s in stripes)  # stripes: every row alike
    with pytest.raises(ValueError, match="valid: stripes, glyphs"):
        ms.panel_textures(lay.wall_segments, np.random.default_rng(0), "none")


def test_panel_textures_never_repeat_a_view_wide_window():
    lay = ms.build_layout(ms.SCENE_SPECS["living_room_03"], np.random.default_rng(0))
    panels = ms.panel_textures(lay.wall_segments, np.random.default_rng(0))
    assert len(panels) == len(lay.wall_segments)
    for img, seg in zip(panels, lay.wall_segments):
        length = float(np.linalg.norm(seg[1] - seg[0]))
        assert img.dtype == np.uint8 and img.shape == (round((ms.PANEL_TOP - ms.PANEL_BOTTOM) * ms.PANEL_PX_PER_M),
                                                       round(length * ms.PANEL_PX_PER_M), 3)
    # every 0.5 m window (what a 90-degree view spans from 0.25 m), at 1/8 m steps, along every wall
    width, step = ms.PANEL_PX_PER_M // 2, ms.PANEL_PX_PER_M // 8
    windows = [img[img.shape[0] // 2, x:x + width].tobytes()
               for img in panels for x in range(0, img.shape[1] - width + 1, step)]
    assert len(windows) > 200 and len(set(windows)) == len(windows)
    assert not np.array_equal(panels[0], ms.panel_textures(lay.wall_segments, np.random.default_rng(1))[0])


def test_layout_depends_on_seed_and_default_sizes():
    a = ms.build_layout(ms.SCENE_SPECS["bedroom_04"], np.random.default_rng(0))
    b = ms.build_layout(ms.SCENE_SPECS["bedroom_04"], np.random.default_rng(1))
    assert [o.cells for o in a.objects] != [o.cells for o in b.objects]
    sizes = {}
    for name, spec in ms.SCENE_SPECS.items():
        lay = ms.build_layout(spec, np.random.default_rng(0))
        sizes[name] = 4 * len(ms.free_cells_geometric(lay))
        assert sizes[name] == spec.expected_states
    assert sizes["bathroom_02"] == 180 and sizes["bedroom_04"] == 408 and sizes["living_room_08"] == 468
    assert all(150 <= v <= 700 for v in sizes.values())


def test_layout_json_round_trip(tiny):
    lay = ms.Layout.from_json(tiny.attrs["layout_json"])
    assert np.array_equal(lay.free_cells, tiny.layout.free_cells)
    assert np.allclose(lay.wall_segments, tiny.layout.wall_segments, atol=1e-4)


def test_right_is_right_in_the_image():
    """An object on the agent's right (heading - 90 side) shows in the image's right half."""
    r = ms.enumerate_scene(ms.TINY_SPEC, seed=3, image_size=(64, 64), fov_deg=90.0, cam_height=1.0)
    (obj,) = r.layout.objects
    x0, y0, w, d = obj.cells
    centre = np.array([(x0 + w / 2) * 0.5, (y0 + d / 2) * 0.5])
    checked = 0
    for s in range(r.num_states):
        v = centre - r.location[s]
        dist = np.linalg.norm(v)
        rel = (math.degrees(math.atan2(v[1], v[0])) - r.rotation[s] + 180) % 360 - 180  # + = left
        if dist < 0.6 or not (15 <= abs(rel) <= 35):
            continue
        img = r.observation[s].astype(int)
        red = (img[..., 0] > 120) & (img[..., 1] < 90) & (img[..., 2] < 90)
        assert red.sum() > 10, f"state {s}: crate not visible"
        col = np.nonzero(red)[1].mean()
        assert (col > 32) == (rel < 0), f"state {s}: crate at bearing {rel:.0f} deg seen at column {col:.0f}"
        checked += 1
    assert checked >= 1


def test_get_spec_unknown_name():
    with pytest.raises(ValueError, match="bathroom_02"):
        ms.get_spec("kitchen_99")


def test_every_spec_texture_exists():
    import importlib.util
    import os

    root = os.path.join(os.path.dirname(importlib.util.find_spec("miniworld").origin), "textures")
    for spec in [*ms.SCENE_SPECS.values(), ms.TINY_SPEC]:
        for room in spec.rooms:
            for tex in (room.wall_tex, room.floor_tex, room.ceil_tex):
                assert os.path.exists(os.path.join(root, f"{tex}_1.png")), tex
