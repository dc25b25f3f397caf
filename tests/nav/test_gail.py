"""GAIL for navigation: the discriminator, its reward, and GAIL as a schedule phase."""

import dataclasses
import math

import pytest
import torch

from pipeline.nav.algorithms.a2c import A2C
from pipeline.nav.algorithms.gail import GAIL, Discriminator, GAILConfig, gail_reward
from pipeline.nav.model import SiameseActorCritic
from pipeline.nav.train import run_schedule
from tests.nav.test_train import same, sched, tiny_cfg, tiny_setup, weights


def test_reward_forms_have_their_signs_and_values():
    z = torch.tensor([-9.0, -1.0, 0.0, 2.0, 9.0])
    neg = gail_reward(z, "negative", 0.5, 5.0)
    pos = gail_reward(z, "positive", 0.5, 5.0)
    lin = gail_reward(z, "logit", 0.5, 5.0)
    assert (neg <= 0).all() and (pos >= 0).all()
    # log sigmoid(0) = -log 2; -log(1 - sigmoid(0)) = log 2; clamped at +-5
    assert math.isclose(float(neg[2]), -0.5 * math.log(2), rel_tol=1e-6)
    assert math.isclose(float(pos[2]), 0.5 * math.log(2), rel_tol=1e-6)
    assert lin.tolist() == [-2.5, -0.5, 0.0, 1.0, 2.5]
    assert math.isclose(float(neg[0]), 0.5 * math.log(1 / (1 + math.exp(5))), rel_tol=1e-6)
    with pytest.raises(ValueError, match="valid: negative, positive, logit"):
        gail_reward(z, "exp", 1.0, 5.0)


def test_discriminator_uses_each_view_and_the_action():
    torch.manual_seed(0)
    d = Discriminator(6, 8)
    feats = torch.randn(5, 6)
    s, g, a = torch.tensor([0, 1, 1]), torch.tensor([2, 2, 3]), torch.tensor([0, 1, 3])
    out = d(feats, s, g, a)
    # the same as projecting every frame's features directly (the per-state projection is a saving only)
    h = d.state(feats[s]) + d.target(feats[g]) + d.action[a]
    ref = d.out(torch.relu(d.fc(torch.relu(h)))).squeeze(1)
    assert torch.allclose(out, ref, atol=1e-6)
    assert not torch.allclose(d(feats, s, g, torch.tensor([1, 1, 3])), out)


def gail_trainer(seed=0, **kw):
    ss, data = tiny_setup()
    cfg = tiny_cfg()
    gen = torch.Generator().manual_seed(seed)
    model = SiameseActorCritic(ss.feature_dim, ss.names, cfg.hidden, generator=gen)
    return GAIL(model, ss, data, cfg.drl, GAILConfig(d_batch=64, **kw), cfg.env, gen), ss


def test_the_discriminator_learns_to_tell_the_expert_from_a_random_policy():
    gail, ss = gail_trainer(d_lr=3e-3)
    stats = [gail.update(1e-9) for _ in range(160)]  # the policy barely moves; it acts near uniformly
    mean = lambda rows, k: sum(r[k] for r in rows) / len(rows)  # noqa: E731
    first, last = stats[:20], stats[-20:]
    assert mean(last, "d_loss") < mean(first, "d_loss") - 0.2
    assert mean(last, "d_expert") - mean(last, "d_policy") > 0.2 > abs(mean(first, "d_expert") - mean(first, "d_policy"))
    # the reward the policy now learns from is log D of its own (mostly non-expert) actions
    assert mean(last, "gail_reward") < mean(first, "gail_reward") < 0


def test_gail_replaces_the_environment_reward_and_drl_keeps_it():
    gail, _ = gail_trainer()
    gail.update(1e-3)
    r = gail.last_rollout["rewards"]
    assert (r <= 0).all() and not torch.isin(r, torch.tensor([-0.01, 1.0])).all()
    ss, data = tiny_setup()
    cfg = tiny_cfg()
    gen = torch.Generator().manual_seed(0)
    env = dataclasses.replace(cfg.env, progress_reward=0.0)  # the original's rewards only
    a2c = A2C(SiameseActorCritic(ss.feature_dim, ss.names, cfg.hidden, generator=gen), ss, cfg.drl, env, gen)
    a2c.update(1e-3)
    assert torch.isin(a2c.last_rollout["rewards"], torch.tensor([-0.01, 1.0])).all()  # step / clipped goal


def test_gail_as_a_schedule_is_deterministic_resumable_and_logs_its_statistics(tmp_path):
    ss, data = tiny_setup()
    s = sched([{"algorithm": "bc", "budget": {"frames": 64}}, {"algorithm": "gail", "budget": {"frames": 240}}])
    cfg = tiny_cfg(checkpoint_every_updates=2)
    full = run_schedule(s, ss, data, cfg, seed=3)
    again = run_schedule(s, ss, data, cfg, seed=3)
    assert same(weights(full.model), weights(again.model))
    logged = [r for r in full.history if r.get("algorithm", "gail") == "gail" and "d_loss" in r]
    assert logged and all({"d_expert", "d_policy", "gail_reward", "episodes"} <= set(r) for r in logged)
    ck = tmp_path / "resume.pt"
    from pipeline.nav.train import Interrupted
    with pytest.raises(Interrupted):
        run_schedule(s, ss, data, cfg, seed=3, resume_path=ck, interrupt_after_updates=6)
    done = run_schedule(s, ss, data, cfg, seed=3, resume_path=ck)
    assert done.resumed and same(weights(done.model), weights(full.model))


def test_gail_without_the_experts_samples_is_refused_naming_the_scene():
    ss, data = tiny_setup()
    cfg = tiny_cfg()
    gen = torch.Generator().manual_seed(0)
    model = SiameseActorCritic(ss.feature_dim, ss.names, cfg.hidden, generator=gen)
    with pytest.raises(ValueError, match="expert's samples of scene corridor"):
        GAIL(model, ss, data[:1], cfg.drl, GAILConfig(), cfg.env, gen)
