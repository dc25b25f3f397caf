"""Stage ``usv_evaluate``: the 15 fixed validation episodes for every trained model and the expert.

Writes one JSON (default ``data/usv/evaluation.json``) with per-episode paths, end reasons,
closest approaches and success flags. Reads ``usv.setups``, ``usv.methods``, ``usv.seeds``,
``usv.env``, ``usv.expert``, ``usv.evaluate``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from pipeline import usv as usvlib
from pipeline.io import write_json
from pipeline.params import get
from pipeline.stages.usv_train import MODEL_ROOT, load_actor, load_usv, model_dir
from pipeline.usv.env import METHODS, SetupError, parse_setup
from pipeline.usv.evaluate import evaluate_expert, evaluate_policy

OUT = Path("data/usv/evaluation.json")


def run(usv: dict[str, Any], models_root: str | Path = MODEL_ROOT, out: str | Path | None = OUT) -> dict[str, Any]:
    setups, methods, seeds = list(usv["setups"]), list(usv["methods"]), [int(s) for s in usv["seeds"]]
    for s in setups:
        parse_setup(s)
    for m in methods:
        if m not in METHODS:
            raise SetupError(f"unknown method '{m}'; valid: {', '.join(METHODS)}")
    n = int(get(usv, "evaluate.n_episodes", source="usv"))
    runs = []
    for setup in setups:
        _, obs_kind = parse_setup(setup)
        cfg = usvlib.env_config(usv, obs_kind)
        for method in methods:
            for seed in seeds:
                path = model_dir(models_root, setup, method, seed)
                if not (path / "policy.pt").exists():
                    raise FileNotFoundError(f"{path}/policy.pt: missing; run usv_train for {setup} {method} {seed}")
                actor, meta = load_actor(path)
                if meta["obs_dim"] != cfg.obs_dim:
                    raise SetupError(f"{path}: model takes {meta['obs_dim']} features, env gives {cfg.obs_dim}")
                rec = evaluate_policy(actor, cfg, n)
                runs.append({"setup": setup, "method": method, "seed": seed, **rec})
    expert_rng = np.random.default_rng(int(get(usv, "evaluate.expert_seed", source="usv")))
    expert = evaluate_expert(usvlib.env_config(usv, "positional"), usvlib.expert_config(usv), expert_rng, n)
    result = {"n_episodes": n, "seeds": seeds, "setups": setups, "methods": methods,
              "reward_normalised": bool(usvlib.reward_config(usv).normalised), "runs": runs, "expert": expert}
    if out is not None:
        write_json(out, result)
    return result


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--models", default=str(MODEL_ROOT))
    parser.add_argument("--out", default=str(OUT))
    args = parser.parse_args(argv)
    usv = load_usv(args.params)
    res = run(usv, args.models, args.out)
    for r in res["runs"]:
        print(f"{r['setup']:24s} {r['method']:5s} seed {r['seed']}: {np.mean(r['success']) * 100:5.1f} %")
    print(f"expert: {np.mean(res['expert']['success']) * 100:.1f} %")


if __name__ == "__main__":
    main()
