"""The navigation part of the configuration check: ``validate(params)`` builds the training
configuration and every listed schedule as the train stage does (unknown keys, numbers out of
range and options outside their choices are refused there) and checks what the other navigation
stages loop over or look up: the seeds, the schedules, the generalisation study's model and the
report's options. Each refusal is one line naming the key, the value and what is valid."""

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
    for name in names:
        parse_schedule(name, schedules[name], frames_per_unit=train.frames_per_unit,
                       all_scenes=params["scenes"]["names"], samples_per_unit=train.samples_per_unit)
    if BASELINE not in names:
        raise ConfigError(f"train.schedule_names: {names!r}; must include '{BASELINE}', the schedule Table 1 is "
                          "normalised by")
    gen = (params.get("generalisation") or {}).get("schedule")
    if gen not in names:
        raise ConfigError(f"generalisation.schedule: {gen!r}; must be one of train.schedule_names (its model is "
                          f"what the study tests): {', '.join(names)}")
    report = params.get("report") or {}
    check_choice(report.get("interval"), tuple(INTERVALS), "report.interval")
    check_choice(report.get("failures"), FAILURE_READINGS, "report.failures")
    check_choice(report.get("aggregation"), AGGREGATIONS, "report.aggregation")
