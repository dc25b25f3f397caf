"""Tiny scenes without rendering, for tests and the smoke profile.

A rectangular room of ``width x height`` cells of 0.5 m with some cells blocked, four headings per
free cell. Headings follow AI2-THOR: rotation 0 faces +y, 90 faces +x (a right turn adds 90
degrees). Each state gets a small synthetic "view": a colour pattern computed from what lies
ahead of the agent (the cells in front, the walls), so that any encoder can be applied and
different states look different. These views are synthetic; dumps record ``source = grid``.
"""

from __future__ import annotations

import numpy as np

from pipeline.graph import all_pairs_distances
from pipeline.scenes.contract import Scene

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
    start = tuple(np.argwhere(free)[0])
    seen = np.zeros_like(free)
    stack = [start]
    seen[start] = True
    while stack:
        r, c = stack.pop()
        for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            rr, cc = r + dr, c + dc
            if 0 <= rr < free.shape[0] and 0 <= cc < free.shape[1] and free[rr, cc] and not seen[rr, cc]:
                seen[rr, cc] = True
                stack.append((rr, cc))
    return bool(seen.sum() == free.sum())


def enumerate_grid(free: np.ndarray, *, image_size: int = 16, seed: int = 0) -> tuple[np.ndarray, ...]:
    """Enumerate ``free`` cells x 4 headings into (observation, location, rotation, graph).

    Row ``r`` of ``free`` lies at y = r * 0.5 m, column ``c`` at x = c * 0.5 m.
    """
    cells = [tuple(rc) for rc in np.argwhere(free)]
    index = {}
    states = []
    for r, c in cells:
        for h in (0, 90, 180, 270):
            index[(r, c, h)] = len(states)
            states.append((r, c, h))
    n = len(states)
    graph = np.full((n, 4), -1, dtype=np.int64)
    location = np.zeros((n, 2), dtype=np.float32)
    rotation = np.zeros(n, dtype=np.int64)
    rng = np.random.default_rng(seed)
    wall_colour = rng.integers(0, 256, size=(free.shape[0] + 2, free.shape[1] + 2, 4, 3))
    observation = np.zeros((n, image_size, image_size, 3), dtype=np.uint8)
    for s, (r, c, h) in enumerate(states):
        dx, dy = HEADING_VECTORS[h]
        location[s] = (c * CELL, r * CELL)
        rotation[s] = h
        fwd, back = (r + dy, c + dx), (r - dy, c - dx)
        if (*fwd, h) in index:
            graph[s, 0] = index[(*fwd, h)]
        graph[s, 1] = index[(r, c, (h + 90) % 360)]
        graph[s, 2] = index[(r, c, (h - 90) % 360)]
        if (*back, h) in index:
            graph[s, 3] = index[(*back, h)]
        # The view: how far the agent sees ahead and the colour of what stops the view.
        depth = 0
        rr, cc = r, c
        while (rr + dy, cc + dx, h) in index:
            rr, cc = rr + dy, cc + dx
            depth += 1
        colour = wall_colour[rr + dy + 1, cc + dx + 1, h // 90]
        img = np.zeros((image_size, image_size, 3), dtype=np.float64)
        horizon = max(1, image_size // (2 + depth))
        img[:] = colour
        img[: image_size // 2 - horizon // 2] = (200, 200, 230)  # ceiling
        img[image_size // 2 + horizon // 2 :] = (90 + 10 * (r % 4), 70, 50 + 10 * (c % 4))  # floor
        observation[s] = np.clip(img, 0, 255).astype(np.uint8)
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
