"""Reading the navigation stages' outputs back for the report: evaluation records (validated
row by row), evaluation summaries, training phases and monitors, scene facts, target novelty."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Sequence

import h5py
import numpy as np
import pandas as pd

from pipeline.common.layout import scene_build_file, scene_file, split_file
from pipeline.common.params import ConfigError
from pipeline.nav import report as rp
from pipeline.nav.evaluation import REFERENCE_POLICIES


def read_records(eval_dir: Path, schedules: Sequence[str], seeds: Sequence[int]) -> pd.DataFrame:
    """Every evaluation's trials, of the trained schedules and of the reference policies, for
    every seed: seed k of each (a reference policy too) ran on split k, so each seed's rows are
    normalised by that seed's DRL 1 on the same targets."""
    frames = []
    for sched in list(schedules) + list(REFERENCE_POLICIES):
        for seed in seeds:
            path = eval_dir / sched / f"seed{seed}" / "episodes.csv"
            if not path.exists():
                stage = "evaluate_reference" if sched in REFERENCE_POLICIES else "evaluate"
                raise ConfigError(f"{path}: missing; run `dvc repro {stage}@{sched}-{seed}`")
            frames.append(read_episodes(path))
    return pd.concat(frames, ignore_index=True)



def read_episodes(path: Path) -> pd.DataFrame:
    """One evaluation stage's ``episodes.csv``, refused in one line (file, column, row) when it is
    unreadable, lacks a column, or holds a non-number or a negative step count."""
    from pipeline.nav.metrics import RECORD_COLUMNS

    try:
        df = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as e:
        raise ConfigError(f"{path}: not a readable CSV ({str(e).strip().splitlines()[0]}); "
                          "rerun its evaluate stage") from e
    missing = [c for c in RECORD_COLUMNS if c not in df.columns]
    if missing:
        raise ConfigError(f"{path}: lacks column(s) {', '.join(missing)}; expected {', '.join(RECORD_COLUMNS)}")
    for col in ("steps", "shortest", "start", "target", "seed"):
        values = pd.to_numeric(df[col], errors="coerce")
        bad = np.flatnonzero(values.isna().to_numpy() | (values < 0).to_numpy())
        if bad.size:
            raise ConfigError(f"{path}: column {col}, row {int(bad[0]) + 2}: {df[col].iloc[bad[0]]!r} is not a "
                              "whole number >= 0")
    return df



def read_summaries(eval_dir: Path, schedules: Sequence[str], seeds: Sequence[int]) -> pd.DataFrame:
    """One row per evaluation stage's summary.json (wall time, agent-steps, training phases)."""
    rows = []
    for sched in list(schedules) + list(REFERENCE_POLICIES):
        for seed in seeds:
            path = eval_dir / sched / f"seed{seed}" / "summary.json"
            if path.exists():
                rows.append({"schedule": sched, "seed": seed, **json.loads(path.read_text())})
    return pd.DataFrame(rows)



def read_training(models_dir: Path, schedules: Sequence[str], seeds: Sequence[int]) -> pd.DataFrame:
    """One row per trained model: its phases.json phases and its quality.json monitor (read from
    the train stages' outputs; the evaluate stage does not depend on them, so their wall-clock
    figures never make an evaluation rerun)."""
    rows = []
    for sched in schedules:
        for seed in seeds:
            d = models_dir / sched / f"seed{seed}"
            row: dict[str, Any] = {"schedule": sched, "seed": seed}
            if (d / "phases.json").exists():
                data = json.loads((d / "phases.json").read_text())
                row["train_phases"] = data["phases"] if isinstance(data, dict) else data
            if (d / "quality.json").exists():
                row["train_quality"] = json.loads((d / "quality.json").read_text())
            rows.append(row)
    return pd.DataFrame(rows)



def training_phases(summaries: pd.DataFrame) -> pd.DataFrame:
    """Training wall time and end state per phase, one row per (schedule, seed, phase)."""
    rows = []
    for s in summaries.itertuples():
        phases = getattr(s, "train_phases", None)  # NaN for the reference policies
        for i, ph in enumerate(phases if isinstance(phases, list) else []):
            rows.append({"schedule": s.schedule, "seed": s.seed, "phase": i,
                         **{k: v for k, v in ph.items() if not isinstance(v, (dict, list))}})
    return pd.DataFrame(rows)



def scene_facts(root: Path, names: Sequence[str]) -> pd.DataFrame:
    """One row per scene of the pipeline rooted at ``root``: states, feature size, source, encoder
    (from its dump) and the build's wall time (from the scenes stage's summary beside it; NaN
    where there is none)."""
    rows = []
    for name in names:
        with h5py.File(scene_file(name, root), "r") as fh:
            row = {"scene": name, "states": int(fh["graph"].shape[0]),
                   "feature_dim": int(fh["resnet_feature"].shape[2]),
                   "source": str(fh.attrs.get("source", "?")), "encoder": str(fh.attrs.get("encoder", "?"))}
        build = scene_build_file(name, root)
        row["build_seconds"] = float(json.loads(build.read_text())["seconds"]) if build.exists() else float("nan")
        rows.append(row)
    return pd.DataFrame(rows)


def novelty_table(root: Path, names: Sequence[str], seeds: Sequence[int]) -> pd.DataFrame:
    """``seed, scene, target, novelty, lookalike, lookalike_cosine, lookalike_distance`` for every
    evaluation target of every seed's split (see :func:`pipeline.nav.report.novelty` and
    :func:`pipeline.nav.report.lookalike_of`)."""
    from pipeline.nav.splits import Split
    from pipeline.scenes.contract import read_scene

    rows = []
    for name in names:
        path = scene_file(name, root)
        scene = read_scene(path, load_observation=False, check_distances=False)
        if scene.distance is None:
            raise ConfigError(f"{path}: stores no shortest_path_distance; the report needs it for the novelty "
                              "of each unseen target")
        features = scene.features()
        for seed in seeds:
            split = Split.from_dict(json.loads(split_file(name, seed, root).read_text()))
            near = rp.novelty(scene.distance, split.train_targets, split.eval_targets)
            alike = rp.lookalike_of(features, scene.distance, split.train_targets, split.eval_targets)
            rows += [{"seed": int(seed), "scene": name, "target": t, "novelty": near[t], "lookalike": alike[t][0],
                      "lookalike_cosine": alike[t][1], "lookalike_distance": alike[t][2]}
                     for t in split.eval_targets]
    return pd.DataFrame(rows, columns=NOVELTY_COLUMNS)


NOVELTY_COLUMNS = ["seed", "scene", "target", "novelty", "lookalike", "lookalike_cosine", "lookalike_distance"]

