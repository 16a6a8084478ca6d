"""Patch extraction: hand-built cases, the brute-force reference, 2D polylines."""

from collections import Counter

import numpy as np
import pytest

from naive_patches import naive_boundary, naive_endpoints, naive_patches_3d
from qubo_bench.errors import InputError
from qubo_bench.generators import generate
from qubo_bench.mesh_measures import weld_vertices
from qubo_bench.instance import Instance
from qubo_bench.patches import extract_patches, manifold_adjacency

SQUARE = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)


def mobius_strip(n=9, width=0.3):
    """A Möbius strip as a cycle of 2n triangles: its face graph has exactly one cycle."""
    vertices = []
    for a in np.linspace(0, 2 * np.pi, n, endpoint=False):
        for s in (-width, width):
            r = 1 + s * np.cos(a / 2)
            vertices.append([r * np.cos(a), r * np.sin(a), s * np.sin(a / 2)])
    faces = []
    for i in range(n):
        a0, a1 = 2 * i, 2 * i + 1
        b0, b1 = (2 * (i + 1), 2 * (i + 1) + 1) if i + 1 < n else (1, 0)  # the half twist
        faces += [[a0, b0, a1], [a1, b0, b1]]
    return np.array(vertices), np.array(faces)


def icosphere(level):
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=level)
    return np.asarray(sphere.vertices), np.asarray(sphere.faces)


def loop_edges(loop):
    return list(zip(loop.tolist(), np.roll(loop, -1).tolist()))


def test_two_inconsistent_triangles_make_one_patch():
    patches = extract_patches((SQUARE, np.array([[0, 1, 2], [1, 2, 3]])))
    assert patches.n_patches == 1
    assert patches.patch_flip.sum() == 1
    f1, f2, needs_flip, _ = manifold_adjacency(patches.oriented_faces, 4)
    assert len(f1) == 1 and not needs_flip.any()
    assert len(patches.loops[0]) == 1
    assert Counter(loop_edges(patches.loops[0][0])) == Counter(map(tuple, patches.boundary_edges.tolist()))
    assert sorted(map(tuple, patches.boundary_edges.tolist())) == [(0, 1), (1, 3), (2, 0), (3, 2)]


def test_strict_mode_joins_only_consistent_neighbours():
    inconsistent = extract_patches((SQUARE, np.array([[0, 1, 2], [1, 2, 3]])), strict=True)
    assert inconsistent.n_patches == 2 and not inconsistent.patch_flip.any()
    consistent = extract_patches((SQUARE, np.array([[0, 1, 2], [2, 1, 3]])), strict=True)
    assert consistent.n_patches == 1 and consistent.n_boundary_edges == 4


def test_mobius_strip_is_cut_once():
    vertices, faces = mobius_strip()
    patches = extract_patches((vertices, faces))
    assert patches.n_patches == 1
    assert patches.n_orientability_cuts == 1
    # The strip's single boundary (2n edges) plus the cut edge, traversed once from each side.
    assert patches.n_boundary_edges == 2 * 9 + 2
    f1, f2, needs_flip, _ = manifold_adjacency(patches.oriented_faces, len(vertices))
    assert needs_flip.sum() == 1


def test_fin_of_three_faces_makes_three_patches():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], float)
    patches = extract_patches((vertices, np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])))
    assert patches.n_patches == 3
    assert patches.n_nonmanifold_edges == 1
    for p in range(3):
        assert len(patches.loops[p]) == 1 and len(patches.loops[p][0]) == 3
    assert patches.n_boundary_edges == 9


def test_soup_of_k_triangles_makes_k_patches_and_welded_soup_one():
    vertices, faces = icosphere(1)
    soup = Instance(vertices[faces.ravel()], np.arange(3 * len(faces)).reshape(-1, 3))
    assert extract_patches(soup).n_patches == len(faces)
    welded = extract_patches(weld_vertices(soup, 1e-9))
    assert welded.n_patches == 1
    assert welded.n_boundary_edges == 0 and welded.loops == [[]]


def test_torus_with_random_flips_is_one_closed_patch():
    import trimesh

    torus = trimesh.creation.torus(1.0, 0.3, major_sections=24, minor_sections=12)
    faces = np.asarray(torus.faces).copy()
    flip = np.random.default_rng(0).random(len(faces)) < 0.5
    faces[flip] = faces[flip, ::-1]
    patches = extract_patches((np.asarray(torus.vertices), faces))
    assert patches.n_patches == 1 and patches.n_boundary_edges == 0 and patches.n_orientability_cuts == 0
    # The orientation reversing the fewer faces is chosen: the reversed set is the minority of
    # the random flips or of their complement.
    assert patches.patch_flip.sum() == min(flip.sum(), (~flip).sum())
    assert np.array_equal(patches.patch_flip, flip) or np.array_equal(patches.patch_flip, ~flip)


