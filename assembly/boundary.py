"""The boundary method: Q from directed patch boundaries (MATH.md §3–§5), the default assembly.

3D: Q_ij = (1/4π) ∮∂P_i ∮∂P_j dl·dl′ / sqrt(|x − x′|² + ε²) over boundary segments.
2D: Q_ij = −(1/2π) Σ_a Σ_b c_a c_b ½ ln(|x_a − x_b|² + ε²) over endpoint charges.
Both also return Λ, the coefficient of ln(1/ε) (coincident boundaries), as a separate matrix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from assembly import _validate
from assembly import _far_blocks
from assembly._kernels_boundary import _boundary_items_3d, _endpoint_items_2d, _far_chunk_pairs_3d
from assembly._work import (
    Stopwatch,
    bounding_box_diagonal,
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
    MAX_SUBDIVISION_DEPTH,
)
from assembly.quadrature_rules import gauss_legendre_table

__all__ = ["EnergyMatrix", "boundary_matrix_3d", "boundary_matrix_2d", "absolute_eps"]


@dataclass(frozen=True)
class EnergyMatrix:
    """An assembled energy matrix.

    Attributes
    ----------
    Q : (n, n) float64
        Symmetric, finite.
    Lambda : (n, n) float64
        Coincident-boundary matrix: Q(ε) = ln(1/ε)·Λ + Q_fin + o(1) (MATH.md §5). Zero for the
        facet-quadrature method, which has no ε.
    eps_abs, eps_rel : float
        ε in length units and relative to the bounding-box diagonal (NaN when there is no ε).
    method : str
    info : dict
        ``timing`` (``preprocessing_ns``, ``kernel_ns``, ``postprocessing_ns``) and counts
        (``n_pieces``, ``n_pairs``, ``n_evaluations``, ...).
    """

    Q: np.ndarray
    Lambda: np.ndarray
    eps_abs: float
    eps_rel: float
    method: str
    info: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.Q.shape[0])


def point_count_thresholds(order: int, eta: float) -> np.ndarray:
    """(order,) float64: ρ_limit^(order/n) for n = 1..order, ρ_limit = 2η + sqrt(4η² + 1).

    An accepted piece whose singularity has Bernstein parameter ρ ≥ entry n − 1 reaches, with n
    Gauss points, the error bound ρ_limit^(−2·order) of ``order`` points at the acceptance limit.
    """
    rho_limit = 2.0 * eta + math.sqrt(4.0 * eta * eta + 1.0)
    return rho_limit ** (order / np.arange(1, order + 1, dtype=np.float64))


def absolute_eps(vertices: np.ndarray, eps_rel: float) -> tuple[float, float]:
    """(ε in length units, bounding-box diagonal) for ε given relative to the diagonal."""
    diagonal = bounding_box_diagonal(vertices)
    if not diagonal > 0.0:
        raise ValueError("the geometry has a zero-size bounding box, so a relative eps is undefined")
    return eps_rel * diagonal, diagonal


def boundary_matrix_3d(vertices, boundary_edges, boundary_patch, n_patches, *, eps=DEFAULT_EPS_REL,
                       order=DEFAULT_BOUNDARY_ORDER, far_blocks=True) -> EnergyMatrix:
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
        ε relative to the bounding-box diagonal of ``vertices``; > 0.
    order : int
        Gauss–Legendre points on an outer sub-interval at the subdivision limit
        (``BOUNDARY_ORDER_RANGE``); farther sub-intervals take fewer points for the same error
        bound, ~4.2^(−2·order): about 1e-10 per segment pair for the default 8.
    far_blocks : bool
        Evaluate well-separated chunks of segments as dense, vectorized tensor-Gauss blocks with
        the same error bound (``assembly._far_blocks``); False runs every pair through the
        per-pair kernel (for comparison).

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
    eps_abs, diagonal = absolute_eps(vertices, eps_rel)

    starts = vertices[edges[:, 0]]  # (m, 3)
    vectors = vertices[edges[:, 1]] - starts  # (m, 3)
    lengths = np.linalg.norm(vectors, axis=1)  # (m,)
    keep = lengths > 0.0
    order_by_patch = sort_by_patch(edge_patch[keep])
    starts = np.ascontiguousarray(starts[keep][order_by_patch])
    vectors = np.ascontiguousarray(vectors[keep][order_by_patch])
    lengths = np.ascontiguousarray(lengths[keep][order_by_patch])
    segment_patch = np.ascontiguousarray(edge_patch[keep][order_by_patch])
    item_first, item_stop, item_patch = work_items(segment_patch, n_patches)
    nodes, weights = gauss_legendre_table(order)
    rho_thresholds = point_count_thresholds(order, ADAPTIVE_ETA)
    tol = COINCIDENCE_TOL_REL * diagonal
    blocks = _far_blocks.FarBlocks(starts, vectors, lengths, segment_patch, eps_abs, nodes, weights, rho_thresholds,
                                   ADAPTIVE_ETA, chunk=_far_blocks.FAR_CHUNK if far_blocks else None)
    clock.lap("preprocessing")

    neumann, shared, n_evaluations = _boundary_items_3d(
        starts, vectors, lengths, segment_patch, item_first, item_stop, n_patches, eps_abs**2,
        tol**2, nodes, weights, rho_thresholds, ADAPTIVE_ETA, MAX_SUBDIVISION_DEPTH,
        blocks.segment_chunk, blocks.chunk_stop, blocks.far,
    )
    far_values = np.zeros(0)
    if blocks.n_pairs:
        far_values = _far_chunk_pairs_3d(blocks.px, blocks.py, blocks.pz, blocks.tx, blocks.ty, blocks.tz,
                                         blocks.level_offset, blocks.chunk_start, blocks.chunk_stop,
                                         blocks.pair_first, blocks.pair_second, blocks.pair_points, eps_abs**2)
    clock.lap("kernel")

    neumann_patches = reduce_upper(neumann, item_patch, n_patches)
    blocks.add_to(neumann_patches, far_values)
    Q = neumann_patches / (4.0 * math.pi)
    Lambda = reduce_upper(shared, item_patch, n_patches) / (2.0 * math.pi)
    _validate.finite_matrix(Q, "boundary-method Q")
    clock.lap("postprocessing")
    m = len(lengths)
    info = {
        "timing": clock.timing,
        "n_pieces": m,
        "n_skipped_zero_length": int(np.count_nonzero(~keep)),
        "n_pairs": m * (m + 1) // 2,
        "n_evaluations": int(n_evaluations.sum()) + blocks.n_segment_pairs,
        "n_far_chunk_pairs": blocks.n_pairs,
        "n_far_segment_pairs": blocks.n_segment_pairs,
        "gauss_points": order,
        "diagonal": diagonal,
    }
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
    eps_abs, diagonal = absolute_eps(vertices, eps_rel)

    order_by_patch = sort_by_patch(patch)
    positions = np.ascontiguousarray(vertices[points[order_by_patch]])
    charge = np.ascontiguousarray(charge[order_by_patch], dtype=np.float64)
    patch = np.ascontiguousarray(patch[order_by_patch])
    item_first, item_stop, item_patch = work_items(patch, n_patches)
    tol = COINCIDENCE_TOL_REL * diagonal
    clock.lap("preprocessing")

    log_sum, coincident = _endpoint_items_2d(positions, charge, patch, item_first, item_stop,
                                             n_patches, eps_abs**2, tol**2)
    clock.lap("kernel")

    Q = reduce_upper(log_sum, item_patch, n_patches) * (-1.0 / (2.0 * math.pi))
    Lambda = reduce_upper(coincident, item_patch, n_patches) / (2.0 * math.pi)
    _validate.finite_matrix(Q, "boundary-method Q")
    clock.lap("postprocessing")
    m = len(points)
    info = {"timing": clock.timing, "n_pieces": m, "n_pairs": m * (m + 1) // 2,
            "n_evaluations": m * (m + 1) // 2, "diagonal": diagonal}
    return EnergyMatrix(Q, Lambda, eps_abs, eps_rel, "boundary", info)
