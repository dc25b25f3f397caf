"""Behavioural-cloning datasets: (history, target, optimal-action set) as indices into a dump.

Kim (section 4.5) feeds the network two input sets at once, and so do we, one sample of each
form per (training target g, state s) with s != g and g reachable from s:

* form 0, ``current``: the history is s four times (what the agent sees right after a reset);
* form 1, ``path``: the history is the three states that precede s on an optimal path to g,
  oldest first: ``[p3, p2, p1, s]`` with ``d(p1, g) = d(s, g) + 1`` and an optimal action of p1
  leading to s, and so on. Among several predecessors one is drawn with a seeded numpy
  Generator; where the path can be extended no further back (s, or p1 or p2, has no
  predecessor), the history is padded with the earliest state found, as at an episode start.

Samples store local state ids (int32) and the packed expert bits (uint8, bit a = action a);
nothing is copied from the features.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, get_args

import numpy as np

from pipeline.common.io import atomic_path
from pipeline.scenes.graph import optimal_action_mask, unpack_mask

Form = Literal["current", "path"]
"""the two history forms of the study: the current frame four times, or the last four frames of an
optimal path"""
FORMS: tuple[str, ...] = get_args(Form)


@dataclass(frozen=True)
class BCDataset:
    """One scene's samples. ``history`` (M, 4) local ids, oldest first; ``target`` (M,);
    ``optimal`` (M,) packed action bits (never 0); ``form`` (M,) 0 current / 1 path."""

    scene: str
    history: np.ndarray
    target: np.ndarray
    optimal: np.ndarray
    form: np.ndarray

    def __post_init__(self) -> None:
        m = self.target.shape[0]
        if self.history.shape != (m, 4):
            raise ValueError(f"BC dataset {self.scene}: history shape {self.history.shape}, expected ({m}, 4)")
        for name in ("optimal", "form"):
            if getattr(self, name).shape != (m,):
                raise ValueError(f"BC dataset {self.scene}: {name} shape {getattr(self, name).shape}, expected ({m},)")
        if m and (self.optimal == 0).any():
            raise ValueError(f"BC dataset {self.scene}: sample {int(np.argmax(self.optimal == 0))} has no optimal action")

    def __len__(self) -> int:
        return int(self.target.shape[0])

    def select_forms(self, forms: list[str]) -> "BCDataset":
        bad = [f for f in forms if f not in FORMS]
        if bad:
            raise ValueError(f"unknown BC history form {bad[0]!r}; valid: {', '.join(FORMS)}")
        keep = np.isin(self.form, [FORMS.index(f) for f in forms])
        return BCDataset(self.scene, self.history[keep], self.target[keep], self.optimal[keep], self.form[keep])

    def select_targets(self, targets: np.ndarray) -> "BCDataset":
        """The samples whose target is one of ``targets``, in their order."""
        keep = np.isin(self.target, np.asarray(targets))
        return BCDataset(self.scene, self.history[keep], self.target[keep], self.optimal[keep], self.form[keep])


def _choose_predecessor(graph: np.ndarray, dist: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``pred[t, s]``: one random state p with an optimal action leading to s (d(p) = d(s) + 1), or -1."""
    t, n = dist.shape
    # edge (t, p, a): optimal, leads to s = graph[p, a]
    tt, pp, aa = np.nonzero(optimal_action_mask(graph, dist))
    ss = graph[pp, aa]
    key = tt.astype(np.int64) * n + ss
    order = np.lexsort((rng.random(key.size), key))  # random order within each (t, s)
    key, pp = key[order], pp[order]
    first = np.ones(key.size, bool)
    first[1:] = key[1:] != key[:-1]
    pred = np.full(t * n, -1, np.int64)
    pred[key[first]] = pp[first]
    return pred.reshape(t, n)


def build_bc_dataset(scene: str, graph: np.ndarray, targets: np.ndarray, distance: np.ndarray,
                     optimal_bits: np.ndarray, train_targets: np.ndarray, rng: np.random.Generator) -> BCDataset:
    """Samples of both forms over ``train_targets``, from an expert table (targets (T,),
    distance (T, N) to each target, packed optimal actions (T, N))."""
    targets = np.asarray(targets, np.int64)
    row_of = {int(g): i for i, g in enumerate(targets)}
    missing = [int(g) for g in train_targets if int(g) not in row_of]
    if missing:
        raise ValueError(f"scene {scene}: expert table lacks training targets {missing[:5]}")
    rows = np.array([row_of[int(g)] for g in train_targets], np.int64)
    dist = np.asarray(distance)[rows].astype(np.int64)
    bits = np.asarray(optimal_bits)[rows]
    tg = np.asarray(train_targets, np.int64)
    ti, si = np.nonzero(dist > 0)
    if not np.array_equal(unpack_mask(bits[ti, si]).any(-1), np.ones(ti.size, bool)):
        raise ValueError(f"scene {scene}: expert table has a reachable state without an optimal action")
    hist = [si]
    p = si
    for _ in range(3):
        pred = _choose_predecessor(graph, dist, rng)
        q = pred[ti, p]
        p = np.where(q >= 0, q, p)  # no predecessor: repeat the earliest state found
        hist.append(p)
    path_hist = np.stack(hist[::-1], axis=1)
    cur_hist = np.repeat(si[:, None], 4, axis=1)
    m = si.size
    return BCDataset(
        scene=scene,
        history=np.concatenate([cur_hist, path_hist]).astype(np.int32),
        target=np.concatenate([tg[ti], tg[ti]]).astype(np.int32),
        optimal=np.concatenate([bits[ti, si], bits[ti, si]]).astype(np.uint8),
        form=np.concatenate([np.zeros(m, np.uint8), np.ones(m, np.uint8)]),
    )


def write_bc_dataset(path: str | os.PathLike, ds: BCDataset) -> None:
    """Atomic ``.npz`` (uncompressed: it is loaded whole by every train stage)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, scene=np.array(ds.scene), history=ds.history, target=ds.target,
                     optimal=ds.optimal, form=ds.form)


def read_bc_dataset(path: str | os.PathLike) -> BCDataset:
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: BC dataset not found; run the `datasets` stage")
    with np.load(path) as z:
        return BCDataset(str(z["scene"]), z["history"], z["target"], z["optimal"], z["form"])
