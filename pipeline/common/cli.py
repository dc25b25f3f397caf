"""What every stage shell shares: torch threads, logging of errors as one clear line."""

from __future__ import annotations

import functools
import os
import sys
from typing import Callable

from pipeline.common.errors import PipelineError


def set_threads(n: int | None = None) -> None:
    """Pin torch (and BLAS) to ``n`` threads; oversubscribing 2 cores was measured 15x slower."""
    import torch

    n = n or int(os.environ.get("PIPELINE_THREADS", min(2, os.cpu_count() or 1)))
    torch.set_num_threads(n)


def cli(fn: Callable[..., int | None]) -> Callable[..., int]:
    """Turn a stage's ``main`` into a CLI entry: a :class:`PipelineError` (a bad setting or input) becomes one line
    on stderr and exit status 2, instead of a traceback; other exceptions propagate."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs) -> int:
        try:
            return int(fn(*args, **kwargs) or 0)
        except PipelineError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2

    return wrapper


def scene_stage_args(doc: str | None, argv: list[str] | None, **extra: dict):
    """The arguments every per-scene stage takes (``--scene``, ``--params``), plus ``extra``
    (name -> add_argument keywords); returns ``(args, params)``."""
    import argparse

    from pipeline.common.params import load_params

    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", required=True)
    parser.add_argument("--params", default="params.yaml")
    for name, kwargs in extra.items():
        parser.add_argument(f"--{name.replace('_', '-')}", **kwargs)
    args = parser.parse_args(argv)
    return args, load_params(args.params)
