"""The navigation part of the configuration check: ``validate(params)`` builds the training
configuration and every listed schedule as the train stage does (unknown keys, numbers out of
range and options outside their choices are refused there) and checks what the other navigation
stages loop over or look up: the seeds, the schedules, the generalisation study's model and the
report's options, and the unseen-scene test's held-out scene. Each refusal is one line naming the key, the value and what is valid."""

from __future__ import annotations

from typing import Any

from pipeline.common.params import ConfigError, check_choice, seed_list


def validate(params: dict[str, Any]) -> None:
    from pipeline.nav.metrics import AGGREGATIONS, BASELINE, FAILURE_READINGS, INTERVALS
    from pipeline.nav.schedule import parse_schedule, train_config

    train = train_config(params.get("train"))
    seed_list(params["train"].get("seeds"), "train.seeds")
    names = list(params["train"]["schedule_names"])
    schedules = params.get("schedules") or {}
    check_choice(names, tuple(sorted(schedules)), "train.schedule_names")
    parsed = {name: parse_schedule(name, schedules[name], frames_per_unit=train.frames_per_unit,
                                   all_scenes=params["scenes"]["names"], samples_per_unit=train.samples_per_unit)
              for name in names}
    if BASELINE not in names:
        raise ConfigError(f"train.schedule_names: {names!r}; must include '{BASELINE}', the schedule Table 1 is "
                          "normalised by")
    check_prefixes(params["train"].get("prefixes"), parsed, schedules, train, params["scenes"]["names"])
    gen = (params.get("generalisation") or {}).get("schedule")
    if gen not in names:
        raise ConfigError(f"generalisation.schedule: {gen!r}; must be one of train.schedule_names (its model is "
                          f"what the study tests): {', '.join(names)}")
    from pipeline.nav.unseen_scene import check_unseen_scene

    check_unseen_scene(params)
    from pipeline.nav.coverage import check_coverage

    check_coverage(params)
    for name in params["coverage"]["schedules"]:
        parse_schedule(name, schedules[name], frames_per_unit=train.frames_per_unit,
                       all_scenes=params["scenes"]["names"], samples_per_unit=train.samples_per_unit)
    from pipeline.nav.plan import check_plan

    check_plan(params)
    report = params.get("report") or {}
    check_choice(report.get("interval"), tuple(INTERVALS), "report.interval")
    check_choice(report.get("failures"), FAILURE_READINGS, "report.failures")
    check_choice(report.get("aggregation"), AGGREGATIONS, "report.aggregation")


def check_prefixes(prefixes: Any, parsed: dict[str, Any], schedules: dict[str, Any], train: Any,
                   all_scenes: list[str]) -> None:
    """``train.prefixes``: the schedules whose end states the train stages continue from (one
    ``train_prefix`` stage each per seed). Each must be a schedule that begins at least one trained
    schedule (``parsed``, by name), named once, with phases no other prefix has."""
    from pipeline.nav.schedule import longest_prefix, parse_schedule

    where = "train.prefixes"
    if not isinstance(prefixes, list) or not prefixes or not all(isinstance(p, str) for p in prefixes):
        raise ConfigError(f"{where}: {prefixes!r}; expected a non-empty list of schedule names (e.g. [drl1, il1]): "
                          "a trained schedule that none of them begins trains from scratch")
    seen: dict[Any, str] = {}
    for name in prefixes:
        if name not in schedules:
            raise ConfigError(f"{where}: unknown schedule {name!r}; valid: {', '.join(sorted(schedules))}")
        sched = parsed.get(name) or parse_schedule(name, schedules[name], frames_per_unit=train.frames_per_unit,
                                                   all_scenes=all_scenes,
                                                   samples_per_unit=train.samples_per_unit)
        key = (sched.phases, sched.scenes)
        if key in seen:
            what = "is named twice" if seen[key] == name else f"has the phases of {seen[key]!r}"
            raise ConfigError(f"{where}: {name!r} {what}; list one of them")
        seen[key] = name
        if not any(longest_prefix(s, [sched]) for s in parsed.values()):
            raise ConfigError(f"{where}: {name!r} begins none of the schedules trained "
                              f"(train.schedule_names: {', '.join(parsed)}); drop it, its stage would train for nothing")
