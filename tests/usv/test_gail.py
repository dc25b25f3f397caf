import math

import numpy as np
import pytest
import torch

from pipeline.usv.algorithms import gail, trpo
from pipeline.usv.env import END_BOUNDS, END_GOAL, END_NONE, SetupError
from pipeline.usv.policy import Actor, Critic, Discriminator


def test_reward_forms_by_hand():
    logit = torch.tensor([0.0, math.log(3.0)])  # D = 0.5 and D = 0.75
    assert gail.reward_from_logit(logit, "positive").tolist() == pytest.approx([math.log(2), math.log(4)])
    assert gail.reward_from_logit(logit, "negative").tolist() == pytest.approx([-math.log(2), math.log(0.75)])
    assert gail.reward_from_logit(logit, "logit").tolist() == pytest.approx([0.0, math.log(3)])
    with pytest.raises(SetupError, match="reward_form 'exp'"):
        gail.GAILConfig(reward_form="exp")


def test_absorbing_samples_are_flagged_by_end_kind():
    obs, deg, flags = gail._with_absorbing(np.ones((2, 3), np.float32), np.ones(2), np.zeros((2, 2), np.float32),
                                           np.array([END_GOAL, END_BOUNDS]))
    assert obs[2:].sum() == 0 and deg.tolist() == [1, 1, 0, 0]
    assert flags.tolist() == [[0, 0], [0, 0], [1, 0], [0, 1]]
    # one absorbing state: the goal and the failure look the same to the discriminator
    _, _, single = gail._with_absorbing(np.ones((2, 3), np.float32), np.ones(2), np.zeros((2, 2), np.float32),
                                        np.array([END_GOAL, END_BOUNDS]), "single")
    assert single.tolist() == [[0, 0], [0, 0], [1, 0], [1, 0]]
    with pytest.raises(SetupError, match="usv.gail.absorbing: True; valid: single, outcome, none"):
        gail.GAILConfig(absorbing=True)


class PointLine:
    """A point on a line must reach x = 0: x += 0.2 * (u / 30); goal |x| < 0.1; lost |x| > 2."""

    def __init__(self, n, rng, max_steps=20):
        self.n, self.rng, self.max_steps = n, rng, max_steps
        self.x = np.zeros(n)
        self.t = np.zeros(n, dtype=int)

    def _start(self, k):
        return self.rng.uniform(0.5, 1.0, k) * self.rng.choice([-1.0, 1.0], k)

    def reset(self):
        self.x = self._start(self.n)
        self.t[:] = 0
        return self.x[:, None].astype(np.float32)

    def step(self, deg):
        self.x = self.x + 0.2 * np.asarray(deg) / 30.0
        self.t += 1
        end = np.where(np.abs(self.x) < 0.1, END_GOAL, np.where(np.abs(self.x) > 2, END_BOUNDS, END_NONE))
        term = end != END_NONE
        trunc = ~term & (self.t >= self.max_steps)
        final = self.x[:, None].astype(np.float32)
        done = term | trunc
        self.x[done] = self._start(int(done.sum()))
        self.t[done] = 0
        return self.x[:, None].astype(np.float32), np.zeros(self.n), term, trunc, {"final_obs": final, "end": end}


def _expert_data(rng, episodes=20):
    obs, acts, ends = [], [], []
    for _ in range(episodes):
        x = rng.uniform(0.5, 1.0) * rng.choice([-1.0, 1.0])
        while abs(x) >= 0.1:
            u = float(np.clip(-30.0 * x / 0.2, -30, 30))  # full speed towards 0, no overshoot
            obs.append([x]); acts.append(u)
            x += 0.2 * u / 30
        ends.append(END_GOAL)
    return np.array(obs, np.float32), np.array(acts), np.array(ends)


def _greedy_success(actor, n=200, seed=123):
    env = PointLine(n, np.random.default_rng(seed))
    obs = env.reset()
    reached = np.zeros(n, dtype=bool)
    alive = np.ones(n, dtype=bool)
    for _ in range(20):
        with torch.no_grad():
            deg = actor.to_degrees(actor.mode(torch.as_tensor(obs)))
        obs, _, term, trunc, info = env.step(deg)
        reached |= alive & (info["end"] == END_GOAL)
        alive &= ~(term | trunc)
    return reached.mean()


