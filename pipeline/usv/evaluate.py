"""Validation protocol of the study and success-rate statistics.

Starts: ``n`` (15) fixed positions, the ``i``-th at bearing ``360 * i / n`` degrees from the pole
and at distance ``linspace(50, 100, n)[(7 i) mod n]`` metres (a fixed shuffle, so that distance
and bearing are not tied together), facing the pole; the goal is 220 m from the start on the far
side of the pole, exactly behind it. The policy acts deterministically (Gaussian mean, most
likely bin). An episode succeeds when the vessel gets within 10 m of the goal and never comes
closer than 10 m to the pole.

Uncertainty: a two-level bootstrap over seeds and start positions -- resample the seeds with
replacement, then, independently, the start positions with replacement, and average the success
indicators; the 2.5 / 97.5 percentiles of ``n_boot`` such means give the 95 % interval.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from pipeline.usv.env import END_GOAL, END_NAMES, EnvConfig, Scenario, USVBatch, scenario_from_polar
from pipeline.usv.expert import SUCCESS_CLEARANCE, ExpertConfig, expert_actions

PAPER_SUCCESS = {  # Table 1 of the study, percent
    "gaussian_positional": {"gail": 86.6, "trpo": 100.0},
    "categorical_positional": {"gail": 100.0, "trpo": 100.0},
    "gaussian_radar": {"gail": 53.3, "trpo": 100.0},
    "categorical_radar": {"gail": 86.6, "trpo": 100.0},
}


def validation_scenario(cfg: EnvConfig, n: int = 15) -> Scenario:
    i = np.arange(n)
    distances = np.linspace(cfg.start_min, cfg.start_max, n)[(7 * i) % n] if n > 1 else np.array([cfg.start_min])
    bearings = 2 * math.pi * i / n
    return scenario_from_polar(cfg, distances, bearings)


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
    return {"paths": [[[round(x, 3), round(y, 3)] for x, y in p] for p in paths],
            "goal": scenario.goal.round(3).tolist(), "end": [END_NAMES[int(k)] for k in end],
            "min_pole": min_pole.round(3).tolist(), "final_goal_distance": final_goal.round(3).tolist(),
            "success": success.tolist(), "steps": steps.tolist()}


def evaluate_policy(actor, cfg: EnvConfig, n: int = 15) -> dict:
    """Deterministic validation episodes of ``actor``."""
    actor.eval()

    def act(batch: USVBatch) -> np.ndarray:
        with torch.no_grad():
            return actor.to_degrees(actor.mode(torch.as_tensor(batch.observe())))

    return rollout_paths(cfg, validation_scenario(cfg, n), act)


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


def bootstrap_success(success: np.ndarray, rng: np.random.Generator, n_boot: int = 2000,
                      level: float = 0.95) -> tuple[float, float, float]:
    """Mean success rate of a (seeds, episodes) 0/1 array and its two-level bootstrap interval."""
    success = np.asarray(success, dtype=np.float64)
    if success.ndim != 2 or success.size == 0:
        raise ValueError(f"success must be a non-empty (seeds, episodes) array, got shape {success.shape}")
    s, e = success.shape
    seeds = rng.integers(0, s, size=(n_boot, s))
    eps = rng.integers(0, e, size=(n_boot, e))
    means = success[seeds[:, :, None], eps[:, None, :]].mean(axis=(1, 2))
    alpha = (1 - level) / 2
    lo, hi = np.quantile(means, [alpha, 1 - alpha])
    return float(success.mean()), float(lo), float(hi)
