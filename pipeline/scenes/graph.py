"""Shortest paths and the shortest-path expert on a scene's action graph.

The graph is ``(N, 4)``: ``graph[s, a]`` is the state reached from ``s`` by action ``a``, or -1
when the move is blocked (the agent stays). Distances *to* a target are found by a
breadth-first search over the reversed edges, level by level, for many targets at once: the
frontier is a flat array of ``(target, state)`` pairs, and each level gathers the predecessors
of the whole frontier through a CSR table in a few numpy calls. The work is O(T x E) for T
targets and E edges and the memory O(T x N), never N^2 unless every state is a target.

The expert's action set for ``(s, g)`` is every action whose successor is one step closer to
``g``: ties are kept, so the set is multi-hot. At the target itself and at states from which
``g`` cannot be reached the set is empty.
"""

from __future__ import annotations

import numpy as np

UNREACHABLE = -1


def reverse_csr(graph: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Predecessor table of ``graph``: ``pred[ptr[v]:ptr[v+1]]`` are the states with an edge to v.

    Self-loops (a turn that leaves the state unchanged) and blocked moves are dropped; they never
    shorten a path. Duplicate edges are kept; they are harmless for a BFS.
    """
    n, a = graph.shape
    src = np.repeat(np.arange(n, dtype=np.int64), a)
    dst = graph.reshape(-1).astype(np.int64)
    keep = (dst >= 0) & (dst != src)
    src, dst = src[keep], dst[keep]
    order = np.argsort(dst, kind="stable")
    pred = src[order]
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(dst, minlength=n), out=ptr[1:])
    return ptr, pred


def distances_to(graph: np.ndarray, targets: np.ndarray | list[int]) -> np.ndarray:
    """``(T, N)`` int32: ``out[t, s]`` = fewest actions from ``s`` to ``targets[t]``, -1 if none."""
    graph = np.asarray(graph)
    n = graph.shape[0]
    targets = np.asarray(targets, dtype=np.int64).reshape(-1)
    if targets.size and (targets.min() < 0 or targets.max() >= n):
        raise ValueError(f"target ids must lie in 0..{n - 1}; got {targets.min()}..{targets.max()}")
    t = targets.size
    ptr, pred = reverse_csr(graph)
    deg = np.diff(ptr)
    dist = np.full(t * n, UNREACHABLE, dtype=np.int32)
    # Scratch for de-duplicating a level without sorting: of several writes to one slot the
    # last wins, so exactly one copy of each candidate finds its own position there.
    stamp = np.zeros(t * n, dtype=np.int64)
    # The frontier holds flat indices t * n + state.
    frontier = np.arange(t, dtype=np.int64) * n + targets
    dist[frontier] = 0
    level = 0
    while frontier.size:
        level += 1
        state = frontier % n
        base = frontier - state
        counts = deg[state]
        total = int(counts.sum())
        if total == 0:
            break
        # Gather every predecessor of every frontier state in one go.
        offsets = np.cumsum(counts) - counts
        starts = np.repeat(ptr[state] - offsets, counts) + np.arange(total)
        cand = np.repeat(base, counts) + pred[starts]
        cand = cand[dist[cand] == UNREACHABLE]
        pos = np.arange(cand.size)
        stamp[cand] = pos
        cand = cand[stamp[cand] == pos]
        dist[cand] = level
        frontier = cand
    return dist.reshape(t, n)


def all_pairs_distances(graph: np.ndarray) -> np.ndarray:
    """``(N, N)`` int32 matrix in the contract's orientation: ``D[i, j]`` = steps from i to j."""
    n = np.asarray(graph).shape[0]
    return np.ascontiguousarray(distances_to(graph, np.arange(n)).T)


def optimal_action_mask(graph: np.ndarray, dist_to_target: np.ndarray) -> np.ndarray:
    """Multi-hot expert actions for one target (``(N,)`` distances) or many (``(T, N)``).

    Returns bool of shape ``dist.shape + (4,)``: action ``a`` is optimal at ``s`` when its
    successor exists and is exactly one step closer to the target.
    """
    graph = np.asarray(graph)
    dist = np.asarray(dist_to_target)
    succ = graph  # (N, 4)
    valid = succ >= 0
    succ_safe = np.where(valid, succ, 0)
    d_succ = dist[..., succ_safe]  # (..., N, 4)
    d_here = dist[..., :, None]
    return valid & (d_here > 0) & (d_succ >= 0) & (d_succ == d_here - 1)


def pack_mask(mask: np.ndarray) -> np.ndarray:
    """Pack a ``(..., 4)`` bool action mask into uint8 bits (bit a = action a)."""
    weights = (1 << np.arange(mask.shape[-1])).astype(np.uint8)
    return (mask.astype(np.uint8) * weights).sum(axis=-1).astype(np.uint8)


def unpack_mask(bits: np.ndarray, num_actions: int = 4) -> np.ndarray:
    """Inverse of :func:`pack_mask`."""
    return ((bits[..., None] >> np.arange(num_actions, dtype=np.uint8)) & 1).astype(bool)


def is_connected(nodes, neighbours) -> bool:
    """True if every node of the (non-empty) collection ``nodes`` is reachable from any one of
    them through ``neighbours(node)`` (an iterable of nodes; ones outside ``nodes`` are skipped)."""
    nodes = set(nodes)
    if not nodes:
        return False
    start = next(iter(nodes))
    seen, stack = {start}, [start]
    while stack:
        for n in neighbours(stack.pop()):
            if n in nodes and n not in seen:
                seen.add(n)
                stack.append(n)
    return len(seen) == len(nodes)
