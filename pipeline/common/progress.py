"""Progress bars that suit where they are written.

On a terminal: tqdm as usual. Anywhere else (``dvc repro`` into a log, ``dvc queue logs``, CI): one
plain line per ``log_interval_s`` seconds and one at the end, instead of tqdm's carriage-return
redraws, which pile up as one unreadable line in a file.
"""

from __future__ import annotations

import io
import sys
from typing import Any

LOG_INTERVAL_S = 30.0


class _Lines(io.TextIOBase):
    """A stream for tqdm that turns its redraws into lines of the underlying stream: at most one
    per ``interval_s`` (explicit refreshes, e.g. ``set_postfix``, included), and the final one."""

    def __init__(self, stream, interval_s: float) -> None:
        self.stream, self.interval_s = stream, interval_s
        self.last = float("-inf")

    def write(self, s: str) -> int:
        import time

        text = s.replace("\r", "").strip()
        now = time.monotonic()
        if text and (now - self.last >= self.interval_s or "100%|" in text):
            self.stream.write(text + "\n")
            self.stream.flush()
            self.last = now
        return len(s)

    def flush(self) -> None:
        self.stream.flush()


def bar(iterable=None, *, stream=None, log_interval_s: float = LOG_INTERVAL_S, **kwargs: Any):
    """``tqdm(iterable, **kwargs)``, redrawn in place on a terminal, as periodic lines elsewhere."""
    from tqdm import tqdm

    stream = stream if stream is not None else sys.stderr
    if stream.isatty() or kwargs.get("disable"):
        return tqdm(iterable, file=stream, **kwargs)
    kwargs.pop("dynamic_ncols", None)
    return tqdm(iterable, file=_Lines(stream, log_interval_s), mininterval=log_interval_s,
                maxinterval=log_interval_s, ncols=120, **kwargs)
