"""Synchronous batched actor-critic: the A2C form of Zhu et al.'s A3C.

Zhu's A3C runs one thread per (scene, target); each collects ``t_max = 5`` steps and applies
one update. Here all B agents (many per scene, each with its own training target, redrawn at
every reset) step together and one update uses all ``B x t_max`` frames, so the first layer's
per-state tables (see :mod:`pipeline.nav.model`) are computed once per update and shared by the
rollout's forward passes *and* the loss: the rollout keeps its autograd graph, there is no
second forward.

Per update, for agent b and step t (frames are env steps: ``B`` per step, never updates)::

    R_t   = r_t + gamma * R_{t+1} * (1 - done_t),   R_T = V(s_T)  (0 past a terminal)
    A_t   = R_t - V(s_t)                             (V detached)
    loss  = mean_b sum_t [ -log pi(a_t|s_t) A_t  +  value_coef (R_t - V(s_t))^2  -  beta H(pi(.|s_t)) ]

Summing over t and averaging over agents gives each update the gradient scale of one A3C
worker's update. Like the original, an episode cut at the step cap counts as terminal (no
bootstrap), and an agent whose episode ends inside a rollout continues with a new episode.

The original's choices are flags (:class:`A2CConfig`) with its values as defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable

import torch
from torch import nn

from pipeline.nav.env import EnvConfig, NavEnv, SceneSet
from pipeline.nav.model import SiameseActorCritic, contiguous_groups


@dataclass(frozen=True)
class RMSPropConfig:
    decay: float = 0.99
    """running-average decay of the squared gradient (original 0.99)"""
    momentum: float = 0.0
    """momentum (original 0)"""
    epsilon: float = 0.1
    """added to the running average (original 0.1)"""
    eps_inside_sqrt: bool = True
    """original: g / sqrt(ms + eps); False gives torch's g / (sqrt(ms) + eps)"""
    init_square_avg: float = 1.0
    """initial running average (original 1.0; torch uses 0)"""


@dataclass(frozen=True)
class A2CConfig:
    num_envs_per_scene: int = 200
    """agents per scene stepping together (B = scenes x this)"""
    t_max: int = 5
    """rollout length per update (original 5)"""
    gamma: float = 0.99
    """discount (original 0.99)"""
    entropy_beta: float = 0.01
    """entropy bonus (original 0.01)"""
    value_coef: float = 0.5
    """weight of the squared value error"""
    lr: float = 7e-4
    """initial learning rate (original 7e-4)"""
    anneal_lr: bool = True
    """anneal lr linearly to 0 over the phase's budget (original)"""
    clip_reward: bool = True
    """clip training rewards to [-1, 1] (original); logged returns are never clipped"""
    grad_clip_norm: float = 40.0
    """global gradient-norm clip (original 40); 0 disables"""
    rmsprop: RMSPropConfig = RMSPropConfig()


class ZhuRMSProp(torch.optim.Optimizer):
    """The original code's RMSProp (TF RMSPropApplier): running average initialised to
    ``init_square_avg``, epsilon inside the square root. ``lr`` is passed per step."""

    def __init__(self, params: Iterable[nn.Parameter], cfg: RMSPropConfig) -> None:
        super().__init__(params, dict(lr=0.0))
        self.cfg = cfg

    @torch.no_grad()
    def step(self, lr: float) -> None:  # type: ignore[override]
        c = self.cfg
        for group in self.param_groups:
            for p in group["params"]:
                if p.grad is None:
                    continue
                st = self.state[p]
                if not st:
                    st["square_avg"] = torch.full_like(p, c.init_square_avg)
                    if c.momentum:
                        st["momentum"] = torch.zeros_like(p)
                ms = st["square_avg"]
                ms.mul_(c.decay).addcmul_(p.grad, p.grad, value=1 - c.decay)
                denom = (ms + c.epsilon).sqrt_() if c.eps_inside_sqrt else ms.sqrt().add_(c.epsilon)
                if c.momentum:
                    mom = st["momentum"]
                    mom.mul_(c.momentum).addcdiv_(p.grad, denom, value=lr)
                    p.sub_(mom)
                else:
                    p.addcdiv_(p.grad, denom, value=-lr)


# -- the math, as pure functions ---------------------------------------------------------------
def nstep_returns(rewards: torch.Tensor, dones: torch.Tensor, bootstrap: torch.Tensor, gamma: float) -> torch.Tensor:
    """(T, B) n-step returns; ``dones[t]`` cuts the return after step t (no bootstrap past it)."""
    out = torch.empty_like(rewards)
    r = bootstrap.to(rewards.dtype)
    keep = 1.0 - dones.to(rewards.dtype)
    for t in range(rewards.shape[0] - 1, -1, -1):
        r = rewards[t] + gamma * r * keep[t]
        out[t] = r
    return out


