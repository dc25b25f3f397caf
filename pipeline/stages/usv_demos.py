"""Stage ``usv_demos``: 35 scripted-expert trajectories, recorded once per observation kind.

Writes ``<out_dir>/demos_radar.npz`` and ``<out_dir>/demos_positional.npz`` (same trajectories).
Reads ``usv.seed``, ``usv.env``, ``usv.expert`` and ``usv.demo_gap`` (the recording conditions).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from pipeline import usv as usvlib
from pipeline.io import atomic_path
from pipeline.params import get, load_params
from pipeline.usv.expert import Demonstrations, collect_demonstrations

OUT_DIR = Path("data/usv/demos")


def demo_path(out_dir: str | Path, obs_kind: str) -> Path:
    return Path(out_dir) / f"demos_{obs_kind}.npz"


def run(usv: dict[str, Any], out_dir: str | Path = OUT_DIR) -> dict[str, Demonstrations]:
    """Collect and write the demonstrations; returns them by observation kind."""
    cfgs = {kind: usvlib.env_config(usv, kind) for kind in ("radar", "positional")}
    demos = collect_demonstrations(cfgs, usvlib.expert_config(usv), np.random.default_rng(int(usv["seed"])),
                                   gap=usvlib.demo_gap_config(usv))
    with atomic_path(out_dir, directory=True) as tmp:
        for kind, demo in demos.items():
            demo.save(demo_path(tmp, kind))
    return demos


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--out", default=str(OUT_DIR))
    args = parser.parse_args(argv)
    usv = get(load_params(args.params), "usv", source=args.params)
    for key in ("seed", "env", "expert"):
        get(usv, key, source=f"{args.params}: usv")
    demos = run(usv, args.out)
    for kind, d in demos.items():
        print(f"{kind}: {d.n_episodes} episodes, {len(d.actions)} steps -> {demo_path(args.out, kind)}")


if __name__ == "__main__":
    main()
