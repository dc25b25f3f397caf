"""Learning cross-check: our TRPO and sb3-contrib's TRPO on the USV task, same budget and settings.

  python benchmarks/usv_crosscheck.py                       # gaussian_positional, seeds 0 1 2
  python benchmarks/usv_crosscheck.py --setups gaussian_positional gaussian_radar

Both learn the pure-RL reward (``usv.reward`` of params.yaml) for ``usv.train.total_steps.trpo``
steps with the ``usv.trpo`` settings and the study's networks, and are scored on the 15 validation
starts (deterministic actions; success = within 10 m of the goal, never within 10 m of the pole).

sb3 is given the same MDP as ours through two wrappers:

* actions rescaled to [-1, 1]: ours maps its Gaussian sample ``z`` to ``30 clip(z, -1, 1)``
  degrees, so the initial std of 0.61 means 18 degrees; on the raw Box(-30, 30) it would be 0.6
  degrees;
* absorbing ends: on a termination the reward gains ``gamma r_abs / (1 - gamma)``, the value of
  the absorbing state that our TRPO bootstraps with (goal: ``r_max = 0``; collision or leaving
  the area: ``r_min``, see :mod:`pipeline.usv.algorithms.trpo`). sb3 bootstraps a termination with 0, and as
  every step of this reward costs between 0 and -3, a crash is then the cheapest way out.
  ``--sb3-plain`` also runs sb3 without this wrapper to show what that does.

Not a test: it trains 2 x seeds policies per setup (about a minute each for radar under sb3).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch

from pipeline import usv as usvlib
from pipeline.common.params import get, load_params
from pipeline.usv import evaluate, trpo
from pipeline.usv.env import END_GOAL, END_NAMES, MAX_ADJUST_DEG, USVEnv, USVVecEnv, parse_setup
from pipeline.usv.policy import Actor, Critic

try:
    from usv_bench import sb3_trpo
except ImportError:  # run as a module from the repository root
    from benchmarks.usv_bench import sb3_trpo


class AbsorbingEnds(gym.Wrapper):
    """Adds the absorbing state's discounted value to the reward of a terminating step."""

    def __init__(self, env: USVEnv, gamma: float, r_goal: float, r_fail: float):
        super().__init__(env)
        self.gamma, self.r_goal, self.r_fail = gamma, r_goal, r_fail

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated:
            r_abs = self.r_goal if info["end"] == END_NAMES[END_GOAL] else self.r_fail
            reward += self.gamma * r_abs / (1.0 - self.gamma)
        return obs, reward, terminated, truncated, info


def train_ours(setup: str, seed: int, usv: dict) -> tuple[float, dict]:
    action_type, obs_kind = parse_setup(setup)
    env_cfg, reward_cfg, tcfg = usvlib.env_config(usv, obs_kind), usvlib.reward_config(usv), usvlib.trpo_config(usv)
    radar = env_cfg.radar_size if obs_kind == "radar" else None
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        actor = Actor(env_cfg.obs_dim, radar, action_type, log_std_init=tcfg.log_std_init)
        critic = Critic(env_cfg.obs_dim, radar)
    venv = USVVecEnv(env_cfg, tcfg.n_envs, np.random.default_rng(seed), reward_cfg)
    t0 = time.perf_counter()
    trpo.learn(actor, critic, venv, tcfg, int(get(usv, "train.total_steps.trpo", source="usv")),
               torch.Generator().manual_seed(seed), reward_cfg.r_max, reward_cfg.r_min)
    return time.perf_counter() - t0, evaluate.evaluate_policy(actor, env_cfg)


def train_sb3(setup: str, seed: int, usv: dict, absorbing: bool) -> tuple[float, dict]:
    from stable_baselines3.common.vec_env import DummyVecEnv

    action_type, obs_kind = parse_setup(setup)
    if action_type != "gaussian":
        raise SystemExit(f"{setup}: the cross-check covers the Gaussian setups only")
    env_cfg, reward_cfg, tcfg = usvlib.env_config(usv, obs_kind), usvlib.reward_config(usv), usvlib.trpo_config(usv)
    radar = env_cfg.radar_size if obs_kind == "radar" else None

    def build():
        unit = np.ones(1, dtype=np.float32)
        env = gym.wrappers.RescaleAction(USVEnv(env_cfg, reward=reward_cfg), -unit, unit)
        return AbsorbingEnds(env, tcfg.gamma, reward_cfg.r_max, reward_cfg.r_min) if absorbing else env

    venv = DummyVecEnv([build] * tcfg.n_envs)
    venv.seed(seed)
    model = sb3_trpo(venv, radar, tcfg, seed)
    t0 = time.perf_counter()
    model.learn(total_timesteps=int(get(usv, "train.total_steps.trpo", source="usv")))
    elapsed = time.perf_counter() - t0

    def act(batch):
        action, _ = model.predict(batch.observe(), deterministic=True)
        return MAX_ADJUST_DEG * np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0)

    return elapsed, evaluate.rollout_paths(env_cfg, evaluate.validation_scenario(env_cfg), act)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--setups", nargs="+", default=["gaussian_positional"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--sb3-plain", action="store_true", help="also run sb3 without the absorbing-end wrapper")
    parser.add_argument("--params", default="params.yaml")
    args = parser.parse_args()
    torch.set_num_threads(1)
    usv = load_params(args.params)["usv"]
    runs = [("ours", lambda s, k: train_ours(s, k, usv)),
            ("sb3-contrib", lambda s, k: train_sb3(s, k, usv, absorbing=True))]
    if args.sb3_plain:
        runs.append(("sb3-contrib, terminations bootstrap 0", lambda s, k: train_sb3(s, k, usv, absorbing=False)))
    steps = int(get(usv, "train.total_steps.trpo", source="usv"))
    print(f"pure-RL TRPO, {steps} steps per run, validation success over 15 starts")
    for setup in args.setups:
        for name, fn in runs:
            rates, ends, secs = [], {}, 0.0
            for seed in args.seeds:
                elapsed, ev = fn(setup, seed)
                secs += elapsed
                rates.append(100.0 * np.mean(ev["success"]))
                for e in ev["end"]:
                    ends[e] = ends.get(e, 0) + 1
            per_seed = ", ".join(f"{r:.1f}" for r in rates)
            print(f"{setup:22s} {name:38s} success {np.mean(rates):5.1f} % (seeds {per_seed}); ends {ends}; "
                  f"training {secs / len(args.seeds):.0f} s per run", flush=True)


if __name__ == "__main__":
    main()
