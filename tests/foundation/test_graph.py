"""Shortest paths and the expert, against networkx and a hand-worked graph."""

import networkx as nx
import numpy as np
import pytest

from pipeline.scenes.graph import all_pairs_distances, distances_to, optimal_action_mask, pack_mask, unpack_mask
from pipeline.scenes.sources.grid import make_grid_scene

# A hand-worked 5-state graph: 0 -> 1 -> 2 -> 3, 3 -> 0 by action 3, 4 only reachable from 2.
HAND = np.array([
    [1, -1, 0, -1],
    [2, 0, -1, -1],
    [3, 4, -1, 1],
    [-1, -1, 3, 0],
    [-1, -1, -1, -1],
])


def test_hand_worked_distances():
    d = all_pairs_distances(HAND)
    assert d[0].tolist() == [0, 1, 2, 3, 3]
    assert d[3].tolist() == [1, 2, 3, 0, 4]
    assert d[4].tolist() == [-1, -1, -1, -1, 0]  # 4 is a sink
    assert d[2, 1] == 1 and d[1, 0] == 1


def _nx_distances(graph):
    g = nx.DiGraph()
    g.add_nodes_from(range(len(graph)))
    for s, row in enumerate(graph):
        for t in row:
            if t >= 0:
                g.add_edge(s, int(t))
    out = np.full((len(graph), len(graph)), -1)
    for i, dist in nx.all_pairs_shortest_path_length(g):
        for j, v in dist.items():
            out[i, j] = v
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bfs_equals_networkx_on_random_graphs(seed):
    rng = np.random.default_rng(seed)
    graph = rng.integers(-1, 60, size=(60, 4))
    assert np.array_equal(all_pairs_distances(graph), _nx_distances(graph))


def test_bfs_equals_networkx_on_grid_scene():
    scene = make_grid_scene(6, 5, obstacle_fraction=0.2, seed=3)
    assert np.array_equal(scene.distance, _nx_distances(scene.graph))
    targets = [0, 7, scene.num_states - 1]
    assert np.array_equal(distances_to(scene.graph, targets), scene.distance[:, targets].T)


def test_optimal_actions_shorten_the_path_and_no_other_does():
    scene = make_grid_scene(5, 4, obstacle_fraction=0.15, seed=1)
    d = scene.distance
    for g in range(scene.num_states):
        mask = optimal_action_mask(scene.graph, d[:, g])
        for s in range(scene.num_states):
            for a in range(4):
                nxt = scene.graph[s, a]
                shortens = nxt >= 0 and d[s, g] > 0 and d[nxt, g] == d[s, g] - 1
                assert mask[s, a] == shortens
            # every state that can reach g (and is not g) has at least one optimal action
            assert mask[s].any() == (d[s, g] > 0)


def test_ties_are_kept():
    # In an open room, from behind-left of a target both "forward" and a turn can be optimal.
    scene = make_grid_scene(4, 4, seed=0)
    mask = optimal_action_mask(scene.graph, scene.distance.T)
    assert (mask.sum(-1) > 1).any()


def test_pack_roundtrip():
    rng = np.random.default_rng(0)
    m = rng.random((7, 9, 4)) < 0.5
    assert np.array_equal(unpack_mask(pack_mask(m)), m)


def test_out_of_range_target_is_refused():
    with pytest.raises(ValueError, match="target ids"):
        distances_to(HAND, [5])
