"""GAIL vs. pure RL (TRPO) for steering a USV around a pole (Vedeler & Warakagoda).

Modules, one job each: ``env`` (simulator, radar, hand-made reward), ``expert`` (scripted
helmsman, :class:`~pipeline.usv.expert.Demonstrations`), ``policy`` (networks), ``trpo``,
``fisher`` (TRPO's conjugate-gradient direction), ``gail``, ``evaluate`` (validation protocol,
bootstrap), ``report`` (table and figure).

This module turns the ``usv`` section of ``params.yaml`` (a plain dict, already read by a stage)
into the frozen configuration dataclasses, rejecting unknown or misspelt keys by name.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from pipeline.usv.env import EnvConfig, RewardConfig, SetupError, parse_setup
from pipeline.usv.expert import DemoGapConfig, ExpertConfig
from pipeline.usv.gail import GAILConfig
from pipeline.usv.trpo import TRPOConfig


def _build(cls, values: dict[str, Any] | None, key: str, **overrides):
    values = dict(values or {})
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise SetupError(f"usv.{key}: unknown option(s) {', '.join(unknown)}; valid: {', '.join(sorted(names))}")
    values.update(overrides)
    return cls(**values)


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


def gail_config(usv: dict[str, Any]) -> GAILConfig:
    return _build(GAILConfig, usv.get("gail"), "gail")


__all__ = ["SetupError", "demo_gap_config", "env_config", "expert_config", "gail_config", "parse_setup", "reward_config",
           "trpo_config"]
