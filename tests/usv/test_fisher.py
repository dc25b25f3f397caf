"""The two forms of TRPO's natural-gradient direction, and the patch-matmul convolution."""

import copy

import pytest
import torch
from torch import nn

from pipeline.usv.algorithms import fisher, trpo
from pipeline.usv.env import SetupError
from pipeline.usv.policy import Actor, PatchConv2d

# (obs_dim, radar_size): a 9x9 radar image (conv path) and the positional variant (linear only)
SHAPES = [(81 + 3, 9), (6, None)]


def _actor(obs_dim, radar, action_type="gaussian", seed=0):
    torch.manual_seed(seed)
    actor = Actor(obs_dim, radar, action_type).double()
    with torch.no_grad():  # a non-trivial head, so every layer's per-sample gradient is non-zero
        actor.head.weight.normal_()
    return actor


def _policy_gradient(actor, obs, seed=1):
    gen = torch.Generator().manual_seed(seed)
    out = actor(obs)
    surr = (out[:, 0] * torch.randn(len(obs), generator=gen, dtype=obs.dtype)).mean() + 0.1 * out[:, 1].mean()
    return torch.cat([t.reshape(-1) for t in torch.autograd.grad(surr, list(actor.parameters()))])


@pytest.mark.parametrize("obs_dim,radar", SHAPES)
def test_layer_factors_equal_the_per_sample_jacobian(obs_dim, radar):
    """U v, U U^T and U^T w from the per-layer factors equal those of the explicit Jacobian."""
    actor = _actor(obs_dim, radar)
    obs = torch.rand(12, obs_dim, dtype=torch.float64)
    params = list(actor.parameters())
    rows = []
    for i in range(len(obs)):
        grads = torch.autograd.grad(actor(obs[i:i + 1])[0, 0], params, allow_unused=True)
        rows.append(torch.cat([(g if g is not None else torch.zeros_like(p)).reshape(-1)
                               for g, p in zip(grads, params)]))
    jac = torch.stack(rows)  # (B, P): per-sample gradients of the mean
    layers, _ = fisher._mean_rows(actor, obs)
    index = {id(p): k for k, p in enumerate(params)}
    v = torch.randn(jac.shape[1], dtype=torch.float64)
    parts = [t.view_as(p) for t, p in zip(torch.split(v, [p.numel() for p in params]), params)]
    uv = sum(layer.dot([parts[index[id(p)]] for p in layer.params]) for layer in layers)
    assert torch.allclose(uv, jac @ v, rtol=1e-10, atol=1e-12)
    gram = sum(layer.gram() for layer in layers)
    assert torch.allclose(gram, jac @ jac.T, rtol=1e-10, atol=1e-12)
    w = torch.randn(len(obs), dtype=torch.float64)
    step = [torch.zeros_like(p) for p in params]
    for layer in layers:
        for p, t in zip(layer.params, layer.combine(w)):
            step[index[id(p)]] += t
    assert torch.allclose(torch.cat([s.reshape(-1) for s in step]), jac.T @ w, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("obs_dim,radar", SHAPES)
def test_low_rank_cg_equals_plain_cg(obs_dim, radar):
    """Same CG recursion in other coordinates: the direction and s^T F s agree with jvp/vjp CG.

    Over the first iterations they agree to rounding. Later both runs, each in float64, drift
    apart as CG loses orthogonality on this ill-conditioned Fisher (relative 1e-4 to 1e-3 by
    iteration 10), so there the test compares how well each solves the system instead.
    """
    actor = _actor(obs_dim, radar)
    obs = torch.rand(40, obs_dim, dtype=torch.float64)
    g = _policy_gradient(actor, obs)
    assert fisher.low_rank_applies(actor)
    s_ref, shs_ref = fisher.natural_direction(actor, obs, g, 0.1, 4, "generic")
    s, shs = fisher.natural_direction(actor, obs, g, 0.1, 4, "auto")
    assert (s - s_ref).norm() / s_ref.norm() < 1e-9
    assert shs == pytest.approx(shs_ref, rel=1e-9)
    # float32, the precision the pipeline trains in
    s32, _ = fisher.natural_direction(copy.deepcopy(actor).float(), obs.float(), g.float(), 0.1, 4, "auto")
    assert (s32.double() - s_ref).norm() / s_ref.norm() < 1e-4
    fvp = fisher.fisher_vector_product(actor, obs, 0.1)
    residual = {form: float((fvp(fisher.natural_direction(actor, obs, g, 0.1, 10, form)[0]) - g).norm() / g.norm())
                for form in ("generic", "auto")}
    assert residual["auto"] < 1.5 * residual["generic"] and residual["generic"] < 0.5


def test_cg_with_a_gram_inner_product_solves_the_system():
    """CG with dot(x, y) = x^T G y solves A x = b for A self-adjoint and positive in that product."""
    gen = torch.Generator().manual_seed(0)
    m = torch.randn(8, 8, generator=gen, dtype=torch.float64)
    gram = m @ m.T + torch.eye(8, dtype=torch.float64)
    s = torch.randn(8, 8, generator=gen, dtype=torch.float64)
    a = torch.linalg.solve(gram, s @ s.T + 0.5 * torch.eye(8, dtype=torch.float64))  # G^-1 S
    b = torch.randn(8, generator=gen, dtype=torch.float64)
    x = fisher.conjugate_gradient(lambda v: a @ v, b, iters=30, tol=1e-24, dot=lambda u, v: u @ (gram @ v))
    assert torch.allclose(x, torch.linalg.solve(a, b), atol=1e-8)


def test_low_rank_form_is_used_only_where_it_is_exact():
    assert fisher.low_rank_applies(Actor(84, 9, "gaussian"))
    assert fisher.low_rank_applies(Actor(6, None, "gaussian"))
    assert not fisher.low_rank_applies(Actor(84, 9, "categorical"))  # 40 logits: M is not diagonal
    odd = _actor(84, 9)
    odd.trunk.conv[0] = nn.Conv2d(1, 10, 7, 4).double()  # a layer without per-sample factors
    assert not fisher.low_rank_applies(odd)
    obs = torch.rand(20, 84, dtype=torch.float64)
    g = _policy_gradient(odd, obs)
    s_auto, _ = fisher.natural_direction(odd, obs, g, 0.1, 10, "auto")
    s_gen, _ = fisher.natural_direction(odd, obs, g, 0.1, 10, "generic")
    assert torch.equal(s_auto, s_gen)  # fell back to the generic products


def test_trpo_steps_of_both_forms_agree():
    actor = _actor(84, 9)
    obs = torch.rand(256, 84, dtype=torch.float64)
    gen = torch.Generator().manual_seed(3)
    acts = torch.randn(256, generator=gen, dtype=torch.float64)
    adv = torch.randn(256, generator=gen, dtype=torch.float64)
    a1, a2 = copy.deepcopy(actor), copy.deepcopy(actor)
    i1 = trpo.trpo_step(a1, obs, acts, adv, trpo.TRPOConfig(fisher_form="generic", cg_iters=4))
    i2 = trpo.trpo_step(a2, obs, acts, adv, trpo.TRPOConfig(fisher_form="auto", cg_iters=4))
    assert i1["accepted"] and i2["accepted"] and i1["backtracks"] == i2["backtracks"]
    assert i2["kl"] == pytest.approx(i1["kl"], rel=1e-8)
    for p1, p2, p0 in zip(a1.parameters(), a2.parameters(), actor.parameters()):
        assert torch.allclose(p2 - p0, p1 - p0, rtol=1e-7, atol=1e-12)


def test_unknown_fisher_form_is_rejected_by_name():
    with pytest.raises(SetupError, match="fisher_form='exact'.*auto, generic"):
        trpo.TRPOConfig(fisher_form="exact")


@pytest.mark.parametrize("cin,k,s,h,w", [(1, 7, 4, 32, 32), (3, 5, 2, 17, 19)])
def test_patch_conv_equals_conv2d_with_gradients(cin, k, s, h, w):
    torch.manual_seed(0)
    conv = PatchConv2d(cin, 4, k, s).double()
    x = torch.rand(5, cin, h, w, dtype=torch.float64)
    y = conv(x)
    ref = torch.nn.functional.conv2d(x, conv.weight, conv.bias, s)
    assert y.shape == ref.shape and torch.allclose(y, ref, atol=1e-12)
    cot = torch.randn_like(y)
    g = torch.autograd.grad((y * cot).sum(), [conv.weight, conv.bias])
    g_ref = torch.autograd.grad((ref * cot).sum(), [conv.weight, conv.bias])
    assert all(torch.allclose(a, b, atol=1e-10) for a, b in zip(g, g_ref))
