"""Training throughput, side by side in one run (a benchmark, not a test; 2 torch threads).

    PYTHONPATH=. python benchmarks/train_bench.py [--quick --updates 3]   # minutes on 2 shared cores

1. One 1,600-state scene (20 x 20 cells x 4 headings), random features D = 2048, Zhu's network:
   our batched A2C (per-state tables, one update per B x 5 frames) against a plain per-worker
   implementation like the original (one environment, per-frame forward of the full network
   for acting, then a forward + backward of the 5-frame rollout, one RMSProp update per rollout).
2. The training step's share of this machine's measured fp32 matmul throughput.
3. BC samples/s on the same scene.
4. The study's setting (6 scenes, ~2,000 states, D = 1280) to choose ``train.frames_per_unit``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from pipeline.nav.algorithms.a2c import A2C, A2CConfig, per_worker_loss
from pipeline.nav.optim import RMSPropConfig, ZhuRMSProp
from pipeline.nav.algorithms.bc import BC, BCConfig
from pipeline.nav.datasets import build_bc_dataset
from pipeline.nav.env import EnvConfig, NavEnv, NavScene, SceneSet
from pipeline.nav.model import SiameseActorCritic
from pipeline.scenes.graph import distances_to, optimal_action_mask, pack_mask


def grid_graph(w: int, h: int) -> np.ndarray:
    dirs = ((0, 1), (1, 0), (0, -1), (-1, 0))
    n = w * h * 4
    g = np.full((n, 4), -1, np.int64)
    for y in range(h):
        for x in range(w):
            for r in range(4):
                s = (y * w + x) * 4 + r
                dx, dy = dirs[r]
                for a, sg in ((0, 1), (3, -1)):
                    nx, ny = x + sg * dx, y + sg * dy
                    if 0 <= nx < w and 0 <= ny < h:
                        g[s, a] = (ny * w + nx) * 4 + r
                g[s, 1], g[s, 2] = (y * w + x) * 4 + (r + 1) % 4, (y * w + x) * 4 + (r - 1) % 4
    return g


def nav_scene(name: str, w: int, h: int, dim: int, num_targets: int, seed: int) -> tuple[NavScene, object]:
    rng = np.random.default_rng(seed)
    g = grid_graph(w, h)
    n = g.shape[0]
    targets = np.sort(rng.choice(n, size=min(num_targets, n), replace=False))
    dist = distances_to(g, targets)
    feats = rng.standard_normal((n, dim)).astype(np.float32)
    ns = NavScene(name, feats, g, targets, dist)
    bits = pack_mask(optimal_action_mask(g, dist))
    ds = build_bc_dataset(name, g, targets, dist, bits, targets, rng)
    return ns, ds


def matmul_gflops(n: int, d: int, m: int, reps: int = 5) -> float:
    a, b = torch.randn(n, d), torch.randn(d, m)
    a @ b
    t = time.perf_counter()
    for _ in range(reps):
        a @ b
    return 2 * n * d * m * reps / (time.perf_counter() - t) / 1e9


def time_ours(ss: SceneSet, envs_per_scene: int, updates: int, hidden: int = 512) -> tuple[float, float]:
    g = torch.Generator().manual_seed(0)
    model = SiameseActorCritic(ss.feature_dim, ss.names, hidden, generator=g)
    a2c = A2C(model, ss, A2CConfig(num_envs_per_scene=envs_per_scene), EnvConfig(), g)
    a2c.update(7e-4)
    t = time.perf_counter()
    for _ in range(updates):
        a2c.update(7e-4)
    dt = time.perf_counter() - t
    return updates * a2c.frames_per_update / dt, dt / updates


def flops_per_update(n_states: int, d: int, frames: int, batch: int, hidden: int = 512) -> float:
    """Useful FLOPs of one update: tables forward + weight gradient, per-frame layers x3, bootstrap."""
    h = hidden
    tables = 2 * n_states * d * 4 * h * 2 + 2 * n_states * h * h * 3
    per_frame = 2 * (h * h + h * h + 5 * h)
    return tables + frames * per_frame * 3 + batch * per_frame


def time_per_worker(ns: NavScene, updates: int, hidden: int = 512) -> float:
    """The original's loop: one agent, forward per step, 5-step rollout recomputed with grad."""
    ss = SceneSet([ns])
    g = torch.Generator().manual_seed(0)
    model = SiameseActorCritic(ss.feature_dim, ss.names, hidden, generator=g)
    env = NavEnv(ss, 1, EnvConfig(), g)
    opt = ZhuRMSProp(model.parameters(), RMSPropConfig())

    def one_update() -> None:
        loss, n = per_worker_loss(model, env, g)  # Zhu's value loss: value_coef 0.25
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 40.0)
        opt.step(7e-4)
        one_update.frames += n

    one_update.frames = 0
    one_update()
    one_update.frames = 0
    t = time.perf_counter()
    for _ in range(updates):
        one_update()
    return one_update.frames / (time.perf_counter() - t)


