"""The re-implementation study's evaluations of a DRL model: trained targets, targets 1 and 2
moves from a trained target, and other scenes, with per-episode logs.

Per episode: length, return (the sum of the training environment's rewards, unclipped:
:func:`pipeline.nav.env.episode_return`; +10 on the step that reaches the target and -0.01 for
every other by default), initial and final shortest distance to the target.

* A nearby target at k moves is what that study calls a target 0.5 m (k = 1) or 1 m (k = 2)
  away: a state k grid steps of 0.5 m from a trained target in a straight line, facing the same
  way, neither a trained nor an evaluation target. (Counting shortest-path actions instead, as an
  earlier version did, makes a pure rotation of a trained target "1 step away".)
* "Other scenes" runs the head of the scene the agent was trained on over another scene's targets
  and views, as the study's cross-scene test does. It is a mismatched head on a scene the network
  was also trained on, not a scene it never saw.
* Caps: episodes run to ``max_steps`` (the study's logs show 10,002-step episodes) and are also
  scored under each shorter cap of ``short_caps`` (the study's stated 1,000): an episode that
  reached its target within the shorter cap is a success there, any other counts at that cap.
  Truncating the same episodes is exact, since the first steps of a longer episode are the
  shorter one.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd
import torch

from pipeline.common.seeding import derive_seed
from pipeline.nav.env import EnvConfig, episode_return
from pipeline.nav.evaluation import run_episodes
from pipeline.nav.model import SiameseActorCritic
from pipeline.nav.splits import Split
from pipeline.scenes.contract import Scene
from pipeline.scenes.graph import distances_to

GRID_STEP = 0.5  # m, one forward move on the scene grid (the contract's 0.5 m grid)
CATEGORIES = ("trained", "near_1", "near_2", "other_scene")


def nearby_by_moves(location: np.ndarray, rotation: np.ndarray, trained: Sequence[int], exclude: Sequence[int],
                    k: int, step: float = GRID_STEP) -> np.ndarray:
    """States ``k`` moves (``k * step`` metres in a straight line) from a trained target, with the
    same rotation as it; trained targets and ``exclude`` left out."""
    loc = np.asarray(location, dtype=np.float64)
    rot = np.asarray(rotation)
    hits: set[int] = set()
    for t in trained:
        d = np.linalg.norm(loc - loc[int(t)], axis=1)
        hits.update(np.flatnonzero((np.abs(d - k * step) < 1e-3 * step) & (rot == rot[int(t)])).tolist())
    return np.setdiff1d(np.asarray(sorted(hits), dtype=np.int64), np.asarray(list(trained) + list(exclude), dtype=np.int64))


def with_caps(records: pd.DataFrame, caps: Sequence[int]) -> pd.DataFrame:
    """``success_<cap>`` and ``length_<cap>`` for each shorter cap, from episodes run to a longer one."""
    out = records.copy()
    for cap in caps:
        ok = out["success"].astype(bool) & (out["length"] <= cap)
        out[f"success_{cap}"] = ok
        out[f"length_{cap}"] = np.where(ok, out["length"], cap)
    return out


def _starts(dist_to_target: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    ok = np.flatnonzero(dist_to_target > 0)
    return rng.choice(ok, size=count, replace=ok.size < count) if ok.size else np.zeros(0, np.int64)


def _episodes(model, head, scene: Scene, targets: np.ndarray, count: int, max_steps: int, rng, gen, category: str,
              head_scene: str, env: EnvConfig) -> pd.DataFrame:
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
    d0, d1 = dist[ridx, ss], dist[ridx, batch.final_state]
    return pd.DataFrame({
        "category": category, "scene": scene.name, "head": head_scene, "target": tt, "start": ss,
        "length": batch.steps, "success": batch.success,
        "return": episode_return(env, batch.steps, batch.success, batch.collisions, d0, d1),
        "initial_distance": d0, "final_distance": d1,
    })


def generalisation_records(model: SiameseActorCritic, scenes: Sequence[tuple[Scene, Split]], *, targets_per_category: int,
                           starts_per_target: int, max_steps: int, seed: int,
                           short_caps: Sequence[int] = (),
                           env: EnvConfig = EnvConfig()) -> pd.DataFrame:
    """Per-episode logs for every category over every scene the model has a head for, scored at
    ``max_steps`` and at each of ``short_caps``; returns under ``env``, the training environment's
    rewards (:func:`pipeline.nav.env.episode_return`)."""
    rng = np.random.default_rng(seed)
    gen = torch.Generator().manual_seed(seed)
    frames = []
    for scene, split in scenes:
        head = model.scene_names.index(scene.name)
        trained = np.asarray(split.train_targets, np.int64)
        pick = lambda pool: rng.choice(pool, size=min(targets_per_category, pool.size), replace=False) if pool.size else pool  # noqa: E731
        frames.append(_episodes(model, head, scene, pick(trained), starts_per_target, max_steps, rng, gen,
                                "trained", scene.name, env))
        for k in (1, 2):
            near = nearby_by_moves(scene.location, scene.rotation, trained, split.eval_targets, k)
            frames.append(_episodes(model, head, scene, pick(near), starts_per_target, max_steps, rng, gen,
                                    f"near_{k}", scene.name, env))
    # Other scenes: the head of each scene over the next scene's targets (a cyclic pairing).
    if len(scenes) > 1:
        for i, (scene, split) in enumerate(scenes):
            src = scenes[(i + 1) % len(scenes)][0].name
            head = model.scene_names.index(src)
            targets = rng.choice(np.asarray(split.train_targets), size=min(targets_per_category, len(split.train_targets)),
                                 replace=False)
            frames.append(_episodes(model, head, scene, targets, starts_per_target, max_steps, rng, gen,
                                    "other_scene", src, env))
    bad = [c for c in short_caps if not 0 < int(c) < max_steps]
    if bad:
        raise ValueError(f"generalisation.short_caps: {bad} must lie between 0 and max_steps ({max_steps})")
    return with_caps(pd.concat([f for f in frames if len(f)], ignore_index=True), [int(c) for c in short_caps])


def generalisation_table(records: pd.DataFrame) -> pd.DataFrame:
    """Per category: episodes, success rate, mean length and return, mean initial and final
    distance; success rate and mean length under each shorter cap the records carry."""
    caps = sorted(int(c.split("_")[1]) for c in records.columns if c.startswith("success_") and c[8:].isdigit())
    extra = {}
    for cap in caps:
        extra[f"success_rate_{cap}"] = (f"success_{cap}", "mean")
        extra[f"avg_length_{cap}"] = (f"length_{cap}", "mean")
    g = records.groupby("category").agg(
        episodes=("length", "size"), success_rate=("success", "mean"), avg_length=("length", "mean"), **extra,
        avg_return=("return", "mean"), initial_distance=("initial_distance", "mean"),
        final_distance=("final_distance", "mean"))
    return g.reindex([o for o in CATEGORIES if o in g.index])


def traces(model, scenes, count: int, max_steps: int, seed: int) -> list[dict]:
    """Up to ``count`` trajectories per scene, to a trained target, from its farthest start."""
    from pipeline.scenes.graph import distances_to

    out = []
    for scene, split in scenes:
        head = model.scene_names.index(scene.name)
        rng = np.random.default_rng(derive_seed(seed, scene.name, "traces"))
        targets = rng.choice(np.asarray(split.train_targets), size=min(count, len(split.train_targets)), replace=False)
        d = distances_to(scene.graph, targets)
        starts = np.array([int(np.argmax(row)) for row in d])
        trace: list = []
        batch = run_episodes(model, head, scene.features(0), scene.graph, targets, starts, max_steps=max_steps,
                             generator=torch.Generator().manual_seed(seed), trace=trace)
        path = np.stack([starts] + trace, axis=1) if trace else starts[:, None]
        for i in range(len(targets)):
            steps = int(batch.steps[i])
            out.append({"scene": scene.name, "target": int(targets[i]), "start": int(starts[i]),
                        "success": bool(batch.success[i]), "steps": steps,
                        "shortest": int(d[i, starts[i]]), "path": path[i, : steps + 1].tolist()})
    return out
