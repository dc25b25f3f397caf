"""Synchronous batched actor-critic: the A2C form of Zhu et al.'s A3C.

Zhu's A3C runs one thread per (scene, target); each collects ``t_max = 5`` steps and applies
one update. Here all B agents (many per scene, each with its own training target, redrawn at
every reset) step together and one update uses all ``B x t_max`` frames. The agents act without
autograd; then one forward and backward over the rollout's frames gives the loss's gradient. The
first layer is computed either once per update as per-state tables (see
:mod:`pipeline.nav.model`), shared by the acting passes and the loss, or, when an update has fewer
frames than the scenes have states, only for the (state, slot) pairs the frames contain
(``first_layer``). Only the fusion layer and the heads are computed twice, which costs far less
than one dense scatter of the first layer's gradient per step.

Per update, for agent b and step t (frames are env steps: ``B`` per step, never updates)::

    R_t   = r_t + gamma * R_{t+1} * (1 - done_t),   R_T = V(s_T)  (0 past a terminal)
    A_t   = R_t - V(s_t)                             (V detached)
    loss  = mean_b sum_t [ -log pi(a_t|s_t) A_t  +  value_coef (R_t - V(s_t))^2  -  beta H(pi(.|s_t)) ]

Summing over t and averaging over agents gives each update the gradient scale of one A3C
worker's update. Like the original, an episode cut at the step cap counts as terminal (no
bootstrap; ``bootstrap_truncation`` bootstraps it from the value of the state it was cut in),
and an agent whose episode ends inside a rollout continues with a new episode.

The original's choices are flags (:class:`A2CConfig`). Its defaults are the pipeline's, those
conf/train/default.yaml ships (a test holds the two equal); each field's note names the original's
value where it differs, and conf/train/zhu.yaml sets them all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, Sequence, get_args

import torch

from pipeline.nav.env import EnvConfig, NavEnv, SceneSet
from pipeline.nav.model import SiameseActorCritic, contiguous_groups, sample_actions
from pipeline.nav.optim import GradClip, OptimizerName, RMSPropConfig, clip_gradients, make_optimizer, optimizer_step


# The valid values of each A2C option: declared once, as the types of A2CConfig's fields (which
# pipeline.common.params checks when it builds the config) and as tuples for the error messages.
LossReduction = Literal["agent_mean", "frame_mean"]
FirstLayer = Literal["auto", "tables", "frames"]
LOSS_REDUCTIONS: tuple[str, ...] = get_args(LossReduction)
FIRST_LAYERS: tuple[str, ...] = get_args(FirstLayer)


@dataclass(frozen=True)
class A2CConfig:
    RANGES: ClassVar[dict[str, str]] = {
        "num_envs_per_scene": ">=1", "envs_per_state": ">=0", "t_max": ">=1", "gamma": "[0,1]", "entropy_beta": ">=0",
        "value_coef": ">=0", "lr": ">0", "grad_clip_norm": ">=0", "adam_eps": ">0"
    }
    """the range of each number (:func:`pipeline.common.params.check_range`)"""
    num_envs_per_scene: int = 512
    """agents per scene stepping together (the least per scene when ``envs_per_state`` is set)"""
    envs_per_state: float = 0.0
    """if > 0, a scene of N states gets max(num_envs_per_scene, ceil(envs_per_state x N)) agents, so
    large scenes, where goal-reaching episodes are rarer, get more agents (0: the same count for all)"""
    t_max: int = 5
    """rollout length per update (original 5)"""
    gamma: float = 0.99
    """discount (original 0.99)"""
    entropy_beta: float = 0.01
    """entropy bonus (original 0.01)"""
    value_coef: float = 0.25
    """weight of the squared value error (original 0.5 * tf.nn.l2_loss(R - V), i.e. 0.25)"""
    lr: float = 1e-3
    """initial learning rate (original 7e-4, annealed)"""
    anneal_lr: bool = False
    """anneal lr linearly to 0 over the phase's budget (original: True)"""
    clip_reward: bool = True
    """clip training rewards to [-1, 1] (original); logged returns are never clipped"""
    bootstrap_truncation: bool = False
    """an episode cut at ``train.env.max_episode_steps`` without reaching its target bootstraps its
    return from the value of the state it stopped in (R = r + gamma V(s_cut)): the cap is a time
    limit, not part of the task. False (the original): the cap is terminal, R = r"""
    grad_clip_norm: float = 40.0
    """gradient-norm clip (original 40); 0 disables"""
    grad_clip: GradClip = "global"
    """'global': one norm over all parameters; 'per_variable': each tensor clipped on its own
    (the original's tf.clip_by_norm per variable)"""
    loss_reduction: LossReduction = "agent_mean"
    """'agent_mean': sum over t, mean over agents (one A3C worker's gradient scale);
    'frame_mean': mean over all B x t_max frames"""
    optimizer: OptimizerName = "rmsprop"
    """'rmsprop' (the RMSProp below, original or torch-style by its flags) or 'adam' (torch Adam)"""
    adam_eps: float = 1e-8
    """Adam's epsilon (added outside the root)"""
    first_layer: FirstLayer = "auto"
    """how an update computes the siamese layer: 'tables' (per state, one pass shared by rollout and
    loss), 'frames' (per distinct (state, slot) of the rollout: a no-grad rollout, then one forward
    and backward over its frames), or 'auto': 'frames' when an update has fewer frames than the
    scenes have states, where the tables compute rows no frame uses"""
    loss_from_rollout: bool = True
    """the loss reuses the acting passes' forward, kept for autograd, instead of a second forward
    over the rollout's frames: the same function of the same weights and frames (the actions drawn
    are bit for bit the same), one forward fewer per update; the gradient differs from the
    recomputed one only by float rounding. False: the rollout is recomputed, as the committed runs did"""
    rmsprop: RMSPropConfig = RMSPropConfig(epsilon=1e-5, eps_inside_sqrt=False, init_square_avg=0.0)
    """torch-style RMSProp, whose step does not shrink with the gradient's scale (the original's,
    :class:`RMSPropConfig`'s defaults, does)"""


