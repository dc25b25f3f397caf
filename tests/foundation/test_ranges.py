"""Every number in params.yaml has a declared range, and a value outside it is refused in one line
naming the key, before any stage runs (``python -m pipeline.config``, the ``check_params`` stage)."""

from __future__ import annotations

import copy

import pytest

from pipeline.common.errors import ConfigError
from pipeline.common.params import build_dataclass, check_range
from pipeline.config import check_params, compose

# numbers that may take any value: rewards and penalties of either sign, an initial log-std, a
# current's direction; everything else must refuse a large negative value
UNBOUNDED = {"train.env.goal_reward", "train.env.step_reward", "train.env.collision_penalty", "train.env.progress_reward",
             "usv.trpo.log_std_init", "usv.env.current"}
POISON = -10**9


def _numeric_leaves(node, key=""):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _numeric_leaves(v, f"{key}.{k}" if key else str(k))
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        yield key
    elif isinstance(node, list) and node and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in node):
        yield key


def _set(params, key, value):
    node = params
    *parents, last = key.split(".")
    for p in parents:
        node = node[p]
    node[last] = [value] * len(node[last]) if isinstance(node[last], list) else value


@pytest.mark.parametrize("profile", [[], ["profile=smoke"]])
def test_every_number_has_a_range_and_a_value_outside_it_is_refused_by_name(profile):
    base = compose(profile)
    check_params(base)  # the defaults pass
    # schedules are checked by the schedule parser; an ablation's changes through the merged config;
    # train_plan is derived (a hand edit is refused whole: test_config)
    keys = [k for k in _numeric_leaves(base) if not k.startswith(("schedules.", "usv.ablations.variants.", "train_plan."))]
    refused, silent = [], []
    for key in keys:
        if key in UNBOUNDED:
            continue
        params = copy.deepcopy(base)
        _set(params, key, POISON)
        try:
            check_params(params)
            silent.append(key)
        except ConfigError as e:
            assert key in str(e) and "\n" not in str(e), (key, str(e))
            refused.append(key)
    print(f"{len(refused) + len(silent)} numbers set out of range, {len(refused)} refused by name; "
          f"{len(UNBOUNDED)} may take any value")
    assert not silent, f"accepted out of range (declare a range, or list it in UNBOUNDED): {silent}"
    assert len(refused) > 100


def test_a_zero_that_means_off_is_accepted():
    for key, value in (("train.monitor.points", 0), ("train.checkpoint_every_updates", 0),
                       ("train.drl.grad_clip_norm", 0.0), ("usv.env.yaw_time_constant", 0.0)):
        check_params(compose([f"{key}={value}"]))  # composed, so train_plan follows the change


def test_check_range_by_hand():
    check_range(0, ">=0", "k")
    check_range([1, 2], ">=1", "k")
    check_range(None, ">0", "k")  # a null that a default stands for
    for value, rule in ((0, ">0"), (1.0, "[0,1)"), (0.0, "(0,1]"), (float("nan"), ">=0"), (True, ">=0"), ("1", ">0"),
                        ([1, 0], ">=1")):
        with pytest.raises(ConfigError, match="^k: "):
            check_range(value, rule, "k")


def test_build_dataclass_casts_and_names_the_key():
    from pipeline.nav.schedule import TrainConfig

    cfg = build_dataclass(TrainConfig, {"hidden": 64.0, "drl": {"lr": 1}}, "train")
    assert cfg.hidden == 64 and isinstance(cfg.hidden, int) and cfg.drl.lr == 1.0
    for data, message in (({"hidden": 64.5}, "train.hidden: 64.5; expected a whole number"),
                          ({"hidden": float("inf")}, "train.hidden: inf; expected a finite number"),
                          ({"drl": {"t_max": "five"}}, "train.drl.t_max: 'five'; expected a number"),
                          ({"bc": {"lr": 0}}, "train.bc.lr: 0.0; must be a finite number > 0")):
        with pytest.raises(ConfigError, match="^" + message.replace("[", r"\[").replace(".", r"\.")):
            build_dataclass(TrainConfig, data, "train")
