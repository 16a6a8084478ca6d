"""Generators: determinism, ground truth (consistency, winding numbers), knobs, parameter checks."""

import numpy as np
import pytest

from assembly import winding_numbers
from qubo_bench.errors import InputError
from qubo_bench.generators import FAMILIES, generate
from qubo_bench.generators.shapes2d import torso_outline
from qubo_bench.instance import Instance
from qubo_bench.patches import extract_patches, manifold_adjacency

FAMILY_NAMES = sorted(FAMILIES)
INSIDE_3D = {
    "sphere": [[0, 0, 0], [0.4, 0.2, -0.1]],
    "torus": [[1, 0, 0], [0, -1, 0.05], [-0.7, 0.7, 0]],
    "capsule": [[0, 0, 0], [0, 0, 0.9], [0.2, 0, -0.8]],
    "box": [[0, 0, 0], [0.3, -0.3, 0.3]],
    "union": [[-2.6, 0, 0], [1, 0, 0], [2.6, 0, 0]],
}
OUTSIDE_3D = {
    "sphere": [[0, 0, 1.3], [5, 5, 5]],
    "torus": [[0, 0, 0], [0, 0, 1], [5, 5, 5]],
    "capsule": [[0.8, 0, 0], [0, 0, 1.5], [5, 5, 5]],
    "box": [[0.7, 0, 0], [5, 5, 5]],
    "union": [[-1.47, 0, 0], [0, 0, 0], [0, 0, 1.5], [5, 5, 5]],
}


def solid_faces(instance: Instance) -> np.ndarray:
    """Faces (in true orientation) of the parts that bound the original solid."""
    true = instance.with_truth_applied()
    ranges = [part["faces"] for part in instance.meta["parts"] if part["solid"]]
    return np.concatenate([true.faces[a:b] for a, b in ranges])


def winding_3d(instance: Instance, faces: np.ndarray, points) -> np.ndarray:
    """The exact solid-angle sum (the project's kernel, checked against libigl in test_assembly_api).

    Not ``igl.winding_number``: on open meshes of a few thousand faces libigl 2.6.3 returned a
    different value at the same point from call to call (seen at a torus's centre).
    """
    return winding_numbers(instance.vertices, np.ascontiguousarray(faces), np.asarray(points, np.float64))


def winding_2d(vertices: np.ndarray, segments: np.ndarray, points) -> np.ndarray:
    """Naive angle sum: w(p) = (1/2π) Σ signed angle from a − p to b − p (MATH.md §1)."""
    points = np.asarray(points, np.float64)
    a = vertices[segments[:, 0]][None] - points[:, None]
    b = vertices[segments[:, 1]][None] - points[:, None]
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    dot = (a * b).sum(axis=-1)
    return np.arctan2(cross, dot).sum(axis=1) / (2 * np.pi)


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_same_seed_same_instance_and_meta_records_everything(family):
    first, second, other = generate(family, seed=5), generate(family, seed=5), generate(family, seed=6)
    for key in ("vertices", "faces", "truth_flipped"):
        assert np.array_equal(getattr(first, key), getattr(second, key))
    assert first.meta == second.meta
    assert not (np.array_equal(first.faces, other.faces) and np.array_equal(first.truth_flipped, other.truth_flipped))
    assert first.meta["family"] == family and first.meta["seed"] == 5
    assert set(first.meta["params"]) == set(FAMILIES[family].params)
    assert first.dim == FAMILIES[family].dim
    parts = first.meta["parts"]
    assert parts[0]["faces"][0] == 0 and parts[-1]["faces"][1] == first.n_faces


@pytest.mark.parametrize("family", FAMILY_NAMES)
@pytest.mark.parametrize("seed", [0, 1])
def test_after_applying_truth_every_manifold_join_is_consistent(family, seed):
    instance = generate(family, seed=seed)
    assert instance.truth_flipped is not None and instance.truth_flipped.shape == (instance.n_faces,)
    true = instance.with_truth_applied()
    if instance.dim == 3:
        _, _, needs_flip, _ = manifold_adjacency(true.faces, len(true.vertices))
        assert not needs_flip.any()
    else:
        starts = np.bincount(true.faces[:, 0], minlength=len(true.vertices))
        ends = np.bincount(true.faces[:, 1], minlength=len(true.vertices))
        degree_two = starts + ends == 2
        assert np.array_equal(starts[degree_two], ends[degree_two])
    # Patches found on the given faces are exactly the truth's patches, each flipped as a whole.
    given, truth = extract_patches(instance), extract_patches(true, strict=True)
    assert given.n_patches == truth.n_patches
    for p in range(given.n_patches):
        assert len(set(instance.truth_flipped[given.face_patch == p].tolist())) == 1


