"""Numba kernels of the assembly against the naive references in tests/naive_assembly.py."""

import math

import mpmath
import numpy as np
import pytest

import naive_assembly as naive
from assembly import (
    boundary_matrix_2d,
    boundary_matrix_3d,
    facet_quadrature_matrix,
    segment_rule,
    solid_angles,
    triangle_rule,
    winding_numbers,
)
from assembly import _far_blocks
from assembly._kernels_boundary import _line_integral, _segment_pair, _tensor_block
from assembly.boundary import point_count_thresholds
from assembly._kernels_quadrature import _solid_angle_gradient
from assembly.constants import ADAPTIVE_ETA, MAX_SUBDIVISION_DEPTH
from assembly.quadrature_rules import gauss_legendre_table
from assembly_cases import on_one_and_two_threads, random_fan_patches, random_polylines


def _exact_line_integral(p, c, d, eps):
    mpmath.mp.dps = 40
    p, c, d = ([mpmath.mpf(float(x)) for x in v] for v in (p, c, d))
    f = lambda v: 1 / mpmath.sqrt(sum((p[i] - c[i] - v * d[i]) ** 2 for i in range(3)) + mpmath.mpf(eps) ** 2)  # noqa: E731
    foot = sum((p[i] - c[i]) * d[i] for i in range(3)) / sum(x * x for x in d)
    nodes = [0] + ([foot] if 0 < foot < 1 else []) + [1]
    return float(mpmath.quad(f, nodes))


@pytest.mark.parametrize("where", ["before", "after", "beside", "far_behind", "far_ahead", "on_line"])
def test_line_integral_every_branch_matches_high_precision(where):
    c, d = np.array([0.1, -0.2, 0.3]), np.array([0.8, 0.5, -0.2])
    t = {"before": -0.4, "after": 1.3, "beside": 0.35, "far_behind": -300.0, "far_ahead": 400.0, "on_line": 0.6}[where]
    offset = np.array([0.0, 0.0, 0.0]) if where == "on_line" else np.array([0.3, -0.1, 0.4]) * (1e-3 if "far" in where else 1)
    p = c + t * d + offset
    for eps in (1e-2, 1e-7):
        value = _line_integral(*p, *c, *d, np.linalg.norm(d), eps**2)
        assert value == pytest.approx(_exact_line_integral(p, c, d, eps), rel=1e-13)


def _pair(a, da, c, db, eps):
    starts = np.array([a, c], float)
    vectors = np.array([da, db], float)
    lengths = np.linalg.norm(vectors, axis=1)
    nodes, weights = gauss_legendre_table(8)
    stack = np.empty(MAX_SUBDIVISION_DEPTH + 2)
    depth = np.empty(MAX_SUBDIVISION_DEPTH + 2, np.int64)
    thresholds = point_count_thresholds(8, ADAPTIVE_ETA)
    value, _, _ = _segment_pair(0, 1, starts, vectors, lengths, eps**2, 1e-20, nodes, weights, thresholds,
                                ADAPTIVE_ETA, MAX_SUBDIVISION_DEPTH, stack, stack.copy(), depth)
    return value


PAIRS = {
    "separated": ((0, 0, 0), (1, 0.2, 0), (0.3, 2, 0.5), (-0.4, 0.7, 0.9)),
    "shared_vertex": ((0, 0, 0), (1, 0, 0), (1, 0, 0), (-0.3, 0.8, 0.1)),
    "t_junction": ((0, 0, 0), (1, 0, 0), (0.4, 0, 0), (0.2, 0.7, 0.3)),
    "near_crossing": ((0, 0, 0), (1, 0, 0), (0.5, -0.5, 1e-3), (0.1, 1, 0)),
    "parallel_offset": ((0, 0, 0), (1, 0, 0), (0.4, 0.01, 0), (1.2, 0, 0)),
    "collinear_adjacent": ((0, 0, 0), (1, 0, 0), (1, 0, 0), (0.7, 0, 0)),
    "identical": ((0.2, 0.1, 0), (0.5, 0.4, 0.3), (0.2, 0.1, 0), (0.5, 0.4, 0.3)),
    "reversed": ((0.2, 0.1, 0), (0.5, 0.4, 0.3), (0.7, 0.5, 0.3), (-0.5, -0.4, -0.3)),
    "far_collinear": ((0, 0, 0), (1, 0.5, 0), (50, 25.001, 0), (2, 1, 0)),
}


