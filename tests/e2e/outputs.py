"""Compare the DVC outputs of two runs of the pipeline, byte for byte where nothing but the
computation decides the bytes, with the wall-clock fields masked where the clock is part of a
file (training seconds, frames per second, dvclive's timestamps, a dump's build time), and the
flag saying a training run resumed.

Used by the end-to-end tests: an interrupted-and-resumed run must give what an uninterrupted one
gives, and a change that claims to leave the results alone can be checked the same way.
"""

from __future__ import annotations

import io
import json
import re
from pathlib import Path

# A key or column that says how the run went, not what it computed: a clock reading, a rate per
# second, or whether training resumed from a checkpoint (phases.json records it, so a reader of a
# committed run knows it was interrupted). A table column in seconds says so in its header:
# "build (s)".
HOW_IT_RAN = re.compile(r"(seconds|wall|timestamp|elapsed|per_s(ec)?$|_s$|fps|per_second|/s\b|minutes|^resumed$"
                        r"|\(s\)\s*$)", re.I)
# Figures drawn against the clock: evaluation against training seconds (its data is compared
# through the CSV beside it, seconds masked).
CLOCK_FILES = re.compile(r"learning_curves\.png$")
# Lines of a Markdown report that state a wall time ("12.3 s", "4 min", "1,234 frames/s").
CLOCK_LINE = re.compile(r"\d\s*(s|min|h|frames/s|steps/s|seconds)\b")


def output_files(repo: Path) -> list[str]:
    """Every file under a DVC output of ``repo``'s stages (repository-relative, sorted)."""
    from dvc.repo import Repo

    with Repo(str(repo)) as r:
        outs = sorted({o.def_path for s in r.index.stages for o in s.outs})
    files: set[str] = set()
    for out in outs:
        p = repo / out
        if p.is_dir():
            files |= {str(f.relative_to(repo)) for f in p.rglob("*") if f.is_file()}
        elif p.exists():
            files.add(out)
    return sorted(files)


def masked(obj):
    """``obj`` (parsed JSON) without the keys that say how the run went (:data:`HOW_IT_RAN`)."""
    if isinstance(obj, dict):
        return {k: masked(v) for k, v in obj.items() if not HOW_IT_RAN.search(str(k))}
    if isinstance(obj, list):
        return [masked(v) for v in obj]
    return obj


def _table(data: bytes, sep: str):
    import pandas as pd

    df = pd.read_csv(io.BytesIO(data), sep=sep)
    return df[[c for c in df.columns if not HOW_IT_RAN.search(str(c))]].to_csv(index=False)


def _h5(path: Path):
    import h5py
    import numpy as np

    out = {}
    with h5py.File(path, "r") as fh:
        out["attrs"] = {k: str(v) for k, v in fh.attrs.items() if not HOW_IT_RAN.search(k)}
        for k in fh:
            out[k] = np.asarray(fh[k][()]).tobytes()
    return out


def _markdown(text: str) -> list[str]:
    """Lines of a Markdown report without those stating a wall time, and without the cells of a
    table column whose header names one ("wall time per phase (s)")."""
    out, clock_cols = [], set()
    for line in text.splitlines():
        if line.startswith("|"):
            cells = line.strip().strip("|").split("|")
            if not clock_cols and not set(line) <= set("|-: "):
                clock_cols = {i for i, c in enumerate(cells) if HOW_IT_RAN.search(c)} or {-1}
            line = "|".join(c for i, c in enumerate(cells) if i not in clock_cols)
        else:
            clock_cols = set()
            if CLOCK_LINE.search(line):
                continue
        out.append(line)
    return out


def _end_state(path: Path):
    """A training end state (``models/nav/.end/``) with its clock fields masked: the log and phase
    records it carries hold training seconds, so its bytes differ between equal runs."""
    import numpy as np
    import torch

    from pipeline.nav.train import read_checkpoint

    def plain(obj):
        if isinstance(obj, dict):
            return {k: plain(v) for k, v in obj.items() if not HOW_IT_RAN.search(str(k))}
        if isinstance(obj, (list, tuple)):
            return [plain(v) for v in obj]
        if isinstance(obj, torch.Tensor):
            return (str(obj.dtype), tuple(obj.shape), obj.numpy().tobytes())
        if isinstance(obj, np.ndarray):
            return (str(obj.dtype), obj.shape, obj.tobytes())
        return obj
    return plain(read_checkpoint(path))


def normalised(path: Path):
    """What of ``path`` is compared: its bytes, or its content with the clock masked."""
    data = path.read_bytes()
    name = path.name
    if name.endswith(".json"):
        return masked(json.loads(data))
    if name.endswith(".csv"):
        return _table(data, ",")
    if name.endswith(".tsv"):
        return _table(data, "\t")
    if name.endswith(".h5"):
        return _h5(path)
    if name.endswith(".md"):
        return _markdown(data.decode())
    if name.endswith(".pt") and ".end" in path.parts:
        return _end_state(path)
    return data


def differing(a: Path, b: Path, *, part: bool = False) -> tuple[list[str], int]:
    """Output files that differ between repos ``a`` and ``b`` (or exist in one only), and how many
    were compared. ``part``: ``b`` ran part of ``a``'s graph (``dvc repro TARGETS``), so only
    ``b``'s files are compared, each of which ``a`` must hold too."""
    fa, fb = output_files(a), output_files(b)
    diff = sorted(set(fb) - set(fa) if part else set(fa) ^ set(fb))
    both = sorted(set(fa) & set(fb))
    for rel in both:
        if CLOCK_FILES.search(rel):
            continue
        if normalised(a / rel) != normalised(b / rel):
            diff.append(rel)
    return diff, len(both)
