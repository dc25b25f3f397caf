"""The unseen-scene test: a network trained on every scene but one, run on the one it never saw.

The re-implementation study tests its model "on scenes other than the training scene" and finds
that it "fails to reach the target in any of the scenes". Its test, like the generalisation
study's ``other_scene`` category (:mod:`pipeline.nav.generalisation`), runs one scene's head over
another scene the network was also trained on. Here the network has never seen the held-out scene:
neither its views as history or target, nor its moves.

The siamese trunk is shared by all scenes and each scene has its own head, so the held-out scene
has none. It is run with each trained scene's head in turn and with a fresh head, initialised as
every head is (uniform in +-1/sqrt(fan_in), :func:`pipeline.nav.model.uniform_linear`) from a seed
of its own. The trials are the held-out scene's unseen evaluation targets and starts (its split),
under the evaluation protocol (stochastic policy), run to the longest cap of ``caps`` and scored
at every cap (truncating an episode is exact: the first steps of a longer episode are the shorter
one). A random walk on the same trials is the reference.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pandas as pd
import torch

from pipeline.common.params import ConfigError, check_choice
from pipeline.common.seeding import derive_seed
from pipeline.nav.evaluation import episodes_for, random_walk_episodes, run_episodes
from pipeline.nav.model import SceneHead, SiameseActorCritic
from pipeline.nav.splits import Split
from pipeline.scenes.contract import Scene


def check_unseen_scene(params: dict[str, Any]) -> tuple[str, list[str]]:
    """``unseen_scene``: the held-out scene (one of ``scenes.names``; null: the last of them), the
    schedule (one that trains on every scene of ``scenes.names``) and the step caps. Returns the
    held-out scene and the scenes to train on: none when ``scenes.names`` holds one scene (the
    stage then records that the test could not run)."""
    cfg = params.get("unseen_scene") or {}
    names = list(params["scenes"]["names"])
    held = cfg.get("scene") if cfg.get("scene") is not None else (names[-1] if names else None)
    if held not in names:
        raise ConfigError(f"unseen_scene.scene: {held!r}; must be one of scenes.names ({', '.join(names)}) "
                          "or null (the last of them)")
    schedules = params.get("schedules") or {}
    sched = cfg.get("schedule")
    check_choice(sched, tuple(sorted(schedules)), "unseen_scene.schedule")
    if "scenes" in (schedules[sched] or {}):
        raise ConfigError(f"unseen_scene.schedule: schedules.{sched} names its own scenes; the test trains on "
                          "every scene of scenes.names but unseen_scene.scene")
    caps = cfg.get("caps")
    if (not isinstance(caps, list) or not caps
            or any(isinstance(c, bool) or not isinstance(c, int) or c < 1 for c in caps)):
        raise ConfigError(f"unseen_scene.caps: {caps!r}; expected a non-empty list of positive whole step caps")
    return held, [n for n in names if n != held]


NAME = "unseen_scene"
"""the test's folder under evaluations/ (evaluations/unseen_scene/seed<k>/) and its config section"""
FRESH = "fresh head"
RANDOM = "random walk"


def head_policy(scene_name: str) -> str:
    """The policy label of a trained scene's head run on the held-out scene."""
    return f"head of {scene_name}"


def with_fresh_head(model: SiameseActorCritic, seed: int) -> tuple[SiameseActorCritic, int]:
    """A copy of ``model`` with one more head, initialised as every head is from ``seed`` (the
    global RNG is left as it was); returns the copy and the new head's index."""
    out = copy.deepcopy(model)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(int(seed))
        out.heads.append(SceneHead(out.hidden))
    return out, len(out.heads) - 1


def unseen_scene_records(model: SiameseActorCritic, scene: Scene, split: Split, *, caps: Sequence[int],
                         seed: int) -> pd.DataFrame:
    """One row per (policy, trial) on ``scene``, which ``model`` was not trained on: every trained
    head (``model.scene_names``), a fresh head and the random walk, over the split's evaluation
    trials, run to ``max(caps)`` steps. Columns: scene, policy, target, start, steps (the longest
    cap for a failure), success, shortest, final_distance, and ``success_<cap>`` for every cap."""
    from pipeline.scenes.graph import distances_to

    if scene.name in model.scene_names:
        raise ValueError(f"the unseen-scene test needs a network not trained on '{scene.name}'; this one has its "
                         f"head ({', '.join(model.scene_names)})")
    if scene.feature_dim != model.feature_dim:
        raise ValueError(f"model expects features of size D = {model.feature_dim} but scene '{scene.name}' has "
                         f"D = {scene.feature_dim} (built with another encoder?)")
    caps = sorted(int(c) for c in caps)
    if not caps or caps[0] < 1:
        raise ValueError(f"caps: {caps}; expected one or more positive step caps")
    targets, starts = episodes_for(split)
    uniq, inv = np.unique(targets, return_inverse=True)
    dist = distances_to(scene.graph, uniq)
    shortest = dist[inv, starts]
    fresh_model, fresh = with_fresh_head(model, derive_seed(seed, "unseen_scene", "fresh_head", scene.name))
    policies = [(head_policy(n), i) for i, n in enumerate(model.scene_names)] + [(FRESH, fresh), (RANDOM, None)]
    features = scene.features(0)
    frames = []
    for label, head in policies:
        gen = torch.Generator().manual_seed(derive_seed(seed, "unseen_scene", scene.name, label))
        if head is None:
            batch = random_walk_episodes(scene.graph, targets, starts, caps[-1], gen)
        else:
            batch = run_episodes(fresh_model, head, features, scene.graph, targets, starts, max_steps=caps[-1],
                                 generator=gen)
        df = pd.DataFrame({"scene": scene.name, "policy": label, "target": batch.target, "start": batch.start,
                           "steps": batch.steps, "success": batch.success, "shortest": shortest,
                           "final_distance": dist[inv, batch.final_state]})
        for c in caps:
            df[f"success_{c}"] = df["success"] & (df["steps"] <= c)
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def caps_of(records: pd.DataFrame) -> list[int]:
    """The caps an unseen-scene record set was scored at, shortest first."""
    return sorted(int(c.split("_", 1)[1]) for c in records.columns if c.startswith("success_"))


