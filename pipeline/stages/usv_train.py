"""Stage ``usv_train``: train one (setup, method, seed) policy, GAIL or pure-RL TRPO.

Writes ``<out_dir>/policy.pt`` (actor weights and what is needed to rebuild it) and
``<out_dir>/train_log.json`` (one record per iteration). Reads ``usv.env``, ``usv.reward``,
``usv.trpo``, ``usv.gail`` and ``usv.train``; GAIL also reads the demonstrations.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from pipeline import usv as usvlib
from pipeline.io import atomic_path, write_json
from pipeline.params import get, load_params
from pipeline.stages.common import set_threads
from pipeline.stages.usv_demos import OUT_DIR as DEMO_DIR, demo_path
from pipeline.usv import gail, trpo
from pipeline.usv.env import METHODS, SetupError, USVVecEnv, parse_setup
from pipeline.usv.expert import Demonstrations
from pipeline.usv.policy import Actor, Critic, Discriminator

MODEL_ROOT = Path("models/usv")


def load_usv(params_path: str | Path) -> dict[str, Any]:
    """The ``usv`` section of ``params_path``, with torch pinned to ``usv.train.torch_threads``."""
    usv = get(load_params(params_path), "usv", source=str(params_path))
    set_threads(int(get(usv, "train.torch_threads", source=f"{params_path}: usv")))
    return usv


def model_dir(root: str | Path, setup: str, method: str, seed: int) -> Path:
    return Path(root) / f"{setup}-{method}-{seed}"


def build_actor(meta: dict[str, Any]) -> Actor:
    return Actor(meta["obs_dim"], meta["radar_size"], meta["action_type"])


def load_actor(path: str | Path) -> tuple[Actor, dict[str, Any]]:
    blob = torch.load(Path(path) / "policy.pt", map_location="cpu", weights_only=True)
    actor = build_actor(blob["meta"])
    actor.load_state_dict(blob["state_dict"])
    return actor, blob["meta"]


def run(setup: str, method: str, seed: int, usv: dict[str, Any], demos_dir: str | Path = DEMO_DIR,
        out_dir: str | Path | None = None, progress: bool | None = None) -> dict[str, Any]:
    """Train and write the model; every option is checked before any training starts."""
    action_type, obs_kind = parse_setup(setup)
    if method not in METHODS:
        raise SetupError(f"unknown method '{method}'; valid: {', '.join(METHODS)}")
    env_cfg = usvlib.env_config(usv, obs_kind)
    reward_cfg = usvlib.reward_config(usv)
    tcfg = usvlib.trpo_config(usv)
    gcfg = usvlib.gail_config(usv)
    total_steps = int(get(usv, f"train.total_steps.{method}", source="usv"))
    radar_size = env_cfg.radar_size if obs_kind == "radar" else None
    demo = Demonstrations.load(demo_path(demos_dir, obs_kind), env_cfg) if method == "gail" else None
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        actor = Actor(env_cfg.obs_dim, radar_size, action_type, log_std_init=tcfg.log_std_init)
        critic = Critic(env_cfg.obs_dim, radar_size)
        disc = Discriminator(env_cfg.obs_dim, radar_size) if method == "gail" else None
    gen = torch.Generator().manual_seed(seed)
    venv = USVVecEnv(env_cfg, tcfg.n_envs, np.random.default_rng(seed), reward_cfg)
    bar = tqdm(total=total_steps, desc=f"{setup}/{method}/{seed}", unit="step",
               disable=(not sys.stderr.isatty()) if progress is None else not progress)

    def tick(info: dict) -> None:
        bar.update(info["steps"] - bar.n)
        bar.set_postfix(goal=f"{info['goal_rate']:.2f}", ret=f"{info['env_return']:.1f}")

    if method == "trpo":
        r_goal, r_fail = (reward_cfg.r_max, reward_cfg.r_min) if reward_cfg.absorbing else (0.0, 0.0)
        log = trpo.learn(actor, critic, venv, tcfg, total_steps, gen, r_goal, r_fail, tick)
    else:
        expert = gail.ExpertSet(demo.obs, demo.actions, demo.ends, action_type, gcfg.absorbing)
        log = gail.learn(actor, critic, disc, venv, expert, tcfg, gcfg, total_steps, gen, tick)
    bar.close()
    meta = {"setup": setup, "method": method, "seed": seed, "obs_kind": obs_kind, "action_type": action_type,
            "obs_dim": env_cfg.obs_dim, "radar_size": radar_size, "steps": log[-1]["steps"]}
    if out_dir is not None:
        with atomic_path(out_dir, directory=True) as tmp:
            torch.save({"state_dict": actor.state_dict(), "meta": meta}, tmp / "policy.pt")
            write_json(tmp / "train_log.json", log)
    return {"meta": meta, "log": log, "actor": actor}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--setup", required=True)
    parser.add_argument("--method", required=True, choices=list(METHODS))
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--demos", default=str(DEMO_DIR))
    parser.add_argument("--out-root", default=str(MODEL_ROOT))
    args = parser.parse_args(argv)
    usv = load_usv(args.params)
    out = model_dir(args.out_root, args.setup, args.method, args.seed)
    res = run(args.setup, args.method, args.seed, usv, args.demos, out)
    last = res["log"][-1]
    print(f"{out}: {last['steps']} steps, training goal rate {last['goal_rate']:.2f}")


if __name__ == "__main__":
    main()
