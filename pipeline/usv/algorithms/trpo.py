"""Trust Region Policy Optimization (Schulman et al. 2015), compact, for vectorised numpy envs.

One iteration: collect ``n_envs x n_steps`` transitions; GAE(gamma, lambda) advantages; the
natural-gradient direction ``s = F^-1 g`` by conjugate gradient on Fisher-vector products (the
Hessian of the mean KL; :mod:`pipeline.usv.algorithms.fisher`); the largest step ``beta s`` with
``1/2 beta^2 s^T F s = max_kl``; a backtracking line search that accepts the first candidate with a
positive surrogate improvement and mean KL <= max_kl and otherwise restores the old parameters.
The critic is fitted by Adam on the lambda-returns.

Ends of episodes (see also :mod:`pipeline.usv.algorithms.gail`): a *truncated* episode (step cap) did not
end in the MDP, so its last transition bootstraps with ``V(s_T)`` of the true last state. A
*terminated* one entered an absorbing state whose value is ``r_abs / (1 - gamma)``: ``r_abs`` is
a per-step reward paid for ever after. For the hand-made reward ``r <= 0`` everywhere, so the goal
is given the best absorbing reward ``r_max = 0`` and a collision or leaving the area the worst,
``r_min = -1 - 2 G(0)``; ending early is then never a way to escape the per-step cost.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar, NamedTuple

import numpy as np
import torch
from torch import nn

from pipeline.usv.algorithms.fisher import FISHER_FORMS, FisherForm, flat, natural_direction
from pipeline.usv.env import END_GOAL, END_NONE, SetupError


@dataclasses.dataclass(frozen=True)
class TRPOConfig:
    """TRPO hyperparameters."""
    RANGES: ClassVar[dict[str, str]] = {
        "n_envs": ">=1", "n_steps": ">=1", "gamma": "[0,1]", "gae_lambda": "[0,1]", "max_kl": ">0", "cg_iters": ">=1",
        "cg_damping": ">=0", "fisher_subsample": ">=1", "line_search_steps": ">=1", "line_search_shrink": "(0,1)",
        "vf_lr": ">0", "vf_epochs": ">=1", "vf_batch": ">=1", "value_scale": ">0"
    }
    """the range of each number (:func:`pipeline.common.params.check_range`)"""

    n_envs: int = 16  # vessels stepped together
    n_steps: int = 128  # steps per vessel per iteration (batch = n_envs * n_steps)
    gamma: float = 0.99  # discount
    gae_lambda: float = 0.95  # GAE lambda
    max_kl: float = 0.01  # trust region radius (mean KL(old || new))
    cg_iters: int = 10  # conjugate-gradient iterations
    cg_damping: float = 0.1  # added to the Fisher matrix: (F + damping I) s = g
    fisher_subsample: int = 4  # Fisher-vector products use every k-th sample (as OpenAI baselines)
    line_search_steps: int = 10  # backtracking candidates beta * shrink**k, k = 0..steps-1
    line_search_shrink: float = 0.5
    vf_lr: float = 1e-3  # critic Adam learning rate
    vf_epochs: int = 3  # critic passes over the batch per iteration
    vf_batch: int = 256  # critic minibatch size
    log_std_init: float = -0.5  # initial log-std of the Gaussian policy (std 0.61 of the +-1 range)
    value_scale: float = 0.01  # critic predicts value * value_scale (keeps targets near unit size)
    fisher_form: FisherForm = "auto"  # "auto": low-rank CG where the policy allows it; "generic": jvp/vjp products

    def __post_init__(self):
        if self.fisher_form not in FISHER_FORMS:
            raise SetupError(f"usv.trpo.fisher_form='{self.fisher_form}' unknown; valid: {', '.join(FISHER_FORMS)}")


class Rollout(NamedTuple):
    """A batch of ``T`` steps of ``n`` envs; arrays are (T, n, ...)."""

    obs: np.ndarray  # (T, n, D)
    actions: np.ndarray  # (T, n) raw actions: z (gaussian) or bin index (categorical)
    actions_deg: np.ndarray  # (T, n) what the env received, degrees
    rewards: np.ndarray  # (T, n) env rewards
    terminated: np.ndarray  # (T, n) bool
    truncated: np.ndarray  # (T, n) bool
    end: np.ndarray  # (T, n) end codes
    next_values: np.ndarray  # (T, n) V(s_{t+1}) from the critic (true last state where truncated)
    values: np.ndarray  # (T, n) V(s_t)
    episode_returns: list  # env returns of episodes finished in this batch
    episode_ends: list  # their end codes


def sample_action(dist: torch.distributions.Distribution, gen: torch.Generator) -> torch.Tensor:
    """Draw from ``dist`` with an explicit generator (Normal or Categorical)."""
    if isinstance(dist, torch.distributions.Normal):
        return dist.loc + dist.scale * torch.randn(dist.loc.shape, generator=gen)
    return torch.multinomial(dist.probs, 1, generator=gen).squeeze(-1)


class EpisodeTracker:
    """Running env returns per vessel, emitted when an episode ends."""

    def __init__(self, n: int):
        self.ret = np.zeros(n)

    def update(self, reward, done, end, returns: list, ends: list) -> None:
        self.ret += reward
        for i in np.flatnonzero(done):
            returns.append(float(self.ret[i]))
            ends.append(int(end[i]))
            self.ret[i] = 0.0


def collect(actor: nn.Module, critic: nn.Module, venv, obs: np.ndarray, n_steps: int,
            gen: torch.Generator, tracker: EpisodeTracker, value_scale: float = 1.0):
    """Run the stochastic policy for ``n_steps``; returns ``(Rollout, last_obs)``."""
    n, d = obs.shape
    buf = {k: [] for k in ("obs", "act", "deg", "rew", "term", "trunc", "end", "final", "final_mask")}
    returns, ends = [], []
    with torch.no_grad():
        for _ in range(n_steps):
            o = torch.as_tensor(obs)
            a = sample_action(actor.dist(o), gen)
            deg = actor.to_degrees(a)
            nobs, r, term, trunc, info = venv.step(deg)
            done = term | trunc
            tracker.update(r, done, info["end"], returns, ends)
            buf["obs"].append(obs); buf["act"].append(a.numpy()); buf["deg"].append(deg)
            buf["rew"].append(r); buf["term"].append(term); buf["trunc"].append(trunc)
            buf["end"].append(info["end"]); buf["final"].append(info["final_obs"][trunc])
            buf["final_mask"].append(trunc)
            obs = nobs
        obs_arr = np.stack(buf["obs"])
        all_obs = torch.as_tensor(np.concatenate([obs_arr.reshape(-1, d), obs]))
        v = (critic(all_obs) / value_scale).numpy().reshape(n_steps + 1, n)
        next_v = v[1:].copy()
        trunc_arr = np.stack(buf["trunc"])
        finals = [f for f in buf["final"] if len(f)]
        if finals:
            next_v[trunc_arr] = (critic(torch.as_tensor(np.concatenate(finals))) / value_scale).numpy()
    ro = Rollout(obs=obs_arr, actions=np.stack(buf["act"]), actions_deg=np.stack(buf["deg"]),
                 rewards=np.stack(buf["rew"]), terminated=np.stack(buf["term"]), truncated=trunc_arr,
                 end=np.stack(buf["end"]), next_values=next_v, values=v[:-1],
                 episode_returns=returns, episode_ends=ends)
    return ro, obs


def compute_gae(rewards: np.ndarray, values: np.ndarray, next_values: np.ndarray,
                dones: np.ndarray, gamma: float, lam: float) -> tuple[np.ndarray, np.ndarray]:
    """GAE over (T, n) arrays. ``next_values[t]`` is the bootstrap after step t (already the
    absorbing value at terminations and V(last state) at truncations); ``dones[t]`` cuts the
    lambda-trace. Returns ``(advantages, returns)``."""
    T = rewards.shape[0]
    adv = np.zeros_like(rewards, dtype=np.float64)
    last = np.zeros(rewards.shape[1:])
    for t in reversed(range(T)):
        delta = rewards[t] + gamma * next_values[t] - values[t]
        last = delta + gamma * lam * (1.0 - dones[t]) * last
        adv[t] = last
    return adv, adv + values


def _set_flat(params, vector: torch.Tensor) -> None:
    i = 0
    for p in params:
        n = p.numel()
        p.data.copy_(vector[i:i + n].view_as(p))
        i += n


def trpo_step(actor: nn.Module, obs: torch.Tensor, actions: torch.Tensor, advantages: torch.Tensor,
              cfg: TRPOConfig) -> dict:
    """One trust-region update of every parameter of ``actor`` (log-std included)."""
    params = [p for p in actor.parameters() if p.requires_grad]
    out = actor(obs)  # one forward gives the old distribution and the surrogate's gradient
    old_dist = actor.dist_from(out.detach())
    old_logp = old_dist.log_prob(actions)

    def surrogate_and_kl(dist):
        ratio = torch.exp(dist.log_prob(actions) - old_logp)
        return (ratio * advantages).mean(), torch.distributions.kl_divergence(old_dist, dist).mean()

    surr, _ = surrogate_and_kl(actor.dist_from(out))
    g = flat(torch.autograd.grad(surr, params))
    s, shs = natural_direction(actor, obs[:: cfg.fisher_subsample], g, cfg.cg_damping, cfg.cg_iters,
                               cfg.fisher_form)
    old = flat([p.data for p in params]).clone()
    info = {"accepted": False, "kl": 0.0, "improvement": 0.0, "backtracks": cfg.line_search_steps}
    if not np.isfinite(shs) or shs <= 0:
        return info
    full_step = np.sqrt(2 * cfg.max_kl / shs) * s
    surr_old = float(surr.detach())
    with torch.no_grad():
        for k in range(cfg.line_search_steps):
            _set_flat(params, old + (cfg.line_search_shrink ** k) * full_step)
            new_surr, new_kl = surrogate_and_kl(actor.dist(obs))
            improve = float(new_surr) - surr_old
            if float(new_kl) <= cfg.max_kl and improve > 0 and np.isfinite(improve):
                return {"accepted": True, "kl": float(new_kl), "improvement": improve, "backtracks": k}
        _set_flat(params, old)  # no candidate passed: revert
    return info


def critic_optimizer(critic: nn.Module, cfg: TRPOConfig) -> torch.optim.Optimizer:
    """Adam for the critic; the fused kernel is one pass over the weights (same update rule)."""
    return torch.optim.Adam(critic.parameters(), lr=cfg.vf_lr, fused=True)


def fit_value(critic: nn.Module, opt: torch.optim.Optimizer, obs: torch.Tensor, targets: torch.Tensor,
              cfg: TRPOConfig, gen: torch.Generator) -> float:
    """Adam on the squared error of the (scaled) critic; returns the last epoch's mean loss."""
    n = obs.shape[0]
    loss_sum = 0.0
    for _ in range(cfg.vf_epochs):
        perm = torch.randperm(n, generator=gen)
        loss_sum, batches = 0.0, 0
        for i in range(0, n, cfg.vf_batch):
            idx = perm[i:i + cfg.vf_batch]
            loss = ((critic(obs[idx]) - targets[idx] * cfg.value_scale) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            loss_sum += float(loss.detach())
            batches += 1
        loss_sum /= max(batches, 1)
    return loss_sum


def absorbing_values(end: np.ndarray, terminated: np.ndarray, r_goal: float | np.ndarray,
                     r_fail: float | np.ndarray, gamma: float) -> np.ndarray:
    """Value of the absorbing state entered at each terminated step (0 elsewhere)."""
    v = np.where(end == END_GOAL, r_goal, r_fail) / (1.0 - gamma)
    return np.where(terminated & (end != END_NONE), v, 0.0)


def update(actor, critic, vf_opt, ro: Rollout, rewards: np.ndarray, terminal_values: np.ndarray,
           cfg: TRPOConfig, gen: torch.Generator) -> dict:
    """GAE + TRPO step + critic fit for a rollout whose rewards are ``rewards``."""
    next_v = np.where(ro.terminated, terminal_values, ro.next_values)
    dones = (ro.terminated | ro.truncated).astype(np.float64)
    adv, ret = compute_gae(rewards, ro.values, next_v, dones, cfg.gamma, cfg.gae_lambda)
    d = ro.obs.shape[-1]
    obs = torch.as_tensor(ro.obs.reshape(-1, d))
    acts = torch.as_tensor(ro.actions.reshape(-1))
    a = torch.as_tensor(adv.reshape(-1), dtype=torch.float32)
    a = (a - a.mean()) / (a.std() + 1e-8)
    info = trpo_step(actor, obs, acts, a, cfg)
    info["vf_loss"] = fit_value(critic, vf_opt, obs, torch.as_tensor(ret.reshape(-1), dtype=torch.float32),
                                cfg, gen)
    return info


def learn(actor, critic, venv, cfg: TRPOConfig, total_steps: int, gen: torch.Generator,
          r_goal_abs: float, r_fail_abs: float, progress=None) -> list[dict]:
    """Pure RL on the env's reward; returns one record per iteration."""
    vf_opt = critic_optimizer(critic, cfg)
    tracker = EpisodeTracker(venv.n)
    obs = venv.reset()
    log, steps = [], 0
    while steps < total_steps:
        ro, obs = collect(actor, critic, venv, obs, cfg.n_steps, gen, tracker, cfg.value_scale)
        steps += ro.rewards.size
        tv = absorbing_values(ro.end, ro.terminated, r_goal_abs, r_fail_abs, cfg.gamma)
        info = update(actor, critic, vf_opt, ro, ro.rewards, tv, cfg, gen)
        info.update(steps=steps, **episode_stats(ro))
        log.append(info)
        if progress is not None:
            progress(info)
    return log


def episode_stats(ro: Rollout) -> dict:
    ends = np.asarray(ro.episode_ends)
    return {"episodes": int(len(ends)),
            "env_return": float(np.mean(ro.episode_returns)) if len(ends) else float("nan"),
            "goal_rate": float(np.mean(ends == END_GOAL)) if len(ends) else float("nan")}
