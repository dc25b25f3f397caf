"""Repair a ``dvc.lock`` cut short by an interrupted ``dvc repro``, and DVC's record of output locks.

    python -m pipeline.lockfile          # `make repro` runs it before `dvc repro`: every lock in LOCKS, and RWLOCK

DVC rewrites the whole ``dvc.lock`` in place after every stage (it opens the file for writing,
which empties it, then writes it out). A ``dvc repro`` killed in that window (SIGKILL, power loss,
a preempted job) leaves the file cut short, and every later DVC command stops with
``'./dvc.lock' validation failed``. The records of the stages before the cut are intact: this
keeps every whole stage entry before it, drops the entry that was cut (and any after it), and
writes the result atomically. The broken file is kept in ``.dvc/tmp/`` (``dvc.lock.broken``,
``usv-dvc.lock.broken``). The next ``dvc repro`` restores the dropped stages from DVC's run-cache
without rerunning them (those with plain uncached outputs, the report stages, run again).

A lock that DVC reads is left as it is; so is a missing one.

DVC also rewrites ``.dvc/tmp/rwlock`` in place (the outputs each running DVC process reads or
writes) when a stage starts and ends; a kill in that window leaves it empty or cut short, and every
later ``dvc repro`` stops with ``Unable to read RWLock-file '.dvc/tmp/rwlock'. JSON structure is
corrupted`` (the fault soak of tests/e2e met it). An unreadable one records no process that could
still use it: it is moved aside to ``.dvc/tmp/rwlock.broken`` and DVC starts a fresh one. A
readable one is left to DVC, which skips the entries of processes that no longer run.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
from pathlib import Path

from pipeline.common.io import write_text

_STAGE = re.compile(r"^  [^\s#][^:]*:\s*$")  # a stage's first line under `stages:`

PIPELINES = (Path("dvc.yaml"), Path("usv/dvc.yaml"))
"""the repository's stage files: the root's (the navigation study, and the USV report) and the USV
study's; DVC keeps one lock beside each and rewrites it whole after every stage of that file"""
LOCKS = tuple(p.with_suffix(".lock") for p in PIPELINES)
RWLOCK = Path(".dvc/tmp/rwlock")


def problem(text: str) -> str | None:
    """None if DVC accepts ``text`` as a lock file (its own parser and schema), else why not."""
    from dvc.schema import COMPILED_LOCKFILE_SCHEMA

    try:
        import yaml  # libyaml first: ~8x faster than DVC's parser on a lock of 136 stages

        COMPILED_LOCKFILE_SCHEMA(yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)) or {})
        return None
    except Exception:
        pass
    from dvc.utils.serialize import parse_yaml

    try:
        COMPILED_LOCKFILE_SCHEMA(parse_yaml(text, "dvc.lock") or {})
        return None
    except Exception as exc:
        return " ".join(str(exc).split())[:200] or type(exc).__name__


def repair(path: Path, backup: Path | None = None) -> str | None:
    """Repair the lock file ``path`` in place if DVC cannot read it; returns a one-line account of
    what was kept and dropped, or None when there was nothing to do."""
    if not path.exists():
        return None
    text = path.read_text(encoding="utf-8", errors="replace")
    why = problem(text)
    if why is None:
        return None
    lines = text.splitlines(keepends=True)
    starts = [i for i, line in enumerate(lines) if _STAGE.match(line)]
    names = [lines[i].strip().rstrip(":") for i in starts]
    # the entry a kill cut is the last one written: try without it, then without the one before...
    kept = next((k for k in range(len(starts) - 1, 0, -1) if problem("".join(lines[: starts[k]])) is None), 0)
    if backup is None:
        root = next((d for d in (path.parent.resolve(), *path.parent.resolve().parents) if (d / ".dvc").is_dir()),
                    path.parent.resolve())
        backup = root / ".dvc" / "tmp" / (str(path.resolve().relative_to(root)).replace("/", "-") + ".broken")
    backup.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(path, backup)
    dropped = names[kept:]
    if kept:
        write_text(path, "".join(lines[: starts[kept]]))
    else:
        path.unlink()
    return (f"{path}: cut short ({why}); kept {kept} whole stage records, dropped "
            f"{len(dropped)}{' (' + ', '.join(dropped[:3]) + (', ...' if len(dropped) > 3 else '') + ')' if dropped else ''}"
            f"; the broken file is {backup}; `dvc repro` restores the dropped stages from the run-cache")


def repair_rwlock(path: Path = RWLOCK) -> str | None:
    """Move DVC's output-lock record ``path`` aside if it is not JSON (module docstring); returns a
    one-line account, or None when there was nothing to do."""
    if not path.exists():
        return None
    try:
        json.loads(path.read_text(encoding="utf-8", errors="replace"))
        return None
    except json.JSONDecodeError as exc:
        why = f"{exc.msg} at byte {exc.pos}" if path.stat().st_size else "empty"
    backup = path.with_name(path.name + ".broken")
    path.replace(backup)
    return f"{path}: unreadable ({why}), a write cut short; moved to {backup}, DVC starts a fresh one"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--lock", type=Path, action="append",
                        help=f"a lock file to repair (repeatable; default: {', '.join(map(str, LOCKS))})")
    args = parser.parse_args(argv)
    for note in [*(repair(lock) for lock in args.lock or LOCKS), repair_rwlock()]:
        if note:
            print(note)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
