"""Stage `train@<schedule>-<seed>`: run one schedule from one seed on every built scene.

    python -m pipeline.stages.train --schedule il1_drl1 --seed 0
        -> models/nav/il1_drl1/seed0/model.pt      the network (pipeline.nav.model.load_model)
        -> models/nav/il1_drl1/seed0/phases.json   per phase: algorithm, budget, frames, updates, wall seconds
        -> models/nav/il1_drl1/seed0/dvclive/      training log (metrics.json, plots/metrics/*.tsv) by frames,
                                               written as training runs (`dvc plots show` draws it mid-run)
        -> models/nav/il1_drl1/seed0/curves.png    episode length, return and loss over frames

Reads ``train_plan.settings.<schedule>`` (its scenes, phases and the training settings it uses:
:mod:`pipeline.nav.plan`), ``train_plan.train.<schedule>-<seed>`` (the end state it continues)
and of ``train`` only the keys that do not change results (checkpoint pacing, progress bars);
everything is validated before any data is loaded or any training starts. A killed run resumes from
``models/nav/.resume/<schedule>/seed<k>.pt`` (written atomically every ``train.checkpoint_every_s``),
which is removed when the stage finishes.

Prefix sharing: a schedule whose first phases are those of a schedule in ``train.prefixes``
continues from that schedule's end state instead of training them again, and gives the same
weights, log and measurements as training it whole (``pipeline.nav.train.run_schedule``'s
``start_from``; a test holds them equal). dvc.yaml models it with two stages per seed::

    python -m pipeline.stages.train --schedule il1 --seed 0 --prefix-stage
        -> models/nav/.end/seed0/il1.pt          train_prefix@il1-0: the end state only
    python -m pipeline.stages.train --schedule il1_drl1 --seed 0 --continue-prefix
        <- models/nav/.end/seed0/il1.pt          train@il1_drl1-0: continues from the longest prefix
                                             (il1: one DRL phase left; train@il1-0 has none left)

``train_plan`` (:mod:`pipeline.nav.plan`) names each stage's prefix and settings, so a train stage
depends on its one end state and on the settings its own algorithms read. A schedule no prefix
begins trains from scratch. ``--start-from FILE`` continues from any end
state written by ``--end-state FILE`` (by hand, outside DVC).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from pipeline.common.cli import cli, set_threads
from pipeline.common.io import atomic_path, write_json
from pipeline.common.layout import (
    EXPERTS,
    SCENES,
    dataset_file,
    end_state_file,
    expert_file,
    model_dir,
    resume_file,
    scene_file,
    split_dir,
    split_file,
)
from pipeline.common.params import ConfigError, get, load_params
from pipeline.nav.curves import plot_curves
from pipeline.nav.datasets import build_bc_dataset, read_bc_dataset
from pipeline.nav.env import SceneSet
from pipeline.nav.inputs import load_scene_set
from pipeline.nav.quality import (AccuracyProbe, Monitor, ProbeScene, episodes_probe, monitored_targets,
                                  training_target_probe)
from pipeline.nav.plan import RUNTIME, UNITS, scoped_config, train_plan
from pipeline.nav.schedule import Phase, Schedule, TrainConfig
from pipeline.nav.model import save_model
from pipeline.nav.train import RunResult, run_schedule, write_end_state


def build_monitor(scenes: SceneSet, bc_data: Sequence, cfg: TrainConfig, splits_dir: Path,
                  experts_dir: Path) -> Monitor:
    """Probes of the training targets and of the unseen evaluation targets (fixed starts from the
    split), and BC accuracy on the training samples and on the unseen targets' samples."""
    from pipeline.scenes.experts import read_table

    mc = cfg.monitor
    unseen, heldout = [], []
    by_name = {d.scene: d for d in bc_data}
    for i, sc in enumerate(scenes.scenes):
        split = json.loads((splits_dir / f"{sc.name}.json").read_text())
        table = read_table(experts_dir / f"{sc.name}.h5")
        row = {int(g): r for r, g in enumerate(table.targets)}
        targets, starts, shortest = [], [], []
        for g in split["eval_targets"]:
            st = np.asarray(split["eval_starts"][str(g)][: mc.starts_per_target], np.int64)
            targets += [int(g)] * len(st)
            starts += st.tolist()
            shortest += table.distance[row[int(g)], st].tolist()
        unseen.append(ProbeScene(sc.name, i, sc.features, sc.graph, np.asarray(targets, np.int64),
                                 np.asarray(starts, np.int64), np.asarray(shortest, np.int64)))
        ds = build_bc_dataset(sc.name, sc.graph, table.targets, table.distance, table.optimal_actions,
                              np.asarray(split["eval_targets"], np.int64), np.random.default_rng(mc.seed))
        heldout.append(ds.select_forms(list(cfg.bc.forms)))
    train_bc = []
    for sc in scenes.scenes:
        if sc.name not in by_name:
            train_bc.append(None)
            continue
        ds = by_name[sc.name].select_forms(list(cfg.bc.forms))
        keep = monitored_targets(sc.train_targets, mc.max_train_targets, mc.seed, sc.name)
        train_bc.append(ds if len(keep) == len(sc.train_targets) else ds.select_targets(np.asarray(sc.train_targets)[keep]))
    return Monitor(
        episodes={"train": training_target_probe(scenes, starts_per_target=mc.starts_per_target,
                                                 max_steps=mc.max_steps, seed=mc.seed,
                                                 max_targets=mc.max_train_targets),
                  "unseen": episodes_probe(unseen, max_steps=mc.max_steps, seed=mc.seed)},
        accuracy={"bc_train": AccuracyProbe(scenes, tuple(train_bc)), "bc_heldout": AccuracyProbe(scenes, tuple(heldout))})


