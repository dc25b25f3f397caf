"""Training one USV policy, and recording the expert's demonstrations it may learn from.

Pure library code: the stages ``usv_demos``, ``usv_train`` and ``usv_ablation`` call these with
the ``usv`` section of the parameters and write what they return.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch

from pipeline import usv as usvlib
from pipeline.common.layout import demo_path
from pipeline.common.params import get
from pipeline.common.progress import bar as tqdm
from pipeline.usv.algorithms.registry import METHODS, TrainingRun
from pipeline.usv.env import SetupError, USVVecEnv, parse_setup
from pipeline.usv.expert import Demonstrations, collect_demonstrations
from pipeline.usv.policy import Actor, Critic, Discriminator


def check_method(method: str) -> None:
    if method not in METHODS:
        raise SetupError(f"unknown method '{method}'; valid: {', '.join(METHODS)}")


def record_demonstrations(usv: dict[str, Any]) -> dict[str, Demonstrations]:
    """The expert's recordings, once per observation kind (the same trajectories)."""
    cfgs = {kind: usvlib.env_config(usv, kind) for kind in ("radar", "positional")}
    return collect_demonstrations(cfgs, usvlib.expert_config(usv), np.random.default_rng(int(usv["seed"])),
                                  gap=usvlib.demo_gap_config(usv))


def train_policy(setup: str, method: str, seed: int, usv: dict[str, Any], demos_dir: str | Path,
                 progress: bool | None = None) -> dict[str, Any]:
    """Train one (setup, method, seed) policy; every option is checked before any training starts.
    Returns ``{"meta", "log", "actor"}``; ``meta`` is what :func:`pipeline.usv.policy.load_actor` needs."""
    action_type, obs_kind = parse_setup(setup)
    check_method(method)
    spec = METHODS[method]
    env_cfg = usvlib.env_config(usv, obs_kind)
    reward_cfg = usvlib.reward_config(usv)
    tcfg = usvlib.trpo_config(usv)
    gcfg = usvlib.gail_config(usv)
    total_steps = int(get(usv, f"train.total_steps.{method}", source="usv"))
    radar_size = env_cfg.radar_size if obs_kind == "radar" else None
    demo = Demonstrations.load(demo_path(demos_dir, obs_kind), env_cfg) if spec.demonstrations else None
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        actor = Actor(env_cfg.obs_dim, radar_size, action_type, log_std_init=tcfg.log_std_init)
        critic = Critic(env_cfg.obs_dim, radar_size)
        disc = Discriminator(env_cfg.obs_dim, radar_size) if spec.discriminator else None
    gen = torch.Generator().manual_seed(seed)
    venv = USVVecEnv(env_cfg, tcfg.n_envs, np.random.default_rng(seed), reward_cfg)
    bar = tqdm(total=total_steps, desc=f"{setup}/{method}/{seed}", unit="step",
               disable=False if progress is None else not progress)

    def tick(info: dict) -> None:
        bar.update(info["steps"] - bar.n)
        if "goal_rate" in info:
            bar.set_postfix(goal=f"{info['goal_rate']:.2f}", ret=f"{info['env_return']:.1f}")
        else:
            bar.set_postfix(loss=f"{info['loss']:.3f}", match=f"{info['match']:.2f}")

    run = TrainingRun(actor=actor, critic=critic, discriminator=disc, venv=venv, demonstrations=demo,
                      action_type=action_type, reward=reward_cfg, trpo=tcfg, gail=gcfg, bc=usvlib.bc_config(usv),
                      total_steps=total_steps,
                      generator=gen)
    log = spec.learn(run, tick)
    bar.close()
    meta = {"setup": setup, "method": method, "seed": seed, "obs_kind": obs_kind, "action_type": action_type,
            "obs_dim": env_cfg.obs_dim, "radar_size": radar_size, "steps": log[-1]["steps"]}
    return {"meta": meta, "log": log, "actor": actor}
