"""The navigation training algorithms, one entry each: the schedule parser, the runner, the
training curves and the report read what an algorithm is from here.

Adding an algorithm takes, today: its module under ``pipeline/nav/algorithms/`` (a trainer with
``update(lr) -> dict``, ``state_dict()``, ``load_state_dict()``) and one entry in ``ALGORITHMS``;
its config dataclass as a field of :class:`pipeline.nav.schedule.TrainConfig` and its section in
``conf/train/default.yaml``; ``train.<section>`` in the train stage's params in ``dvc.yaml``; any
statistic it wants logged beyond the fixed keys of ``pipeline.nav.train._aggregate``; and a
schedule in ``conf/schedule/`` that names it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Protocol

import numpy as np
import torch

from pipeline.nav.algorithms.a2c import A2C
from pipeline.nav.algorithms.bc import BC
from pipeline.nav.algorithms.dagger import DAgger


class Trainer(Protocol):
    """One algorithm's training state around a shared network."""

    def update(self, lr: float) -> dict[str, Any]: ...  # one optimiser step; its statistics
    def state_dict(self) -> dict[str, Any]: ...
    def load_state_dict(self, state: dict[str, Any]) -> None: ...


@dataclass(frozen=True)
class Algorithm:
    label: str       # as the study names it in curves and tables
    colour: str      # in every figure that draws it
    unit: str        # which unit its budget counts: "frames" (train.frames_per_unit) or "samples"
    episodes: bool   # its updates run episodes (lengths, returns and success are logged)
    config: str      # its section of TrainConfig (train.<config>)
    make: Callable[..., Trainer]  # (model, scenes, bc_data, cfg: TrainConfig, gen, rng) -> Trainer


def _a2c(model, scenes, bc_data, cfg, gen: torch.Generator, rng: np.random.Generator) -> Trainer:
    return A2C(model, scenes, cfg.drl, cfg.env, gen)


def _bc(model, scenes, bc_data, cfg, gen: torch.Generator, rng: np.random.Generator) -> Trainer:
    return BC(model, scenes, bc_data, cfg.bc, rng)


def _dagger(model, scenes, bc_data, cfg, gen: torch.Generator, rng: np.random.Generator) -> Trainer:
    return DAgger(model, scenes, bc_data, cfg.dagger, rng, gen)


ALGORITHMS: dict[str, Algorithm] = {
    "drl": Algorithm(label="DRL", colour="tab:blue", unit="frames", episodes=True, config="drl", make=_a2c),
    "bc": Algorithm(label="IL (BC)", colour="tab:orange", unit="samples", episodes=False, config="bc", make=_bc),
    "dagger": Algorithm(label="IL (DAgger)", colour="tab:green", unit="samples", episodes=False, config="dagger",
                        make=_dagger),
}
ALIASES = {"a2c": "drl", "il": "bc"}  # other names a schedule may use


def canonical(name: str) -> str | None:
    """The registry name of ``name`` (an entry or an alias), or None."""
    return name if name in ALGORITHMS else ALIASES.get(name)
