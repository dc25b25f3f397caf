"""Tiny scenes without rendering, for tests and the smoke profile.

A rectangular room of ``width x height`` cells of 0.5 m with some cells blocked, four headings per
free cell. Headings follow AI2-THOR: rotation 0 faces +y, 90 faces +x (a right turn adds 90
degrees). Each state gets a small synthetic "view": a colour pattern computed from what lies
ahead of the agent (the cells in front, the walls), so that any encoder can be applied and
different states look different. These views are synthetic; dumps record ``source = grid``.
"""

from __future__ import annotations

import numpy as np

from pipeline.scenes.contract import Scene
from pipeline.scenes.graph import all_pairs_distances, is_connected

CELL = 0.5
HEADING_VECTORS = {0: (0, 1), 90: (1, 0), 180: (0, -1), 270: (-1, 0)}


def grid_layout(width: int, height: int, obstacle_fraction: float, rng: np.random.Generator) -> np.ndarray:
    """A ``(height, width)`` bool array of free cells, blocked at random but kept connected."""
    if width < 1 or height < 1:
        raise ValueError(f"grid size must be at least 1 x 1 cells; got {width} x {height}")
    if not 0.0 <= obstacle_fraction < 1.0:
        raise ValueError(f"obstacle_fraction must lie in [0, 1); got {obstacle_fraction}")
    free = np.ones((height, width), dtype=bool)
    cells = rng.permutation(width * height)
    target_blocked = int(round(obstacle_fraction * width * height))
    blocked = 0
    for c in cells:
        if blocked >= target_blocked:
            break
        r, col = divmod(int(c), width)
        free[r, col] = False
        if free.sum() and _connected(free):
            blocked += 1
        else:
            free[r, col] = True
    return free


def _connected(free: np.ndarray) -> bool:
    def neighbours(cell):
        r, c = cell
        return [(r + dr, c + dc) for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1))]

    return is_connected(map(tuple, np.argwhere(free)), neighbours)


def grid_graph(free: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """States of ``free`` cells x 4 headings, vectorised: (cells (N, 2) row/col, location, rotation, graph).

    State ``4 * i + k`` is free cell ``i`` (row-major order) facing heading ``90 * k``. Row ``r``
    lies at y = r * 0.5 m, column ``c`` at x = c * 0.5 m.
    """
    height, width = free.shape
    cell_id = np.full(free.shape, -1, dtype=np.int64)
    rc = np.argwhere(free)
    cell_id[rc[:, 0], rc[:, 1]] = np.arange(len(rc))
    n = 4 * len(rc)
    k = np.tile(np.arange(4), len(rc))
    r = np.repeat(rc[:, 0], 4)
    c = np.repeat(rc[:, 1], 4)
    dx = np.array([0, 1, 0, -1])[k]
    dy = np.array([1, 0, -1, 0])[k]

    def neighbour(sign: int) -> np.ndarray:
        rr, cc = r + sign * dy, c + sign * dx
        inside = (rr >= 0) & (rr < height) & (cc >= 0) & (cc < width)
        cid = np.where(inside, cell_id[np.clip(rr, 0, height - 1), np.clip(cc, 0, width - 1)], -1)
        return np.where(cid >= 0, 4 * cid + k, -1)

    idx = np.arange(n)
    graph = np.stack([neighbour(+1), idx - k + (k + 1) % 4, idx - k + (k - 1) % 4, neighbour(-1)], axis=1)
    location = np.stack([c * CELL, r * CELL], axis=1).astype(np.float32)
    rotation = (90 * k).astype(np.int64)
    return np.stack([r, c], axis=1), location, rotation, graph.astype(np.int64)


def enumerate_grid(free: np.ndarray, *, image_size: int = 16, seed: int = 0) -> tuple[np.ndarray, ...]:
    """Enumerate ``free`` cells x 4 headings into (observation, location, rotation, graph)."""
    cells, location, rotation, graph = grid_graph(free)
    n = len(graph)
    rng = np.random.default_rng(seed)
    wall_colour = rng.integers(0, 256, size=(free.shape[0] + 2, free.shape[1] + 2, 4, 3))
    observation = np.zeros((n, image_size, image_size, 3), dtype=np.uint8)
    for s in range(n):
        r, c = (int(v) for v in cells[s])
        h = int(rotation[s])
        dx, dy = HEADING_VECTORS[h]
        # The view: how far the agent sees ahead, and the colour of what stops the view.
        depth, t = 0, s
        while graph[t, 0] >= 0:
            t = graph[t, 0]
            depth += 1
        rr, cc = r + depth * dy, c + depth * dx
        img = np.empty((image_size, image_size, 3), dtype=np.uint8)
        horizon = max(1, image_size // (2 + depth))
        img[:] = wall_colour[rr + dy + 1, cc + dx + 1, h // 90]
        img[: image_size // 2 - horizon // 2] = (200, 200, 230)  # ceiling
        img[image_size // 2 + horizon // 2 :] = (90 + 10 * (r % 4), 70, 50 + 10 * (c % 4))  # floor
        observation[s] = img
    return observation, location, rotation, graph


def make_grid_scene(
    width: int,
    height: int,
    *,
    obstacle_fraction: float = 0.0,
    seed: int = 0,
    image_size: int = 16,
    name: str = "grid",
    features: np.ndarray | None = None,
) -> Scene:
    """A complete grid scene. Without ``features`` the feature of a state is its flattened view
    (K = 1), which is enough for tests; the scenes stage applies a real encoder instead."""
    rng = np.random.default_rng(seed)
    free = grid_layout(width, height, obstacle_fraction, rng)
    observation, location, rotation, graph = enumerate_grid(free, image_size=image_size, seed=seed)
    if features is None:
        features = observation.reshape(len(graph), 1, -1).astype(np.float32) / 255.0
    return Scene(
        observation=observation,
        resnet_feature=features,
        location=location,
        rotation=rotation,
        graph=graph,
        distance=all_pairs_distances(graph),
        attrs={"source": "grid", "seed": int(seed), "width": int(width), "height": int(height),
               "obstacle_fraction": float(obstacle_fraction)},
        name=name,
    )
