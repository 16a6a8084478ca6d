"""Generators with the scale campaign's knobs (many patches, polylines, parts, walls), at small sizes.

The same invariants as tests/test_generators.py — ground truth consistent, patches flipped whole,
winding numbers by the project's exact kernel — plus determinism by seed, the patch counts the
knobs promise, and the shipped scale campaigns themselves.
"""

import os

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from qubo_bench.campaign.toml_schema import load_campaign, tomllib
from qubo_bench.campaign.shipped import shipped_campaign_path, shipped_campaigns
from qubo_bench.generators import generate
from qubo_bench.generators.common import cut_into_regions
from qubo_bench.patches import extract_patches, manifold_adjacency
from solvers.registry import BUILTIN_SOLVERS
from test_generators import INSIDE_3D, OUTSIDE_3D, solid_faces, winding_2d, winding_3d

MANY = [
    ("soup3d", {"shape": "torus", "faces": 400}),
    ("gaps3d", {"shape": "torus", "faces": 4000, "patches": 300}),
    ("cracks3d", {"shape": "torus", "faces": 2400, "patches": 400}),
    ("attachments3d", {"faces": 3000, "patches": 150, "open_parts": 16, "closed_parts": 8}),
    ("nonmanifold3d", {"walls": 20, "fins": 10, "resolution": 2}),
    ("random2d", {"shapes": 12, "pieces": 10, "segments": 40}),
]


def _assert_truth_is_consistent(instance):
    true = instance.with_truth_applied()
    if instance.dim == 3:
        _, _, needs_flip, _ = manifold_adjacency(true.faces, len(true.vertices))
        assert not needs_flip.any()
    given, truth = extract_patches(instance), extract_patches(true, strict=True)
    assert given.n_patches == truth.n_patches
    flips = np.zeros(given.n_patches, np.int64)
    np.add.at(flips, given.face_patch, instance.truth_flipped)
    sizes = np.bincount(given.face_patch, minlength=given.n_patches)
    assert np.all((flips == 0) | (flips == sizes))  # every patch flipped as a whole
    return given


@pytest.mark.parametrize("family, params", MANY, ids=[f for f, _ in MANY])
def test_many_patch_instances_are_deterministic_and_consistent(family, params):
    first, again, other = (generate(family, seed=s, **params) for s in (4, 4, 5))
    for key in ("vertices", "faces", "truth_flipped"):
        assert np.array_equal(getattr(first, key), getattr(again, key))
    assert first.meta == again.meta
    assert not np.array_equal(first.truth_flipped, other.truth_flipped)
    patches = _assert_truth_is_consistent(first)
    expected = {
        "soup3d": first.n_faces,
        "cracks3d": 400,
        "nonmanifold3d": 2 * 20 + 1 + 10,
        "random2d": 120,
    }
    if family in expected:
        assert patches.n_patches == expected[family]
    elif family == "gaps3d":
        assert 200 <= patches.n_patches <= 330  # gaps delete small regions whole
    else:
        body = len(set(patches.face_patch[slice(*first.meta["parts"][0]["faces"])].tolist()))
        assert patches.n_patches == body + 24


@pytest.mark.parametrize("family", ["soup3d", "cracks3d"])
def test_closed_many_patch_shapes_wind_once(family):
    params = dict(MANY)[family]
    instance = generate(family, seed=1, **params)
    faces = solid_faces(instance)
    assert np.allclose(winding_3d(instance, faces, INSIDE_3D["torus"]), 1.0, atol=1e-6)
    assert np.allclose(winding_3d(instance, faces, OUTSIDE_3D["torus"]), 0.0, atol=1e-6)


def test_gaps_with_many_patches_wind_as_much_as_the_area_they_keep():
    """On a unit icosphere the winding number at the centre is the kept share of the full solid angle,
    which on a fine icosphere is the kept share of the area (to about 1 %)."""
    import trimesh

    instance = generate("gaps3d", seed=1, shape="sphere", faces=5120, patches=300)
    assert 200 <= _assert_truth_is_consistent(instance).n_patches <= 330
    faces = solid_faces(instance)
    kept_area = trimesh.Trimesh(instance.vertices, faces, process=False).area
    full_area = trimesh.creation.icosphere(subdivisions=4).area
    centre = winding_3d(instance, faces, [[0, 0, 0]])[0]
    assert 0.2 < kept_area / full_area < 0.9  # many small patches: the gaps take a large share
    assert centre == pytest.approx(kept_area / full_area, rel=0.02)
    assert np.abs(winding_3d(instance, faces, OUTSIDE_3D["sphere"])).max() < 0.2


