"""The training plan: which train stages run, and the settings each one reads.

``params.yaml``'s ``train_plan`` is derived from ``train`` and ``schedules`` while conf/ is
composed (the resolver ``nav_train_plan`` in ``conf/config.yaml``; ``python -m pipeline.config``
and ``dvc exp run -S`` register it, see :mod:`pipeline.config`), and never written by hand::

    train_plan:
      settings:                        # per schedule: what its training reads, and nothing else
        il1_drl1: {scenes, phases, train}
      prefix:                          # stage train_prefix@<key>: one schedule's end state
        il1-0: {schedule: il1, seed: 0}
      train:                           # stage train@<key>, continuing start's end state (start_file)
        il1_drl1-0: {schedule: il1_drl1, seed: 0, start: il1, start_file: models/nav/.end/seed0/il1.pt}

A schedule's ``settings`` are its scenes, its phases with their budgets in frames (units
resolved), and of ``train`` the keys every run reads (:data:`SHARED`, and ``bc.forms``, which the
quality monitor's BC probes use) plus the sections its algorithms read (``config`` and ``reads``
of each :data:`pipeline.nav.algorithms.registry.ALGORITHMS` entry). A train stage's only params
are its schedule's settings, and it depends on the one end state it continues, so a DRL-only
change (``train.drl.*``, ``train.env.*``, ``train.frames_per_unit``) reruns no IL or DAgger stage, and a change to BC's
settings no DRL 1. The stage builds its :class:`TrainConfig` from these settings alone
(:func:`scoped_config`): a section the schedule does not list stands in as :class:`Unlisted`,
which refuses to be read, so what a stage reads and what DVC tracks cannot drift apart.

``train.prefixes`` are the schedules that begin others; a trained schedule continues the longest
one that begins it. One that none begins trains from scratch: its ``start`` is null and its
``start_file`` the parameter stamp every stage depends on anyway.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any, Mapping, Sequence

from pipeline.common.layout import PARAMS_CHECKED, end_state_file
from pipeline.common.params import ConfigError

SHARED = ("hidden", "matmul_dtype", "log_every_updates", "monitor")
"""keys of ``train`` every training run reads (the unit sizes are not among them: a schedule's
settings hold its phases' budgets in frames, so ``train.frames_per_unit`` moves only the schedules
with DRL units)"""
UNITS = ("frames_per_unit", "samples_per_unit")
MONITOR_READS = {"bc": ("forms",)}
"""fields of sections the quality monitor reads whatever the algorithms (its BC probes' forms)"""
RUNTIME = ("checkpoint_every_s", "checkpoint_every_updates", "progress")
"""keys of ``train`` that change how a run is watched or resumed, never what it computes: a
stage reads them from ``train`` itself and DVC does not track them"""


def sections_read(algorithms: Sequence[str]) -> list[str]:
    """The TrainConfig sections that phases of ``algorithms`` read, in TrainConfig's field order."""
    from pipeline.nav.algorithms.registry import ALGORITHMS
    from pipeline.nav.schedule import TrainConfig

    wanted = {s for a in algorithms for s in (ALGORITHMS[a].config, *ALGORITHMS[a].reads)}
    return [f.name for f in dataclasses.fields(TrainConfig) if f.name in wanted]


def _plain(value: Any) -> Any:
    return json.loads(json.dumps(value))


def schedule_settings(schedule: Any, train: Mapping[str, Any]) -> dict[str, Any]:
    """The settings of one parsed schedule (:class:`pipeline.nav.schedule.Schedule`), from the
    ``train`` section of params.yaml."""
    algorithms = [p.algorithm for p in schedule.phases]
    sections = sections_read(algorithms)
    out: dict[str, Any] = {k: train[k] for k in SHARED if k in train}
    for section in sections:
        if section in train:
            out[section] = train[section]
    built = None
    for section, fields in MONITOR_READS.items():
        if section not in sections:
            from pipeline.nav.schedule import train_config

            built = built or train_config(train)  # the value the monitor reads, default or given
            out[section] = {f: getattr(getattr(built, section), f) for f in fields}
    return _plain({"scenes": list(schedule.scenes), "phases": [dataclasses.asdict(p) for p in schedule.phases],
                   "train": out})


def train_plan(params: Mapping[str, Any]) -> dict[str, Any]:
    """``train_plan`` for a composed configuration (see the module's docstring). Raises
    :class:`ConfigError` for a schedule or budget the train stage would refuse."""
    from pipeline.nav.schedule import longest_prefix, parse_schedule, train_config

    train = params["train"]
    cfg = train_config(train)
    schedules = params.get("schedules") or {}
    names = list(params["scenes"]["names"])
    trained = list(train.get("schedule_names", schedules))  # a caller's own params may leave these out
    prefixes = list(train.get("prefixes") or [])
    parsed = {}
    for name in dict.fromkeys([*prefixes, *trained]):
        if name not in schedules:
            raise ConfigError(f"unknown schedule {name!r}; valid: {', '.join(sorted(schedules))}")
        parsed[name] = parse_schedule(name, schedules[name], frames_per_unit=cfg.frames_per_unit,
                                      samples_per_unit=cfg.samples_per_unit, all_scenes=names)
    plan: dict[str, Any] = {"settings": {n: schedule_settings(s, train) for n, s in parsed.items()},
                            "prefix": {}, "train": {}}
    seeds = list(train.get("seeds", [0]))
    for seed in seeds:
        for p in prefixes:
            plan["prefix"][f"{p}-{seed}"] = {"schedule": p, "seed": seed}
    for seed in seeds:
        for name in trained:
            best = longest_prefix(parsed[name], [parsed[p] for p in prefixes])
            start = best.name if best is not None else None
            plan["train"][f"{name}-{seed}"] = {
                "schedule": name, "seed": seed, "start": start,
                "start_file": (end_state_file(start, seed) if start else PARAMS_CHECKED).as_posix()}
    return plan


def resolve_plan(_root_: Any) -> Any:
    """The OmegaConf resolver ``nav_train_plan``: :func:`train_plan` of the configuration being
    composed. A configuration the plan cannot be made from gives an empty plan; check_params then
    refuses it in one line (:func:`check_plan`), before any stage runs."""
    from omegaconf import OmegaConf

    params = {k: OmegaConf.to_container(_root_[k], resolve=True) for k in ("train", "schedules", "scenes")
              if k in _root_}
    try:
        plan = train_plan(params)
    except (ConfigError, KeyError, TypeError, ValueError):
        plan = {"settings": {}, "prefix": {}, "train": {}}
    return OmegaConf.create(plan)  # a node, so that OmegaConf.resolve (DVC's composition) can set it in place


def check_plan(params: Mapping[str, Any]) -> None:
    """``train_plan`` must be the plan of the rest of params.yaml (it is derived, never set)."""
    if params.get("train_plan") != train_plan(params):
        raise ConfigError("train_plan: does not match train and schedules (it is derived from them while conf/ is "
                          "composed); regenerate params.yaml with `python -m pipeline.config`, never edit train_plan")


class Unlisted:
    """A TrainConfig section that the schedule's settings do not hold: reading it is a bug (the
    stage would read a value DVC does not track), refused naming the section."""

    def __init__(self, section: str, allowed: Mapping[str, Any] | None = None) -> None:
        object.__setattr__(self, "_section", section)
        object.__setattr__(self, "_allowed", dict(allowed or {}))

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        allowed = object.__getattribute__(self, "_allowed")
        if name in allowed:
            return allowed[name]
        section = object.__getattribute__(self, "_section")
        raise ConfigError(f"train.{section}.{name}: read by a run whose schedule's settings do not list "
                          f"train.{section} (pipeline/nav/plan.py: the registry entry's `reads`)")

    def __repr__(self) -> str:
        return f"Unlisted({object.__getattribute__(self, '_section')!r})"


def scoped_config(settings: Mapping[str, Any], algorithms: Sequence[str],
                  runtime: Mapping[str, Any] | None = None) -> Any:
    """The TrainConfig of one schedule's settings (``train_plan.settings.<name>.train``, for a
    schedule of ``algorithms``) plus the :data:`RUNTIME` keys of ``runtime``; every section they do
    not hold is :class:`Unlisted` (the monitor's fields of one readable)."""
    from pipeline.nav.schedule import TrainConfig, train_config

    sections = set(sections_read(algorithms))
    data = {k: v for k, v in settings.items() if k in SHARED or k in sections}
    extra = {k: v for k, v in (runtime or {}).items() if k in RUNTIME}
    cfg = train_config({**data, **extra}, where="train_plan.settings.train")
    unlisted: dict[str, Any] = {k: None for k in UNITS}  # resolved into the phases' frames; nothing reads them
    for f in dataclasses.fields(TrainConfig):
        if f.name in SHARED or f.name in sections or not dataclasses.is_dataclass(getattr(cfg, f.name)):
            continue
        given = {k: v for k, v in (settings.get(f.name) or {}).items() if k in MONITOR_READS.get(f.name, ())}
        typed = getattr(train_config({f.name: given}, where="train_plan.settings.train"), f.name)
        allowed = {k: getattr(typed, k) for k in given}
        unlisted[f.name] = Unlisted(f.name, allowed)
    return dataclasses.replace(cfg, **unlisted)


def config_blob(cfg: Any) -> dict[str, Any]:
    """The TrainConfig's values that a run's results depend on, as plain data: every field but
    :data:`RUNTIME`, of a section that is :class:`Unlisted` only its readable fields (the resume
    and prefix hashes)."""
    out = {}
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if f.name in RUNTIME:
            continue
        if isinstance(value, Unlisted):
            allowed = object.__getattribute__(value, "_allowed")
            if allowed:
                out[f.name] = dict(allowed)
            continue
        out[f.name] = dataclasses.asdict(value) if dataclasses.is_dataclass(value) else value
    return out


def phase_blob(blob: Mapping[str, Any], algorithms: Sequence[str]) -> dict[str, Any]:
    """Of :func:`config_blob`, what phases of ``algorithms`` read: the shared keys, the monitor's
    fields, and those algorithms' sections (the end state after them depends on nothing else)."""
    sections = set(sections_read(algorithms))
    out = {}
    for k, v in blob.items():
        if k in SHARED or k in sections:
            out[k] = v
        elif k in MONITOR_READS and isinstance(v, Mapping):
            out[k] = {f: v[f] for f in MONITOR_READS[k] if f in v}
    return out
