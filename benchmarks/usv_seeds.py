"""What fewer USV seeds would cost the USV table's verdicts, from the committed run's per-seed rates.

    PYTHONPATH=. python benchmarks/usv_seeds.py [--table reports/usv/table.csv]

The USV study trains every (setup, method) on ``usv.seeds`` (5 by default) and pools the seeds'
first-pass successes on the study's 15 validation starts (k of 15 x seeds) into one verdict against
the study's k/15 (``pipeline.usv.stats.paper_verdict``: Fisher's exact test on the effective counts
that the seeds' spread leaves, then whether our interval lies inside the study's Wilson interval).
Its training stages are most of the USV part's wall time, in proportion to the seeds, so the
question for the hour (a whole `dvc repro`) is what a smaller ``usv.seeds`` would decide.

This reads the committed table (``reports/usv/table.csv``: each seed's rate on the 15 starts),
recomputes the verdict from every subset of m of the seeds (m = 1 .. all) and prints, per row with a
study value, how many subsets give each verdict. It trains nothing: the subsets are the committed
seeds, so it says what the same networks would have decided with fewer of them. With one seed there
is no spread between seeds to measure (the design effect stays 1), so a one-seed column decides as
if its 15 episodes were the whole uncertainty: more often, not more truly.
"""

from __future__ import annotations

import argparse
import csv
import itertools
from pathlib import Path

from pipeline.usv.stats import PAPER_EPISODES, paper_verdict, pool_seeds

VERDICTS = ("reproduced", "not reproduced", "inconclusive")


def rows_with_study(table: Path) -> list[dict]:
    rows = [r for r in csv.DictReader(table.open()) if r["paper_k"]]
    for r in rows:
        rates = [float(x) for x in r["per_seed"].split()]
        r["k_seed"] = [round(x / 100 * PAPER_EPISODES) for x in rates]
    return rows


def subset_verdicts(k_seed: list[int], k_paper: int, m: int) -> dict[str, int]:
    """How many of the m-seed subsets of ``k_seed`` (successes of 15 per seed) give each verdict."""
    counts = dict.fromkeys(VERDICTS, 0)
    for sub in itertools.combinations(k_seed, m):
        counts[paper_verdict(pool_seeds(sub, [PAPER_EPISODES] * m), k_paper)[0]] += 1
    return counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--table", type=Path, default=Path("reports/usv/table.csv"))
    args = ap.parse_args()
    rows = rows_with_study(args.table)
    n = max(len(r["k_seed"]) for r in rows)
    print("cells: subsets giving reproduced / not reproduced / inconclusive")
    print("| setup | method | successes per seed (of 15) | study | "
          + " | ".join(f"{m} seed{'s' * (m > 1)}" for m in range(n, 0, -1)) + " |")
    print("|---|---|---|---|" + "---|" * n)
    decided = {m: 0.0 for m in range(1, n + 1)}
    for r in rows:
        cells = []
        for m in range(n, 0, -1):
            c = subset_verdicts(r["k_seed"], int(r["paper_k"]), m)
            total = sum(c.values())
            decided[m] += (c["reproduced"] + c["not reproduced"]) / total
            cells.append(" / ".join(str(c[v]) for v in VERDICTS))
        print(f"| {r['setup']} | {r['method']} | {', '.join(map(str, r['k_seed']))} | {r['paper_k']}/15 | "
              + " | ".join(cells) + " |")
    print()
    print("expected decided verdicts (reproduced or not reproduced) of "
          f"{len(rows)}: " + ", ".join(f"{m} seed{'s' * (m > 1)} {decided[m]:.1f}" for m in range(n, 0, -1)))
    print("(one seed: no spread between seeds to measure, so its verdicts count only the 15 episodes' noise)")


if __name__ == "__main__":
    main()
