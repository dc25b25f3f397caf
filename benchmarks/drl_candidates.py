"""DRL at every training state with the study's sparse reward: two candidates that might make it learn.

  python benchmarks/drl_candidates.py --out /tmp/drl_cand                  # the variants in VARIANTS, one at a time
  python benchmarks/drl_candidates.py --out /tmp/drl_cand --seed 1 ramp50  # one of them, on split 1
  python benchmarks/drl_candidates.py --out /tmp/drl_cand --table          # only print the tables of what is there

With every non-evaluation state a training target, DRL 1 with the study's reward (+10 at the target,
-0.01 a step) barely learns its training targets: the training monitor's length over the shortest
path goes 41.9 -> 34.0 in one unit (the random walk: 42.0). And a DRL phase after IL erases the
imitation: IL 1 + DRL 1 ends at 58.8 % held-out BC accuracy from 86.3 % after its IL phase.

- **A start-distance curriculum** (``ramp``; as in jkulhanek's robot-visual-navigation). A reset
  draws the start uniformly among the states that reach the target, so an episode is about a
  thousand random steps before the first reward. Here, while the phase's frames are below ``ramp``
  times its budget, every reset keeps its target but draws its start uniformly among the states at
  most ``ceil(f * D)`` steps from it (``f``: the share of the ramp done, ``D``: the farthest state
  that reaches that target; at least 1 step). After the ramp, resets are the environment's own, so
  the last part of the phase trains on the study's distribution.
- **A critic warm-up** (``critic``). A DRL phase that continues an IL phase starts with a fresh
  critic, so its first advantages are noise and the policy gradient moves an imitating policy at
  random. Here the first ``critic`` updates of each DRL phase train only the scene heads' value
  layers, then the phase goes on as usual. It also starts a fresh RMSProp whose square averages
  are 0 and are not bias-corrected, so a parameter's first steps are up to 10x the learning rate
  (decay 0.99: the first step divides by 0.1 |g|); with ``stats`` the other parameters' gradients
  feed those averages during the warm-up while their moves are undone.

The reward is the study's throughout. ``il1_drl1-b1024-entropy0``, ``-lr1e-4`` and ``-lr3e-4`` are no patches, only
overrides of existing keys (``train.drl.entropy_beta``, ``train.drl.lr``), run here for their monitor curves.

Every variant is the coverage stage's rung of every state (``benchmarks/bc_sweep.py`` runs the stage
the same way), patched in the stage's process by :func:`curriculum_reset` or :func:`critic_warmup`,
so the training loop, the evaluation and the files are the pipeline's. The train stage's monitor is added
(the same probes: training targets, unseen targets to 500 steps, BC accuracy) and its measurements
are written to ``quality.jsonl``, so the curves compare with the committed run's DRL 1
(``reports/learning_curves.csv``: DRL 1 41.9 -> 34.0 on seed 0, 39.8 -> 34.2 on seed 1). Prints the
unseen-target table (as ``bc_sweep.py``) and the training-target curve: the monitor's mean and
worst scene at each point, and the first point with every scene <= 2x (the DRL goal).

Both are candidates measured here, not in ``pipeline/nav/env.py`` or ``a2c.py`` (files every committed
training stage depends on). Not a test. The numbers it gave: ``benchmarks/drl_sweep.md``.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.bc_sweep import run_stage, summary_row, sweep_args  # noqa: E402

VARIANTS: dict[str, tuple[str, list[str], dict[str, float]]] = {
    "ramp50": ("drl1", [], {"ramp": 0.5}),
    "ramp25": ("drl1", [], {"ramp": 0.25}),
    "il1_drl1-b1024-critic200": ("il1_drl1", ["train.bc.batch_size=1024"], {"critic": 200}),
    "il1_drl1-b1024-critic200-stats": ("il1_drl1", ["train.bc.batch_size=1024"], {"critic": 200, "stats": True}),
    "il1_drl1-b1024-entropy0": ("il1_drl1", ["train.bc.batch_size=1024", "train.drl.entropy_beta=0"], {}),
    "il1_drl1-b1024-lr1e-4": ("il1_drl1", ["train.bc.batch_size=1024", "train.drl.lr=1e-4"], {}),
    "il1_drl1-b1024-lr3e-4": ("il1_drl1", ["train.bc.batch_size=1024", "train.drl.lr=3e-4"], {}),
}
"""name -> (schedule, overrides of the composed config, the patches: ``ramp``, the curriculum's ramp as a
share of a phase's frames; ``critic``, the critic-only updates at the start of each DRL phase; ``stats``,
whether the other parameters' gradients warm the optimizer's statistics meanwhile)"""


def curriculum_reset(ramp_frames: float):
    """A replacement for ``NavEnv._reset`` that, until ``ramp_frames`` frames of the env's own stepping,
    redraws each reset's start among the states within ``ceil(f * D)`` steps of its target (``f``:
    the share of the ramp done; ``D``: that target's farthest reaching state), with the env's generator."""
    import torch

    from pipeline.nav.env import NavEnv

    original = NavEnv._reset

    def reset(self, idx: torch.Tensor) -> None:
        original(self, idx)
        f = getattr(self, "_curriculum_steps", 0) * self.num_envs / ramp_frames
        if idx.numel() == 0 or f >= 1.0:
            return
        ss = self.scenes
        dist = ss.pair_dist[self.pair[idx]]  # (n, Nmax), -1 where unreachable or padding
        limit = torch.clamp(torch.ceil(f * dist.max(dim=1).values.double()).long(), min=1)
        far = self.start_dist[idx] > limit
        if not bool(far.any()):
            return
        sel = idx[far]
        ok = ((dist[far] > 0) & (dist[far] <= limit[far, None])).double()
        start = torch.multinomial(ok, 1, generator=self.gen).squeeze(1)
        g = start + ss.offsets[self.scene[sel]]
        self.start_dist[sel] = ss.pair_dist[self.pair[sel], start].long()
        self.state[sel] = g
        self.history[sel] = g[:, None].expand(-1, self.history.shape[1])

    original_step = NavEnv.step

    def step(self, action: torch.Tensor):
        self._curriculum_steps = getattr(self, "_curriculum_steps", 0) + 1
        return original_step(self, action)

    return reset, step


def critic_warmup(updates: int, stats: bool):
    """Replacements for ``a2c``'s ``clip_gradients`` and ``optimizer_step`` and for ``A2C.__init__``:
    for the first ``updates`` steps of each DRL optimizer only the scene heads' value layers move.
    Without ``stats`` every other gradient is set to None before clipping (the optimizer skips
    those parameters, so their RMSProp square averages stay at their initial 0); with ``stats``
    the other gradients are clipped and fed to the optimizer as usual, and their moves are undone
    after the step, so their square averages are warm when the policy starts to move."""
    import torch

    import pipeline.nav.algorithms.a2c as a2c

    clip, step, init = a2c.clip_gradients, a2c.optimizer_step, a2c.A2C.__init__
    done: dict[int, int] = {}  # id(optimizer) -> steps taken
    state: dict = {"opt": None, "value": set(), "others": []}

    def warming() -> bool:
        return state["opt"] is not None and done.get(id(state["opt"]), 0) < updates

    def clip_gradients(params, max_norm, mode):
        params = list(params)
        if warming() and not stats:
            for p in params:
                if id(p) not in state["value"]:
                    p.grad = None
        return clip(params, max_norm, mode)

    def optimizer_step(opt, lr):
        keep = [p.detach().clone() for p in state["others"]] if warming() and stats else None
        done[id(opt)] = done.get(id(opt), 0) + 1
        out = step(opt, lr)
        if keep is not None:
            with torch.no_grad():
                for p, k in zip(state["others"], keep):
                    p.copy_(k)
        return out

    def a2c_init(self, model, *args, **kw):
        init(self, model, *args, **kw)
        value = {id(p) for head in model.heads for p in head.value.parameters()}
        state.update(opt=self.opt, value=value, others=[p for p in model.parameters() if id(p) not in value])

    return clip_gradients, optimizer_step, a2c_init


def stage_main(argv: list[str]) -> int:
    """The coverage stage, with a variant's patches (a JSON object) and the train stage's monitor (``quality.jsonl``)."""
    import pipeline.stages.coverage as coverage
    from pipeline.common.params import get, load_params
    from pipeline.nav.env import NavEnv
    from pipeline.stages.train import build_monitor

    patches, log_path = json.loads(argv[0]), Path(argv[1])
    argv = argv[2:]
    params = load_params(argv[argv.index("--params") + 1])
    seed = int(argv[argv.index("--seed") + 1])
    if patches.get("ramp", 0) > 0:
        NavEnv._reset, NavEnv.step = curriculum_reset(patches["ramp"] * float(get(params, "train.frames_per_unit")))
    if patches.get("critic", 0) > 0:
        import pipeline.nav.algorithms.a2c as a2c

        a2c.clip_gradients, a2c.optimizer_step, a2c.A2C.__init__ = critic_warmup(int(patches["critic"]),
                                                                                  bool(patches.get("stats")))
    log_path.unlink(missing_ok=True)
    inner = coverage.run_schedule

    def with_monitor(schedule, train_set, bc_data, tcfg, seed_, **kw):
        monitor = build_monitor(train_set, bc_data, tcfg, ROOT / "data" / "splits" / f"seed{seed}", ROOT / "data" / "experts")

        def log(rec):
            with log_path.open("a") as fh:
                fh.write(json.dumps(rec) + "\n")

        return inner(schedule, train_set, bc_data, tcfg, seed_, monitor=monitor, on_quality=log, **kw)

    coverage.run_schedule = with_monitor
    return coverage.main(argv)


def curve(run_dir: Path) -> str:
    """The training-target curve of one variant: mean and worst scene at each monitor point."""
    import pandas as pd

    recs = [json.loads(line) for line in (run_dir / "quality.jsonl").read_text().splitlines()]
    rows, goal = [], None
    for r in recs:
        per_scene = {k.split("/")[-1]: v for k, v in r.items() if k.startswith("train/ratio/")}
        worst = max(per_scene, key=per_scene.get)
        rows.append({"frames": f"{r['frames']:,}", "train s": f"{r.get('seconds', math.nan):.0f}",
                     "training targets: mean (worst scene)": f"{r['train/ratio']:.2f} ({per_scene[worst]:.2f}, {worst})",
                     "unseen, cap 500: mean ratio": f"{r['unseen/ratio']:.2f}",
                     "BC acc train / held out": f"{100 * r.get('bc_train/accuracy', math.nan):.1f} / "
                                                f"{100 * r.get('bc_heldout/accuracy', math.nan):.1f} %"})
        if goal is None and max(per_scene.values()) <= 2.0:
            goal = rows[-1]["frames"]
    text = pd.DataFrame(rows).to_markdown(index=False)
    return text + "\n\n" + (f"every scene <= 2x first at {goal} frames" if goal else "no point with every scene <= 2x")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--stage-patched"]:
        return stage_main(argv[1:])
    import pandas as pd

    from pipeline.common.layout import resume_file
    from pipeline.nav.coverage import NAME

    args, names = sweep_args(__doc__, VARIANTS, argv)
    for name in names:
        schedule, overrides, patches = VARIANTS[name]
        if not args.table:
            # the resume checkpoint's hash knows the config, not these patches: never resume another variant
            resume_file(f"{NAME}-TNone-{schedule}", args.seed, ROOT).unlink(missing_ok=True)
            log = args.out / f"{name}.quality.jsonl"
            run_stage(args.out / name, schedule, overrides, args.seed,
                      [str(Path(__file__).resolve()), "--stage-patched", json.dumps(patches), str(log.resolve())])
            log.rename(args.out / name / "quality.jsonl")
    rows = [dict(variant=n, patches=json.dumps(VARIANTS[n][2]), **summary_row(args.out / n)) for n in names
            if (args.out / n / "summary.json").exists()]
    print(pd.DataFrame(rows).to_markdown(index=False))
    for n in names:
        if (args.out / n / "quality.jsonl").exists():
            print(f"\n{n}:\n\n{curve(args.out / n)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
