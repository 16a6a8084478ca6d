"""Segment trees of long boundary loops and their proxy points (3D boundary method, issue 13).

For patches whose boundaries have hundreds of segments, the patch pairs the multipole far field
leaves are evaluated by a dual traversal of two binary trees over the patches' segments
(``_kernels_tree._tree_pairs_3d``). A tree node is a run of consecutive segments of one patch
(``TREE_LEAF`` at the leaves, doubling per level, loop by loop since boundary edges come
ordered along their loops). Each node has an oriented box (principal axes of its segment ends)
and *proxy points*: a tensor grid of Chebyshev points in that box, n_k along axis k, with vector
weights W_g = ∫_node ℓ_g(x) dx (ℓ_g the tensor Lagrange polynomial of point g, integrated exactly
over every segment). For x far from the node, ∫_node K(x − x′) dx′ ≈ Σ_g K(x − y_g) W_g, so two
well-separated nodes interact through n_A × n_B kernel evaluations, however many segments they
hold. Node pairs that are not separated enough are split; leaf pairs go to the exact per-pair
kernel (``_kernels_boundary._segment_pair``), so Λ is found as before.

Error estimate (checked against the direct kernel in the tests): with s the softened distance
between the two nodes' bounding spheres and h_k a node's half-extents, K is analytic in y_k inside
the Bernstein ellipse of δ_k = s/(2h_k) (a margin of half the distance), where |K| ≤ 2/s, so
Chebyshev interpolation (degree n_k − 1) errs by at most e_k = 4ρ_k^(1−n_k)/(ρ_k − 1) per axis, ρ_k = δ_k + sqrt(δ_k² + 1),
and the tensor interpolant by Σ_k e_k Π_{j≠k} Λ(n_j) (Λ(n) = 1 + (2/π) ln n bounds the Lebesgue
constant of the other axes). A node pair's error is at most L_A L_B (2/s) times the sum of the
two nodes' bounds, and it is
accepted when this is ≤ far_tol × L_A L_B × min(1/s_far, a_i a_j/s_ij³): relative to the size of
the pair's own sum (s_far the largest distance between the nodes) and to the patch pair's entry
scale σ_ij (whose loops cancel in the far field), so the sum over all node pairs stays below
far_tol times the entry's scale.
"""

from __future__ import annotations

import math

import numpy as np

from assembly._far_blocks import _chunks
from assembly._kernels_tree import _proxy_weights
from assembly._work import fold
from assembly.quadrature_rules import gauss_legendre_table

#: Segments per leaf node.
TREE_LEAF = 8
#: Nodes of at most this many segments may be evaluated as one tensor Gauss block.
BLOCK_MAX_SEGMENTS = 64
#: The tree is used by default when patches have at least this many boundary segments on average.
TREE_MIN_MEAN_SEGMENTS = 100
#: Proxies are designed for separations s ≥ PROXY_KAPPA × the node's largest half-extent.
PROXY_KAPPA = 8.0
#: Most Chebyshev points per axis, and per node.
PROXY_MAX_PER_AXIS = 16
PROXY_MAX_POINTS = 600
#: A node gets proxies only if they are at most this many times its segment count (else the
#: per-segment kernels are cheaper and the node is always split).
PROXY_MAX_PER_SEGMENT = 2


def chebyshev_points(n_max: int) -> np.ndarray:
    """(n_max, n_max) float64: row n − 1 holds the n Chebyshev points cos((2a + 1)π/(2n)), a < n."""
    table = np.zeros((n_max, n_max))
    for n in range(1, n_max + 1):
        table[n - 1, :n] = np.cos((2.0 * np.arange(n) + 1.0) * math.pi / (2.0 * n))
    return table


def axis_error(half, s, n):
    """Chebyshev interpolation error bound per axis for n points (degree n − 1), 4ρ^(1−n)/(ρ − 1), δ = s/(2·half).

    0 where half = 0 (the node is flat along that axis and one point is exact).
    """
    half = np.asarray(half, dtype=np.float64)
    with np.errstate(divide="ignore"):
        delta = np.where(half > 0.0, s / (2.0 * np.where(half > 0.0, half, 1.0)), np.inf)
    rho = delta + np.sqrt(delta * delta + 1.0)
    with np.errstate(over="ignore", invalid="ignore"):
        bound = np.where(np.isfinite(rho), 4.0 * rho ** (1.0 - np.asarray(n, np.float64)) / (rho - 1.0), 0.0)
    return bound


