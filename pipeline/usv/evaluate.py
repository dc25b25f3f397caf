"""Validation protocol of the study and success-rate statistics.

Starts: ``n`` (15) fixed positions, the ``i``-th at bearing ``360 * i / n`` degrees from the pole
and at distance ``linspace(50, 100, n)[(7 i) mod n]`` metres (a fixed shuffle, so that distance
and bearing are not tied together), facing the pole; the goal is 220 m from the start on the far
side of the pole, exactly behind it. The policy acts deterministically (Gaussian mean, most
likely bin) unless sampled actions are asked for.

Two success rules, both requiring the vessel never to come closer than 10 m to the pole:

* **first pass** (the table's rule, as the study counts a miss by more than 10 m as a failure):
  the vessel passes within ``goal_radius`` (10 m) of the goal on its first approach. The approach
  ends when the vessel is abeam of the goal, i.e. when its progress along the start -> goal line
  first reaches the goal; a vessel that never gets there fails unless it reached the goal circle.
* **lenient** (the simulator's ending rule): the episode ended in the goal circle within the step
  cap, so a path that misses by 20 m and loops back in time counts.

Beyond the study's 15 starts: an *extended* validation (e.g. 200 starts spread the same way) to
shrink the sampling error, optionally with start-heading noise and sideways goal offsets, which
the simulator is not invariant to (a *shifted* set).

Statistics over seeds and the verdict against the study: :mod:`pipeline.usv.stats`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from pipeline.usv.env import END_GOAL, END_NAMES, EnvConfig, Scenario, USVBatch, scenario_from_polar, segment_distance
from pipeline.usv.expert import SUCCESS_CLEARANCE, ExpertConfig, expert_actions


def validation_scenario(cfg: EnvConfig, n: int = 15) -> Scenario:
    i = np.arange(n)
    distances = np.linspace(cfg.start_min, cfg.start_max, n)[(7 * i) % n] if n > 1 else np.array([cfg.start_min])
    bearings = 2 * math.pi * i / n
    return scenario_from_polar(cfg, distances, bearings)


def extended_scenario(cfg: EnvConfig, n: int, rng: np.random.Generator, *, heading_noise_deg: float = 0.0,
                      goal_offset: float = 0.0) -> Scenario:
    """``n`` starts spread like :func:`validation_scenario`; start headings off the pole line by
    N(0, ``heading_noise_deg``) and goals shifted sideways by U(-``goal_offset``, ``goal_offset``)
    metres, drawn from ``rng``."""
    base = validation_scenario(cfg, n)
    distance = np.linalg.norm(base.start, axis=1)
    bearing = np.arctan2(base.start[:, 1], base.start[:, 0])
    offset = rng.normal(0.0, math.radians(heading_noise_deg), n) if heading_noise_deg else None
    shift = rng.uniform(-goal_offset, goal_offset, n) if goal_offset else None
    return scenario_from_polar(cfg, distance, bearing, offset, shift)


def first_pass(path: np.ndarray, goal: np.ndarray, goal_radius: float, clearance: float) -> tuple[bool, float]:
    """``(success, pass distance)`` of one path under the first-pass rule (module docstring): the
    closest approach to the goal, and to the pole, over the path up to the step at which its
    progress along the start -> goal line first reaches the goal."""
    path = np.asarray(path, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    line = goal - path[0]
    length = float(np.linalg.norm(line))
    progress = (path - path[0]) @ (line / length)
    crossed = np.flatnonzero(progress >= length)
    k = int(crossed[0]) if crossed.size else len(path) - 1
    if k == 0:
        return bool(np.linalg.norm(path[0] - goal) <= goal_radius), float(np.linalg.norm(path[0] - goal))
    a, b = path[:k], path[1:k + 1]
    d_goal = float(segment_distance(a, b, np.broadcast_to(goal, a.shape)).min())
    d_pole = float(segment_distance(a, b, np.zeros_like(a)).min())
    return d_goal <= goal_radius and d_pole >= clearance, d_goal


def rollout_paths(cfg: EnvConfig, scenario: Scenario, act) -> dict:
    """Run ``act(batch) -> degrees`` from every start until all episodes ended.

    Returns per-episode lists: ``paths`` ([[x, y], ...]), ``end`` names, ``min_pole`` (m),
    ``final_goal_distance`` (m), ``success`` (bool), ``steps``.
    """
    n = len(scenario.start)
    batch = USVBatch(cfg, n)
    batch.reset(scenario)
    paths = [[batch.pos[i].tolist()] for i in range(n)]
    alive = np.ones(n, dtype=bool)
    end = np.zeros(n, dtype=np.int64)
    min_pole = np.zeros(n)
    steps = np.zeros(n, dtype=np.int64)
    while alive.any():
        u = act(batch)
        e, term, trunc = batch.step(u)
        for i in np.flatnonzero(alive):
            paths[i].append(batch.pos[i].tolist())
        steps[alive] += 1
        done = alive & (term | trunc)
        end[done] = e[done]
        min_pole[done] = batch.min_pole[done]
        alive &= ~done
    final_goal = np.array([np.linalg.norm(np.array(p[-1]) - g) for p, g in zip(paths, scenario.goal)])
    success = (end == END_GOAL) & (min_pole >= SUCCESS_CLEARANCE)
    passes = [first_pass(np.array(p), g, cfg.goal_radius, SUCCESS_CLEARANCE) for p, g in zip(paths, scenario.goal)]
    return {"paths": [[[round(x, 3), round(y, 3)] for x, y in p] for p in paths],
            "goal": scenario.goal.round(3).tolist(), "end": [END_NAMES[int(k)] for k in end],
            "min_pole": min_pole.round(3).tolist(), "final_goal_distance": final_goal.round(3).tolist(),
            "success": success.tolist(), "success_first_pass": [bool(ok) for ok, _ in passes],
            "pass_distance": [round(d, 3) for _, d in passes], "steps": steps.tolist()}


OUTCOME_KEYS = ("success", "success_first_pass", "pass_distance", "end", "min_pole")


def evaluate_policy(actor, cfg: EnvConfig, n: int = 15, *, scenario: Scenario | None = None,
                    sample_seed: int | None = None) -> dict:
    """Validation episodes of ``actor`` on ``scenario`` (default: the study's ``n`` starts):
    deterministic actions, or, with ``sample_seed``, actions sampled from the policy (a torch
    generator forked from that seed, so the episodes are reproducible)."""
    actor.eval()
    scenario = scenario if scenario is not None else validation_scenario(cfg, n)

    def act(batch: USVBatch) -> np.ndarray:
        with torch.no_grad():
            obs = torch.as_tensor(batch.observe())
            return actor.to_degrees(actor.mode(obs) if sample_seed is None else actor.dist(obs).sample())

    if sample_seed is None:
        return rollout_paths(cfg, scenario, act)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(int(sample_seed))
        return rollout_paths(cfg, scenario, act)


def evaluate_expert(cfg: EnvConfig, expert: ExpertConfig, rng: np.random.Generator, n: int = 15) -> dict:
    """The scripted expert (with its variability drawn from ``rng``) on the validation starts."""
    params = {
        "clearance": rng.uniform(expert.clearance_min, expert.clearance_max, n),
        "lookahead": rng.uniform(expert.lookahead_min, expert.lookahead_max, n),
        "side": rng.choice([-1.0, 1.0], n),
        "gain": rng.uniform(expert.gain_min, expert.gain_max, n),
    }
    noise = np.zeros(n)

    def act(batch: USVBatch) -> np.ndarray:
        nonlocal noise
        noise = 0.8 * noise + rng.normal(0.0, expert.noise_deg, n)
        return expert_actions(batch, params, noise)

    return rollout_paths(cfg, validation_scenario(cfg, n), act)


@dataclass(frozen=True)
class StartSet:
    """A validation set beyond the study's 15 starts (``usv.evaluate.<name>``): ``n_episodes``
    starts spread like the study's, headings off the pole line by N(0, ``heading_noise_deg``),
    goals shifted sideways by up to ``goal_offset`` metres, drawn from ``seed``."""

    n_episodes: int
    seed: int
    heading_noise_deg: float
    goal_offset: float

    def scenario(self, cfg: EnvConfig) -> Scenario:
        return extended_scenario(cfg, self.n_episodes, np.random.default_rng(self.seed),
                                 heading_noise_deg=self.heading_noise_deg, goal_offset=self.goal_offset)


def outcomes(actor, cfg: EnvConfig, scenarios: dict[str, Scenario]) -> dict[str, dict]:
    """The policy's outcomes (:data:`OUTCOME_KEYS`) on each named scenario."""
    out = {}
    for name, scen in scenarios.items():
        rec = evaluate_policy(actor, cfg, scenario=scen)
        out[name] = {k: rec[k] for k in OUTCOME_KEYS}
    return out
