"""Batched evaluation: the memoised, batched episodes are the plain loop's episodes."""

import numpy as np
import pytest
import torch

from pipeline.nav.evaluation import check_compatible, run_episodes, run_episodes_loop
from pipeline.nav.model import SiameseActorCritic
from pipeline.scenes.sources.grid import make_grid_scene


@pytest.fixture(scope="module")
def setup():
    scene = make_grid_scene(5, 4, obstacle_fraction=0.1, seed=0)
    feats = np.random.default_rng(0).standard_normal((scene.num_states, 32)).astype(np.float32)
    model = SiameseActorCritic(32, ["a", "b"], hidden=64, generator=torch.Generator().manual_seed(0))
    return scene, feats, model


def test_single_episodes_equal_the_plain_loop(setup):
    scene, feats, model = setup
    rng = np.random.default_rng(3)
    for _ in range(5):
        t, s = (int(v) for v in rng.integers(scene.num_states, size=2))
        a = run_episodes(model, 1, feats, scene.graph, [t], [s], max_steps=300, generator=torch.Generator().manual_seed(7))
        b = run_episodes_loop(model, 1, feats, scene.graph, [t], [s], max_steps=300, generator=torch.Generator().manual_seed(7))
        assert a.steps.tolist() == b.steps.tolist() and a.final_state.tolist() == b.final_state.tolist()


def test_memo_does_not_change_records(setup):
    scene, feats, model = setup
    rng = np.random.default_rng(0)
    tg = np.repeat(rng.integers(scene.num_states, size=3), 20)
    st = rng.integers(scene.num_states, size=60)
    runs = [run_episodes(model, 0, feats, scene.graph, tg, st, max_steps=500, generator=torch.Generator().manual_seed(1),
                         memo_max_rows=m) for m in (10**7, 0)]
    assert np.array_equal(runs[0].steps, runs[1].steps)
    assert np.array_equal(runs[0].success, runs[1].success)
    assert (runs[0].steps[~runs[0].success] == 500).all()  # failures count at the cap
    assert (runs[0].final_state[runs[0].success] == tg[runs[0].success]).all()


def test_forward_only_policy_walks_straight(setup):
    scene, feats, _ = setup
    model = SiameseActorCritic(32, ["a"], hidden=16, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        model.heads[0].policy.weight.zero_()
        model.heads[0].policy.bias.copy_(torch.tensor([50.0, -50.0, -50.0, -50.0]))
    s = 0
    path = [s]
    while scene.graph[path[-1], 0] >= 0:
        path.append(int(scene.graph[path[-1], 0]))
    assert len(path) >= 2
    r = run_episodes(model, 0, feats, scene.graph, [path[-1], s], [s, path[-1]], max_steps=50,
                     generator=torch.Generator().manual_seed(0))
    assert r.steps.tolist() == [len(path) - 1, 50]  # straight ahead reaches; facing away never does
    assert r.success.tolist() == [True, False]


def test_incompatible_model_refused(setup):
    _, _, model = setup
    assert check_compatible(model, "b", 32) == 1
    with pytest.raises(ValueError, match="D = 32 but scene 'a' has D = 1280"):
        check_compatible(model, "a", 1280)
    with pytest.raises(ValueError, match="no head for scene 'c'.*2 heads"):
        check_compatible(model, "c", 32)
