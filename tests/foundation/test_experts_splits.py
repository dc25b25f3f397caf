import dataclasses

import numpy as np
import pytest

from pipeline.nav.splits import Split, make_split
from pipeline.scenes.contract import SceneError
from pipeline.scenes.experts import compute_experts, summarise
from pipeline.scenes.sources.grid import make_grid_scene


@pytest.fixture
def scene():
    return make_grid_scene(5, 4, obstacle_fraction=0.15, seed=4)


def test_all_pairs_mode_matches_dump(scene):
    table = compute_experts(scene)
    assert np.array_equal(table.targets, np.arange(scene.num_states))
    assert np.array_equal(table.distance, scene.distance.T)


def test_per_target_mode_matches_all_pairs(scene):
    targets = np.array([9, 3, 40])
    small = compute_experts(scene, targets, all_pairs_max_states=10)
    full = compute_experts(scene)
    assert small.targets.tolist() == [3, 9, 40]
    for t in small.targets:
        assert np.array_equal(small.mask(t), full.mask(t))
        assert np.array_equal(small.distance[small.row(t)], full.distance[full.row(t)])
    with pytest.raises(KeyError):
        small.mask(0)
    with pytest.raises(ValueError, match="all_pairs_max_states"):
        compute_experts(scene, None, all_pairs_max_states=10)


def test_following_the_expert_reaches_the_target(scene):
    table = compute_experts(scene)
    rng = np.random.default_rng(0)
    for _ in range(30):  # any choice among tied optimal actions takes exactly the shortest distance
        g, s0 = (int(v) for v in rng.integers(scene.num_states, size=2))
        s, steps = s0, 0
        while s != g:
            s = scene.graph[s, rng.choice(np.flatnonzero(table.mask(g)[s]))]
            steps += 1
        assert steps == scene.distance[s0, g]
    # Exactly the shortest distance: follow from fixed starts and compare.
    for g in (0, 17):
        for s0 in range(0, scene.num_states, 7):
            s, steps = s0, 0
            while s != g:
                s = scene.graph[s, np.flatnonzero(table.mask(g)[s])[0]]
                steps += 1
            assert steps == scene.distance[s0, g]


def test_mismatch_with_dump_refused(scene):
    d = scene.distance.copy()
    d[1, 2] = 99
    with pytest.raises(SceneError, match=r"f.h5: key 'shortest_path_distance': index \[1, 2\]"):
        compute_experts(dataclasses.replace(scene, distance=d), source="f.h5")


def test_summary_numbers(scene):
    s = summarise(compute_experts(scene))
    assert s["num_states"] == scene.num_states and s["reachable_fraction"] == 1.0
    assert s["max_distance"] == scene.distance.max()
    assert 1.0 <= s["mean_optimal_actions"] <= 4.0


def test_split_is_seeded_disjoint_and_reachable(scene):
    a = make_split(scene.graph, scene="g", seed=5, num_eval_targets=5, num_starts=100, num_train_targets=10)
    b = make_split(scene.graph, scene="g", seed=5, num_eval_targets=5, num_starts=100, num_train_targets=10)
    assert a == b
    assert not set(a.train_targets) & set(a.eval_targets)
    assert len(a.eval_targets) == 5 and len(a.train_targets) == 10
    for t in a.eval_targets:
        starts = a.eval_starts[str(t)]
        assert len(starts) == 100
        assert all(scene.distance[s, t] > 0 for s in starts)
    assert Split.from_dict(a.to_dict()) == a
    c = make_split(scene.graph, scene="g", seed=6, num_eval_targets=5, num_starts=100, num_train_targets=10)
    assert c.eval_targets != a.eval_targets


def test_split_all_remaining_targets(scene):
    s = make_split(scene.graph, scene="g", seed=1, num_eval_targets=3, num_starts=4, num_train_targets=None)
    assert len(s.train_targets) == scene.num_states - 3


def test_a_fractional_split_trains_that_share_of_the_other_states(scene):
    rest = scene.num_states - 3
    half = make_split(scene.graph, scene="g", seed=1, num_eval_targets=3, num_starts=4, num_train_targets=0.5)
    assert len(half.train_targets) == round(0.5 * rest)
    # the share is the head of the same draw as a whole number
    count = make_split(scene.graph, scene="g", seed=1, num_eval_targets=3, num_starts=4,
                       num_train_targets=round(0.5 * rest))
    assert half.train_targets == count.train_targets and half.eval_targets == count.eval_targets
    tiny = make_split(scene.graph, scene="g", seed=1, num_eval_targets=3, num_starts=4, num_train_targets=1e-9)
    assert len(tiny.train_targets) == 1
    assert len(make_split(scene.graph, scene="g", seed=1, num_eval_targets=3, num_starts=4,
                          num_train_targets=4.0).train_targets) == 4


def test_split_bad_counts(scene):
    for bad in (2.5, 0, -1, 1.0 * 10_000):
        with pytest.raises(ValueError, match="num_train_targets"):
            make_split(scene.graph, scene="g", seed=1, num_eval_targets=3, num_starts=4, num_train_targets=bad)
    with pytest.raises(ValueError, match="num_train_targets"):
        make_split(scene.graph, scene="g", seed=1, num_eval_targets=3, num_starts=4, num_train_targets=10_000)
    with pytest.raises(ValueError, match="overlap"):
        Split("g", 0, [1, 2], [2], {"2": [0]})


