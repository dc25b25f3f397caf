"""The USV part of the configuration check: ``validate(usv)`` builds every configuration the USV
stages build (each refuses an unknown key, a number out of range or an option outside its
choices) and checks the lists the stages loop over (setups, methods, seeds), so that a bad value
fails before DVC deletes any USV output."""

from __future__ import annotations

from typing import Any

from pipeline.common.params import ConfigError, check_choice, seed_list


def validate(usv: dict[str, Any]) -> None:
    from pipeline import usv as usvlib
    from pipeline.usv.algorithms.registry import METHODS
    from pipeline.usv.env import SETUPS
    from pipeline.usv.variants import variant_config

    for kind in ("radar", "positional"):
        usvlib.env_config(usv, kind)
    usvlib.reward_config(usv), usvlib.expert_config(usv), usvlib.trpo_config(usv), usvlib.gail_config(usv)
    usvlib.bc_config(usv)
    usvlib.demo_gap_config(usv)
    seed_list(usv.get("seeds"), "usv.seeds")
    for key in ("setups", "methods"):
        if not usv.get(key):
            raise ConfigError(f"usv.{key}: {usv.get(key)!r}; must name at least one")
    check_choice(list(usv["setups"]), tuple(SETUPS), "usv.setups")
    check_choice(list(usv["methods"]), tuple(METHODS), "usv.methods")
    budgets = (usv.get("train") or {}).get("total_steps") or {}
    for method in usv["methods"]:
        if method not in budgets:
            raise ConfigError(f"usv.train.total_steps: no budget for method '{method}' (usv.methods lists it)")
    ablations = usv.get("ablations") or {}
    if ablations.get("variants"):
        seed_list(ablations.get("seeds"), "usv.ablations.seeds")
        check_choice(list(ablations.get("setups") or []), tuple(SETUPS), "usv.ablations.setups")
        if not ablations.get("setups"):
            raise ConfigError("usv.ablations.setups: []; must name at least one setup (or leave variants empty)")
    for name in ablations.get("variants") or {}:
        try:
            _, cfg = variant_config(usv, name)
            for kind in ("radar", "positional"):
                usvlib.env_config(cfg, kind)
        except ConfigError as e:  # name the variant whose `set` gave the bad value
            where = f"usv.ablations.variants.{name}"
            raise type(e)(str(e) if str(e).startswith(where) else f"{where}.set: {e}") from None
