"""GAIL for navigation (Ho & Ermon 2016): the actor-critic trained on a learned imitation reward.

The bridge between the two studies: the USV study's GAIL, on the navigation study's network and
expert. A discriminator D(s, g, a) learns to tell the shortest-path expert's (current view,
target view, action) triples from the policy's; the policy is the same synchronous advantage
actor-critic as DRL (:class:`~pipeline.nav.algorithms.a2c.A2C`: ``train.drl``'s agents, rollout,
returns and optimiser), with the environment's reward replaced by one read from D. The
environment still ends an episode when the agent reaches its target (or at the cap). Every update:

1. the ``t_max``-step rollout of all agents, as in DRL;
2. ``d_updates`` discriminator steps (Adam, ``d_lr``), each on ``d_batch`` frames drawn from the
   rollout against as many expert samples drawn from the same scenes (the BC dataset's states,
   forms ``forms``; the expert's action drawn uniformly from its optimal set), binary
   cross-entropy with the expert labelled 1;
3. the rollout's rewards from the updated D, with ``l = clamp(logit D, -logit_clip, logit_clip)``:
   ``negative`` (the default) ``r = reward_scale * log sigmoid(l)``, at most 0, so that ending
   an episode early (reaching the target) is never penalised; ``positive``
   ``r = reward_scale * -log(1 - sigmoid(l))``, at least 0, Ho & Ermon's form, which rewards
   long episodes when reaching the target ends them (the survival bias Kostrikov et al. 2019 name);
   ``logit`` ``r = reward_scale * l`` (AIRL's form);
4. the actor-critic update on those rewards.

The discriminator sees the current view only (the policy sees a 4-frame history): the expert's
choice is a function of the current state and target. Its first layer projects each state's
features once per pass (the states present, not the frames), as the policy's tables do.

Not in the studies: the navigation study compares DRL with behavioural cloning, the USV study
GAIL with TRPO. Run it as a schedule (``conf/schedule/gail1.yaml``), e.g.
``python -m pipeline.config +schedule@schedules.gail1=gail1``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal, Sequence

import torch
import torch.nn.functional as F
from torch import nn

from pipeline.nav.algorithms.a2c import A2C, A2CConfig
from pipeline.nav.datasets import BCDataset, Form
from pipeline.nav.env import EnvConfig, SceneSet
from pipeline.nav.model import NUM_ACTIONS, SiameseActorCritic, sample_actions, uniform_linear
from pipeline.scenes.graph import unpack_mask

RewardForm = Literal["negative", "positive", "logit"]
REWARD_FORMS = ("negative", "positive", "logit")


@dataclass(frozen=True)
class GAILConfig:
    RANGES: ClassVar[dict[str, str]] = {
        "lr": ">0", "reward_scale": ">0", "logit_clip": ">0", "d_lr": ">0", "d_hidden": ">=1", "d_batch": ">=1",
        "d_updates": ">=1"
    }
    """the range of each number (:func:`pipeline.common.params.check_range`)"""
    lr: float = 1e-3
    """the policy's learning rate (the rest of its update is ``train.drl``'s)"""
    anneal_lr: bool = False
    """anneal the policy's lr linearly to 0 over the phase's budget"""
    reward_form: RewardForm = "negative"
    """``negative`` (log D), ``positive`` (-log(1 - D)) or ``logit``; see the module docstring"""
    reward_scale: float = 0.1
    """the reward is this times the form's value"""
    logit_clip: float = 5.0
    """D's logit is clamped to [-logit_clip, logit_clip] before the reward is taken"""
    d_lr: float = 3e-4
    """the discriminator's Adam learning rate"""
    d_hidden: int = 256
    """width of the discriminator's two hidden layers"""
    d_batch: int = 2048
    """policy frames (and as many expert samples) per discriminator step"""
    d_updates: int = 1
    """discriminator steps per actor-critic update"""
    forms: tuple[Form, ...] = ("current", "path")
    """history forms of the BC dataset whose states are the expert's samples"""


class Discriminator(nn.Module):
    """Logit that (current state, target, action) is the expert's: ReLU MLP over the sum of a
    projection of each view's features and an action embedding."""

    def __init__(self, feature_dim: int, hidden: int) -> None:
        super().__init__()
        self.state = uniform_linear(feature_dim, hidden)
        self.target = uniform_linear(feature_dim, hidden)
        self.action = nn.Parameter(torch.empty(NUM_ACTIONS, hidden).uniform_(-1.0, 1.0) / hidden ** 0.5)
        self.fc = uniform_linear(hidden, hidden)
        self.out = uniform_linear(hidden, 1)

    def forward(self, features: torch.Tensor, state: torch.Tensor, target: torch.Tensor,
                action: torch.Tensor) -> torch.Tensor:
        ids, inv = torch.unique(torch.cat([state, target]), return_inverse=True)
        f = features[ids]  # each state present once
        n = state.shape[0]
        h = self.state(f)[inv[:n]] + self.target(f)[inv[n:]] + self.action[action]
        return self.out(F.relu(self.fc(F.relu(h)))).squeeze(1)


