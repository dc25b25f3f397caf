"""What GAIL needs on the USV: learning curves of GAIL variants (and TRPO), measured run by run.

  python benchmarks/usv_gail_sweep.py --setups categorical_radar --variants plain bc_init \
      --seeds 0 1 2 --steps 49152 --points 12 --out /tmp/usv_sweep
  python benchmarks/usv_gail_sweep.py --table /tmp/usv_sweep     # the markdown table of what ran

Each run trains one policy with the ``usv`` section of ``params.yaml`` (demonstrations recorded
from it into ``<out>/demos`` once), the variant's changes merged in and the learning curve on
(``usv.train.curve_points``): first-pass success on the study's 15 validation starts and on the
200 extended starts, deterministic actions, at evenly spaced budgets. One JSON per run in
``--out``; ``--workers 2`` runs two at a time (one torch thread each; on 2 cores that is about
1.2x the throughput, so the wall times of parallel runs are not those of a run alone). The
results and what they decided are in ``benchmarks/usv_gail_sweep.md``. Not a test.
"""

from __future__ import annotations

import argparse
import copy
import json
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

VARIANTS = {  # name: (method, changes merged into the usv section)
    "plain": ("gail", {"gail": {"bc_init": 0, "grad_penalty": 0.0}}),  # the study's GAIL (DAC absorbing state)
    "bc_init": ("gail", {"gail": {"bc_init": 500, "grad_penalty": 0.0}}),
    "grad_penalty": ("gail", {"gail": {"bc_init": 0, "grad_penalty": 10.0}}),
    "bc_init_grad_penalty": ("gail", {"gail": {"bc_init": 500, "grad_penalty": 10.0}}),
    "bc_init_2000": ("gail", {"gail": {"bc_init": 2000, "grad_penalty": 0.0}}),  # BC's own budget first
    "bc_init_d_epochs_5": ("gail", {"gail": {"bc_init": 500, "grad_penalty": 0.0, "d_epochs": 5}}),
    "bc_init_logit_reward": ("gail", {"gail": {"bc_init": 500, "grad_penalty": 0.0, "reward_form": "logit"}}),
    "trpo": ("trpo", {}),
}


def one_run(setup: str, variant: str, seed: int, steps: int, points: int, out: Path, params: str) -> dict:
    """Train one policy in this process and write its JSON (called by the worker subprocess)."""
    from pipeline.common.cli import set_threads
    from pipeline.common.params import load_params
    from pipeline.usv.train import train_policy
    from pipeline.usv.variants import merged

    set_threads(1)
    method, change = VARIANTS[variant]
    usv = merged(load_params(params)["usv"], change)
    usv = copy.deepcopy(usv)
    usv["train"]["total_steps"][method] = steps
    usv["train"]["curve_points"] = points
    t0 = time.perf_counter()
    res = train_policy(setup, method, seed, usv, out / "demos", progress=False)
    rec = {"setup": setup, "variant": variant, "method": method, "seed": seed, "steps": steps,
           "seconds": round(time.perf_counter() - t0, 1), "curve": res["curve"]}
    (out / f"{setup}-{variant}-{seed}-{steps}.json").write_text(json.dumps(rec))
    return rec


def table(out: Path) -> str:
    """Markdown: per run, the extended-start success (%) at every curve point, and the last
    validation rate (k/15)."""
    lines = ["| setup | variant | seed | budget | s | extended-start first-pass success (%) at each point | "
             "last, 15 starts |", "|---|---|---|---|---|---|---|"]
    for f in sorted(out.glob("*.json")):
        r = json.loads(f.read_text())
        pts = " ".join(f"{p['extended'] * 100:.0f}" for p in r["curve"])
        last = r["curve"][-1]["validation"]
        lines.append(f"| {r['setup']} | {r['variant']} | {r['seed']} | {r['steps']:,} | {r['seconds']:.0f} | {pts} | "
                     f"{round(last * 15)}/15 |")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--setups", nargs="+", default=["categorical_radar"])
    parser.add_argument("--variants", nargs="+", default=["plain", "bc_init"], choices=list(VARIANTS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--steps", type=int, default=49152, help="environment steps per run")
    parser.add_argument("--points", type=int, default=12, help="learning-curve points per run")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--out", type=Path, default=Path("/tmp/usv_gail_sweep"))
    parser.add_argument("--table", type=Path, help="print the table of the runs in this folder and stop")
    parser.add_argument("--one", nargs=3, metavar=("SETUP", "VARIANT", "SEED"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.table:
        print(table(args.table))
        return 0
    if args.one:
        setup, variant, seed = args.one
        rec = one_run(setup, variant, int(seed), args.steps, args.points, args.out, args.params)
        print(f"{setup} {variant} seed {seed}: {rec['seconds']} s, extended "
              + " ".join(f"{p['extended'] * 100:.0f}" for p in rec["curve"]), flush=True)
        return 0
    from pipeline.stages import usv_demos
    from pipeline.common.params import load_params

    args.out.mkdir(parents=True, exist_ok=True)
    if not (args.out / "demos").exists():
        usv_demos.run(load_params(args.params)["usv"], args.out / "demos")
    jobs = [(s, v, seed) for s in args.setups for v in args.variants for seed in args.seeds]

    def launch(job):
        cmd = [sys.executable, __file__, "--one", job[0], job[1], str(job[2]), "--steps", str(args.steps),
               "--points", str(args.points), "--params", args.params, "--out", str(args.out)]
        subprocess.run(cmd, check=True)

    with ThreadPoolExecutor(max_workers=args.workers) as pool:
        list(pool.map(launch, jobs))
    print(table(args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
