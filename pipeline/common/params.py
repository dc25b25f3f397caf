"""Reading ``params.yaml``, the generated, committed view of ``conf/``.

Stage code reads its section of ``params.yaml`` through :func:`load_params` (never
``@hydra.main``, which silently ignores ``dvc exp run -S``). A missing key is reported with
the file and the dotted key that was expected.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any, Mapping

import yaml

from pipeline.common.errors import ConfigError  # re-exported: callers import it from here

PARAMS_FILE = Path("params.yaml")


def load_params(path: str | os.PathLike = PARAMS_FILE) -> dict[str, Any]:
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"{path}: not found; generate it with `python -m pipeline.config`")
    with open(path) as fh:
        data = yaml.safe_load(fh)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    return data


def get(params: dict[str, Any], dotted: str, *, source: str = "params.yaml") -> Any:
    """Return ``params[a][b]...`` for ``dotted = "a.b..."``, or raise naming the missing key."""
    node: Any = params
    walked = []
    for part in dotted.split("."):
        walked.append(part)
        if not isinstance(node, dict) or part not in node:
            raise ConfigError(f"{source}: missing key '{'.'.join(walked)}' (needed: '{dotted}')")
        node = node[part]
    return node


def reject_unknown_keys(given, valid, *, where: str) -> None:
    """Fail on the first key of ``given`` that is not in ``valid``; the error lists the valid keys."""
    unknown = sorted(set(given) - set(valid))
    if unknown:
        raise ConfigError(f"{where}: unknown key '{unknown[0]}'; valid: {', '.join(sorted(valid))}")


def build_dataclass(cls: type, data: Mapping[str, Any] | None, where: str, **overrides: Any) -> Any:
    """``cls`` from the mapping ``data`` (a config section at ``where``): unknown keys refused by
    name, values cast to the type of each field's default, nested dataclasses built the same way,
    missing keys left at their defaults; ``overrides`` are set as given."""
    data = dict(data or {})
    fields = {f.name: f for f in dataclasses.fields(cls)}
    reject_unknown_keys(data, fields, where=where)
    kw = {}
    for name, value in data.items():
        default = fields[name].default
        if dataclasses.is_dataclass(default):
            kw[name] = build_dataclass(type(default), value, f"{where}.{name}")
        elif isinstance(default, tuple):
            kw[name] = tuple(value)
        elif isinstance(default, bool):
            kw[name] = bool(value)
        elif isinstance(default, int) and not isinstance(default, bool):
            kw[name] = int(value)
        elif isinstance(default, float):
            kw[name] = float(value)
        else:
            kw[name] = value
    return cls(**kw, **overrides)


def choose(value: str, valid: dict[str, Any] | list[str] | tuple[str, ...], *, key: str) -> str:
    """Check that ``value`` is one of ``valid``; the error lists the valid names."""
    names = sorted(valid)
    if value not in valid:
        raise ConfigError(f"unknown {key} '{value}'; valid: {', '.join(names)}")
    return value
