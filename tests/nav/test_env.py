"""The batched environment: lookups, blocked moves, rewards, history, resets, cap."""

import pytest
import torch

from pipeline.nav.env import EnvConfig, NavEnv, NavScene, SceneSet
from tests.nav.conftest import corridor_scene


def _env(cfg=EnvConfig(), n=3, targets=(4,)):
    ss = SceneSet([NavScene.from_scene(corridor_scene(), list(targets))])
    return NavEnv(ss, n, cfg, torch.Generator().manual_seed(0))


def test_reset_history_is_start_four_times_and_valid():
    env = _env(n=50)
    assert (env.history == env.state[:, None]).all()
    assert (env.state != 4).all() and (env.start_dist == 4 - env.state).all()


def test_step_lookup_blocked_reward_history():
    env = _env(EnvConfig(collision_penalty=-0.5))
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


def test_step_cap_ends_episode():
    env = _env(EnvConfig(max_episode_steps=3), n=1)
    env.state[:] = 0
    for k in range(3):
        _, done, info = env.step(torch.tensor([1]))  # blocked turn: never moves
    assert done.tolist() == [True] and info["reached"].tolist() == [False] and info["length"].tolist() == [3]
    assert abs(float(info["return"][0]) + 0.03) < 1e-6


def test_offsets_global_ids():
    ss = SceneSet([NavScene.from_scene(corridor_scene(), [4]), NavScene.from_scene(corridor_scene(seed=2), [0])])
    env = NavEnv(ss, 4, EnvConfig(), torch.Generator().manual_seed(1))
    assert (env.target[:4] == 4).all() and (env.target[4:] == 5).all()
    assert (env.state[4:] >= 6).all() and (env.state[:4] < 4).all()


def test_scenes_of_different_feature_sizes_are_refused_naming_each():
    from pipeline.common.errors import InputError

    with pytest.raises(InputError, match=r"different feature sizes \(corridor: 16, other: 8\)"):
        SceneSet([NavScene.from_scene(corridor_scene(), [4]), NavScene.from_scene(corridor_scene(dim=8, name="other"), [0])])
