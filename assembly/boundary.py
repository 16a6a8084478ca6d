"""The boundary method: Q from directed patch boundaries (MATH.md §3–§5), the default assembly.

3D: Q_ij = (1/4π) ∮∂P_i ∮∂P_j dl·dl′ / sqrt(|x − x′|² + ε²) over boundary segments.
2D: Q_ij = −(1/2π) Σ_a Σ_b c_a c_b ½ ln(|x_a − x_b|² + ε²) over endpoint charges.
Both also return Λ, the coefficient of ln(1/ε) (coincident boundaries), as a separate matrix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from assembly import _far_blocks, _loops, _tree, _validate
from assembly._kernels_boundary import _endpoint_items_2d, _far_chunk_pairs_3d, _near_units_3d
from assembly._kernels_tree import _tree_pairs_3d
from assembly._kernels_multipole import (
    TENSOR_MAX_POINTS,
    _far_pairs_3d,
    _marked_pairs,
    _mirror_and_scale,
)
from assembly._work import (
    TARGET_ITEMS,
    Stopwatch,
    bounding_box_diagonal,
    fold,
    reduce_upper,
    sort_by_patch,
    work_items,
)
from assembly.constants import (
    ADAPTIVE_ETA,
    BOUNDARY_ORDER_RANGE,
    COINCIDENCE_TOL_REL,
    DEFAULT_BOUNDARY_ORDER,
    DEFAULT_EPS_REL,
    DEFAULT_FAR_TOL,
    FAR_TOL_RANGE,
    MAX_MULTIPOLE_ORDER,
    MAX_SUBDIVISION_DEPTH,
)
from assembly.quadrature_rules import gauss_legendre_table

__all__ = ["EnergyMatrix", "CoincidentPairs", "boundary_matrix_3d", "boundary_matrix_2d", "absolute_eps", "check_eps",
           "memory_estimate"]


@dataclass(frozen=True)
class CoincidentPairs:
    """The sparse coincident-boundary matrix Λ: entries (rows[k], cols[k]) = (cols[k], rows[k]) = values[k].

    Attributes
    ----------
    rows, cols : (P,) int64
        Upper-triangle positions, rows ≤ cols.
    values : (P,) float64
    n : int
    """

    rows: np.ndarray
    cols: np.ndarray
    values: np.ndarray
    n: int

    @classmethod
    def empty(cls, n: int) -> "CoincidentPairs":
        return cls(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), int(n))

    def dense(self) -> np.ndarray:
        """(n, n) float64, symmetric (allocates n² floats)."""
        out = np.zeros((self.n, self.n))
        out[self.rows, self.cols] = self.values
        out[self.cols, self.rows] = self.values
        return out


@dataclass(frozen=True)
class EnergyMatrix:
    """An assembled energy matrix.

    Attributes
    ----------
    Q : (n, n) float64
        Symmetric, finite.
    coincident : CoincidentPairs
        Λ, the coincident-boundary matrix: Q(ε) = ln(1/ε)·Λ + Q_fin + o(1) (MATH.md §5), stored
        sparse (only patches that share boundary have entries). Empty for the facet-quadrature
        method, which has no ε.
    eps_abs, eps_rel : float
        ε in length units and relative to the bounding-box diagonal (NaN when there is no ε).
    method : str
    info : dict
        ``timing`` (``preprocessing_ns``, ``kernel_ns``, ``postprocessing_ns``) and counts
        (``n_pieces``, ``n_pairs``, ``n_evaluations``, ...).
    """

    Q: np.ndarray
    coincident: CoincidentPairs
    eps_abs: float
    eps_rel: float
    method: str
    info: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.Q.shape[0])

    @cached_property
    def Lambda(self) -> np.ndarray:
        """(n, n) float64: Λ as a dense matrix, built on first access (n² more floats)."""
        return self.coincident.dense()


_FAR_MODES = {"by-tolerance": 0, "multipole": 1, "tensor": 2}


def point_count_thresholds(order: int, eta: float) -> np.ndarray:
    """(order,) float64: ρ_limit^(order/n) for n = 1..order, ρ_limit = 2η + sqrt(4η² + 1).

    An accepted piece whose singularity has Bernstein parameter ρ ≥ entry n − 1 reaches, with n
    Gauss points, the error bound ρ_limit^(−2·order) of ``order`` points at the acceptance limit.
    """
    rho_limit = 2.0 * eta + math.sqrt(4.0 * eta * eta + 1.0)
    return rho_limit ** (order / np.arange(1, order + 1, dtype=np.float64))


def check_eps(eps) -> float:
    """ε relative to the bounding-box diagonal, checked: a float in (0, MAX_EPS_REL].

    Raises
    ------
    ValueError
        Not a number, not finite and positive, or above :data:`~assembly.constants.MAX_EPS_REL`.
    """
    return _validate.positive_eps(eps)


def absolute_eps(vertices: np.ndarray, eps_rel: float) -> tuple[float, float]:
    """(ε in length units, bounding-box diagonal) for ε given relative to the diagonal."""
    diagonal = bounding_box_diagonal(vertices)
    if not diagonal > 0.0 or not math.isfinite(diagonal):
        raise ValueError("the geometry's bounding-box diagonal is zero or overflows, so a relative eps is undefined")
    return _scaled_eps(eps_rel, diagonal), diagonal


def normalized_vertices(vertices: np.ndarray) -> tuple[np.ndarray, float]:
    """(vertices moved to the origin and scaled to a unit bounding-box diagonal, the diagonal).

    The kernels work in these units, so squared distances neither overflow nor underflow
    whatever the input's scale; the 3D Q and Λ scale with length and are multiplied back.
    """
    lo = vertices.min(axis=0)
    span = vertices.max(axis=0) - lo
    scale = float(np.max(span)) if len(vertices) else 0.0
    if not scale > 0.0 or not math.isfinite(scale):
        raise ValueError("the geometry has a zero-size bounding box (or one that overflows), so a relative eps is undefined")
    unit = (vertices - lo) / scale  # |span / scale| ≤ 1 per axis: the norm cannot overflow
    diagonal = float(np.linalg.norm(span / scale)) * scale
    if not math.isfinite(diagonal):
        raise ValueError("the geometry's bounding-box diagonal overflows a float64")
    return np.ascontiguousarray(unit / (diagonal / scale)), diagonal


def _scaled_eps(eps_rel: float, diagonal: float) -> float:
    eps_abs = eps_rel * diagonal
    if not math.isfinite(eps_abs):
        raise ValueError(f"eps = {eps_rel!r} times the bounding-box diagonal {diagonal:.3g} overflows")
    return eps_abs


def memory_estimate(n_patches: int, n_segments: int, *, dim: int = 3, dense_lambda: bool = False,
                    near_pairs: int | None = None) -> int:
    """Bytes the boundary method needs at its peak, for callers to check before assembling.

    Parameters
    ----------
    n_patches : int
        n: Q is dense (n, n) float64, 8n² bytes, and is the dominant term.
    n_segments : int
        Boundary segments (3D) or endpoints (2D).
    dim : {2, 3}
    dense_lambda : bool
        Add a dense (n, n) Λ (``EnergyMatrix.Lambda``, the energy file's ``Lambda``).
    near_pairs : int, optional
        Patch pairs left to the near kernels; by default 64 per patch.

    Returns
    -------
    int
    """
    n = int(n_patches)
    m = int(n_segments)
    total = 8 * n * n
    if dense_lambda:
        total += 8 * n * n
    if dim == 3:
        n_moments = math.comb(MAX_MULTIPOLE_ORDER + 2, 3)
        total += 8 * 3 * n_moments * n  # moments
        total += 8 * 12 * n  # centres, radii, lengths, counts, row order
        total += 8 * 24 * m  # sorted segment copies and far-block Gauss points
        total += 8 * 56 * m  # segment trees of long loops: nodes and proxy points (measured ~4 per segment)
        near = 64 * n if near_pairs is None else int(near_pairs)
        total += 8 * 10 * near  # near pairs and their work units
        total += (_far_blocks.MAX_CHUNKS + 1) ** 2  # far chunk table
    else:
        total += 8 * 6 * m + 8 * 2 * (m + TARGET_ITEMS) * n  # 2D: per-item rows of Q and Λ
    return int(total)


def _finish(Q, near_first, near_second, pair_shared, diagonal, n_patches) -> CoincidentPairs:
    """Mirror and scale Q in place (refusing a non-finite entry); Λ of the near pairs.

    Q (n, n) holds every entry (without 1/4π, unit-diagonal coordinates) in its upper triangle;
    near_first, near_second (P,) index the near pairs, pair_shared (P,) their coincident lengths.
    """
    if _mirror_and_scale(Q, diagonal / (4.0 * math.pi)):
        _validate.finite_matrix(Q, "boundary-method Q")  # names the first bad pair
    coincident = pair_shared != 0.0
    return CoincidentPairs(near_first[coincident], near_second[coincident],
                           pair_shared[coincident] * (diagonal / (2.0 * math.pi)), n_patches)


def _info(clock, m, keep, *, n_evaluations, far_counts, n_near, far_tol, gauss_points, diagonal, path) -> dict:
    """The ``info`` of a 3D boundary assembly: timings, counts (``path``: those of the near path taken)."""
    return {
        "timing": clock.timing,
        "n_pieces": m,
        "n_skipped_zero_length": int(np.count_nonzero(~keep)),
        "n_pairs": m * (m + 1) // 2,
        "n_evaluations": n_evaluations,
        "n_multipole_pairs": int(far_counts[:, 0].sum()),
        "n_tensor_pairs": int(far_counts[:, 1].sum()),
        "n_near_pairs": n_near,
        **path,
        "far_tol": far_tol,
        "max_multipole_order": MAX_MULTIPOLE_ORDER,
        "gauss_points": gauss_points,
        "diagonal": diagonal,
    }


def boundary_matrix_3d(vertices, boundary_edges, boundary_patch, n_patches, *, eps=DEFAULT_EPS_REL,
                       order=DEFAULT_BOUNDARY_ORDER, far_tol=DEFAULT_FAR_TOL, far_field=True,
                       far_blocks=True, far_method="by-tolerance", tree="by-length") -> EnergyMatrix:
    """Q and Λ of 3D patches from their directed boundary edges.

    Parameters
    ----------
    vertices : (V, 3) float
    boundary_edges : (m, 2) int
        Directed edges (start, end) of every patch's boundary loops, as in
        ``Patches.boundary_edges``. Zero-length edges contribute nothing and are skipped.
    boundary_patch : (m,) int
        Patch of each edge, in [0, n_patches).
    n_patches : int
        n; patches without boundary edges (closed ones) get zero rows.
    eps : float
        ε relative to the bounding-box diagonal of ``vertices``; in (0, ``MAX_EPS_REL``].
    order : int
        Gauss–Legendre points on an outer sub-interval at the subdivision limit
        (``BOUNDARY_ORDER_RANGE``); farther sub-intervals take fewer points for the same error
        bound, ~4.2^(−2·order): about 1e-10 per segment pair for the default 8.
    far_tol : float
        Error bound of a far patch pair (multipole expansion or tensor Gauss rule of its loops,
        ``assembly._kernels_multipole``), relative to its entry scale L_i L_j a_i a_j / s³; in
        ``FAR_TOL_RANGE``. Pairs that cannot meet it go to the near kernels.
    far_field : bool
        False sends every patch pair to the near kernels (for comparison).
    far_method : {"by-tolerance", "multipole", "tensor"}
        Far evaluations allowed: the cheaper of the two that meets ``far_tol`` (default), or one
        only (for tests and benchmarks).
    far_blocks : bool
        Within near patch pairs, evaluate well-separated chunks of segments as dense, vectorized
        tensor-Gauss blocks with the same error bound (``assembly._far_blocks``); False runs
        every such pair through the per-pair kernel (for comparison).
    tree : {"by-length", True, False}
        Evaluate the patch pairs the multipole expansion leaves by a dual traversal of segment
        trees with proxy points (``assembly._tree``), within ``far_tol`` of each entry's scale;
        "by-length" does so when the patches have at least ``_tree.TREE_MIN_MEAN_SEGMENTS`` boundary
        segments on average (long loops), where it replaces the far tensor rule and far chunk
        blocks. False keeps those (for comparison).

    Returns
    -------
    EnergyMatrix
        Q_ij = (1/4π) Σ over segment pairs of ∫∫ dl·dl′/sqrt(r² + ε²); the diagonal is the
        regularized self-energy. Λ_ij = (1/2π) × signed shared boundary length.
    """
    clock = Stopwatch()
    vertices = _validate.vertices_array(vertices, dim=3)
    n_patches = _validate.patch_count(n_patches)
    edges = _validate.index_array(boundary_edges, "boundary_edges", shape_tail=(2,), upper=len(vertices))
    edge_patch = _validate.index_array(boundary_patch, "boundary_patch", upper=n_patches)
    _validate.same_length("boundary_edges", edges, "boundary_patch", edge_patch)
    eps_rel = _validate.positive_eps(eps)
    order = _validate.integer_in_range(order, "boundary quadrature order", BOUNDARY_ORDER_RANGE)
    far_tol = _validate.number_in_range(far_tol, "far_tol", FAR_TOL_RANGE)
    if far_method not in _FAR_MODES:
        raise ValueError(f"far_method must be one of {', '.join(_FAR_MODES)}, got {far_method!r}")
    if tree not in ("by-length", True, False):
        raise ValueError(f"tree must be 'by-length', True or False, got {tree!r}")
    unit, diagonal = normalized_vertices(vertices)
    eps_abs = _scaled_eps(eps_rel, diagonal)

    starts = unit[edges[:, 0]]  # (m, 3)
    vectors = unit[edges[:, 1]] - starts  # (m, 3)
    lengths = np.linalg.norm(vectors, axis=1)  # (m,)
    keep = lengths > 0.0
    order_by_patch = sort_by_patch(edge_patch[keep])
    starts = np.ascontiguousarray(starts[keep][order_by_patch])
    vectors = np.ascontiguousarray(vectors[keep][order_by_patch])
    lengths = np.ascontiguousarray(lengths[keep][order_by_patch])
    segment_patch = np.ascontiguousarray(edge_patch[keep][order_by_patch])
    del order_by_patch
    m = len(lengths)
    nodes, weights = gauss_legendre_table(order)
    rho_thresholds = point_count_thresholds(order, ADAPTIVE_ETA)
    eps2 = eps_rel**2
    loops = _loops.PatchLoops(starts, vectors, lengths, segment_patch, n_patches)
    tables = _loops.expansion_tables(MAX_MULTIPOLE_ORDER)
    row_order = fold(n_patches)
    with_segments = int(np.count_nonzero(loops.n_segments))
    use_tree = tree is True or (tree == "by-length" and with_segments > 0
                                and m >= _tree.TREE_MIN_MEAN_SEGMENTS * with_segments)
    far_mode = _FAR_MODES[far_method]
    if use_tree and far_method == "by-tolerance":
        far_mode = _FAR_MODES["multipole"]  # the tree takes the pairs the tensor rule would
    plan_args = (loops.centers, loops.radii, loops.length, loops.longest, loops.n_segments, loops.closed, eps2,
                 far_tol if far_field else 0.0, MAX_MULTIPOLE_ORDER, tables.term_stop, far_mode)
    clock.lap("preprocessing")

    Q = np.zeros((n_patches, n_patches))
    moments = _loops.moments(starts, vectors, loops, tables) if far_field else np.zeros((n_patches, 0, 3))
    far_nodes, far_weights = gauss_legendre_table(TENSOR_MAX_POINTS)
    far_counts = _far_pairs_3d(Q, row_order, starts, vectors, loops.first, loops.stop, *plan_args[:6], moments,
                               *plan_args[6:9], tables.term_first, tables.term_second, tables.term_total,
                               tables.term_coef, tables.term_stop, plan_args[10], far_nodes, far_weights,
                               int(loops.n_segments.max(initial=0)))
    del moments
    clock.lap("far_field")
    near_first, near_second = _marked_pairs(Q, row_order)
    if use_tree:
        return _tree_assembly(Q, clock, near_first, near_second, loops, starts, vectors, lengths, segment_patch,
                              eps_rel, eps_abs, diagonal, far_tol, nodes, weights, rho_thresholds, far_counts, keep,
                              far_field)
    near = _loops.NearUnits(near_first, near_second, loops)
    blocks = _far_blocks.FarBlocks(starts, vectors, lengths, segment_patch, eps_rel, nodes, weights,
                                   rho_thresholds, ADAPTIVE_ETA, chunk=_far_blocks.FAR_CHUNK if far_blocks else None,
                                   near_keys=near_first * n_patches + near_second, n_patches=n_patches)
    clock.lap("near_setup")
    neumann, shared, n_evaluations = _near_units_3d(
        starts, vectors, lengths, loops.first, loops.stop, near.unit_first, near.unit_second, near.unit_k0,
        near.unit_k1, near.unit_order, eps2, COINCIDENCE_TOL_REL**2, nodes, weights, rho_thresholds, ADAPTIVE_ETA,
        MAX_SUBDIVISION_DEPTH, blocks.segment_chunk, blocks.chunk_stop, blocks.far,
    )
    far_values = np.zeros(0)
    if blocks.n_pairs:
        far_values = _far_chunk_pairs_3d(blocks.px, blocks.py, blocks.pz, blocks.tx, blocks.ty, blocks.tz,
                                         blocks.level_offset, blocks.chunk_start, blocks.chunk_stop,
                                         blocks.pair_first, blocks.pair_second, blocks.pair_points, eps2)
    clock.lap("kernel")

    pair_neumann, pair_shared = near.reduce(neumann), near.reduce(shared)
    Q[near_first, near_second] = pair_neumann
    blocks.add_to_upper(Q, far_values)
    Lambda = _finish(Q, near_first, near_second, pair_shared, diagonal, n_patches)
    clock.lap("postprocessing")
    info = _info(clock, m, keep, n_evaluations=int(n_evaluations.sum()) + blocks.n_segment_pairs + int(far_counts.sum()),
                 far_counts=far_counts, n_near=len(near_first), far_tol=far_tol if far_field else 0.0,
                 gauss_points=order, diagonal=diagonal, path={
                     "n_far_chunk_pairs": blocks.n_pairs, "n_far_segment_pairs": blocks.n_segment_pairs, "tree": False})
    return EnergyMatrix(Q, Lambda, eps_abs, eps_rel, "boundary", info)


def _tree_assembly(Q, clock, near_first, near_second, loops, starts, vectors, lengths, segment_patch, eps_rel,
                   eps_abs, diagonal, far_tol, nodes, weights, rho_thresholds, far_counts, keep, far_field):
    """The rest of ``boundary_matrix_3d`` when the segment trees evaluate the near pairs."""
    n_patches = Q.shape[0]
    m = len(lengths)
    eps2 = eps_rel**2
    segment_tree = _tree.SegmentTree(starts, vectors, lengths, segment_patch, n_patches, far_tol)
    order = _tree.pair_order(near_first, near_second, loops.centers, loops.radii, loops.n_segments)
    clock.lap("near_setup")
    pair_neumann, pair_shared, tree_counts = _tree_pairs_3d(
        near_first, near_second, order, segment_tree.top, segment_tree.start, segment_tree.stop,
        segment_tree.child0, segment_tree.child1, segment_tree.center, segment_tree.radius, segment_tree.half,
        segment_tree.length, segment_tree.longest, segment_tree.box_lo,
        segment_tree.box_hi, segment_tree.n_axis, segment_tree.proxy_offset, segment_tree.proxy_count,
        segment_tree.px, segment_tree.py, segment_tree.pz, segment_tree.wx, segment_tree.wy, segment_tree.wz,
        loops.centers, loops.radii, starts, vectors, lengths, eps2, COINCIDENCE_TOL_REL**2, far_tol,
        _tree.BLOCK_MAX_SEGMENTS, nodes, weights, rho_thresholds, ADAPTIVE_ETA, MAX_SUBDIVISION_DEPTH)
    clock.lap("kernel")
    Q[near_first, near_second] = pair_neumann
    Lambda = _finish(Q, near_first, near_second, pair_shared, diagonal, n_patches)
    clock.lap("postprocessing")
    info = _info(clock, m, keep, n_evaluations=int(tree_counts[:, 1:].sum() + far_counts.sum()), far_counts=far_counts,
                 n_near=len(near_first), far_tol=far_tol if far_field else 0.0, gauss_points=len(rho_thresholds),
                 diagonal=diagonal, path={
                     "n_far_chunk_pairs": 0, "n_far_segment_pairs": 0, "tree": True,
                     "n_tree_nodes": segment_tree.n_nodes, "n_proxy_points": len(segment_tree.px),
                     "n_proxy_node_pairs": int(tree_counts[:, 0].sum()),
                     "n_proxy_evaluations": int(tree_counts[:, 1].sum()),
                     "n_block_segment_pairs": int(tree_counts[:, 2].sum()),
                     "n_direct_segment_pairs": int(tree_counts[:, 3].sum())})
    return EnergyMatrix(Q, Lambda, eps_abs, eps_rel, "boundary", info)


def boundary_matrix_2d(vertices, endpoints, endpoint_charge, endpoint_patch, n_patches, *,
                       eps=DEFAULT_EPS_REL) -> EnergyMatrix:
    """Q and Λ of 2D patches (polylines) from their endpoint charges (MATH.md §4, §5).

    Parameters
    ----------
    vertices : (V, 2) float
    endpoints : (m,) int
        Vertex of each endpoint, as in ``Patches.endpoints``.
    endpoint_charge : (m,) int
        +1 at a polyline's end, −1 at its start.
    endpoint_patch : (m,) int
        Patch of each endpoint, in [0, n_patches). Closed polylines have none (zero rows).
    n_patches : int
    eps : float
        ε relative to the bounding-box diagonal of ``vertices``; > 0.

    Returns
    -------
    EnergyMatrix
        Q_ij = −(1/2π) Σ c_a c_b ½ ln(r² + ε²), with the self pair a = b giving −(1/2π) ln ε;
        Λ_ij = (1/2π) Σ c_a c_b over coincident endpoints.
    """
    clock = Stopwatch()
    vertices = _validate.vertices_array(vertices, dim=2)
    n_patches = _validate.patch_count(n_patches)
    points = _validate.index_array(endpoints, "endpoints", upper=len(vertices))
    charge = np.asarray(endpoint_charge)
    if charge.shape != points.shape or not np.all(np.isin(charge, (-1, 1))):
        raise ValueError(f"endpoint_charge must be ±1 with shape {points.shape}")
    patch = _validate.index_array(endpoint_patch, "endpoint_patch", upper=n_patches)
    _validate.same_length("endpoints", points, "endpoint_patch", patch)
    eps_rel = _validate.positive_eps(eps)
    unit, diagonal = normalized_vertices(vertices)
    eps_abs = _scaled_eps(eps_rel, diagonal)

    order_by_patch = sort_by_patch(patch)
    positions = np.ascontiguousarray(unit[points[order_by_patch]])
    charge = np.ascontiguousarray(charge[order_by_patch], dtype=np.float64)
    patch = np.ascontiguousarray(patch[order_by_patch])
    item_first, item_stop, item_patch = work_items(patch, n_patches)
    clock.lap("preprocessing")

    log_sum, coincident = _endpoint_items_2d(positions, charge, patch, item_first, item_stop,
                                             n_patches, eps_rel**2, COINCIDENCE_TOL_REL**2)
    clock.lap("kernel")

    Q = reduce_upper(log_sum, item_patch, n_patches) * (-1.0 / (2.0 * math.pi))
    net = np.bincount(patch, weights=charge, minlength=n_patches)  # zero for every polyline
    if np.any(net != 0.0):  # in unit lengths, ln r² lost ln(diagonal²) per charge pair
        Q -= (math.log(diagonal) / (2.0 * math.pi)) * np.outer(net, net)
    Lambda = reduce_upper(coincident, item_patch, n_patches)
    del log_sum, coincident
    rows, cols = np.nonzero(np.triu(Lambda))
    Lambda = CoincidentPairs(rows.astype(np.int64), cols.astype(np.int64), Lambda[rows, cols] / (2.0 * math.pi),
                             n_patches)
    _validate.finite_matrix(Q, "boundary-method Q")
    clock.lap("postprocessing")
    m = len(points)
    info = {"timing": clock.timing, "n_pieces": m, "n_pairs": m * (m + 1) // 2,
            "n_evaluations": m * (m + 1) // 2, "diagonal": diagonal}
    return EnergyMatrix(Q, Lambda, eps_abs, eps_rel, "boundary", info)
