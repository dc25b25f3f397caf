"""IL at every training state: which BC minibatch and learning rate reach quality on unseen targets soonest.

  python benchmarks/bc_sweep.py --out /tmp/bc_sweep                   # the variants in VARIANTS, one at a time
  python benchmarks/bc_sweep.py --out /tmp/bc_sweep b1024 b512        # some of them
  python benchmarks/bc_sweep.py --out /tmp/bc_sweep_s1 --seed 1 base b1024   # on split 1
  python benchmarks/bc_sweep.py --out /tmp/bc_sweep --table           # only print the table of what is there

Every variant is one rung of the coverage ladder: a schedule trained with every non-evaluation state
as a training target, through the coverage stage's own code (``python -m pipeline.stages.coverage``,
so the BC samples, the training loop and the evaluation are the pipeline's), with params composed
from ``conf/`` plus the variant's overrides, and scored on split ``--seed``'s unseen targets (100
starts each, the evaluation cap, stochastic policy). Needs the checkout's ``data/scenes``,
``data/experts`` and ``data/splits/seed<k>`` (``dvc repro splits experts`` builds them). Writes
``<out>/<variant>/`` (the stage's files and the params it ran with) and prints one table: success
at the cap and within 500 steps, mean steps (a failure counts the cap), SPL, the share of (scene,
target) pairs whose median over starts is within 2x the shortest path, held-out BC accuracy (the
expert's actions on samples of the unseen targets), training seconds. Variants run one after
another, so their seconds are comparable on one machine; nothing else should run beside it.

The ``-even`` variants train with :func:`even_scene_round` as BC's minibatch plan (every scene the
same number of optimiser steps), a candidate plan measured here (it did not earn a place in BC). The ``-loc``,
``-locall``, ``-nbr`` and ``-step`` variants add one of :func:`auxiliary_bc`'s losses on the target embedding
to BC's (:data:`AUXILIARY`; measured here, none adopted).
``benchmarks/temper_probe.py`` re-scores any variant's network (tempered policy, training targets);
``benchmarks/place_probe.py`` reads where it puts each unseen target.

Not a test. The numbers it gave: ``benchmarks/bc_sweep.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

VARIANTS: dict[str, tuple[str, list[str]]] = {
    "base": ("il1", []),
    "lr3e-3": ("il1", ["train.bc.lr=3e-3"]),
    "lr1e-2": ("il1", ["train.bc.lr=1e-2"]),
    "b2048": ("il1", ["train.bc.batch_size=2048"]),
    "b1024": ("il1", ["train.bc.batch_size=1024"]),
    "b512": ("il1", ["train.bc.batch_size=512"]),
    "il2-b1024": ("il2", ["train.bc.batch_size=1024"]),
    "il2-b512": ("il2", ["train.bc.batch_size=512"]),
    "dagger1": ("dagger1", []),
    "dagger1-b1024": ("dagger1", ["train.dagger.batch_size=1024"]),
    "il1_drl1-b1024": ("il1_drl1", ["train.bc.batch_size=1024"]),
    "il1_drl1-b1024-progress": ("il1_drl1", ["train.bc.batch_size=1024", "train.env.progress_reward=0.1"]),
    "b1024-even": ("il1", ["train.bc.batch_size=1024"]),
    "il2-b1024-even": ("il2", ["train.bc.batch_size=1024"]),
    "il4-b1024": ("il2", ["train.bc.batch_size=1024", "train.samples_per_unit=6000000"]),
    "b1024-h1024": ("il1", ["train.bc.batch_size=1024", "train.hidden=1024"]),
    "il4-b512": ("il2", ["train.bc.batch_size=512", "train.samples_per_unit=6000000"]),
    "b1024-loc1": ("il1", ["train.bc.batch_size=1024"]),
    "b1024-loc01": ("il1", ["train.bc.batch_size=1024"]),
    "il2-b1024-loc1": ("il2", ["train.bc.batch_size=1024"]),
    "il2-b1024-loc01": ("il2", ["train.bc.batch_size=1024"]),
    "b1024-locall1": ("il1", ["train.bc.batch_size=1024"]),
    "b1024-locall01": ("il1", ["train.bc.batch_size=1024"]),
    "b1024-nbr01": ("il1", ["train.bc.batch_size=1024"]),
    "b1024-nbr1": ("il1", ["train.bc.batch_size=1024"]),
    "il2-b1024-nbr01": ("il2", ["train.bc.batch_size=1024"]),
    "il2-b1024-even-nbr01": ("il2", ["train.bc.batch_size=1024"]),
    "b1024-loc01-nbr01": ("il1", ["train.bc.batch_size=1024"]),
    "b1024-step1": ("il1", ["train.bc.batch_size=1024"]),
    "drl1-u03": ("drl1", ["train.frames_per_unit=6451200"]),
    "il1_drl1-u03": ("il1_drl1", ["train.frames_per_unit=6451200"]),
    "il1_drl1-u06": ("il1_drl1", ["train.frames_per_unit=12902400"]),
}
"""name -> (schedule, overrides of the composed config)"""

EVEN_SCENES = {"b1024-even", "il2-b1024-even", "il2-b1024-even-nbr01"}
"""variants trained with :func:`even_scene_round` in place of BC's epoch plan: a candidate tried here
rather than in ``pipeline/nav/algorithms/bc.py`` (that file is code every committed training stage
depends on); measured on two splits, it did not earn a place there (``bc_sweep.md``)"""


AUXILIARY = {
    "b1024-loc1": ("place", 1.0), "b1024-loc01": ("place", 0.1),
    "il2-b1024-loc1": ("place", 1.0), "il2-b1024-loc01": ("place", 0.1),
    "b1024-locall1": ("place-every", 1.0), "b1024-locall01": ("place-every", 0.1),
    "b1024-nbr01": ("neighbour", 0.1), "b1024-nbr1": ("neighbour", 1.0),
    "il2-b1024-nbr01": ("neighbour", 0.1),
    "il2-b1024-even-nbr01": ("neighbour", 0.1),
    "b1024-loc01-nbr01": ("place+neighbour", 0.1),
    "b1024-step1": ("neighbour-step", 1.0),
}
"""variants trained with :func:`auxiliary_bc`: name -> (the auxiliary loss, its weight beside BC's
loss). Candidates tried here, as ``even_scene_round``:

