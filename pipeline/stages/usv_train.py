"""Stage ``usv_train``: train one (setup, method, seed) policy, GAIL or pure-RL TRPO.

Writes ``<out_dir>/policy.pt`` (actor weights and what is needed to rebuild it) and
``<out_dir>/train_log.json`` (one record per iteration) and ``<out_dir>/curve.json`` (first-pass
success on the validation and extended starts against environment steps, BC: updates). Reads
``usv.env``, ``usv.reward``, ``usv.trpo``, ``usv.gail``, ``usv.bc``, ``usv.train`` and the start
sets of ``usv.evaluate``; GAIL and BC also read the demonstrations.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from pipeline import usv as usvlib
from pipeline.common import layout
from pipeline.common.cli import cli
from pipeline.common.io import atomic_path, write_json
from pipeline.usv.algorithms.registry import METHODS
from pipeline.usv.policy import save_policy
from pipeline.usv.train import train_policy


def run(setup: str, method: str, seed: int, usv: dict[str, Any], demos_dir: str | Path = layout.USV_DEMOS,
        out_dir: str | Path | None = None, progress: bool | None = None) -> dict[str, Any]:
    """Train one policy (checked before anything trains) and, given ``out_dir``, write it there."""
    res = train_policy(setup, method, seed, usv, demos_dir, progress)
    if out_dir is not None:
        with atomic_path(out_dir, directory=True) as tmp:
            save_policy(tmp / "policy.pt", res["actor"], res["meta"])
            write_json(tmp / "train_log.json", res["log"])
            write_json(tmp / "curve.json", res["curve"])
    return res


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--setup", required=True)
    parser.add_argument("--method", required=True, choices=list(METHODS))
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--demos", default=str(layout.USV_DEMOS))
    parser.add_argument("--out-root", default=str(layout.USV_MODELS))
    args = parser.parse_args(argv)
    usv = usvlib.load_usv(args.params)
    out = layout.usv_model_dir(args.out_root, args.setup, args.method, args.seed)
    res = run(args.setup, args.method, args.seed, usv, args.demos, out)
    last = res["log"][-1]
    how = (f"training goal rate {last['goal_rate']:.2f}" if "goal_rate" in last
           else f"loss {last['loss']:.3f}, demonstrations matched {last['match']:.1%}")
    print(f"{out}: {last['steps']} steps, {how}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