# -- the math, as pure functions ---------------------------------------------------------------


def agents_per_scene(cfg: A2CConfig, sizes: Sequence[int]) -> list[int]:
    """Agents of each scene of ``sizes`` states (see ``A2CConfig.envs_per_state``)."""
    if cfg.envs_per_state > 0:
        return [max(cfg.num_envs_per_scene, math.ceil(cfg.envs_per_state * n)) for n in sizes]
    return [cfg.num_envs_per_scene] * len(sizes)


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
             beta: float, value_coef: float, reduction: str = "agent_mean") -> tuple[torch.Tensor, dict[str, float]]:
    """Loss of (T, B) tensors: per-agent sums over t averaged over agents (``agent_mean``, module
    docstring), or the mean over all frames (``frame_mean``, i.e. the former divided by T)."""
    if reduction not in LOSS_REDUCTIONS:
        raise ValueError(f"train.drl.loss_reduction: {reduction!r}; valid: {', '.join(LOSS_REDUCTIONS)}")
    adv = returns - values.detach()
    scale = 1.0 / logp_action.shape[0] if reduction == "frame_mean" else 1.0
    policy = -(logp_action * adv).sum(0).mean() * scale
    value = (returns - values).pow(2).sum(0).mean() * scale
    ent = entropy.sum(0).mean() * scale
    loss = policy + value_coef * value - beta * ent
    return loss, {"policy_loss": float(policy.detach()), "value_loss": float(value.detach()),
                  "entropy": float(entropy.detach().mean()), "advantage": float(adv.mean())}


