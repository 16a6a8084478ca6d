"""Segment trees with proxy points for long boundary loops (assembly._tree, assembly._kernels_tree).

Kernels against slow numpy references on tiny random inputs; whole instances (torus bands with
coincident and with separated boundaries, rings of long loops) against the direct path
(far_field=False, the per-pair kernel), with errors relative to each entry's scale σ_ij as in
test_assembly_far.
"""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from assembly import _tree, boundary_matrix_3d
from assembly._kernels_tree import _interpolation_error, _lagrange, _leaf_points, _proxy_weights
from assembly.quadrature_rules import gauss_legendre, gauss_legendre_table
from qubo_bench.patches import extract_patches
from assembly_cases import on_one_and_two_threads
from test_assembly_far import entry_scale, far_error

_BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_assembly.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_assembly", _BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def naive_lagrange(xi, points):
    return np.array([np.prod([(xi - t) / (a - t) for b, t in enumerate(points) if b != k])
                     for k, a in enumerate(points)])


def naive_proxy_weights(starts, vectors, center, axes, half, n_axis):
    """Proxy points (G, 3) and weights (G, 3) of one node, by a 20-point Gauss rule per segment."""
    cheb = [np.cos((2 * np.arange(n) + 1) * np.pi / (2 * n)) for n in n_axis]
    grid = np.stack(np.meshgrid(*[half[k] * cheb[k] for k in range(3)], indexing="ij"), axis=-1).reshape(-1, 3)
    points = center + grid @ axes
    u, w = gauss_legendre(20)
    weights = np.zeros((len(points), 3))
    for a, d in zip(starts, vectors):
        for uq, wq in zip(u, w):
            local = ((a + uq * d) - center) @ axes.T
            xi = np.where(half > 0, local / np.where(half > 0, half, 1), 0.0)
            values = [naive_lagrange(xi[k], cheb[k]) for k in range(3)]
            ell = np.einsum("a,b,c->abc", *values).reshape(-1)
            weights += wq * ell[:, None] * d[None, :]
    return points, weights