def log_entries(rec: dict[str, Any], kind: str) -> list[tuple[str, float]]:
    """What the training log (dvclive) shows of one record, by metric name: a trainer's averages
    (``kind="history"``) or a monitor's measurement (``"quality"``, means over scenes)."""
    if kind == "history":
        entries = [(f"{rec['algorithm']}/{k}", v) for k, v in rec.items()
                   if k not in ("frames", "phase", "algorithm", "updates") and isinstance(v, (int, float))]
    else:
        entries = [(f"quality/{k.replace('/', '_')}", v) for k, v in rec.items()
                   if k == "seconds" or (k.count("/") == 1 and k.split("/")[1] in ("ratio", "success", "accuracy"))]
    return [(name, v) for name, v in entries if not (isinstance(v, float) and not math.isfinite(v))]


class LiveLog:
    """The training log written while training runs, so `dvc plots show` draws a run in progress
    (DVC reads it without waiting for `dvc repro`'s lock); :func:`write_outputs` rewrites it whole
    when training ends."""

    def __init__(self, path: Path) -> None:
        import dvclive

        self.live = dvclive.Live(dir=str(path), save_dvc_exp=False, dvcyaml=False)

    def record(self, rec: dict[str, Any], kind: str = "history") -> None:
        self.live.step = int(rec["frames"])
        for name, v in log_entries(rec, kind):
            self.live.log_metric(name, v, plot=True)
        self.live.next_step()

    def quality(self, rec: dict[str, Any]) -> None:
        self.record(rec, "quality")


def write_outputs(out: Path, result: RunResult, schedule: Schedule, cfg: TrainConfig, seed: int,
                  monitor: Monitor | None = None, units: dict[str, Any] | None = None) -> None:
    """``units``: ``train.frames_per_unit`` and ``train.samples_per_unit`` as params.yaml gives
    them, recorded in the model's meta and phases.json (see :func:`run`)."""
    import dvclive

    units = dict(units or {})
    meta = {"schedule": schedule.name, "seed": seed, "scenes": list(schedule.scenes), **units}
    save_model(out / "model.pt", result.model, meta)
    timeline: dict[int, list[tuple[str, float]]] = {}
    for kind, records in (("history", result.history), ("quality", result.quality)):
        for rec in records:
            timeline.setdefault(int(rec["frames"]), []).extend(log_entries(rec, kind))
    with atomic_path(out / "dvclive", directory=True) as tmp:  # the whole log, in frame order
        live = dvclive.Live(dir=str(tmp), save_dvc_exp=False, dvcyaml=False)
        for frames in sorted(timeline):
            live.step = frames
            for name, v in timeline[frames]:
                live.log_metric(name, v, plot=True)
            live.next_step()
        live.summary.update({"frames": result.phases[-1]["end_frames"],
                             "wall_seconds": round(sum(p["wall_seconds"] for p in result.phases), 3)})
        live.end()
    write_json(out / "phases.json", {"schedule": schedule.name, "seed": seed, "scenes": list(schedule.scenes),
                                     **units, "resumed": result.resumed,
                                     "phases": result.phases,
                                     "total_wall_seconds": round(sum(p["wall_seconds"] for p in result.phases), 3)})
    write_json(out / "quality.json", {"schedule": schedule.name, "seed": seed, "monitor": dataclasses.asdict(cfg.monitor),
                                      "random_walk": monitor.reference() if monitor is not None else {},
                                      "records": result.quality})
    plot_curves(out / "curves.png", result.history, result.phases, f"{schedule.name}, seed {seed}")


