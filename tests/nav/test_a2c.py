"""A2C math against hand-computed numbers, the original's flags, and learning on a corridor."""

import math

import torch

from pipeline.nav.a2c import A2C, A2CConfig, RMSPropConfig, ZhuRMSProp, a2c_loss, linear_lr, nstep_returns
from pipeline.nav.env import EnvConfig, NavEnv, NavScene, SceneSet
from pipeline.nav.model import SiameseActorCritic
from tests.nav.conftest import corridor_scene


def test_nstep_returns_bootstrap_and_terminal_cut():
    rewards = torch.tensor([[-0.01, -0.01], [-0.01, 1.0], [-0.01, -0.01]])
    dones = torch.tensor([[False, False], [False, True], [False, False]])
    out = nstep_returns(rewards, dones, torch.tensor([2.0, 5.0]), gamma=0.9)
    # agent 0: R2 = -0.01 + 0.9 * 2 = 1.79, R1 = -0.01 + 0.9 * 1.79, R0 = -0.01 + 0.9 * R1
    # agent 1: R2 = -0.01 + 0.9 * 5 = 4.49 (a new episode), R1 = 1.0 (cut), R0 = -0.01 + 0.9 * 1.0
    expected = torch.tensor([[1.4309, 0.89], [1.601, 1.0], [1.79, 4.49]])
    assert torch.allclose(out, expected, atol=1e-6)


def test_a2c_loss_and_advantages_by_hand():
    logp = torch.log(torch.tensor([[0.5, 0.25]]))
    ent = torch.tensor([[1.0, 2.0]])
    values = torch.tensor([[1.0, 3.0]], requires_grad=True)
    returns = torch.tensor([[2.0, 2.0]])
    loss, parts = a2c_loss(logp, ent, values, returns, beta=0.01, value_coef=0.5)
    # advantages +1, -1; policy = -mean(log .5 * 1, log .25 * -1) = -(log 2) / 2; value = mean(1, 1)
    assert math.isclose(parts["policy_loss"], -math.log(2) / 2, rel_tol=1e-6)
    assert math.isclose(parts["value_loss"], 1.0, rel_tol=1e-6) and math.isclose(parts["advantage"], 0.0, abs_tol=1e-7)
    assert math.isclose(float(loss.detach()), -math.log(2) / 2 + 0.5 - 0.01 * 1.5, rel_tol=1e-6)
    loss.backward()  # d/dV 0.5 * mean_b (R - V)^2 * 2 ... = value_coef * 2 (V - R) / B
    assert torch.allclose(values.grad, torch.tensor([[-0.5, 0.5]]))


def test_zhu_rmsprop_one_step_by_hand():
    p = torch.nn.Parameter(torch.tensor([1.0]))
    p.grad = torch.tensor([2.0])
    ZhuRMSProp([p], RMSPropConfig()).step(lr=0.1)
    ms = 0.99 * 1.0 + 0.01 * 4.0  # running average starts at 1.0
    assert math.isclose(float(p.detach()), 1.0 - 0.1 * 2.0 / math.sqrt(ms + 0.1), rel_tol=1e-6)
    q = torch.nn.Parameter(torch.tensor([1.0]))
    q.grad = torch.tensor([2.0])
    ZhuRMSProp([q], RMSPropConfig(init_square_avg=0.0, eps_inside_sqrt=False)).step(lr=0.1)
    assert math.isclose(float(q.detach()), 1.0 - 0.1 * 2.0 / (math.sqrt(0.04) + 0.1), rel_tol=1e-6)


def test_lr_annealing_reaches_zero():
    assert linear_lr(7e-4, 0, 100) == 7e-4
    assert math.isclose(linear_lr(7e-4, 50, 100), 3.5e-4)
    assert linear_lr(7e-4, 100, 100) == 0.0 and linear_lr(7e-4, 150, 100) == 0.0


def _corridor_a2c(cfg: A2CConfig, seed=0):
    ss = SceneSet([NavScene.from_scene(corridor_scene(), [4])])
    g = torch.Generator().manual_seed(seed)
    model = SiameseActorCritic(16, ss.names, 64, generator=g)
    return ss, model, A2C(model, ss, cfg, EnvConfig(max_episode_steps=100), g)


def test_clip_reward_flag_changes_returns():
    seen = {}
    for clip in (True, False):
        _, _, a2c = _corridor_a2c(A2CConfig(num_envs_per_scene=64, clip_reward=clip))
        a2c.update(7e-4)
        ro = a2c.last_rollout
        goal = ro["rewards"] > 0.5  # the step that reached the target (same seed: same steps)
        assert goal.any()
        seen[clip] = (ro["rewards"][goal], ro["returns"][goal])
    assert torch.allclose(seen[True][0], torch.tensor(1.0)) and torch.allclose(seen[False][0], torch.tensor(10.0))
    assert torch.allclose(seen[True][1], torch.tensor(1.0)) and torch.allclose(seen[False][1], torch.tensor(10.0))


def _mean_steps(ss, model, policy: str, episodes=200, cap=100) -> float:
    g = torch.Generator().manual_seed(99)
    env = NavEnv(ss, episodes, EnvConfig(max_episode_steps=cap), g)
    env.state[:] = 0
    env.history[:] = 0
    lengths = torch.full((episodes,), cap)
    alive = torch.ones(episodes, dtype=torch.bool)
    with torch.no_grad():
        t = model.tables(ss.features)
        for k in range(cap):
            if policy == "random":
                a = torch.randint(0, 4, (episodes,), generator=g)
            else:
                logits, _ = model.heads_forward(model.trunk(t, env.history, env.target), [(0, slice(0, episodes))])
                a = torch.multinomial(torch.softmax(logits, 1), 1, generator=g).squeeze(1)
            _, done, _ = env.step(a)
            lengths[done & alive] = k + 1
            alive &= ~done
    return float(lengths.float().mean())


def test_drl_beats_random_on_corridor():
    cfg = A2CConfig(num_envs_per_scene=32, lr=0.05)
    ss, model, a2c = _corridor_a2c(cfg)
    random_steps = _mean_steps(ss, model, "random")
    n = 100
    for i in range(n):
        a2c.update(linear_lr(cfg.lr, i * a2c.frames_per_update, n * a2c.frames_per_update))
    trained = _mean_steps(ss, model, "policy")
    assert random_steps > 25  # from state 0, four steps from the goal
    assert trained < 0.5 * random_steps, (trained, random_steps)
