"""Behavioural cloning for the USV: the baseline GAIL is normally compared with (Ho & Ermon 2016).

The same 35 demonstrations and the same policy networks as GAIL, trained by supervised learning
on the expert's (observation, action) pairs, without the simulator:

* Gaussian policies: the negative log-likelihood of the expert's raw action
  ``z = degrees / 30`` under N(mean(x), std), std being the policy's learnt log-std parameter;
* categorical policies: cross-entropy against the expert's bin (of the 40 bins of 1.5 degrees).

Minibatches of ``batch_size`` pairs are drawn epoch by epoch (a permutation per epoch) from a
seeded generator; the budget ``train.total_steps.bc`` counts minibatch updates. Adam.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np
import torch

from pipeline.usv.env import MAX_ADJUST_DEG, SetupError, degrees_to_bin


@dataclasses.dataclass(frozen=True)
class BCConfig:
    RANGES: ClassVar[dict[str, str]] = {"batch_size": ">=1", "lr": ">0", "log_every": ">=1"}
    """the range of each number (:func:`pipeline.common.params.check_range`)"""
    batch_size: int = 256
    """expert pairs per minibatch"""
    lr: float = 1e-3
    """Adam's learning rate"""
    log_every: int = 50
    """one log record per this many updates"""



def targets(actions_deg: np.ndarray, action_type: str) -> torch.Tensor:
    """What the policy should emit for the expert's heading adjustments (degrees)."""
    if action_type == "categorical":
        return torch.as_tensor(degrees_to_bin(actions_deg), dtype=torch.int64)
    return torch.as_tensor(np.clip(actions_deg / MAX_ADJUST_DEG, -1.0, 1.0), dtype=torch.float32)


def loss(actor, obs: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Mean negative log-likelihood of the expert's actions (cross-entropy for bins)."""
    return -actor.dist(obs).log_prob(target).mean()


def learn(actor, obs: np.ndarray, actions_deg: np.ndarray, action_type: str, cfg: BCConfig, updates: int,
          gen: torch.Generator, progress=None) -> list[dict]:
    """``updates`` minibatch steps; one record per ``cfg.log_every`` (and the last): updates,
    loss, and the share of pairs the policy's mode reproduces (the bin, or within 1.5 degrees)."""
    if updates < 1:
        raise SetupError(f"usv.train.total_steps.bc: {updates}; expected >= 1 update")
    x = torch.as_tensor(obs, dtype=torch.float32)
    y = targets(np.asarray(actions_deg, dtype=np.float64), action_type)
    opt = torch.optim.Adam(actor.parameters(), lr=cfg.lr)
    n, b = len(y), min(cfg.batch_size, len(y))
    perm, pos, log = torch.randperm(n, generator=gen), 0, []
    for step in range(1, updates + 1):
        if pos + b > n:
            perm, pos = torch.randperm(n, generator=gen), 0
        idx = perm[pos:pos + b]
        pos += b
        value = loss(actor, x[idx], y[idx])
        opt.zero_grad(set_to_none=True)
        value.backward()
        opt.step()
        if step % cfg.log_every == 0 or step == updates:
            with torch.no_grad():
                mode = actor.mode(x)
                hit = (mode == y) if action_type == "categorical" else (mode - y).abs() * MAX_ADJUST_DEG <= 1.5
            rec = {"steps": step, "loss": float(value.detach()), "match": float(hit.float().mean())}
            log.append(rec)
            if progress is not None:
                progress(rec)
    return log
