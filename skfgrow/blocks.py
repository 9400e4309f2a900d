"""Element blocks: the one loop that every blocked array evaluation shares.

Whole-mesh component arrays (several MB at 30k elements) stream through
memory; evaluated over blocks of a few thousand elements they stay in cache
and give the same values (docs/benchmarks.md, "Blocked component
arithmetic").
"""
from __future__ import annotations

from typing import Iterator

__all__ = ["block_ranges"]


def block_ranges(n: int, size: int) -> Iterator[tuple[int, int]]:
    """Yield ``(start, stop)`` covering ``range(n)`` in consecutive blocks of ``size``.

    The last block is shorter when ``size`` does not divide ``n``; ``n = 0``
    yields nothing.  ``size`` must be a positive integer.
    """
    n, size = int(n), int(size)
    if size < 1:
        raise ValueError(f"block size must be >= 1, got {size}")
    for start in range(0, n, size):
        yield start, min(n, start + size)
