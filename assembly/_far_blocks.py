"""Well-separated blocks of boundary segments, evaluated as dense tensor-Gauss sums (3D boundary method).

The segments, sorted by patch, are cut into *chunks* of at most ``FAR_CHUNK`` consecutive segments
of one patch. Two chunks are *far* when the distance D between their bounding boxes is at least
``ADAPTIVE_ETA`` × the longest segment of either. Then every segment pair between them would take
the per-pair kernel's tensor Gauss branch anyway, and one point count n, chosen for the pair's
softened box distance sqrt(D² + ε²) and its longest segment, gives every segment pair at least the
points (and so the error bound) the per-pair kernel would choose. A far chunk pair is then one
branch-free double loop over n points per segment on both sides, which vectorizes; the per-pair
kernel skips it. D > 0 by construction, so far chunks never share boundary (Λ is not affected).
"""

from __future__ import annotations

import numpy as np

from assembly._work import fold

#: Segments per chunk: small enough for tight boxes, large enough for long vectorized loops.
FAR_CHUNK = 16


class FarBlocks:
    """Chunks, their far pairs, and the Gauss points the far-pair kernel reads.

    ``chunk=None`` makes one chunk per patch and no far pairs (every pair goes to the per-pair kernel).

    Attributes
    ----------
    segment_chunk : (m,) int64
        Chunk of each segment (chunks are runs of the patch-sorted segments).
    chunk_start, chunk_stop : (c,) int64
    chunk_patch : (c,) int64
    far : (c, c) uint8
        1 where the chunk pair is far (symmetric, zero diagonal).
    pair_first, pair_second, pair_points : (P,) int64
        Far chunk pairs (first < second) and their Gauss points per segment, in folded cost order.
    px, py, pz, tx, ty, tz : (N,) float64
        Gauss points of every segment for every point count used, and dl·w at them: the points of
        segment k at count n are ``level_offset[n − 1] + k·n + g``, g < n.
    level_offset : (order,) int64
        −1 for point counts no far pair uses.
    """

    def __init__(self, starts, vectors, lengths, segment_patch, eps_abs, nodes, weights, rho_thresholds, eta,
                 chunk=FAR_CHUNK):
        m = len(lengths)
        order = nodes.shape[0]
        enabled = chunk is not None
        self.segment_chunk, self.chunk_start, self.chunk_stop, self.chunk_patch = _chunks(
            segment_patch, chunk if enabled else max(m, 1))
        c = len(self.chunk_start)
        ends = starts + vectors
        lo = np.minimum.reduceat(np.minimum(starts, ends), self.chunk_start, axis=0) if m else np.zeros((0, 3))
        hi = np.maximum.reduceat(np.maximum(starts, ends), self.chunk_start, axis=0) if m else np.zeros((0, 3))
        longest = np.maximum.reduceat(lengths, self.chunk_start) if m else np.zeros(0)
        first, second = np.triu_indices(c, 1)
        separation = np.maximum(0.0, np.maximum(lo[first] - hi[second], lo[second] - hi[first]))
        distance = np.linalg.norm(separation, axis=1)  # (pairs,) lower bound on every segment distance
        span = np.maximum(longest[first], longest[second])
        is_far = (distance > 0.0) & (distance >= eta * span) & enabled
        first, second, distance, span = first[is_far], second[is_far], distance[is_far], span[is_far]
        delta = 2.0 * np.sqrt(distance**2 + eps_abs**2) / span
        rho = delta + np.sqrt(delta * delta + 1.0)
        # fewest n with rho ≥ rho_thresholds[n − 1] (decreasing), else order
        enough = rho[:, None] >= rho_thresholds[None, : order - 1]
        points = np.where(enough.any(axis=1), np.argmax(enough, axis=1) + 1, order).astype(np.int64)

        self.far = np.zeros((c, c), np.uint8)
        self.far[first, second] = 1
        self.far[second, first] = 1
        sizes = self.chunk_stop - self.chunk_start
        cost = sizes[first] * sizes[second] * points**2
        by_cost = np.argsort(-cost, kind="stable")[fold(len(cost))] if len(cost) else np.zeros(0, np.int64)
        self.pair_first = np.ascontiguousarray(first[by_cost], np.int64)
        self.pair_second = np.ascontiguousarray(second[by_cost], np.int64)
        self.pair_points = np.ascontiguousarray(points[by_cost], np.int64)
        self.n_segment_pairs = int((sizes[first] * sizes[second]).sum())

        self.level_offset = np.full(order, -1, np.int64)
        blocks, at = [], 0
        for n in np.unique(points).tolist():
            u = nodes[n - 1, :n]
            w = weights[n - 1, :n]
            blocks.append((starts[:, None, :] + u[None, :, None] * vectors[:, None, :],
                           w[None, :, None] * vectors[:, None, :]))
            self.level_offset[n - 1] = at
            at += m * n
        positions = np.concatenate([b[0].reshape(-1, 3) for b in blocks]) if blocks else np.zeros((0, 3))
        tangents = np.concatenate([b[1].reshape(-1, 3) for b in blocks]) if blocks else np.zeros((0, 3))
        self.px, self.py, self.pz = (np.ascontiguousarray(positions[:, k]) for k in range(3))
        self.tx, self.ty, self.tz = (np.ascontiguousarray(tangents[:, k]) for k in range(3))

    @property
    def n_pairs(self) -> int:
        return len(self.pair_first)

    def add_to(self, neumann: np.ndarray, values: np.ndarray) -> None:
        """Add far-pair sums (P,) into the symmetric patch matrix ``neumann`` (n, n), in place."""
        i = self.chunk_patch[self.pair_first]
        j = self.chunk_patch[self.pair_second]
        np.add.at(neumann, (i, j), values)
        np.add.at(neumann, (j, i), values)


def _chunks(segment_patch: np.ndarray, chunk: int):
    """Runs of ≤ ``chunk`` consecutive segments of one patch: (segment_chunk, start, stop, patch)."""
    m = len(segment_patch)
    if m == 0:
        empty = np.zeros(0, np.int64)
        return empty, empty, empty, empty
    new_patch = np.ones(m, bool)
    new_patch[1:] = segment_patch[1:] != segment_patch[:-1]
    patch_first = np.maximum.accumulate(np.where(new_patch, np.arange(m), 0))
    starts_here = new_patch | ((np.arange(m) - patch_first) % chunk == 0)
    segment_chunk = np.cumsum(starts_here) - 1
    chunk_start = np.nonzero(starts_here)[0]
    chunk_stop = np.append(chunk_start[1:], m)
    return (segment_chunk.astype(np.int64), chunk_start.astype(np.int64), chunk_stop.astype(np.int64),
            segment_patch[chunk_start].astype(np.int64))
