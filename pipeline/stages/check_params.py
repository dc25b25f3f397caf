"""Stage `check_params`: refuse a bad params.yaml before any other stage runs.

    python -m pipeline.stages.check_params
        reads  params.yaml (all of it)
        writes data/params_checked   a constant stamp every other stage depends on

DVC deletes a stage's outputs before it runs the stage's command, so a setting that a stage
refuses only once it runs would already have cost that stage's last good outputs. Every stage
depends on this one, whose command runs the stages' own validators on the whole file
(:func:`pipeline.config.check_params`): a bad value stops ``dvc repro`` here, in one line, with
every other output untouched. The stamp's bytes never change, so a passing check reruns nothing
downstream.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pipeline.common.cli import cli
from pipeline.common.io import write_text
from pipeline.common.layout import PARAMS_CHECKED
from pipeline.common.params import load_params
from pipeline.config import check_params

STAMP = "params.yaml passed pipeline.config.check_params\n"


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--out", type=Path, default=PARAMS_CHECKED)
    args = parser.parse_args(argv)
    check_params(load_params(args.params))
    write_text(args.out, STAMP)
    print(f"{args.params}: every setting is valid")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
