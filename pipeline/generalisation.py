"""The re-implementation study's evaluations of a DRL model: trained targets, targets 1 and 2
steps from a trained target, and other scenes, with per-episode logs.

Per episode: length, return (+10 on the step that reaches the target, -0.01 for every other
step, as in training without clipping), initial and final shortest distance to the target.
A nearby target at distance k is a state whose shortest distance to the nearest trained target
is exactly k steps and that is neither a trained nor an evaluation target. "Other scenes" runs
the head of the scene the agent was trained on over another scene's targets and views, as the
study's cross-scene test does.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd
import torch

from pipeline.evaluation import run_episodes
from pipeline.graph import distances_to
from pipeline.nav.model import SiameseActorCritic
from pipeline.scenes.contract import Scene
from pipeline.splits import Split

GOAL_REWARD, STEP_REWARD = 10.0, -0.01


def episode_return(steps: np.ndarray, success: np.ndarray) -> np.ndarray:
    """Undiscounted return of an episode of ``steps`` steps under the study's reward."""
    steps = np.asarray(steps, dtype=float)
    return np.where(success, GOAL_REWARD + STEP_REWARD * (steps - 1), STEP_REWARD * steps)


def nearby_targets(graph: np.ndarray, trained: Sequence[int], exclude: Sequence[int], k: int) -> np.ndarray:
    """States whose distance to the nearest trained target is exactly ``k`` (not in ``exclude``)."""
    d = distances_to(graph, trained)  # (T, N): from each state to trained target t
    d = np.where(d < 0, np.iinfo(np.int32).max, d).min(axis=0)
    cand = np.flatnonzero(d == k)
    return np.setdiff1d(cand, np.asarray(list(trained) + list(exclude), dtype=np.int64))


def _starts(dist_to_target: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    ok = np.flatnonzero(dist_to_target > 0)
    return rng.choice(ok, size=count, replace=ok.size < count) if ok.size else np.zeros(0, np.int64)


def _episodes(model, head, scene: Scene, targets: np.ndarray, count: int, max_steps: int, rng, gen, category: str,
              head_scene: str) -> pd.DataFrame:
    if targets.size == 0:
        return pd.DataFrame()
    dist = distances_to(scene.graph, targets)
    tt, ss = [], []
    for i, t in enumerate(targets):
        st = _starts(dist[i], count, rng)
        tt += [int(t)] * st.size
        ss += st.tolist()
    tt, ss = np.asarray(tt, np.int64), np.asarray(ss, np.int64)
    batch = run_episodes(model, head, scene.features(0), scene.graph, tt, ss, max_steps=max_steps, generator=gen)
    row = {int(t): i for i, t in enumerate(targets)}
    ridx = np.array([row[int(t)] for t in tt])
    return pd.DataFrame({
        "category": category, "scene": scene.name, "head": head_scene, "target": tt, "start": ss,
        "length": batch.steps, "success": batch.success, "return": episode_return(batch.steps, batch.success),
        "initial_distance": dist[ridx, ss], "final_distance": dist[ridx, batch.final_state],
    })


def generalisation_records(model: SiameseActorCritic, scenes: Sequence[tuple[Scene, Split]], *, targets_per_category: int,
                           starts_per_target: int, max_steps: int, seed: int) -> pd.DataFrame:
    """Per-episode logs for every category over every scene the model has a head for."""
    rng = np.random.default_rng(seed)
    gen = torch.Generator().manual_seed(seed)
    frames = []
    for scene, split in scenes:
        head = model.scene_names.index(scene.name)
        trained = np.asarray(split.train_targets, np.int64)
        pick = lambda pool: rng.choice(pool, size=min(targets_per_category, pool.size), replace=False) if pool.size else pool  # noqa: E731
        frames.append(_episodes(model, head, scene, pick(trained), starts_per_target, max_steps, rng, gen,
                                "trained", scene.name))
        for k in (1, 2):
            near = nearby_targets(scene.graph, trained, split.eval_targets, k)
            frames.append(_episodes(model, head, scene, pick(near), starts_per_target, max_steps, rng, gen,
                                    f"near_{k}", scene.name))
    # Other scenes: the head of each scene over the next scene's targets (a cyclic pairing).
    if len(scenes) > 1:
        for i, (scene, split) in enumerate(scenes):
            src = scenes[(i + 1) % len(scenes)][0].name
            head = model.scene_names.index(src)
            targets = rng.choice(np.asarray(split.train_targets), size=min(targets_per_category, len(split.train_targets)),
                                 replace=False)
            frames.append(_episodes(model, head, scene, targets, starts_per_target, max_steps, rng, gen,
                                    "other_scene", src))
    return pd.concat([f for f in frames if len(f)], ignore_index=True)


def generalisation_table(records: pd.DataFrame) -> pd.DataFrame:
    """Per category: episodes, success rate, mean length and return, mean initial and final distance."""
    order = ["trained", "near_1", "near_2", "other_scene"]
    g = records.groupby("category").agg(
        episodes=("length", "size"), success_rate=("success", "mean"), avg_length=("length", "mean"),
        avg_return=("return", "mean"), initial_distance=("initial_distance", "mean"),
        final_distance=("final_distance", "mean"))
    return g.reindex([o for o in order if o in g.index])
