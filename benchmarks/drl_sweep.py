"""Time-to-quality of DRL settings on the built default scenes (a measurement, not a test).

    PYTHONPATH=. python benchmarks/drl_sweep.py --scenes bathroom_02 --targets 5 \
        --set num_envs_per_scene=64 optimizer=adam lr=1e-3 --seconds 120

Trains one network on the given scenes (their dumps, splits and expert tables must be built:
``dvc repro datasets``) with ``train.drl`` from params.yaml plus ``--set`` overrides, and every
``--probe-every`` training seconds measures the stochastic policy on fixed episodes to the
training targets (:mod:`pipeline.nav.quality`; probe time is not training time). Quality is
reached when every scene's mean length is <= ``--goal`` x its mean shortest path. Prints one
line per probe and a final JSON line (for collecting a sweep).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import torch
import yaml

from pipeline.nav.algorithms.a2c import A2C
from pipeline.nav.optim import linear_lr
from pipeline.nav.model import SiameseActorCritic
from pipeline.nav.quality import summarise, training_target_probe
from pipeline.nav.schedule import train_config
from pipeline.nav.train import matmul_dtype_of
from pipeline.nav.inputs import load_scene_set


def _value(text: str):
    return yaml.safe_load(text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenes", nargs="+", required=True)
    ap.add_argument("--targets", type=int, default=5, help="training targets per scene (the split's first k)")
    ap.add_argument("--set", nargs="*", default=[], help="train.drl overrides key=value (rmsprop.x=... too)")
    ap.add_argument("--seconds", type=float, default=120.0, help="training wall-time limit")
    ap.add_argument("--probe-every", type=float, default=10.0)
    ap.add_argument("--by-updates", action="store_true",
                    help="--seconds and --probe-every count updates, not seconds (for parallel sweeps of "
                         "learning per update, where wall time is shared)")
    ap.add_argument("--goal", type=float, default=1.5)
    ap.add_argument("--cap", type=int, default=500, help="probe episode cap")
    ap.add_argument("--starts", type=int, default=20, help="probe starts per training target")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--label", default="")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)

    params = yaml.safe_load(Path("params.yaml").read_text())
    drl = dict(params["train"]["drl"])
    drl["rmsprop"] = dict(drl["rmsprop"])
    env = dict(params["train"]["env"])
    for kv in args.set:
        k, v = kv.split("=", 1)
        if k.startswith("rmsprop."):
            drl["rmsprop"][k.split(".", 1)[1]] = _value(v)
        elif k.startswith("env."):
            env[k.split(".", 1)[1]] = _value(v)
        else:
            drl[k] = _value(v)
    cfg = train_config({**{k: v for k, v in params["train"].items() if k not in ("drl", "env")}, "drl": drl,
                        "env": env})
    scenes = load_scene_set(args.scenes, Path("data/scenes"), Path("data/splits/seed0"), Path("data/experts"))
    # keep the first k training targets of each scene
    from pipeline.nav.env import NavScene, SceneSet

    scenes = SceneSet([NavScene(s.name, s.features, s.graph, s.train_targets[: args.targets],
                                s.train_dist[: args.targets]) for s in scenes.scenes])
    probe = training_target_probe(scenes, starts_per_target=args.starts, max_steps=args.cap, seed=1234)
    gen = torch.Generator().manual_seed(args.seed)
    model = SiameseActorCritic(scenes.feature_dim, scenes.names, cfg.hidden, generator=gen)
    model.matmul_dtype = matmul_dtype_of(cfg.matmul_dtype)
    a2c = A2C(model, scenes, cfg.drl, cfg.env, gen)
    total = args.seconds
    train_s, frames, updates, next_probe = 0.0, 0, 0, 0.0
    reached_at = None
    curve = []
    ent = float("nan")
    while True:
        clock = updates if args.by_updates else train_s
        if clock >= next_probe:
            q = probe(model)
            worst = max(v["ratio"] for v in q.values())
            m = summarise(q)
            curve.append({"s": round(train_s, 2), "frames": frames, "updates": updates, "worst_ratio": worst,
                          "ratio": m["ratio"], "success": m["success"], "entropy": ent})
            print(f"{train_s:7.1f}s {frames:9d} fr {updates:6d} upd  ratio mean {m['ratio']:6.2f} worst {worst:6.2f}"
                  f"  success {m['success']:.2f}  entropy {ent:.3f}  per scene "
                  + " ".join(f"{v['ratio']:.1f}" for v in q.values()), flush=True)
            if worst <= args.goal and reached_at is None:
                reached_at = {"s": round(train_s, 2), "frames": frames, "updates": updates}
                break
            next_probe += args.probe_every
            if clock >= total:
                break
        lr = linear_lr(cfg.drl.lr, clock, total) if cfg.drl.anneal_lr else cfg.drl.lr
        t = time.perf_counter()
        st = a2c.update(lr)
        train_s += time.perf_counter() - t
        frames += st["frames"]
        updates += 1
        ent = st["entropy"]
    out = {"label": args.label, "scenes": args.scenes, "targets": args.targets, "set": args.set,
           "reached": reached_at, "final": curve[-1], "frames_per_update": a2c.frames_per_update,
           "agents": a2c.env.counts, "per_scene": {k: v["ratio"] for k, v in q.items()},
           "s_per_update": train_s / max(updates, 1)}
    print("RESULT " + json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
