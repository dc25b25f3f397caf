"""Where do the failed trials of an unseen target spend their steps? Far look-alikes against a near miss.

  python benchmarks/attractor_probe.py /tmp/bc_sweep/il2-b1024                  # targets reached in < 50 % of trials
  python benchmarks/attractor_probe.py /tmp/bc_sweep/il2-b1024 --below 0.9 --tail 2000 --all-targets

Some unseen targets are missed from nearly every start by every network measured, and a flatter
policy does not reach them either (``benchmarks/temper_probe.py``). Two readings remain: the
network walks to a *far look-alike* (a place it takes for the target), or it gets *near* the
target but not into it. The trials say which: this re-runs a ``bc_sweep`` variant's unseen-target
trials exactly as its coverage stage did (the same starts, cap and generators; ``temper_probe.score``
at tau 1) with the evaluator's trace, and for each hard target looks at the last ``--tail`` steps of
its failed trials:

- the share of those steps spent within 1, 2-3, 4-7 and 8+ moves of the target;
- the states that hold the most of them: each one's distance to the target, its view's cosine with
  the target's view (EfficientNet features of crop 0, as the network sees them) and that cosine's
  rank among the scene's other states (1: the most similar view), and its share of the tail;
- the share of the tail on or next to the target's most similar views (``--top`` of them, by
  feature cosine) and on or next to its nearest states in the network's own target embedding (the
  siamese layer on the view four times);
- the training target whose policy is most like the policy toward this target: at every state of
  the scene (history: the state four times), the overlap (sum of minima) of the two action
  distributions, averaged over states; how far it is, and the tail by moves from it.

If the tail sits around a far training target whose policy the network applies, the network walks
to a look-alike of its own; if it sits a move or two from the target, it is a near miss.
``--all-targets`` prints every unseen target's best-matching training target and how far it is, so
the reached targets can be read beside the missed ones. Not a test. The numbers:
``benchmarks/bc_sweep.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.temper_probe import Run, score  # noqa: E402
from pipeline.scenes.lookalikes import cosines  # noqa: E402

BANDS = ((1, 1), (2, 3), (4, 7), (8, None))
"""moves from the target, inclusive; None: no upper end"""


def tail_counts(trace, trial_idx, tail: int, cap: int):
    """Visits to each state over the last ``tail`` steps of the trials ``trial_idx`` (failures, so
    they ran to ``cap``): a dict state -> count."""
    import numpy as np

    steps = np.stack(trace[cap - tail: cap])  # (tail, E): the state after each of those steps
    states, counts = np.unique(steps[:, trial_idx], return_counts=True)
    return dict(zip(states.tolist(), counts.tolist()))


def describe(run: Run, model, scene_name: str, target: int, trace, trials, tail: int, cap: int, top: int) -> list[str]:
    import numpy as np

    from pipeline.nav.evaluation import check_compatible
    from pipeline.scenes.graph import distances_to

    scene = run.scenes[scene_name]
    field = PolicyField(model, check_compatible(model, scene_name, scene.feature_dim), scene.features(0))
    dist = distances_to(scene.graph, np.array([target]))[0]  # moves from each state to the target
    cos = cosines(scene.features(0))[target]  # -inf at the target itself
    order = np.argsort(-cos)
    rank = np.empty_like(order)
    rank[order] = np.arange(1, len(order) + 1)  # 1: the most similar other view
    visits = tail_counts(trace, trials, tail, cap)
    total = sum(visits.values())
    lines = [f"### {scene_name} {target}: {len(trials)} failed trials, their last {tail:,} steps", ""]
    share = []
    for lo, hi in BANDS:
        n = sum(c for s, c in visits.items() if dist[s] >= lo and (hi is None or dist[s] <= hi))
        share.append(f"{lo}{'' if hi == lo else ('+' if hi is None else f'-{hi}')}: {100 * n / total:.1f} %")
    lines += ["moves from the target: " + ", ".join(share), "",
              "| state | moves to target | cosine with the target | rank of that cosine | share of the tail |",
              "|---|---|---|---|---|"]
    for s, c in sorted(visits.items(), key=lambda kv: -kv[1])[:8]:
        lines.append(f"| {s} | {dist[s]} | {cos[s]:.3f} | {rank[s]} | {100 * c / total:.1f} % |")
    alikes = [int(s) for s in order[:top]]
    lines += ["", f"its {top} most similar views: " + ", ".join(f"{s} (cos {cos[s]:.3f}, {dist[s]} moves)" for s in alikes),
              f"share of the tail on or one move from one of them: {100 * near_share(scene.graph, alikes, visits):.1f} %"]
    emb = cosines(field.embedding)[target]
    e_order = [int(s) for s in np.argsort(-emb)[:top]]
    lines += [f"its {top} nearest states in the network's own embedding of a target: "
              + ", ".join(f"{s} (cos {emb[s]:.3f}, view rank {rank[s]}, {dist[s]} moves)" for s in e_order),
              f"share of the tail on or one move from one of them: {100 * near_share(scene.graph, e_order, visits):.1f} %"]
    train = np.asarray(run.splits[scene_name].train_targets, np.int64)
    match = overlaps(field, target, train)
    best = int(np.argmax(match))
    best_t = int(train[best])
    d_best = distances_to(scene.graph, np.array([best_t]))[0]
    near_best = ", ".join(f"{lo}-{hi}: {100 * sum(c for s, c in visits.items() if lo <= d_best[s] <= hi) / total:.1f} %"
                          for lo, hi in ((0, 2), (3, 5), (6, 10)))
    lines += [f"the training target whose policy (every state, history the state four times) matches this target's "
              f"best: {best_t} ({100 * match[best]:.1f} % overlap of the action distributions; median over training "
              f"targets {100 * np.median(match):.1f} %), {dist[best_t]} moves from the target, view cosine {cos[best_t]:.3f} "
              f"(rank {rank[best_t]}); the tail by moves from it: {near_best}", ""]
    return lines


def near_share(graph, states, visits) -> float:
    """The share of ``visits`` on one of ``states`` or one move from one."""
    near = set(states)
    for s in states:
        near.update(int(n) for n in graph[s] if n >= 0)
    return sum(c for s, c in visits.items() if s in near) / sum(visits.values())


class PolicyField:
    """The policy of one scene head at every state (history: the state four times) for any target,
    from the network's own layers with the target-independent parts computed once (the same
    numbers as ``SiameseActorCritic.reference``, float rounding apart)."""

    def __init__(self, model, head: int, features) -> None:
        import torch

        from pipeline.nav.model import HISTORY

        with torch.no_grad():
            f = torch.from_numpy(features)
            h = torch.relu(model.siamese(f.repeat(1, HISTORY)))  # a state's view four times: history and target alike
            self.embedding = h.numpy()  # (N, H): how the network embeds each state as a target
            w, b = model.fusion.weight, model.fusion.bias
            half = h.shape[1]
            self.current = h @ w[:, :half].T + b  # (N, H): the history's half of the fusion layer
            self.target = h @ w[:, half:].T  # (N, H): each state's half as a target
        self.head = model.heads[head]

    def __call__(self, target: int):
        import torch

        with torch.no_grad():
            z = torch.relu(self.current + self.target[target])
            logits, _ = self.head(z)
            return torch.softmax(logits.float(), dim=1)


def overlaps(field: PolicyField, target: int, candidates):
    """For each candidate target t: the mean over the scene's states of the overlap (sum of minima)
    of the policy's action distributions toward ``target`` and toward t."""
    import numpy as np
    import torch

    p = field(target)
    return np.array([float(torch.minimum(p, field(int(t))).sum(1).mean()) for t in candidates])


