"""open3d: open surfaces with no inside, truth up to a global flip (issue 14 §5)."""

import numpy as np
import pytest

from qubo_bench.errors import InputError
from qubo_bench.generators import generate
from qubo_bench.generators.open_surfaces3d import OPEN_SHAPES, open_shape
from qubo_bench.patches import extract_patches
from qubo_bench.scoring import accuracy_up_to_flip, face_measures
from qubo_bench.sign_aware import vote_significance


@pytest.mark.parametrize("shape", OPEN_SHAPES)
def test_open_shapes_are_one_consistent_open_patch(shape):
    vertices, faces = open_shape(shape, 800)
    patches = extract_patches((vertices, faces), strict=True)
    assert patches.n_patches == 1 and not patches.patch_flip.any()  # consistent as built
    assert patches.n_boundary_edges > 0  # open: no inside
    assert np.all(face_measures(vertices, faces) > 0)
    assert 400 <= len(faces) <= 1600


@pytest.mark.parametrize("shape", OPEN_SHAPES)
def test_open3d_has_gapped_patches_and_flip_free_truth(shape):
    instance = generate("open3d", seed=3, shape=shape, faces=1000, patches=12)
    again = generate("open3d", seed=3, shape=shape, faces=1000, patches=12)
    assert np.array_equal(instance.faces, again.faces)
    assert instance.meta["truth_up_to_flip"] is True
    true_faces = np.where(instance.truth_flipped[:, None], instance.faces[:, ::-1], instance.faces)
    truth = extract_patches((instance.vertices, true_faces), strict=True)
    assert truth.n_patches == 12 and not truth.patch_flip.any()  # gaps keep regions apart, each consistent
    assert 0 < instance.truth_flipped.mean() < 1


def test_unknown_open_shape_is_an_input_error():
    with pytest.raises(InputError, match="open shape"):
        generate("open3d", shape="cube")


def test_energy_orients_a_sheet_where_rays_cannot():
    from qubo_bench.orienters import get_orienter

    instance = generate("open3d", seed=0, shape="sheet", faces=1280, patches=10)
    weights = face_measures(instance.vertices, instance.faces)
    auto = get_orienter("auto").orient(instance, seed=0)
    assert accuracy_up_to_flip(auto.flipped, instance.truth_flipped, weights) == 1.0
    rays = get_orienter("rays").orient(instance, seed=0)
    assert accuracy_up_to_flip(rays.flipped, instance.truth_flipped, weights) < 0.9


def naive_significance(a, b):
    out = []
    for x, y in zip(a, b):
        z = (x - y) / np.sqrt(x + y + 1.0)
        out.append(min(1.0, max(0.0, (abs(z) - 1.0) / 2.0)))
    return np.array(out)


def test_vote_significance_matches_its_definition():
    rng = np.random.default_rng(0)
    a, b = rng.integers(0, 64, 50), rng.integers(0, 64, 50)
    assert np.allclose(vote_significance(a, b), naive_significance(a, b))
    assert vote_significance([0], [0])[0] == 0.0 and vote_significance([64], [0])[0] == 1.0


def test_transparency_and_its_gate():
    from qubo_bench.sign_aware import T_FULL, T_NONE, transparency, transparency_gate

    assert transparency([10, 0], [5, 3], [4, 0]) == pytest.approx(4 / 14)
    assert transparency([0], [0], [0]) == 1.0  # nothing seen: no evidence
    assert transparency_gate(T_FULL) == 1.0 and transparency_gate(0.1) == 1.0
    assert transparency_gate(T_NONE) == 0.0 and transparency_gate(1.0) == 0.0
    assert transparency_gate((T_FULL + T_NONE) / 2) == pytest.approx(0.5)


def test_auto_leaves_a_transparent_sheet_to_the_energy():
    from qubo_bench.orienters.energy_orienters import orient_by_energy

    instance = generate("open3d", seed=0, shape="sheet", faces=2000, patches=50)
    flipped, info = orient_by_energy(instance, energy="dirichlet+rays", solver="by-size", seed=0,
                                     vote_weighting="confidence", connect=True)
    assert info["transparency"] > 0.7 and info["vote_gate"] < 0.7
    weights = face_measures(instance.vertices, instance.faces)
    assert accuracy_up_to_flip(flipped, instance.truth_flipped, weights) == 1.0
