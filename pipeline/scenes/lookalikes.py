"""States that look alike: two states whose feature vectors point the same way (cosine at or above
a threshold) are one picture to the network, so an image-goal policy cannot tell them apart as
targets, and a history of such views cannot tell it where it is.

A target with a look-alike elsewhere in its scene is one no policy of this kind can be expected
to find reliably: it stops at whichever of the two it reaches first. The coverage and
generalisation studies need to know which evaluation targets are such, and how often a random
draw of evaluation targets contains one.

    python -m pipeline.scenes.lookalikes data/scenes/*.h5 [--threshold 0.999]

prints, per scene dump, the states with a look-alike, the evaluation targets of its split
(``data/splits/seed0/<scene>.json``, when there is one) that have one, the chance that a draw of as
many targets from the states outside the split's evaluation targets holds one, the states whose
image is pixel-identical to another's, and how close the two nearest images are.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from math import comb
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Lookalikes:
    """For each state, its most similar other state and their cosine (``twin`` -1 and ``cosine``
    NaN for a scene of one state)."""

    twin: np.ndarray    # (N,) int: argmax over the other states of the cosine
    cosine: np.ndarray  # (N,) float: that cosine
    threshold: float

    @property
    def has_twin(self) -> np.ndarray:
        """(N,) bool: the states with a look-alike (cosine >= threshold)."""
        return self.cosine >= self.threshold

    def draw_risk(self, k: int, pool: np.ndarray | None = None) -> float:
        """The probability that ``k`` targets drawn uniformly without replacement from ``pool``
        (default: every state) include at least one state with a look-alike."""
        pool = np.arange(self.twin.size) if pool is None else np.asarray(pool)
        n, bad = pool.size, int(self.has_twin[pool].sum())
        if k > n:
            raise ValueError(f"cannot draw {k} targets from {n} states")
        return 1.0 - comb(n - bad, k) / comb(n, k)


def _unit_rows(features: np.ndarray) -> np.ndarray:
    """``features`` (N, D) as float64 rows of length 1 (a zero row stays zero: like nothing)."""
    f = np.asarray(features, dtype=np.float64)
    if f.ndim != 2:
        raise ValueError(f"features: shape {f.shape}; expected (states, dimensions)")
    norm = np.linalg.norm(f, axis=1, keepdims=True)
    return np.divide(f, norm, out=np.zeros_like(f), where=norm > 0)


def cosines(features: np.ndarray) -> np.ndarray:
    """(N, N) cosine of every pair of states' features, -inf on the diagonal (a state is not its
    own look-alike; a zero row is like nothing)."""
    unit = _unit_rows(features)
    cos = unit @ unit.T
    np.fill_diagonal(cos, -np.inf)
    return cos


def lookalikes(features: np.ndarray, threshold: float = 0.999) -> Lookalikes:
    """The look-alikes of ``features`` (N, D), one row per state (a zero row is like nothing)."""
    cos = cosines(features)
    n = cos.shape[0]
    if n < 2:
        return Lookalikes(np.full(n, -1), np.full(n, np.nan), threshold)
    twin = cos.argmax(axis=1)
    return Lookalikes(twin, cos[np.arange(n), twin], threshold)


def most_alike(features: np.ndarray, states, among) -> tuple[np.ndarray, np.ndarray]:
    """For each of ``states``, the state of ``among`` (never itself) whose features point most
    nearly the same way, and their cosine: ``(state, cosine)`` arrays of ``len(states)``
    (-1 and NaN where ``among`` holds no other state)."""
    unit = _unit_rows(features)
    states, among = np.asarray(states, dtype=int).ravel(), np.asarray(among, dtype=int).ravel()
    cos = unit[states] @ unit[among].T
    cos[states[:, None] == among[None, :]] = -np.inf
    if among.size == 0:
        return np.full(states.size, -1), np.full(states.size, np.nan)
    best = cos.argmax(axis=1)
    value = cos[np.arange(states.size), best]
    alike = np.where(np.isfinite(value), among[best], -1)
    return alike, np.where(np.isfinite(value), value, np.nan)


def pixel_twins(observation: np.ndarray) -> np.ndarray:
    """(N,) bool: the states whose image equals another state's, pixel for pixel."""
    flat = np.ascontiguousarray(np.asarray(observation).reshape(len(observation), -1))
    _, inverse, counts = np.unique(flat, axis=0, return_inverse=True, return_counts=True)
    return counts[inverse.ravel()] > 1


def nearest_image_rms(observation: np.ndarray, stride: int = 4) -> float:
    """The smallest root-mean-square difference (0-255 levels) between two states' images,
    compared on every ``stride``-th pixel."""
    small = np.asarray(observation)[:, ::stride, ::stride].reshape(len(observation), -1).astype(np.float64)
    sq = (small ** 2).sum(1)
    d2 = (sq[:, None] + sq[None, :] - 2 * small @ small.T) / small.shape[1]
    np.fill_diagonal(d2, np.inf)
    return float(np.sqrt(max(d2.min(), 0.0)))


def main(argv: list[str] | None = None) -> int:
    from pipeline.scenes.contract import read_scene
    from pipeline.scenes.graph import distances_to

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dumps", nargs="+", type=Path)
    ap.add_argument("--threshold", type=float, default=0.999, help="cosine at or above which two states look alike")
    ap.add_argument("--splits", type=Path, default=Path("data/splits/seed0"), help="one seed's splits")
    args = ap.parse_args(argv)
    print(f"| scene | states | with a look-alike (cosine >= {args.threshold}) | evaluation targets with one | "
          "chance a draw of as many holds one | pixel-identical to another | nearest two images (RMS) |")
    print("|---|---|---|---|---|---|---|")
    for path in args.dumps:
        scene = read_scene(path, load_observation=True, check_distances=False)
        la = lookalikes(scene.features(), args.threshold)
        same = int(pixel_twins(scene.observation).sum())
        rms = nearest_image_rms(scene.observation)
        n, bad = la.twin.size, int(la.has_twin.sum())
        split = args.splits / f"{path.stem}.json"
        evals, risk = "(no split)", ""
        if split.exists():
            targets = [int(t) for t in json.loads(split.read_text())["eval_targets"]]
            pool = np.setdiff1d(np.arange(n), targets)
            with_twin = [t for t in targets if la.has_twin[t]]
            steps = distances_to(scene.graph, la.twin[with_twin]) if with_twin else []  # [k, s]: s -> twin k
            evals = ", ".join(f"{t} (like {la.twin[t]}, {int(steps[k][t])} steps away)"
                              for k, t in enumerate(with_twin)) or "none"
            risk = f"{la.draw_risk(len(targets), pool):.0%}"
        print(f"| {path.stem} | {n} | {bad} ({bad / n:.1%}) | {evals} | {risk} | {same} ({same / n:.1%}) | {rms:.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
