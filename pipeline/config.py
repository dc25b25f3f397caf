"""Generate ``params.yaml`` from ``conf/`` (Hydra), or check that the committed one is current.

    python -m pipeline.config                   # write params.yaml from conf/ defaults
    python -m pipeline.config profile=smoke     # ... with Hydra overrides
    python -m pipeline.config --check           # exit 1 if params.yaml differs from conf/

Before it writes anything, the composed configuration is checked with the validators the stages
use (:func:`check_params`): a misspelt or unknown key, an unknown algorithm, a budget that is not
a positive number, a bad report or USV option is refused in one line naming the key, and
``params.yaml`` keeps its previous content.

``dvc exp run -S key=value`` does the same composition through DVC's Hydra integration
(``.dvc/config``: ``hydra.enabled``), so both paths give the same params.yaml content. DVC
composes only ``hydra.config_name`` plus its own ``-S`` overrides, so choosing a profile here
also records ``config_<profile>`` there (in the untracked ``.dvc/config.local``): an experiment
then keeps the profile the workspace was set to instead of silently starting a full-size run.
"""

from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path
from typing import Any, Sequence

import yaml

from pipeline.common.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
CONF_DIR = ROOT / "conf"
HEADER = (
    "# GENERATED from conf/ by `python -m pipeline.config` (or `dvc exp run -S ...`).\n"
    "# Do not edit by hand: change conf/ and regenerate; a test fails when this file is stale.\n"
)


RESOLVERS = {"nav_train_plan": "pipeline.nav.plan:resolve_plan"}
"""the OmegaConf resolvers conf/ uses (module:function): registered here for
``python -m pipeline.config`` and, for ``dvc exp run -S``, by the Hydra plugin module that DVC
loads (``.dvc/config`` ``hydra.plugins_path``: ``pipeline/hydra_plugins/pipeline_resolvers.py``)"""


def register_resolvers() -> None:
    import importlib

    from omegaconf import OmegaConf

    for name, target in RESOLVERS.items():
        if not OmegaConf.has_resolver(name):
            module, func = target.split(":")
            OmegaConf.register_new_resolver(name, getattr(importlib.import_module(module), func))


