"""What the committed locks cost a smoke run: the smoke-profile `dvc repro` in a copy of this
checkout that keeps `dvc.lock` and `usv/dvc.lock` (as a clone of main does), against the same run
in a copy without them, one after the other in one run.

    python benchmarks/smoke_lock_bench.py

DVC rewrites the whole lock of a stage's dvc.yaml after every stage, so each smoke stage also
pays for the canonical run's entries in its lock. Both copies start with an empty DVC cache and
must end with `dvc status` clean. Prints both wall times and their ratio (the goal: within 1.5x).
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fanout_bench import fresh_repo, timed  # noqa: E402


def main() -> None:
    cores = os.cpu_count() or 1
    repro = [sys.executable, "-m", "dvc", "repro"]
    with tempfile.TemporaryDirectory() as tmp:
        with_locks = fresh_repo(Path(tmp) / "with_locks", locks=True)
        sizes = ", ".join(f"{lock} {(with_locks / lock).stat().st_size / 1e3:.0f} KB" for lock in ("dvc.lock", "usv/dvc.lock"))
        locked = timed(repro, with_locks, threads=cores)
        bare = timed(repro, fresh_repo(Path(tmp) / "without"), threads=cores)
    print(f"smoke dvc repro, {cores} cores: with the committed locks ({sizes}) {locked:.1f} s; "
          f"without them {bare:.1f} s; with / without = {locked / bare:.2f}")


if __name__ == "__main__":
    main()
