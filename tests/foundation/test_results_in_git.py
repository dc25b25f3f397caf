"""Results belong in git: the small outputs of the committed run are tracked, and a fresh clone
is missing nothing but the big, cached artefacts (scene dumps, datasets, models)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import yaml

from pipeline.config import ROOT
from pipeline.lockfile import LOCKS, PIPELINES


def _uncached_outputs() -> list[str]:
    from dvc.repo import Repo

    with Repo(str(ROOT)) as repo:
        return sorted({o.def_path for s in repo.index.stages for o in s.outs if not o.use_cache})


def _cached_outputs() -> set[str]:
    from dvc.repo import Repo

    with Repo(str(ROOT)) as repo:
        return {o.def_path for s in repo.index.stages for o in s.outs if o.use_cache}


def _tracked() -> list[str]:
    return subprocess.run(["git", "ls-files"], cwd=ROOT, check=True, capture_output=True, text=True).stdout.split()


# Until a canonical run of the default pipeline is committed (dvc.lock with its small outputs),
# there is nothing to check; from then on every commit must carry the results its code gives.
pytestmark = pytest.mark.skipif("dvc.lock" not in _tracked(),
                                reason="no canonical results committed yet (dvc.lock is not in git)")


def test_every_uncached_output_is_tracked_by_git():
    tracked = _tracked()
    files = set(tracked)
    missing = [p for p in _uncached_outputs()
               if p not in files and not any(t.startswith(p.rstrip("/") + "/") for t in tracked)]
    assert not missing, (f"{len(missing)} outputs declared `cache: false` in dvc.yaml are not in git, e.g. "
                         f"{missing[:5]}; rerun the default pipeline and commit them with dvc.lock")
    assert all(str(lock) in files for lock in LOCKS)


def test_every_lock_entry_is_a_stage_of_its_dvc_yaml():
    """DVC leaves the entry of a renamed or removed stage in its lock; each one is a record of
    nothing that every later `dvc repro` rewrites (the lock is rewritten after every stage)."""
    from dvc.repo import Repo

    with Repo(str(ROOT)) as repo:
        names = {s.addressing for s in repo.index.stages}
    stale = []
    for pipeline, lock in zip(PIPELINES, LOCKS):
        prefix = "" if str(pipeline) == "dvc.yaml" else f"{pipeline}:"  # DVC's address of a stage elsewhere
        entries = yaml.safe_load((ROOT / lock).read_text())["stages"]
        stale += sorted(f"{lock}: {name}" for name in entries if prefix + name not in names)
    assert not stale, f"{len(stale)} lock entries for stages their dvc.yaml no longer has, e.g. {stale[:5]}"


def test_no_cached_output_is_tracked_by_git():
    """A cached output (a checkpoint, a scene dump) belongs in DVC's cache and remote, never in
    git: nine 18 MB checkpoints once slipped into a commit because nothing ignored them."""
    cached = _cached_outputs()
    leaked = [t for t in _tracked() if t in cached or any(t.startswith(c.rstrip("/") + "/") for c in cached)]
    assert not leaked, (f"{len(leaked)} files that dvc.yaml declares as cached outputs are tracked by git, e.g. "
                        f"{leaked[:5]}; `git rm --cached` them and ignore them in .gitignore")


@pytest.mark.slow
def test_a_fresh_clone_misses_only_cached_outputs(tmp_path):
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    proc = subprocess.run([sys.executable, "-m", "dvc", "status", "--json"], cwd=clone, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    status = json.loads(proc.stdout or "{}")
    cached = _cached_outputs()
    wrong = []
    for stage, changes in status.items():
        for change in changes:
            if not isinstance(change, dict):  # e.g. "changed command", "always changed"
                wrong.append((stage, change))
                continue
            for kind, paths in change.items():
                for path, what in (paths.items() if isinstance(paths, dict) else [(paths, "?")]):
                    # a cached output, or a directory dependency that holds cached outputs
                    # (data/scenes, models), is absent or incomplete until `dvc pull`/`repro`
                    holds_cached = path in cached or any(c.startswith(path.rstrip("/") + "/") for c in cached)
                    if not (what in ("deleted", "modified", "not in cache") and holds_cached):
                        wrong.append((stage, kind, path, what))
    assert not wrong, f"a fresh clone differs from dvc.lock beyond missing cached outputs: {wrong[:8]}"