def random_broken_mesh(seed):
    """A sphere with random holes, random flips, a few duplicated (non-manifold) faces."""
    rng = np.random.default_rng(seed)
    vertices, faces = icosphere(2)
    faces = faces[rng.random(len(faces)) < 0.8]
    extra = faces[rng.choice(len(faces), 5, replace=False)][:, [0, 1]]
    fins = np.column_stack([extra, len(vertices) + np.arange(5)])
    vertices = np.concatenate([vertices, rng.normal(size=(5, 3)) * 2])
    faces = np.concatenate([faces, fins])
    flip = rng.random(len(faces)) < 0.4
    faces[flip] = faces[flip, ::-1]
    return vertices, faces


@pytest.mark.parametrize("strict", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_patches_and_boundaries_match_the_naive_reference(seed, strict):
    vertices, faces = random_broken_mesh(seed)
    patches = extract_patches((vertices, faces), strict=strict)
    face_patch, flip, n_cuts = naive_patches_3d(faces, strict=strict)
    assert patches.face_patch.tolist() == face_patch
    assert patches.n_orientability_cuts == n_cuts == 0
    # Same orientation up to one global flip per patch.
    relative = patches.patch_flip ^ np.array(flip)
    for p in range(patches.n_patches):
        assert len(set(relative[patches.face_patch == p].tolist())) == 1
    reference = naive_boundary(patches.oriented_faces, patches.face_patch)
    traced = {p: Counter() for p in range(patches.n_patches)}
    for p, loops in enumerate(patches.loops):
        for loop in loops:
            traced[p].update(loop_edges(loop))
    for p in range(patches.n_patches):
        assert traced[p] == reference.get(p, Counter())
        mine = patches.boundary_edges[patches.boundary_patch == p]
        assert Counter(map(tuple, mine.tolist())) == reference.get(p, Counter())


def test_mobius_matches_reference_bfs():
    vertices, faces = mobius_strip(n=7)
    _, _, n_cuts = naive_patches_3d(faces)
    assert extract_patches((vertices, faces)).n_orientability_cuts == n_cuts == 1


def test_polylines_split_at_junctions_and_carry_endpoint_charges():
    # A "Y": three arms meeting at vertex 0, with arm directions mixed; plus a closed triangle.
    vertices = np.array([[0, 0], [1, 0], [2, 0], [-1, 1], [-1, -1], [5, 5], [6, 5], [5, 6]], float)
    segments = np.array([[0, 1], [2, 1], [3, 0], [0, 4], [5, 6], [7, 6], [7, 5]])
    patches = extract_patches((vertices, segments))
    assert patches.n_patches == 4
    assert patches.n_nonmanifold_edges == 1  # one junction
    assert patches.face_patch.tolist() == [0, 0, 1, 2, 3, 3, 3]
    assert patches.patch_flip[0] != patches.patch_flip[1]
    expected = naive_endpoints(patches.oriented_faces, patches.face_patch)
    found = dict(zip(zip(patches.endpoint_patch.tolist(), patches.endpoints.tolist()), patches.endpoint_charge.tolist()))
    assert found == expected
    assert 3 not in patches.endpoint_patch  # the triangle is closed
    assert sorted(patches.endpoint_charge[patches.endpoint_patch == 0].tolist()) == [-1, 1]


def test_polyline_endpoints_match_reference_on_generated_instances():
    instance = generate("random2d", seed=4, flip_prob=0.5)
    scrambled = instance.faces.copy()
    flip = np.random.default_rng(1).random(len(scrambled)) < 0.5
    scrambled[flip] = scrambled[flip, ::-1]
    patches = extract_patches((instance.vertices, scrambled))
    assert patches.n_patches == extract_patches(instance).n_patches
    expected = naive_endpoints(patches.oriented_faces, patches.face_patch)
    found = dict(zip(zip(patches.endpoint_patch.tolist(), patches.endpoints.tolist()), patches.endpoint_charge.tolist()))
    assert found == expected
    assert all(len(patches.endpoints[patches.endpoint_patch == p]) == 2 for p in range(patches.n_patches))


def test_bad_arrays_raise_input_error():
    with pytest.raises(InputError):
        extract_patches((SQUARE, np.array([[0, 1, 7]])))
    with pytest.raises(InputError):
        extract_patches((SQUARE, np.array([[0, 1]])))
