"""Stage ``usv_ablation@<variant>``: one change against the USV defaults, trained and validated.

    python -m pipeline.stages.usv_ablation --variant gail_outcome_absorbing

A variant (``usv.ablations.variants.<name>``) names the method it trains and the settings it
changes (``set``: a nested mapping merged into the ``usv`` section, e.g. ``{gail: {absorbing:
outcome}}``). The stage trains that method on every setup of ``usv.ablations.setups`` for every
seed of ``usv.ablations.seeds``, with demonstrations recorded under the variant's settings when it
changes them (else the ``usv_demos`` ones), and validates each policy on the study's 15 starts and
the extended set, under both success rules. The defaults' own numbers come from ``usv_evaluate``;
``usv_report`` sets the two side by side.

Writes ``data/usv/ablations/<variant>.json``. Reads ``usv`` (all of it: a variant may change any
part).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from pipeline import usv as usvlib
from pipeline.common import layout
from pipeline.common.cli import cli
from pipeline.common.io import write_json
from pipeline.common.params import get
from pipeline.usv.algorithms.registry import METHODS
from pipeline.usv.env import parse_setup
from pipeline.usv.evaluate import OUTCOME_KEYS, StartSet, evaluate_policy, outcomes
from pipeline.usv.train import record_demonstrations, train_policy
from pipeline.usv.variants import DEMO_KEYS, variant_config


def run(usv: dict[str, Any], name: str, demos_dir: str | Path = layout.USV_DEMOS,
        out: str | Path | None = None) -> dict[str, Any]:
    method, cfg = variant_config(usv, name)
    # an ablation compares final rates with the defaults'; learning curves are usv_train's
    cfg = {**cfg, "train": {**cfg["train"], "curve_points": 0}}
    setups = list(get(usv, "ablations.setups", source="usv"))
    seeds = [int(s) for s in get(usv, "ablations.seeds", source="usv")]
    for s in setups:
        parse_setup(s)
    ext = get(cfg, "evaluate.extended", source="usv")
    extended = StartSet(int(ext["n_episodes"]), int(ext["seed"]), float(ext["heading_noise_deg"]),
                        float(ext["goal_offset"]))
    n = int(get(cfg, "evaluate.n_episodes", source="usv"))
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        own_demos = METHODS[method].demonstrations and any(cfg.get(k) != usv.get(k) for k in DEMO_KEYS)
        if own_demos:  # recorded under the variant's conditions
            demos_dir = Path(tmp) / "demos"
            demos_dir.mkdir()
            for kind, demo in record_demonstrations(cfg).items():
                demo.save(layout.demo_path(demos_dir, kind))
        runs = []
        for setup in setups:
            _, obs_kind = parse_setup(setup)
            env = usvlib.env_config(cfg, obs_kind)
            scenarios = {"extended": extended.scenario(env)}  # the same for every seed
            for seed in seeds:
                res = train_policy(setup, method, seed, cfg, demos_dir, progress=False)
                rec = {"setup": setup, "method": method, "seed": seed}
                protocol = evaluate_policy(res["actor"], env, n)
                rec.update({k: protocol[k] for k in OUTCOME_KEYS})
                rec.update(outcomes(res["actor"], env, scenarios))
                rec["train_goal_rate"] = float(res["log"][-1].get("goal_rate", float("nan")))
                runs.append(rec)
                print(f"{name}: {setup} {method} seed {seed}: first pass {np.mean(rec['success_first_pass']):.0%}, "
                      f"lenient {np.mean(rec['success']):.0%}", flush=True)
    spec = get(usv, f"ablations.variants.{name}", source="usv")
    result = {"variant": name, "method": method, "set": spec.get("set") or {}, "note": spec.get("note", ""),
              "own_demonstrations": own_demos, "setups": setups, "seeds": seeds, "n_episodes": n,
              "extended_episodes": extended.n_episodes, "runs": runs,
              "wall_seconds": round(time.perf_counter() - t0, 1)}
    if out is not None:
        write_json(out, result)
    return result


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variant", required=True)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--demos", default=str(layout.USV_DEMOS))
    parser.add_argument("--out-dir", default=str(layout.USV_ABLATIONS))
    args = parser.parse_args(argv)
    usv = usvlib.load_usv(args.params)
    variant_config(usv, args.variant)  # refuse a bad variant before anything is written
    run(usv, args.variant, args.demos, Path(args.out_dir) / f"{args.variant}.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
