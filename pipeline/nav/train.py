"""Run a schedule: phases in order on one network, with periodic atomic checkpoints and resume.

The network carries over from phase to phase (a DRL phase after IL starts from the IL weights;
the value head, unused by BC, keeps its initial weights until DRL trains it). Each phase gets a
fresh optimizer (and a DRL phase a fresh set of agents), as in the studies, where IL and DRL are
separate programs.

Determinism: one ``torch.Generator`` (init, starts, actions) and one ``numpy.random.Generator``
(BC epoch order), both seeded from ``seed``. A checkpoint, written at an update boundary,
holds everything the next update reads: weights, optimizer, both generators, agents, BC epoch
plan, counters and the log so far; resuming from it gives the same weights as never stopping.
The checkpoint records a hash of the configuration and is ignored if it does not match.

Prefixes: a schedule whose first k phases are another schedule's phases (same seed, config,
inputs and code) need not train them again. Every run ends with its end state
(:attr:`RunResult.end_state`, written by :func:`write_end_state`): what the next phase would
read, keyed by :func:`prefix_hash` of the phases done. ``run_schedule(..., start_from=FILE)``
continues from such a state after its phases and gives the weights, log, measurements and phase
records of training the whole schedule from scratch (clock fields apart; a test holds them equal).
Each phase starts a fresh trainer, so a phase boundary holds nothing beyond that state.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import torch

from pipeline.common.io import UnsafeFile, first_line, load_torch, save_torch
from pipeline.nav.algorithms.registry import ALGORITHMS, LOGGED, Trainer, check_update
from pipeline.nav.datasets import BCDataset
from pipeline.nav.env import SceneSet
from pipeline.nav.model import SiameseActorCritic
from pipeline.nav.optim import linear_lr
from pipeline.nav.plan import config_blob, phase_blob
from pipeline.nav.schedule import Schedule, TrainConfig


class Interrupted(RuntimeError):
    """Raised by the test hook ``interrupt_after_updates`` to simulate a kill."""


@dataclass
class RunResult:
    model: SiameseActorCritic
    phases: list[dict[str, Any]]
    history: list[dict[str, Any]]
    resumed: bool = False
    quality: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    """monitoring records (see ``monitor``): frames, training seconds, phase, and the measures"""
    end_state: dict[str, Any] = dataclasses.field(default_factory=dict)
    """the state after the last phase, with its :func:`prefix_hash` (see :func:`write_end_state`)"""
    continued_from: str | None = None
    """the end-state file this run started from (``start_from``), if any"""


MATMUL_DTYPES = {"float32": torch.float32, "bfloat16": torch.bfloat16}


def matmul_dtype_of(name: str) -> torch.dtype:
    if name not in MATMUL_DTYPES:
        raise ValueError(f"train.matmul_dtype: {name!r}; valid: {', '.join(MATMUL_DTYPES)}")
    if name == "bfloat16" and not bfloat16_is_native():
        # Emulated bfloat16 is several times slower than float32; say so once and train in float32.
        print("note: this CPU has no native bfloat16 matmuls (AVX512-BF16 / AMX); training in float32 "
              "(train.matmul_dtype=float32 silences this)")
        return torch.float32
    return MATMUL_DTYPES[name]


def bfloat16_is_native() -> bool:
    """Whether this CPU multiplies bfloat16 in hardware: AVX512-BF16 or AMX tiles (x86). oneDNN's
    own check (``torch.ops.mkldnn._is_mkldnn_bf16_supported``) says yes on every AVX-512 CPU, also
    on those without either unit, where it emulates bfloat16: measured 2.95x slower than float32
    per DRL update on an Intel Xeon with AVX-512F and no BF16 (benchmarks/drl_unit_bench.py). CPUs
    other than x86 read as not native, so they train in float32."""
    try:
        return bool(torch.cpu._is_avx512_bf16_supported() or torch.cpu._is_amx_tile_supported())
    except (AttributeError, RuntimeError):
        return False


def _digest(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def code_digest() -> str:
    """The source of the training code, :mod:`pipeline.nav.train` and every pipeline module it
    imports (the files the train stages' dvc.yaml deps cover): a checkpoint or end state written by
    other training code is not resumed or continued from, while an edit to code training never
    reads (the report's, say) leaves it valid."""
    from pipeline.common.imports import ROOT, import_closure

    h = hashlib.sha256()
    for rel in sorted(import_closure("pipeline.nav.train")):
        h.update(rel.encode())
        h.update((ROOT / rel).read_bytes())
    return h.hexdigest()[:16]


def config_hash(schedule: Schedule, inputs: dict[str, Any]) -> str:
    """What a checkpoint must agree with to be resumed: the schedule and :func:`_run_inputs` (the
    config and seed, every input the training reads: features, graph, training targets and their
    distances, BC samples; and the training code itself)."""
    return _hash({"schedule": dataclasses.asdict(schedule), **inputs})


def _run_inputs(cfg: TrainConfig, seed: int, scenes: SceneSet, bc_data: Sequence[BCDataset]) -> dict[str, Any]:
    """What a run reads besides its schedule: config, seed, scene data, BC samples, training code."""
    inputs = {s.name: _digest(s.features, s.graph, s.train_targets, s.train_dist) for s in scenes.scenes}
    data = {d.scene: _digest(d.history, d.target, d.optimal, d.form) for d in bc_data}
    return {"cfg": config_blob(cfg), "seed": seed, "scenes": scenes.names, "inputs": inputs, "bc_data": data,
            "code": code_digest()}


def _hash(blob: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(blob, sort_keys=True, default=str).encode()).hexdigest()[:16]


def prefix_hash(schedule: Schedule, k: int, inputs: dict[str, Any], monitored: bool) -> str:
    """What the state after the first ``k`` phases of ``schedule`` depends on: those phases (not
    the schedule's name or its later phases), its scenes, :func:`_run_inputs` with of the config
    only what those phases read (:func:`pipeline.nav.plan.phase_blob`: a schedule that continues
    il1 with DRL holds DRL settings il1's own run never had), and whether a monitor measured them
    (its records are part of the state)."""
    done = schedule.phases[:k]
    return _hash({"phases": [dataclasses.asdict(p) for p in done], "schedule_scenes": list(schedule.scenes),
                  "monitored": monitored, **inputs, "cfg": phase_blob(inputs["cfg"], [p.algorithm for p in done])})


def write_end_state(path: str | os.PathLike, result: "RunResult") -> None:
    """A run's end state as a file :func:`run_schedule` can start a longer schedule from."""
    write_checkpoint(Path(path), result.end_state)


_NDARRAY = "__ndarray__"


def _weights_only(obj: Any) -> Any:
    """``obj`` with every numpy array as ``{"__ndarray__": tensor}`` and numpy scalars as Python
    numbers: what ``torch.load(..., weights_only=True)`` reads (tensors, numbers, text, containers),
    so that loading a checkpoint can never run code."""
    if isinstance(obj, np.ndarray):
        return {_NDARRAY: torch.from_numpy(np.array(obj, copy=True, order="C"))}
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {k: _weights_only(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(_weights_only(v) for v in obj)
    return obj


def _from_weights_only(obj: Any) -> Any:
    """The inverse of :func:`_weights_only`."""
    if isinstance(obj, dict):
        if len(obj) == 1 and _NDARRAY in obj:
            return obj[_NDARRAY].numpy()
        return {k: _from_weights_only(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(_from_weights_only(v) for v in obj)
    return obj


def read_checkpoint(path: Path) -> dict[str, Any] | None:
    """A resume checkpoint, or None (with a note naming it) when it is empty, truncated, not one,
    or holds anything but tensors, numbers, text and containers (it is never unpickled as code)."""
    try:
        loaded = load_torch(path)
    except UnsafeFile as exc:
        print(f"note: {path}: refused ({exc}); starting afresh")
        return None
    except Exception as exc:  # torch raises EOFError, RuntimeError, UnpicklingError... for a bad file
        print(f"note: {path}: unreadable checkpoint ({type(exc).__name__}: {first_line(exc, 80)}); starting afresh")
        return None
    if not isinstance(loaded, dict) or "config_hash" not in loaded:
        print(f"note: {path}: not a training checkpoint; starting afresh")
        return None
    return _from_weights_only(loaded)


def write_checkpoint(path: Path, state: dict[str, Any]) -> None:
    """Write a resume checkpoint atomically, numpy arrays stored as tensors (:func:`read_checkpoint`)."""
    save_torch(path, _weights_only(state))


def _aggregate(buf: list[dict[str, Any]], algorithm: str) -> dict[str, Any]:
    rec: dict[str, Any] = {}
    for k in (*LOGGED, *ALGORITHMS[algorithm].logged):
        vals = [b[k] for b in buf if k in b]
        if vals:
            rec[k] = float(np.mean(vals))
    if ALGORITHMS[algorithm].episodes:
        lengths = [x for b in buf for x in b["episodes"]["length"]]
        returns = [x for b in buf for x in b["episodes"]["return"]]
        rec["episodes"] = len(lengths)
        if lengths:
            rec["episode_length"] = float(np.mean(lengths))
            rec["episode_return"] = float(np.mean(returns))
            rec["success"] = float(np.mean([x for b in buf for x in b["episodes"]["reached"]]))
    return rec


def run_schedule(schedule: Schedule, scenes: SceneSet, bc_data: Sequence[BCDataset], cfg: TrainConfig, seed: int, *,
                 resume_path: str | os.PathLike | None = None, interrupt_after_updates: int | None = None,
                 on_record: Callable[[dict[str, Any]], None] | None = None,
                 on_quality: Callable[[dict[str, Any]], None] | None = None,
                 monitor: Callable[[SiameseActorCritic], dict[str, float]] | None = None,
                 start_from: str | os.PathLike | None = None) -> RunResult:
    """Train ``schedule`` from seed ``seed``; resume from ``resume_path`` if it holds a matching
    checkpoint, and keep it up to date. Returns the model, per-phase records and the log.

    ``monitor`` (e.g. :class:`pipeline.nav.quality.Monitor`) measures the network before training
    and at ``cfg.monitor.points`` evenly spaced points of every phase's budget (the last at its
    end); its time is not counted as training time. With a monitor, a phase's ``final_*`` keys
    come from its last measurement: ``final_episode_length`` (mean length on the training
    targets), ``final_length_ratio``, ``final_success``, ``final_accuracy`` (BC accuracy on the
    training samples) and ``final_heldout_accuracy`` (on the unseen targets' samples).

    ``on_record`` and ``on_quality`` see every log record and every measurement as it is made (a
    resumed run first replays the ones its checkpoint holds), e.g. to write a live training log.

    ``start_from``: the end state (:func:`write_end_state`) of a run of another schedule whose
    phases are the first phases of this one; training continues after them. A file written for
    other phases, config, seed, inputs or code is refused in one line naming it. A matching
    resume checkpoint, being further along, is preferred to it."""
    from pipeline.common.progress import bar as tqdm

    gen = torch.Generator().manual_seed(int(seed))
    rng = np.random.default_rng(int(seed))
    model = SiameseActorCritic(scenes.feature_dim, scenes.names, cfg.hidden, generator=gen)
    model.matmul_dtype = matmul_dtype_of(cfg.matmul_dtype)
    inputs = _run_inputs(cfg, seed, scenes, bc_data)  # digested once, for the resume and the prefix hashes
    chash = config_hash(schedule, inputs)
    resume_path = Path(resume_path) if resume_path is not None else None
    ck: dict[str, Any] | None = None
    if resume_path is not None and resume_path.exists():
        loaded = read_checkpoint(resume_path)
        if loaded is not None and loaded.get("config_hash") == chash:
            ck = loaded
        elif loaded is not None:
            print(f"note: {resume_path} was written for other inputs, configuration or code; starting afresh")
    resumed = ck is not None
    continued_from = None
    if ck is None and start_from is not None:
        ck = read_start_state(Path(start_from), schedule, inputs, monitor is not None)
        continued_from = str(start_from)
    history: list[dict[str, Any]] = ck["history"] if ck else []
    quality: list[dict[str, Any]] = ck.get("quality", []) if ck else []
    seconds_done = ck.get("seconds_done", 0.0) if ck else 0.0  # training seconds of finished phases
    points = cfg.monitor.points if monitor is not None else 0
    phase_records: list[dict[str, Any]] = ck["phases"] if ck else []
    start_phase = ck["phase_index"] if ck else 0
    global_frames = ck["global_frames"] if ck else 0
    total_updates = 0

    def measure(pi: int, algorithm: str, seconds: float) -> None:
        quality.append({"frames": global_frames, "seconds": round(seconds, 3), "phase": pi, "algorithm": algorithm,
                        **monitor(model)})
        if on_quality:
            on_quality(quality[-1])
    if ck:
        model.load_state_dict(ck["model"])
        for rec in history if on_record else ():
            on_record(rec)
        for rec in quality if on_quality else ():
            on_quality(rec)
    if points and not quality:
        measure(0, schedule.phases[0].algorithm, 0.0)

    def snapshot(phase_state: dict[str, Any] | None, next_phase: int) -> dict[str, Any]:
        return {"config_hash": chash, "phase_index": next_phase, "phase_state": phase_state,
                "model": model.state_dict(), "torch_generator": gen.get_state(),
                "numpy_generator": rng.bit_generator.state, "history": history, "phases": phase_records,
                "global_frames": global_frames, "quality": quality, "seconds_done": seconds_done}

    for pi in range(start_phase, len(schedule.phases)):
        phase = schedule.phases[pi]
        if ck is not None and ck["phase_index"] == pi:
            gen.set_state(ck["torch_generator"])
            rng.bit_generator.state = ck["numpy_generator"]
        algo = ALGORITHMS[phase.algorithm]
        trainer: Trainer = algo.make(model, scenes, bc_data, cfg, gen, rng)
        algo_cfg = getattr(cfg, algo.config)
        lr0 = phase.lr if phase.lr is not None else algo_cfg.lr
        anneal = algo_cfg.anneal_lr
        frames = updates = 0
        seconds_before = 0.0
        buf: list[dict[str, Any]] = []
        if ck is not None and ck["phase_index"] == pi and ck.get("phase_state"):
            # Mid-phase: the agents' resets above drew from the generator; restore it again.
            ps = ck["phase_state"]
            trainer.load_state_dict(ps["trainer"])
            frames, updates, seconds_before, buf = ps["frames"], ps["updates"], ps["seconds"], ps["buffer"]
            gen.set_state(ck["torch_generator"])
            rng.bit_generator.state = ck["numpy_generator"]
        ck = None
        t0 = time.perf_counter()
        last_ck = t0
        probe_s = 0.0  # monitoring time inside this phase, not training time
        bar = tqdm(total=phase.frames, initial=frames, unit="frame", unit_scale=True, dynamic_ncols=True,
                   desc=f"{schedule.name} s{seed} {pi + 1}/{len(schedule.phases)} {phase.algorithm}",
                   disable=not cfg.progress)

        def elapsed() -> float:
            return seconds_before + time.perf_counter() - t0 - probe_s

        def progress() -> float:
            return frames / phase.frames if phase.frames is not None else elapsed() / phase.seconds

        next_point = int(progress() * points) + 1 if points else 0

        def done() -> bool:
            return frames >= phase.frames if phase.frames is not None else elapsed() >= phase.seconds

        while not done():
            if anneal:
                lr = (linear_lr(lr0, frames, phase.frames) if phase.frames is not None
                      else linear_lr(lr0, elapsed(), phase.seconds))
            else:
                lr = lr0
            stats = trainer.update(lr)
            if updates == 0:
                check_update(phase.algorithm, stats)
            frames += stats["frames"]
            global_frames += stats["frames"]
            updates += 1
            total_updates += 1
            bar.update(stats["frames"])
            buf.append(stats)
            if len(buf) >= cfg.log_every_updates or done():
                rec = {"frames": global_frames, "phase": pi, "algorithm": phase.algorithm, "updates": updates,
                       "seconds": round(elapsed(), 3), **_aggregate(buf, phase.algorithm)}
                history.append(rec)
                buf = []
                bar.set_postfix({k: f"{rec[k]:.3g}" for k in ("loss", "episode_length", "accuracy") if k in rec})
                if on_record:
                    on_record(rec)
            if points and (done() or progress() >= next_point / points):
                tp = time.perf_counter()
                measure(pi, phase.algorithm, seconds_done + elapsed())
                probe_s += time.perf_counter() - tp
                next_point = min(int(progress() * points) + 1, points)
            now = time.perf_counter()
            due = (cfg.checkpoint_every_updates and updates % cfg.checkpoint_every_updates == 0) or \
                (now - last_ck >= cfg.checkpoint_every_s)
            if resume_path is not None and due and not done():
                write_checkpoint(resume_path, snapshot({"trainer": trainer.state_dict(), "frames": frames, "updates": updates,
                                             "seconds": elapsed(), "buffer": buf}, pi))
                last_ck = time.perf_counter()
            if interrupt_after_updates is not None and total_updates >= interrupt_after_updates:
                bar.close()
                raise Interrupted(f"interrupted after {total_updates} updates")
        bar.close()
        # Where the phase ended: the last logged BC accuracy / loss, or DRL training episodes.
        last = next((h for h in reversed(history) if h["phase"] == pi), {})
        final = {f"final_{k}": last[k] for k in ("accuracy", "loss", "episode_length", "success") if k in last}
        if points:
            q = quality[-1]
            final.update({f"final_{name}": q[key] for name, key in (
                ("episode_length", "train/length"), ("length_ratio", "train/ratio"), ("success", "train/success"),
                ("unseen_length_ratio", "unseen/ratio"), ("accuracy", "bc_train/accuracy"),
                ("heldout_accuracy", "bc_heldout/accuracy")) if key in q})
        seconds_done += elapsed()
        phase_records.append({"phase": pi, "algorithm": phase.algorithm, "budget_frames": phase.frames,
                              "budget_seconds": phase.seconds, "lr": lr0, "frames": frames, "updates": updates,
                              "wall_seconds": round(elapsed(), 3), "end_frames": global_frames,
                              "resumed": resumed, **final})
        if resume_path is not None:
            write_checkpoint(resume_path, snapshot(None, pi + 1))
    n = len(schedule.phases)
    end_state = {**snapshot(None, n), "prefix_hash": prefix_hash(schedule, n, inputs, monitor is not None)}
    return RunResult(model=model, phases=phase_records, history=history, resumed=resumed, quality=quality,
                     end_state=end_state, continued_from=continued_from)


def read_start_state(path: Path, schedule: Schedule, inputs: dict[str, Any], monitored: bool) -> dict[str, Any]:
    """The end state in ``path`` if it was written after the first phases of ``schedule`` with the
    same :func:`_run_inputs` (config, seed, scene data, BC samples, code) and monitoring; otherwise
    one :class:`InputError` naming it."""
    from pipeline.common.errors import InputError

    if not path.is_file():
        raise InputError(f"{path}: no such end state (train the prefix schedule first)")
    state = read_checkpoint(path)
    if state is None or "prefix_hash" not in state:
        raise InputError(f"{path}: not the end state of a training run (written by write_end_state)")
    k = int(state["phase_index"])
    if not 0 < k <= len(schedule.phases) or \
            state["prefix_hash"] != prefix_hash(schedule, k, inputs, monitored):
        raise InputError(f"{path}: written after {k} phases that are not the first {k} of schedule "
                         f"{schedule.name!r} with this config, seed {inputs['seed']}, inputs and code; train from "
                         f"scratch or from the end state of a schedule its phases begin with")
    return state
