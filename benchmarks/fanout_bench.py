"""The smoke pipeline through the submitit fan-out (pipeline.launch, local executor) against a
plain serial `dvc repro`, side by side in one run.

    python benchmarks/fanout_bench.py [--jobs 2]

Each side starts from a fresh copy of the repository with the smoke params and an empty DVC cache
(so nothing is restored from an earlier run) and must end with `dvc status` clean. Prints the
wall seconds of both and their ratio. On a 2-core machine the jobs share the cores, so the gain
is bounded by how much of the serial run leaves a core idle (single-threaded rendering, numpy
environment steps, process start-up).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from pipeline.config import write_params  # noqa: E402


def fresh_repo(dst: Path, *, locks: bool = False) -> Path:
    """A git repository at ``dst`` holding this checkout's files with the smoke params, without the
    committed results; with ``locks``, the committed lock files stay (as in a clone of main)."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, check=True,
                           capture_output=True, text=True).stdout.split()
    lock_files = () if locks else ("dvc.lock", "usv/dvc.lock")
    for rel in files:
        src = ROOT / rel
        if src.is_file() and rel not in lock_files and \
                not rel.startswith(("data/scenes", "data/splits", "data/experts", "data/datasets",
                                    "models/", "reports/", "evaluations/")):
            (dst / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / rel)
    write_params(dst / "params.yaml", ["profile=smoke"])
    git = ["git", "-c", "user.name=bench", "-c", "user.email=bench@localhost"]
    subprocess.run(["git", "init", "-q"], cwd=dst, check=True)
    subprocess.run([*git, "add", "-A"], cwd=dst, check=True, capture_output=True)
    subprocess.run([*git, "commit", "-qm", "bench"], cwd=dst, check=True)
    return dst


def env(threads: int) -> dict:
    e = dict(os.environ, PYGLET_HEADLESS="true", PIPELINE_THREADS=str(threads))
    e["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{e['PATH']}"
    return e


def timed(cmd: list[str], cwd: Path, threads: int) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env(threads), capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed in {cwd}:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    seconds = time.perf_counter() - t0
    status = subprocess.run([sys.executable, "-m", "dvc", "status"], cwd=cwd, env=env(threads),
                            capture_output=True, text=True).stdout
    if "changed" in status:
        raise SystemExit(f"{cwd}: dvc status not clean after {' '.join(cmd)}:\n{status[:2000]}")
    return seconds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as tmp:
        serial = timed([sys.executable, "-m", "dvc", "repro"], fresh_repo(Path(tmp) / "serial"), threads=cores)
        fan = timed([sys.executable, "-m", "pipeline.launch", "--jobs", str(args.jobs), "--cluster", "local",
                     "--workdir", str(Path(tmp) / "work")], fresh_repo(Path(tmp) / "fanout"), threads=cores)
    print(f"smoke pipeline, {cores} cores: serial dvc repro {serial:.1f} s; "
          f"pipeline.launch --jobs {args.jobs} (local executor) {fan:.1f} s; serial / fan-out = {serial / fan:.2f}")


if __name__ == "__main__":
    main()