def time_bc(ss: SceneSet, data, batch: int, updates: int) -> float:
    g = torch.Generator().manual_seed(0)
    model = SiameseActorCritic(ss.feature_dim, ss.names, 512, generator=g)
    bc = BC(model, ss, data, BCConfig(batch_size=batch), np.random.default_rng(0))
    bc.update(1e-3)
    t = time.perf_counter()
    n = sum(bc.update(1e-3)["frames"] for _ in range(updates))
    return n / (time.perf_counter() - t)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--envs", type=int, default=2048,
                   help="agents in the 1,600-state scene (measured: 1024 gives ~98x, 2048 ~146x the per-worker rate)")
    p.add_argument("--updates", type=int, default=6)
    p.add_argument("--quick", action="store_true")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} threads")

    ns, ds = nav_scene("big", 20, 20, 2048, 1600, 0)
    ss = SceneSet([ns])
    peak = matmul_gflops(1600, 2048, 2048)
    print(f"matmul (1600 x 2048) @ (2048 x 2048) fp32: {peak:.1f} GFLOP/s")
    fps_ours, sec = time_ours(ss, args.envs, args.updates)
    frames = args.envs * 5
    share = flops_per_update(1600, 2048, frames, args.envs) / sec / 1e9 / peak
    fps_plain = time_per_worker(ns, 10 if args.quick else 40)
    print(f"[1] DRL, 1,600 states, D=2048: ours {fps_ours:,.0f} frames/s (B={args.envs}, {sec:.2f} s/update) | "
          f"per-worker {fps_plain:,.0f} frames/s | ratio {fps_ours / fps_plain:,.0f}x")
    print(f"[2] our update: {flops_per_update(1600, 2048, frames, args.envs) / 1e9:.1f} GFLOP useful, "
          f"{flops_per_update(1600, 2048, frames, args.envs) / sec / 1e9:.1f} GFLOP/s = {100 * share:.0f}% of measured matmul")
    bc_sps = time_bc(ss, [ds], 1024, 10 if args.quick else 30)
    print(f"[3] BC, 1,600 states, D=2048, batch 1024: {bc_sps:,.0f} samples/s")

    # [4] The study: 6 scenes of about the THOR sizes, D = 1280 (EfficientNet-Lite0), 20 training targets each.
    sizes = ((5, 9), (6, 9), (8, 11), (8, 13), (9, 13), (9, 13))  # 180 .. 468 states
    pairs = [nav_scene(f"s{i}", w, h, 1280, 20, i) for i, (w, h) in enumerate(sizes)]
    study = SceneSet([x[0] for x in pairs])
    fps_study, sec_study = time_ours(study, 200, args.updates)
    bc_study = time_bc(study, [x[1] for x in pairs], 1024, 10 if args.quick else 40)
    n_states = study.num_states
    drl_units, il_units = 5 * 3, 5 * 3  # per seed: DRL 1+2+1+1, IL 1+2+1+1; 3 seeds
    budget_s = 25 * 60  # leave ~5 of the 30 minutes for process start-up, loading and writing
    fpu = budget_s / (drl_units / fps_study + il_units / bc_study)
    print(f"[4] study setting ({n_states} states, 6 scenes, D=1280, B=1200): DRL {fps_study:,.0f} frames/s "
          f"({sec_study:.2f} s/update), BC {bc_study:,.0f} samples/s")
    print(f"    15 DRL units + 15 IL units in {budget_s / 60:.0f} min -> frames_per_unit <= {fpu:,.0f}")
    for f in (200_000, 300_000, 400_000):
        est = drl_units * f / fps_study + il_units * f / bc_study
        print(f"    frames_per_unit={f:,}: estimated training time {est / 60:.1f} min (sequential, 2 threads)")


if __name__ == "__main__":
    main()
