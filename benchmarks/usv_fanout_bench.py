"""USV training stages of real size: serial `dvc repro` against `pipeline.launch --jobs 2`, side by
side in one run, in a checkout whose USV demonstrations are built (e.g. after `make repro`).

    python benchmarks/usv_fanout_bench.py [--repo .] [--setup gaussian_positional] [--seeds 5 6 7 8]

Adds ``--seeds`` to ``usv.seeds`` in the repo's params.yaml (so their training stages are new and
stale, nothing restored from the run-cache), brings ``check_params`` up to date, then trains the
first half of the new seeds' stages of ``--setup`` (GAIL, TRPO, BC) with a plain ``dvc repro`` and
the second half through the launcher, and prints both walls and their ratio. The halves are
different seeds of the same setup and methods: similar work, not the same. params.yaml is
restored at the end and the new stages' model folders removed (``usv_evaluate`` depends on the
whole ``models/usv`` folder); the new stages stay in the run-cache and `usv/dvc.lock` keeps their
entries, so run it in a scratch clone.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from pipeline.config import write_params  # noqa: E402
from pipeline.common.layout import usv_model_dir  # noqa: E402
from pipeline.common.params import get, load_params  # noqa: E402


def run(cmd: list[str], cwd: Path) -> float:
    env = dict(os.environ, PYGLET_HEADLESS="true")
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed in {cwd}:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repo", type=Path, default=Path("."))
    ap.add_argument("--setup", default="gaussian_positional")
    ap.add_argument("--seeds", type=int, nargs="+", default=[5, 6, 7, 8])
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    repo = args.repo.resolve()
    if len(args.seeds) < 2 or len(args.seeds) % 2:
        raise SystemExit(f"--seeds: {args.seeds}; give an even number of new seeds (half for each side)")
    params_file = repo / "params.yaml"
    before = params_file.read_text()
    params = load_params(params_file)
    seeds, methods = list(get(params, "usv.seeds")), list(get(params, "usv.methods"))
    if set(args.seeds) & set(seeds):
        raise SystemExit(f"--seeds: {args.seeds} overlap usv.seeds {seeds}; give new ones")
    half = len(args.seeds) // 2
    stages = [[f"usv_train@{args.setup}-{m}-{s}" for s in part for m in methods]
              for part in (args.seeds[:half], args.seeds[half:])]
    dvc = [sys.executable, "-m", "dvc"]
    try:
        write_params(params_file, [f"usv.seeds=[{','.join(map(str, seeds + args.seeds))}]"])
        run([*dvc, "repro", "check_params", "usv/dvc.yaml:usv_demos"], repo)
        serial = run([*dvc, "repro", *(f"usv/dvc.yaml:{s}" for s in stages[0])], repo)
        fanned = run([sys.executable, "-m", "pipeline.launch", "--jobs", str(args.jobs), "--cluster", "local",
                      *stages[1]], repo)
    finally:
        params_file.write_text(before)
        for s in args.seeds:
            for m in methods:
                shutil.rmtree(usv_model_dir(repo, args.setup, m, s), ignore_errors=True)
    n = len(stages[0])
    print(f"{n} USV training stages each side ({args.setup}; {', '.join(methods)}; seeds "
          f"{args.seeds[:half]} serially, {args.seeds[half:]} through the launcher)")
    print(f"serial dvc repro: {serial:.1f} s; launch --jobs {args.jobs}: {fanned:.1f} s; "
          f"ratio serial / launch {serial / fanned:.2f}")


if __name__ == "__main__":
    main()
