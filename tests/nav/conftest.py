"""Tiny in-memory scenes for the navigation tests: a 5-state corridor and a small grid."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pipeline.scenes.contract import Scene
from pipeline.scenes.graph import all_pairs_distances

torch.set_num_threads(1)

# heading index h (0, 90, 180, 270 degrees) -> (dx, dy)
_DIRS = ((0, 1), (1, 0), (0, -1), (-1, 0))


def make_scene(graph: np.ndarray, location: np.ndarray, rotation: np.ndarray, dim: int, seed: int,
               name: str) -> Scene:
    rng = np.random.default_rng(seed)
    n = graph.shape[0]
    return Scene(
        observation=np.zeros((n, 1, 1, 3), np.uint8),
        resnet_feature=rng.standard_normal((n, 1, dim)).astype(np.float32),
        location=location.astype(np.float32),
        rotation=rotation.astype(np.int64),
        graph=graph.astype(np.int64),
        distance=all_pairs_distances(graph),
        attrs={"source": "test", "seed": seed, "encoder": "random"},
        name=name,
    )


def corridor_scene(n: int = 5, dim: int = 16, seed: int = 0, name: str = "corridor") -> Scene:
    """States 0..n-1 in a line, all facing the same way: forward +1, backward -1, turns blocked."""
    g = np.full((n, 4), -1, np.int64)
    for i in range(n):
        if i + 1 < n:
            g[i, 0] = i + 1
        if i > 0:
            g[i, 3] = i - 1
    loc = np.stack([np.zeros(n), np.arange(n) * 0.5], 1)
    return make_scene(g, loc, np.zeros(n), dim, seed, name)


def grid_scene(w: int = 3, h: int = 3, dim: int = 16, seed: int = 0, name: str = "grid") -> Scene:
    """A w x h room of cells x 4 headings: forward/backward move one cell if inside, turns rotate."""
    idx = lambda x, y, r: ((y * w) + x) * 4 + r  # noqa: E731
    n = w * h * 4
    g = np.full((n, 4), -1, np.int64)
    loc, rot = np.zeros((n, 2)), np.zeros(n)
    for y in range(h):
        for x in range(w):
            for r in range(4):
                s = idx(x, y, r)
                loc[s], rot[s] = (x * 0.5, y * 0.5), r * 90
                dx, dy = _DIRS[r]
                for a, sign in ((0, 1), (3, -1)):
                    nx, ny = x + sign * dx, y + sign * dy
                    if 0 <= nx < w and 0 <= ny < h:
                        g[s, a] = idx(nx, ny, r)
                g[s, 1] = idx(x, y, (r + 1) % 4)
                g[s, 2] = idx(x, y, (r - 1) % 4)
    return make_scene(g, loc, rot, dim, seed, name)


@pytest.fixture
def corridor() -> Scene:
    return corridor_scene()


@pytest.fixture
def grid() -> Scene:
    return grid_scene()