- ``place`` (the ``-loc`` variants): a per-scene linear read-out of the siamese embedding of the
  views the agent stands in, regressed on their place, the *training* targets' states only;
- ``place-every`` (``-locall``): the same at every state, the evaluation targets' states included
  (their pose, never as goals: more than the study gives its agent; a test of the mechanism);
- ``neighbour`` (``-nbr``): no pose at all; the embedding of a view the agent stands in is pulled
  toward the embedding of the view one move away (a random unblocked action: a step or a turn)
  and away from the other such pairs of the minibatch (InfoNCE): what an agent that moves sees;
- ``neighbour-step`` (``-step``): the same with the move drawn from forward and backward only, so
  that the pairs keep their heading (a turn's pair asks the embedding to forget it, which the
  policy needs); a state with both blocked is left out;
- ``place+neighbour``: the sum of the two, each at the weight."""

NEIGHBOUR_TEMPERATURE = 0.1
"""the InfoNCE temperature of the ``neighbour`` loss (cosine similarities / this)"""


def auxiliary_bc(kind: str, weight: float) -> None:
    """Give BC an auxiliary loss on the siamese embedding (patches :class:`~pipeline.nav.algorithms.bc.BC`).

    The siamese layer embeds a target view g as ``relu(sum_k W_k f_g + b)``, which is exactly its
    embedding of the history "standing at g" (the current form's history, g four times). Each
    minibatch's current states (the newest frame of every history) are embedded that way and the
    loss of ``kind`` (:data:`AUXILIARY`) on them, times ``weight``, is added to BC's:

    - ``place`` / ``place-every``: a per-scene linear layer reads from the embedding the state's
      place (its location, centred and divided by the scene's spread, and its heading as
      (cos, sin)); the loss is the mean squared error of those 4 numbers. ``place`` labels only the
      training targets' states (the evaluation targets' views are BC observations, but get no
      label, so nothing is learnt of their places but what carries over from the views around
      them); ``place-every`` labels every state, as a simulator that reports where the agent
      stands would.
    - ``neighbour``: for each state, one move (a random unblocked action, from a generator of its
      own) gives a neighbour; with both embeddings normalised, the state's similarity to its own
      neighbour is scored against its similarity to the other states' neighbours (cross-entropy
      over the minibatch's pairs, temperature :data:`NEIGHBOUR_TEMPERATURE`). A turn's view is a
      new picture of the same place, so views of one place are pulled together without telling the
      network where any place is.
    - ``neighbour-step``: the same with the move drawn from forward and backward only (a state with
      both blocked is left out), so that a pair keeps its heading; ``place+neighbour``: the sum of
      ``place`` and ``neighbour``.

    The idea: an unseen target 1 step from a training target looks unlike it, so the policy walks
    to the look-alike instead; if the target's embedding carries where the view was taken, the
    target is nearer its place's training targets in what the fusion layer reads. The read-out
    heads train with BC's optimiser; they are not saved with the model (the policy never reads
    them)."""
    import torch
    from torch import nn

    from pipeline.common.layout import scene_file
    from pipeline.nav.algorithms import bc as bcmod
    from pipeline.nav.model import uniform_linear
    from pipeline.nav.optim import make_optimizer, optimizer_step
    from pipeline.scenes.contract import read_scene

    known = {"place", "place-every", "neighbour", "neighbour-step", "place+neighbour"}
    if kind not in known:
        raise ValueError(f"auxiliary loss {kind!r}: expected one of {', '.join(sorted(known))}")
    kinds = kind.split("+")
    base_init = bcmod.BC.__init__

    def __init__(self, model, scenes, data, cfg, rng) -> None:
        base_init(self, model, scenes, data, cfg, rng)
        self.aux_heads = nn.ModuleList()
        if any(k.startswith("place") for k in kinds):
            places, labelled = [], []
            for nav in scenes.scenes:
                sc = read_scene(scene_file(nav.name, ROOT), load_observation=False, check_distances=False)
                loc = sc.location.astype(np.float64)
                loc = (loc - loc.mean(0)) / max(float(loc.std()), 1e-6)
                theta = np.deg2rad(sc.rotation.astype(np.float64))
                places.append(np.column_stack([loc, np.cos(theta), np.sin(theta)]))
                mask = np.zeros(sc.num_states, bool)
                mask[nav.train_targets] = True
                labelled.append(mask | (kind == "place-every"))
            self.place = torch.from_numpy(np.concatenate(places)).float()
            self.labelled = torch.from_numpy(np.concatenate(labelled))
            with torch.random.fork_rng(devices=[]):  # BC's own generator draws nothing for the new heads
                torch.manual_seed(20261225)
                self.aux_heads = nn.ModuleList(uniform_linear(model.hidden, 4) for _ in scenes.names)
        self.move_rng = torch.Generator().manual_seed(20261225)
        self.aux_params = [*model.parameters(), *self.aux_heads.parameters()]
        self.opt = make_optimizer(self.aux_params, cfg.optimizer, cfg.rmsprop, 1e-8, "train.bc")
        self.aux_log = []

    def embed(self, m, states):
        w = m.siamese.weight.view(m.hidden, -1, m.feature_dim).sum(1)
        return torch.relu(self.scenes.features.index_select(0, states) @ w.t() + m.siamese.bias)

    def aux_loss(self, m, scene: int, here) -> torch.Tensor:
        return sum(one_loss(self, m, scene, here, k) for k in kinds)

    def one_loss(self, m, scene: int, here, kind: str) -> torch.Tensor:
        if kind.startswith("neighbour"):
            free = ~self.scenes.blocked[here]  # (B, 4); a turn is never blocked
            if kind == "neighbour-step":
                free[:, 1:3] = False  # forward (0) and backward (3) only
                here, free = here[free.any(1)], free[free.any(1)]
            pick = torch.multinomial(free.float(), 1, generator=self.move_rng).squeeze(1)
            there = self.scenes.succ[here, pick]
            a = nn.functional.normalize(embed(self, m, here).float(), dim=1)
            b = nn.functional.normalize(embed(self, m, there).float(), dim=1)
            logits = a @ b.t() / NEIGHBOUR_TEMPERATURE
            return nn.functional.cross_entropy(logits, torch.arange(len(here)))
        here = here[self.labelled[here]]
        pred = self.aux_heads[scene](embed(self, m, here))
        return nn.functional.mse_loss(pred.float(), self.place[here])

    def update(self, lr: float) -> dict:
        if self.pos >= len(self.plan):
            self._new_epoch()
        scene, start, stop = (int(x) for x in self.plan[self.pos])
        self.pos += 1
        idx = torch.from_numpy(self.perms[scene][start:stop])
        hist, tgt, opt = self.hist[scene][idx], self.target[scene][idx], self.optimal[scene][idx]
        m = self.model
        with m.precision():
            logits, _ = m.heads[scene](m.trunk_sparse(self.scenes.features, hist, tgt))
            aux = aux_loss(self, m, scene, torch.unique(hist[:, -1]))
        logits = logits.float()
        bc_loss = bcmod.optimal_set_loss(logits, opt)
        loss = bc_loss + weight * aux
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        if self.cfg.grad_clip_norm > 0:
            torch.nn.utils.clip_grad_norm_(self.aux_params, self.cfg.grad_clip_norm)
        optimizer_step(self.opt, lr)
        self.aux_log.append(float(aux.detach()))
        if len(self.aux_log) == 250:
            print(f"{kind} loss, mean of 250 updates: {np.mean(self.aux_log):.4f}", file=sys.stderr, flush=True)
            self.aux_log = []
        acc = float(opt.gather(1, logits.argmax(1, keepdim=True)).float().mean())
        return {"frames": stop - start, "loss": float(bc_loss.detach()), "accuracy": acc, "lr": lr, "epoch": self.epoch}

    bcmod.BC.__init__, bcmod.BC.update = __init__, update


def even_scene_round(self) -> None:
    """BC's minibatch plan with every scene given the same number of optimiser steps.

    BC's own plan (``BC._new_epoch``) visits every sample once an epoch, so a scene's share of the
    steps is its share of the samples: with every state a training target, bathroom_02 holds 3.3 %
    of the 1.9M samples and living_room_03 41.4 %, and the three smallest scenes' heads get about
    100, 170 and 290 of a 2,935-step unit. Here one "epoch" is one round: the next minibatch of every scene, in a shuffled scene
    order; each scene walks its own shuffled samples and is reshuffled when they run out, so a small
    scene's samples are reused and a large scene's are not all seen within a unit. (Resume
    checkpoints do not keep the per-scene positions: a benchmark run is not resumed.)"""
    b = self.cfg.batch_size
    if not self.perms:
        self.perms = [self.rng.permutation(len(t)) for t in self.target]
        self._cursor = [0] * len(self.perms)
    rows = []
    for i in self.rng.permutation(len(self.perms)):
        if self._cursor[i] >= len(self.perms[i]):
            self.perms[i] = self.rng.permutation(len(self.perms[i]))
            self._cursor[i] = 0
        start = self._cursor[i]
        stop = min(start + b, len(self.perms[i]))
        rows.append((int(i), start, stop))
        self._cursor[i] = stop
    self.plan = np.array(rows, np.int64).reshape(-1, 3)
    self.pos = 0
    self.epoch += 1


def run_stage(dest: Path, schedule: str, overrides: list[str], seed: int, runner: list[str] | None = None) -> None:
    """Train and score ``schedule`` at the rung of every state of split ``seed`` through the coverage
    stage (``runner``: the interpreter arguments that run it; default ``-m pipeline.stages.coverage``),
    with params composed from ``conf/`` plus ``overrides``; the stage's files, the params and the
    wall seconds go to ``dest``."""
    from pipeline.config import compose, dump
    from pipeline.nav.coverage import rung_dir

    params = compose([f"coverage.seeds=[{seed}]", "coverage.rungs=[null]", f"coverage.schedules=[{schedule}]",
                      *overrides])
    shutil.rmtree(dest, ignore_errors=True)
    dest.parent.mkdir(parents=True, exist_ok=True)
    params_file = dest.parent / f"{dest.name}.params.yaml"
    params_file.write_text(dump(params))
    t0 = time.perf_counter()
    stage = ["--seed", str(seed), "--rung", "None", "--schedule", schedule, "--params", str(params_file)]
    subprocess.run([sys.executable, *(runner or ["-m", "pipeline.stages.coverage"]), *stage], cwd=ROOT, check=True,
                   env={**os.environ, "PYGLET_HEADLESS": "true"})
    shutil.copytree(rung_dir(seed, "None", schedule, ROOT), dest)
    params_file.rename(dest / "params.yaml")
    (dest / "wall_seconds.txt").write_text(f"{time.perf_counter() - t0:.1f}\n")


def run_variant(name: str, seed: int, out: Path) -> None:
    schedule, overrides = VARIANTS[name]
    here = str(Path(__file__).resolve())
    if name in AUXILIARY:
        runner = [here, "--stage-auxiliary", *map(str, AUXILIARY[name]), str(name in EVEN_SCENES)]
    elif name in EVEN_SCENES:
        runner = [here, "--stage-even-scenes"]
    else:
        runner = None  # the coverage stage as it is
    run_stage(out / name, schedule, overrides, seed, runner)


def summary_row(run_dir: Path) -> dict:
    """One stage output's row: success at the cap and within the short cap, mean steps, SPL, pairs
    within 2x, held-out BC accuracy, updates and training seconds."""
    import pandas as pd

    from pipeline.common.params import get, load_params
    from pipeline.nav.ladder import ladder_table

    summary = json.loads((run_dir / "summary.json").read_text())
    params = load_params(run_dir / "params.yaml")
    short_cap = int(get(params, "coverage.short_cap"))
    records = pd.read_csv(run_dir / "episodes.csv")  # a failure's steps are the cap
    t = ladder_table(records, cap=int(get(params, "evaluation.max_steps")), short_cap=short_cap).iloc[0]
    return {
        "schedule": summary["schedule"],
        "success": f"{100 * t['success']:.1f} %", f"within {short_cap}": f"{100 * t[f'within {short_cap}']:.1f} %",
        "mean steps": f"{records['steps'].mean():,.0f}",
        "SPL": f"{t['SPL']:.3f}", "pairs <= 2x": f"{100 * t['pairs <= 2x']:.1f} %",
        "held-out BC acc": f"{100 * np.mean(list(summary['heldout_accuracy'].values())):.1f} %",
        "updates": sum(int(p["updates"]) for p in summary["phases"]),
        "train s": summary["train_seconds"],
    }


def table(out: Path, names: list[str]) -> str:
    import pandas as pd

    rows = []
    for name in names:
        if not (out / name / "summary.json").exists():
            continue
        row = summary_row(out / name)
        overrides = (" ".join(VARIANTS[name][1]) or "(default)") + (", every scene the same steps" if name in EVEN_SCENES else "")
        if name in AUXILIARY:
            overrides += ", {} loss x {}".format(*AUXILIARY[name])
        rows.append({"variant": name, "schedule": row.pop("schedule"), "overrides": overrides, **row})
    return pd.DataFrame(rows).to_markdown(index=False)


def sweep_args(doc: str, variants, argv: list[str]) -> tuple[argparse.Namespace, list[str]]:
    """A sweep's command line: variant names (default: every one of ``variants``), ``--out``,
    ``--seed``, ``--table``; an unknown name is refused with the known ones."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("variants", nargs="*", help=f"which of {', '.join(variants)} (default: all)")
    ap.add_argument("--out", type=Path, required=True, help="where each variant's files go")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--table", action="store_true", help="only print the table(s) of the variants already in --out")
    args = ap.parse_args(argv)
    names = args.variants or list(variants)
    unknown = [n for n in names if n not in variants]
    if unknown:
        ap.error(f"unknown variant(s) {', '.join(unknown)}; known: {', '.join(variants)}")
    return args, names


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--stage-even-scenes"]:  # the coverage stage, with even_scene_round as BC's plan
        import pipeline.stages.coverage as coverage
        from pipeline.nav.algorithms.bc import BC

        BC._new_epoch = even_scene_round
        return coverage.main(argv[1:])
    if argv[:1] == ["--stage-auxiliary"]:  # the coverage stage, with auxiliary_bc's loss added to BC's
        import pipeline.stages.coverage as coverage

        auxiliary_bc(argv[1], float(argv[2]))
        if argv[3] == "True":  # and even_scene_round as BC's plan
            from pipeline.nav.algorithms.bc import BC

            BC._new_epoch = even_scene_round
        return coverage.main(argv[4:])
    args, names = sweep_args(__doc__, VARIANTS, argv)
    if not args.table:
        for name in names:
            run_variant(name, args.seed, args.out)
    print(table(args.out, names))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