def test_attachments_with_dozens_of_parts():
    instance = generate("attachments3d", seed=0, **dict(MANY)["attachments3d"])
    names = [part["name"] for part in instance.meta["parts"]]
    assert names == ["body"] + [f"arm{k}" for k in range(1, 17)] + [f"handle{k}" for k in range(1, 9)]
    true = instance.with_truth_applied()
    patches = extract_patches(true, strict=True)
    for part in instance.meta["parts"][1:]:
        p = patches.face_patch[part["faces"][0]]
        assert np.all(patches.face_patch[slice(*part["faces"])] == p)  # one part, one patch
        assert len(patches.loops[p]) == (0 if part["closed"] else 2)
    body = solid_faces(instance)
    inside = winding_3d(instance, body, INSIDE_3D["capsule"])
    assert np.all(inside > 0.2) and np.all(inside < 1.05)  # small patches: the gaps take a large share
    assert np.abs(winding_3d(instance, body, OUTSIDE_3D["capsule"])).max() < 0.2
    for part in instance.meta["parts"][1:17]:  # half inserted: every arm has vertices inside and outside
        used = np.unique(true.faces[slice(*part["faces"])])
        w = winding_3d(instance, body, true.vertices[used])
        assert w.max() > 0.1 + w.min()


def test_nonmanifold_with_many_walls_has_one_cell_per_wall_gap():
    instance = generate("nonmanifold3d", seed=0, **dict(MANY)["nonmanifold3d"])
    faces = solid_faces(instance)
    centres = [[k + 0.5, 0.5, 0.5] for k in range(21)]
    assert np.allclose(winding_3d(instance, faces, centres), 1.0)
    assert np.allclose(winding_3d(instance, faces, [[10.5, 0.5, 1.5], [-1, 0, 0], [21.5, 0.5, 0.5]]), 0.0,
                       atol=1e-9)
    patches = extract_patches(instance.with_truth_applied(), strict=True)
    assert patches.n_nonmanifold_edges > 0
    solid = [part["solid"] for part in instance.meta["parts"]]
    assert solid == [True] + [False] * 30


def test_random2d_with_a_hundred_polylines_winds_once_around_each_shape():
    instance = generate("random2d", seed=2, **dict(MANY)["random2d"])
    true = instance.with_truth_applied()
    shapes = {}
    for part in instance.meta["parts"]:
        shapes.setdefault(part["name"].split("_")[0], []).append(part["faces"])
    assert len(shapes) == 12 and all(len(ranges) == 10 for ranges in shapes.values())
    for ranges in shapes.values():
        segments = np.concatenate([true.faces[a:b] for a, b in ranges])
        centre = true.vertices[np.unique(segments)].mean(axis=0)
        own = winding_2d(true.vertices, segments, [centre])[0]
        assert 0.6 < own < 1.0  # ten gaps of one segment in forty leave about three quarters
        assert abs(winding_2d(true.vertices, true.faces, [centre])[0] - own) < 0.05  # shapes stay apart


def test_many_patches_on_a_user_mesh(tmp_path):
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=4)
    path = tmp_path / "sphere.off"
    path.write_text("OFF\n%d %d 0\n" % (len(sphere.vertices), len(sphere.faces))
                    + "".join(f"{x:.17g} {y:.17g} {z:.17g}\n" for x, y, z in sphere.vertices)
                    + "".join(f"3 {a} {b} {c}\n" for a, b, c in sphere.faces))
    cracks = generate("cracks3d", seed=0, mesh=str(path), patches=500)
    assert extract_patches(cracks).n_patches == 500
    assert np.allclose(winding_3d(cracks, solid_faces(cracks), [[0, 0, 0], [0.3, 0.1, 0]]), 1.0, atol=1e-6)
    _assert_truth_is_consistent(cracks)
    gaps = generate("gaps3d", seed=0, mesh=str(path), patches=100)
    assert 60 <= _assert_truth_is_consistent(gaps).n_patches <= 130
    inside = winding_3d(gaps, solid_faces(gaps), [[0, 0, 0]])
    assert 0.6 < inside[0] < 1.05


def _face_graph(vertices, faces):
    f1, f2, _, _ = manifold_adjacency(faces, len(vertices))
    return coo_matrix((np.ones(len(f1)), (f1, f2)), shape=(len(faces), len(faces))).tocsr()