def compose(overrides: Sequence[str] = (), conf_dir: Path = CONF_DIR) -> dict[str, Any]:
    """Compose ``conf/config.yaml`` with Hydra overrides into a plain, resolved dict."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    register_resolvers()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(Path(conf_dir).resolve()), version_base="1.3"):
        cfg = hydra_compose(config_name="config", overrides=list(overrides))
    return OmegaConf.to_container(cfg, resolve=True)  # type: ignore[return-value]


def dump(params: dict[str, Any]) -> str:
    return HEADER + yaml.safe_dump(params, sort_keys=False, default_flow_style=False, width=100)


def write_params(path: Path, overrides: Sequence[str] = (), *, check: bool = False) -> dict[str, Any]:
    from pipeline.common.io import write_text

    params = compose(overrides)
    if check:
        check_params(params)
    write_text(path, dump(params))
    return params


# Mappings whose keys are the user's to choose (a new schedule, a new ablation variant, encoder
# options); every other key must exist in the default composition.
OPEN_MAPPINGS = ("schedules", "usv.ablations.variants", "encoder.options", "scenes", "train_plan")


# The range of every number in params.yaml outside the configuration dataclasses, which declare
# their own (``RANGES``); a list is checked element by element. Rules: pipeline.common.params.RULES.
SECTION_RANGES = {
    "scenes.miniworld.seed": ">=0", "scenes.miniworld.image_size": ">=1", "scenes.miniworld.fov_deg": ">0",
    "scenes.miniworld.cam_height": ">0", "scenes.grid.seed": ">=0", "scenes.grid.image_size": ">=1",
    "scenes.grid.specs.*.width": ">=1", "scenes.grid.specs.*.height": ">=1",
    "scenes.grid.specs.*.obstacle_fraction": "[0,1)",
    "encoder.batch_size": ">=1", "encoder.options.dim": ">=1", "encoder.options.seed": ">=0",
    "train.seeds": ">=0", "train.datasets_seed": ">=0",
    "experts.all_pairs_max_states": ">=0",
    "splits.seed": ">=0", "splits.num_eval_targets": ">=1", "splits.num_starts": ">=1",
    "splits.num_train_targets": ">0", "splits.exclude_lookalikes": "(0,1]", "evaluation.seed": ">=0", "evaluation.max_steps": ">=1",
    "generalisation.seed": ">=0", "generalisation.targets_per_category": ">=1",
    "generalisation.starts_per_target": ">=1", "generalisation.max_steps": ">=1", "generalisation.short_caps": ">=1",
    "generalisation.traces_per_scene": ">=0",
    "unseen_scene.caps": ">=1", "unseen_scene.seed": ">=0",
    "report.bootstrap": ">=1",
    "usv.seed": ">=0", "usv.seeds": ">=0", "usv.ablations.seeds": ">=0", "usv.train.total_steps.*": ">=1",
    "usv.train.torch_threads": ">=1", "usv.train.curve_points": ">=0", "usv.evaluate.n_episodes": ">=1", "usv.evaluate.*_seed": ">=0",
    "usv.evaluate.*.n_episodes": ">=1", "usv.evaluate.*.seed": ">=0", "usv.evaluate.*.heading_noise_deg": ">=0",
    "usv.evaluate.*.goal_offset": ">=0", "usv.report.ci_level": "(0,1)",
}


# Whole-number keys that also take a fraction in (0, 1): a share of the scene's states.
FRACTIONAL = ("splits.num_train_targets",)

# Keys whose documented value null means something (the other numbers must be numbers).
NULLABLE = ("splits.num_train_targets",  # null: every state that is not an evaluation target
            "splits.exclude_lookalikes",  # null: any state may be an evaluation target
            "train.samples_per_unit")  # null: an IL unit is train.frames_per_unit samples
NULL_DEFAULT_TYPES = {"splits.num_train_targets": int, "splits.exclude_lookalikes": float}
"""the type a non-null value must have, for the keys whose default is null (any other null
default accepts anything)"""


def _range_errors(params: dict[str, Any]) -> list[str]:
    from fnmatch import fnmatchcase

    from pipeline.common.params import check_range

    out = []

    def walk(node: Any, key: str) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, f"{key}.{k}" if key else str(k))
            return
        for pattern, rule in SECTION_RANGES.items():
            if fnmatchcase(key, pattern):
                try:
                    check_range(node, rule, key)
                except ConfigError as e:
                    out.append(str(e))
                return

    walk({k: v for k, v in params.items() if k != "schedules"}, "")
    return out


def _unknown_keys(params: Any, reference: Any, where: str = "") -> list[str]:
    if where.strip(".") in OPEN_MAPPINGS or not isinstance(params, dict) or not isinstance(reference, dict):
        return []
    out = []
    for k, v in params.items():
        at = f"{where}{k}"
        if k not in reference:
            out.append(at)
        else:
            out += _unknown_keys(v, reference[k], at + ".")
    return out


def _type_errors(params: Any, reference: Any, where: str = "") -> list[str]:
    """Values whose type differs from the default's: a number must stay a finite number, a flag a
    flag, text text (``null`` defaults accept anything)."""
    import math

    if where.strip(".") in OPEN_MAPPINGS:
        return []
    if isinstance(reference, dict) and isinstance(params, dict):
        return [e for k in params if k in reference for e in _type_errors(params[k], reference[k], f"{where}{k}.")]
    key = where.rstrip(".")
    if params is None and key in NULLABLE:
        return []
    if key in FRACTIONAL and isinstance(params, float) and 0 < params < 1:
        return []
    default = reference
    if reference is None:
        if key not in NULL_DEFAULT_TYPES:  # a null default accepts anything
            return []
        reference = NULL_DEFAULT_TYPES[key]()  # checked as the type its null stands for
    if isinstance(reference, bool):
        ok = isinstance(params, bool)
        want = "true or false"
    elif isinstance(reference, int):
        ok = isinstance(params, (int, float)) and not isinstance(params, bool) and math.isfinite(params) \
            and params == int(params)
        want = "a whole number"
    elif isinstance(reference, float):
        ok = isinstance(params, (int, float)) and not isinstance(params, bool) and math.isfinite(params)
        want = "a finite number"
    elif isinstance(reference, str):
        ok = isinstance(params, str)
        want = "text"
    elif isinstance(reference, list):
        ok = isinstance(params, list)
        want = "a list"
    else:
        return []
    if key in FRACTIONAL:
        want += ", a fraction in (0, 1)"
    if key in NULLABLE:
        want += " or null"
    shown = "null" if default is None else repr(default)
    return [] if ok else [f"{key}: {params!r}; expected {want} (the default is {shown})"]


def check_overrides(overrides: Sequence[str], conf_dir: Path = CONF_DIR) -> None:
    """A group option that does not exist is refused (Hydra ignores a missing ``optional`` one,
    so ``profile=smok`` would silently give the full defaults)."""
    from pipeline.common.params import ConfigError

    for o in overrides:
        key, sep, value = o.lstrip("+~").partition("=")
        group = conf_dir / key
        if sep and group.is_dir() and value not in ("", "null"):
            options = sorted(p.stem for p in group.glob("*.yaml"))
            if value not in options:
                raise ConfigError(f"{key}={value}: no option conf/{key}/{value}.yaml; valid: {', '.join(options)}")


def _hydra_message(e: Exception) -> str:
    """Hydra's error as one line that names the key and what to do."""
    import re

    text = str(e).strip()
    m = re.search(r"Could not override '([^']+)'", text)
    if m:
        key = m.group(1)
        parent = key.rsplit(".", 1)[0] if "." in key else ""
        node: Any = compose()
        for part in parent.split(".") if parent else []:
            node = node.get(part, {}) if isinstance(node, dict) else {}
        valid = ", ".join(sorted(node)) if isinstance(node, dict) else ""
        return (f"{key}: no such key in conf/" + (f" (keys under {parent or 'the top level'}: {valid})" if valid else "")
                + f"; to add a new key use +{key}=...")
    return text.splitlines()[0] if text else type(e).__name__


