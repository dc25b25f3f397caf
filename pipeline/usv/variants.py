"""Ablation variants: one change against the USV defaults (``usv.ablations.variants.<name>``),
merged into the ``usv`` section key by key and checked before anything is trained."""

from __future__ import annotations

import copy
from typing import Any, Mapping

from pipeline import usv as usvlib
from pipeline.common.params import get
from pipeline.usv.algorithms.registry import METHODS
from pipeline.usv.env import SetupError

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
    usvlib.bc_config(cfg)
    usvlib.demo_gap_config(cfg)
    return method, cfg
