"""The re-implementation study's generalisation tests, by hand."""

import numpy as np
import pandas as pd
import pytest

from pipeline.nav.generalisation import generalisation_table, nearby_by_moves, with_caps


def test_near_targets_are_moves_in_a_straight_line_with_the_same_heading():
    # a 5 x 1 corridor of cells 0.5 m apart, two headings per cell: state = 2 * cell + heading
    loc = np.array([[0.5 * c, 0.0] for c in range(5) for _ in range(2)])
    rot = np.array([h * 90 for _ in range(5) for h in range(2)])
    trained = [4]  # cell 2, heading 0
    assert nearby_by_moves(loc, rot, trained, [], 1).tolist() == [2, 6]  # cells 1 and 3, heading 0
    assert nearby_by_moves(loc, rot, trained, [], 2).tolist() == [0, 8]  # cells 0 and 4
    # a rotation of the trained target is not "near" (it was, counted in shortest-path actions)
    assert 5 not in nearby_by_moves(loc, rot, trained, [], 1)
    assert nearby_by_moves(loc, rot, trained, [6], 1).tolist() == [2]  # evaluation targets excluded


def test_a_shorter_cap_truncates_the_same_episodes():
    rec = pd.DataFrame({"category": ["near_1"] * 3, "length": [50, 1500, 10000], "success": [True, True, False],
                        "return": [0.0, 0.0, 0.0], "initial_distance": [3, 3, 3], "final_distance": [0, 0, 2]})
    out = with_caps(rec, [1000])
    assert out["success_1000"].tolist() == [True, False, False]
    assert out["length_1000"].tolist() == [50, 1000, 1000]
    t = generalisation_table(out)
    assert t.loc["near_1", "success_rate"] == pytest.approx(2 / 3)
    assert t.loc["near_1", "success_rate_1000"] == pytest.approx(1 / 3)
    assert t.loc["near_1", "avg_length_1000"] == pytest.approx((50 + 1000 + 1000) / 3)


def test_generalisation_records_on_tiny_scenes_carry_every_category_and_both_caps():
    import torch

    from pipeline.nav.generalisation import generalisation_records
    from pipeline.nav.model import SiameseActorCritic
    from pipeline.nav.splits import make_split
    from tests.nav.conftest import grid_scene

    a, b = grid_scene(4, 4, name="a", seed=1), grid_scene(4, 4, name="b", seed=2)
    scenes = [(s, make_split(s.graph, scene=s.name, seed=3, num_eval_targets=2, num_starts=3, num_train_targets=3))
              for s in (a, b)]
    model = SiameseActorCritic(16, ["a", "b"], 16, generator=torch.Generator().manual_seed(0))
    rec = generalisation_records(model, scenes, targets_per_category=2, starts_per_target=2, max_steps=60, seed=0,
                                 short_caps=[10])
    assert set(rec.category) == {"trained", "near_1", "near_2", "other_scene"}
    assert (rec.length <= 60).all() and (rec.length_10 <= 10).all()
    assert (rec.success_10 <= rec.success).all()  # a success within 10 steps is one within 60
    for _, r in rec[rec.category.str.startswith("near")].iterrows():  # near targets keep a trained heading
        scene = a if r.scene == "a" else b
        split = [sp for s, sp in scenes if s.name == r.scene][0]
        assert scene.rotation[r.target] in {scene.rotation[t] for t in split.train_targets}
    with pytest.raises(ValueError, match="short_caps"):
        generalisation_records(model, scenes, targets_per_category=1, starts_per_target=1, max_steps=60, seed=0,
                               short_caps=[60])


def test_returns_follow_the_training_rewards():
    """+10 on the reaching step and -0.01 on the others (the original's rewards, the default);
    collisions and progress when set (a progress term of 0.1 per step of distance gained)."""
    from pipeline.nav.env import EnvConfig, episode_return

    steps, success = np.array([1, 5, 7]), np.array([True, True, False])
    coll, d0, d1 = np.array([0, 2, 3]), np.array([1, 4, 6]), np.array([0, 0, 2])
    r = episode_return(EnvConfig(), steps, success, coll, d0, d1)
    assert r.tolist() == pytest.approx([10.0, 10.0 - 0.04, -0.07])
    r = episode_return(EnvConfig(progress_reward=0.1), steps, success, coll, d0, d1)
    assert r.tolist() == pytest.approx([10.0 + 0.1, 10.0 - 0.04 + 0.4, -0.07 + 0.4])
    r = episode_return(EnvConfig(goal_reward=1.0, step_reward=-0.1, collision_penalty=-0.5, progress_reward=0.2),
                       steps[1:], success[1:], coll[1:], d0[1:], d1[1:])
    assert r.tolist() == pytest.approx([1.0 - 0.4 - 1.0 + 0.8, -0.7 - 1.5 + 0.8])


def test_the_closed_form_return_is_the_sum_of_the_environments_rewards():
    """One definition of the reward: random episodes in NavEnv, with every term on, return what
    episode_return computes from their length, success, collisions and distances."""
    import torch

    from pipeline.nav.env import EnvConfig, NavEnv, NavScene, SceneSet, episode_return
    from tests.nav.conftest import grid_scene

    g = grid_scene(dim=4)
    ss = SceneSet([NavScene.from_scene(g, [0, 5, 11])])
    cfg = EnvConfig(goal_reward=3.0, step_reward=-0.05, collision_penalty=-0.2, progress_reward=0.3,
                    max_episode_steps=40)
    gen = torch.Generator().manual_seed(0)
    env = NavEnv(ss, 8, cfg, gen)
    blocked = torch.zeros(8, dtype=torch.int64)
    got, want = [], []
    for _ in range(400):
        start_dist = env.start_dist.clone()
        a = torch.randint(0, 4, (8,), generator=gen)
        blocked += ss.blocked[env.state, a].long()
        _, _, info = env.step(a)
        if info:
            idx = info["agent"]
            got += info["return"].tolist()
            want += episode_return(cfg, info["length"].numpy(), info["reached"].numpy(), blocked[idx].numpy(),
                                   start_dist[idx].numpy(), info["final_dist"].numpy()).tolist()
            blocked[idx] = 0
    assert len(got) > 20 and any(w < 0 for w in want) and any(w > 0 for w in want)
    assert got == pytest.approx(want, abs=1e-4)