def a2c_loss(logp_action: torch.Tensor, entropy: torch.Tensor, values: torch.Tensor, returns: torch.Tensor,
             beta: float, value_coef: float) -> tuple[torch.Tensor, dict[str, float]]:
    """Loss of (T, B) tensors: per-agent sums over t, averaged over agents (module docstring)."""
    adv = returns - values.detach()
    policy = -(logp_action * adv).sum(0).mean()
    value = (returns - values).pow(2).sum(0).mean()
    ent = entropy.sum(0).mean()
    loss = policy + value_coef * value - beta * ent
    return loss, {"policy_loss": float(policy.detach()), "value_loss": float(value.detach()),
                  "entropy": float(entropy.detach().mean()), "advantage": float(adv.mean())}


def linear_lr(lr0: float, done: float, total: float) -> float:
    """lr annealed linearly from ``lr0`` at ``done = 0`` to 0 at ``done >= total``."""
    return lr0 * max(0.0, 1.0 - done / total) if total > 0 else lr0


def sample_actions(probs: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    """One categorical draw per row by inverse CDF (one uniform per row)."""
    u = torch.rand(probs.shape[0], 1, generator=generator, dtype=probs.dtype)
    return (probs.cumsum(1) < u).sum(1).clamp_max(probs.shape[1] - 1)


class A2C:
    """One DRL phase's state: environment and optimizer over a shared model."""

    def __init__(self, model: SiameseActorCritic, scenes: SceneSet, cfg: A2CConfig, env_cfg: EnvConfig,
                 generator: torch.Generator) -> None:
        self.model, self.scenes, self.cfg, self.gen = model, scenes, cfg, generator
        self.env = NavEnv(scenes, cfg.num_envs_per_scene, env_cfg, generator)
        self.groups = contiguous_groups(self.env.scene)
        self.opt = ZhuRMSProp(model.parameters(), cfg.rmsprop)

    @property
    def frames_per_update(self) -> int:
        return self.env.num_envs * self.cfg.t_max

    def update(self, lr: float) -> dict[str, Any]:
        """Collect ``t_max`` steps of all agents, apply one update; return its statistics."""
        cfg, model, env = self.cfg, self.model, self.env
        tables = model.tables(self.scenes.features)
        logps, ents, values, rewards, dones = [], [], [], [], []
        episodes: dict[str, list] = {"length": [], "return": [], "reached": []}
        for _ in range(cfg.t_max):
            z = model.trunk(tables, env.history, env.target.clone())  # resets write targets in place
            logits, v = model.heads_forward(z, self.groups)
            logp = torch.log_softmax(logits, dim=1)
            probs = logp.exp()
            a = sample_actions(probs.detach(), self.gen)
            logps.append(logp.gather(1, a[:, None]).squeeze(1))
            ents.append(-(probs * logp).sum(1))
            values.append(v)
            r, d, info = env.step(a)
            rewards.append(r.clamp(-1.0, 1.0) if cfg.clip_reward else r)
            dones.append(d)
            if info:
                for k in episodes:
                    episodes[k] += info[k].tolist()
        with torch.no_grad():
            z = model.trunk(tables.detach(), env.history, env.target)
            _, boot = model.heads_forward(z, self.groups)
        returns = nstep_returns(torch.stack(rewards), torch.stack(dones), boot, cfg.gamma)
        self.last_rollout = {"rewards": torch.stack(rewards), "dones": torch.stack(dones), "returns": returns,
                             "bootstrap": boot}
        loss, parts = a2c_loss(torch.stack(logps), torch.stack(ents), torch.stack(values), returns,
                               cfg.entropy_beta, cfg.value_coef)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        if cfg.grad_clip_norm > 0:
            gnorm = float(nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip_norm))
        else:
            gnorm = float(math.nan)
        self.opt.step(lr)
        return {"frames": self.frames_per_update, "loss": float(loss.detach()), "grad_norm": gnorm, "lr": lr,
                "episodes": episodes, **parts}

    def state_dict(self) -> dict[str, Any]:
        return {"env": self.env.state_dict(), "optimizer": self.opt.state_dict()}

    def load_state_dict(self, sd: dict[str, Any]) -> None:
        self.env.load_state_dict(sd["env"])
        self.opt.load_state_dict(sd["optimizer"])
