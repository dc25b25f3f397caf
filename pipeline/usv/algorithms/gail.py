"""Generative Adversarial Imitation Learning (Ho & Ermon 2016) on top of :mod:`pipeline.usv.algorithms.trpo`.

Each iteration: collect a TRPO batch; train the discriminator ``D(x, u)`` (probability that the
pair is the expert's) by binary cross-entropy, expert pairs labelled 1 and policy pairs 0; replace
the env reward by a reward from ``D``; take one TRPO step.

Reward forms, from the discriminator logit ``l = log D - log(1 - D)``:

* ``"positive"``: ``-log(1 - D) = softplus(l)``, in [0, inf): every step earns something;
* ``"negative"``: ``log D = -softplus(-l)``, in (-inf, 0]: every step costs something;
* ``"logit"``:    ``log D - log(1 - D) = l``, sign-neutral (the AIRL form).

Episode ends, derived. The policy maximises ``E sum_t gamma^t f_t`` with ``f_t = f(D(x_t, u_t))``.
An episode that *terminates* at step T (goal, collision, out of bounds) has, in an infinite-horizon
discounted MDP, entered an absorbing state ``s_abs`` that it never leaves, so its true return is
``sum_{t<T} gamma^t f_t + gamma^T f(s_abs) / (1 - gamma)``. Bootstrapping with 0, as if
``f(s_abs) = 0``, silently fixes that reward: with ``"positive"`` every extra step is a gain over
finishing, so the policy is paid for *never reaching the goal*; with ``"negative"`` every step is
a loss, so the policy is paid for ending early, by collision if need be. Instead the absorbing
reward is learned like any other (after Kostrikov et al. 2019, DAC): the discriminator also sees
absorbing samples, flagged by a one-hot [goal, fail] input with zero observation and action, one
per terminated episode, from the expert (who always ends at the goal) and from the policy. The
return after a termination of kind k is then ``f(D(abs_k)) / (1 - gamma)``.

``absorbing`` picks the states:

* ``"single"`` (the default): one absorbing state for every termination, as in DAC. It removes the
  bias of bootstrapping with 0 without telling the discriminator how an episode ended: the
  discriminator only sees that the policy terminates (more often than the expert, when it fails).
  The study's GAIL (Ho & Ermon's) has no absorbing state at all; this is the smallest change that
  keeps ``"positive"`` from paying the policy for never arriving.
* ``"outcome"``: separate goal and failure states. The expert never fails, so ``D(abs_fail)`` is
  driven to 0 and failing gets the lowest reward there is: an outcome label that the study's GAIL
  never sees.
* ``"none"``: bootstrap with 0 at terminations, as Ho & Ermon's GAIL does.
A *truncated* episode (step cap) did not end in the MDP: it bootstraps with ``V(x_T)``.
Logits are clipped to +-``logit_clip`` so that ``f`` and the absorbing values stay finite.

Two stabilisers from the GAIL literature (the study's GAIL has neither; ``bc_init`` is on by
default, measured in ``benchmarks/usv_gail_sweep.md`` and the ablations ``gail_from_scratch`` and
``gail_grad_penalty``):

* ``grad_penalty``: ``lambda * E (||grad D(x_mix)|| - 1)^2`` on inputs mixed between an expert
  and a policy pair (observation, action and absorbing flags; Gulrajani et al. 2017, as DAC uses
  it), so that the discriminator cannot become a step that tells the policy nothing about which
  way to move;
* ``bc_init``: the policy starts from behavioural cloning on the same demonstrations
  (:mod:`pipeline.usv.algorithms.bc`, ``usv.bc`` settings) instead of from random weights, so
  that GAIL's adversarial phase starts near the expert (e.g. Jena et al. 2020).
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar, Literal, get_args

import numpy as np
import torch
import torch.nn.functional as F

from pipeline.usv.algorithms import trpo
from pipeline.usv.env import END_GOAL, SetupError, bin_to_degrees, degrees_to_bin
from pipeline.usv.policy import Discriminator

RewardForm = Literal["positive", "negative", "logit"]
Absorbing = Literal["single", "outcome", "none"]
REWARD_FORMS: tuple[str, ...] = get_args(RewardForm)
ABSORBING: tuple[str, ...] = get_args(Absorbing)


@dataclasses.dataclass(frozen=True)
class GAILConfig:
    """GAIL hyperparameters (the policy step uses :class:`pipeline.usv.algorithms.trpo.TRPOConfig`)."""
    RANGES: ClassVar[dict[str, str]] = {"d_lr": ">0", "d_epochs": ">=1", "d_batch": ">=1", "logit_clip": ">0",
                                        "grad_penalty": ">=0", "bc_init": ">=0"}
    """the range of each number (:func:`pipeline.common.params.check_range`)"""

    reward_form: RewardForm = "positive"  # see the module docstring
    d_lr: float = 3e-4  # discriminator Adam learning rate
    d_epochs: int = 1  # passes over the policy batch per iteration
    d_batch: int = 256  # policy (and as many expert) pairs per discriminator minibatch
    absorbing: Absorbing = "single"  # absorbing states: single | outcome | none (module docstring)
    logit_clip: float = 5.0  # |logit| bound for rewards
    grad_penalty: float = 0.0  # weight of the gradient penalty on the discriminator (0: none; module docstring)
    bc_init: int = 500  # behavioural-cloning updates (usv.bc) of the policy before the first GAIL iteration (0: none)

    def __post_init__(self) -> None:
        if self.reward_form not in REWARD_FORMS:
            raise SetupError(f"unknown gail reward_form '{self.reward_form}'; valid: {', '.join(REWARD_FORMS)}")
        if self.absorbing not in ABSORBING:  # (true / false were "outcome" / "none" before)
            raise SetupError(f"usv.gail.absorbing: {self.absorbing!r}; valid: {', '.join(ABSORBING)}")


def reward_from_logit(logit: torch.Tensor, form: str) -> torch.Tensor:
    """f(D) as a function of the logit of D, in a numerically stable way."""
    if form == "positive":
        return F.softplus(logit)
    if form == "negative":
        return -F.softplus(-logit)
    if form == "logit":
        return logit
    raise SetupError(f"unknown gail reward_form '{form}'; valid: {', '.join(REWARD_FORMS)}")


class ExpertSet:
    """Expert pairs (obs, degrees, absorbing flags) as tensors, absorbing samples appended."""

    def __init__(self, obs: np.ndarray, actions_deg: np.ndarray, ends: np.ndarray, action_type: str,
                 absorbing: str):
        if action_type == "categorical":  # the policy can only emit bin centres
            actions_deg = bin_to_degrees(degrees_to_bin(actions_deg))
        flags = np.zeros((len(obs), 2), dtype=np.float32)
        if absorbing != "none":
            obs, actions_deg, flags = _with_absorbing(obs, actions_deg, flags, ends, absorbing)
        self.obs = torch.as_tensor(obs, dtype=torch.float32)
        self.act = torch.as_tensor(actions_deg, dtype=torch.float32)
        self.flags = torch.as_tensor(flags)

    def __len__(self) -> int:
        return len(self.obs)


def _with_absorbing(obs, deg, flags, end_codes, mode: str = "outcome"):
    """Append one absorbing sample per end code: ``"outcome"``: goal -> [1, 0], any failure ->
    [0, 1]; ``"single"``: every termination -> [1, 0] (one state)."""
    k = len(end_codes)
    if k == 0:
        return obs, deg, flags
    abs_flags = np.zeros((k, 2), dtype=np.float32)
    goal = (np.asarray(end_codes) == END_GOAL) | (mode == "single")
    abs_flags[goal, 0] = 1.0
    abs_flags[~goal, 1] = 1.0
    return (np.concatenate([obs, np.zeros((k, obs.shape[1]), dtype=obs.dtype)]),
            np.concatenate([deg, np.zeros(k)]), np.concatenate([flags, abs_flags]))


def train_discriminator(disc: Discriminator, opt: torch.optim.Optimizer, expert: ExpertSet,
                        obs: np.ndarray, deg: np.ndarray, flags: np.ndarray, cfg: GAILConfig,
                        gen: torch.Generator) -> dict:
    """BCE epochs over the policy pairs, each minibatch matched by a random expert minibatch."""
    p_obs = torch.as_tensor(obs, dtype=torch.float32)
    p_act = torch.as_tensor(deg, dtype=torch.float32)
    p_flag = torch.as_tensor(flags, dtype=torch.float32)
    n = len(p_obs)
    stats = {"d_loss": 0.0, "d_expert": 0.0, "d_policy": 0.0}
    count = 0
    for _ in range(cfg.d_epochs):
        perm = torch.randperm(n, generator=gen)
        for i in range(0, n, cfg.d_batch):
            idx = perm[i:i + cfg.d_batch]
            e_idx = torch.randint(len(expert), (len(idx),), generator=gen)
            logit_p = disc(p_obs[idx], p_act[idx], p_flag[idx])
            logit_e = disc(expert.obs[e_idx], expert.act[e_idx], expert.flags[e_idx])
            loss = (F.binary_cross_entropy_with_logits(logit_e, torch.ones_like(logit_e))
                    + F.binary_cross_entropy_with_logits(logit_p, torch.zeros_like(logit_p)))
            if cfg.grad_penalty > 0:
                loss = loss + cfg.grad_penalty * gradient_penalty(
                    disc, (expert.obs[e_idx], expert.act[e_idx], expert.flags[e_idx]),
                    (p_obs[idx], p_act[idx], p_flag[idx]), gen)
            opt.zero_grad()
            loss.backward()
            opt.step()
            stats["d_loss"] += float(loss.detach())
            stats["d_expert"] += float(torch.sigmoid(logit_e.detach()).mean())
            stats["d_policy"] += float(torch.sigmoid(logit_p.detach()).mean())
            count += 1
    return {k: v / max(count, 1) for k, v in stats.items()}


def gradient_penalty(disc: Discriminator, expert: tuple[torch.Tensor, ...], policy: tuple[torch.Tensor, ...],
                     gen: torch.Generator) -> torch.Tensor:
    """``E (||grad D(x_mix)|| - 1)^2`` over the inputs ``x_mix = a x_expert + (1 - a) x_policy``,
    ``a ~ U(0, 1)`` per pair, the gradient taken with respect to every input (observation, action
    and absorbing flags together)."""
    a = torch.rand(len(expert[0]), 1, generator=gen)
    mix = []
    for e, p in zip(expert, policy):
        w = a.view(-1, *([1] * (e.dim() - 1)))  # one weight per pair, whatever the input's shape
        mix.append((w * e + (1 - w) * p).requires_grad_(True))
    grads = torch.autograd.grad(disc(*mix).sum(), mix, create_graph=True, allow_unused=True)
    norm = torch.sqrt(sum((g.reshape(len(g), -1) ** 2).sum(1) for g in grads if g is not None) + 1e-12)
    return ((norm - 1.0) ** 2).mean()


def gail_rewards(disc: Discriminator, ro: trpo.Rollout, cfg: GAILConfig, gamma: float):
    """Per-step rewards (T, n) and the absorbing bootstrap values at terminations (T, n)."""
    T, n, d = ro.obs.shape
    with torch.no_grad():
        logit = disc(torch.as_tensor(ro.obs.reshape(-1, d)), torch.as_tensor(ro.actions_deg.reshape(-1), dtype=torch.float32),
                     torch.zeros(T * n, 2)).clamp(-cfg.logit_clip, cfg.logit_clip)
        r = reward_from_logit(logit, cfg.reward_form).numpy().reshape(T, n)
        if cfg.absorbing == "none":
            return r, np.zeros((T, n)), (0.0, 0.0)
        abs_logit = disc(torch.zeros(2, d), torch.zeros(2), torch.eye(2)).clamp(-cfg.logit_clip, cfg.logit_clip)
        r_goal, r_fail = reward_from_logit(abs_logit, cfg.reward_form).tolist()
        if cfg.absorbing == "single":  # one state: every termination is worth the same
            r_fail = r_goal
    return r, trpo.absorbing_values(ro.end, ro.terminated, r_goal, r_fail, gamma), (r_goal, r_fail)


def learn(actor, critic, disc: Discriminator, venv, expert: ExpertSet, tcfg: trpo.TRPOConfig,
          gcfg: GAILConfig, total_steps: int, gen: torch.Generator, progress=None) -> list[dict]:
    """GAIL with TRPO policy steps; returns one record per iteration."""
    vf_opt = trpo.critic_optimizer(critic, tcfg)
    d_opt = torch.optim.Adam(disc.parameters(), lr=gcfg.d_lr)
    tracker = trpo.EpisodeTracker(venv.n)
    obs = venv.reset()
    log, steps = [], 0
    while steps < total_steps:
        ro, obs = trpo.collect(actor, critic, venv, obs, tcfg.n_steps, gen, tracker, tcfg.value_scale)
        steps += ro.rewards.size
        T, n, d = ro.obs.shape
        p_obs, p_deg = ro.obs.reshape(-1, d), ro.actions_deg.reshape(-1)
        p_flags = np.zeros((T * n, 2), dtype=np.float32)
        if gcfg.absorbing != "none":
            p_obs, p_deg, p_flags = _with_absorbing(p_obs, p_deg, p_flags, ro.end[ro.terminated], gcfg.absorbing)
        dstats = train_discriminator(disc, d_opt, expert, p_obs, p_deg, p_flags, gcfg, gen)
        rewards, tv, (r_goal, r_fail) = gail_rewards(disc, ro, gcfg, tcfg.gamma)
        info = trpo.update(actor, critic, vf_opt, ro, rewards, tv, tcfg, gen)
        info.update(steps=steps, r_abs_goal=r_goal, r_abs_fail=r_fail, gail_reward=float(rewards.mean()),
                    **dstats, **trpo.episode_stats(ro))
        log.append(info)
        if progress is not None:
            progress(info)
    return log
