"""Training schedules: ordered phases, each an algorithm and a budget; and the train config.

A schedule (``params.yaml`` key ``schedules.<name>``)::

    phases:
      - {algorithm: il, budget: {units: 1}}      # 'bc' and 'il' are the same algorithm
      - {algorithm: drl, budget: {frames: 200000}, lr: 3.0e-4}   # lr: optional, this phase's own
    scenes: [bathroom_02, ...]                    # optional; default: every scene of scenes.names

A budget is exactly one of ``frames`` (DRL: environment steps; BC: training samples),
``units`` (a DRL unit is ``train.frames_per_unit`` frames, an IL unit ``train.samples_per_unit``
samples; the study's units were one hour of each) or ``seconds`` (wall time; not deterministic).
A phase's ``lr``, when given, replaces its algorithm's ``train.<section>.lr`` for that phase only
(annealed the same way): a DRL phase that continues an imitation needs a smaller step than DRL
from scratch, or it rewrites the imitation within a hundred updates (benchmarks/drl_sweep.md).
Everything is checked, with the valid options named, before training starts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal, Mapping, Sequence

from pipeline.common.params import ConfigError, build_dataclass, reject_unknown_keys
from pipeline.nav.algorithms.a2c import A2CConfig
from pipeline.nav.algorithms.bc import BCConfig
from pipeline.nav.algorithms.dagger import DAggerConfig
from pipeline.nav.algorithms.gail import GAILConfig
from pipeline.nav.algorithms.registry import ALGORITHMS, ALIASES, canonical
from pipeline.nav.env import EnvConfig
from pipeline.nav.optim import RMSPropConfig
from pipeline.nav.quality import MonitorConfig

BUDGET_KINDS = ("frames", "units", "seconds")


@dataclass(frozen=True)
class Phase:
    algorithm: str  # a key of pipeline.nav.algorithms.registry.ALGORITHMS
    frames: int | None  # budget in frames, or None when budgeted in seconds
    seconds: float | None
    lr: float | None = None  # this phase's learning rate; None: its algorithm's section's lr

    def describe(self) -> str:
        budget = f"{self.frames} frames" if self.frames is not None else f"{self.seconds} s"
        return f"{self.algorithm} {budget}" + (f" at lr {self.lr:g}" if self.lr is not None else "")


@dataclass(frozen=True)
class Schedule:
    name: str
    phases: tuple[Phase, ...]
    scenes: tuple[str, ...]


def parse_schedule(name: str, cfg: Any, *, frames_per_unit: int, all_scenes: Sequence[str],
                   built_scenes: Sequence[str] | None = None, samples_per_unit: int | None = None) -> Schedule:
    """Validate ``schedules.<name>``; ``built_scenes``, when given, are the scenes with dumps.
    An IL unit is ``samples_per_unit`` samples (None: ``frames_per_unit``)."""
    where = f"schedules.{name}"
    if not isinstance(cfg, Mapping):
        raise ConfigError(f"{where}: expected a mapping with 'phases', got {type(cfg).__name__}")
    reject_unknown_keys(cfg, ("phases", "scenes"), where=where)
    phases_cfg = cfg.get("phases")
    if not isinstance(phases_cfg, Sequence) or isinstance(phases_cfg, str) or not phases_cfg:
        raise ConfigError(f"{where}.phases: expected a non-empty list of {{algorithm, budget}}")
    phases = []
    for i, ph in enumerate(phases_cfg):
        at = f"{where}.phases[{i}]"
        if not isinstance(ph, Mapping):
            raise ConfigError(f"{at}: expected a mapping {{algorithm, budget}}, got {ph!r}")
        reject_unknown_keys(ph, ("algorithm", "budget", "lr"), where=at)
        algo = ph.get("algorithm")
        algorithm = canonical(algo) if isinstance(algo, str) else None
        if algorithm is None:
            valid = sorted([*ALGORITHMS, *ALIASES])
            raise ConfigError(f"{at}.algorithm: unknown algorithm {algo!r}; valid: {', '.join(valid)}")
        budget = ph.get("budget")
        if not isinstance(budget, Mapping) or not budget:
            raise ConfigError(f"{at}: a phase needs a budget, one of: {', '.join(BUDGET_KINDS)} "
                              f"(e.g. budget: {{units: 1}})")
        kinds = [k for k in budget if k in BUDGET_KINDS]
        bad = [k for k in budget if k not in BUDGET_KINDS]
        if bad or len(kinds) != 1:
            raise ConfigError(f"{at}.budget: expected exactly one of {', '.join(BUDGET_KINDS)}; got {dict(budget)}")
        kind = kinds[0]
        value = budget[kind]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < float("inf"):
            raise ConfigError(f"{at}.budget.{kind}: must be a finite positive number, got {value!r}")
        lr = ph.get("lr")
        if lr is not None and (isinstance(lr, bool) or not isinstance(lr, (int, float)) or not 0 < lr < float("inf")):
            raise ConfigError(f"{at}.lr: must be a finite positive number or absent (the algorithm's own lr), got {lr!r}")
        lr = None if lr is None else float(lr)
        if kind == "seconds":
            phases.append(Phase(algorithm, None, float(value), lr))
        else:
            per_unit = samples_per_unit if ALGORITHMS[algorithm].unit == "samples" and samples_per_unit else frames_per_unit
            frames = int(round(value * per_unit)) if kind == "units" else int(value)
            if frames <= 0:
                raise ConfigError(f"{at}.budget.{kind}: {value} is less than one frame")
            phases.append(Phase(algorithm, frames, None, lr))
    scenes = cfg.get("scenes") or list(all_scenes)
    if isinstance(scenes, str):
        scenes = [scenes]
    valid = list(built_scenes) if built_scenes is not None else list(all_scenes)
    for s in scenes:
        if s not in valid:
            raise ConfigError(f"{where}.scenes: scene '{s}' is not built; valid: {', '.join(sorted(valid)) or 'none'}")
    if not scenes:
        raise ConfigError(f"{where}: no scenes to train on (scenes.names is empty)")
    return Schedule(name, tuple(phases), tuple(scenes))


def longest_prefix(schedule: Schedule, candidates: Sequence[Schedule]) -> Schedule | None:
    """The candidate with the most phases whose phases are the first phases of ``schedule``, on the
    same scenes: the schedule whose end state ``schedule`` can continue from
    (:func:`pipeline.nav.train.run_schedule`'s ``start_from``). ``schedule`` itself counts (all its
    phases done); of equal candidates the first wins; None when none begins it."""
    best: Schedule | None = None
    for c in candidates:
        k = len(c.phases)
        if c.scenes == schedule.scenes and schedule.phases[:k] == c.phases and (best is None or k > len(best.phases)):
            best = c
    return best


# -- the train config ---------------------------------------------------------------------------
STAGE_KEYS = ("seeds", "schedule_names", "prefixes", "datasets_seed")
"""keys of ``train`` that say which stages run, not how a network trains"""


@dataclass(frozen=True)
class TrainConfig:
    RANGES: ClassVar[dict[str, str]] = {
        "frames_per_unit": ">=1", "samples_per_unit": ">=1", "hidden": ">=1", "checkpoint_every_s": ">0",
        "checkpoint_every_updates": ">=0", "log_every_updates": ">=1"
    }
    """the range of each number (:func:`pipeline.common.params.check_range`)"""
    frames_per_unit: int = 21_504_000
    """environment steps in one DRL budget unit (the study: one hour of DRL)"""
    samples_per_unit: int | None = 3_000_000
    """training samples in one IL budget unit (the study: one hour of IL); None: frames_per_unit"""
    hidden: int = 512
    """width of every hidden layer (Zhu: 512)"""
    matmul_dtype: Literal["float32", "bfloat16"] = "bfloat16"
    """precision of the matmuls in training passes (DRL and BC): 'bfloat16' (mixed precision on the
    CPU's AMX/AVX512-BF16 units, float32 accumulation, ~6x float32 on this machine's GEMMs) or
    'float32'; parameters, gradients, optimizer state, softmax and losses are float32, and
    evaluation always runs in float32"""
    checkpoint_every_s: float = 60.0
    """write the resume checkpoint at least this often (at an update boundary)"""
    checkpoint_every_updates: int = 0
    """also every this many updates (0: off); used by tests"""
    log_every_updates: int = 5
    """one log record (averaged) per this many updates"""
    progress: bool = True
    """tqdm progress bars with frames/s"""
    env: EnvConfig = EnvConfig()
    monitor: MonitorConfig = MonitorConfig()
    drl: A2CConfig = A2CConfig()
    bc: BCConfig = BCConfig()
    dagger: DAggerConfig = DAggerConfig()
    gail: GAILConfig = GAILConfig()


def train_config(data: Mapping[str, Any] | None, where: str = "train") -> TrainConfig:
    """Build :class:`TrainConfig` from ``params['train']`` (keys not listed keep their defaults;
    ``seeds``, ``schedule_names``, ``prefixes`` and ``datasets_seed`` belong to the stages and are
    ignored here)."""
    data = {k: v for k, v in dict(data or {}).items() if k not in STAGE_KEYS}
    return build_dataclass(TrainConfig, data, where)


__all__ = ["ALGORITHMS", "BUDGET_KINDS", "Phase", "Schedule", "parse_schedule", "TrainConfig", "train_config",
           "RMSPropConfig", "A2CConfig", "BCConfig", "EnvConfig", "GAILConfig"]
