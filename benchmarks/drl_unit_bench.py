"""Seconds per DRL unit, the two ways of taking the loss, side by side in one process.

    PYTHONPATH=. python benchmarks/drl_unit_bench.py [--rounds 8 --updates 3 --threads 2]

The default DRL unit (conf/train/default.yaml) is 1,400 updates of 6 scenes x 512 agents x 5
steps. This builds a scene set of the default MiniWorld scenes' state counts (180, 236, 312,
408, 632, 468; grid graphs, random features of the encoder's D = 1280), so its updates cost what
the pipeline's do, and times ``A2C.update`` for

- ``recompute`` (``train.drl.loss_from_rollout=false``, the committed runs): act without
  autograd, then one forward and backward over the rollout's frames;
- ``from rollout`` (``true``): act with autograd and differentiate the acting passes.

The two alternate in rounds (each round times ``--updates`` updates of each, the order flipped
every round) so that the machine's drift hits both; the ratio of their medians is the figure to
compare. Both matmul paths are measured: float32, and bfloat16 where the CPU runs it natively
(elsewhere the trainer falls back to float32, and so does this benchmark, saying so; ``--emulated``
then times bfloat16 as oneDNN emulates it on AVX-512 CPUs without BF16 units, against float32).
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from pipeline.nav.algorithms.a2c import A2C, A2CConfig
from pipeline.nav.env import EnvConfig, SceneSet
from pipeline.nav.model import SiameseActorCritic
from pipeline.nav.train import bfloat16_is_native
from train_bench import nav_scene

# (width, height) grids whose 4 headings give the default scenes' state counts
SHAPES = ((5, 9), (59, 1), (6, 13), (6, 17), (79, 2), (9, 13))
UPDATES_PER_UNIT = 1400


def trainers(dtype: torch.dtype, agents: int) -> dict[str, A2C]:
    scenes = SceneSet([nav_scene(f"s{i}", w, h, 1280, 10**6, i)[0] for i, (w, h) in enumerate(SHAPES)])
    out = {}
    for name, fused in (("recompute", False), ("from rollout", True)):
        g = torch.Generator().manual_seed(0)
        model = SiameseActorCritic(scenes.feature_dim, scenes.names, 512, generator=g)
        model.matmul_dtype = dtype
        out[name] = A2C(model, scenes, A2CConfig(num_envs_per_scene=agents, loss_from_rollout=fused), EnvConfig(), g)
    return out


def measure(runs: dict[str, A2C], rounds: int, updates: int) -> dict[str, float]:
    for a2c in runs.values():
        a2c.update(1e-3)  # warm-up
    times: dict[str, list[float]] = {k: [] for k in runs}
    names = list(runs)
    for r in range(rounds):
        for name in (names if r % 2 == 0 else names[::-1]):
            t = time.perf_counter()
            for _ in range(updates):
                runs[name].update(1e-3)
            times[name].append((time.perf_counter() - t) / updates)
    return {k: statistics.median(v) for k, v in times.items()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--rounds", type=int, default=8)
    p.add_argument("--updates", type=int, default=3, help="updates of each variant per round")
    p.add_argument("--agents", type=int, default=512, help="agents per scene (the default unit: 512)")
    p.add_argument("--emulated", action="store_true",
                   help="without native bfloat16: also time bfloat16 as oneDNN emulates it against float32")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} threads, 6 scenes x {args.agents} agents x 5 steps per update")
    paths = [("float32", torch.float32)]
    if bfloat16_is_native():
        paths.append(("bfloat16", torch.bfloat16))
    else:
        print("bfloat16: not native on this CPU (the trainer falls back to float32); float32 only")
        if args.emulated:  # what training did on AVX-512 CPUs without BF16 before the fallback knew them
            runs = {"float32": trainers(torch.float32, args.agents)["from rollout"],
                    "emulated bfloat16": trainers(torch.bfloat16, args.agents)["from rollout"]}
            med = measure(runs, args.rounds, args.updates)
            for name, sec in med.items():
                print(f"{name:17s} from rollout {sec:.3f} s/update = {sec * UPDATES_PER_UNIT / 60:5.1f} min per unit")
            print(f"emulated bfloat16 / float32: {med['emulated bfloat16'] / med['float32']:.2f}x")
    for label, dtype in paths:
        med = measure(trainers(dtype, args.agents), args.rounds, args.updates)
        for name, sec in med.items():
            print(f"{label:8s} {name:12s} {sec:.3f} s/update = {sec * UPDATES_PER_UNIT / 60:5.1f} min per "
                  f"{UPDATES_PER_UNIT:,}-update unit (median of {args.rounds} rounds)")
        print(f"{label:8s} recompute / from rollout: {med['recompute'] / med['from rollout']:.2f}x")


if __name__ == "__main__":
    main()
