"""Zhu et al.'s deep siamese actor-critic, with the exact first-layer shortcut.

Architecture (ICRA 2017; Kim's IL model is the same network, policy head only)::

    history f_a f_b f_c f_d (4 x D) --FC 4D->512, ReLU--+
                                                        +-- concat 1024 --FC 1024->512, ReLU--+
    target  f_g f_g f_g f_g (4 x D) --same FC, ReLU-----+                                     |
                                         scene head s: FC 512->512, ReLU -> policy 512->4, value 512->1

Every weight and bias is initialised uniform in +-1/sqrt(fan_in), as in the original code.

The shortcut (almost all of the network's arithmetic is its first layer): the siamese layer is linear in features that
never change, ``W [f_a; f_b; f_c; f_d] = sum_k W_k f_k``. :meth:`SiameseActorCritic.tables`
computes ``P[s, k] = W_k f_s`` for every state and slot once (one (N, D) x (D, 4*512) matmul),
and the tiled target's pre-activation ``sum_k P[g, k]``. A frame is then a gather-and-add of 4
rows; autograd's backward of the gather sums the gradient per (state, slot), so the gradient of
W costs one more (N x D x 2048) matmul per update, whatever the batch. The target half of the
fusion layer depends only on the target, so it is tabulated per state as well.

:meth:`reference` is the plain per-frame forward (concatenate features, multiply); tests check
that both agree to ~1e-5.

The model file (``model.pt``, :func:`save_model` / :func:`load_model`) lives here, beside the
network, so that the stages that only read a model (evaluation, the generalisation study) depend
on the network's code and not on the trainers'.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import torch
from torch import nn

# Reproducible float32 matmuls. MKL (PyTorch's BLAS on x86) may otherwise take another summation
# order in some runs of the same code on the same machine: a DRL unit trained while another
# training process shared the 2 cores began with loss 0.06360 where about 20 other runs gave
# 0.06331, and one unit of A2C turned that into another network (training-target ratio 5.7
# against 10.6). ``MKL_CBWR=AUTO`` is MKL's conditional numerical reproducibility on the CPU's own
# code path; MKL reads it at its first call, so it is set when the network's module is imported,
# before any of its matmuls (a value already in the environment is kept). Measured at no cost in
# speed: 30 DRL updates took 23.5-24.6 s with it and 25.6-26.8 s without.
os.environ.setdefault("MKL_CBWR", "AUTO")

NUM_ACTIONS = 4
HISTORY = 4


def uniform_linear(fan_in: int, fan_out: int) -> nn.Linear:
    layer = nn.Linear(fan_in, fan_out)
    bound = 1.0 / math.sqrt(fan_in)
    nn.init.uniform_(layer.weight, -bound, bound)
    nn.init.uniform_(layer.bias, -bound, bound)
    return layer


class SceneHead(nn.Module):
    """One scene's layers: FC 512->512 ReLU, then policy logits (4) and value (1)."""

    def __init__(self, hidden: int) -> None:
        super().__init__()
        self.fc = uniform_linear(hidden, hidden)
        self.policy = uniform_linear(hidden, NUM_ACTIONS)
        self.value = uniform_linear(hidden, 1)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = torch.relu(self.fc(x))
        return self.policy(h), self.value(h).squeeze(-1)


@dataclass
class Tables:
    """Per-state tables of one update: ``p`` (N*4, H) rows ``s*4+k`` = W_k f_s; ``target`` (N, H)
    = the target half of the fusion layer's pre-activation for target state s (bias included)."""

    p: torch.Tensor
    target: torch.Tensor

    def detach(self) -> "Tables":
        return Tables(self.p.detach(), self.target.detach())


