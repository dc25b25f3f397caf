"""The USV learning methods, one entry each: what the stage trains and what the report calls it.

Adding a method is its module under ``pipeline/usv/algorithms/`` plus one entry in ``METHODS``;
the train stage, the evaluation, the ablations and the report's rows read everything else from
here (the report also names ``bc`` for its title and paths panels: the method beyond the study).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import torch

from pipeline.usv.algorithms import bc, gail, trpo


@dataclass
class TrainingRun:
    """Everything one method's training needs, built by :func:`pipeline.usv.train.train_policy`."""

    actor: torch.nn.Module
    critic: torch.nn.Module
    discriminator: torch.nn.Module | None
    venv: Any
    demonstrations: Any  # pipeline.usv.expert.Demonstrations, for methods that learn from them
    action_type: str
    reward: Any  # RewardConfig
    trpo: trpo.TRPOConfig
    gail: gail.GAILConfig
    bc: bc.BCConfig
    total_steps: int
    generator: torch.Generator
    started: Callable[[], None] = lambda: None
    """called once the policy is initialised, before the first update (a learning curve's first point)"""


@dataclass(frozen=True)
class Method:
    label: str                 # the study's name for it in tables ("IL", "RL")
    demonstrations: bool       # learns from the expert's recordings
    learn: Callable[[TrainingRun, Callable | None], list[dict]]  # -> one record per iteration
    discriminator: bool = False  # trains a discriminator beside the policy (GAIL)


def _learn_trpo(run: TrainingRun, progress=None) -> list[dict]:
    r = run.reward
    r_goal, r_fail = (r.r_max, r.r_min) if r.absorbing else (0.0, 0.0)
    run.started()
    return trpo.learn(run.actor, run.critic, run.venv, run.trpo, run.total_steps, run.generator, r_goal, r_fail,
                      progress)


def _learn_gail(run: TrainingRun, progress=None) -> list[dict]:
    d = run.demonstrations
    if run.gail.bc_init:  # the policy starts from cloning the same demonstrations (gail module docstring)
        bc.learn(run.actor, d.obs, d.actions, run.action_type, run.bc, run.gail.bc_init, run.generator)
    run.started()
    expert = gail.ExpertSet(d.obs, d.actions, d.ends, run.action_type, run.gail.absorbing)
    return gail.learn(run.actor, run.critic, run.discriminator, run.venv, expert, run.trpo, run.gail,
                      run.total_steps, run.generator, progress)


def _learn_bc(run: TrainingRun, progress=None) -> list[dict]:
    d = run.demonstrations
    run.started()
    return bc.learn(run.actor, d.obs, d.actions, run.action_type, run.bc, run.total_steps, run.generator, progress)


METHODS: dict[str, Method] = {
    "gail": Method(label="IL", demonstrations=True, learn=_learn_gail, discriminator=True),
    "trpo": Method(label="RL", demonstrations=False, learn=_learn_trpo),
    "bc": Method(label="BC", demonstrations=True, learn=_learn_bc),  # beyond the study
}