@functools.lru_cache(maxsize=8)
def _defaults(choices: tuple[str, ...]) -> dict[str, Any]:
    """The default composition for these group choices (read only; cached: Hydra takes ~0.1 s)."""
    return compose(choices)


def check_params(params: dict[str, Any]) -> None:
    """Refuse a configuration the stages would refuse later (after DVC deleted their outputs):
    keys, types and ranges here, then each package's own ``validate`` (``pipeline.scenes.checks``,
    ``pipeline.nav.checks``, ``pipeline.usv.checks``), which build what the stages build; raises
    :class:`pipeline.common.params.ConfigError` (one line)."""
    defaults = _defaults(tuple(f"{k}={v}" for k, v in _group_choices(params).items()))
    unknown = _unknown_keys(params, defaults)
    if unknown:
        raise ConfigError(f"unknown key(s) {', '.join(unknown[:5])}: not in conf/ (a misspelling, or an option "
                          "that does not exist)")
    bad = _type_errors(params, defaults) or _range_errors(params)
    if bad:
        raise ConfigError(bad[0])
    from pipeline.nav.checks import validate as validate_nav
    from pipeline.scenes.checks import validate as validate_scenes
    from pipeline.usv.checks import validate as validate_usv

    try:
        validate_scenes(params)
        validate_nav(params)
        if "usv" in params:
            validate_usv(params["usv"])
    except ConfigError:
        raise
    except (TypeError, ValueError, OverflowError) as e:  # a dataclass's own check: one line, as ConfigError
        raise ConfigError(str(e).splitlines()[0]) from e


def _group_choices(params: dict[str, Any]) -> dict[str, str]:
    """The config-group options that shape the key set (the scene source)."""
    source = params.get("scenes", {}).get("source")
    return {"scenes": source} if source else {}


def profiles(conf_dir: Path = CONF_DIR) -> list[str]:
    return sorted(p.stem for p in (conf_dir / "profile").glob("*.yaml"))


def primary_config(overrides: Sequence[str]) -> str:
    """The primary config that composes like ``overrides``' profile: ``config``, or
    ``config_<profile>`` (``conf/config_<profile>.yaml``: ``config`` with that profile chosen)."""
    chosen = [o.split("=", 1)[1] for o in overrides if o.lstrip("+").startswith("profile=")]
    return f"config_{chosen[-1]}" if chosen and chosen[-1] not in ("", "null") else "config"


def pin_profile(overrides: Sequence[str], dvc_dir: Path = ROOT / ".dvc") -> str:
    """Make ``dvc exp run -S ...`` keep the profile just chosen: DVC's Hydra integration composes
    ``hydra.config_name``, set here in the workspace's untracked ``.dvc/config.local``."""
    from dvc.config import Config

    name = primary_config(overrides)
    with Config(str(dvc_dir)).edit("local") as conf:
        if name == "config":
            conf.get("hydra", {}).pop("config_name", None)  # back to .dvc/config's `config`
        else:
            conf.setdefault("hydra", {})["config_name"] = name
    return name


def is_stale(path: Path, overrides: Sequence[str] | None = None) -> bool:
    """Whether ``path`` differs from the composition of ``overrides``; without overrides, from
    the defaults and from every profile (a promoted experiment of a profile is current)."""
    if not path.exists():
        return True
    with open(path) as fh:
        current = yaml.safe_load(fh)
    if overrides is not None:
        return current != compose(overrides)
    return all(current != compose(o) for o in [[], *([f"profile={p}"] for p in profiles())])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. profile=smoke scenes=thor")
    parser.add_argument("--out", type=Path, default=ROOT / "params.yaml")
    parser.add_argument("--check", action="store_true", help="only check that --out is up to date")
    args = parser.parse_args(argv)
    if args.check:
        if is_stale(args.out, args.overrides or None):
            print(f"{args.out} is stale: regenerate it with `python -m pipeline.config`", file=sys.stderr)
            return 1
        print(f"{args.out} is up to date with conf/")
        return 0
    from pipeline.common.params import ConfigError

    try:
        check_overrides(args.overrides)
        write_params(args.out, args.overrides, check=True)
    except ConfigError as e:
        print(f"error: {e}; {args.out} left as it was", file=sys.stderr)
        return 2
    except Exception as e:  # Hydra's override and composition errors: one line, not two tracebacks
        if type(e).__module__.split(".")[0] not in ("hydra", "omegaconf"):
            raise
        print(f"error: {_hydra_message(e)}; {args.out} left as it was", file=sys.stderr)
        return 2
    print(f"wrote {args.out}")
    if args.out.resolve() == (ROOT / "params.yaml").resolve() and (ROOT / ".dvc").is_dir():
        name = pin_profile(args.overrides)
        print(f"`dvc exp run -S ...` now composes conf/{name}.yaml plus its own overrides (.dvc/config.local)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
