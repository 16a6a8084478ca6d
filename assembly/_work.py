"""Splitting pair loops into race-free work items, and reducing item rows to a patch matrix.

Shared by the boundary and facet-quadrature assemblies (see ``_kernels_boundary``'s docstring for
the scheme). Items are runs of at most ``chunk`` consecutive pieces of one patch; the kernels run
them with a dynamic schedule (``numba.parallel_chunksize(1)``) because early items pair with more
pieces than late ones.
"""

from __future__ import annotations

import contextlib
import time

import numba
import numpy as np

#: Target number of work items (beyond one per patch): enough for dynamic load balancing.
TARGET_ITEMS = 512


def sort_by_patch(piece_patch: np.ndarray) -> np.ndarray:
    """Stable order (m,) int64 that sorts pieces by patch."""
    return np.argsort(piece_patch, kind="stable").astype(np.int64)


def work_items(sorted_patch: np.ndarray, n_patches: int, chunk: int | None = None):
    """Runs of ≤ ``chunk`` consecutive pieces of one patch.

    Parameters
    ----------
    sorted_patch : (m,) int64, non-decreasing
    n_patches : int
    chunk : int, optional
        Pieces per item; by default about m / TARGET_ITEMS (at least 1).

    Returns
    -------
    item_first, item_stop : (T,) int64
    item_patch : (T,) int64
    """
    m = len(sorted_patch)
    if chunk is None:
        chunk = max(1, -(-m // TARGET_ITEMS))
    patch_start = np.searchsorted(sorted_patch, np.arange(n_patches), side="left")
    patch_stop = np.searchsorted(sorted_patch, np.arange(n_patches), side="right")
    counts = patch_stop - patch_start
    n_chunks = -(-counts // chunk)  # (n,) items per patch, 0 for patches without pieces
    item_patch = np.repeat(np.arange(n_patches, dtype=np.int64), n_chunks)
    within = np.arange(len(item_patch)) - np.repeat(np.cumsum(n_chunks) - n_chunks, n_chunks)
    item_first = patch_start[item_patch] + within * chunk
    item_stop = np.minimum(item_first + chunk, patch_stop[item_patch])
    return item_first.astype(np.int64), item_stop.astype(np.int64), item_patch


def patch_stops(sorted_patch: np.ndarray, n_patches: int) -> np.ndarray:
    """(n,) int64: index one past the last piece of each patch in the sorted order."""
    return np.searchsorted(sorted_patch, np.arange(n_patches), side="right").astype(np.int64)


def reduce_upper(item_rows: np.ndarray, item_patch: np.ndarray, n_patches: int) -> np.ndarray:
    """Sum item rows into patch rows and mirror the strict upper triangle.

    Parameters
    ----------
    item_rows : (T, n) float64
        Item t's sums for columns j ≥ item_patch[t] (the lower part is zero).

    Returns
    -------
    (n, n) float64, symmetric
    """
    upper = np.zeros((n_patches, n_patches))
    np.add.at(upper, item_patch, item_rows)
    return upper + np.triu(upper, 1).T


@contextlib.contextmanager
def dynamic_schedule():
    """Run numba ``prange`` loops with chunks of one iteration taken dynamically."""
    previous = numba.get_parallel_chunksize()
    numba.set_parallel_chunksize(1)
    try:
        yield
    finally:
        numba.set_parallel_chunksize(previous)


def bounding_box_diagonal(vertices: np.ndarray) -> float:
    """Length of the diagonal of the axis-aligned bounding box of ``vertices`` (V, d)."""
    if len(vertices) == 0:
        return 0.0
    return float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))


class Stopwatch:
    """Named phase timings in nanoseconds, dwave-samplers style (``info['timing']``)."""

    def __init__(self):
        self.timing = {}
        self._last = time.perf_counter_ns()

    def lap(self, name: str) -> None:
        now = time.perf_counter_ns()
        self.timing[f"{name}_ns"] = self.timing.get(f"{name}_ns", 0) + now - self._last
        self._last = now
