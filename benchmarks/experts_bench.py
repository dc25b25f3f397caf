"""Benchmark: the shortest-path expert, ours against scipy.sparse.csgraph and networkx, side by side.

    python benchmarks/experts_bench.py [--states 100000] [--targets 100]

Prints wall times and ratios measured in this one run, plus the peak memory of our per-target
BFS (numpy allocations, via tracemalloc). Not a test: machines are noisy.
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import shortest_path

from pipeline.scenes.contract import Scene
from pipeline.scenes.experts import compute_experts
from pipeline.scenes.graph import distances_to, optimal_action_mask
from pipeline.scenes.sources.grid import grid_graph


def grid_scene_graph(states: int, obstacle_fraction: float, seed: int) -> np.ndarray:
    cells = int(np.ceil(states / 4 / (1 - obstacle_fraction)))
    side = int(np.ceil(np.sqrt(cells)))
    rng = np.random.default_rng(seed)
    free = np.ones((side, side), bool)
    # Scattered single-cell pillars keep the room connected without a costly check.
    pillars = rng.random((side, side)) < obstacle_fraction
    pillars[::2, :] = False
    free &= ~pillars
    return grid_graph(free)[3]


def scipy_distances_to(graph: np.ndarray, targets: np.ndarray) -> np.ndarray:
    n = graph.shape[0]
    src = np.repeat(np.arange(n), 4)
    dst = graph.reshape(-1)
    keep = dst >= 0
    # Reverse the edges: distances *to* a target are distances *from* it in the reversed graph.
    rev = sp.csr_matrix((np.ones(keep.sum()), (dst[keep], src[keep])), shape=(n, n))
    d = shortest_path(rev, method="D", unweighted=True, indices=targets)
    return np.where(np.isinf(d), -1, d).astype(np.int32)


def timed(fn, *args, repeat: int = 1):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args)
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--states", type=int, default=100_000)
    ap.add_argument("--targets", type=int, default=100)
    ap.add_argument("--networkx", action="store_true", help="also time networkx (slow on the large graph)")
    args = ap.parse_args()

    print("== experts for a 700-state scene (all pairs, masks included) ==")
    g700 = grid_scene_graph(700, 0.1, 0)
    n = g700.shape[0]
    scene = Scene(np.zeros((n, 1, 1, 3), np.uint8), np.zeros((n, 1, 1), np.float32), np.zeros((n, 2), np.float32),
                  np.zeros(n, np.int64), g700, None)
    t_ours, table = timed(lambda: compute_experts(scene), repeat=3)
    t_sp, d_sp = timed(scipy_distances_to, g700, np.arange(n), repeat=3)
    assert np.array_equal(table.distance, d_sp)
    print(f"states {n}: ours (BFS + optimal-action masks) {t_ours:.3f} s; scipy distances only {t_sp:.3f} s; "
          f"ratio scipy/ours {t_sp / t_ours:.2f}")

    print(f"== per-target reverse BFS: ~{args.states} states, {args.targets} targets ==")
    g = grid_scene_graph(args.states, 0.1, 1)
    n = g.shape[0]
    targets = np.random.default_rng(0).choice(n, args.targets, replace=False)
    tracemalloc.start()
    t0 = time.perf_counter()
    d = distances_to(g, targets)
    t_dist = time.perf_counter() - t0
    mask = optimal_action_mask(g, d)
    t_ours = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    t_sp, d_sp = timed(scipy_distances_to, g, targets)
    assert np.array_equal(d, d_sp), "ours and scipy disagree"
    print(f"states {n}: ours {t_ours:.2f} s (distances {t_dist:.2f} s + masks, peak {peak / 2**30:.2f} GiB); "
          f"scipy.sparse.csgraph distances {t_sp:.2f} s; ratio scipy/ours (distances) {t_sp / t_dist:.2f}; "
          f"max distance {d.max()}; "
          f"mask bytes {mask.nbytes / 2**20:.0f} MiB")
    if args.networkx:
        import networkx as nx

        G = nx.DiGraph()
        src = np.repeat(np.arange(n), 4)
        dst = g.reshape(-1)
        G.add_edges_from((int(b), int(a)) for a, b in zip(src[dst >= 0], dst[dst >= 0]))
        t0 = time.perf_counter()
        for t in targets[:10]:
            nx.single_source_shortest_path_length(G, int(t))
        t_nx = (time.perf_counter() - t0) * len(targets) / 10
        print(f"networkx (extrapolated from 10 targets) {t_nx:.2f} s; ratio networkx/ours {t_nx / t_ours:.2f}")


if __name__ == "__main__":
    main()