def per_worker_loss(model: SiameseActorCritic, env: NavEnv, generator: torch.Generator, *, t_max: int = 5,
                    gamma: float = 0.99, beta: float = 0.01, value_coef: float = 0.25) -> tuple[torch.Tensor, int]:
    """The original's per-worker step, as a reference for the benchmarks: one agent (``env`` of a
    single scene and agent) acts with the plain per-frame forward for up to ``t_max`` steps (an
    episode end cuts the rollout), then the rollout is recomputed with autograd. Returns the loss
    and the number of frames; the caller applies its own optimizer."""
    feats, head0 = env.scenes.features, torch.zeros(1, dtype=torch.int64)
    hs, ts, acts, rews, dones = [], [], [], [], []
    for _ in range(t_max):
        with torch.no_grad():
            logits, _ = model.reference(feats, env.history, env.target, head0)
        a = sample_actions(torch.softmax(logits, 1), generator)
        hs.append(env.history.clone())
        ts.append(env.target.clone())
        r, d, _ = env.step(a)
        acts.append(a)
        rews.append(r.clamp(-1, 1))
        dones.append(d)
        if bool(d.any()):
            break
    with torch.no_grad():
        _, boot = model.reference(feats, env.history, env.target, head0)
    logits, v = model.reference(feats, torch.cat(hs), torch.cat(ts), torch.zeros(len(hs), dtype=torch.int64))
    logp = torch.log_softmax(logits, 1)
    ret = nstep_returns(torch.stack(rews), torch.stack(dones), boot, gamma)[:, 0]
    loss, _ = a2c_loss(logp.gather(1, torch.cat(acts)[:, None]), -(logp.exp() * logp).sum(1)[:, None],
                       v[:, None], ret[:, None], beta, value_coef)
    return loss, len(hs)