def test_gail_imitates_expert_on_point_task():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    obs, acts, ends = _expert_data(rng)
    actor, critic, disc = Actor(1, None, "gaussian"), Critic(1, None), Discriminator(1, None)

    def action_error():  # mean |policy mean - expert action| on the expert's states, in units of 30 deg
        with torch.no_grad():
            return float(np.mean(np.abs(actor.to_degrees(actor.mode(torch.as_tensor(obs))) - acts)) / 30)

    before, err_before = _greedy_success(actor), action_error()
    gcfg = gail.GAILConfig(d_lr=1e-3)
    tcfg = trpo.TRPOConfig(n_envs=8, n_steps=32, max_kl=0.02, fisher_subsample=1)
    expert = gail.ExpertSet(obs, acts, ends, "gaussian", gcfg.absorbing)
    success = []
    gail.learn(actor, critic, disc, PointLine(8, np.random.default_rng(1)), expert, tcfg, gcfg,
               total_steps=256 * 25, gen=torch.Generator().manual_seed(0),
               progress=lambda info: success.append(_greedy_success(actor)))
    assert before < 0.05 and err_before > 0.8  # an untrained policy barely moves
    # greedy success over the last 5 iterations (a single iteration can dip while D and pi chase)
    assert np.mean(success[-5:]) >= 0.85, success
    assert action_error() < 0.4  # untrained: > 0.8


class _LinearD(torch.nn.Module):
    """D(x, u, flags) = w . [x, u, flags]: its gradient is w wherever it is taken."""

    def __init__(self, w):
        super().__init__()
        self.w = torch.nn.Parameter(torch.as_tensor(w, dtype=torch.float32))

    def forward(self, obs, deg, flags):
        return torch.cat([obs, deg.reshape(-1, 1), flags], 1) @ self.w


def test_gradient_penalty_by_hand():
    gen = torch.Generator().manual_seed(0)
    e = (torch.randn(8, 3, generator=gen), torch.randn(8, generator=gen), torch.zeros(8, 2))
    p = (torch.randn(8, 3, generator=gen), torch.randn(8, generator=gen), torch.zeros(8, 2))
    # ||w|| = 3, so (3 - 1)^2 = 4 at every mixed input; ||w|| = 1 costs nothing
    assert float(gail.gradient_penalty(_LinearD([2.0, 1.0, 0.0, 2.0, 0.0, 0.0]), e, p, gen)) == pytest.approx(4.0)
    assert float(gail.gradient_penalty(_LinearD([0.0, 0.0, 0.6, 0.0, 0.0, 0.8]), e, p, gen)) == pytest.approx(0.0, abs=1e-6)
    # it is taken at the mixed points: a quadratic D has gradient 2 x there, between the two sets
    quad = lambda obs, deg, flags: (obs ** 2).sum(1)  # noqa: E731
    zero = (torch.zeros(8, 3), torch.zeros(8), torch.zeros(8, 2))
    ones = (torch.ones(8, 3), torch.zeros(8), torch.zeros(8, 2))
    a = torch.rand(8, 1, generator=torch.Generator().manual_seed(1))
    expected = (((2 * a.squeeze(1) * math.sqrt(3)) - 1) ** 2).mean()
    assert float(gail.gradient_penalty(quad, ones, zero, torch.Generator().manual_seed(1))) == pytest.approx(float(expected))


def test_the_penalty_keeps_the_discriminator_smooth():
    """Trained on separable pairs, the penalised discriminator's input gradient stays near 1
    while the plain one's grows: the property the penalty exists for."""
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    obs, acts, ends = _expert_data(rng)
    expert = gail.ExpertSet(obs, acts, ends, "gaussian", "none")
    p_obs = rng.uniform(-1, 1, (512, 1)).astype(np.float32)
    p_deg, p_flags = rng.uniform(-30, 30, 512), np.zeros((512, 2), np.float32)
    norms = {}
    for weight in (0.0, 10.0):
        torch.manual_seed(0)
        disc = Discriminator(1, None)
        opt = torch.optim.Adam(disc.parameters(), lr=3e-3)
        cfg = gail.GAILConfig(d_epochs=30, grad_penalty=weight, absorbing="none")
        gail.train_discriminator(disc, opt, expert, p_obs, p_deg, p_flags, cfg, torch.Generator().manual_seed(0))
        x = torch.as_tensor(p_obs).requires_grad_(True)
        u = torch.as_tensor(p_deg, dtype=torch.float32).requires_grad_(True)
        gx, gu = torch.autograd.grad(disc(x, u, torch.as_tensor(p_flags)).sum(), (x, u))
        norms[weight] = float(torch.sqrt(gx.squeeze(1) ** 2 + gu ** 2).mean())
    assert norms[10.0] < 2.0 < norms[0.0], norms
