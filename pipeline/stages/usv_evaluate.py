"""Stage ``usv_evaluate``: validation episodes for every trained model and the expert.

Per model: the study's 15 fixed starts with deterministic actions (paths kept), the same starts
with sampled actions, an extended set of starts spread the same way, and a shifted set (start
heading noise, sideways goal offsets); and the learning curve usv_train measured. Writes one JSON (default ``data/usv/evaluation.json``)
with paths, end reasons, closest approaches and both success rules (see
:mod:`pipeline.usv.evaluate`). Reads ``usv.setups``, ``usv.methods``, ``usv.seeds``,
``usv.env``, ``usv.expert``, ``usv.evaluate``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from pipeline import usv as usvlib
from pipeline.common import layout
from pipeline.common.cli import cli
from pipeline.common.io import write_json
from pipeline.common.params import get
from pipeline.usv.env import SetupError, parse_setup
from pipeline.usv.evaluate import OUTCOME_KEYS, evaluate_expert, evaluate_policy, outcomes
from pipeline.usv.policy import load_actor
from pipeline.usv.train import check_method

SETS = ("extended", "shifted")


def run(usv: dict[str, Any], models_root: str | Path = layout.USV_MODELS,
        out: str | Path | None = layout.USV_EVALUATION) -> dict[str, Any]:
    setups, methods, seeds = list(usv["setups"]), list(usv["methods"]), [int(s) for s in usv["seeds"]]
    for s in setups:
        parse_setup(s)
    for m in methods:
        check_method(m)
    n = usvlib.episode_count(usv, "evaluate.n_episodes")
    sample_seed = int(get(usv, "evaluate.sample_seed", source="usv"))
    sets = {name: usvlib.start_set(usv, name) for name in SETS}
    runs = []
    for setup in setups:
        _, obs_kind = parse_setup(setup)
        cfg = usvlib.env_config(usv, obs_kind)
        scenarios = {name: s.scenario(cfg) for name, s in sets.items()}  # the same for every policy
        for method in methods:
            for seed in seeds:
                path = layout.usv_model_dir(models_root, setup, method, seed)
                if not (path / "policy.pt").exists():
                    raise FileNotFoundError(f"{path}/policy.pt: missing; run usv_train for {setup} {method} {seed}")
                actor, meta = load_actor(path)
                if meta["obs_dim"] != cfg.obs_dim:
                    raise SetupError(f"{path}: model takes {meta['obs_dim']} features, env gives {cfg.obs_dim}")
                rec = evaluate_policy(actor, cfg, n)
                sampled = evaluate_policy(actor, cfg, n, sample_seed=sample_seed + seed)
                rec["sampled"] = {k: sampled[k] for k in OUTCOME_KEYS}
                rec.update(outcomes(actor, cfg, scenarios))
                curve = path / "curve.json"  # written by usv_train since learning curves exist
                rec["curve"] = json.loads(curve.read_text()) if curve.exists() else []
                runs.append({"setup": setup, "method": method, "seed": seed, **rec})
    expert_rng = np.random.default_rng(int(get(usv, "evaluate.expert_seed", source="usv")))
    expert = evaluate_expert(usvlib.env_config(usv, "positional"), usvlib.expert_config(usv), expert_rng, n)
    result = {"n_episodes": n, "sets": {k: {"n_episodes": v.n_episodes, "seed": v.seed,
                                            "heading_noise_deg": v.heading_noise_deg, "goal_offset": v.goal_offset}
                                        for k, v in sets.items()},
              "sample_seed": sample_seed, "seeds": seeds, "setups": setups, "methods": methods,
              "reward_normalised": bool(usvlib.reward_config(usv).normalised), "runs": runs, "expert": expert}
    if out is not None:
        write_json(out, result)
    return result


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--models", default=str(layout.USV_MODELS))
    parser.add_argument("--out", default=str(layout.USV_EVALUATION))
    args = parser.parse_args(argv)
    usv = usvlib.load_usv(args.params)
    res = run(usv, args.models, args.out)
    for r in res["runs"]:
        print(f"{r['setup']:24s} {r['method']:5s} seed {r['seed']}: {np.mean(r['success']) * 100:5.1f} %")
    print(f"expert: {np.mean(res['expert']['success']) * 100:.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
