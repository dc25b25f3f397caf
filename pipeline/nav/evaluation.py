"""Batched evaluation of a trained siamese actor-critic on a scene: every episode steps together.

The protocol of the study: the stochastic policy (an action is sampled from pi, as the original
evaluation does) walks from a start state until it reaches the target or a step cap (10,000 in
the study); a trial that does not reach the target within the cap is a failure.

Why it is fast. The weights are frozen, so the siamese layer's per-(state, slot) products and
the target branch are computed once per model and scene (``model.tables``), and a step costs
one gather-and-add plus the fusion layer and the head. All episodes of a scene step together;
only the ones still running are computed; and agents that share a (history, target) key in a
step (a policy that loops revisits the same keys) are computed once.

Episode semantics are those of the training environment (:mod:`pipeline.nav.env`): the history
is the start state four times at reset and each step shifts in the newest state; a blocked move
leaves the agent where it is; an episode ends on the step that enters the target.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import torch

from pipeline.nav.model import HISTORY, NUM_ACTIONS, SiameseActorCritic, sample_actions
from pipeline.nav.splits import Split
from pipeline.scenes.contract import Scene, read_scene


@dataclass(frozen=True)
class EpisodeBatch:
    """Per-episode results, all (E,) arrays: target and start as given, the number of steps taken
    (= the cap for a failure), whether the target was reached, the final state, and the number of
    moves that were blocked (the agent stayed where it was)."""

    target: np.ndarray
    start: np.ndarray
    steps: np.ndarray
    success: np.ndarray
    final_state: np.ndarray
    collisions: np.ndarray


def check_compatible(model: SiameseActorCritic, scene_name: str, feature_dim: int, *, head: str | None = None) -> int:
    """Index of the head to use for ``scene_name`` (or for ``head``), or a ValueError that says why
    this model cannot be evaluated there (another scene set, feature size or head count)."""
    if feature_dim != model.feature_dim:
        raise ValueError(
            f"model expects features of size D = {model.feature_dim} but scene '{scene_name}' has D = {feature_dim} "
            "(built with another encoder or scene source?)"
        )
    want = head or scene_name
    if want not in model.scene_names:
        raise ValueError(
            f"model has no head for scene '{want}'; it was trained on {', '.join(model.scene_names)} "
            f"({len(model.scene_names)} heads)"
        )
    return model.scene_names.index(want)


@torch.no_grad()
def run_episodes(
    model: SiameseActorCritic,
    head: int | np.ndarray,
    features: np.ndarray,
    graph: np.ndarray,
    targets: Sequence[int],
    starts: Sequence[int],
    *,
    max_steps: int = 10_000,
    generator: torch.Generator,
    memo_max_rows: int = 20_000_000,
    trace: list | None = None,
) -> EpisodeBatch:
    """Run one episode per (targets[e], starts[e]) pair, all at once, with scene head ``head`` (or,
    for several scenes stepping together as one graph, ``head[s]``: the head of state ``s``'s
    scene; see :func:`run_scene_episodes`).

    The policy is a fixed function of (4-state history, target). A history is its oldest state
    ``h0`` and three transition codes ``c_k`` (0: the agent stayed — reset padding or a blocked
    move — else 1 + the action taken), so ``(target, h0, c1, c2, c3)`` indexes a dense table of
    T x N x 125 rows. Each row's action probabilities are computed the first time an agent needs
    it, in one batch with the step's other misses, and reused after: the computed numbers are the
    network's, only never computed twice. Above ``memo_max_rows`` the table is not kept and every
    step computes its agents' distinct keys. The history's half of the fusion layer does not
    depend on the target, so it is cached per history and shared by all targets. With ``trace`` (a list) the (E,) state vector after
    every step is appended to it, for drawing a few trajectories.
    """
    targets_np = np.asarray(targets, dtype=np.int64)
    starts_t = torch.as_tensor(np.asarray(starts, dtype=np.int64))
    if targets_np.shape != tuple(starts_t.shape):
        raise ValueError("targets and starts must have the same length")
    n = graph.shape[0]
    g = np.asarray(graph, dtype=np.int64)
    succ = torch.from_numpy(np.where(g < 0, np.arange(n)[:, None], g))
    tables = model.tables(torch.from_numpy(np.ascontiguousarray(features, dtype=np.float32)))
    if np.ndim(head) == 0:
        head_mod = model.heads[int(head)]

        def head_logits(z: torch.Tensor, tgt: torch.Tensor) -> torch.Tensor:
            return head_mod(z)[0]
    else:
        state_head = torch.as_tensor(np.asarray(head, dtype=np.int64))
        if state_head.shape != (n,):
            raise ValueError(f"head: one scene head per state expected, shape ({n},), got {tuple(state_head.shape)}")
        num_heads = len(model.heads)

        def head_logits(z: torch.Tensor, tgt: torch.Tensor) -> torch.Tensor:
            # Rows grouped by their target's scene (a stable sort: rows already grouped stay put),
            # each group through its head, then back in the rows' order.
            rows_head = state_head[tgt]
            order = torch.argsort(rows_head, stable=True)
            sizes = torch.bincount(rows_head, minlength=num_heads).tolist()
            groups, at = [], 0
            for h, size in enumerate(sizes):
                if size:
                    groups.append((h, slice(at, at + size)))
                    at += size
            logits = torch.empty(z.shape[0], NUM_ACTIONS, dtype=z.dtype)
            logits[order] = model.heads_forward(z[order], groups)[0]
            return logits

    def policy(hist: torch.Tensor, tgt: torch.Tensor) -> torch.Tensor:
        return torch.softmax(head_logits(model.trunk(tables, hist, tgt), tgt), dim=-1)

    uniq_targets, tidx_np = np.unique(targets_np, return_inverse=True)
    targets_t = torch.from_numpy(targets_np)
    tidx = torch.from_numpy(tidx_np.astype(np.int64))
    hist_rows = n * 125
    rows = len(uniq_targets) * hist_rows
    memo = rows <= memo_max_rows
    if memo:
        # Two levels: the history's half of the fusion layer (shared by every target), then the
        # action probabilities per (history, target).
        probs_table = torch.zeros(rows, 4)
        known = torch.zeros(rows, dtype=torch.bool)
        half_table = torch.zeros(hist_rows, model.hidden)
        half_known = torch.zeros(hist_rows, dtype=torch.bool)

    e = targets_t.numel()
    state = starts_t.clone()
    history = state[:, None].repeat(1, HISTORY)
    codes = torch.zeros(e, HISTORY - 1, dtype=torch.int64)
    steps = torch.zeros(e, dtype=torch.int64)
    collisions = torch.zeros(e, dtype=torch.int64)
    success = state == targets_t  # a start at the target needs no step (splits never draw one)
    active = torch.nonzero(~success).squeeze(1)
    weights = torch.tensor([25, 5, 1], dtype=torch.int64)
    for _ in range(max_steps):
        if active.numel() == 0:
            break
        hist, tgt = history[active], targets_t[active]
        if memo:
            hrow = hist[:, 0] * 125 + codes[active] @ weights
            row = tidx[active] * hist_rows + hrow
            miss = row[~known[row]]
            if miss.numel():
                miss, first = _unique_first(miss, row)
                hmiss = hrow[first]
                new = ~half_known[hmiss]
                if bool(new.any()):
                    hnew, hfirst = _unique_first(hmiss[new], hmiss)
                    half_table[hnew] = model.trunk_state(tables, hist[first][hfirst])
                    half_known[hnew] = True
                z = model.trunk_combine(tables, half_table[hmiss], tgt[first])
                probs_table[miss] = torch.softmax(head_logits(z, tgt[first]), dim=-1)
                known[miss] = True
            probs = probs_table[row]
        elif n ** 4 * len(uniq_targets) < 2**62:  # agents sharing a (history, target) key this step
            keys = ((hist[:, 0] * n + hist[:, 1]) * n + hist[:, 2]) * n + hist[:, 3]
            uniq, inv = torch.unique(keys * len(uniq_targets) + tidx[active], return_inverse=True)
            first = torch.empty(uniq.numel(), dtype=torch.int64).scatter_(0, inv, torch.arange(inv.numel()))
            probs = policy(hist[first], tgt[first])[inv]
        else:
            probs = policy(hist, tgt)
        action = sample_actions(probs, generator)
        cur = state[active]
        nxt = succ[cur, action]
        stayed = nxt == cur  # a blocked move
        code = torch.where(stayed, 0, action + 1)
        state[active] = nxt
        history[active] = torch.cat([hist[:, 1:], nxt[:, None]], dim=1)
        codes[active] = torch.cat([codes[active][:, 1:], code[:, None]], dim=1)
        steps[active] += 1
        collisions[active] += stayed.long()
        reached = nxt == tgt
        success[active[reached]] = True
        active = active[~reached]
        if trace is not None:
            trace.append(state.numpy().copy())
    return EpisodeBatch(
        target=targets_np, start=starts_t.numpy(), steps=steps.numpy(), success=success.numpy(),
        final_state=state.numpy(), collisions=collisions.numpy(),
    )


@dataclass(frozen=True)
class SceneEpisodes:
    """One scene's share of :func:`run_scene_episodes`: its head, features (N, D), graph (N, 4)
    and episodes (local state ids)."""

    head: int
    features: np.ndarray
    graph: np.ndarray
    targets: np.ndarray
    starts: np.ndarray


def run_scene_episodes(model: SiameseActorCritic, scenes: Sequence[SceneEpisodes], *, max_steps: int,
                       generator: torch.Generator, memo_max_rows: int = 0) -> list[EpisodeBatch]:
    """:func:`run_episodes` for several scenes at once: their graphs side by side as one graph of
    disjoint parts (scene ``i``'s states shifted by the states before it), each state carrying
    its scene's head, so every scene's episodes step in one batch. For short episodes over small
    batches (the training monitor) the per-step cost is mostly fixed overhead, so one loop over
    all scenes costs little more than one scene's. Results come back per scene, in local ids. The
    draws are shared, so a scene's numbers are not those of its own :func:`run_episodes` call;
    with one scene they are."""
    if not scenes:
        return []
    sizes = [sc.graph.shape[0] for sc in scenes]
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    graph = np.concatenate([np.where(np.asarray(sc.graph) < 0, -1, np.asarray(sc.graph, np.int64) + off)
                            for sc, off in zip(scenes, offsets)])
    features = np.concatenate([np.asarray(sc.features, np.float32) for sc in scenes])
    heads = np.concatenate([np.full(n, sc.head, np.int64) for sc, n in zip(scenes, sizes)])
    targets = np.concatenate([np.asarray(sc.targets, np.int64) + off for sc, off in zip(scenes, offsets)])
    starts = np.concatenate([np.asarray(sc.starts, np.int64) + off for sc, off in zip(scenes, offsets)])
    both = run_episodes(model, heads, features, graph, targets, starts, max_steps=max_steps, generator=generator,
                        memo_max_rows=memo_max_rows)
    out, at = [], 0
    for sc, off in zip(scenes, offsets):
        e = slice(at, at + len(sc.targets))
        at = e.stop
        out.append(EpisodeBatch(target=both.target[e] - off, start=both.start[e] - off, steps=both.steps[e],
                                success=both.success[e], final_state=both.final_state[e] - off,
                                collisions=both.collisions[e]))
    return out


def random_walk_episodes(graph: np.ndarray, targets: np.ndarray, starts: np.ndarray, max_steps: int,
                         generator: torch.Generator) -> EpisodeBatch:
    """A uniformly random policy under the evaluation protocol (vectorised)."""
    n = graph.shape[0]
    succ = torch.from_numpy(np.where(graph < 0, np.arange(n)[:, None], graph))
    tgt = torch.from_numpy(targets)
    state = torch.from_numpy(starts.copy())
    steps = torch.zeros_like(state)
    collisions = torch.zeros_like(state)
    active = torch.nonzero(state != tgt).squeeze(1)
    for _ in range(max_steps):
        if active.numel() == 0:
            break
        a = torch.randint(0, 4, (active.numel(),), generator=generator)
        cur = state[active]
        nxt = succ[cur, a]
        state[active] = nxt
        steps[active] += 1
        collisions[active] += (nxt == cur).long()
        active = active[nxt != tgt[active]]
    return EpisodeBatch(targets, starts, steps.numpy(), (state == tgt).numpy(), state.numpy(), collisions.numpy())


def _unique_first(miss: torch.Tensor, row: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Distinct missing rows, and for each the position of one agent in ``row`` that needs it."""
    uniq = torch.unique(miss)
    pos = torch.searchsorted(uniq, row)
    pos = pos.clamp_max(uniq.numel() - 1)
    hit = uniq[pos] == row
    first = torch.empty(uniq.numel(), dtype=torch.int64)
    agents = torch.nonzero(hit).squeeze(1)
    first.scatter_(0, pos[agents].flip(0), agents.flip(0))  # one of the agents per row (which one is unspecified; equal rows are equal inputs)
    return uniq, first


@torch.no_grad()
def run_episodes_loop(model, head, features, graph, targets, starts, *, max_steps=10_000, generator) -> EpisodeBatch:
    """The plain way, for the benchmark and as a reference: one episode at a time, the full
    per-frame forward (:meth:`SiameseActorCritic.reference`) at every step."""
    feats = torch.from_numpy(np.ascontiguousarray(features, dtype=np.float32))
    out = {k: [] for k in ("steps", "success", "final", "collisions")}
    for t, s in zip(targets, starts):
        state, hist, steps, blocked = int(s), [int(s)] * HISTORY, 0, 0
        while state != t and steps < max_steps:
            logits, _ = model.reference(feats, torch.tensor([hist]), torch.tensor([int(t)]), torch.tensor([head]))
            a = int(sample_actions(torch.softmax(logits, -1), generator))
            nxt = int(graph[state, a])
            blocked += nxt < 0
            state = state if nxt < 0 else nxt
            hist = hist[1:] + [state]
            steps += 1
        out["steps"].append(steps)
        out["success"].append(state == t)
        out["final"].append(state)
        out["collisions"].append(blocked)
    return EpisodeBatch(np.asarray(targets), np.asarray(starts), np.asarray(out["steps"]),
                        np.asarray(out["success"]), np.asarray(out["final"]), np.asarray(out["collisions"]))


REFERENCE_POLICIES = ("random", "oracle")
"""the policies evaluated beside the trained schedules (stage `evaluate_reference@<name>-<seed>`,
on split k for seed k): the reference rows of Table 1"""



def oracle_episodes(targets: np.ndarray, starts: np.ndarray, shortest: np.ndarray) -> EpisodeBatch:
    """The shortest-path policy: ``shortest`` steps, always successful where reachable."""
    return EpisodeBatch(targets, starts, shortest.astype(np.int64), shortest >= 0,
                        np.where(shortest >= 0, targets, starts), np.zeros(len(targets), np.int64))



def episodes_for(split: Split) -> tuple[np.ndarray, np.ndarray]:
    targets = np.concatenate([[t] * len(split.eval_starts[str(t)]) for t in split.eval_targets]).astype(np.int64)
    starts = np.concatenate([split.eval_starts[str(t)] for t in split.eval_targets]).astype(np.int64)
    return targets, starts



@dataclass(frozen=True)
class Trials:
    """One policy's trials on one scene's unseen targets: the episodes, and for each the shortest
    path from its start to its target and the distance left at its end (steps, turns included)."""

    batch: EpisodeBatch
    shortest: np.ndarray
    final_distance: np.ndarray


def unseen_trials(policy: SiameseActorCritic | str, scene: Scene, split: Split, *, schedule: str, seed: int,
                  eval_seed: int, max_steps: int, head: int | None = None) -> Trials:
    """The study's evaluation on one scene: every unseen target of ``split`` from each of its starts,
    ``policy`` a trained model or a name of :data:`REFERENCE_POLICIES`. The generator is drawn from
    (``eval_seed``, ``schedule``, ``seed``, the scene's name), so every stage that scores a schedule
    of a seed on a split (evaluate, coverage, the probes in benchmarks/) scores the same trials.
    ``head``: the model's head for the scene (None: checked and looked up by the scene's name)."""
    from pipeline.common.seeding import derive_seed
    from pipeline.scenes.graph import distances_to

    targets, starts = episodes_for(split)
    uniq, inv = np.unique(targets, return_inverse=True)
    dist = distances_to(scene.graph, uniq)
    shortest = dist[inv, starts]
    gen = torch.Generator().manual_seed(derive_seed(eval_seed, schedule, seed, scene.name))
    if isinstance(policy, str):
        if policy == "random":
            batch = random_walk_episodes(scene.graph, targets, starts, max_steps, gen)
        elif policy == "oracle":
            batch = oracle_episodes(targets, starts, shortest)
        else:
            raise ValueError(f"policy {policy!r}: not a model and not one of {', '.join(REFERENCE_POLICIES)}")
    else:
        if head is None:
            head = check_compatible(policy, scene.name, scene.feature_dim)
        batch = run_episodes(policy, head, scene.features(0), scene.graph, targets, starts,
                             max_steps=max_steps, generator=gen)
    return Trials(batch, shortest, dist[inv, batch.final_state])


def load_scenes(names: Sequence[str], scene_dir: Path, split_dir: Path) -> list[tuple[Scene, Split]]:
    import json

    out = []
    for name in names:
        scene = read_scene(scene_dir / f"{name}.h5", load_observation=False, check_distances=False)
        split = Split.from_dict(json.loads((split_dir / f"{name}.json").read_text()))
        out.append((scene, split))
    return out