def test_a_split_draws_no_excluded_state_and_is_unchanged_without_one(scene):
    plain = make_split(scene.graph, scene="g", seed=5, num_eval_targets=5, num_starts=10, num_train_targets=10)
    assert make_split(scene.graph, scene="g", seed=5, num_eval_targets=5, num_starts=10, num_train_targets=10,
                      not_eval=[]) == plain
    banned = plain.eval_targets[:2]
    s = make_split(scene.graph, scene="g", seed=5, num_eval_targets=5, num_starts=10, num_train_targets=10,
                   not_eval=banned)
    assert not set(banned) & set(s.eval_targets) and len(s.eval_targets) == 5
    assert set(s.eval_targets) >= set(plain.eval_targets[2:])  # the same draw order, the banned ones skipped
    with pytest.raises(ValueError, match="excluded"):
        make_split(scene.graph, scene="g", seed=5, num_eval_targets=5, num_starts=10, num_train_targets=10,
                   not_eval=range(scene.graph.shape[0]))


def test_the_splits_stage_keeps_look_alikes_out_of_the_evaluation_targets(scene, tmp_path):
    """splits.exclude_lookalikes: every state with a twin (cosine >= it) stays a possible training
    target but is never drawn for evaluation; null draws as before."""
    from pipeline.scenes.contract import write_scene
    from pipeline.scenes.lookalikes import lookalikes
    from pipeline.stages import splits as stage

    cfg = {"seed": 3, "num_eval_targets": 5, "num_starts": 10, "num_train_targets": None}
    feat = scene.resnet_feature.copy()
    plain_path = tmp_path / "g.h5"
    write_scene(plain_path, scene)
    plain = stage.run(plain_path, {**cfg, "exclude_lookalikes": None}, tmp_path / "plain.json")
    for k, t in enumerate(plain.eval_targets[:3]):  # give three evaluation targets a twin each
        feat[t] = feat[(t + 7 + k) % feat.shape[0]]
    twins = dataclasses.replace(scene, resnet_feature=feat)
    twin_path = tmp_path / "twins" / "g.h5"  # the same name: the split's seed derives from it
    twin_path.parent.mkdir()
    write_scene(twin_path, twins)
    assert stage.run(twin_path, {**cfg, "exclude_lookalikes": None}, tmp_path / "a.json").eval_targets == \
        plain.eval_targets
    s = stage.run(twin_path, {**cfg, "exclude_lookalikes": 0.999}, tmp_path / "b.json")
    has_twin = lookalikes(twins.features(), 0.999).has_twin
    assert not has_twin[s.eval_targets].any() and has_twin[plain.eval_targets[:3]].all()
    assert set(np.flatnonzero(has_twin)) <= set(s.train_targets)


def test_the_experts_stage_holds_every_pair_and_refuses_a_scene_above_its_limit(scene, tmp_path):
    """One table serves every seed's split, so the stage reads no split: every state is a target.
    A scene above experts.all_pairs_max_states is refused in one line naming the key, before
    anything is written; its report has no wall time, so a rebuild keeps its bytes."""
    import json

    from pipeline.common.errors import ConfigError
    from pipeline.scenes.contract import write_scene
    from pipeline.stages import experts as stage

    write_scene(tmp_path / "g.h5", scene)
    with pytest.raises(ConfigError, match=rf"experts.all_pairs_max_states: 10; .*g.h5 has {scene.num_states} states"):
        stage.run(tmp_path / "g.h5", 10, tmp_path / "e.h5", tmp_path / "e.json")
    assert not (tmp_path / "e.h5").exists() and not (tmp_path / "e.json").exists()
    s = stage.run(tmp_path / "g.h5", 4000, tmp_path / "e.h5", tmp_path / "e.json")
    assert s["num_targets"] == scene.num_states and s["mode"] == "all_pairs"
    first, table = (tmp_path / "e.json").read_bytes(), (tmp_path / "e.h5").read_bytes()
    stage.run(tmp_path / "g.h5", 4000, tmp_path / "e.h5", tmp_path / "e.json")
    assert (tmp_path / "e.json").read_bytes() == first and "seconds" not in json.loads(first)
    assert (tmp_path / "e.h5").read_bytes() == table


def test_split_k_is_drawn_with_the_seed_plus_k_so_split_0_is_the_single_seed_split(scene, tmp_path):
    """Paired splits: seed k's split is the split a single-seed run with ``splits.seed + k`` draws;
    split 0 is therefore the one every earlier run used, and split 1 holds other unseen targets."""
    from pipeline.scenes.contract import write_scene
    from pipeline.stages import splits as stage

    cfg = {"seed": 3, "num_eval_targets": 5, "num_starts": 10, "num_train_targets": None, "exclude_lookalikes": None}
    write_scene(tmp_path / "g.h5", scene)
    zero = stage.run(tmp_path / "g.h5", cfg, tmp_path / "s0.json", seed=0)
    one = stage.run(tmp_path / "g.h5", cfg, tmp_path / "s1.json", seed=1)
    assert one.to_dict() == stage.run(tmp_path / "g.h5", {**cfg, "seed": 4}, tmp_path / "x.json").to_dict()
    assert zero.to_dict() == stage.run(tmp_path / "g.h5", cfg, tmp_path / "y.json").to_dict()
    assert set(one.eval_targets) != set(zero.eval_targets)
    assert not set(one.eval_targets) & set(one.train_targets)