@pytest.mark.parametrize("family", ["cracks3d", "soup3d"])
@pytest.mark.parametrize("shape", sorted(INSIDE_3D))
def test_closed_families_have_winding_number_one_inside(family, shape):
    instance = generate(family, seed=3, shape=shape, faces=600)
    faces = solid_faces(instance)
    assert np.allclose(winding_3d(instance, faces, INSIDE_3D[shape]), 1.0, atol=1e-6)
    assert np.allclose(winding_3d(instance, faces, OUTSIDE_3D[shape]), 0.0, atol=1e-6)
    if instance.truth_flipped.any():
        assert not np.allclose(winding_3d(instance, instance.faces, INSIDE_3D[shape]), 1.0, atol=1e-3)


@pytest.mark.parametrize("family", ["gaps3d", "attachments3d"])
@pytest.mark.parametrize("shape", sorted(INSIDE_3D))
def test_families_with_holes_have_winding_number_near_one_inside(family, shape):
    instance = generate(family, seed=2, shape=shape, faces=5000, patches=6)
    faces = solid_faces(instance)
    inside = winding_3d(instance, faces, INSIDE_3D[shape])
    assert np.all(inside > 0.75) and np.all(inside < 1.05)
    assert np.all(np.abs(winding_3d(instance, faces, OUTSIDE_3D[shape])) < 0.2)


def test_nonmanifold3d_body_is_closed_and_walls_and_fins_are_nonmanifold():
    instance = generate("nonmanifold3d", seed=0, walls=2, fins=2, resolution=4)
    faces = solid_faces(instance)
    assert np.allclose(winding_3d(instance, faces, [[0.5, 0.5, 0.5], [1.5, 0.2, 0.7], [2.5, 0.5, 0.5]]), 1.0)
    assert np.allclose(winding_3d(instance, faces, [[1.5, 0.5, 1.5], [-1, 0, 0]]), 0.0, atol=1e-9)
    patches = extract_patches(instance.with_truth_applied(), strict=True)
    # Two walls cut the box surface into three rings; two walls and two fins are patches of their own.
    assert patches.n_patches == 3 + 2 + 2
    assert patches.n_nonmanifold_edges > 0
    assert [part["solid"] for part in instance.meta["parts"]] == [True, False, False, False, False]


def test_user_mesh_is_the_base_shape_and_is_turned_outward(tmp_path):
    import trimesh

    box = trimesh.creation.box()
    inward = tmp_path / "inward.off"
    Instance(np.asarray(box.vertices), np.asarray(box.faces)[:, ::-1])  # valid geometry
    inward.write_text(
        "OFF\n8 12 0\n"
        + "".join(f"{x} {y} {z}\n" for x, y, z in box.vertices)
        + "".join(f"3 {c} {b} {a}\n" for a, b, c in box.faces)
    )
    instance = generate("cracks3d", seed=0, mesh=str(inward), patches=3)
    assert instance.n_faces == 12 and instance.meta["params"]["mesh"] == str(inward)
    assert np.allclose(winding_3d(instance, solid_faces(instance), [[0, 0, 0]]), 1.0)
    holey = tmp_path / "holey.off"
    holey.write_text(
        "OFF\n8 11 0\n"
        + "".join(f"{x} {y} {z}\n" for x, y, z in box.vertices)
        + "".join(f"3 {a} {b} {c}\n" for a, b, c in box.faces[1:])
    )
    with pytest.raises(InputError, match="closed, manifold"):
        generate("gaps3d", mesh=str(holey))


@pytest.mark.parametrize("shape", ["circle", "star", "polygon"])
def test_gaps2d_truth_has_winding_number_near_one_inside(shape):
    instance = generate("gaps2d", seed=1, shape=shape, segments=64, pieces=4, gap=1)
    true = instance.with_truth_applied()
    inside = winding_2d(true.vertices, true.faces, [[0, 0], [0.2, -0.1]])
    assert np.all(np.abs(inside - 1) < 0.1)
    assert np.all(np.abs(winding_2d(true.vertices, true.faces, [[3, 0], [-2, 2]])) < 0.1)
    closed = generate("gaps2d", seed=1, shape=shape, pieces=1, gap=0).with_truth_applied()
    assert np.allclose(winding_2d(closed.vertices, closed.faces, [[0, 0]]), 1.0)
    assert extract_patches(closed).n_boundary_edges == 0


