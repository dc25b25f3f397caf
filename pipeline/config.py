"""Generate ``params.yaml`` from ``conf/`` (Hydra), or check that the committed one is current.

    python -m pipeline.config                   # write params.yaml from conf/ defaults
    python -m pipeline.config profile=smoke     # ... with Hydra overrides
    python -m pipeline.config --check           # exit 1 if params.yaml differs from conf/

``dvc exp run -S key=value`` does the same composition through DVC's Hydra integration
(``.dvc/config``: ``hydra.enabled``), so both paths give the same params.yaml content.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, Sequence

import yaml

ROOT = Path(__file__).resolve().parent.parent
CONF_DIR = ROOT / "conf"
HEADER = (
    "# GENERATED from conf/ by `python -m pipeline.config` (or `dvc exp run -S ...`).\n"
    "# Do not edit by hand: change conf/ and regenerate; a test fails when this file is stale.\n"
)


def compose(overrides: Sequence[str] = (), conf_dir: Path = CONF_DIR) -> dict[str, Any]:
    """Compose ``conf/config.yaml`` with Hydra overrides into a plain, resolved dict."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(Path(conf_dir).resolve()), version_base="1.3"):
        cfg = hydra_compose(config_name="config", overrides=list(overrides))
    return OmegaConf.to_container(cfg, resolve=True)  # type: ignore[return-value]


def dump(params: dict[str, Any]) -> str:
    return HEADER + yaml.safe_dump(params, sort_keys=False, default_flow_style=False, width=100)


def write_params(path: Path, overrides: Sequence[str] = ()) -> dict[str, Any]:
    from pipeline.io import write_text

    params = compose(overrides)
    write_text(path, dump(params))
    return params


def is_stale(path: Path, overrides: Sequence[str] = ()) -> bool:
    if not path.exists():
        return True
    with open(path) as fh:
        current = yaml.safe_load(fh)
    return current != compose(overrides)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. profile=smoke scenes=thor")
    parser.add_argument("--out", type=Path, default=ROOT / "params.yaml")
    parser.add_argument("--check", action="store_true", help="only check that --out is up to date")
    args = parser.parse_args(argv)
    if args.check:
        if is_stale(args.out, args.overrides):
            print(f"{args.out} is stale: regenerate it with `python -m pipeline.config`", file=sys.stderr)
            return 1
        print(f"{args.out} is up to date with conf/")
        return 0
    write_params(args.out, args.overrides)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
