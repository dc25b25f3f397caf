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
import copy
import tempfile
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from pipeline import usv as usvlib
from pipeline.io import write_json
from pipeline.params import get
from pipeline.stages import usv_demos, usv_train
from pipeline.usv.env import METHODS, SetupError, parse_setup
from pipeline.usv.evaluate import OUTCOME_KEYS, evaluate_policy, extended_scenario

OUT_DIR = Path("data/usv/ablations")
DEMO_KEYS = ("seed", "env", "expert", "demo_gap")  # the sections the recordings depend on


def merged(base: Mapping[str, Any], change: Mapping[str, Any], where: str = "usv") -> dict[str, Any]:
    """``base`` with ``change`` merged in, nested mappings key by key; a key that ``base`` lacks
    is refused by name (a misspelt ablation would otherwise train the defaults)."""
    out = copy.deepcopy(dict(base))
    for k, v in change.items():
        if k not in out:
            raise SetupError(f"{where}.{k}: unknown key in an ablation's `set`; valid: {', '.join(sorted(out))}")
        if isinstance(v, Mapping) and isinstance(out[k], Mapping):
            out[k] = merged(out[k], v, f"{where}.{k}")
        else:
            out[k] = copy.deepcopy(v)
    return out


def variant_config(usv: Mapping[str, Any], name: str) -> tuple[str, dict[str, Any]]:
    """``(method, usv section with the variant's changes)``, checked before anything is trained."""
    variants = get(usv, "ablations.variants", source="usv")
    if name not in variants:
        raise SetupError(f"usv.ablations.variants: no variant '{name}'; valid: {', '.join(sorted(variants))}")
    spec = variants[name]
    method = spec.get("method")
    if method not in METHODS:
        raise SetupError(f"usv.ablations.variants.{name}.method: {method!r}; valid: {', '.join(METHODS)}")
    unknown = sorted(set(spec) - {"method", "set", "note"})
    if unknown:
        raise SetupError(f"usv.ablations.variants.{name}: unknown key(s) {', '.join(unknown)}; valid: method, set, note")
    cfg = merged({k: v for k, v in usv.items() if k != "ablations"}, spec.get("set") or {})
    # every section the variant may have changed still builds its dataclass
    usvlib.reward_config(cfg), usvlib.trpo_config(cfg), usvlib.gail_config(cfg), usvlib.expert_config(cfg)
    usvlib.demo_gap_config(cfg)
    return method, cfg


def run(usv: dict[str, Any], name: str, demos_dir: str | Path = usv_demos.OUT_DIR,
        out: str | Path | None = None) -> dict[str, Any]:
    method, cfg = variant_config(usv, name)
    setups = list(get(usv, "ablations.setups", source="usv"))
    seeds = [int(s) for s in get(usv, "ablations.seeds", source="usv")]
    for s in setups:
        parse_setup(s)
    ext = get(cfg, "evaluate.extended", source="usv")
    n = int(get(cfg, "evaluate.n_episodes", source="usv"))
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        own_demos = method == "gail" and any(cfg.get(k) != usv.get(k) for k in DEMO_KEYS)
        if own_demos:  # recorded under the variant's conditions
            usv_demos.run(cfg, Path(tmp) / "demos")
            demos_dir = Path(tmp) / "demos"
        runs = []
        for setup in setups:
            _, obs_kind = parse_setup(setup)
            env = usvlib.env_config(cfg, obs_kind)
            for seed in seeds:
                res = usv_train.run(setup, method, seed, cfg, demos_dir, None, progress=False)
                rec = {"setup": setup, "method": method, "seed": seed}
                protocol = evaluate_policy(res["actor"], env, n)
                rec.update({k: protocol[k] for k in OUTCOME_KEYS})
                scen = extended_scenario(env, int(ext["n_episodes"]), np.random.default_rng(int(ext["seed"])),
                                         heading_noise_deg=float(ext["heading_noise_deg"]),
                                         goal_offset=float(ext["goal_offset"]))
                extended = evaluate_policy(res["actor"], env, scenario=scen)
                rec["extended"] = {k: extended[k] for k in OUTCOME_KEYS}
                rec["train_goal_rate"] = float(res["log"][-1]["goal_rate"])
                runs.append(rec)
                print(f"{name}: {setup} {method} seed {seed}: first pass {np.mean(rec['success_first_pass']):.0%}, "
                      f"lenient {np.mean(rec['success']):.0%}", flush=True)
    spec = get(usv, f"ablations.variants.{name}", source="usv")
    result = {"variant": name, "method": method, "set": spec.get("set") or {}, "note": spec.get("note", ""),
              "own_demonstrations": own_demos, "setups": setups, "seeds": seeds, "n_episodes": n,
              "extended_episodes": int(ext["n_episodes"]), "runs": runs,
              "wall_seconds": round(time.perf_counter() - t0, 1)}
    if out is not None:
        write_json(out, result)
    return result


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variant", required=True)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--demos", default=str(usv_demos.OUT_DIR))
    parser.add_argument("--out-dir", default=str(OUT_DIR))
    args = parser.parse_args(argv)
    usv = usv_train.load_usv(args.params)
    variant_config(usv, args.variant)  # refuse a bad variant before anything is written
    run(usv, args.variant, args.demos, Path(args.out_dir) / f"{args.variant}.json")


if __name__ == "__main__":
    main()
