"""The benchmarks' one timing helper (imported as ``timing`` by the scripts beside it)."""

from __future__ import annotations

import statistics
import time

__all__ = ["median_time"]


def median_time(fn, repeats: int):
    """(median seconds, last result) of ``repeats`` calls of ``fn()`` (at least one)."""
    times, result = [], None
    for _ in range(max(1, int(repeats))):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result
