"""Batched evaluation: the memoised, batched episodes are the plain loop's episodes."""

import numpy as np
import pytest
import torch

from pipeline.nav.evaluation import SceneEpisodes, check_compatible, run_episodes, run_episodes_loop, run_scene_episodes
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
        assert a.collisions.tolist() == b.collisions.tolist()


def test_memo_does_not_change_records(setup):
    scene, feats, model = setup
    rng = np.random.default_rng(0)
    tg = np.repeat(rng.integers(scene.num_states, size=3), 20)
    st = rng.integers(scene.num_states, size=60)
    runs = [run_episodes(model, 0, feats, scene.graph, tg, st, max_steps=500, generator=torch.Generator().manual_seed(1),
                         memo_max_rows=m) for m in (10**7, 0)]
    assert np.array_equal(runs[0].steps, runs[1].steps)
    assert np.array_equal(runs[0].success, runs[1].success)
    assert np.array_equal(runs[0].collisions, runs[1].collisions)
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
    assert r.collisions.tolist() == [0, 50]  # every forward move into the wall is blocked


def test_incompatible_model_refused(setup):
    _, _, model = setup
    assert check_compatible(model, "b", 32) == 1
    with pytest.raises(ValueError, match="D = 32 but scene 'a' has D = 1280"):
        check_compatible(model, "a", 1280)
    with pytest.raises(ValueError, match="no head for scene 'c'.*2 heads"):
        check_compatible(model, "c", 32)


def test_the_evaluator_steps_as_the_training_environment_does(setup):
    """One step semantics: blocked moves stay put, the history shifts in the new state (a repeated
    state when blocked), an episode ends on reaching the target. Driving the training environment
    (NavEnv) with the evaluator's policy and draws gives the evaluator's episodes, step for step."""
    from pipeline.nav.env import EnvConfig, NavEnv, NavScene, SceneSet
    from pipeline.nav.model import sample_actions

    scene, feats, model = setup
    rng = np.random.default_rng(11)
    ft = torch.from_numpy(feats)
    pairs = [tuple(int(v) for v in rng.integers(scene.num_states, size=2)) for _ in range(6)]
    pairs = [(t, s) for t, s in pairs if t != s]
    from pipeline.scenes.graph import distances_to

    targets = np.array(sorted({t for t, _ in pairs}), np.int64)  # the fixture's features, as the evaluator's
    ss = SceneSet([NavScene(scene.name, feats, scene.graph.astype(np.int64), targets,
                            distances_to(scene.graph, targets))])
    compared = 0
    for t, s in pairs:
        if scene.distance[s, t] < 0:
            continue
        ref = run_episodes_loop(model, 1, feats, scene.graph, [t], [s], max_steps=200,
                                generator=torch.Generator().manual_seed(5))
        env = NavEnv(ss, 1, EnvConfig(max_episode_steps=10_000), torch.Generator().manual_seed(0))
        sd = env.state_dict()
        sd.update(pair=torch.tensor([ss.scenes[0].train_targets.tolist().index(t)]), target=torch.tensor([t]),
                  state=torch.tensor([s]), history=torch.full((1, 4), s), steps=torch.zeros(1, dtype=torch.int64))
        env.load_state_dict(sd)
        gen, steps, state = torch.Generator().manual_seed(5), 0, s
        while steps < 200:
            logits, _ = model.reference(ft, env.history, env.target, torch.tensor([1]))
            a = sample_actions(torch.softmax(logits, -1), gen)
            before = env.state.clone()
            _, done, info = env.step(a)
            steps += 1
            if bool(done[0]):
                state = t
                assert info["reached"].tolist() == [True] and int(info["length"][0]) == steps
                break
            state = int(env.state[0])
            nxt = int(scene.graph[int(before[0]), int(a[0])])
            assert state == (int(before[0]) if nxt < 0 else nxt)  # a blocked move stays put
        assert (steps, state) == (int(ref.steps[0]), int(ref.final_state[0])), (t, s)
        compared += 1
    assert compared >= 3


def _rigged_heads(feature_dim: int, num_heads: int) -> SiameseActorCritic:
    """A network whose heads each prefer another action overwhelmingly, so every head walks its own
    deterministic path whatever the random draws: a row sent through the wrong head, or a state
    shifted into the wrong scene, changes the episode."""
    model = SiameseActorCritic(feature_dim, [f"s{i}" for i in range(num_heads)], hidden=16,
                               generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        for i, head in enumerate(model.heads):
            head.policy.weight.zero_()
            head.policy.bias.fill_(-50.0)
            head.policy.bias[i % 4] = 50.0
    return model


def test_scenes_stepping_together_walk_as_they_walk_alone():
    # Three scenes of different sizes, heads 2, 0, 1 (not in order), episodes of different lengths
    # and a cap some of them hit: one batch gives each scene the records of its own run.
    scenes = [make_grid_scene(w, h, obstacle_fraction=0.1, seed=k) for k, (w, h) in enumerate([(5, 4), (3, 3), (6, 2)])]
    model = _rigged_heads(8, 3)
    rng = np.random.default_rng(5)
    parts = []
    for sc, head in zip(scenes, (2, 0, 1)):
        n = sc.num_states
        feats = rng.standard_normal((n, 8)).astype(np.float32)
        tg, st = rng.integers(n, size=7), rng.integers(n, size=7)
        parts.append(SceneEpisodes(head, feats, sc.graph, tg, st))
    together = run_scene_episodes(model, parts, max_steps=40, generator=torch.Generator().manual_seed(0))
    for part, got in zip(parts, together):
        alone = run_episodes(model, part.head, part.features, part.graph, part.targets, part.starts, max_steps=40,
                             generator=torch.Generator().manual_seed(1), memo_max_rows=0)
        for field in ("target", "start", "steps", "success", "final_state", "collisions"):
            assert getattr(got, field).tolist() == getattr(alone, field).tolist(), field
    assert any(r.success.any() for r in together) and any((~r.success).any() for r in together)


def test_one_scene_together_is_its_own_run_draw_for_draw(setup):
    # Stochastic policy: the same generator gives the same draws, so the records are identical.
    scene, feats, model = setup
    rng = np.random.default_rng(2)
    tg, st = np.repeat(rng.integers(scene.num_states, size=4), 5), rng.integers(scene.num_states, size=20)
    [got] = run_scene_episodes(model, [SceneEpisodes(1, feats, scene.graph, tg, st)], max_steps=200,
                               generator=torch.Generator().manual_seed(4))
    alone = run_episodes(model, 1, feats, scene.graph, tg, st, max_steps=200, generator=torch.Generator().manual_seed(4),
                         memo_max_rows=0)
    assert got.steps.tolist() == alone.steps.tolist() and got.final_state.tolist() == alone.final_state.tolist()
