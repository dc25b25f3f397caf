"""Run every benchmark in turn (`make bench`); each prints its own side-by-side figures.

    python benchmarks/run_all.py [--quick]

Benchmarks are not tests: they measure this machine, which may be noisy; compare only the
ratios each one prints from a single run.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="smaller sizes where a benchmark offers them")
    args = ap.parse_args()
    runs = [
        ["experts_bench.py"],
        ["scenes_bench.py"],
        ["train_bench.py", *(["--quick", "--updates", "3"] if args.quick else [])],
        ["drl_unit_bench.py", *(["--rounds", "4"] if args.quick else [])],
        ["eval_bench.py"],
        ["usv_bench.py"],
        ["lock_bench.py", *(["--rounds", "1"] if args.quick else [])],
    ]
    failed = 0
    for cmd in runs:
        print(f"\n=== {' '.join(cmd)} ===", flush=True)
        failed += subprocess.call([sys.executable, str(HERE / cmd[0]), *cmd[1:]], cwd=HERE.parent) != 0
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
