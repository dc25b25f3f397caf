"""Behavioural cloning of the shortest-path expert, on the same network (policy head only).

Ties: the expert's set O(s, g) often holds two optimal actions (e.g. turn left or right to face
backwards). We score a sample by the probability of choosing *any* optimal action::

    loss = -log sum_{a in O} pi(a | s, g) = logsumexp(logits) - logsumexp(logits[O])

Why this and not cross-entropy against the uniform distribution over O: every action in O
leads along a shortest path, so a policy that puts all its mass on one of them is as good as
the expert; the uniform target would penalise it (its minimum is at the uniform split) and pull
the policy towards indecision between equivalent moves, which in a 4-frame-history agent is a
source of dithering. With one optimal action both losses are the ordinary cross-entropy.
The reported accuracy is the fraction of samples whose argmax action is in O.

Minibatches hold samples of one scene (its head applies to the whole batch); within an epoch
each scene's samples are permuted and cut into batches, and the batch order is shuffled, so an
epoch visits every sample once. Budget frames count samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Sequence

import numpy as np
import torch

from pipeline.nav.datasets import BCDataset, Form
from pipeline.nav.env import SceneSet
from pipeline.nav.model import SiameseActorCritic
from pipeline.nav.optim import OptimizerName, RMSPropConfig, make_optimizer, optimizer_step
from pipeline.scenes.graph import unpack_mask


@dataclass(frozen=True)
class BCConfig:
    RANGES: ClassVar[dict[str, str]] = {"batch_size": ">=1", "lr": ">0", "grad_clip_norm": ">=0"}
    """the range of each number (:func:`pipeline.common.params.check_range`)"""
    batch_size: int = 1024
    """samples per minibatch (one scene per minibatch)"""
    lr: float = 1e-3
    """initial learning rate"""
    anneal_lr: bool = True
    """anneal lr linearly to 0 over the phase's budget, as in DRL"""
    forms: tuple[Form, ...] = ("current", "path")
    """history forms used (datasets.FORMS); Kim uses both"""
    grad_clip_norm: float = 40.0
    """global gradient-norm clip; 0 disables"""
    optimizer: OptimizerName = "adam"
    """'adam' (torch Adam) or 'rmsprop' (the DRL phase's Zhu RMSProp, see ``rmsprop``)"""
    rmsprop: RMSPropConfig = RMSPropConfig()


def optimal_set_loss(logits: torch.Tensor, optimal: torch.Tensor) -> torch.Tensor:
    """Mean of ``-log sum_{a in O} softmax(logits)_a``; ``optimal`` (B, 4) bool, each row non-empty."""
    masked = logits.masked_fill(~optimal, float("-inf"))
    return (torch.logsumexp(logits, 1) - torch.logsumexp(masked, 1)).mean()


class BC:
    """One IL phase's state: the data (global state ids), epoch plan and optimizer."""

    def __init__(self, model: SiameseActorCritic, scenes: SceneSet, data: Sequence[BCDataset], cfg: BCConfig,
                 rng: np.random.Generator) -> None:
        self.model, self.scenes, self.cfg, self.rng = model, scenes, cfg, rng
        by_name = {d.scene: d for d in data}
        self.hist, self.target, self.optimal = [], [], []
        for i, name in enumerate(scenes.names):
            if name not in by_name:
                raise ValueError(f"no BC dataset for scene {name}; have: {', '.join(sorted(by_name)) or 'none'}")
            d = by_name[name].select_forms(list(cfg.forms))
            off = int(scenes.offsets[i])
            self.hist.append(torch.from_numpy(d.history.astype(np.int64) + off))
            self.target.append(torch.from_numpy(d.target.astype(np.int64) + off))
            self.optimal.append(torch.from_numpy(unpack_mask(d.optimal)))
        self.opt = make_optimizer(model.parameters(), cfg.optimizer, cfg.rmsprop, 1e-8, "train.bc")
        self.plan: np.ndarray = np.zeros((0, 3), np.int64)  # rows (scene, start, stop) into perms
        self.perms: list[np.ndarray] = []
        self.pos = 0
        self.epoch = 0

    def _new_epoch(self) -> None:
        b = self.cfg.batch_size
        self.perms = [self.rng.permutation(len(t)) for t in self.target]
        rows = [(i, s, min(s + b, len(p))) for i, p in enumerate(self.perms) for s in range(0, len(p), b)]
        plan = np.array(rows, np.int64).reshape(-1, 3)
        self.plan = plan[self.rng.permutation(len(plan))]
        self.pos = 0
        self.epoch += 1

    def update(self, lr: float) -> dict[str, Any]:
        if self.pos >= len(self.plan):
            self._new_epoch()
        scene, start, stop = (int(x) for x in self.plan[self.pos])
        self.pos += 1
        idx = torch.from_numpy(self.perms[scene][start:stop])
        hist, tgt, opt = self.hist[scene][idx], self.target[scene][idx], self.optimal[scene][idx]
        with self.model.precision():
            logits, _ = self.model.heads[scene](self.model.trunk_sparse(self.scenes.features, hist, tgt))
        logits = logits.float()
        loss = optimal_set_loss(logits, opt)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        if self.cfg.grad_clip_norm > 0:
            torch.nn.utils.clip_grad_norm_(self.model.parameters(), self.cfg.grad_clip_norm)
        optimizer_step(self.opt, lr)
        acc = float(opt.gather(1, logits.argmax(1, keepdim=True)).float().mean())
        return {"frames": stop - start, "loss": float(loss.detach()), "accuracy": acc, "lr": lr, "epoch": self.epoch}

    def state_dict(self) -> dict[str, Any]:
        return {"optimizer": self.opt.state_dict(), "plan": self.plan.copy(), "perms": [p.copy() for p in self.perms],
                "pos": self.pos, "epoch": self.epoch}

    def load_state_dict(self, sd: dict[str, Any]) -> None:
        self.opt.load_state_dict(sd["optimizer"])
        self.plan, self.perms, self.pos, self.epoch = sd["plan"], list(sd["perms"]), int(sd["pos"]), int(sd["epoch"])


@torch.no_grad()
def optimal_action_rate(model: SiameseActorCritic, scenes: SceneSet, data: BCDataset, scene: int) -> float:
    """Fraction of ``data``'s samples whose greedy action is optimal."""
    off = int(scenes.offsets[scene])
    hist = torch.from_numpy(data.history.astype(np.int64) + off)
    tgt = torch.from_numpy(data.target.astype(np.int64) + off)
    z = model.trunk_sparse(scenes.features, hist, tgt)
    logits, _ = model.heads[scene](z)
    opt = torch.from_numpy(unpack_mask(data.optimal))
    return float(opt.gather(1, logits.argmax(1, keepdim=True)).float().mean())
