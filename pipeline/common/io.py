"""Atomic output writing: a stage that fails leaves no result behind.

Every output is written under a temporary name in the destination's own directory and renamed
into place only when the writer finished without an exception, so DVC never caches a half-written
file and an existing good output is never destroyed by a failed run.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Iterator

from pipeline.common.errors import InputError


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, directory: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    With ``directory=True`` the temporary path is an (empty, existing) directory, and a
    previous directory at ``path`` is replaced whole. On an exception the temporary file or
    directory is removed and ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if directory:
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    else:
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
        tmp = Path(name)
    try:
        yield tmp
        if directory:
            if path.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".old", dir=path.parent))
                os.replace(path, old / "x")
                os.replace(tmp, path)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(tmp, path)
        else:
            os.replace(tmp, path)
    except BaseException:
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        elif tmp.exists():
            tmp.unlink()
        raise


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json(path: str | os.PathLike, obj: Any) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


class UnsafeFile(InputError):
    """A model or checkpoint whose pickle names code to run (a global torch's weights-only reader
    does not allow)."""


def load_torch(path: str | os.PathLike) -> Any:
    """``torch.load`` that refuses any pickle needing code beyond tensors, numbers, text and
    containers (a model or checkpoint from someone else's remote cannot run anything here);
    raises :class:`UnsafeFile` naming what the file asked for."""
    import pickle
    import re

    import torch

    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        found = re.search(r"GLOBAL (\S+)", str(exc))  # a callable or class the pickle names
        if found is None:  # not a pickle torch can read at all (empty, truncated, text)
            raise
        raise UnsafeFile(f"it asks to run {found.group(1)} when loaded, and only tensors, numbers and text "
                         "are loaded") from None


def first_line(exc: BaseException, limit: int = 100) -> str:
    """The first line of an exception's message, cut to ``limit`` characters, for a one-line error."""
    return (str(exc).strip() or "no detail").splitlines()[0][:limit]


@contextlib.contextmanager
def reading_torch_file(path: str | os.PathLike, what: str, remedy: str) -> Iterator[None]:
    """Around reading the torch file ``path`` and rebuilding ``what`` from it: a pickle that would run
    code, or any other failure (missing, truncated, another kind of file), becomes one
    :class:`InputError` line naming the file and ending in ``remedy``."""
    try:
        yield
    except UnsafeFile as exc:
        raise InputError(f"{path}: refused: {exc}; {remedy}") from None
    except Exception as exc:  # torch raises EOFError, RuntimeError, UnpicklingError, KeyError...
        raise InputError(f"{path}: not a readable {what} ({type(exc).__name__}: {first_line(exc)}); {remedy}") from None


def save_torch(path: str | os.PathLike, obj: Any) -> None:
    """``torch.save(obj)`` to ``path`` atomically. Through a file object: given a path, torch.save
    names the zip's root folder after the (here temporary) file, so equal weights would get
    different bytes and rerun every stage downstream."""
    import torch

    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        torch.save(obj, fh)