class A2C:
    """One DRL phase's state: environment and optimizer over a shared model."""

    def __init__(self, model: SiameseActorCritic, scenes: SceneSet, cfg: A2CConfig, env_cfg: EnvConfig,
                 generator: torch.Generator) -> None:
        self.model, self.scenes, self.cfg, self.gen = model, scenes, cfg, generator
        self.env = NavEnv(scenes, agents_per_scene(cfg, [int(n) for n in scenes.sizes]), env_cfg, generator)
        self.groups = contiguous_groups(self.env.scene)
        self.opt = make_optimizer(model.parameters(), cfg.optimizer, cfg.rmsprop, cfg.adam_eps, "train.drl")
        if cfg.first_layer not in FIRST_LAYERS:
            raise ValueError(f"train.drl.first_layer: {cfg.first_layer!r}; valid: {', '.join(FIRST_LAYERS)}")
        mode = cfg.first_layer
        if mode == "auto":
            mode = "frames" if self.frames_per_update < scenes.num_states else "tables"
        self.first_layer = mode

    @property
    def frames_per_update(self) -> int:
        return self.env.num_envs * self.cfg.t_max

    def update(self, lr: float) -> dict[str, Any]:
        """Collect ``t_max`` steps of all agents, apply one update; return its statistics."""
        cfg, model, env = self.cfg, self.model, self.env
        episodes: dict[str, list] = {"length": [], "return": [], "reached": []}
        rewards: list[torch.Tensor] = []
        dones: list[torch.Tensor] = []
        cuts: list[tuple[int, dict[str, torch.Tensor]]] = []  # (step, info) of episodes cut at the cap

        def step(a: torch.Tensor) -> None:
            r, d, info = env.step(a)
            rewards.append(r.clamp(-1.0, 1.0) if cfg.clip_reward else r)
            dones.append(d)
            if info:
                for k in episodes:
                    episodes[k] += info[k].tolist()
                if cfg.bootstrap_truncation and bool(info["truncated"].any()):
                    cuts.append((len(rewards) - 1, info))

        # Act without autograd, then one forward + backward over all t_max x B frames of the
        # rollout (one scatter of the first layer's gradient per update, not one per step); or,
        # with ``loss_from_rollout``, act with autograd and differentiate the acting passes.
        fused = cfg.loss_from_rollout
        feats, hists, tgts, acts = self.scenes.features, [], [], []
        step_logits: list[torch.Tensor] = []
        step_values: list[torch.Tensor] = []
        with model.precision():
            tables = model.tables(feats) if self.first_layer == "tables" else None

        def trunk(history: torch.Tensor, target: torch.Tensor, grad: bool) -> torch.Tensor:
            if tables is not None:
                return model.trunk(tables if grad else tables.detach(), history, target)
            return model.trunk_sparse(feats, history, target)  # only the (state, slot) pairs present

        with torch.set_grad_enabled(fused), model.precision():
            for _ in range(cfg.t_max):
                hists.append(env.history.clone())
                tgts.append(env.target.clone())
                logits, v = model.heads_forward(trunk(hists[-1], tgts[-1], fused), self.groups)  # copies: env.step writes in place
                if fused:
                    step_logits.append(logits)
                    step_values.append(v)
                a = sample_actions(torch.softmax(logits.detach().float(), dim=1), self.gen)
                acts.append(a)
                step(a)
        rewards, extra = self.rollout_rewards(hists, tgts, acts, rewards)
        with torch.no_grad(), model.precision():
            _, boot = model.heads_forward(trunk(env.history, env.target, False), self.groups)
            # the value of each cut episode's last state: its reward gets gamma V(s_cut) added
            # before the n-step sum (which stops at the cut, as at any end)
            returns_rewards = [r.clone() for r in rewards] if cuts else rewards
            for t_cut, info in cuts:
                cut = info["truncated"]
                agents = info["agent"][cut]  # ascending, so each scene's agents are contiguous
                _, v_cut = model.heads_forward(trunk(info["final_history"][cut], info["final_target"][cut], False),
                                               contiguous_groups(env.scene[agents]))
                returns_rewards[t_cut][agents] += cfg.gamma * v_cut.float()
        t, b = cfg.t_max, env.num_envs
        boot = boot.float()
        if fused:  # (T, B) from the acting passes
            logp = torch.log_softmax(torch.stack(step_logits).float(), dim=2)
            logp_a = logp.gather(2, torch.stack(acts)[..., None]).squeeze(2)
            entropy = -(logp.exp() * logp).sum(2)
            value = torch.stack(step_values).float()
        else:
            # agent-major order keeps each scene's frames contiguous for its head
            hist = torch.stack(hists).transpose(0, 1).reshape(b * t, -1)
            tgt = torch.stack(tgts).t().reshape(-1)
            groups = [(sc, slice(sl.start * t, sl.stop * t)) for sc, sl in self.groups]
            with model.precision():
                logits, v = model.heads_forward(trunk(hist, tgt, True), groups)
            logits, v = logits.float(), v.float()
            logp = torch.log_softmax(logits, dim=1)
            a = torch.stack(acts).t().reshape(-1)
            logp_a = logp.gather(1, a[:, None]).squeeze(1).view(b, t).t()
            entropy = (-(logp.exp() * logp).sum(1)).view(b, t).t()
            value = v.view(b, t).t()
        returns = nstep_returns(torch.stack(returns_rewards), torch.stack(dones), boot, cfg.gamma)
        self.last_rollout = {"rewards": torch.stack(rewards), "dones": torch.stack(dones), "returns": returns,
                             "bootstrap": boot}
        loss, parts = a2c_loss(logp_a, entropy, value, returns, cfg.entropy_beta, cfg.value_coef, cfg.loss_reduction)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        if cfg.grad_clip_norm > 0:
            gnorm = clip_gradients(model.parameters(), cfg.grad_clip_norm, cfg.grad_clip)
        else:
            gnorm = float(math.nan)
        optimizer_step(self.opt, lr)
        return {"frames": self.frames_per_update, "loss": float(loss.detach()), "grad_norm": gnorm, "lr": lr,
                "episodes": episodes, **parts, **extra}

    def rollout_rewards(self, hists: list[torch.Tensor], tgts: list[torch.Tensor], acts: list[torch.Tensor],
                        rewards: list[torch.Tensor]) -> tuple[list[torch.Tensor], dict[str, Any]]:
        """The rewards the update learns from, one (B,) tensor per step, and any statistics to
        report with it. ``hists``, ``tgts``, ``acts``: each step's histories (B, 4), targets and
        actions (global state ids); ``rewards``: the environment's (clipped when ``clip_reward``).
        DRL keeps the environment's; :class:`~pipeline.nav.algorithms.gail.GAIL` reads them from
        its discriminator."""
        return rewards, {}

    def state_dict(self) -> dict[str, Any]:
        return {"env": self.env.state_dict(), "optimizer": self.opt.state_dict()}

    def load_state_dict(self, sd: dict[str, Any]) -> None:
        self.env.load_state_dict(sd["env"])
        self.opt.load_state_dict(sd["optimizer"])
