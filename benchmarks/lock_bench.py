"""What DVC's rewrite of dvc.lock costs a whole run, and what splitting the lock would save.

    PYTHONPATH=. python benchmarks/lock_bench.py [--lock dvc.lock --lock usv/dvc.lock --rounds 3]

After every stage it runs, DVC rewrites the lock file that holds the stage's entry: a round-trip
(comment- and order-preserving) YAML load and dump of the whole file (``dvc.utils.serialize.
modify_yaml``), whose cost grows with the file. A repository keeps one lock per ``dvc.yaml``, so
splitting the stages over several ``dvc.yaml`` files splits the lock too. This times that same
call, side by side in one process, on the committed locks' entries (all of them together) grouped
three ways:

- ``one lock``: every stage in the root dvc.yaml (as it was until 2026-12-20);
- ``per study``: the USV stages (``usv_*``) in a lock of their own, the navigation stages in
  another (as committed now: usv/dvc.yaml holds every USV stage but the report, which stays in the
  root so that a plain ``dvc repro`` runs the study; it is counted with the USV stages here);
- ``per stage family``: one lock per stage name before ``@`` (train, evaluate, usv_train, ...).

For each grouping it prints the median seconds of one rewrite of each file and the rewrite time a
whole run pays: the sum over all stages of the rewrite of the file its entry lives in (a clean
clone's `dvc repro`, which reruns every stage against the committed, full-size lock). Nothing is
written outside a temporary folder.
"""

from __future__ import annotations

import argparse
import collections
import statistics
import tempfile
import time
from pathlib import Path

from dvc.utils.serialize import dump_yaml, load_yaml, modify_yaml

GROUPINGS = {
    "one lock": lambda name: "dvc.lock",
    "per study": lambda name: "usv" if name.startswith("usv_") else "nav",
    "per stage family": lambda name: name.split("@")[0],
}


def rewrite_seconds(path: Path, rounds: int) -> float:
    """Median seconds of DVC's round-trip rewrite of ``path`` (content unchanged)."""
    times = []
    for _ in range(rounds):
        t = time.perf_counter()
        with modify_yaml(str(path)):
            pass
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lock", type=Path, action="append", help="a lock file (repeatable; default: every lock)")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    from pipeline.lockfile import LOCKS

    locks = args.lock or [p for p in LOCKS if p.is_file()]
    stages: dict = {}
    for path in locks:
        lock = load_yaml(str(path))
        stages.update(lock["stages"])
    print(f"{', '.join(map(str, locks))}: {sum(p.stat().st_size for p in locks) / 1e3:.0f} KB, {len(stages)} stage "
          f"entries; median of {args.rounds} rewrites each\n")
    print(f"{'grouping':18s} {'files':>5s} {'largest file':>13s} {'one rewrite (s)':>22s} {'per whole run':>14s} {'vs one lock':>11s}")
    base = None
    with tempfile.TemporaryDirectory() as tmp:
        for label, group_of in GROUPINGS.items():
            groups: dict[str, dict] = collections.defaultdict(dict)
            for name, entry in stages.items():
                groups[group_of(name)][name] = entry
            seconds, sizes = {}, {}
            for g, entries in groups.items():
                path = Path(tmp) / label.replace(" ", "_") / g / "dvc.lock"
                path.parent.mkdir(parents=True)
                dump_yaml(str(path), {"schema": lock.get("schema", "2.0"), "stages": entries})
                sizes[g] = path.stat().st_size
                seconds[g] = rewrite_seconds(path, args.rounds)
            per_run = sum(seconds[g] * len(entries) for g, entries in groups.items())
            base = base or per_run
            big = max(sizes, key=sizes.get)
            spread = f"{min(seconds.values()):.2f}-{max(seconds.values()):.2f}" if len(groups) > 1 else f"{seconds[big]:.2f}"
            print(f"{label:18s} {len(groups):5d} {sizes[big] / 1e3:9.0f} KB {spread:>22s} "
                  f"{per_run / 60:10.1f} min {base / per_run:10.1f}x")


if __name__ == "__main__":
    main()
