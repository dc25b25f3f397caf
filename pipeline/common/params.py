"""Reading ``params.yaml``, the generated, committed view of ``conf/``.

Stage code reads its section of ``params.yaml`` through :func:`load_params` (never
``@hydra.main``, which silently ignores ``dvc exp run -S``). A missing key is reported with
the file and the dotted key that was expected.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any, Literal, Mapping, get_args, get_origin, get_type_hints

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


# The range of a number, as a dataclass declares it beside its fields
# (``RANGES: ClassVar[dict[str, str]] = {"lr": ">0", ...}``) or the config check lists it for the
# plain sections of params.yaml. A list or tuple value has every element checked.
RULES = {
    ">0": (lambda v: v > 0, "> 0"),
    ">=0": (lambda v: v >= 0, ">= 0"),
    ">=1": (lambda v: v >= 1, ">= 1"),
    "[0,1]": (lambda v: 0 <= v <= 1, "in [0, 1]"),
    "[0,1)": (lambda v: 0 <= v < 1, "in [0, 1)"),
    "(0,1]": (lambda v: 0 < v <= 1, "in (0, 1]"),
    "(0,1)": (lambda v: 0 < v < 1, "in (0, 1)"),
}


def check_range(value: Any, rule: str, key: str) -> None:
    """Refuse ``value`` (a number, a list of numbers, or None where a default may stand for it)
    outside ``rule`` (a key of :data:`RULES`), naming ``key`` and the valid range."""
    import math

    test, text = RULES[rule]
    for v in value if isinstance(value, (list, tuple)) else [value]:
        if v is None:
            continue
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and test(v)
        if not ok:
            raise ConfigError(f"{key}: {v!r}; must be a finite number {text}")


def _cast(value: Any, default: Any, key: str) -> Any:
    """``value`` as the type of ``default`` (int, float, bool, tuple), refusing what does not fit."""
    import math

    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{key}: {value!r}; expected a list")
        return tuple(value)
    if isinstance(default, bool):
        return bool(value)
    if isinstance(default, (int, float)):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ConfigError(f"{key}: {value!r}; expected a number") from None
        if not math.isfinite(value):
            raise ConfigError(f"{key}: {value!r}; expected a finite number")
        if isinstance(default, int):
            if value != int(value):
                raise ConfigError(f"{key}: {value!r}; expected a whole number")
            return int(value)
        return float(value)
    return value


def check_choice(value: Any, valid: tuple[str, ...] | list[str], key: str) -> None:
    """Refuse ``value`` (a name, or a list of names checked one by one) that is not one of
    ``valid``, in one line naming ``key``, the value and the valid names."""
    for v in value if isinstance(value, (list, tuple)) else [value]:
        if v not in valid:
            shown = f" in {list(value)!r}" if isinstance(value, (list, tuple)) else ""
            raise ConfigError(f"{key}: {v!r}{shown}; valid: {', '.join(map(str, valid))}")


def seed_list(value: Any, key: str) -> list[int]:
    """A non-empty list of distinct seeds (every rate is reported per seed and pooled over them)."""
    seeds = list(value) if isinstance(value, (list, tuple)) else [value]
    if not seeds:
        raise ConfigError(f"{key}: []; must hold at least one seed")
    if len(set(seeds)) != len(seeds):
        raise ConfigError(f"{key}: {seeds!r}; a seed is listed twice")
    return seeds


def literal_choices(hint: Any) -> tuple[Any, ...] | None:
    """The values a ``Literal[...]`` annotation allows, also inside ``tuple[Literal[...], ...]``
    (a list of choices) or ``Literal[...] | None``; None for any other annotation."""
    if get_origin(hint) is Literal:
        return get_args(hint)
    inner = [a for a in get_args(hint) if a is not Ellipsis and a is not type(None)]
    return literal_choices(inner[0]) if len(inner) == 1 else None


def field_choices(cls: type) -> dict[str, tuple[Any, ...]]:
    """``{field: valid values}`` for every field of the dataclass ``cls`` annotated with a
    ``Literal`` (the single declaration of an option's valid values)."""
    hints = get_type_hints(cls)
    return {f.name: c for f in dataclasses.fields(cls) if (c := literal_choices(hints[f.name])) is not None}


def build_dataclass(cls: type, data: Mapping[str, Any] | None, where: str, **overrides: Any) -> Any:
    """``cls`` from the mapping ``data`` (a config section at ``where``): unknown keys refused by
    name, values cast to the type of each field's default (null kept where the field's type admits
    None) and checked against the class's
    ``RANGES`` and its fields' ``Literal`` choices, nested dataclasses built the same way, missing
    keys left at their defaults; ``overrides`` are set as given."""
    data = dict(data or {})
    fields = {f.name: f for f in dataclasses.fields(cls)}
    reject_unknown_keys(data, fields, where=where)
    ranges = getattr(cls, "RANGES", {})
    choices = field_choices(cls)
    hints = get_type_hints(cls)
    kw = {}
    for name, value in data.items():
        default = fields[name].default
        if value is None and type(None) in get_args(hints[name]):  # `int | None`: null is a documented value
            kw[name] = None
            continue
        if dataclasses.is_dataclass(default):
            kw[name] = build_dataclass(type(default), value, f"{where}.{name}")
            continue
        kw[name] = _cast(value, default, f"{where}.{name}")
        if name in ranges:
            check_range(kw[name], ranges[name], f"{where}.{name}")
        if name in choices:
            check_choice(kw[name], choices[name], f"{where}.{name}")
    try:
        return cls(**kw, **overrides)
    except ConfigError as e:  # a cross-field check of the class: name the section
        message = str(e)
        raise type(e)(message if message.startswith(where) else f"{where}: {message}") from None