def match_table(run: Run, model, success):
    """Every unseen target's best-matching training target (:func:`overlaps`), how far it is from
    the target, and the target's share of trials reached (``success``: (scene, target) -> share)."""
    import numpy as np
    import pandas as pd

    from pipeline.nav.evaluation import check_compatible
    from pipeline.scenes.graph import distances_to

    rows = []
    for name in run.names:
        scene, split = run.scenes[name], run.splits[name]
        field = PolicyField(model, check_compatible(model, name, scene.feature_dim), scene.features(0))
        train = np.asarray(split.train_targets, np.int64)
        for g in split.eval_targets:
            match = overlaps(field, int(g), train)
            best = int(train[np.argmax(match)])
            rows.append({"scene": name, "target": int(g), "reached": f"{100 * success[(name, int(g))]:.0f} %",
                         "best-matching training target": best,
                         "its moves from the target": int(distances_to(scene.graph, np.array([int(g)]))[0][best]),
                         "overlap": f"{100 * match.max():.1f} %", "median overlap": f"{100 * np.median(match):.1f} %"})
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> int:
    import numpy as np
    import torch

    from pipeline.common.params import get

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path, help="a bc_sweep variant directory (model.pt, splits/, summary.json, params.yaml)")
    ap.add_argument("--scenes", type=Path, default=ROOT / "data" / "scenes", help="the scene dumps it was trained on")
    ap.add_argument("--below", type=float, default=0.5, help="a target is hard when reached in under this share of its trials")
    ap.add_argument("--tail", type=int, default=5000, help="the last this many steps of each failed trial")
    ap.add_argument("--top", type=int, default=5, help="how many of the target's most similar views to list")
    ap.add_argument("--all-targets", action="store_true",
                    help="also print every unseen target's best-matching training target and how far it is")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args(argv)
    for f in ("model.pt", "summary.json", "params.yaml", "splits"):
        if not (args.run / f).exists():
            ap.error(f"{args.run / f}: not found (expected a bc_sweep variant directory)")
    torch.set_num_threads(args.threads)
    run = Run(args.run, args.scenes)
    cap = int(get(run.params, "evaluation.max_steps"))
    if not 0 < args.tail <= cap:
        ap.error(f"--tail {args.tail}: must be in 1..{cap} (the evaluation cap)")
    model = run.model(1.0)
    traces: dict = {}
    records = score(run, 1.0, traces)
    rate = records.groupby(["scene", "target"])["success"].mean()
    hard = rate[rate < args.below]
    print(f"{len(hard)} of {len(rate)} unseen targets reached in under {100 * args.below:.0f} % of their trials\n")
    for (scene_name, target), r in hard.items():
        rows = records.index[records["scene"] == scene_name]
        local = records.loc[rows].reset_index(drop=True)  # the scene's trials, in the trace's order
        failed = np.flatnonzero((local["target"] == target).to_numpy() & ~local["success"].to_numpy(bool))
        print("\n".join(describe(run, model, scene_name, int(target), traces[scene_name], failed, args.tail, cap, args.top)))
    if args.all_targets:
        table = match_table(run, model, rate)
        print(table.to_markdown(index=False))
        far = table["its moves from the target"]
        print(f"\nbest match within 2 moves of the target: {int((far <= 2).sum())} of {len(table)} targets")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
