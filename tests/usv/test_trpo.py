import numpy as np
import pytest
import torch

from pipeline.usv.algorithms import fisher, trpo
from pipeline.usv.env import END_COLLISION, END_GOAL, END_NONE
from pipeline.usv.policy import Actor


def test_conjugate_gradient_solves_random_spd_system():
    g = torch.Generator().manual_seed(0)
    a = torch.randn(20, 20, generator=g, dtype=torch.float64)
    A = a @ a.T + 0.5 * torch.eye(20, dtype=torch.float64)
    b = torch.randn(20, generator=g, dtype=torch.float64)
    x = fisher.conjugate_gradient(lambda v: A @ v, b, iters=60, tol=1e-20)
    assert torch.allclose(x, torch.linalg.solve(A, b), atol=1e-8)


@pytest.mark.parametrize("action_type", ["gaussian", "categorical"])
def test_fisher_vector_product_equals_kl_hessian(action_type):
    """J^T M J / B (forward+reverse mode) must equal the double-backprop Hessian of the mean KL."""
    torch.manual_seed(0)
    actor = Actor(81 + 3, 9, action_type).double()  # 9x9 radar: the conv path is exercised too
    obs = torch.rand(6, 84, dtype=torch.float64)
    params = list(actor.parameters())
    n = sum(p.numel() for p in params)
    v = torch.randn(n, dtype=torch.float64)
    with torch.no_grad():
        old = actor.dist(obs)
    kl = torch.distributions.kl_divergence(old, actor.dist(obs)).mean()
    grad = torch.cat([t.reshape(-1) for t in torch.autograd.grad(kl, params, create_graph=True)])
    hv = torch.cat([t.reshape(-1) for t in torch.autograd.grad(grad @ v, params)])
    fv = fisher.fisher_vector_product(actor, obs, damping=0.0)(v)
    assert torch.allclose(fv, hv, atol=1e-9, rtol=1e-6)


def test_log_std_is_a_trust_region_parameter():
    actor = Actor(6, None, "gaussian")
    names = [k for k, p in actor.named_parameters() if p.requires_grad]
    assert "log_std" in names
    torch.manual_seed(1)
    obs = torch.randn(256, 6)
    acts = torch.randn(256) * 2.0  # wide actions: advantage favours a larger std
    adv = acts.abs() - acts.abs().mean()
    before = actor.log_std.item()
    info = trpo.trpo_step(actor, obs, acts, adv, trpo.TRPOConfig(max_kl=0.01))
    assert info["accepted"] and actor.log_std.item() > before


@pytest.mark.parametrize("max_kl", [0.01, 1e-4])
def test_step_respects_kl_bound_or_reverts(max_kl):
    torch.manual_seed(0)
    actor = Actor(6, None, "categorical")
    obs = torch.randn(512, 6)
    acts = torch.randint(0, 40, (512,))
    adv = torch.randn(512)
    before = [p.detach().clone() for p in actor.parameters()]
    with torch.no_grad():
        old = actor.dist(obs)
    info = trpo.trpo_step(actor, obs, acts, adv, trpo.TRPOConfig(max_kl=max_kl))
    with torch.no_grad():
        kl = torch.distributions.kl_divergence(old, actor.dist(obs)).mean().item()
    if info["accepted"]:
        assert kl <= max_kl * (1 + 1e-6) and info["improvement"] > 0
    else:
        assert all(torch.equal(a, b) for a, b in zip(before, actor.parameters()))


def test_failed_line_search_restores_parameters():
    torch.manual_seed(0)
    actor = Actor(6, None, "gaussian")
    obs = torch.randn(64, 6)
    acts = torch.randn(64)
    before = [p.detach().clone() for p in actor.parameters()]
    # zero advantages: no candidate can improve the surrogate, so every candidate is rejected
    info = trpo.trpo_step(actor, obs, acts, torch.zeros(64), trpo.TRPOConfig(line_search_steps=3))
    assert not info["accepted"]
    assert all(torch.equal(a, b) for a, b in zip(before, actor.parameters()))


def test_gae_by_hand():
    # one env, 3 steps, reward 1 only at the last step, which terminates; V = 0.5 everywhere.
    r = np.array([[0.0], [0.0], [1.0]])
    v = np.full((3, 1), 0.5)
    nv = np.array([[0.5], [0.5], [0.0]])  # terminal bootstrap 0
    done = np.array([[0.0], [0.0], [1.0]])
    adv, ret = trpo.compute_gae(r, v, nv, done, gamma=0.9, lam=0.8)
    d2 = 1.0 - 0.5
    d1 = 0.9 * 0.5 - 0.5
    d0 = 0.9 * 0.5 - 0.5
    a2 = d2
    a1 = d1 + 0.72 * a2
    a0 = d0 + 0.72 * a1
    assert adv[:, 0] == pytest.approx([a0, a1, a2])
    assert ret[:, 0] == pytest.approx([a0 + 0.5, a1 + 0.5, a2 + 0.5])
    # lambda = 1: the return is the discounted sum 0.81, 0.9, 1
    _, ret1 = trpo.compute_gae(r, v, nv, done, gamma=0.9, lam=1.0)
    assert ret1[:, 0] == pytest.approx([0.81, 0.9, 1.0])


def test_truncation_bootstraps_but_cuts_the_trace():
    r = np.array([[1.0], [1.0]])
    v = np.array([[0.0], [0.0]])
    nv = np.array([[7.0], [10.0]])  # step 0 truncated with V(last state)=7; step 1 continues
    done = np.array([[1.0], [0.0]])
    adv, _ = trpo.compute_gae(r, v, nv, done, gamma=0.5, lam=1.0)
    assert adv[:, 0] == pytest.approx([1 + 0.5 * 7, 1 + 0.5 * 10])


def test_absorbing_values():
    end = np.array([[END_GOAL, END_COLLISION, END_NONE]])
    term = np.array([[True, True, False]])
    v = trpo.absorbing_values(end, term, r_goal=0.0, r_fail=-3.0, gamma=0.99)
    assert v[0] == pytest.approx([0.0, -300.0, 0.0])
