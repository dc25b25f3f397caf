"""Are a trained network's misses on unseen targets loops of a too-sure policy? Re-score it tempered.

  python benchmarks/temper_probe.py /tmp/bc_sweep/il2-b1024 --tau 1 1.5 2 3
  python benchmarks/temper_probe.py /tmp/bc_sweep/il2-b1024 --tau 1 3 --targets   # and per unseen target

Reads one variant directory written by ``benchmarks/bc_sweep.py`` (or one coverage stage's output:
``model.pt``, ``splits/``, ``summary.json``, ``params.yaml``) and scores its network again on the
same unseen-target trials (the same starts, cap and action-draw generators as the coverage stage's
evaluation, so ``--tau 1`` reproduces its ``episodes.csv``), with every scene head's policy logits
divided by tau (the policy layer's weights and bias scaled by 1/tau: the same as sampling from
``softmax(logits / tau)``). If the misses were a sure policy stuck in a loop, a flatter policy would
leave the loop and, like the random walk, reach the target sooner or later. Prints one row per tau:
success at the cap and within the short cap, mean steps (a failure counts the cap), SPL, pairs within
2x the shortest path; with ``--targets`` also each unseen target that some tau reaches in under 90 %
of its trials; with ``--training-targets`` also the training monitor's measure of the training
targets (its fixed draw of up to 20 per scene, 10 starts each, cap 500: mean length over the shortest
path per scene, the measure of the DRL goal "<= 2x on the training targets").

Not a test. The numbers it gave: ``benchmarks/bc_sweep.md``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def tempered(model, tau: float):
    """``model`` with every head's policy logits divided by ``tau`` > 0 (in place; returns it)."""
    import torch

    with torch.no_grad():
        for head in model.heads:
            head.policy.weight.div_(tau)
            head.policy.bias.div_(tau)
    return model


class Run:
    """One variant directory, read once: its summary, params, scenes and splits, and the network at a
    temperature (a fresh copy from ``model.pt`` each time)."""

    def __init__(self, run_dir: Path, scene_dir: Path) -> None:
        from pipeline.common.params import get, load_params
        from pipeline.nav.splits import Split
        from pipeline.scenes.contract import read_scene

        self.dir = run_dir
        self.summary = json.loads((run_dir / "summary.json").read_text())
        self.params = load_params(run_dir / "params.yaml")
        self.names = list(get(self.params, "scenes.names"))
        self.scene_dir = scene_dir
        self.scenes = {n: read_scene(scene_dir / f"{n}.h5", load_observation=False, check_distances=False)
                       for n in self.names}
        self.splits = {n: Split.from_dict(json.loads((run_dir / "splits" / f"{n}.json").read_text())) for n in self.names}

    def model(self, tau: float):
        from pipeline.nav.model import load_model

        return tempered(load_model(self.dir / "model.pt").eval(), tau)


def score(run: Run, tau: float, traces: dict | None = None):
    """The variant's unseen-target trials re-run at ``tau``: a records frame like the coverage stage's.
    With ``traces`` (a dict), ``traces[scene]`` gets the evaluator's trace of that scene's trials (the
    (E,) state vector after every step)."""
    import numpy as np
    import pandas as pd
    import torch

    from pipeline.common.params import get
    from pipeline.common.seeding import derive_seed
    from pipeline.nav.evaluation import check_compatible, episodes_for, run_episodes
    from pipeline.scenes.graph import distances_to

    seed, schedule = int(run.summary["seed"]), run.summary["schedule"]
    model = run.model(tau)
    frames = []
    for name in run.names:
        scene = run.scenes[name]
        targets, starts = episodes_for(run.splits[name])
        uniq, inv = np.unique(targets, return_inverse=True)
        dist = distances_to(scene.graph, uniq)
        gen = torch.Generator().manual_seed(derive_seed(int(get(run.params, "evaluation.seed")), schedule, seed, name))
        batch = run_episodes(model, check_compatible(model, name, scene.feature_dim), scene.features(0), scene.graph,
                             targets, starts, max_steps=int(get(run.params, "evaluation.max_steps")), generator=gen,
                             trace=None if traces is None else traces.setdefault(name, []))
        frames.append(pd.DataFrame({"schedule": schedule, "seed": seed, "rung": run.summary["rung"], "scene": name,
                                    "target": batch.target, "start": batch.start, "steps": batch.steps,
                                    "success": batch.success, "shortest": dist[inv, starts], "nearest": np.nan,
                                    "train_targets": np.nan}))
    return pd.concat(frames, ignore_index=True)


