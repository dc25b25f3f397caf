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
from pipeline.usv.env import EnvConfig, Scenario, SetupError, USVVecEnv, parse_setup
from pipeline.usv.evaluate import evaluate_policy, validation_scenario
from pipeline.usv.expert import Demonstrations, collect_demonstrations
from pipeline.usv.policy import Actor, Critic, Discriminator

class LearningCurve:
    """First-pass success of the policy being trained, measured on fixed start sets (deterministic
    actions) at ``points`` evenly spaced budgets and before the first update (:meth:`start`): what shows whether a
    run had finished learning. Measuring draws no random number and changes no weight, so a run
    with a curve trains exactly as one without."""

    def __init__(self, actor: torch.nn.Module, cfg: EnvConfig, scenarios: dict[str, Scenario], total_steps: int,
                 points: int):
        self.actor, self.cfg, self.scenarios = actor, cfg, scenarios
        self.marks = [int(np.ceil(total_steps * i / points)) for i in range(1, points + 1)] if points else []
        self.records: list[dict[str, Any]] = []

    def start(self) -> None:
        """The first point, at 0 steps (after any initialisation of the policy, e.g. by cloning)."""
        if self.marks:
            self.measure(0)

    def measure(self, steps: int) -> None:
        was_training = self.actor.training
        rec: dict[str, Any] = {"steps": int(steps)}
        for name, scenario in self.scenarios.items():
            rec[name] = float(np.mean(evaluate_policy(self.actor, self.cfg, scenario=scenario)["success_first_pass"]))
        self.actor.train(was_training)
        self.records.append(rec)

    def __call__(self, steps: int) -> None:
        """Measure once when a training record's ``steps`` reaches the next mark (or several)."""
        if self.marks and steps >= self.marks[0]:
            while self.marks and steps >= self.marks[0]:
                self.marks.pop(0)
            self.measure(steps)


def curve_points(usv: dict[str, Any]) -> int:
    """``usv.train.curve_points``: learning-curve measurements per run (0: none)."""
    value = (usv.get("train") or {}).get("curve_points", 0)
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise SetupError(f"usv.train.curve_points: {value!r}; expected a whole number >= 0 (0: no learning curve)")
    return value


def curve_scenarios(usv: dict[str, Any], cfg: EnvConfig) -> dict[str, Scenario]:
    """The study's validation starts and the extended set (``usv.evaluate``), as the evaluation
    stage builds them, so that a curve's last point is the evaluation's deterministic rate."""
    return {"validation": validation_scenario(cfg, usvlib.episode_count(usv, "evaluate.n_episodes")),
            "extended": usvlib.start_set(usv, "extended").scenario(cfg)}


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
    Returns ``{"meta", "log", "curve", "actor"}``; ``meta`` is what :func:`pipeline.usv.policy.load_actor`
    needs, ``curve`` the :class:`LearningCurve` records (empty with ``usv.train.curve_points: 0``)."""
    action_type, obs_kind = parse_setup(setup)
    check_method(method)
    spec = METHODS[method]
    env_cfg = usvlib.env_config(usv, obs_kind)
    reward_cfg = usvlib.reward_config(usv)
    tcfg = usvlib.trpo_config(usv)
    gcfg = usvlib.gail_config(usv)
    total_steps = int(get(usv, f"train.total_steps.{method}", source="usv"))
    radar_size = env_cfg.radar_size if obs_kind == "radar" else None
    points = curve_points(usv)
    scenarios = curve_scenarios(usv, env_cfg) if points else {}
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

    curve = LearningCurve(actor, env_cfg, scenarios, total_steps, points)

    def tick(info: dict) -> None:
        curve(info["steps"])
        bar.update(info["steps"] - bar.n)
        shown = ({"goal": f"{info['goal_rate']:.2f}", "ret": f"{info['env_return']:.1f}"} if "goal_rate" in info
                 else {"loss": f"{info['loss']:.3f}", "match": f"{info['match']:.2f}"})
        if curve.records:
            shown["validation"] = f"{curve.records[-1]['validation']:.2f}"
        bar.set_postfix(shown)

    run = TrainingRun(actor=actor, critic=critic, discriminator=disc, venv=venv, demonstrations=demo,
                      action_type=action_type, reward=reward_cfg, trpo=tcfg, gail=gcfg, bc=usvlib.bc_config(usv),
                      total_steps=total_steps,
                      generator=gen, started=curve.start)
    log = spec.learn(run, tick)
    bar.close()
    meta = {"setup": setup, "method": method, "seed": seed, "obs_kind": obs_kind, "action_type": action_type,
            "obs_dim": env_cfg.obs_dim, "radar_size": radar_size, "steps": log[-1]["steps"]}
    return {"meta": meta, "log": log, "curve": curve.records, "actor": actor}