def test_lagrange_matches_the_definition():
    rng = np.random.default_rng(0)
    for n in (1, 2, 5, 9):
        points = np.cos((2 * np.arange(n) + 1) * np.pi / (2 * n))
        out = np.empty(n)
        xi = rng.uniform(-1, 1)
        _lagrange(xi, points, n, out)
        np.testing.assert_allclose(out, naive_lagrange(xi, points), rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("n_axis", [(1, 1, 1), (4, 2, 1), (5, 3, 2)])
def test_proxy_weights_match_the_numpy_reference(n_axis):
    rng = np.random.default_rng(1)
    starts = rng.normal(size=(5, 3))
    vectors = 0.3 * rng.normal(size=(5, 3))
    ends = starts + vectors
    center = 0.5 * (np.vstack([starts, ends]).min(0) + np.vstack([starts, ends]).max(0))
    axes = np.linalg.qr(rng.normal(size=(3, 3)))[0].T.copy()  # rows: orthonormal axes
    local = np.vstack([starts, ends]) @ axes.T - center @ axes.T
    center = center + (0.5 * (local.max(0) + local.min(0))) @ axes
    half = 0.5 * (local.max(0) - local.min(0))
    n_axis = np.array([n_axis], np.int64)
    count = int(np.prod(n_axis))
    gl_nodes, gl_weights = gauss_legendre_table(int(n_axis.sum()))
    out = _proxy_weights(starts, vectors, np.array([0]), np.array([5]), center[None], axes[None], half[None], n_axis,
                         np.array([0]), np.array([count]), _tree.chebyshev_points(8), gl_nodes, gl_weights, count)
    points, weights = naive_proxy_weights(starts, vectors, center, axes, half, n_axis[0])
    np.testing.assert_allclose(np.column_stack(out[:3]), points, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.column_stack(out[3:]), weights, rtol=1e-10, atol=1e-12)
    # the weights integrate the proxies' own polynomial space exactly: here the constant and ∮ dl
    np.testing.assert_allclose(np.column_stack(out[3:]).sum(axis=0), vectors.sum(axis=0), atol=1e-12)


def test_interpolation_error_matches_the_numpy_bound():
    half = np.array([[0.3, 0.05, 0.0]])
    n_axis = np.array([[9, 4, 1]], np.int64)
    for s in (0.5, 2.0, 7.0):
        e = _tree.axis_error(half[0], s, n_axis[0])
        lam = 1 + 2 / np.pi * np.log(n_axis[0])
        expected = e[0] * lam[1] * lam[2] + e[1] * lam[0] * lam[2] + e[2] * lam[0] * lam[1]
        assert math.isclose(_tree.interpolation_error(half, s, n_axis)[0], expected, rel_tol=1e-12)
        assert math.isclose(_interpolation_error(half, n_axis, 0, s), expected, rel_tol=1e-12)


def test_proxies_meet_their_error_bound_on_a_random_node():
    rng = np.random.default_rng(2)
    theta = np.linspace(0, 1.2, 401)
    ring = np.column_stack([np.cos(theta), np.sin(theta), 0.01 * np.sin(3 * theta)])
    starts, vectors = ring[:-1], np.diff(ring, axis=0)
    lengths = np.linalg.norm(vectors, axis=1)
    tree = _tree.SegmentTree(starts, vectors, lengths, np.zeros(len(starts), np.int64), 1, 1e-8, leaf=512)
    node = tree.top[0]
    assert tree.proxy_count[node] > 0
    g = slice(tree.proxy_offset[node], tree.proxy_offset[node] + tree.proxy_count[node])
    u, w = gauss_legendre(16)
    for _ in range(5):
        direction = rng.normal(size=3)
        x = tree.center[node] + direction / np.linalg.norm(direction) * (tree.radius[node] + 6.0 * tree.half[node].max())
        points = starts[:, None, :] + u[None, :, None] * vectors[:, None, :]
        exact = np.einsum("sq,q,sd->d", 1 / np.linalg.norm(points - x, axis=2), w, vectors)
        proxy_points = np.column_stack([tree.px[g], tree.py[g], tree.pz[g]])
        proxy_weights = np.column_stack([tree.wx[g], tree.wy[g], tree.wz[g]])
        approx = (proxy_weights / np.linalg.norm(proxy_points - x, axis=1)[:, None]).sum(axis=0)
        s = np.linalg.norm(x - tree.center[node]) - tree.radius[node]
        bound = lengths.sum() * (2 / s) * _interpolation_error(tree.half, tree.n_axis, node, s)
        assert np.abs(approx - exact).max() <= bound


def test_leaf_points_match_numpy():
    rng = np.random.default_rng(3)
    starts, vectors = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    nodes, weights = gauss_legendre_table(5)
    out = [np.empty(40) for _ in range(6)]
    count = _leaf_points(starts, vectors, 1, 4, 3, nodes, weights, *out)
    u, w = gauss_legendre(3)
    points = (starts[1:4, None, :] + u[None, :, None] * vectors[1:4, None, :]).reshape(-1, 3)
    tangents = (w[None, :, None] * vectors[1:4, None, :]).reshape(-1, 3)
    assert count == 9
    np.testing.assert_allclose(np.column_stack([o[:9] for o in out[:3]]), points, rtol=1e-14)
    np.testing.assert_allclose(np.column_stack([o[:9] for o in out[3:]]), tangents, rtol=1e-14)


def _ring_loops(rng, n_loops=8, segments=1000, radius=0.08):
    """Closed, slightly wavy rings (one patch each) of many segments, scattered in a unit box."""
    vertices, edges, patch = [], [], []
    for i in range(n_loops):
        frame = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        t = 2 * np.pi * np.arange(segments) / segments
        local = np.column_stack([np.cos(t), np.sin(t), 0.02 * np.sin(5 * t)]) * radius
        vertices.append(rng.uniform(0, 1, size=3) * 1.5 + local @ frame)
        k = np.arange(segments)
        edges.append(np.column_stack([k, (k + 1) % segments]) + i * segments)
        patch.append(np.full(segments, i))
    return np.vstack(vertices), np.vstack(edges), np.concatenate(patch)


def _check_against_direct(vertices, edges, edge_patch, n, expect_proxies):
    result = boundary_matrix_3d(vertices, edges, edge_patch, n, tree=True)
    reference = boundary_matrix_3d(vertices, edges, edge_patch, n, far_field=False, tree=False)
    assert result.info["tree"] and not reference.info["tree"]
    if expect_proxies:
        assert result.info["n_proxy_node_pairs"] > 0
    assert result.info["n_block_segment_pairs"] > 0
    scale = entry_scale(vertices, edges, edge_patch, n, result.eps_abs)
    assert far_error(result, reference, scale) <= 1e-8
    np.testing.assert_allclose(np.diag(result.Q), np.diag(reference.Q), rtol=1e-9)
    assert np.array_equal(result.Q, result.Q.T)
    np.testing.assert_allclose(result.Lambda, reference.Lambda, atol=1e-14 * max(1.0, np.abs(reference.Lambda).max()))
    return result, reference


def test_tree_agrees_with_the_direct_path_on_long_rings():
    vertices, edges, edge_patch = _ring_loops(np.random.default_rng(4))
    _check_against_direct(vertices, edges, edge_patch, 8, expect_proxies=True)


@pytest.mark.parametrize("gap", [0.0, 0.3])
def test_tree_agrees_with_the_direct_path_on_torus_bands(gap):
    instance = _bench().torus_bands(16, 240, gap=gap, minor=0.1)
    patches = extract_patches(instance)
    result, reference = _check_against_direct(instance.vertices, patches.boundary_edges, patches.boundary_patch,
                                              patches.n_patches, expect_proxies=True)
    if gap == 0.0:  # neighbouring bands share a loop: Λ has off-diagonal entries
        assert np.count_nonzero(reference.Lambda - np.diag(np.diag(reference.Lambda))) > 0


def test_tree_is_the_same_on_one_and_two_threads():
    vertices, edges, edge_patch = _ring_loops(np.random.default_rng(5), n_loops=6, segments=400)
    one, two = on_one_and_two_threads(lambda: boundary_matrix_3d(vertices, edges, edge_patch, 6, tree=True))
    assert np.array_equal(one.Q, two.Q)
    assert np.array_equal(one.coincident.values, two.coincident.values)


def test_auto_takes_the_tree_only_for_long_loops():
    vertices, edges, edge_patch = _ring_loops(np.random.default_rng(6), n_loops=3, segments=300)
    assert boundary_matrix_3d(vertices, edges, edge_patch, 3).info["tree"]
    short = _ring_loops(np.random.default_rng(6), n_loops=3, segments=20)
    assert not boundary_matrix_3d(*short, 3).info["tree"]
    with pytest.raises(ValueError, match="tree"):
        boundary_matrix_3d(vertices, edges, edge_patch, 3, tree="yes")


def test_torus_bands_are_deterministic_and_have_the_stated_counts():
    bench = _bench()
    first = bench.torus_bands(10, 40, gap=0.2, seed=3)
    second = bench.torus_bands(10, 40, gap=0.2, seed=3)
    assert np.array_equal(first.vertices, second.vertices) and np.array_equal(first.faces, second.faces)
    patches = extract_patches(first)
    assert patches.n_patches == 10 and len(patches.boundary_edges) == 400 and first.n_faces == 400