def training_probe(run: Run, experts_dir: Path):
    """The training monitor's training-target probe (``train.monitor`` of the variant's params):
    called on a network, mean episode length over the mean shortest path per scene (``ratio``)."""
    from pipeline.common.params import get
    from pipeline.nav.inputs import load_scene_set
    from pipeline.nav.quality import training_target_probe

    mc = get(run.params, "train.monitor")
    scenes = load_scene_set(run.names, run.scene_dir, run.dir / "splits", experts_dir)
    return training_target_probe(scenes, starts_per_target=int(mc["starts_per_target"]), max_steps=int(mc["max_steps"]),
                                 seed=int(mc["seed"]), max_targets=int(mc["max_train_targets"]))


def training_ratios(run: Run, tau: float, probe) -> dict[str, float]:
    """``probe`` (:func:`training_probe`) on the network at ``tau``: length / shortest per scene."""
    return {name: m["ratio"] for name, m in probe(run.model(tau)).items()}


def main(argv: list[str] | None = None) -> int:
    import pandas as pd
    import torch

    from pipeline.common.params import get
    from pipeline.nav.ladder import ladder_table

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path, help="a bc_sweep variant directory (model.pt, splits/, summary.json, params.yaml)")
    ap.add_argument("--tau", type=float, nargs="+", default=[1.0, 1.5, 2.0, 3.0])
    ap.add_argument("--scenes", type=Path, default=ROOT / "data" / "scenes", help="the scene dumps it was trained on")
    ap.add_argument("--experts", type=Path, default=ROOT / "data" / "experts", help="the expert tables (--training-targets)")
    ap.add_argument("--targets", action="store_true", help="also print the unseen targets some tau misses often")
    ap.add_argument("--training-targets", action="store_true",
                    help="also print the training monitor's length / shortest on the training targets, per scene")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args(argv)
    for f in ("model.pt", "summary.json", "params.yaml", "splits"):
        if not (args.run / f).exists():
            ap.error(f"{args.run / f}: not found (expected a bc_sweep variant directory)")
    bad = [t for t in args.tau if not t > 0]
    if bad:
        ap.error(f"--tau {bad[0]}: a temperature must be positive")
    torch.set_num_threads(args.threads)
    run = Run(args.run, args.scenes)
    probe = training_probe(run, args.experts) if args.training_targets else None
    short_cap, cap = int(get(run.params, "coverage.short_cap")), int(get(run.params, "evaluation.max_steps"))
    rows, per_target = [], {}
    for tau in args.tau:
        t0 = time.perf_counter()
        records = score(run, tau)
        t = ladder_table(records, cap=cap, short_cap=short_cap).iloc[0]
        rows.append({"tau": tau, "success": f"{100 * t['success']:.1f} %",
                     f"within {short_cap}": f"{100 * t[f'within {short_cap}']:.1f} %",
                     "mean steps": f"{records['steps'].mean():,.0f}", "SPL": f"{t['SPL']:.3f}",
                     "pairs <= 2x": f"{100 * t['pairs <= 2x']:.1f} %", "seconds": f"{time.perf_counter() - t0:.0f}"})
        per_target[tau] = records.groupby(["scene", "target"])["success"].mean()
        if probe is not None:
            ratios = training_ratios(run, tau, probe)
            rows[-1]["training targets: length / shortest, mean (worst scene)"] = (
                f"{sum(ratios.values()) / len(ratios):.2f} ({max(ratios.values()):.2f}, {max(ratios, key=ratios.get)})")
        print(rows[-1], file=sys.stderr, flush=True)
    print(pd.DataFrame(rows).to_markdown(index=False))
    if args.targets:
        table = pd.DataFrame({f"tau {tau:g}": s for tau, s in per_target.items()})
        hard = table[(table < 0.9).any(axis=1)]
        print()
        print((100 * hard).round(0).astype(int).astype(str).add(" %").reset_index().to_markdown(index=False)
              if len(hard) else "Every unseen target is reached in 90 % of its trials or more at every tau.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
