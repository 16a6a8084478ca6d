"""Splitting pair loops into race-free work items, and reducing item rows to a patch matrix.

Shared by the boundary and facet-quadrature assemblies (see ``_kernels_boundary``'s docstring for
the scheme). Items are runs of at most ``chunk`` consecutive pieces of one patch. An item pairs its
pieces with all later ones, so cost falls from the first item to the last; numba's ``prange``
hands each thread one contiguous block of iterations (``numba.set_parallel_chunksize`` did not
rebalance this under the OpenMP layer), so the items are *folded*, ordered first, last, second,
second to last, ..., which makes every contiguous block cost about the same.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

#: Target number of work items (beyond one per patch): enough for evenly costed folded blocks.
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
        In folded order (see the module docstring).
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
    folded = fold(len(item_patch))
    return (np.ascontiguousarray(item_first[folded], dtype=np.int64),
            np.ascontiguousarray(item_stop[folded], dtype=np.int64), np.ascontiguousarray(item_patch[folded]))


def fold(count: int) -> np.ndarray:
    """(count,) int64 order 0, count − 1, 1, count − 2, ...: heavy and light items alternate."""
    order = np.empty(count, dtype=np.int64)
    order[0::2] = np.arange((count + 1) // 2)
    order[1::2] = np.arange(count - 1, (count + 1) // 2 - 1, -1)
    return order


def patch_stops(sorted_patch: np.ndarray, n_patches: int) -> np.ndarray:
    """(n,) int64: index one past the last piece of each patch in the sorted order."""
    return np.searchsorted(sorted_patch, np.arange(n_patches), side="right").astype(np.int64)


def reduce_upper(item_rows: np.ndarray, item_patch: np.ndarray, n_patches: int) -> np.ndarray:
    """Sum item rows into patch rows and mirror the strict upper triangle.

    Parameters
    ----------
    item_rows : (T, n) float64
        Item t's sums for columns j ≥ item_patch[t] (the lower part is zero).
    item_patch : (T,) int64

    Returns
    -------
    (n, n) float64, symmetric
    """
    return _reduce_and_mirror(np.ascontiguousarray(item_rows), np.ascontiguousarray(item_patch, dtype=np.int64),
                              n_patches)


@njit(cache=True)
def _reduce_and_mirror(item_rows, item_patch, n_patches):
    # Serial and in place: one (n, n) output, no temporary copies of it (Q can be large).
    out = np.zeros((n_patches, n_patches))
    for t in range(item_rows.shape[0]):
        i = item_patch[t]
        for j in range(i, n_patches):
            out[i, j] += item_rows[t, j]
    for i in range(n_patches):
        for j in range(i + 1, n_patches):
            out[j, i] = out[i, j]
    return out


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