def unseen_scene_summary(records: pd.DataFrame) -> pd.DataFrame:
    """Per policy (in the records' order): success at every cap, mean steps at the longest cap (a
    failure counts at it), the targets reached at least once, and the median final distance of
    the failed trials."""
    caps = caps_of(records)
    rows = []
    for policy, g in records.groupby("policy", sort=False):
        row: dict = {"policy": policy, "trials": int(len(g))}
        for c in caps:
            row[f"success_{c}"] = float(g[f"success_{c}"].astype(float).mean())  # NaN: a cap not scored
        row["mean_steps"] = float(g["steps"].mean())
        reached = g.groupby("target")["success"].any()
        row["targets_reached"] = int(reached.sum())
        row["targets"] = int(len(reached))
        failed = g.loc[~g["success"].astype(bool), "final_distance"]
        row["failed_median_distance"] = float(failed.median()) if len(failed) else float("nan")
        rows.append(row)
    return pd.DataFrame(rows).set_index("policy")


INTRO = (
    "The re-implementation study tests its model on scenes other than its training scene and finds that it "
    "\"fails to reach the target in any of the scenes\"; its test runs one scene's head on another scene the "
    "network also trained on (the report's `other_scene` rows). Here the network never saw the held-out scene. "
    "The shared trunk is run there with each trained scene's head and with a fresh head (initialised as every "
    "head is), on that scene's unseen targets and starts; the random walk on the same trials is the control.")


def read_unseen_scene(root: Path, seeds: Sequence[int]) -> tuple[pd.DataFrame, str]:
    """Every seed's unseen-scene trials (``evaluations/unseen_scene/seed<k>/``, a ``seed`` column
    added), and the reason the test did not run ('' when it ran; a seed that skipped it has no rows)."""
    from pipeline.common.layout import evaluation_dir

    frames, skipped = [], ""
    for seed in seeds:
        d = evaluation_dir(NAME, int(seed), root)
        if not (d / "summary.json").exists():
            raise FileNotFoundError(f"{d}/summary.json: missing; run `dvc repro {NAME}@{seed}`")
        summary = json.loads((d / "summary.json").read_text())
        if "skipped" in summary:
            skipped = summary["skipped"]
            continue
        frames.append(pd.read_csv(d / "episodes.csv").assign(seed=int(seed)))
    if frames:
        return pd.concat(frames, ignore_index=True), ""
    return pd.DataFrame(), skipped or "no seed"


def with_scene_rows(records: pd.DataFrame, label: str, caps: Sequence[int], eval_cap: int) -> pd.DataFrame:
    """The schedule's own evaluation on the held-out scene (``records``: the evaluate stage's trials
    of that schedule and scene, every seed), trained *with* the scene and run with its own head, in
    the unseen-scene records' form: the same split's targets and starts. A cap beyond the
    evaluation's own (``eval_cap``, ``evaluation.max_steps``) is not scored (NaN) unless every trial
    succeeded; final distances are not recorded."""
    out = pd.DataFrame({"scene": records["scene"], "policy": label, "target": records["target"],
                        "start": records["start"], "steps": records["steps"], "success": records["success"],
                        "shortest": records["shortest"], "final_distance": np.nan, "seed": records["seed"]})
    ok = out["success"].astype(bool)
    for c in caps:
        out[f"success_{c}"] = (ok & (out["steps"] <= c)) if (c <= eval_cap or ok.all()) else np.nan
    return out.reset_index(drop=True)


def _pct(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{x:.1%}"


def unseen_scene_markdown(unseen: pd.DataFrame, held: str, *, skipped: str = "") -> str:
    """The unseen-scene table: per policy, success within each cap (over every seed's trials),
    mean steps at the longest cap, targets reached at least once, the failed trials' median final
    distance, seeds. Rows of :func:`with_scene_rows` may follow the test's own."""
    if skipped:
        return f"Not run: {skipped}.\n"
    caps = caps_of(unseen)
    head = ["policy on " + held] + [f"success within {c:,} steps" for c in caps] + \
        [f"mean steps (a failure at {caps[-1]:,})", "targets reached", "failures: median final distance", "seeds"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for policy, g in unseen.groupby("policy", sort=False):
        r = unseen_scene_summary(g.drop(columns="seed")).iloc[0]
        dist = r["failed_median_distance"]
        lines.append(f"| {policy} | " + " | ".join(_pct(r[f"success_{c}"]) for c in caps) +
                     f" | {r['mean_steps']:,.0f} | {int(r['targets_reached'])} of {int(r['targets'])} | "
                     f"{'-' if not np.isfinite(dist) else f'{dist:.0f}'} | {g['seed'].nunique()} |")
    return "\n".join(lines) + "\n"
