"""Stage ``usv_evaluate``: validation episodes for every trained model and the expert.

Per model: the study's 15 fixed starts with deterministic actions (paths kept), the same starts
with sampled actions, an extended set of starts spread the same way, and a shifted set (start
heading noise, sideways goal offsets). Writes one JSON (default ``data/usv/evaluation.json``)
with paths, end reasons, closest approaches and both success rules (see
:mod:`pipeline.usv.evaluate`). Reads ``usv.setups``, ``usv.methods``, ``usv.seeds``,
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
from pipeline.usv.evaluate import OUTCOME_KEYS, evaluate_expert, evaluate_policy, extended_scenario

OUT = Path("data/usv/evaluation.json")


def run(usv: dict[str, Any], models_root: str | Path = MODEL_ROOT, out: str | Path | None = OUT) -> dict[str, Any]:
    setups, methods, seeds = list(usv["setups"]), list(usv["methods"]), [int(s) for s in usv["seeds"]]
    for s in setups:
        parse_setup(s)
    for m in methods:
        if m not in METHODS:
            raise SetupError(f"unknown method '{m}'; valid: {', '.join(METHODS)}")
    n = _count(usv, "evaluate.n_episodes")
    sample_seed = int(get(usv, "evaluate.sample_seed", source="usv"))
    sets = {}
    for name in ("extended", "shifted"):
        spec = get(usv, f"evaluate.{name}", source="usv")
        noise, offset = float(spec["heading_noise_deg"]), float(spec["goal_offset"])
        if not (np.isfinite(noise) and noise >= 0 and np.isfinite(offset) and offset >= 0):
            raise SetupError(f"usv.evaluate.{name}: heading_noise_deg {noise} and goal_offset {offset} must be "
                             "finite and >= 0")
        sets[name] = (_count(usv, f"evaluate.{name}.n_episodes"), int(spec["seed"]), noise, offset)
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
                sampled = evaluate_policy(actor, cfg, n, sample_seed=sample_seed + seed)
                rec["sampled"] = {k: sampled[k] for k in OUTCOME_KEYS}
                for name, (m, set_seed, noise, offset) in sets.items():
                    scen = extended_scenario(cfg, m, np.random.default_rng(set_seed), heading_noise_deg=noise,
                                             goal_offset=offset)
                    other = evaluate_policy(actor, cfg, scenario=scen)
                    rec[name] = {k: other[k] for k in OUTCOME_KEYS}
                runs.append({"setup": setup, "method": method, "seed": seed, **rec})
    expert_rng = np.random.default_rng(int(get(usv, "evaluate.expert_seed", source="usv")))
    expert = evaluate_expert(usvlib.env_config(usv, "positional"), usvlib.expert_config(usv), expert_rng, n)
    result = {"n_episodes": n, "sets": {k: {"n_episodes": v[0], "seed": v[1], "heading_noise_deg": v[2],
                                            "goal_offset": v[3]} for k, v in sets.items()},
              "sample_seed": sample_seed, "seeds": seeds, "setups": setups, "methods": methods,
              "reward_normalised": bool(usvlib.reward_config(usv).normalised), "runs": runs, "expert": expert}
    if out is not None:
        write_json(out, result)
    return result


def _count(usv: dict[str, Any], key: str) -> int:
    value = get(usv, key, source="usv")
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise SetupError(f"usv.{key}: {value!r}; expected a whole number of episodes >= 1")
    return value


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
