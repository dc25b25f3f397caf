"""Seeded target splits: unseen evaluation targets, their start states, and training targets.

No training uses an evaluation target: BC samples and DRL episodes draw their targets from
``train_targets`` only, which never intersects ``eval_targets``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Iterable

import numpy as np

from pipeline.scenes.graph import distances_to


@dataclass(frozen=True)
class Split:
    scene: str
    seed: int
    train_targets: list[int]
    eval_targets: list[int]
    eval_starts: dict[str, list[int]]

    def __post_init__(self) -> None:
        overlap = set(self.train_targets) & set(self.eval_targets)
        if overlap:
            raise ValueError(f"split of {self.scene}: training and evaluation targets overlap: {sorted(overlap)}")
        if set(self.eval_starts) != {str(t) for t in self.eval_targets}:
            raise ValueError(f"split of {self.scene}: eval_starts keys must be the evaluation targets")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "Split":
        return cls(
            scene=str(d["scene"]),
            seed=int(d["seed"]),
            train_targets=[int(t) for t in d["train_targets"]],
            eval_targets=[int(t) for t in d["eval_targets"]],
            eval_starts={str(k): [int(s) for s in v] for k, v in d["eval_starts"].items()},
        )


def make_split(
    graph: np.ndarray,
    *,
    scene: str,
    seed: int,
    num_eval_targets: int = 5,
    num_starts: int = 100,
    num_train_targets: int | float | None = 20,
    not_eval: Iterable[int] = (),
) -> Split:
    """Draw evaluation targets (each reachable from at least one other state and not in
    ``not_eval``, e.g. the states with a look-alike), ``num_starts`` start states per evaluation
    target from which it is reachable (without replacement when there are enough, else with), and
    training targets from the remaining states (``num_train_targets``: see
    :func:`train_target_count`). An empty ``not_eval`` draws what it always drew."""
    n = graph.shape[0]
    if num_eval_targets < 1 or num_starts < 1:
        raise ValueError("splits.num_eval_targets and splits.num_starts must be at least 1")
    rng = np.random.default_rng(seed)
    order = rng.permutation(n)
    eval_targets: list[int] = []
    starts: dict[str, list[int]] = {}
    skip = {int(t) for t in not_eval}
    for cand in order:
        if len(eval_targets) == num_eval_targets:
            break
        if int(cand) in skip:
            continue
        dist = distances_to(graph, [int(cand)])[0]
        ok = np.flatnonzero(dist > 0)
        if ok.size == 0:
            continue
        pick = rng.choice(ok, size=num_starts, replace=ok.size < num_starts)
        eval_targets.append(int(cand))
        starts[str(int(cand))] = sorted(int(s) for s in pick)
    if len(eval_targets) < num_eval_targets:
        raise ValueError(
            f"scene {scene}: only {len(eval_targets)} states can serve as evaluation targets"
            f"{f' ({len(skip)} excluded)' if skip else ''}; splits.num_eval_targets = {num_eval_targets}"
        )
    rest = np.array([s for s in order if int(s) not in set(eval_targets)], dtype=np.int64)
    train = rest[:train_target_count(num_train_targets, rest.size, scene)]
    return Split(
        scene=scene,
        seed=int(seed),
        train_targets=sorted(int(t) for t in train),
        eval_targets=eval_targets,
        eval_starts=starts,
    )


def train_target_count(num_train_targets: int | float | None, available: int, scene: str = "") -> int:
    """How many of ``available`` states train: ``None`` every one, a fraction in (0, 1) that share
    (rounded, at least 1; for scenes of different sizes), a whole number that many."""
    where = f"scene {scene}: " if scene else ""
    if num_train_targets is None:
        return available
    value = float(num_train_targets)
    if 0 < value < 1:
        return max(1, round(value * available))
    if value.is_integer() and 1 <= value <= available:
        return int(value)
    raise ValueError(f"{where}splits.num_train_targets = {num_train_targets}; expected a whole number "
                     f"1..{available}, a fraction in (0, 1) or null (every such state)")
