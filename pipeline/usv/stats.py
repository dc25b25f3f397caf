"""Success rates pooled over seeds, their intervals, and the verdict against the study's k/15.

The validation episodes of one trained network are not independent of each other in the way the
seeds are: a run that learned a bad policy fails many of its 15 starts together (one seed 2/15
beside four at 15/15 is what categorical-radar GAIL gave). Pooling the episodes of all seeds into
one binomial sample of 15 x seeds trials then claims more precision than the seeds hold.

:func:`pool_seeds` keeps the pooled rate and widens its interval by Kish's design effect for
cluster samples, each seed a cluster: ``deff`` = (the variance of the pooled rate estimated from the
spread between seeds, the ratio estimator's ``sum_s (k_s - p n_s)^2 / (S (S - 1) nbar^2)``) / (the
binomial variance ``p (1 - p) / n``), floored at 1 (never more precise than independent episodes)
and capped at ``nbar`` (never less than one effective episode per seed). The interval is Wilson's
on the effective sample ``n / deff`` at the same rate. Seeds that agree leave ``deff`` at 1 and the
interval as the pooled Wilson interval; a lone seed, or a rate of 0 or 1, has no spread to measure
and keeps ``deff`` 1 (the report says how many seeds each cell has).

:func:`paper_verdict` compares that with the study's k/15 (one trained network; binomial): Fisher's
exact test on the effective counts (rounded), then whether our interval lies inside the study's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

PAPER_SUCCESS = {  # Table 1 of the study, percent
    "gaussian_positional": {"gail": 86.6, "trpo": 100.0},
    "categorical_positional": {"gail": 100.0, "trpo": 100.0},
    "gaussian_radar": {"gail": 53.3, "trpo": 100.0},
    "categorical_radar": {"gail": 86.6, "trpo": 100.0},
}
PAPER_EPISODES = 15


def wilson(k: float, n: float, level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (0 <= k <= n, n > 0; an effective sample
    may have fractional k and n)."""
    from scipy.stats import norm

    if not n > 0 or not 0 <= k <= n:
        raise ValueError(f"wilson needs 0 <= k <= n and n > 0, got k={k}, n={n}")
    z = float(norm.ppf(0.5 + level / 2))
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class Pooled:
    """Successes ``k`` of ``n`` episodes over ``seeds`` seeds, the design effect ``deff`` of the
    seeds' spread and the interval [``low``, ``high``] of the rate on the effective sample."""

    k: int
    n: int
    seeds: int
    deff: float
    low: float
    high: float

    @property
    def rate(self) -> float:
        return self.k / self.n

    @property
    def n_eff(self) -> float:
        return self.n / self.deff

    def effective_counts(self) -> tuple[int, int]:
        """(successes, trials) of the effective sample, rounded, for an exact test."""
        n = max(1, int(round(self.n_eff)))
        return int(round(self.rate * n)), n


def pool_seeds(k_seed: Sequence[int], n_seed: Sequence[int], level: float = 0.95) -> Pooled:
    """The seeds' successes ``k_seed[s]`` of ``n_seed[s]`` pooled, with the design-effect interval
    of the module docstring."""
    ks, ns = np.asarray(k_seed, dtype=float), np.asarray(n_seed, dtype=float)
    if ks.shape != ns.shape or ks.ndim != 1 or len(ks) == 0 or (ns <= 0).any() or (ks < 0).any() or (ks > ns).any():
        raise ValueError(f"pool_seeds needs one 0 <= k <= n (n > 0) per seed, got k={list(k_seed)}, n={list(n_seed)}")
    k, n, seeds = float(ks.sum()), float(ns.sum()), len(ks)
    p = k / n
    deff = 1.0
    if seeds > 1 and 0 < p < 1:
        nbar = n / seeds
        var_seeds = float(((ks - p * ns) ** 2).sum()) / (seeds * (seeds - 1) * nbar ** 2)
        deff = min(max(1.0, var_seeds / (p * (1 - p) / n)), nbar)
    lo, hi = wilson(p * n / deff, n / deff, level)
    return Pooled(int(k), int(n), seeds, deff, lo, hi)


def paper_count(percent: float, n: int = PAPER_EPISODES) -> int:
    """The study's successes out of its 15 validation episodes (86.6 % -> 13)."""
    return int(round(percent * n / 100.0))


def paper_verdict(ours: Pooled, k_paper: int, n_paper: int = PAPER_EPISODES, *, alpha: float = 0.05,
                  level: float = 0.95) -> tuple[str, float]:
    """Our pooled rate (:func:`pool_seeds`) against the study's k_paper/n_paper:
    ``(verdict, Fisher's exact two-sided p)``.

    *not reproduced*: the rates differ (p < ``alpha``, on our effective counts); *reproduced*: they
    do not, and our interval lies inside the study's Wilson interval (our sample is precise enough
    to place us within the study's own uncertainty); *inconclusive*: no difference found, but our
    interval is the wider one there.
    """
    from scipy.stats import fisher_exact

    k, n = ours.effective_counts()
    p = float(fisher_exact([[k, n - k], [k_paper, n_paper - k_paper]])[1])
    if p < alpha:
        return "not reproduced", p
    plo, phi = wilson(k_paper, n_paper, level)
    return ("reproduced" if plo - 1e-12 <= ours.low and ours.high <= phi + 1e-12 else "inconclusive"), p


def compare_pooled(a: Pooled, b: Pooled) -> float:
    """Fisher's exact two-sided p of two pooled rates on their effective counts (e.g. an ablation
    against the defaults on the same seeds)."""
    from scipy.stats import fisher_exact

    (ka, na), (kb, nb) = a.effective_counts(), b.effective_counts()
    return float(fisher_exact([[ka, na - ka], [kb, nb - kb]])[1])
