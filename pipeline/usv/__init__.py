"""GAIL vs. pure RL (TRPO) for steering a USV around a pole (Vedeler & Warakagoda).

Modules, one job each: ``env`` (simulator, radar, hand-made reward), ``expert`` (scripted
helmsman, :class:`~pipeline.usv.expert.Demonstrations`), ``policy`` (networks, saving and loading
them), ``algorithms`` (``trpo``; ``fisher``, TRPO's conjugate-gradient direction; ``gail``; and
the ``registry`` of methods), ``train`` (one policy, the recordings), ``evaluate`` (validation
protocol, start sets, intervals), ``variants`` (ablations), ``report`` (table and figure).

This module turns the ``usv`` section of ``params.yaml`` (a plain dict, already read by a stage)
into the frozen configuration dataclasses, rejecting unknown or misspelt keys by name.
"""

from __future__ import annotations

from typing import Any

from pipeline.common.params import build_dataclass
from pipeline.usv.algorithms.bc import BCConfig
from pipeline.usv.algorithms.gail import GAILConfig
from pipeline.usv.algorithms.trpo import TRPOConfig
from pipeline.usv.env import EnvConfig, RewardConfig, SetupError, parse_setup
from pipeline.usv.expert import DemoGapConfig, ExpertConfig


def _build(cls, values: dict[str, Any] | None, key: str, **overrides):
    return build_dataclass(cls, values, f"usv.{key}", **overrides)


def env_config(usv: dict[str, Any], obs_kind: str) -> EnvConfig:
    """``usv.env`` with the observation kind of a setup."""
    return _build(EnvConfig, usv.get("env"), "env", obs_kind=obs_kind)


def reward_config(usv: dict[str, Any]) -> RewardConfig:
    return _build(RewardConfig, usv.get("reward"), "reward")


def expert_config(usv: dict[str, Any]) -> ExpertConfig:
    return _build(ExpertConfig, usv.get("expert"), "expert")


def demo_gap_config(usv: dict[str, Any]) -> DemoGapConfig:
    return _build(DemoGapConfig, usv.get("demo_gap"), "demo_gap")


def trpo_config(usv: dict[str, Any]) -> TRPOConfig:
    return _build(TRPOConfig, usv.get("trpo"), "trpo")


def bc_config(usv: dict[str, Any]) -> BCConfig:
    return _build(BCConfig, usv.get("bc"), "bc")


def gail_config(usv: dict[str, Any]) -> GAILConfig:
    return _build(GAILConfig, usv.get("gail"), "gail")


def episode_count(usv: dict[str, Any], key: str) -> int:
    """``usv.<key>``, a whole number of episodes >= 1."""
    from pipeline.common.params import get

    value = get(usv, key, source="usv")
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise SetupError(f"usv.{key}: {value!r}; expected a whole number of episodes >= 1")
    return value


def start_set(usv: dict[str, Any], name: str):
    """``usv.evaluate.<name>`` as a :class:`~pipeline.usv.evaluate.StartSet`, values checked."""
    import math

    from pipeline.common.params import get
    from pipeline.usv.evaluate import StartSet

    spec = get(usv, f"evaluate.{name}", source="usv")
    noise, offset = float(spec["heading_noise_deg"]), float(spec["goal_offset"])
    if not (math.isfinite(noise) and noise >= 0 and math.isfinite(offset) and offset >= 0):
        raise SetupError(f"usv.evaluate.{name}: heading_noise_deg {noise} and goal_offset {offset} must be "
                         "finite and >= 0")
    return StartSet(episode_count(usv, f"evaluate.{name}.n_episodes"), int(spec["seed"]), noise, offset)


def load_usv(params_path) -> dict[str, Any]:
    """The ``usv`` section of ``params_path``, with torch pinned to ``usv.train.torch_threads``."""
    from pipeline.common.cli import set_threads
    from pipeline.common.params import get, load_params

    usv = get(load_params(params_path), "usv", source=str(params_path))
    set_threads(int(get(usv, "train.torch_threads", source=f"{params_path}: usv")))
    return usv


__all__ = ["SetupError", "bc_config", "demo_gap_config", "env_config", "episode_count", "expert_config", "gail_config", "load_usv", "parse_setup", "reward_config",
           "start_set", "trpo_config"]