@pytest.mark.parametrize("name", sorted(PAIRS))
@pytest.mark.parametrize("eps", [1e-3, 1e-6])
def test_segment_pair_reaches_1e9_relative(name, eps):
    a, da, c, db = (np.array(x, float) for x in PAIRS[name])
    value = _pair(a, da, c, db, eps)
    assert value == pytest.approx(naive.segment_pair(a, da, c, db, eps), rel=1e-9)
    # the pair integral is symmetric in its two segments
    assert _pair(c, db, a, da, eps) == pytest.approx(value, rel=1e-12)


def test_boundary_matrix_3d_matches_naive_on_touching_random_loops():
    rng = np.random.default_rng(3)
    vertices, faces, face_patch, edges, edge_patch = random_fan_patches(rng, n_patches=3, spacing=0.7)
    # a fourth patch sharing (reversed) one rim edge of patch 0: a coincident boundary
    s, e = edges[0]
    extra = len(vertices)
    vertices = np.vstack([vertices, vertices[s] + np.array([0.1, 0.2, -0.4])])
    edges = np.vstack([edges, [(e, s), (s, extra), (extra, e)]])
    edge_patch = np.concatenate([edge_patch, [3, 3, 3]])
    result = boundary_matrix_3d(vertices, edges, edge_patch, 4, eps=1e-3)
    Q, Lambda = naive.boundary_matrix_3d(vertices, edges, edge_patch, 4, result.eps_abs)
    np.testing.assert_allclose(result.Q, Q, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(result.Lambda, Lambda, rtol=1e-12, atol=1e-15)
    assert result.Lambda[0, 3] < 0


def test_far_chunk_pairs_match_naive(monkeypatch):
    monkeypatch.setattr(_far_blocks, "FAR_CHUNK", 2)  # small chunks: many far pairs on a small case
    monkeypatch.setattr(_far_blocks, "FAR_MIN_SEGMENTS", 1)
    rng = np.random.default_rng(11)
    vertices, _, _, edges, edge_patch = random_fan_patches(rng, n_patches=3, spacing=1.6, rim_points=(8, 8))
    result = boundary_matrix_3d(vertices, edges, edge_patch, 3, eps=1e-3)
    assert result.info["n_far_chunk_pairs"] > 0 and result.info["n_far_segment_pairs"] > 100
    Q, Lambda = naive.boundary_matrix_3d(vertices, edges, edge_patch, 3, result.eps_abs)
    np.testing.assert_allclose(result.Q, Q, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(result.Lambda, Lambda, atol=1e-15)


def test_far_chunk_pairs_agree_with_the_per_pair_kernel():
    rng = np.random.default_rng(12)
    vertices, _, _, edges, edge_patch = random_fan_patches(rng, n_patches=5, spacing=1.3, rim_points=(40, 60))
    for eps in (1e-9, 1e-3):
        # far_field=False: every patch pair is near, so the chunk blocks see all of them
        blocked = boundary_matrix_3d(vertices, edges, edge_patch, 5, eps=eps, far_field=False)
        per_pair = boundary_matrix_3d(vertices, edges, edge_patch, 5, eps=eps, far_field=False, far_blocks=False)
        assert blocked.info["n_far_segment_pairs"] > blocked.info["n_pairs"] / 2
        assert per_pair.info["n_far_segment_pairs"] == 0
        np.testing.assert_allclose(blocked.Q, per_pair.Q, rtol=1e-10, atol=1e-12 * np.abs(per_pair.Q).max())
        np.testing.assert_array_equal(blocked.Lambda, per_pair.Lambda)
        np.testing.assert_array_equal(blocked.Q, blocked.Q.T)


@pytest.mark.parametrize("max_chunks", [3, 2048])
def test_far_chunks_stay_few_and_skip_tiny_loops(monkeypatch, max_chunks):
    monkeypatch.setattr(_far_blocks, "MAX_CHUNKS", max_chunks)
    rng = np.random.default_rng(14)
    vertices, _, _, edges, edge_patch = random_fan_patches(rng, n_patches=4, spacing=1.3, rim_points=(40, 60))
    # plus 30 far-off triangles, one patch each: loops too small to take part
    triangles = rng.normal(size=(30, 3, 3)) * 0.05 + np.array([0.0, 8.0, 0.0]) + rng.normal(size=(30, 1, 3)) * 3
    first = len(vertices)
    vertices = np.vstack([vertices, triangles.reshape(-1, 3)])
    loops = first + np.arange(90).reshape(30, 3)
    edges = np.vstack([edges, np.stack([loops, np.roll(loops, -1, axis=1)], axis=2).reshape(-1, 2)])
    edge_patch = np.concatenate([edge_patch, np.repeat(np.arange(4, 34), 3)])
    blocked = boundary_matrix_3d(vertices, edges, edge_patch, 34, eps=1e-6, far_field=False)
    per_pair = boundary_matrix_3d(vertices, edges, edge_patch, 34, eps=1e-6, far_field=False, far_blocks=False)
    np.testing.assert_allclose(blocked.Q, per_pair.Q, rtol=1e-10, atol=1e-12 * np.abs(per_pair.Q).max())
    assert blocked.info["n_far_chunk_pairs"] > 0
    order = np.argsort(edge_patch, kind="stable")
    starts = vertices[edges[order, 0]]
    vectors = vertices[edges[order, 1]] - starts
    nodes, weights = gauss_legendre_table(8)
    blocks = _far_blocks.FarBlocks(starts, vectors, np.linalg.norm(vectors, axis=1), edge_patch[order], 1e-6, nodes,
                                   weights, point_count_thresholds(8, ADAPTIVE_ETA), ADAPTIVE_ETA)
    assert len(blocks.chunk_patch) <= max(max_chunks, 4) + 4  # rounding up adds at most one per patch
    assert set(blocks.chunk_patch.tolist()) <= {0, 1, 2, 3}  # the triangles take no part
    assert np.all(blocks.segment_chunk[-90:] == len(blocks.chunk_patch))


def test_tensor_block_is_the_double_sum():
    rng = np.random.default_rng(13)
    a_points, a_tangents = rng.normal(size=(37, 3)), rng.normal(size=(37, 3))
    b_points, b_tangents = rng.normal(size=(29, 3)) + 5.0, rng.normal(size=(29, 3))
    eps2 = 1e-4
    distances = np.sqrt(((a_points[:, None] - b_points[None]) ** 2).sum(axis=2) + eps2)
    expected = ((a_tangents @ b_tangents.T) / distances).sum()
    value = _tensor_block(*a_points.T.copy(), *a_tangents.T.copy(), *b_points.T.copy(), *b_tangents.T.copy(), eps2)
    assert value == pytest.approx(expected, rel=1e-13)


def test_boundary_matrix_2d_matches_naive():
    rng = np.random.default_rng(4)
    vertices, _, _, endpoints, charge, endpoint_patch = random_polylines(rng, n_patches=5, spacing=0.6)
    endpoints[2] = endpoints[1]  # patch 1 starts where patch 0 ends: coincident charges
    result = boundary_matrix_2d(vertices, endpoints, charge, endpoint_patch, 5, eps=1e-4)
    Q, Lambda = naive.boundary_matrix_2d(vertices, endpoints, charge, endpoint_patch, 5, result.eps_abs)
    np.testing.assert_allclose(result.Q, Q, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(result.Lambda, Lambda, atol=1e-15)
    assert result.Lambda[0, 1] == pytest.approx(-1 / (2 * math.pi))


@pytest.mark.parametrize("order,rule", [(2, "dunavant"), (5, "auto"), (9, "gauss")])
def test_facet_quadrature_3d_matches_naive(order, rule):
    rng = np.random.default_rng(5)
    vertices, faces, face_patch, _, _ = random_fan_patches(rng, n_patches=3, spacing=1.3)
    result = facet_quadrature_matrix(vertices, faces, face_patch, 3, order=order, rule=rule)
    points, weights = triangle_rule(order, rule)
    expected = naive.facet_quadrature_matrix(vertices, faces, face_patch, 3, points, weights)
    np.testing.assert_allclose(result.Q, expected, rtol=1e-12, atol=1e-15)
    assert np.all(np.diag(result.Q) == 0)


def test_facet_quadrature_2d_matches_naive():
    rng = np.random.default_rng(6)
    vertices, segments, segment_patch, _, _, _ = random_polylines(rng, n_patches=4, spacing=1.2)
    result = facet_quadrature_matrix(vertices, segments, segment_patch, 4, order=7)
    nodes, weights = segment_rule(7)
    expected = naive.facet_quadrature_matrix(vertices, segments, segment_patch, 4, nodes, weights)
    np.testing.assert_allclose(result.Q, expected, rtol=1e-12, atol=1e-15)


def test_solid_angle_gradient_is_the_gradient_of_the_solid_angle():
    rng = np.random.default_rng(7)
    a, b, c = rng.normal(size=(3, 3))
    h = 1e-6
    for p in rng.normal(size=(5, 3)) * 2:
        numeric = [(naive.solid_angle(a, b, c, (p + h * e)[None])[0] - naive.solid_angle(a, b, c, (p - h * e)[None])[0]) / (2 * h)
                   for e in np.eye(3)]
        np.testing.assert_allclose(_solid_angle_gradient(*p, a, b, c), numeric, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(_solid_angle_gradient(*p, a, b, c), naive.solid_angle_gradient(a, b, c, p[None])[0], rtol=1e-12)


def test_winding_numbers_match_naive_2d_and_3d():
    rng = np.random.default_rng(8)
    vertices, faces, face_patch, _, _ = random_fan_patches(rng, n_patches=2, spacing=1.0)
    points = rng.normal(size=(40, 3))
    sign = rng.choice([-1.0, 1.0], len(faces))
    np.testing.assert_allclose(winding_numbers(vertices, faces, points, sign),
                               naive.winding_numbers(vertices, faces, points, sign), rtol=1e-12, atol=1e-14)
    vertices2, segments, _, _, _, _ = random_polylines(rng, n_patches=2, spacing=1.0)
    points2 = rng.normal(size=(40, 2))
    np.testing.assert_allclose(winding_numbers(vertices2, segments, points2),
                               naive.winding_numbers(vertices2, segments, points2), rtol=1e-12, atol=1e-14)
    angles = solid_angles(vertices, faces, points)
    np.testing.assert_allclose(angles[:, 3], naive.solid_angle(*vertices[faces[3]], points), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("degree", [1, 2, 3, 4, 5, 6, 9, 14])
def test_triangle_rules_are_exact_to_their_degree(degree):
    for rule in ("dunavant", "gauss") if degree <= 6 else ("gauss",):
        points, weights = triangle_rule(degree, rule)
        for i in range(degree + 1):
            for j in range(degree + 1 - i):
                exact = 2 * math.factorial(i) * math.factorial(j) / math.factorial(i + j + 2)
                assert weights @ (points[:, 1] ** i * points[:, 2] ** j) == pytest.approx(exact, rel=1e-12, abs=1e-15)
        # and not exact one degree higher (else the order would be mislabelled)
        moments = [abs(weights @ (points[:, 1] ** i * points[:, 2] ** (degree + 1 - i))
                       - 2 * math.factorial(i) * math.factorial(degree + 1 - i) / math.factorial(degree + 3))
                   for i in range(degree + 2)]
        if rule == "dunavant":
            assert max(moments) > 1e-10


def test_segment_rule_is_exact_to_its_degree():
    for degree in (1, 4, 11):
        nodes, weights = segment_rule(degree)
        for k in range(degree + 1):
            assert weights @ nodes**k == pytest.approx(1 / (k + 1), rel=1e-13)


@pytest.mark.parametrize("rim_points", [(5, 8), (40, 60)])
def test_result_does_not_depend_on_thread_count(rim_points):
    rng = np.random.default_rng(9)
    vertices, _, _, edges, edge_patch = random_fan_patches(rng, n_patches=4, spacing=0.9 + rim_points[0] / 100,
                                                           rim_points=rim_points)
    one, two = on_one_and_two_threads(lambda: boundary_matrix_3d(vertices, edges, edge_patch, 4, far_field=False))
    assert np.array_equal(one.Q, two.Q)
    assert one.info["n_far_chunk_pairs"] > 0
