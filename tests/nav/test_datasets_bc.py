"""BC datasets (both history forms) and behavioural cloning on tiny scenes."""

import numpy as np
import torch

from pipeline.nav.algorithms.bc import BC, BCConfig, optimal_action_rate, optimal_set_loss
from pipeline.nav.datasets import build_bc_dataset, read_bc_dataset, write_bc_dataset
from pipeline.nav.env import NavScene, SceneSet
from pipeline.nav.model import SiameseActorCritic
from pipeline.scenes.graph import distances_to, optimal_action_mask, pack_mask
from tests.nav.conftest import corridor_scene, grid_scene


def expert_table(scene):
    targets = np.arange(scene.num_states)
    dist = distances_to(scene.graph, targets)
    return targets, dist, pack_mask(optimal_action_mask(scene.graph, dist))


def dataset(scene, train_targets, seed=0):
    t, d, bits = expert_table(scene)
    return build_bc_dataset(scene.name, scene.graph, t, d, bits, np.asarray(train_targets), np.random.default_rng(seed))


def test_forms_counts_and_current_history():
    sc = grid_scene()
    train = [0, 7, 20]
    ds = dataset(sc, train)
    d = distances_to(sc.graph, train)
    m = int((d > 0).sum())
    assert len(ds) == 2 * m and (ds.form == 0).sum() == m
    assert set(np.unique(ds.target)) == set(train)  # only training targets
    cur = ds.history[ds.form == 0]
    assert (cur == cur[:, 3:4]).all()
    assert np.array_equal(ds.history[ds.form == 0, 3], ds.history[ds.form == 1, 3])


def test_path_history_follows_an_optimal_path_padded_at_start():
    sc = grid_scene(4, 3)
    train = list(range(0, sc.num_states, 5))
    ds = dataset(sc, train, seed=1)
    tab = {g: distances_to(sc.graph, [g])[0] for g in train}
    mask = {g: optimal_action_mask(sc.graph, tab[g]) for g in train}
    padded = 0
    for h, g in zip(ds.history[ds.form == 1], ds.target[ds.form == 1]):
        d = tab[int(g)]
        for k in range(3):
            a, b = int(h[k]), int(h[k + 1])
            if a == b:  # padding only before the path's first state
                assert (h[: k + 1] == a).all()
                padded += 1
                continue
            assert d[a] == d[b] + 1
            assert any(sc.graph[a, act] == b for act in np.nonzero(mask[int(g)][a])[0])
    assert padded > 0  # farthest states have no predecessor
    # seeded: same seed, same histories; another seed differs somewhere
    assert np.array_equal(dataset(sc, train, seed=1).history, ds.history)
    assert not np.array_equal(dataset(sc, train, seed=2).history, ds.history)


def test_optimal_bits_match_expert_and_roundtrip(tmp_path):
    sc = grid_scene()
    ds = dataset(sc, [3, 9])
    t, d, bits = expert_table(sc)
    assert np.array_equal(ds.optimal, bits[ds.target, ds.history[:, 3]])
    path = tmp_path / "grid.npz"
    write_bc_dataset(path, ds)
    back = read_bc_dataset(path)
    assert back.scene == "grid" and np.array_equal(back.history, ds.history) and np.array_equal(back.optimal, ds.optimal)


def test_optimal_set_loss_scores_ties_by_total_probability():
    logits = torch.log(torch.tensor([[0.4, 0.4, 0.1, 0.1]]))
    both = torch.tensor([[True, True, False, False]])
    one = torch.tensor([[True, False, False, False]])
    assert torch.allclose(optimal_set_loss(logits, both), -torch.log(torch.tensor(0.8)))
    assert torch.allclose(optimal_set_loss(logits, one), -torch.log(torch.tensor(0.4)))
    # all mass on one of two optimal actions costs nothing
    assert float(optimal_set_loss(torch.tensor([[20.0, 0, 0, 0]]), both)) < 1e-6


def test_bc_reaches_all_optimal_actions_on_corridor():
    sc = corridor_scene()
    ds = dataset(sc, [0, 4])
    ss = SceneSet([NavScene.from_scene(sc, [0, 4])])
    model = SiameseActorCritic(16, ss.names, 64, generator=torch.Generator().manual_seed(0))
    before = optimal_action_rate(model, ss, ds, 0)
    bc = BC(model, ss, [ds], BCConfig(batch_size=8, lr=0.003), np.random.default_rng(0))
    losses = [bc.update(0.003)["loss"] for _ in range(200)]
    assert optimal_action_rate(model, ss, ds, 0) == 1.0 and before < 1.0
    assert np.mean(losses[-10:]) < 0.1 * np.mean(losses[:10])


def test_bc_on_grid_learns_the_expert():
    sc = grid_scene()
    train = list(range(0, 36, 2))
    ds = dataset(sc, train)
    ss = SceneSet([NavScene.from_scene(sc, train)])
    model = SiameseActorCritic(16, ss.names, 64, generator=torch.Generator().manual_seed(0))
    before = optimal_action_rate(model, ss, ds, 0)
    bc = BC(model, ss, [ds], BCConfig(batch_size=64, lr=0.003), np.random.default_rng(0))
    for _ in range(300):
        bc.update(0.003)
    assert before < 0.6 and optimal_action_rate(model, ss, ds, 0) > 0.95
    assert bc.epoch >= 2