def test_torso2d_body_winds_once_and_attachments_sit_on_the_body():
    instance = generate("torso2d", seed=0)
    true = instance.with_truth_applied()
    body = solid_faces(instance)
    assert np.all(np.abs(winding_2d(true.vertices, body, [[0, 0], [0, 0.6], [0, -0.8]]) - 1) < 0.15)
    attachments = [part for part in instance.meta["parts"] if not part["solid"]]
    assert [part["name"] for part in attachments] == ["shoulder", "side"]
    outline = torso_outline(instance.meta["params"]["segments"])
    for part in attachments:
        a, b = part["faces"]
        ends = true.vertices[[true.faces[a, 0], true.faces[b - 1, 1]]]
        distance = np.linalg.norm(ends[:, None] - outline[None], axis=-1).min(axis=1)
        assert np.all(distance < 1e-9)
        assert not part["closed"]
    # Gaps never open under an attachment: its endpoints sit on vertices of the (cut) body.
    for seed in range(10):
        cut = generate("torso2d", seed=seed, pieces=8)
        body_vertices = cut.vertices[np.unique(solid_faces(cut))]
        for part in [p for p in cut.meta["parts"] if not p["solid"]]:
            a, b = part["faces"]
            ends = cut.vertices[[min(cut.faces[a]), max(cut.faces[b - 1])]]
            assert np.linalg.norm(ends[:, None] - body_vertices[None], axis=-1).min(axis=1).max() < 1e-9
    # Sunk in by attachment_offset, the endpoints lie inside the complete torso.
    sunk = generate("torso2d", seed=0, attachment_offset=0.03).with_truth_applied()
    closed_outline = np.stack([np.arange(len(outline)), (np.arange(len(outline)) + 1) % len(outline)], axis=1)
    for part in [p for p in sunk.meta["parts"] if not p["solid"]]:
        a, b = part["faces"]
        ends = sunk.vertices[[sunk.faces[a, 0], sunk.faces[b - 1, 1]]]
        assert np.allclose(winding_2d(outline, closed_outline, ends), 1.0, atol=1e-6)


def test_random2d_shapes_each_wind_once_around_their_centre():
    instance = generate("random2d", seed=3, shapes=5)
    true = instance.with_truth_applied()
    shapes = {}
    for part in instance.meta["parts"]:
        shapes.setdefault(part["name"].split("_")[0], []).append(part["faces"])
    assert len(shapes) == 5
    for ranges in shapes.values():
        segments = np.concatenate([true.faces[a:b] for a, b in ranges])
        centre = true.vertices[np.unique(segments)].mean(axis=0)
        assert abs(winding_2d(true.vertices, segments, [centre])[0] - 1) < 0.15
        assert abs(winding_2d(true.vertices, true.faces, [centre])[0] - 1) < 0.15  # shapes do not overlap


def test_attachments3d_has_open_arms_and_a_closed_handle():
    instance = generate("attachments3d", seed=0, open_parts=2, closed_parts=1, patches=3)
    names = [part["name"] for part in instance.meta["parts"]]
    assert names == ["body", "arm1", "arm2", "handle1"]
    true = instance.with_truth_applied()
    patches = extract_patches(true, strict=True)
    body_patches = len(set(patches.face_patch[slice(*instance.meta["parts"][0]["faces"])].tolist()))
    assert patches.n_patches == body_patches + 3
    for part in instance.meta["parts"][1:]:
        p = patches.face_patch[part["faces"][0]]
        assert len(patches.loops[p]) == (0 if part["closed"] else 2)
    # Half inserted: each arm has vertices inside and outside the body.
    body = solid_faces(instance)
    for part in instance.meta["parts"][1:3]:
        used = np.unique(true.faces[slice(*part["faces"])])
        w = winding_3d(instance, body, true.vertices[used])
        assert (w > 0.5).any() and (w < 0.5).any()


def test_size_and_difficulty_knobs():
    assert extract_patches(generate("soup3d", faces=1280)).n_patches == 1280
    many = extract_patches(generate("gaps3d", faces=5000, patches=60)).n_patches
    assert 45 <= many <= 80
    assert not generate("gaps3d", flip_prob=0.0).truth_flipped.any()
    assert generate("cracks3d", flip_prob=1.0).truth_flipped.all()
    narrow, wide = generate("gaps3d", gap=1), generate("gaps3d", gap=2)
    assert wide.n_faces < narrow.n_faces
    assert generate("gaps2d", segments=200).n_faces > generate("gaps2d", segments=50).n_faces
    for family in FAMILIES.values():
        assert set(family.size_knobs) <= set(family.params)
        assert set(family.difficulty_knobs) <= set(family.params)


def test_string_parameters_are_converted():
    assert generate("gaps2d", segments="40", flip_prob="0.25").meta["params"] == generate(
        "gaps2d", segments=40, flip_prob=0.25
    ).meta["params"]


@pytest.mark.parametrize(
    "family, params, message",
    [
        ("nope", {}, "unknown family"),
        ("gaps3d", {"colour": 1}, "no parameter 'colour'"),
        ("gaps3d", {"faces": "many"}, "needs a int"),
        ("gaps3d", {"faces": 2.5}, "needs a int"),
        ("gaps3d", {"flip_prob": 1.5}, r"\[0, 1\]"),
        ("gaps3d", {"gap": 0}, "gap must be at least 1"),
        ("gaps3d", {"shape": "teapot"}, "unknown shape"),
        ("gaps2d", {"shape": "teapot"}, "unknown shape"),
        ("gaps2d", {"pieces": 40, "segments": 40}, "do not fit"),
        ("nonmanifold3d", {"fins": 9, "walls": 0, "resolution": 2}, "do not fit"),
        ("torso2d", {"attachment_size": 0.9}, "attachment_size"),
    ],
)
def test_bad_parameters_are_input_errors(family, params, message):
    with pytest.raises(InputError, match=message):
        generate(family, seed=0, **params)
    with pytest.raises(InputError):
        generate("gaps3d", seed=-1)