def lebesgue(n):
    """Bound on the Lebesgue constant of n Chebyshev points, 1 + (2/π) ln n."""
    return 1.0 + (2.0 / math.pi) * np.log(np.asarray(n, np.float64))


def interpolation_error(half, s, n_axis):
    """Tensor Chebyshev interpolation error bound of one node, relative to max |K|: Σ_k e_k Π_{j≠k} Λ(n_j).

    half, n_axis : (..., 3); s : broadcastable to (..., 1).
    """
    e = axis_error(half, s, n_axis)
    lam = lebesgue(n_axis)
    return (e * np.prod(lam, axis=-1, keepdims=True) / lam).sum(axis=-1)


def proxy_counts(half: np.ndarray, target: float) -> np.ndarray:
    """(N, 3) int64: fewest points per axis with axis_error × Λ² ≤ target/6 at s = PROXY_KAPPA × max half-extent."""
    s = PROXY_KAPPA * half.max(axis=1, keepdims=True)  # (N, 1)
    counts = np.full(half.shape, PROXY_MAX_PER_AXIS, np.int64)
    done = np.zeros(half.shape, bool)
    slack = lebesgue(PROXY_MAX_PER_AXIS) ** 2
    for n in range(1, PROXY_MAX_PER_AXIS + 1):
        ok = ~done & (axis_error(half, s, n) * slack <= target / 6.0)
        counts[ok] = n
        done |= ok
    return counts