class SiameseActorCritic(nn.Module):
    """The network. ``scene_names`` fixes the order of the per-scene heads."""

    def __init__(self, feature_dim: int, scene_names: Sequence[str], hidden: int = 512,
                 generator: torch.Generator | None = None) -> None:
        super().__init__()
        self.feature_dim = int(feature_dim)
        self.hidden = int(hidden)
        # Precision of the matmuls inside :meth:`precision` (set by the trainer; evaluation keeps
        # float32). Weights, gradients and optimizer state are float32 either way.
        self.matmul_dtype = torch.float32
        self.scene_names = list(scene_names)
        if generator is not None:
            # Initialise under a private global-RNG fork so that the caller's generator decides it.
            seed = int(torch.randint(0, 2**62, (1,), generator=generator))
            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(seed)
                self._build()
        else:
            self._build()

    def _build(self) -> None:
        d, h = self.feature_dim, self.hidden
        self.siamese = uniform_linear(HISTORY * d, h)
        self.fusion = uniform_linear(2 * h, h)
        self.heads = nn.ModuleList(SceneHead(h) for _ in self.scene_names)

    # -- the shortcut ---------------------------------------------------------------------------
    def tables(self, features: torch.Tensor) -> Tables:
        """P for every state of ``features`` (N, D) and the fusion layer's target table."""
        n, d, h = features.shape[0], self.feature_dim, self.hidden
        w = self.siamese.weight.view(h, HISTORY, d).transpose(0, 1).reshape(HISTORY * h, d)  # rows k*h+j
        p = features @ w.t()  # (N, 4h), column k*h + j = (W_k f_s)_j
        p4 = p.view(n, HISTORY, h)
        tgt = torch.relu(p4.sum(1) + self.siamese.bias)  # tiled target: sum_k W_k f_g
        w_t = self.fusion.weight[:, h:]
        target = tgt @ w_t.t() + self.fusion.bias
        return Tables(p=p.view(n * HISTORY, h), target=target)

    def precision(self) -> contextlib.AbstractContextManager:
        """Mixed precision for training passes: with :attr:`matmul_dtype` bfloat16, matmuls and
        linear layers run on the CPU's AMX / AVX512-BF16 units (float32 accumulation; about 6x
        float32 on this machine's GEMMs) while softmax, losses and all parameters stay float32."""
        if self.matmul_dtype == torch.float32:
            return contextlib.nullcontext()
        return torch.autocast("cpu", dtype=self.matmul_dtype)

    def trunk(self, tables: Tables, history: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """Fusion-layer output (B, H) for histories (B, 4) and targets (B,) of state indices."""
        return self.trunk_combine(tables, self.trunk_state(tables, history), target)

    def trunk_state(self, tables: Tables, history: torch.Tensor) -> torch.Tensor:
        """The history's half of the fusion layer's pre-activation (B, H): it does not depend on
        the target, so frozen-weight evaluation computes it once per history for all targets."""
        h = self.hidden
        slots = torch.arange(HISTORY, device=history.device)
        idx = history * HISTORY + slots
        x = torch.nn.functional.embedding_bag(idx, tables.p, mode="sum")
        x = torch.relu(x + self.siamese.bias)
        return x @ self.fusion.weight[:, :h].t()

    def trunk_combine(self, tables: Tables, state_half: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """Fusion-layer output from :meth:`trunk_state` and the targets (B,)."""
        return torch.relu(state_half + tables.target.index_select(0, target))

    def trunk_sparse(self, features: torch.Tensor, history: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """Same as :meth:`trunk`, computing W_k f_s only for the (state, slot) pairs and targets
        that occur in this batch: for minibatches smaller than the state count (BC)."""
        d, h = self.feature_dim, self.hidden
        w = self.siamese.weight.view(h, HISTORY, d)
        x = self.siamese.bias
        for k in range(HISTORY):
            u, inv = torch.unique(history[:, k], return_inverse=True)
            x = x + (features.index_select(0, u) @ w[:, k, :].t()).index_select(0, inv)
        x = torch.relu(x)
        u, inv = torch.unique(target, return_inverse=True)
        g = torch.relu(features.index_select(0, u) @ w.sum(1).t() + self.siamese.bias)
        gt = (g @ self.fusion.weight[:, h:].t()).index_select(0, inv)
        return torch.relu(x @ self.fusion.weight[:, :h].t() + gt + self.fusion.bias)

    def heads_forward(self, z: torch.Tensor, groups: Sequence[tuple[int, slice]]) -> tuple[torch.Tensor, torch.Tensor]:
        """Apply scene heads to contiguous row groups ``(scene index, slice)`` covering ``z`` in
        order. The rows are cut by one ``split``, whose backward concatenates the groups'
        gradients; a slice per group makes autograd add one zero-filled z-sized gradient per group
        (measured: 2-4 % of a DRL update's time at 6 scenes x 2,560 frames, the same bits)."""
        sizes = [sl.stop - sl.start for _, sl in groups]
        starts = [sl.start for _, sl in groups]
        if starts != [0, *itertools.accumulate(sizes)][:-1] or sum(sizes) != z.shape[0]:
            raise ValueError(f"heads_forward: groups {[(s, sl.start, sl.stop) for s, sl in groups]} do not cover "
                             f"the {z.shape[0]} rows in order")
        logits, values = [], []
        for (scene, _), rows in zip(groups, z.split(sizes)):
            lg, v = self.heads[scene](rows)
            logits.append(lg)
            values.append(v)
        return torch.cat(logits), torch.cat(values)

    # -- the plain forward ----------------------------------------------------------------------
    def reference(self, features: torch.Tensor, history: torch.Tensor, target: torch.Tensor,
                  scene: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-frame forward as in the original code: concatenate 4 features, multiply."""
        b = history.shape[0]
        xs = features[history].reshape(b, -1)
        xg = features[target].repeat(1, HISTORY)
        hs = torch.relu(self.siamese(xs))
        hg = torch.relu(self.siamese(xg))
        z = torch.relu(self.fusion(torch.cat([hs, hg], dim=1)))
        logits = torch.empty(b, NUM_ACTIONS, dtype=z.dtype)
        values = torch.empty(b, dtype=z.dtype)
        for s in torch.unique(scene).tolist():
            m = scene == s
            lg, v = self.heads[s](z[m])
            logits[m] = lg
            values[m] = v
        return logits, values


def sample_actions(probs: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    """One categorical draw per row of ``probs`` by inverse CDF, one uniform per row (in
    ``probs``' dtype), scaled by each row's total so that a CDF that rounds below 1 is still drawn
    in proportion (the clamp only guards the top edge). Training, DAgger's rollouts and evaluation
    all draw with it."""
    u = torch.rand(probs.shape[0], 1, generator=generator, dtype=probs.dtype)
    cdf = probs.cumsum(dim=1)
    return (cdf < u * cdf[:, -1:]).sum(dim=1).clamp_max(probs.shape[1] - 1)


def contiguous_groups(scene: torch.Tensor) -> list[tuple[int, slice]]:
    """``[(scene, slice)]`` for a scene-index vector sorted into contiguous runs."""
    s = scene.tolist()
    groups, start = [], 0
    for i in range(1, len(s) + 1):
        if i == len(s) or s[i] != s[start]:
            groups.append((s[start], slice(start, i)))
            start = i
    return groups


# -- the model file -------------------------------------------------------------------------------
def save_model(path: str | os.PathLike, model: SiameseActorCritic, meta: dict[str, Any] | None = None) -> None:
    """The trained network as ``model.pt`` (written atomically): weights plus what rebuilding it
    needs, all tensors, numbers and text, so :func:`load_model` reads it weights-only."""
    from pipeline.common.io import save_torch

    save_torch(Path(path), {"state_dict": model.state_dict(), "feature_dim": model.feature_dim,
                            "hidden": model.hidden, "scene_names": model.scene_names, "meta": meta or {}})


def load_model(path: str | os.PathLike) -> SiameseActorCritic:
    """Rebuild a network saved by :func:`save_model` (for the evaluate stage); a file that is not
    one, or whose pickle would run code, is refused in one line naming it."""
    from pipeline.common.errors import InputError
    from pipeline.common.io import load_torch, reading_torch_file

    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such model file (train it first: dvc repro)")
    with reading_torch_file(path, "model saved by the train stage",
                            "rerun its train stage (dvc repro -f -s train@<schedule>-<seed>) or pull it again"):
        ck = load_torch(path)
        model = SiameseActorCritic(ck["feature_dim"], ck["scene_names"], ck["hidden"])
        model.load_state_dict(ck["state_dict"])
    return model  # float32 throughout: evaluation never uses the training precision
