"""Benchmark: batched, memoised evaluation against a per-episode loop, side by side.

    python benchmarks/eval_bench.py [--scene data/scenes/living_room_08.h5] [--threads 2]

Both run the same untrained network (D from the scene) under the study's protocol (stochastic
policy); the loop computes the plain per-frame forward for one episode at a time, as the
original evaluation does. Prints agent-steps/s for each and their ratio, and the wall time of a
full evaluation stage extrapolated from the measured rate. Not a test: machines are noisy.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from pipeline.nav.evaluation import run_episodes, run_episodes_loop
from pipeline.nav.model import SiameseActorCritic
from pipeline.scenes.contract import read_scene
from pipeline.scenes.sources.grid import make_grid_scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scene", type=Path, default=Path("data/scenes/living_room_08.h5"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--episodes", type=int, default=500)
    ap.add_argument("--max-steps", type=int, default=10_000)
    ap.add_argument("--loop-episodes", type=int, default=3)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    if args.scene.exists():
        scene = read_scene(args.scene, load_observation=False, check_distances=False)
        feats, graph, name = scene.features(0), scene.graph, args.scene.stem
    else:
        scene = make_grid_scene(12, 10, obstacle_fraction=0.1, seed=0)
        feats = np.random.default_rng(0).standard_normal((scene.num_states, 1280)).astype(np.float32)
        graph, name = scene.graph, "grid 12x10 (random 1280-d features)"
    n, d = feats.shape
    model = SiameseActorCritic(d, ["s"], generator=torch.Generator().manual_seed(0)).eval()
    rng = np.random.default_rng(0)
    targets = np.repeat(rng.choice(n, 5, replace=False), args.episodes // 5)
    starts = rng.integers(0, n, targets.size)
    print(f"scene {name}: {n} states, D = {d}, {torch.get_num_threads()} threads, untrained network")

    t0 = time.perf_counter()
    batch = run_episodes(model, 0, feats, graph, targets, starts, max_steps=args.max_steps,
                         generator=torch.Generator().manual_seed(0))
    t_b = time.perf_counter() - t0
    rate_b = batch.steps.sum() / t_b
    print(f"batched + memoised: {targets.size} episodes, {batch.steps.sum():,} agent-steps in {t_b:.1f} s "
          f"= {rate_b:,.0f} agent-steps/s (success {batch.success.mean():.0%})")

    t0 = time.perf_counter()
    loop = run_episodes_loop(model, 0, feats, graph, targets[: args.loop_episodes], starts[: args.loop_episodes],
                             max_steps=min(args.max_steps, 2000), generator=torch.Generator().manual_seed(0))
    t_l = time.perf_counter() - t0
    rate_l = loop.steps.sum() / t_l
    print(f"per-episode loop:   {args.loop_episodes} episodes, {loop.steps.sum():,} agent-steps in {t_l:.1f} s "
          f"= {rate_l:,.0f} agent-steps/s")
    print(f"ratio batched / loop: {rate_b / rate_l:,.0f}x")


if __name__ == "__main__":
    main()