class SegmentTree:
    """Binary trees over each patch's segments (sorted by patch, loop by loop) with proxy points.

    Attributes
    ----------
    top : (n,) int64
        Root node of each patch (−1 for patches without segments).
    start, stop : (N,) int64
        Segment range of each node.
    child0, child1 : (N,) int64
        Children (−1 if none; a node with one child has child1 = −1; leaves have both −1).
    center : (N, 3) float64
        Centre of the oriented box.
    axes : (N, 3, 3) float64
        axes[node, k] is the unit direction of box axis k.
    half : (N, 3) float64
        Half-extents along the axes.
    radius : (N,) float64
        |half|: the box lies in the ball of this radius about the centre.
    length, longest : (N,) float64
        Total segment length, longest segment.
    box_lo, box_hi : (N, 3) float64
        Axis-aligned bounding box of the node's segments (for the distance of tensor blocks).
    n_axis : (N, 3) int64
        Proxy points per axis; proxy_count = product, 0 for nodes without proxies.
    proxy_offset, proxy_count : (N,) int64
    px, py, pz, wx, wy, wz : (G,) float64
        Proxy points and their vector weights.
    """

    def __init__(self, starts, vectors, lengths, segment_patch, n_patches, far_tol, leaf=TREE_LEAF):
        m = len(lengths)
        ends = starts + vectors
        counts = np.bincount(segment_patch, minlength=n_patches) if m else np.zeros(n_patches, np.int64)
        levels = []  # (start, stop, patch) per level
        size = int(leaf)
        prev = 0
        while True:
            start, stop, patch = _chunks(segment_patch, size) if m else (np.zeros(0, np.int64),) * 3
            keep = counts[patch] > prev if levels else np.ones(len(start), bool)
            levels.append((start[keep], stop[keep], patch[keep]))
            if not np.any(counts > size):
                break
            prev = size
            size *= 2
        offsets = np.cumsum([0] + [len(level[0]) for level in levels])
        self.start = np.concatenate([level[0] for level in levels]).astype(np.int64)
        self.stop = np.concatenate([level[1] for level in levels]).astype(np.int64)
        patch = np.concatenate([level[2] for level in levels]).astype(np.int64)
        n_nodes = len(self.start)
        self.child0 = np.full(n_nodes, -1, np.int64)
        self.child1 = np.full(n_nodes, -1, np.int64)
        for level in range(1, len(levels)):
            below = levels[level - 1][0]
            here = slice(offsets[level], offsets[level + 1])
            first = np.searchsorted(below, self.start[here])
            self.child0[here] = offsets[level - 1] + first
            half_size = leaf * 2 ** (level - 1)
            second_start = self.start[here] + half_size
            has_second = second_start < self.stop[here]
            at = np.minimum(first + 1, len(below) - 1)
            self.child1[here] = np.where(has_second, offsets[level - 1] + at, -1)
        # roots: the node of each patch at the lowest level where it is one chunk
        self.top = np.full(n_patches, -1, np.int64)
        whole = (self.start == np.searchsorted(segment_patch, patch, side="left")) & (
            self.stop == np.searchsorted(segment_patch, patch, side="right"))
        roots = np.nonzero(whole)[0]
        self.top[patch[roots][::-1]] = roots[::-1]  # the first (lowest-level) whole node wins
        self._set_boxes(starts, ends, lengths, n_nodes)
        self.n_axis = proxy_counts(self.half, far_tol)
        count = np.prod(self.n_axis, axis=1)
        useful = (count <= PROXY_MAX_POINTS) & (count <= PROXY_MAX_PER_SEGMENT * (self.stop - self.start))
        self.proxy_count = np.where(useful, count, 0).astype(np.int64)
        self.proxy_offset = (np.cumsum(self.proxy_count) - self.proxy_count).astype(np.int64)
        gl_nodes, gl_weights = gauss_legendre_table(int(self.n_axis.sum(axis=1).max(initial=3)))
        out = _proxy_weights(starts, vectors, self.start, self.stop, self.center, self.axes, self.half,
                             self.n_axis, self.proxy_offset, self.proxy_count, chebyshev_points(PROXY_MAX_PER_AXIS),
                             gl_nodes, gl_weights, int(self.proxy_count.sum()))
        self.px, self.py, self.pz, self.wx, self.wy, self.wz = out

    def _set_boxes(self, starts, ends, lengths, n_nodes):
        self.center = np.zeros((n_nodes, 3))
        self.axes = np.tile(np.eye(3), (n_nodes, 1, 1))
        self.half = np.zeros((n_nodes, 3))
        self.length = np.zeros(n_nodes)
        self.longest = np.zeros(n_nodes)
        self.box_lo = np.zeros((n_nodes, 3))
        self.box_hi = np.zeros((n_nodes, 3))
        if n_nodes == 0:
            return
        sizes = self.stop - self.start
        node_of = np.repeat(np.arange(n_nodes), sizes)
        seg = _ranges(self.start, sizes)
        at = np.cumsum(sizes) - sizes
        self.length = np.add.reduceat(lengths[seg], at)
        self.longest = np.maximum.reduceat(lengths[seg], at)
        self.box_lo = np.minimum.reduceat(np.minimum(starts[seg], ends[seg]), at, axis=0)
        self.box_hi = np.maximum.reduceat(np.maximum(starts[seg], ends[seg]), at, axis=0)
        a, b = starts[seg], ends[seg]
        mean = (np.add.reduceat(a, at, axis=0) + np.add.reduceat(b, at, axis=0)) / (2.0 * sizes[:, None])
        da, db = a - mean[node_of], b - mean[node_of]
        cov = np.add.reduceat(da[:, :, None] * da[:, None, :] + db[:, :, None] * db[:, None, :], at, axis=0)
        _, vecs = np.linalg.eigh(cov)  # columns, ascending eigenvalues
        self.axes = np.ascontiguousarray(np.transpose(vecs[:, :, ::-1], (0, 2, 1)))  # rows: largest first
        pa = np.einsum("mk,mjk->mj", da, self.axes[node_of])
        pb = np.einsum("mk,mjk->mj", db, self.axes[node_of])
        lo = np.minimum.reduceat(np.minimum(pa, pb), at, axis=0)
        hi = np.maximum.reduceat(np.maximum(pa, pb), at, axis=0)
        self.half = np.ascontiguousarray(0.5 * (hi - lo))
        self.center = np.ascontiguousarray(mean + np.einsum("nj,njk->nk", 0.5 * (hi + lo), self.axes))

    @property
    def radius(self) -> np.ndarray:
        return np.linalg.norm(self.half, axis=1)

    @property
    def n_nodes(self) -> int:
        return len(self.start)


def _ranges(start: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Concatenation of arange(start[t], start[t] + sizes[t]) over t, (Σ sizes,) int64."""
    total = int(sizes.sum())
    return np.arange(total) - np.repeat(np.cumsum(sizes) - sizes, sizes) + np.repeat(start, sizes)


def pair_order(first, second, centers, radii, n_segments) -> np.ndarray:
    """(P,) int64: patch pairs folded by an estimate of their traversal cost (close, long loops first)."""
    distance = np.linalg.norm(centers[first] - centers[second], axis=1)
    cost = n_segments[first] * n_segments[second] / (1.0 + distance / np.maximum(radii[first] + radii[second], 1e-300))
    return np.ascontiguousarray(np.argsort(-cost, kind="stable")[fold(len(cost))], np.int64)
