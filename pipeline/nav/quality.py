"""How good a network is *now*: fixed episodes, the batched evaluator, lengths against the shortest path.

This is the measure behind time-to-quality and the evaluation-vs-training-time curves. A probe
holds, per scene, a fixed list of (target, start) episodes and their shortest distances; calling
it runs the network's stochastic policy on all of them with the batched evaluator
(:func:`pipeline.nav.evaluation.run_scene_episodes`: every scene's episodes step together, with a
fresh generator of a fixed seed each call, so two calls on equal weights give equal numbers) and returns per scene:

- ``length``: mean episode length, a failure counted at the probe's cap (as the study counts);
- ``shortest``: mean shortest-path length of the same episodes;
- ``ratio``: ``length / shortest`` (1.0 is the expert; a random walk is far above);
- ``success``: the fraction that reached the target within the cap.

The training-episode log is not used for quality: it mixes episodes started under many older
policies and is biased towards short episodes (long ones end later, or never within a window).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Sequence

import numpy as np
import torch

from pipeline.common.seeding import derive_seed
from pipeline.nav.algorithms.bc import optimal_action_rate
from pipeline.nav.datasets import BCDataset
from pipeline.nav.env import SceneSet
from pipeline.nav.evaluation import EpisodeBatch, SceneEpisodes, random_walk_episodes, run_scene_episodes
from pipeline.nav.model import SiameseActorCritic


@dataclass(frozen=True)
class MonitorConfig:
    RANGES: ClassVar[dict[str, str]] = {"points": ">=0", "starts_per_target": ">=1", "max_steps": ">=1", "seed": ">=0",
                                        "max_train_targets": ">=1"}
    """the range of each number (:func:`pipeline.common.params.check_range`)"""
    points: int = 10
    """measurements per training phase, evenly spaced in its budget, plus one before training (0: off)"""
    starts_per_target: int = 10
    """fixed start states per target in the episode probes (training targets and unseen targets)"""
    max_steps: int = 500
    """episode cap of the probes (the evaluation's is 10,000); a failure counts as this many steps"""
    seed: int = 0
    """seed of the probes' start states and action draws"""
    max_train_targets: int = 20
    """training targets per scene that the probes measure (episodes and BC accuracy): every one up to
    this many, else a fixed draw of this many. With every state a training target, probing them all
    cost 3.3 minutes per point against 12 s of training between points"""


@dataclass(frozen=True)
class ProbeScene:
    """One scene's fixed episodes; states are local ids of the scene."""

    name: str
    head: int
    features: np.ndarray  # (N, D)
    graph: np.ndarray  # (N, 4)
    targets: np.ndarray  # (E,)
    starts: np.ndarray  # (E,)
    shortest: np.ndarray  # (E,) > 0


@dataclass(frozen=True)
class QualityProbe:
    scenes: tuple[ProbeScene, ...]
    max_steps: int
    seed: int = 0
    memo_max_rows: int = 0
    """the evaluator's memo table pays off over 10,000-step episodes; a short probe is cheaper without"""

    @torch.no_grad()
    def __call__(self, model: SiameseActorCritic) -> dict[str, dict[str, float]]:
        was_training = model.training
        model.eval()
        gen = torch.Generator().manual_seed(self.seed)
        batches = run_scene_episodes(model, [SceneEpisodes(sc.head, sc.features, sc.graph, sc.targets, sc.starts)
                                             for sc in self.scenes],
                                     max_steps=self.max_steps, generator=gen, memo_max_rows=self.memo_max_rows)
        model.train(was_training)
        return {sc.name: _measures(sc, res) for sc, res in zip(self.scenes, batches)}

    def random_walk(self) -> dict[str, dict[str, float]]:
        """The same measures for a uniformly random walk on the same episodes and cap: the level a
        network that has learned nothing sits at."""
        gen = torch.Generator().manual_seed(self.seed)
        return {sc.name: _measures(sc, random_walk_episodes(sc.graph, sc.targets, sc.starts, self.max_steps, gen))
                for sc in self.scenes}

    @property
    def episodes(self) -> int:
        return int(sum(len(s.targets) for s in self.scenes))


def _measures(sc: ProbeScene, res: EpisodeBatch) -> dict[str, float]:
    length, shortest = float(np.mean(res.steps)), float(np.mean(sc.shortest))
    return {"length": length, "shortest": shortest, "ratio": length / shortest, "success": float(np.mean(res.success))}


def summarise(per_scene: dict[str, dict[str, float]]) -> dict[str, float]:
    """Means over scenes of a probe's result (each scene weighs the same)."""
    keys = ("length", "shortest", "ratio", "success")
    return {k: float(np.mean([v[k] for v in per_scene.values()])) for k in keys}


def monitored_targets(train_targets: np.ndarray, max_targets: int | None, seed: int, scene: str) -> np.ndarray:
    """The positions in ``train_targets`` that the monitor probes: all of them when there are at
    most ``max_targets`` (or it is None), else a fixed draw of that many (in order), seeded by
    ``seed`` and the scene's name."""
    n = len(train_targets)
    if max_targets is None or n <= max_targets:
        return np.arange(n)
    rng = np.random.default_rng(derive_seed(seed, "monitored_targets", scene))
    return np.sort(rng.choice(n, size=max_targets, replace=False))


def training_target_probe(scenes: SceneSet, *, starts_per_target: int, max_steps: int, seed: int,
                          max_targets: int | None = None) -> QualityProbe:
    """Episodes to the training targets of every scene (:func:`monitored_targets` of them), from
    ``starts_per_target`` start states drawn (seeded, with replacement) among the states that can
    reach each, like the training resets. Starts are drawn for every training target, probed or
    not, so a scene's episodes do not depend on how many targets the scenes before it probe."""
    rng = np.random.default_rng(seed)
    out = []
    for i, sc in enumerate(scenes.scenes):
        targets, starts, shortest = [], [], []
        keep = set(monitored_targets(sc.train_targets, max_targets, seed, sc.name).tolist())
        for k, (t, row) in enumerate(zip(sc.train_targets, sc.train_dist)):
            valid = np.flatnonzero(row > 0)
            if valid.size == 0:
                continue
            s = rng.choice(valid, size=starts_per_target, replace=True)
            if k not in keep:
                continue
            targets += [int(t)] * starts_per_target
            starts += s.tolist()
            shortest += row[s].tolist()
        out.append(ProbeScene(sc.name, i, sc.features, sc.graph, np.asarray(targets, np.int64),
                              np.asarray(starts, np.int64), np.asarray(shortest, np.int64)))
    return QualityProbe(tuple(out), max_steps, seed)


def episodes_probe(scenes: Sequence[ProbeScene], *, max_steps: int, seed: int = 0) -> QualityProbe:
    """A probe over given episodes (e.g. the unseen evaluation targets of the splits)."""
    return QualityProbe(tuple(scenes), max_steps, seed)


@dataclass(frozen=True)
class AccuracyProbe:
    """Optimal-action accuracy (the greedy action is in the expert's set) on fixed BC samples,
    per scene: ``data[i]`` belongs to scene ``i`` of ``scenes`` (None: not measured there)."""

    scenes: SceneSet
    data: tuple[BCDataset | None, ...]

    def __call__(self, model: SiameseActorCritic) -> dict[str, float]:
        return {name: optimal_action_rate(model, self.scenes, d, i)
                for i, (name, d) in enumerate(zip(self.scenes.names, self.data)) if d is not None and len(d)}


@dataclass(frozen=True)
class Monitor:
    """Everything measured at a monitoring point, as one flat record: ``<probe>/<key>`` means over
    scenes (``<probe>/<key>/<scene>`` per scene) for episode probes, ``<probe>/accuracy`` for
    accuracy probes. Names used by the pipeline: ``train`` and ``unseen`` (episodes to training
    and to unseen evaluation targets), ``bc_train`` and ``bc_heldout`` (BC samples of the
    training targets and of the unseen targets)."""

    episodes: dict[str, QualityProbe]
    accuracy: dict[str, AccuracyProbe]

    def reference(self) -> dict[str, float]:
        """The random walk's record on the episode probes (same keys as a measurement)."""
        rec: dict[str, float] = {}
        for name, probe in self.episodes.items():
            rec.update(_flatten(name, probe.random_walk()))
        return rec

    def __call__(self, model: SiameseActorCritic) -> dict[str, float]:
        rec: dict[str, float] = {}
        for name, probe in self.episodes.items():
            rec.update(_flatten(name, probe(model)))
        for name, probe in self.accuracy.items():
            acc = probe(model)
            if acc:
                rec[f"{name}/accuracy"] = float(np.mean(list(acc.values())))
                for scene, v in acc.items():
                    rec[f"{name}/accuracy/{scene}"] = v
        return rec


def _flatten(name: str, per_scene: dict[str, dict[str, float]]) -> dict[str, float]:
    """``<name>/<key>`` means over scenes and ``<name>/ratio/<scene>`` per scene."""
    rec = {f"{name}/{k}": v for k, v in summarise(per_scene).items()}
    rec.update({f"{name}/ratio/{scene}": v["ratio"] for scene, v in per_scene.items()})
    return rec
