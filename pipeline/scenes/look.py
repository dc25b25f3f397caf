"""The scene look report: a top-down map of a scene's states and a strip of its views.

Works from any :class:`~pipeline.scenes.contract.Scene`, including a THOR dump read from disk:
the map is derived from ``location`` and ``graph`` only (cells = distinct locations, drawn as
0.5 m squares shaded by how many headings they hold; an arrow per heading; a thick line
between two neighbouring cells that no forward move joins, i.e. a wall or obstacle edge). When
a MiniWorld layout is known -- passed in, or stored in ``scene.attrs['layout_json']`` by
:mod:`pipeline.scenes.sources.miniworld` -- room walls, doorways, furniture footprints and
pictures are drawn too. The strip shows ``num_views`` first-person views spread over the scene,
each labelled with its state id and (x, y, heading); the same ids are marked on the map. The
look-alike sheet shows the scene's most alike pairs of states (feature cosine), and the most alike
of those far apart, the two views side by side with their cosine and how many moves apart they
are: the pictures an image-goal policy is likeliest to take for one another.
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from pipeline.common.io import atomic_path  # noqa: E402
from pipeline.scenes.contract import Scene  # noqa: E402


def _cell_size(location: np.ndarray) -> float:
    vals = []
    for k in range(2):
        u = np.unique(np.round(location[:, k].astype(np.float64), 4))
        d = np.diff(u)
        d = d[d > 1e-6]
        if d.size:
            vals.append(float(d.min()))
    return min(vals) if vals else 0.5


def pick_views(scene: Scene, num_views: int = 8) -> np.ndarray:
    """State ids spread over the scene: evenly spaced over cells, headings cycling."""
    n = scene.num_states
    k = min(num_views, n)
    cells, inverse = np.unique(np.round(scene.location, 4), axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    chosen = []
    for i, c in enumerate(np.linspace(0, len(cells) - 1, k).round().astype(int)):
        states = np.flatnonzero(inverse == c)
        heads = np.round(scene.rotation[states]).astype(int) % 360
        want = (0, 90, 180, 270)[i % 4]
        pick = states[np.argmin(np.abs(((heads - want + 180) % 360) - 180))]
        chosen.append(int(pick))
    return np.array(chosen, dtype=np.int64)


def heading_vectors(location: np.ndarray, rotation: np.ndarray, graph: np.ndarray) -> np.ndarray:
    """(N, 2) unit vector each state faces on the map, in the heading convention that the scene's
    own forward moves follow: counter-clockwise from +x (MiniWorld) or clockwise from +y (AI2-THOR,
    and the grid source). The contract fixes only the degrees, so the graph decides; a scene
    without a forward move is drawn counter-clockwise from +x."""
    ang = np.radians(np.round(rotation).astype(int) % 360)
    conventions = (np.stack([np.cos(ang), np.sin(ang)], axis=1), np.stack([np.sin(ang), np.cos(ang)], axis=1))
    loc = np.asarray(location, dtype=np.float64)
    ahead = np.asarray(graph)[:, 0]
    moves = np.flatnonzero(ahead >= 0)
    step = loc[ahead[moves]] - loc[moves]
    agreement = [float((vectors[moves] * step).sum()) for vectors in conventions]
    return conventions[int(np.argmax(agreement))] if moves.size else conventions[0]


def _draw_layout(ax, layout) -> None:
    for x0, y0, x1, y1 in layout.rooms:
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=0.5, ec="0.6", ls=":"))
    for seg in layout.wall_segments:
        ax.plot(seg[:, 0], seg[:, 1], color="black", lw=2.5, solid_capstyle="butt", zorder=3)
    for door in layout.doors:
        (ax0, ay0), (ax1, ay1) = door.segment
        ax.plot([ax0, ax1], [ay0, ay1], color="tab:green", lw=2.5, zorder=3)
    c = layout.cell
    for o in layout.objects:
        x0, y0, w, d = o.cells
        ax.add_patch(Rectangle((x0 * c, y0 * c), w * c, d * c, fc=tuple(o.color), ec="black", lw=0.8, alpha=0.85,
                               zorder=2))
        ax.text((x0 + w / 2) * c, (y0 + d / 2) * c, o.name, ha="center", va="center", fontsize=6, zorder=4,
                bbox=dict(fc="white", ec="none", alpha=0.6, pad=0.5))
    for p in layout.pictures:
        ax.plot([p.x], [p.y], marker="s", color="tab:purple", ms=5, zorder=4)


def _load_layout(scene: Scene, layout):
    if layout is not None:
        return layout
    text = scene.attrs.get("layout_json") if hasattr(scene.attrs, "get") else None
    if text:
        from pipeline.scenes.sources.miniworld import Layout

        return Layout.from_json(text if isinstance(text, str) else text.decode())
    return None


def render_map(scene: Scene, layout=None, *, views: np.ndarray | None = None, ax=None):
    """Draw the top-down map of ``scene`` on ``ax`` (made if None); returns the axes."""
    layout = _load_layout(scene, layout)
    loc = scene.location.astype(np.float64)
    rot = np.round(scene.rotation).astype(int) % 360
    graph = scene.graph
    cs = _cell_size(loc)
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 7))
    cells, inverse, counts = np.unique(np.round(loc, 4), axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    cmap = plt.get_cmap("Blues")
    for (x, y), k in zip(cells, counts):
        ax.add_patch(Rectangle((x - cs / 2, y - cs / 2), cs, cs, fc=cmap(0.15 + 0.15 * min(k, 4)), ec="0.75", lw=0.4,
                               zorder=1))
    # Edges: a forward move joins two cells; neighbouring cells without one are separated.
    joined = set()
    for s in range(len(graph)):
        t = graph[s, 0]
        if t >= 0 and inverse[t] != inverse[s]:
            joined.add((min(inverse[s], inverse[t]), max(inverse[s], inverse[t])))
    index = {(round(x / cs), round(y / cs)): i for i, (x, y) in enumerate(cells)}
    for (ix, iy), i in index.items():
        for dx, dy in ((1, 0), (0, 1)):
            j = index.get((ix + dx, iy + dy))
            if j is not None and (min(i, j), max(i, j)) not in joined:
                x, y = cells[i]
                if dx:
                    ax.plot([x + cs / 2] * 2, [y - cs / 2, y + cs / 2], color="tab:red", lw=1.5, zorder=3)
                else:
                    ax.plot([x - cs / 2, x + cs / 2], [y + cs / 2] * 2, color="tab:red", lw=1.5, zorder=3)
    # One short arrow per state, pointing along its heading.
    face = heading_vectors(loc, rot, graph)
    ax.quiver(loc[:, 0], loc[:, 1], face[:, 0], face[:, 1], angles="xy", scale_units="xy", scale=1 / (0.3 * cs),
              width=0.002, color="0.25", zorder=4)
    if layout is not None:
        _draw_layout(ax, layout)
    if views is not None:
        for i, s in enumerate(views):
            ax.annotate(str(i + 1), (loc[s, 0], loc[s, 1]), xytext=(loc[s, 0] + 0.35 * cs * face[s, 0],
                                                                   loc[s, 1] + 0.35 * cs * face[s, 1]),
                        fontsize=8, color="tab:orange", weight="bold", zorder=5,
                        arrowprops=dict(arrowstyle="<-", color="tab:orange", lw=1.2))
    pad = cs
    ax.set_xlim(loc[:, 0].min() - pad, loc[:, 0].max() + pad)
    ax.set_ylim(loc[:, 1].min() - pad, loc[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    src = scene.attrs.get("source", "unknown") if hasattr(scene.attrs, "get") else "unknown"
    ax.set_title(f"{scene.name}: {scene.num_states} states, {len(cells)} cells (source: {src})", fontsize=9)
    return ax


def render_scene_look(scene: Scene, layout_or_none, out_dir: str | os.PathLike, *, num_views: int = 8,
                      dpi: int = 110) -> dict[str, Path]:
    """Write ``<out_dir>/<scene>_map.png``, ``<out_dir>/<scene>_views.png`` and
    ``<out_dir>/<scene>_lookalikes.png`` atomically.

    Returns ``{"map": path, "views": path, "lookalikes": path}``.
    """
    out_dir = Path(out_dir)
    views = pick_views(scene, num_views)
    paths = {"map": out_dir / f"{scene.name}_map.png", "views": out_dir / f"{scene.name}_views.png"}

    fig, ax = plt.subplots(figsize=(7, 7))
    render_map(scene, layout_or_none, views=views, ax=ax)
    fig.tight_layout()
    with atomic_path(paths["map"]) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    plt.close(fig)

    cols = min(4, len(views))
    rows = int(np.ceil(len(views) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3 * cols, 3.2 * rows), squeeze=False)
    for a in axes.flat:
        a.axis("off")
    for i, (a, s) in enumerate(zip(axes.flat, views)):
        obs = scene.observation[s]
        if obs.shape[0] > 1:
            a.imshow(obs)
        else:
            a.text(0.5, 0.5, "observation not loaded", ha="center", va="center", transform=a.transAxes)
        x, y = scene.location[s]
        a.set_title(f"{i + 1}: state {s}  ({x:.2f}, {y:.2f}) {int(round(scene.rotation[s])) % 360}°", fontsize=8)
    fig.suptitle(f"{scene.name}: first-person views", fontsize=10)
    fig.tight_layout()
    with atomic_path(paths["views"]) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    plt.close(fig)
    paths["lookalikes"] = out_dir / f"{scene.name}_lookalikes.png"
    render_lookalike_pairs(scene, paths["lookalikes"], dpi=dpi)
    return paths


def most_alike_pairs(scene: Scene, k: int, min_moves: int = 0) -> list[tuple[int, int, float, int]]:
    """The ``k`` unordered pairs of states whose features are most alike, of those at least
    ``min_moves`` apart: ``(i, j, cosine, moves)`` with ``moves`` the fewer of the shortest paths
    i -> j and j -> i (-1: neither way, which counts as far apart)."""
    from pipeline.scenes.graph import distances_to
    from pipeline.scenes.lookalikes import cosines

    n = scene.num_states
    if n < 2:
        return []
    d = scene.distance if scene.distance is not None else distances_to(scene.graph, np.arange(n)).T
    d = np.asarray(d, dtype=np.int64)  # [i, j]: steps from i to j
    big = np.iinfo(np.int64).max
    moves = np.minimum(np.where(d < 0, big, d), np.where(d.T < 0, big, d.T))
    cos = cosines(scene.features())
    cos[np.tril_indices(n)] = -np.inf  # each unordered pair once
    cos[moves < min_moves] = -np.inf
    flat = np.argsort(-cos, axis=None, kind="stable")[:k]
    out = []
    for f in flat:
        i, j = divmod(int(f), n)
        if not np.isfinite(cos[i, j]):
            break
        out.append((i, j, float(cos[i, j]), int(moves[i, j]) if moves[i, j] != big else -1))
    return out


FAR_MOVES = 8  # pairs at least this many moves apart: where a policy that takes one for the other walks off


def render_lookalike_pairs(scene: Scene, path: str | os.PathLike, *, k: int = 4, dpi: int = 110) -> Path:
    """Write the look-alike sheet: left, the ``k`` most alike pairs of views (:func:`most_alike_pairs`);
    right, the ``k`` most alike pairs at least :data:`FAR_MOVES` moves apart. One pair per row,
    the two views side by side."""
    groups = [("most alike", most_alike_pairs(scene, k)),
              (f"most alike, {FAR_MOVES}+ moves apart", most_alike_pairs(scene, k, FAR_MOVES))]
    rows = max(1, max(len(p) for _, p in groups))
    fig, axes = plt.subplots(rows, 4, figsize=(11, 2.8 * rows), squeeze=False)
    for a in axes.flat:
        a.axis("off")
    for g, (title, pairs) in enumerate(groups):
        axes[0, 2 * g].text(1.02, 1.25, title, transform=axes[0, 2 * g].transAxes, ha="center", fontsize=9)
        for r, (i, j, c, moves) in enumerate(pairs):
            for a, s in zip(axes[r, 2 * g:2 * g + 2], (i, j)):
                obs = scene.observation[s]
                if obs.shape[0] > 1:
                    a.imshow(obs)
                a.set_title(f"state {s}", fontsize=8)
            apart = f"{moves} moves apart" if moves >= 0 else "not connected"
            axes[r, 2 * g].text(1.02, -0.08, f"cosine {c:.3f}, {apart}", transform=axes[r, 2 * g].transAxes,
                                ha="center", va="top", fontsize=8)
    fig.suptitle(f"{scene.name}: the views an image-goal policy is likeliest to take for one another "
                 "(feature cosine)", fontsize=10)
    fig.tight_layout()
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    plt.close(fig)
    return Path(path)
