"""Stage ``usv_demos``: 35 scripted-expert trajectories, recorded once per observation kind.

Writes ``<out_dir>/demos_radar.npz`` and ``<out_dir>/demos_positional.npz`` (same trajectories).
Reads ``usv.seed``, ``usv.env``, ``usv.expert`` and ``usv.demo_gap`` (the recording conditions).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from pipeline.common import layout
from pipeline.common.cli import cli
from pipeline.common.io import atomic_path
from pipeline.common.params import get, load_params
from pipeline.usv.expert import Demonstrations
from pipeline.usv.train import record_demonstrations


def run(usv: dict[str, Any], out_dir: str | Path = layout.USV_DEMOS) -> dict[str, Demonstrations]:
    """Record and write the demonstrations; returns them by observation kind."""
    demos = record_demonstrations(usv)
    with atomic_path(Path(out_dir), directory=True) as tmp:
        for kind, demo in demos.items():
            demo.save(layout.demo_path(tmp, kind))
    return demos


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--out", default=str(layout.USV_DEMOS))
    args = parser.parse_args(argv)
    usv = get(load_params(args.params), "usv", source=args.params)
    for key in ("seed", "env", "expert"):
        get(usv, key, source=f"{args.params}: usv")
    demos = run(usv, args.out)
    for kind, d in demos.items():
        print(f"{kind}: {d.n_episodes} episodes, {len(d.actions)} steps -> {layout.demo_path(args.out, kind)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
