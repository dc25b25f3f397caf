"""Wall time to a policy that works, side by side in one run (a benchmark, not a test).

    PYTHONPATH=. python benchmarks/time_to_quality.py [--scene bathroom_02 --targets 5 --a-seconds 300]

Needs the built default scenes (``dvc repro datasets``). Quality is measured, never assumed: the
stochastic policy's mean episode length to the training targets, on fixed starts, with the
batched evaluator (:mod:`pipeline.nav.quality`), against the mean shortest path of the same
episodes. "Works" means length <= ``--goal`` (1.5) x shortest.

(a) **per-worker, like the original**: as many asynchronous worker processes as cores, each one
    agent (a training target drawn at every reset), acting with the full per-frame forward,
    one update of the shared weights per 5 frames (Hogwild), Zhu's RMSProp (square average
    initialised to 1 and shared by the workers, epsilon 0.1 inside the root), lr 7e-4, value loss
    0.5 * l2_loss, per-variable clip 40; one torch thread per worker.
(b) **the project's default DRL**: ``train.drl`` of params.yaml, 2 torch threads.

Both are snapshotted at the same wall times and measured after their runs, so measuring never
competes with training for the cores. (b) stops once its snapshot reaches quality (its measure is
then known); (a) runs ``--a-seconds`` and, if it never reaches quality, its quality at (b)'s
time-to-quality is printed and the ratio is a lower bound.

BC: seconds of the default ``train.bc`` until accuracy on its training samples >= 95%.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import time
from pathlib import Path

import numpy as np
import torch
import torch.multiprocessing as mp
import yaml

from pipeline.nav.algorithms.a2c import A2C, per_worker_loss
from pipeline.nav.optim import clip_gradients, linear_lr
from pipeline.nav.algorithms.bc import BC, optimal_action_rate
from pipeline.nav.datasets import read_bc_dataset
from pipeline.nav.env import EnvConfig, NavEnv, NavScene, SceneSet
from pipeline.nav.model import SiameseActorCritic
from pipeline.nav.quality import summarise, training_target_probe
from pipeline.nav.schedule import train_config
from pipeline.nav.train import matmul_dtype_of
from pipeline.nav.inputs import load_scene_set


def _worker(rank: int, shared: SiameseActorCritic, square_avg: list[torch.Tensor], scene: NavScene,
            seconds: float, frames: "mp.Value", go: "mp.Event") -> None:
    torch.set_num_threads(1)
    ss = SceneSet([scene])
    gen = torch.Generator().manual_seed(1000 + rank)
    local = copy.deepcopy(shared)
    env = NavEnv(ss, 1, EnvConfig(), gen)
    shared_params, local_params = list(shared.parameters()), list(local.parameters())
    go.wait()
    t_end = time.perf_counter() + seconds
    while time.perf_counter() < t_end:
        with torch.no_grad():
            for p, q in zip(local_params, shared_params):
                p.copy_(q)
        loss, n = per_worker_loss(local, env, gen)  # Zhu's value loss 0.5 * l2_loss: value_coef 0.25
        local.zero_grad()
        loss.backward()
        clip_gradients(local_params, 40.0, "per_variable")
        with torch.no_grad():  # Zhu's RMSProp on the shared weights and statistics
            for p, q, ms in zip(local_params, shared_params, square_avg):
                ms.mul_(0.99).addcmul_(p.grad, p.grad, value=0.01)
                q.addcdiv_(p.grad, (ms + 0.1).sqrt(), value=-7e-4)
        with frames.get_lock():
            frames.value += n


def run_per_worker(scene: NavScene, hidden: int, workers: int, seconds: float, snap: float, seed: int):
    ss = SceneSet([scene])
    model = SiameseActorCritic(ss.feature_dim, ss.names, hidden, generator=torch.Generator().manual_seed(seed))
    model.share_memory()
    square_avg = [torch.ones_like(p).share_memory_() for p in model.parameters()]
    ctx = mp.get_context("spawn")
    frames, go = ctx.Value("q", 0), ctx.Event()
    procs = [ctx.Process(target=_worker, args=(r, model, square_avg, scene, seconds, frames, go)) for r in range(workers)]
    for p in procs:
        p.start()
    time.sleep(3.0)  # let the workers import and build their environments before the clock starts
    snaps = [(0.0, 0, copy.deepcopy(model.state_dict()))]
    go.set()
    t0 = time.perf_counter()
    nxt = snap
    while any(p.is_alive() for p in procs):
        time.sleep(0.05)
        el = time.perf_counter() - t0
        if el >= nxt and el <= seconds:
            snaps.append((el, frames.value, {k: v.clone() for k, v in model.state_dict().items()}))
            nxt += snap
    for p in procs:
        p.join()
    snaps.append((time.perf_counter() - t0, frames.value, {k: v.clone() for k, v in model.state_dict().items()}))
    return model, snaps


def run_ours(scenes: SceneSet, cfg, seconds: float, snap: float, seed: int, probe, goal: float):
    gen = torch.Generator().manual_seed(seed)
    model = SiameseActorCritic(scenes.feature_dim, scenes.names, cfg.hidden, generator=gen)
    model.matmul_dtype = matmul_dtype_of(cfg.matmul_dtype)
    a2c = A2C(model, scenes, cfg.drl, cfg.env, gen)
    curve = [(0.0, 0, summarise(probe(model)))]
    train_s, frames, nxt = 0.0, 0, snap
    while train_s < seconds:
        t = time.perf_counter()
        lr = linear_lr(cfg.drl.lr, train_s, seconds) if cfg.drl.anneal_lr else cfg.drl.lr
        frames += a2c.update(lr)["frames"]
        train_s += time.perf_counter() - t
        if train_s >= nxt:
            curve.append((train_s, frames, summarise(probe(model))))  # probe time is not training time
            nxt += snap
            if curve[-1][2]["ratio"] <= goal:
                break
    return curve, a2c


def time_bc(scenes: SceneSet, data, cfg, seconds: float, every: int, seed: int, goal: float = 0.95):
    gen = torch.Generator().manual_seed(seed)
    model = SiameseActorCritic(scenes.feature_dim, scenes.names, cfg.hidden, generator=gen)
    model.matmul_dtype = matmul_dtype_of(cfg.matmul_dtype)
    bc = BC(model, scenes, data, cfg.bc, np.random.default_rng(seed))
    train_s, samples, updates, curve = 0.0, 0, 0, []
    sel = [d.select_forms(list(cfg.bc.forms)) for d in data]
    while train_s < seconds:
        t = time.perf_counter()
        samples += bc.update(cfg.bc.lr)["frames"]
        train_s += time.perf_counter() - t
        updates += 1
        if updates % every == 0:
            acc = float(np.mean([optimal_action_rate(model, scenes, d, i) for i, d in enumerate(sel)]))
            curve.append((train_s, samples, updates, acc))
            if acc >= goal:
                break
    return curve


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="bathroom_02")
    ap.add_argument("--targets", type=int, default=5)
    ap.add_argument("--goal", type=float, default=1.5)
    ap.add_argument("--b-seconds", type=float, default=300.0, help="limit for (b)")
    ap.add_argument("--a-seconds", type=float, default=450.0,
                    help="run time of (a); to show a ratio of 20x it must exceed 20 x (b)'s time-to-quality")
    ap.add_argument("--snap", type=float, default=5.0, help="snapshot interval, wall seconds")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--skip-a", action="store_true")
    args = ap.parse_args()

    params = yaml.safe_load(Path("params.yaml").read_text())
    cfg = train_config(params["train"])
    full = load_scene_set([args.scene], Path("data/scenes"), Path("data/splits/seed0"), Path("data/experts"))
    s0 = full.scenes[0]
    scene = NavScene(s0.name, s0.features, s0.graph, s0.train_targets[: args.targets], s0.train_dist[: args.targets])
    scenes = SceneSet([scene])
    probe = training_target_probe(scenes, starts_per_target=20, max_steps=500, seed=1234)
    shortest = summarise(probe.random_walk())["shortest"]
    print(f"scene {args.scene}: {scenes.num_states} states, D = {scenes.feature_dim}, {args.targets} training "
          f"targets; probe: {probe.episodes} fixed episodes, cap 500, mean shortest path {shortest:.2f}; "
          f"goal: length <= {args.goal} x shortest")
    print(f"random walk on the probe: length / shortest = {summarise(probe.random_walk())['ratio']:.1f}")

    torch.set_num_threads(2)
    curve_b, a2c = run_ours(scenes, cfg, args.b_seconds, args.snap, args.seed, probe, args.goal)
    ttq_b = next((t for t, _, q in curve_b if q["ratio"] <= args.goal), None)
    fr_b = next((f for t, f, q in curve_b if q["ratio"] <= args.goal), None)
    d = cfg.drl
    print(f"(b) ours: {d.num_envs_per_scene} agents x t_max {d.t_max} = {a2c.frames_per_update} frames/update, "
          f"{d.optimizer} lr {d.lr}, first layer per {a2c.first_layer}")
    for t, f, q in curve_b:
        print(f"    {t:7.1f} s {f:9d} frames  length/shortest {q['ratio']:6.2f}  success {q['success']:.2f}")

    result = {"scene": args.scene, "targets": args.targets, "goal": args.goal,
              "b": {"seconds": ttq_b, "frames": fr_b, "curve": [(t, f, q["ratio"]) for t, f, q in curve_b]}}
    if not args.skip_a:
        torch.set_num_threads(1)
        model_a, snaps = run_per_worker(scene, cfg.hidden, args.workers, args.a_seconds, args.snap, args.seed)
        torch.set_num_threads(2)
        curve_a = []
        for t, f, sd in snaps:
            model_a.load_state_dict(sd)
            curve_a.append((t, f, summarise(probe(model_a))))
        ttq_a = next((t for t, _, q in curve_a if q["ratio"] <= args.goal), None)
        print(f"(a) per-worker like the original: {args.workers} asynchronous workers, 1 agent each, 5 frames/update")
        for t, f, q in curve_a:
            print(f"    {t:7.1f} s {f:9d} frames  length/shortest {q['ratio']:6.2f}  success {q['success']:.2f}")
        if ttq_b is not None:
            at_b = min(curve_a, key=lambda x: abs(x[0] - ttq_b))
            print(f"quality at (b)'s time-to-quality ({ttq_b:.1f} s): (a) {at_b[2]['ratio']:.2f}, (b) "
                  f"<= {args.goal}")
        if ttq_a is not None and ttq_b is not None:
            print(f"time to quality: (a) {ttq_a:.1f} s, (b) {ttq_b:.1f} s -> (b) is {ttq_a / ttq_b:.1f}x sooner")
        elif ttq_b is not None:
            print(f"time to quality: (a) not within {curve_a[-1][0]:.0f} s (final length/shortest "
                  f"{curve_a[-1][2]['ratio']:.2f}), (b) {ttq_b:.1f} s -> (b) is > {curve_a[-1][0] / ttq_b:.1f}x sooner")
        result["a"] = {"seconds": ttq_a, "curve": [(t, f, q["ratio"]) for t, f, q in curve_a]}

    bc_data = [read_bc_dataset(Path("data/datasets/seed0") / f"{args.scene}.npz")]
    keep = set(scene.train_targets.tolist())
    ds = bc_data[0]
    m = np.isin(ds.target, list(keep))
    from pipeline.nav.datasets import BCDataset

    ds = BCDataset(ds.scene, ds.history[m], ds.target[m], ds.optimal[m], ds.form[m])
    curve_bc = time_bc(scenes, [ds], cfg, 300.0, 10, args.seed)
    hit = next((c for c in curve_bc if c[3] >= 0.95), None)
    print(f"BC ({cfg.bc.optimizer} lr {cfg.bc.lr}, batch {cfg.bc.batch_size}, {len(ds)} samples): " +
          (f"95% training accuracy after {hit[0]:.1f} s, {hit[1]:,} samples, {hit[2]} updates" if hit else
           f"not 95% within 300 s (last {curve_bc[-1][3]:.1%})"))
    result["bc"] = {"seconds": hit[0] if hit else None, "curve": curve_bc}
    print("RESULT " + json.dumps(result))


if __name__ == "__main__":
    main()
