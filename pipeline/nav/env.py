"""A batched navigation environment over a set of scenes, in torch.

All scenes share one global state index space: scene ``i``'s states are ``offset[i] ..
offset[i] + N_i - 1``, so one feature matrix (sum N_i, D) and one successor table serve every
agent. ``B`` agents step at once; agent ``b`` always lives in scene ``scene[b]`` (agents are
laid out in contiguous blocks per scene, so the network's scene heads apply to slices), and at
each reset draws a training target of its scene and a start state from which that target is
reachable and not yet reached (as the original ``reset`` does).

A step is a lookup: ``next = succ[state, action]``; a blocked move (``-1`` in the graph)
leaves the agent in place. Reward: ``goal_reward`` (+10) on reaching the target, otherwise
``step_reward`` (-0.01) plus ``collision_penalty`` (default 0) if the move was blocked, plus
``progress_reward`` (default 0: none, as the original) times the step's decrease in the distance to the target. The
episode ends at the target or after ``max_episode_steps``; finished agents are reset in the same
call. The 4-frame history is kept as state indices (B, 4), oldest first; at reset it is the
start state four times and each step shifts in the newest state.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Sequence

import numpy as np
import torch

from pipeline.common.errors import InputError
from pipeline.nav.model import HISTORY


@dataclass(frozen=True)
class NavScene:
    """What the environment needs of one scene. ``train_dist[t, s]`` = steps from s to
    ``train_targets[t]`` (-1 unreachable); targets are local state ids."""

    name: str
    features: np.ndarray  # (N, D) float32
    graph: np.ndarray  # (N, 4) int64, -1 blocked
    train_targets: np.ndarray  # (T,) int64
    train_dist: np.ndarray  # (T, N) int32

    def __post_init__(self) -> None:
        n = self.graph.shape[0]
        if self.features.shape[0] != n:
            raise InputError(f"scene {self.name}: features have {self.features.shape[0]} rows, graph {n}")
        if self.train_dist.shape != (len(self.train_targets), n):
            raise InputError(f"scene {self.name}: train_dist shape {self.train_dist.shape}, expected "
                             f"({len(self.train_targets)}, {n})")
        if len(self.train_targets) == 0:
            raise ValueError(f"scene {self.name}: no training targets")

    @classmethod
    def from_scene(cls, scene, train_targets, train_dist: np.ndarray | None = None) -> "NavScene":
        """From a contract :class:`~pipeline.scenes.contract.Scene`; distances by BFS if not given."""
        from pipeline.scenes.graph import distances_to

        tt = np.asarray(train_targets, np.int64)
        dist = distances_to(scene.graph, tt) if train_dist is None else np.asarray(train_dist, np.int32)
        return cls(scene.name, scene.features(0), scene.graph.astype(np.int64), tt, dist)


@dataclass
class SceneSet:
    """Scenes concatenated into one global state space."""

    scenes: list[NavScene]
    features: torch.Tensor = field(init=False)  # (Ntot, D)
    succ: torch.Tensor = field(init=False)  # (Ntot, 4) global ids, blocked -> self
    blocked: torch.Tensor = field(init=False)  # (Ntot, 4) bool
    offsets: torch.Tensor = field(init=False)  # (S,)
    sizes: torch.Tensor = field(init=False)  # (S,)

    def __post_init__(self) -> None:
        dims = {s.features.shape[1] for s in self.scenes}
        if len(dims) != 1:
            sizes = ", ".join(f"{s.name}: {s.features.shape[1]}" for s in self.scenes)
            raise InputError(f"data/scenes: the scenes trained together have different feature sizes ({sizes}); "
                             "one network needs one size: build every scene with the same encoder")
        sizes = [s.graph.shape[0] for s in self.scenes]
        offs = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self.features = torch.from_numpy(np.concatenate([s.features for s in self.scenes]).astype(np.float32))
        succ, blocked = [], []
        for s, o in zip(self.scenes, offs):
            g = s.graph.astype(np.int64)
            b = g < 0
            local = np.where(b, np.arange(g.shape[0])[:, None], g)
            succ.append(local + o)
            blocked.append(b)
        self.succ = torch.from_numpy(np.concatenate(succ))
        self.blocked = torch.from_numpy(np.concatenate(blocked))
        self.offsets = torch.from_numpy(offs)
        self.sizes = torch.tensor(sizes, dtype=torch.int64)
        # (pair) tables: pair p = (scene, target); dist rows padded to the largest scene.
        nmax = max(sizes)
        pair_scene, pair_target, rows = [], [], []
        for i, (s, o) in enumerate(zip(self.scenes, offs)):
            pair_scene += [i] * len(s.train_targets)
            pair_target += (np.asarray(s.train_targets, np.int64) + o).tolist()
            d = np.full((len(s.train_targets), nmax), -1, np.int32)
            d[:, : s.graph.shape[0]] = s.train_dist
            rows.append(d)
        self.pair_scene = torch.tensor(pair_scene, dtype=torch.int64)
        self.pair_target = torch.tensor(pair_target, dtype=torch.int64)
        self.pair_dist = torch.from_numpy(np.concatenate(rows))
        counts = [len(s.train_targets) for s in self.scenes]
        self.pair_offset = torch.tensor(np.concatenate([[0], np.cumsum(counts)[:-1]]), dtype=torch.int64)
        self.pair_count = torch.tensor(counts, dtype=torch.int64)

    @property
    def names(self) -> list[str]:
        return [s.name for s in self.scenes]

    @property
    def feature_dim(self) -> int:
        return int(self.features.shape[1])

    @property
    def num_states(self) -> int:
        return int(self.features.shape[0])


@dataclass(frozen=True)
class EnvConfig:
    RANGES: ClassVar[dict[str, str]] = {"max_episode_steps": ">=1"}  # the rewards may take any sign
    """the range of each number (:func:`pipeline.common.params.check_range`)"""
    goal_reward: float = 10.0
    """reward on the step that reaches the target (original: +10)"""
    step_reward: float = -0.01
    """reward of every other step (original: -0.01)"""
    collision_penalty: float = 0.0
    """added to the reward of a blocked move (original: none)"""
    progress_reward: float = 0.0
    """times the decrease in the distance to the target (in steps, turns included) added to every
    step's reward, as Habitat's ``DistanceToGoalReward`` (original: none, ``train=zhu``). A
    difference of potentials, so it changes how fast DRL finds the target, not which policy is
    best. With every state as a training target DRL learns its training targets only with it, and
    then loops on unseen ones (default: none, the study's reward)"""
    max_episode_steps: int = 5000
    """training episode cap; the original ends an episode after 5,000 steps"""


def episode_return(cfg: EnvConfig, steps: np.ndarray, success: np.ndarray, collisions: np.ndarray,
                   start_dist: np.ndarray, final_dist: np.ndarray) -> np.ndarray:
    """The undiscounted return of whole episodes: the sum of :meth:`NavEnv.step`'s rewards under
    ``cfg``, in closed form, from what the evaluator records. ``goal_reward`` on the step that
    reaches the target and ``step_reward`` on every other; ``collision_penalty`` per blocked move;
    ``progress_reward`` times the distance gained, which telescopes to ``start_dist -
    final_dist`` (distances in steps to the target; both must be known)."""
    steps = np.asarray(steps, dtype=float)
    ret = np.where(success, cfg.goal_reward + cfg.step_reward * (steps - 1), cfg.step_reward * steps)
    if cfg.collision_penalty:
        ret = ret + cfg.collision_penalty * np.asarray(collisions, dtype=float)
    if cfg.progress_reward:
        ret = ret + cfg.progress_reward * (np.asarray(start_dist, dtype=float) - np.asarray(final_dist, dtype=float))
    return ret


class NavEnv:
    """``num_envs_per_scene`` agents per scene (one count for all, or one per scene), stepped together."""

    def __init__(self, scenes: SceneSet, num_envs_per_scene: int | Sequence[int], config: EnvConfig,
                 generator: torch.Generator) -> None:
        self.scenes, self.cfg, self.gen = scenes, config, generator
        s = len(scenes.scenes)
        counts = [int(num_envs_per_scene)] * s if isinstance(num_envs_per_scene, (int, np.integer)) \
            else [int(c) for c in num_envs_per_scene]
        if len(counts) != s or min(counts) < 1:
            raise ValueError(f"agents per scene: need {s} counts >= 1, got {counts}")
        self.counts = counts
        self.num_envs = sum(counts)
        self.scene = torch.arange(s).repeat_interleave(torch.tensor(counts))
        b = self.num_envs
        self.pair = torch.zeros(b, dtype=torch.int64)
        self.target = torch.zeros(b, dtype=torch.int64)
        self.state = torch.zeros(b, dtype=torch.int64)
        self.history = torch.zeros(b, HISTORY, dtype=torch.int64)
        self.steps = torch.zeros(b, dtype=torch.int64)
        self.ep_return = torch.zeros(b, dtype=torch.float64)
        self.start_dist = torch.zeros(b, dtype=torch.int64)
        self._reset(torch.arange(b))

    # -- resets ---------------------------------------------------------------------------------
    def _reset(self, idx: torch.Tensor) -> None:
        if idx.numel() == 0:
            return
        sc = self.scene[idx]
        ss = self.scenes
        u = torch.rand(idx.numel(), generator=self.gen, dtype=torch.float64)
        pair = ss.pair_offset[sc] + (u * ss.pair_count[sc]).long().clamp_max(ss.pair_count[sc] - 1)
        size = ss.sizes[sc]
        start = torch.empty_like(pair)
        todo = torch.arange(idx.numel())
        for _ in range(32):  # rejection: a start from which the target is reachable, not the target
            u = torch.rand(todo.numel(), generator=self.gen, dtype=torch.float64)
            cand = (u * size[todo]).long().clamp_max(size[todo] - 1)
            ok = ss.pair_dist[pair[todo], cand] > 0
            start[todo[ok]] = cand[ok]
            todo = todo[~ok]
            if todo.numel() == 0:
                break
        if todo.numel():  # a scene where most states cannot reach the target: draw among valid ones
            valid = (ss.pair_dist[pair[todo]] > 0).double()
            start[todo] = torch.multinomial(valid, 1, generator=self.gen).squeeze(1)
        self.pair[idx] = pair
        self.target[idx] = ss.pair_target[pair]
        self.start_dist[idx] = ss.pair_dist[pair, start].long()
        g = start + ss.offsets[sc]
        self.state[idx] = g
        self.history[idx] = g[:, None].expand(-1, HISTORY)
        self.steps[idx] = 0
        self.ep_return[idx] = 0.0

    # -- stepping -------------------------------------------------------------------------------
    def step(self, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, dict[str, torch.Tensor]]:
        """Advance all agents by ``action`` (B,). Returns (reward (B,) float32, done (B,) bool,
        info of the finished episodes: length, return, reached, start_dist, final_dist, scene, and
        for telling the two ends apart: ``truncated`` (cut at ``max_episode_steps``, not reached),
        ``agent`` (their indices), ``final_history`` and ``final_target`` (before the reset))."""
        cfg = self.cfg
        nxt = self.scenes.succ[self.state, action]
        blocked = self.scenes.blocked[self.state, action]
        reached = nxt == self.target
        reward = torch.where(reached, torch.tensor(cfg.goal_reward), torch.tensor(cfg.step_reward))
        if cfg.collision_penalty:
            reward = reward + blocked.float() * cfg.collision_penalty
        if cfg.progress_reward:
            offset = self.scenes.offsets[self.scene]
            before = self.scenes.pair_dist[self.pair, self.state - offset].double()
            after = self.scenes.pair_dist[self.pair, nxt - offset].double()
            known = (before >= 0) & (after >= 0)  # -1: the target cannot be reached from there
            reward = reward + cfg.progress_reward * torch.where(known, before - after, torch.zeros_like(before))
        reward = reward.float()
        self.state = nxt
        self.history = torch.cat([self.history[:, 1:], nxt[:, None]], dim=1)
        self.steps += 1
        self.ep_return += reward.double()
        truncated = ~reached & (self.steps >= cfg.max_episode_steps)
        done = reached | truncated
        info: dict[str, torch.Tensor] = {}
        if bool(done.any()):
            idx = done.nonzero().squeeze(1)
            local = nxt[idx] - self.scenes.offsets[self.scene[idx]]
            info = {
                "length": self.steps[idx].clone(),
                "return": self.ep_return[idx].clone(),
                "reached": reached[idx].clone(),
                "start_dist": self.start_dist[idx].clone(),
                "final_dist": self.scenes.pair_dist[self.pair[idx], local].long(),
                "scene": self.scene[idx].clone(),
                "truncated": truncated[idx].clone(),
                "agent": idx.clone(),
                "final_history": self.history[idx].clone(),
                "final_target": self.target[idx].clone(),
            }
            self._reset(idx)
        return reward, done, info

    # -- checkpointing --------------------------------------------------------------------------
    _STATE = ("pair", "target", "state", "history", "steps", "ep_return", "start_dist")

    def state_dict(self) -> dict[str, torch.Tensor]:
        return {k: getattr(self, k).clone() for k in self._STATE}

    def load_state_dict(self, sd: dict[str, torch.Tensor]) -> None:
        for k in self._STATE:
            if sd[k].shape != getattr(self, k).shape:
                raise ValueError(f"env state '{k}' has shape {tuple(sd[k].shape)}, expected "
                                 f"{tuple(getattr(self, k).shape)} (different num_envs_per_scene?)")
            setattr(self, k, sd[k].clone())


def make_scene_set(scenes: Sequence[NavScene]) -> SceneSet:
    return SceneSet(list(scenes))
