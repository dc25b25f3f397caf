"""The coverage ladder: success on unseen targets against the number of training targets per scene.

Zhu et al. (ICRA 2017, the target-generalisation figure) show success on new targets growing with
the number of targets trained. A *rung* ``T`` trains a schedule with ``T`` training targets per
scene (a whole number, a fraction of the scene's non-evaluation states, or None: every one, the
forms of ``splits.num_train_targets``) and scores it on split ``k``'s own unseen evaluation
targets and starts, so every rung of a seed is scored on the same trials. A rung's training
targets are a seeded draw from the states that are not evaluation targets, nested: a smaller
rung's targets are among every larger rung's. Each trial also records how many steps the unseen
target lies from the nearest training target, the distance Zhu's figure groups by.

Opt-in: ``coverage.seeds: []`` (the default) defines no stage. Stage ``coverage@<seed>-<rung>-<schedule>``
trains and evaluates one schedule at one rung (:mod:`pipeline.stages.coverage`);
``coverage_report@<seed>`` draws the ladder (:mod:`pipeline.stages.coverage_report`, with
:mod:`pipeline.nav.ladder`, kept apart so that a change to the table reruns no training).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from pipeline.common.params import ConfigError, check_choice
from pipeline.common.seeding import derive_seed
from pipeline.nav.splits import Split, train_target_count

NAME = "coverage"
"""the config section, and the stage names' stem"""
COVERAGE = Path("data/coverage")
"""coverage@<seed>-<rung>-<schedule>: seed<seed>/T<rung>/<schedule>/ (episodes, splits, summary, model)"""
COVERAGE_REPORTS = Path("reports/coverage")
"""coverage_report@<seed>: seed<seed>/ (ladder.md, ladder.csv, ladder.png)"""
ALL = ("None", "null", "all")
"""how a rung of every non-evaluation state may be spelled (DVC writes YAML's null as None)"""


def parse_rung(text: Any) -> int | float | None:
    """A rung as given on the command line or in ``coverage.rungs``: a whole number, a fraction in
    (0, 1), or None (every state; also spelled ``null`` or ``all``)."""
    if text is None or (isinstance(text, str) and text in ALL):
        return None
    if isinstance(text, bool):
        raise ConfigError(f"coverage.rungs: {text!r}; expected a whole number, a fraction in (0, 1) or null")
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ConfigError(f"coverage.rungs: {text!r}; expected a whole number, a fraction in (0, 1) or null "
                          "(every non-evaluation state)") from None
    if value.is_integer() and value >= 1:
        return int(value)
    if 0 < value < 1:
        return value
    raise ConfigError(f"coverage.rungs: {text!r}; expected a whole number >= 1, a fraction in (0, 1) or null")


def rung_label(rung: int | float | None) -> str:
    """How a rung is shown: ``all`` for every state, else its value."""
    return "all" if rung is None else str(rung)


def rung_dir(seed: int, rung: Any, schedule: str, root: str | Path = ".") -> Path:
    """The stage's output folder; ``rung`` as dvc.yaml renders ``${item.rung}`` (a null rung: ``None``)."""
    return Path(root) / COVERAGE / f"seed{int(seed)}" / f"T{rung}" / schedule


def report_dir(seed: int, root: str | Path = ".") -> Path:
    return Path(root) / COVERAGE_REPORTS / f"seed{int(seed)}"


def check_coverage(params: Mapping[str, Any]) -> list[int | float | None]:
    """``coverage``: ``seeds`` (a list, each one of ``train.seeds``, whose splits the ladder uses),
    ``rungs`` (distinct, each a valid ``splits.num_train_targets``; at least one when seeds are
    given), ``schedules`` (of ``schedules``, each training on every scene), ``short_cap`` (a whole
    number of steps, at most the evaluation's cap). Returns the parsed rungs."""
    cfg = params.get(NAME)
    if not isinstance(cfg, Mapping):
        raise ConfigError(f"{NAME}: {cfg!r}; expected a section with seeds, rungs, schedules and short_cap")
    seeds, rungs, schedules = cfg.get("seeds"), cfg.get("rungs"), cfg.get("schedules")
    if not isinstance(seeds, list) or any(isinstance(s, bool) or not isinstance(s, int) for s in seeds):
        raise ConfigError(f"{NAME}.seeds: {seeds!r}; expected a list of training seeds ([] runs no ladder)")
    train_seeds = list((params.get("train") or {}).get("seeds") or [])
    off = [s for s in seeds if s not in train_seeds]
    if off:
        raise ConfigError(f"{NAME}.seeds: {off} not in train.seeds {train_seeds}; the ladder uses their splits")
    if not isinstance(rungs, list) or (seeds and not rungs):
        raise ConfigError(f"{NAME}.rungs: {rungs!r}; expected a non-empty list, e.g. [5, 20, 80, null]")
    parsed = [parse_rung(r) for r in rungs]
    if len(set(map(rung_label, parsed))) != len(parsed):
        raise ConfigError(f"{NAME}.rungs: {rungs!r}; a rung is listed twice")
    known = params.get("schedules") or {}
    if not isinstance(schedules, list) or (seeds and not schedules):
        raise ConfigError(f"{NAME}.schedules: {schedules!r}; expected a non-empty list of schedules")
    check_choice(schedules, tuple(sorted(known)), f"{NAME}.schedules")
    own = [s for s in schedules if "scenes" in (known[s] or {})]
    if own:
        raise ConfigError(f"{NAME}.schedules: {own} name their own scenes; the ladder trains on every scene")
    short, cap = cfg.get("short_cap"), (params.get("evaluation") or {}).get("max_steps")
    if isinstance(short, bool) or not isinstance(short, int) or short < 1 or (isinstance(cap, int) and short > cap):
        raise ConfigError(f"{NAME}.short_cap: {short!r}; expected a whole number of steps in 1..{cap} "
                          "(evaluation.max_steps)")
    return parsed


def rung_split(split: Split, num_states: int, rung: int | float | None, seed: int) -> Split:
    """Split ``split`` with its evaluation targets and starts, and ``rung`` training targets drawn
    from every state that is not an evaluation target (seeded by ``seed`` and the scene; nested
    across rungs: one permutation, cut at each rung's count)."""
    evaluation = set(split.eval_targets)
    pool = np.asarray([s for s in range(int(num_states)) if s not in evaluation], np.int64)
    order = np.random.default_rng(derive_seed(seed, NAME, split.scene)).permutation(pool)
    try:
        count = train_target_count(rung, pool.size, split.scene)
    except ValueError:
        raise ConfigError(f"coverage.rungs: {rung_label(rung)} training targets for scene {split.scene}, which has "
                          f"{pool.size} states that are not evaluation targets; expected a whole number 1..{pool.size}, "
                          "a fraction in (0, 1) or null") from None
    train = order[:count]
    return Split(scene=split.scene, seed=split.seed, train_targets=sorted(int(t) for t in train),
                 eval_targets=list(split.eval_targets), eval_starts=dict(split.eval_starts))


def nearest_training_target(graph: np.ndarray, split: Split) -> dict[int, int]:
    """Per evaluation target, the steps from the nearest training target to it (-1: no training
    target reaches it; such a target is in no band)."""
    from pipeline.scenes.graph import distances_to

    train = np.asarray(split.train_targets, np.int64)
    dist = distances_to(graph, split.eval_targets)  # one BFS pass: every state to each evaluation target
    out = {}
    for target, row in zip(split.eval_targets, dist):
        steps = row[train][row[train] > 0]  # from each training target that reaches it
        out[int(target)] = int(steps.min()) if steps.size else -1
    return out
