"""The batched environment: lookups, blocked moves, rewards, history, resets, cap."""

import pytest
import torch

from pipeline.nav.env import EnvConfig, NavEnv, NavScene, SceneSet
from tests.nav.conftest import corridor_scene


def _env(cfg=EnvConfig(progress_reward=0.0), n=3, targets=(4,)):
    ss = SceneSet([NavScene.from_scene(corridor_scene(), list(targets))])
    return NavEnv(ss, n, cfg, torch.Generator().manual_seed(0))


def test_reset_history_is_start_four_times_and_valid():
    env = _env(n=50)
    assert (env.history == env.state[:, None]).all()
    assert (env.state != 4).all() and (env.start_dist == 4 - env.state).all()


def test_step_lookup_blocked_reward_history():
    env = _env(EnvConfig(progress_reward=0.0, collision_penalty=-0.5))
    env.state[:] = torch.tensor([0, 2, 3])
    env.history[:] = env.state[:, None]
    r, done, info = env.step(torch.tensor([1, 0, 0]))  # turn (blocked) at 0; forward 2->3; forward 3->4 goal
    assert env.history[0].tolist() == [0, 0, 0, 0]
    assert env.history[1].tolist() == [2, 2, 2, 3]
    assert torch.allclose(r, torch.tensor([-0.51, -0.01, 10.0]))
    assert done.tolist() == [False, False, True]
    assert info["length"].tolist() == [1] and info["reached"].tolist() == [True]
    assert abs(float(info["return"][0]) - 10.0) < 1e-9 and int(info["final_dist"][0]) == 0
    assert int(env.steps[2]) == 0 and (env.history[2] == env.state[2]).all()  # reset at once


def test_progress_reward_pays_the_decrease_in_distance_and_sums_to_it_over_an_episode():
    # corridor: forward (0) moves +1 towards target 4, backward (3) moves -1, a turn (1) is blocked
    env = _env(EnvConfig(progress_reward=0.5))
    env.state[:] = torch.tensor([1, 2, 3])
    env.history[:] = env.state[:, None]
    r, _, _ = env.step(torch.tensor([3, 1, 0]))  # away (distance 3 -> 4), stay (2 -> 2), reach (1 -> 0)
    assert torch.allclose(r, torch.tensor([-0.01 - 0.5, -0.01, 10.0 + 0.5]))
    # a difference of potentials: over a whole episode it adds exactly progress x start distance
    plain, shaped = _env(n=1), _env(EnvConfig(progress_reward=0.5), n=1)
    for e in (plain, shaped):
        e.state[:] = 0
        e.history[:] = 0
    total = {id(e): 0.0 for e in (plain, shaped)}
    for a in [0, 3, 0, 0, 3, 0, 0, 0]:  # wanders, then reaches 4 from 0
        for e in (plain, shaped):
            r, done, _ = e.step(torch.tensor([a]))
            total[id(e)] += float(r[0])
    assert done.tolist() == [True]
    assert abs(total[id(shaped)] - total[id(plain)] - 0.5 * 4) < 1e-5


def test_step_cap_ends_episode():
    env = _env(EnvConfig(progress_reward=0.0, max_episode_steps=3), n=1)
    env.state[:] = 0
    for k in range(3):
        _, done, info = env.step(torch.tensor([1]))  # blocked turn: never moves
    assert done.tolist() == [True] and info["reached"].tolist() == [False] and info["length"].tolist() == [3]
    assert abs(float(info["return"][0]) + 0.03) < 1e-6


def test_offsets_global_ids():
    ss = SceneSet([NavScene.from_scene(corridor_scene(), [4]), NavScene.from_scene(corridor_scene(seed=2), [0])])
    env = NavEnv(ss, 4, EnvConfig(progress_reward=0.0), torch.Generator().manual_seed(1))
    assert (env.target[:4] == 4).all() and (env.target[4:] == 5).all()
    assert (env.state[4:] >= 6).all() and (env.state[:4] < 4).all()


def test_scenes_of_different_feature_sizes_are_refused_naming_each():
    from pipeline.common.errors import InputError

    with pytest.raises(InputError, match=r"different feature sizes \(corridor: 16, other: 8\)"):
        SceneSet([NavScene.from_scene(corridor_scene(), [4]), NavScene.from_scene(corridor_scene(dim=8, name="other"), [0])])