@pytest.mark.parametrize("n_regions", [1, 7, 60, 500])
def test_regions_are_connected_and_every_component_gets_one(n_regions):
    import trimesh

    pieces = [trimesh.creation.icosphere(subdivisions=1) for _ in range(40)]
    vertices = np.concatenate([np.asarray(p.vertices) + [3.0 * k, 0, 0] for k, p in enumerate(pieces)])
    faces = np.concatenate([np.asarray(p.faces) + len(pieces[0].vertices) * k for k, p in enumerate(pieces)])
    region = cut_into_regions(vertices, faces, n_regions, np.random.default_rng(3))
    assert np.array_equal(region, cut_into_regions(vertices, faces, n_regions, np.random.default_rng(3)))
    assert region.min() == 0 and len(np.unique(region)) == max(n_regions, 40)
    graph = _face_graph(vertices, faces)
    for r in np.unique(region):
        members = np.nonzero(region == r)[0]
        assert connected_components(graph[members][:, members], directed=False)[0] == 1
    component = np.repeat(np.arange(40), 80)
    for c in range(40):
        assert len(np.unique(region[component == c])) >= 1
        assert not np.intersect1d(region[component == c], region[component != c]).size


# ------------------------------------------------------------------------ the shipped scale campaigns


def test_scale_campaigns_are_shipped_and_valid():
    assert {"default", "scale", "scale-small"} <= set(shipped_campaigns())
    campaign = load_campaign(shipped_campaign_path("scale"))
    families = {spec.family for spec in campaign.instances}
    assert families == {"soup3d", "gaps3d", "cracks3d", "attachments3d", "nonmanifold3d", "random2d"}
    assert len(campaign.instances) == 6 * 4
    solvers = [s for s in campaign.solvers if s.kind == "solver"]
    builtin = {"exhaustive", "cpsat", "neal", "spectral", "tabu", "steepest-descent", "rank2"}
    assert {s.name for s in solvers} == builtin and builtin <= set(BUILTIN_SOLVERS)
    assert all(s.seeds == (0, 1, 2) for s in solvers if s.name != "exhaustive")
    # One entry per solver, its budget a rule of n (issue 21): at each size every timed solver gets the
    # same time limit, 2e-3 * n seconds clipped to [2, 20], and the hard limit of sandbox.limits.
    from qubo_bench.sandbox.limits import hard_limit

    assert len(solvers) == len(builtin)
    for n, limit in ((100, 2.0), (1000, 2.0), (3000, 6.0), (10000, 20.0)):
        budgets = {spec.name: spec.at_n(n) for spec in solvers if spec.name != "exhaustive"}
        assert {b["time_limit"] for b in budgets.values()} == {limit}, n
        assert all(b["hard_limit"] == hard_limit(limit) for b in budgets.values())
    with open(shipped_campaign_path("scale"), encoding="utf-8") as fh:
        assert 'name = "rank2"' in fh.read()  # left commented for the helper that adds it


def test_scale_small_instances_have_about_the_target_sizes():
    path = shipped_campaign_path("scale-small")
    with open(path, "rb") as fh:
        data = tomllib.load(fh)
    campaign = load_campaign(path)
    targets = [100] * 6 + [1000] * 6
    assert len(data["instances"]) == len(targets)
    for entry, target in zip(data["instances"], targets):
        if target > 100:
            continue  # the n ≈ 1000 instances take seconds; the n ≈ 100 ones check the recipe
        instance = generate(entry["family"], seed=0, **entry["params"])
        n = _assert_truth_is_consistent(instance).n_patches
        assert abs(n - target) <= 0.1 * target, (entry["family"], n)
    neal = {s.label: s for s in campaign.solvers}["neal"]
    assert neal.at_n(100)["params"]["num_sweeps"] > neal.at_n(1000)["params"]["num_sweeps"]  # fewer sweeps as n grows
    assert os.path.basename(path) == "scale-small.toml"


def test_shipped_scale_small_is_what_the_writer_script_writes():
    """The TOML is generated: edit benchmarks/make_scale_campaign.py and rerun it, never the file."""
    import importlib.util

    script = os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks", "make_scale_campaign.py")
    spec = importlib.util.spec_from_file_location("make_scale_campaign", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    with open(shipped_campaign_path("scale-small"), encoding="utf-8") as fh:
        shipped = fh.read()
    assert shipped == module.campaign_text([100, 1000], name="scale-small"), (
        "regenerate: python benchmarks/make_scale_campaign.py --sizes 100,1000 --name scale-small "
        "> qubo_bench/campaign/scale-small.toml (and the same without options for scale.toml)")


def test_run_finds_shipped_campaigns_by_name(capsys):
    from qubo_bench.cli import main

    assert main(["run", "--campaign", "scale-small", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "campaign 'scale-small' is valid: 12 instances, 7 solver configurations" in out
    assert main(["run", "--campaign", "nope", "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert "no shipped campaign 'nope' (shipped: " in err and "scale-small" in err
    assert main(["run", "other.toml", "--campaign", "scale", "--dry-run"]) == 2
    assert "not both" in capsys.readouterr().err