def run(schedule_name: str, seed: int, params: dict[str, Any], *, root: Path = Path("."),
        progress: bool | None = None, start_from: Path | None = None, end_state: Path | None = None,
        continue_prefix: bool = False, outputs: bool = True) -> RunResult:
    """Train one schedule from one seed. ``continue_prefix``: start from the end state of the
    longest schedule in ``train.prefixes`` that begins this one (``train_plan.train``), if any.
    ``outputs=False`` writes no model folder or live log (the prefix stage: only ``end_state``)."""
    plan = params.get("train_plan") or train_plan(params)  # a caller's own params: derived as conf/ derives it
    if not isinstance(plan, dict) or not isinstance(plan.get("settings"), dict):
        raise ConfigError(f"train_plan: {plan!r:.60}; expected the plan pipeline.config derives (regenerate "
                          "params.yaml with `python -m pipeline.config`)")
    settings = plan["settings"].get(schedule_name)
    if settings is None:
        raise ConfigError(f"unknown schedule '{schedule_name}': not in train_plan.settings (train.schedule_names and "
                          f"train.prefixes); planned: {', '.join(sorted(plan['settings'])) or 'none'}")
    runtime = {k: v for k, v in get(params, "train").items() if k in RUNTIME}
    if progress is not None:
        runtime["progress"] = progress
    schedule = Schedule(schedule_name, tuple(Phase(**p) for p in settings["phases"]), tuple(settings["scenes"]))
    cfg = scoped_config(settings["train"], [p.algorithm for p in schedule.phases], runtime)
    missing = [n for n in schedule.scenes if not scene_file(n, root).exists()]
    if missing:
        raise ConfigError(f"schedules.{schedule_name}.scenes: scene '{missing[0]}' is not built; run `dvc repro` for "
                          "the scenes stage first")
    if continue_prefix:
        if start_from is not None:
            raise ConfigError("--continue-prefix and --start-from: give one of them")
        item = plan["train"].get(f"{schedule_name}-{seed}")
        if item is None:
            raise ConfigError(f"--continue-prefix: no stage train@{schedule_name}-{seed} in train_plan.train "
                              f"(train.schedule_names x train.seeds)")
        start_from = end_state_file(item["start"], seed, root) if item["start"] else None
    for n in schedule.scenes:
        need = [split_file(n, seed, root), expert_file(n, root), dataset_file(n, seed, root)]
        for path in need:
            if not path.exists():
                raise ConfigError(f"{path}: not found; run `dvc repro` for the stages before train")
    # Seed k trains on split k (its own training and evaluation targets) and split k's BC data.
    scenes = load_scene_set(schedule.scenes, root / SCENES, split_dir(seed, root), root / EXPERTS)
    bc_data = [read_bc_dataset(dataset_file(n, seed, root)) for n in schedule.scenes]
    monitor = build_monitor(scenes, bc_data, cfg, split_dir(seed, root), root / EXPERTS) \
        if cfg.monitor.points else None
    resume = resume_file(schedule_name, seed, root)
    live = LiveLog(model_dir(schedule_name, seed, root) / "dvclive") if outputs else None
    result = run_schedule(schedule, scenes, bc_data, cfg, seed, resume_path=resume, monitor=monitor,
                          on_record=live.record if live else None, on_quality=live.quality if live else None,
                          start_from=start_from)
    if outputs:
        # The unit sizes are a record, not an input: training reads only the phases' frames, which the
        # plan resolved from them, and the stage's tracked params are the plan's. They stay in the
        # model's meta so the committed models keep their bytes until the next canonical rerun
        # re-records every model; that rerun is the time to drop them.
        units = {k: get(params, f"train.{k}") for k in UNITS}
        write_outputs(model_dir(schedule_name, seed, root), result, schedule, cfg, seed, monitor, units)
    if end_state is not None:
        write_end_state(end_state, result)
    resume.unlink(missing_ok=True)
    return result


@cli
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--schedule", required=True)
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--start-from", type=Path, metavar="FILE",
                        help="continue from the end state of a schedule whose phases begin this one's")
    parser.add_argument("--end-state", type=Path, metavar="FILE",
                        help="also write this run's end state, for a longer schedule to start from")
    parser.add_argument("--continue-prefix", action="store_true",
                        help="continue from the end state of the longest schedule in train.prefixes that "
                             "begins this one (stage train)")
    parser.add_argument("--prefix-stage", action="store_true",
                        help="write only this run's end state, to models/nav/.end/seed<k>/ (stage train_prefix)")
    args = parser.parse_args(argv)
    set_threads()
    end_state = end_state_file(args.schedule, args.seed) if args.prefix_stage else args.end_state
    result = run(args.schedule, args.seed, load_params(args.params), start_from=args.start_from,
                 end_state=end_state, continue_prefix=args.continue_prefix, outputs=not args.prefix_stage)
    if result.continued_from:
        print(f"train {args.schedule} seed {args.seed}: continued from {result.continued_from}")
    for p in result.phases:
        print(f"train {args.schedule} seed {args.seed}: phase {p['phase'] + 1} {p['algorithm']} "
              f"{p['frames']} frames in {p['wall_seconds']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
