"""The shortest-path expert of a scene: distances to targets and optimal-action sets.

Pure library code: takes a :class:`~pipeline.scenes.contract.Scene` (and the targets that later
stages need), returns an :class:`ExpertTable`. The stage shell decides where it is stored.

For a small scene every state is a target (all-pairs BFS, the N x N matrix of the dump); for a
large one only the given targets are searched, one reverse BFS each, so memory is O(T x N).
Either way the result is checked against the dump's ``shortest_path_distance`` where the dump has
one, and a mismatch is refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from pipeline.common.io import atomic_path
from pipeline.scenes.contract import Scene, SceneError
from pipeline.scenes.graph import distances_to, optimal_action_mask, pack_mask, unpack_mask


@dataclass(frozen=True, eq=False)
class ExpertTable:
    """``distance[t, s]``: steps from state s to ``targets[t]`` (-1 unreachable);
    ``optimal_actions[t, s]``: packed bits of the optimal-action set (bit a = action a)."""

    targets: np.ndarray  # (T,) int64
    distance: np.ndarray  # (T, N) int32
    optimal_actions: np.ndarray  # (T, N) uint8

    def __post_init__(self) -> None:
        t, n = self.distance.shape
        if self.targets.shape != (t,) or self.optimal_actions.shape != (t, n):
            raise ValueError(
                f"ExpertTable shapes disagree: targets {self.targets.shape}, distance {self.distance.shape}, "
                f"optimal_actions {self.optimal_actions.shape}"
            )

    def row(self, target: int) -> int:
        """Index of ``target`` in ``targets``; KeyError if the table does not hold it."""
        hits = np.flatnonzero(self.targets == target)
        if hits.size == 0:
            raise KeyError(f"target {target} is not in this expert table")
        return int(hits[0])

    def mask(self, target: int) -> np.ndarray:
        """``(N, 4)`` bool optimal-action mask for one target."""
        return unpack_mask(self.optimal_actions[self.row(target)])


def compute_experts(
    scene: Scene,
    targets: np.ndarray | None = None,
    *,
    all_pairs_max_states: int = 4000,
    source: str = "<memory>",
) -> ExpertTable:
    """Expert table for ``scene``.

    With ``scene.num_states <= all_pairs_max_states`` every state is a target; otherwise
    ``targets`` must be given. Raises :class:`SceneError` naming ``source`` when the BFS over
    ``graph`` disagrees with the dump's ``shortest_path_distance``.
    """
    n = scene.num_states
    if n <= all_pairs_max_states:
        targets = np.arange(n, dtype=np.int64)
    elif targets is None:
        raise ValueError(
            f"{source}: {n} states exceed experts.all_pairs_max_states = {all_pairs_max_states}; "
            "pass the targets that later stages need"
        )
    targets = np.unique(np.asarray(targets, dtype=np.int64))
    dist = distances_to(scene.graph, targets)
    if scene.distance is not None:
        expected = np.ascontiguousarray(scene.distance[:, targets].T)
        wrong = dist != expected
        if wrong.any():
            t, s = (int(i) for i in np.argwhere(wrong)[0])
            raise SceneError(
                f"{source}: key 'shortest_path_distance': index [{s}, {targets[t]}] = {expected[t, s]} "
                f"but a breadth-first search over 'graph' gives {dist[t, s]}"
            )
    mask = optimal_action_mask(scene.graph, dist)
    return ExpertTable(targets=targets, distance=dist, optimal_actions=pack_mask(mask))


def summarise(table: ExpertTable) -> dict[str, float | int]:
    """Numbers for the validation report: reachability, path lengths, action-set sizes."""
    d = table.distance
    reach = d >= 0
    mask = unpack_mask(table.optimal_actions)
    sizes = mask.sum(-1)[d > 0]
    return {
        "num_targets": int(d.shape[0]),
        "num_states": int(d.shape[1]),
        "reachable_fraction": float(reach.mean()),
        "max_distance": int(d.max()),
        "mean_distance": float(d[reach].mean()),
        "mean_optimal_actions": float(sizes.mean()) if sizes.size else 0.0,
        "states_with_tied_actions": float((sizes > 1).mean()) if sizes.size else 0.0,
    }


def write_table(path: Path, table: ExpertTable, attrs: dict[str, Any]) -> None:
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as fh:
            fh.create_dataset("targets", data=table.targets)
            fh.create_dataset("distance", data=table.distance, compression="gzip")
            fh.create_dataset("optimal_actions", data=table.optimal_actions, compression="gzip")
            for k, v in attrs.items():
                fh.attrs[k] = v



def read_table(path: Path) -> ExpertTable:
    """Read an expert table written by this stage."""
    with h5py.File(path, "r") as fh:
        return ExpertTable(targets=fh["targets"][()].astype(np.int64), distance=fh["distance"][()].astype(np.int32),
                           optimal_actions=fh["optimal_actions"][()].astype(np.uint8))
