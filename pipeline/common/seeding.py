"""Derived seeds: one global seed per config section, a stable sub-seed per named thing."""

from __future__ import annotations

import zlib


def derive_seed(seed: int, *names: object) -> int:
    """A 63-bit seed from ``seed`` and names (scene, schedule, ...), stable across runs and
    machines (CRC-32 of the names, not Python's salted ``hash``)."""
    key = "/".join(str(n) for n in names).encode()
    return (int(seed) * 1_000_003 + zlib.crc32(key)) % 2**63
