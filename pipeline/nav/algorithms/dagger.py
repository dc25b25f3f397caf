"""DAgger (Ross, Gordon & Bagnell 2011): behavioural cloning on the states the learner visits.

BC trains on the expert's states only; a policy that leaves them (a wrong turn on an unseen
target) has never seen the situation it is in, and can loop there until the step cap. DAgger
rolls the current policy out, asks the expert what it would have done in every state it visited,
adds those labelled states to the data, and trains on the aggregate. Here, in rounds:

1. ``num_envs_per_scene`` agents per scene (the training environment, fresh targets and starts
   at every reset) take ``rollout_steps`` steps each. At every step an agent lets the expert act
   with probability ``beta_i = beta0 * beta_decay**i`` (round i) and samples the current policy
   otherwise, so round 0 (beta0 = 1) follows the expert and later rounds the learner.
2. Every visited (4-state history, target) is labelled with the expert's optimal-action set in
   the current state, read from the training targets' distance tables (the same labels the BC
   datasets hold), and appended to the aggregate. The aggregate starts as the BC dataset
   (``seed_with_dataset``), the expert's own demonstrations.
3. ``updates_per_round`` minibatch steps of the BC loss (:func:`~pipeline.nav.algorithms.bc.optimal_set_loss`)
   over the whole aggregate, epoch by epoch as BC does.

The rollouts are batched like the evaluator (one forward pass per step for all agents). Budget
frames count trained samples, as for BC; the rollout steps are reported as ``rollout_frames``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Sequence

import numpy as np
import torch

from pipeline.nav.algorithms.bc import BC, BCConfig
from pipeline.nav.datasets import BCDataset
from pipeline.nav.env import EnvConfig, NavEnv, SceneSet
from pipeline.nav.model import SiameseActorCritic, contiguous_groups, sample_actions


@dataclass(frozen=True)
class DAggerConfig(BCConfig):
    RANGES: ClassVar[dict[str, str]] = {
        **BCConfig.RANGES, "num_envs_per_scene": ">=1", "rollout_steps": ">=1", "updates_per_round": ">=1",
        "beta0": "[0,1]", "beta_decay": "[0,1]", "max_episode_steps": ">=1"
    }
    """the range of each number (:func:`pipeline.common.params.check_range`)"""
    num_envs_per_scene: int = 64
    """agents rolling out per scene in every round"""
    rollout_steps: int = 40
    """steps each agent takes per round (one labelled sample per step)"""
    updates_per_round: int = 16
    """minibatch steps on the aggregate between two rounds"""
    beta0: float = 1.0
    """probability that the expert acts in round 0"""
    beta_decay: float = 0.5
    """beta of round i = beta0 * beta_decay**i"""
    max_episode_steps: int = 200
    """a rollout episode that has not reached its target by then restarts (a looping learner)"""
    seed_with_dataset: bool = True
    """start the aggregate with the BC dataset (the expert's demonstrations)"""


def expert_mask(scenes: SceneSet, env: NavEnv) -> torch.Tensor:
    """(B, 4) bool: the actions that bring each agent one step closer to its target."""
    off = scenes.offsets[env.scene]
    local = env.state - off
    d_now = scenes.pair_dist[env.pair, local].long()
    nxt = scenes.succ[env.state] - off[:, None]
    d_next = scenes.pair_dist[env.pair[:, None], nxt].long()
    return (d_next >= 0) & (d_next == d_now[:, None] - 1)


class DAgger(BC):
    """One DAgger phase: BC's minibatch machinery over an aggregate that grows every round."""

    def __init__(self, model: SiameseActorCritic, scenes: SceneSet, data: Sequence[BCDataset], cfg: DAggerConfig,
                 rng: np.random.Generator, generator: torch.Generator) -> None:
        for name in ("num_envs_per_scene", "rollout_steps", "updates_per_round"):
            if int(getattr(cfg, name)) < 1:
                raise ValueError(f"train.dagger.{name}: {getattr(cfg, name)}; expected >= 1")
        if not (0.0 <= cfg.beta0 <= 1.0 and 0.0 <= cfg.beta_decay <= 1.0):
            raise ValueError(f"train.dagger: beta0 {cfg.beta0} and beta_decay {cfg.beta_decay} must lie in [0, 1]")
        super().__init__(model, scenes, data, cfg, rng)
        if not cfg.seed_with_dataset:
            self.hist = [h[:0] for h in self.hist]
            self.target = [t[:0] for t in self.target]
            self.optimal = [o[:0] for o in self.optimal]
        self.gen = generator
        self.env = NavEnv(scenes, cfg.num_envs_per_scene, EnvConfig(max_episode_steps=cfg.max_episode_steps),
                          generator)
        self.groups = contiguous_groups(self.env.scene)
        self.round = 0
        self.since_round = 0
        self.rollout_frames = 0

    def beta(self) -> float:
        return float(self.cfg.beta0 * self.cfg.beta_decay ** self.round)

    @torch.no_grad()
    def _rollout(self) -> dict[str, float]:
        env, scenes, model, beta = self.env, self.scenes, self.model, self.beta()
        hists, tgts, opts, scs = [], [], [], []
        expert_steps = 0
        for _ in range(self.cfg.rollout_steps):
            opt = expert_mask(scenes, env)
            hists.append(env.history.clone())
            tgts.append(env.target.clone())
            opts.append(opt)
            scs.append(env.scene)
            # an agent in a state from which its target cannot be reached (possible in a directed
            # graph) has no label: it follows the learner and adds no sample
            expert_act = sample_actions(opt.double() / opt.sum(1, keepdim=True).clamp_min(1), self.gen)
            logits, _ = model.heads_forward(model.trunk_sparse(scenes.features, env.history, env.target), self.groups)
            learner_act = sample_actions(torch.softmax(logits.float(), dim=1), self.gen)
            use_expert = (torch.rand(env.num_envs, generator=self.gen, dtype=torch.float64) < beta) & opt.any(1)
            expert_steps += int(use_expert.sum())
            env.step(torch.where(use_expert, expert_act, learner_act))
        hist, tgt, opt, sc = torch.cat(hists), torch.cat(tgts), torch.cat(opts), torch.cat(scs)
        for i in range(len(scenes.names)):
            keep = (sc == i) & opt.any(1)
            self.hist[i] = torch.cat([self.hist[i], hist[keep]])
            self.target[i] = torch.cat([self.target[i], tgt[keep]])
            self.optimal[i] = torch.cat([self.optimal[i], opt[keep]])
        self.rollout_frames += int(hist.shape[0])
        self.round += 1
        self.pos = len(self.plan)  # the next update starts an epoch over the new aggregate
        return {"beta": beta, "expert_share": expert_steps / max(1, hist.shape[0])}

    def update(self, lr: float) -> dict[str, Any]:
        extra: dict[str, float] = {}
        if self.since_round == 0:
            extra = self._rollout()
        self.since_round = (self.since_round + 1) % self.cfg.updates_per_round
        stats = super().update(lr)
        return {**stats, **extra, "dataset_size": int(sum(len(t) for t in self.target)),
                "rollout_frames": self.rollout_frames, "round": self.round}

    def state_dict(self) -> dict[str, Any]:
        return {**super().state_dict(), "env": self.env.state_dict(), "round": self.round,
                "since_round": self.since_round, "rollout_frames": self.rollout_frames,
                "data": {"hist": [h.clone() for h in self.hist], "target": [t.clone() for t in self.target],
                         "optimal": [o.clone() for o in self.optimal]}}

    def load_state_dict(self, sd: dict[str, Any]) -> None:
        super().load_state_dict(sd)
        self.env.load_state_dict(sd["env"])
        self.round, self.since_round, self.rollout_frames = int(sd["round"]), int(sd["since_round"]), int(sd["rollout_frames"])
        self.hist, self.target, self.optimal = (list(sd["data"][k]) for k in ("hist", "target", "optimal"))