def gail_reward(logit: torch.Tensor, form: str, scale: float, clip: float) -> torch.Tensor:
    """The policy's reward from D's logit (see the module docstring)."""
    z = logit.clamp(-clip, clip)
    if form == "negative":
        r = F.logsigmoid(z)
    elif form == "positive":
        r = F.softplus(z)  # -log(1 - sigmoid(z))
    elif form == "logit":
        r = z
    else:
        raise ValueError(f"train.gail.reward_form: {form!r}; valid: {', '.join(REWARD_FORMS)}")
    return scale * r


class GAIL(A2C):
    """One GAIL phase: the DRL phase's agents and optimiser, a discriminator and the expert's samples."""

    def __init__(self, model: SiameseActorCritic, scenes: SceneSet, data: Sequence[BCDataset], drl: A2CConfig,
                 cfg: GAILConfig, env_cfg: EnvConfig, generator: torch.Generator) -> None:
        if cfg.reward_form not in REWARD_FORMS:
            raise ValueError(f"train.gail.reward_form: {cfg.reward_form!r}; valid: {', '.join(REWARD_FORMS)}")
        super().__init__(model, scenes, drl, env_cfg, generator)
        self.gail = cfg
        by_name = {d.scene: d for d in data}
        self.expert: list[tuple[torch.Tensor, torch.Tensor, torch.Tensor]] = []  # per scene: state, target, optimal
        for i, name in enumerate(scenes.names):
            if name not in by_name or not len(by_name[name]):
                raise ValueError(f"GAIL needs the expert's samples of scene {name} (its BC dataset); "
                                 f"have: {', '.join(sorted(by_name)) or 'none'}")
            d = by_name[name].select_forms(list(cfg.forms))
            off = int(scenes.offsets[i])
            self.expert.append((torch.from_numpy(d.history[:, -1].astype("int64") + off),
                                torch.from_numpy(d.target.astype("int64") + off),
                                torch.from_numpy(unpack_mask(d.optimal))))
        seed = int(torch.randint(0, 2**62, (1,), generator=generator))
        with torch.random.fork_rng(devices=[]):  # the caller's generator decides the initialisation
            torch.manual_seed(seed)
            self.disc = Discriminator(scenes.feature_dim, cfg.d_hidden)
        self.d_opt = torch.optim.Adam(self.disc.parameters(), lr=cfg.d_lr)

    def _expert_batch(self, scene: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """As many expert samples from each scene as ``scene`` (the policy frames' scenes) holds."""
        states, targets, actions = [], [], []
        for c, k in zip(*torch.unique(scene, return_counts=True)):
            s, g, opt = self.expert[int(c)]
            i = torch.randint(0, len(g), (int(k),), generator=self.gen)
            m = opt[i].float()
            states.append(s[i])
            targets.append(g[i])
            actions.append(sample_actions(m / m.sum(1, keepdim=True), self.gen))
        return torch.cat(states), torch.cat(targets), torch.cat(actions)

    def rollout_rewards(self, hists: list[torch.Tensor], tgts: list[torch.Tensor], acts: list[torch.Tensor],
                        rewards: list[torch.Tensor]) -> tuple[list[torch.Tensor], dict[str, Any]]:
        cfg, feats = self.gail, self.scenes.features
        state = torch.stack([h[:, -1] for h in hists]).reshape(-1)  # (T x B) current views
        target, action = torch.stack(tgts).reshape(-1), torch.stack(acts).reshape(-1)
        scene = self.env.scene.repeat(len(hists))
        d_loss = d_exp = d_pol = 0.0
        for _ in range(cfg.d_updates):
            pick = torch.randint(0, len(state), (min(cfg.d_batch, len(state)),), generator=self.gen)
            es, eg, ea = self._expert_batch(scene[pick])
            logit_e = self.disc(feats, es, eg, ea)
            logit_p = self.disc(feats, state[pick], target[pick], action[pick])
            loss = F.softplus(-logit_e).mean() + F.softplus(logit_p).mean()
            self.d_opt.zero_grad(set_to_none=True)
            loss.backward()
            self.d_opt.step()
            d_loss += float(loss.detach()) / cfg.d_updates
            d_exp += float(torch.sigmoid(logit_e.detach()).mean()) / cfg.d_updates
            d_pol += float(torch.sigmoid(logit_p.detach()).mean()) / cfg.d_updates
        with torch.no_grad():
            r = gail_reward(self.disc(feats, state, target, action), cfg.reward_form, cfg.reward_scale, cfg.logit_clip)
        r = r.view(len(hists), -1)
        return list(r.unbind(0)), {"d_loss": d_loss, "d_expert": d_exp, "d_policy": d_pol,
                                   "gail_reward": float(r.mean())}

    def state_dict(self) -> dict[str, Any]:
        return {**super().state_dict(), "discriminator": self.disc.state_dict(), "d_optimizer": self.d_opt.state_dict()}

    def load_state_dict(self, sd: dict[str, Any]) -> None:
        super().load_state_dict(sd)
        self.disc.load_state_dict(sd["discriminator"])
        self.d_opt.load_state_dict(sd["d_optimizer"])
