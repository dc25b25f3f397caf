"""The exact shortcut equals the plain forward, in values and in gradients."""

import math

import torch

from pipeline.nav.env import NavScene, SceneSet
from pipeline.nav.model import SiameseActorCritic, contiguous_groups
from tests.nav.conftest import corridor_scene, grid_scene


def _setup(dim=24, hidden=32):
    ss = SceneSet([NavScene.from_scene(grid_scene(dim=dim), [0, 5, 7]),
                   NavScene.from_scene(corridor_scene(dim=dim, seed=1), [4])])
    g = torch.Generator().manual_seed(3)
    model = SiameseActorCritic(dim, ss.names, hidden, generator=g)
    hist = torch.randint(0, ss.num_states, (40, 4), generator=g)
    tgt = torch.randint(0, ss.num_states, (40,), generator=g)
    scene = torch.tensor([0] * 25 + [1] * 15)
    return ss, model, hist, tgt, scene


def _grads(model, loss):
    model.zero_grad()
    loss.backward()
    return {k: p.grad.clone() for k, p in model.named_parameters() if p.grad is not None}


def test_shortcut_forward_and_backward_equal_reference():
    ss, model, hist, tgt, scene = _setup()
    lr, vr = model.reference(ss.features, hist, tgt, scene)
    gr = _grads(model, lr.square().sum() + vr.sum())
    for trunk in ("tables", "sparse"):
        if trunk == "tables":
            z = model.trunk(model.tables(ss.features), hist, tgt)
        else:
            z = model.trunk_sparse(ss.features, hist, tgt)
        lg, v = model.heads_forward(z, contiguous_groups(scene))
        assert torch.allclose(lg, lr, atol=1e-5) and torch.allclose(v, vr, atol=1e-5)
        gs = _grads(model, lg.square().sum() + v.sum())
        assert gs.keys() == gr.keys()
        for k in gr:
            assert torch.allclose(gs[k], gr[k], atol=1e-5, rtol=1e-4), k


def test_init_uniform_bounds_and_seeded():
    _, model, *_ = _setup(dim=24, hidden=32)
    w = model.siamese.weight
    assert w.abs().max() <= 1 / math.sqrt(4 * 24) and w.abs().max() > 0.9 / math.sqrt(4 * 24)
    assert model.heads[0].fc.weight.abs().max() <= 1 / math.sqrt(32)
    a = SiameseActorCritic(8, ["x"], 16, generator=torch.Generator().manual_seed(1))
    b = SiameseActorCritic(8, ["x"], 16, generator=torch.Generator().manual_seed(1))
    for p, q in zip(a.parameters(), b.parameters()):
        assert torch.equal(p, q)
    assert len(model.heads) == 2 and model.heads[1].policy.out_features == 4


def test_bfloat16_precision_is_close_to_float32_and_keeps_float32_weights():
    ss, model, hist, tgt, scene = _setup(dim=64, hidden=32)
    groups = contiguous_groups(scene)
    ref, vref = model.heads_forward(model.trunk(model.tables(ss.features), hist, tgt), groups)
    g32 = _grads(model, ref.square().sum() + vref.sum())
    model.matmul_dtype = torch.bfloat16
    for trunk in ("tables", "sparse"):
        with model.precision():
            z = model.trunk(model.tables(ss.features), hist, tgt) if trunk == "tables" else \
                model.trunk_sparse(ss.features, hist, tgt)
            lg, v = model.heads_forward(z, groups)
        assert lg.dtype == torch.bfloat16
        lg, v = lg.float(), v.float()
        assert not torch.equal(lg, ref)
        assert torch.allclose(lg, ref, rtol=2e-2, atol=2e-2) and torch.allclose(v, vref, rtol=2e-2, atol=2e-2)
        g16 = _grads(model, lg.square().sum() + v.sum())
        for k in g32:
            # bfloat16 keeps 8 bits of mantissa: a weight gradient summed over many states keeps its
            # direction (cosine > 0.99 here) with ~10% error in norm, far below the policy gradient's noise
            assert g16[k].dtype == torch.float32
            cos = float(torch.nn.functional.cosine_similarity(g16[k].flatten(), g32[k].flatten(), dim=0))
            assert cos > 0.99, (trunk, k, cos)
    assert all(p.dtype == torch.float32 for p in model.parameters())


def test_importing_the_network_turns_on_mkls_reproducible_mode_before_its_first_matmul():
    """MKL reads MKL_CBWR at its first call; the network's module sets it on import (after torch is
    imported, before any matmul), so the trainer's matmuls take one summation order in every run."""
    import os
    import subprocess
    import sys

    probe = (
        "import ctypes, os, torch\n"
        "lib = ctypes.CDLL(os.path.join(os.path.dirname(torch.__file__), 'lib', 'libtorch_cpu.so'))\n"
        "get = getattr(lib, 'mkl_serv_cbwr_get', None)\n"
        "import pipeline.nav.model\n"
        "a = torch.randn(64, 64); a @ a\n"
        "print(os.environ.get('MKL_CBWR'), get(ctypes.c_int(1)) if get and torch.backends.mkl.is_available() else 'n/a')\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "MKL_CBWR"}
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True).stdout.split()
    assert out[0] == "AUTO"
    if out[1] != "n/a":  # a PyTorch built with MKL: its branch is 2 (MKL_CBWR_AUTO), not 1 (off)
        assert out[1] == "2", out
