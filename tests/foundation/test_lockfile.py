"""A dvc.lock cut short by a kill while DVC rewrote it is repaired to the whole stage records
before the cut; a lock DVC reads is left alone. Cut at seeded offsets of the committed lock."""

from __future__ import annotations

import random
from pathlib import Path

import pytest
import yaml

from pipeline.lockfile import LOCKS, PIPELINES, main, problem, repair

ROOT = Path(__file__).resolve().parents[2]
LOCK = ROOT / "dvc.lock"


def _stages(text: str) -> dict:
    return (yaml.load(text, Loader=yaml.CSafeLoader) or {}).get("stages") or {}


def test_a_lock_dvc_reads_is_left_as_it_is(tmp_path):
    lock = tmp_path / "dvc.lock"
    lock.write_bytes(LOCK.read_bytes())
    assert repair(lock) is None and lock.read_bytes() == LOCK.read_bytes()
    assert repair(tmp_path / "missing.lock") is None


@pytest.mark.parametrize("k", range(3))
def test_a_lock_cut_anywhere_keeps_every_whole_stage_before_the_cut(tmp_path, k):
    full = LOCK.read_text()
    original = _stages(full)
    # DVC's `open(..., "w+")`, then a partial write: at a seeded offset, moved into the next list
    # item's key ("- p"), which no lock schema accepts (a cut inside a value, "md5: 3b7a", can
    # still read: DVC then sees a changed stage and reruns it, which needs no repair)
    start = random.Random(17 + k).randrange(len(full) // 20, len(full) - len(full) // 20)
    cut = full.index("\n    - path:", start) + len("\n    - p")
    lock = tmp_path / "dvc.lock"
    lock.write_text(full[:cut])
    assert problem(full[:cut]) is not None
    note = repair(lock, backup=tmp_path / "broken")
    assert note and "kept" in note and "run-cache" in note
    assert (tmp_path / "broken").read_text() == full[:cut]  # nothing destroyed
    repaired = lock.read_text()
    assert problem(repaired) is None
    kept = _stages(repaired)
    assert kept and all(kept[name] == original[name] for name in kept)  # whole records, unchanged
    names = list(original)
    # exactly the stages whose records ended before the cut (the one cut, and those after it, go)
    ended = [n for n, after in zip(names, names[1:]) if full.index(f"\n  {after}:\n") < cut]
    assert list(kept) == ended


def test_a_lock_cut_before_its_first_stage_is_removed(tmp_path):
    lock = tmp_path / "dvc.lock"
    lock.write_text("schema: '2.0'\nstag")
    note = repair(lock, backup=tmp_path / "broken")
    assert note and "kept 0" in note and not lock.exists() and (tmp_path / "broken").exists()


def test_the_lock_list_is_every_stage_file_of_the_repository():
    found = sorted(p.relative_to(ROOT) for p in ROOT.glob("**/dvc.yaml")
                   if not any(part.startswith(".") or part in ("node_modules",) for part in p.relative_to(ROOT).parts))
    assert found == sorted(PIPELINES)
    assert [str(lock) for lock in LOCKS] == ["dvc.lock", "usv/dvc.lock"]


def test_every_lock_is_repaired_by_default_each_with_its_own_backup(tmp_path, monkeypatch):
    (tmp_path / ".dvc" / "tmp").mkdir(parents=True)
    (tmp_path / "usv").mkdir()
    whole = LOCK.read_text()
    cut = whole.index("\n    - path:", len(whole) // 2) + len("\n    - p")
    (tmp_path / "dvc.lock").write_text(whole)  # DVC reads it: left alone
    (tmp_path / "usv" / "dvc.lock").write_text(whole[:cut])
    monkeypatch.chdir(tmp_path)
    assert main([]) == 0
    assert (tmp_path / "dvc.lock").read_text() == whole
    assert problem((tmp_path / "usv" / "dvc.lock").read_text()) is None
    assert (tmp_path / ".dvc" / "tmp" / "usv-dvc.lock.broken").read_text() == whole[:cut]
    assert not (tmp_path / "usv" / ".dvc").exists()


@pytest.mark.parametrize("written, whole", [("", False), ('{"write": {"data/scenes/a.h5": {"pid": 4', False),
                                            ('{"read": {}, "write": {}}', True)])
def test_an_output_lock_record_cut_short_is_moved_aside_and_dvc_reads_its_record_again(tmp_path, monkeypatch, written,
                                                                                        whole):
    # DVC rewrites .dvc/tmp/rwlock in place; a kill mid-write leaves it empty or cut, and DVC's own
    # reader (what every `dvc repro` calls first) then refuses it; a whole one is left alone
    from dvc.fs import localfs
    from dvc.rwlock import RWLockFileCorruptedError, _edit_rwlock

    tmp = tmp_path / ".dvc" / "tmp"
    tmp.mkdir(parents=True)
    (tmp / "rwlock").write_text(written)
    monkeypatch.chdir(tmp_path)
    if not whole:
        with pytest.raises(RWLockFileCorruptedError):
            with _edit_rwlock(str(tmp), localfs, False):
                pass
    assert main([]) == 0
    assert (tmp / "rwlock").exists() == whole and (tmp / "rwlock.broken").exists() == (not whole)
    if not whole:
        assert (tmp / "rwlock.broken").read_text() == written
    with _edit_rwlock(str(tmp), localfs, False) as lock:  # DVC reads (or starts) its record again
        assert not lock["write"]
