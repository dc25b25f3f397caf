"""The navigation training algorithms, one entry each: the schedule parser, the runner, the
training curves, the training plan and the report read what an algorithm is from here.

Adding an algorithm takes its module under ``pipeline/nav/algorithms/`` (a :class:`Trainer`, with
its config dataclass holding ``lr`` and ``anneal_lr``), one entry in ``ALGORITHMS`` (with the
statistics it wants logged beyond :data:`LOGGED`, and the other config sections it reads), and its
config: a field of :class:`pipeline.nav.schedule.TrainConfig` and its section in
``conf/train/default.yaml``. The train stages' params follow by themselves (``train_plan``,
:mod:`pipeline.nav.plan`); the module joins the deps of the stages that import the registry
(``tests/foundation/test_dvc_deps.py`` names them). A schedule in ``conf/schedule/`` or an
override names it. GAIL (``gail.py``) was added when dvc.yaml still listed every section by hand:
6 files outside the tests then, 5 now, plus the reward hook it needed once (``A2C.rollout_rewards``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Protocol

import numpy as np
import torch

from pipeline.nav.algorithms.a2c import A2C
from pipeline.nav.algorithms.bc import BC
from pipeline.nav.algorithms.dagger import DAgger
from pipeline.nav.algorithms.gail import GAIL


LOGGED = ("loss", "policy_loss", "value_loss", "entropy", "accuracy", "lr", "grad_norm")
"""the statistics of an update that the training log averages (over ``train.log_every_updates``)"""


class Trainer(Protocol):
    """One algorithm's training state around a shared network: what
    :func:`pipeline.nav.train.run_schedule` asks of it, and all it asks.

    - ``update(lr)`` makes one optimiser step at learning rate ``lr`` (run_schedule computes it from
      the algorithm's config section: ``lr``, annealed linearly to 0 over the phase when
      ``anneal_lr``) and returns its statistics: ``frames`` (required, > 0: the environment steps
      or training samples it consumed, counted against the phase's budget), any of :data:`LOGGED`,
      and, for an algorithm with ``episodes=True``, ``episodes``: the lists ``length``, ``return``
      and ``reached`` of the episodes that ended in it. Other keys are ignored.
    - ``state_dict()`` / ``load_state_dict()`` hold everything beyond the network and the two
      random generators (run_schedule checkpoints those) that a resumed phase needs to continue
      exactly: optimiser state, agents, datasets, positions in an epoch.
    """

    def update(self, lr: float) -> dict[str, Any]: ...
    def state_dict(self) -> dict[str, Any]: ...
    def load_state_dict(self, state: dict[str, Any]) -> None: ...


def check_update(name: str, stats: Any) -> None:
    """Refuse an update whose statistics break the :class:`Trainer` protocol, naming what is wrong."""
    import numbers

    frames = stats.get("frames") if isinstance(stats, dict) else None
    if not isinstance(frames, numbers.Integral) or isinstance(frames, bool) or frames <= 0:
        got = frames if isinstance(stats, dict) else type(stats).__name__
        raise TypeError(f"algorithm {name!r}: update() must return a dict with 'frames', a whole number > 0; got {got!r}")
    if ALGORITHMS[name].episodes:
        ep = stats.get("episodes")
        if not isinstance(ep, dict) or not {"length", "return", "reached"} <= set(ep):
            raise TypeError(f"algorithm {name!r} runs episodes: update() must return 'episodes' with the lists "
                            f"'length', 'return' and 'reached'; got {ep!r:.80}")


@dataclass(frozen=True)
class Algorithm:
    label: str       # as the study names it in curves and tables
    colour: str      # in every figure that draws it
    unit: str        # which unit its budget counts: "frames" (train.frames_per_unit) or "samples"
    episodes: bool   # its updates run episodes (lengths, returns and success are logged)
    config: str      # its section of TrainConfig (train.<config>)
    make: Callable[..., Trainer]  # (model, scenes, bc_data, cfg: TrainConfig, gen, rng) -> Trainer
    logged: tuple[str, ...] = ()  # statistics of its updates the training log averages beyond LOGGED
    reads: tuple[str, ...] = ()
    """the sections of TrainConfig ``make`` reads besides ``config`` (a train stage's params are
    these sections of the algorithms it runs, and nothing else: pipeline.nav.plan)"""


def _a2c(model, scenes, bc_data, cfg, gen: torch.Generator, rng: np.random.Generator) -> Trainer:
    return A2C(model, scenes, cfg.drl, cfg.env, gen)


def _bc(model, scenes, bc_data, cfg, gen: torch.Generator, rng: np.random.Generator) -> Trainer:
    return BC(model, scenes, bc_data, cfg.bc, rng)


def _dagger(model, scenes, bc_data, cfg, gen: torch.Generator, rng: np.random.Generator) -> Trainer:
    return DAgger(model, scenes, bc_data, cfg.dagger, rng, gen)


def _gail(model, scenes, bc_data, cfg, gen: torch.Generator, rng: np.random.Generator) -> Trainer:
    return GAIL(model, scenes, bc_data, cfg.drl, cfg.gail, cfg.env, gen)


ALGORITHMS: dict[str, Algorithm] = {
    "drl": Algorithm(label="DRL", colour="tab:blue", unit="frames", episodes=True, config="drl", make=_a2c,
                     reads=("env",)),
    "bc": Algorithm(label="IL (BC)", colour="tab:orange", unit="samples", episodes=False, config="bc", make=_bc),
    "dagger": Algorithm(label="IL (DAgger)", colour="tab:green", unit="samples", episodes=False, config="dagger",
                        make=_dagger, logged=("beta", "expert_share", "dataset_size", "round")),
    "gail": Algorithm(label="GAIL", colour="tab:purple", unit="frames", episodes=True, config="gail", make=_gail,
                      logged=("d_loss", "d_expert", "d_policy", "gail_reward"), reads=("drl", "env")),
}
ALIASES = {"a2c": "drl", "il": "bc"}  # other names a schedule may use


def canonical(name: str) -> str | None:
    """The registry name of ``name`` (an entry or an alias), or None."""
    return name if name in ALGORITHMS else ALIASES.get(name)
