"""Public assembly API: libigl cross-checks, input validation, energy glue, CLI, orientation."""

import json
import math
import subprocess
import sys

import igl
import numpy as np
import pytest

from assembly import (
    boundary_matrix_2d,
    boundary_matrix_3d,
    facet_quadrature_matrix,
    patch_winding_numbers,
    solid_angles,
    triangle_rule,
    winding_numbers,
)
from assembly_cases import REF_3D_EDGE_PATCH, REF_3D_EDGES, REF_3D_VERTICES, random_fan_patches, sphere_with_gaps
from qubo_bench.cli import main as cli_main
from qubo_bench.energy_model import assemble_instance
from qubo_bench.errors import InputError
from qubo_bench.instance import Instance, save_instance
from qubo_bench.orientation import face_flips, outward_spins
from qubo_bench.patches import extract_patches
from solvers import formats


def test_solid_angles_and_winding_numbers_match_libigl():
    rng = np.random.default_rng(0)
    vertices, faces, _, _, _ = random_fan_patches(rng, n_patches=2, spacing=1.0)
    points = rng.normal(size=(25, 3))
    angles = solid_angles(vertices, faces, points)
    for p in range(0, 25, 6):
        for f in range(0, len(faces), 4):
            a, b, c = vertices[faces[f]]
            # libigl returns the solid angle as a fraction of the sphere, Ω / 4π
            assert angles[p, f] / (4 * math.pi) == pytest.approx(igl.solid_angle(a[None], b[None], c[None], points[p][None]),
                                                                 rel=1e-10, abs=1e-14)
    sphere_vertices, sphere_faces = sphere_with_gaps()
    inside_and_out = np.vstack([rng.uniform(-0.5, 0.5, (20, 3)), rng.uniform(-3, 3, (20, 3))])
    np.testing.assert_allclose(winding_numbers(sphere_vertices, sphere_faces, inside_and_out),
                               igl.winding_number(sphere_vertices, sphere_faces, inside_and_out), rtol=1e-10, atol=1e-12)
    square = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], float)
    sides = np.array([(0, 1), (1, 2), (2, 3)])  # open: one side missing
    points2 = rng.uniform(-1, 2, (30, 2))
    np.testing.assert_allclose(winding_numbers(square, sides, points2), igl.winding_number(square, sides, points2),
                               rtol=1e-10, atol=1e-12)


def test_winding_numbers_on_a_large_open_mesh_match_libigl_solid_angles():
    # per-triangle solid angles: igl.winding_number itself varied between calls on this mesh
    from qubo_bench.generators import generate

    instance = generate("attachments3d", seed=2, shape="torus", faces=5000, patches=6).with_truth_applied()
    body = slice(*instance.meta["parts"][0]["faces"])
    vertices, faces = instance.vertices, instance.faces[body]
    points = np.array([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.05), (0.0, 0.0, 1.0), (1.3, 0.2, 0.1)])
    expected = [sum(igl.solid_angle(*(vertices[corner][None] for corner in face), p[None]) for face in faces)
                for p in points]
    np.testing.assert_allclose(winding_numbers(vertices, faces, points), expected, rtol=1e-10, atol=1e-12)


def test_patch_winding_numbers_apply_spins():
    vertices, faces = sphere_with_gaps()
    patches = extract_patches(Instance(vertices, faces))
    spins = np.array([1, -1, 1, -1])
    points = np.array([(0.0, 0.1, 0.2), (0.3, -0.2, 0.1)])
    expected = winding_numbers(vertices, patches.oriented_faces, points, spins[patches.face_patch])
    np.testing.assert_allclose(patch_winding_numbers(vertices, patches.oriented_faces, patches.face_patch, spins, points), expected)
    full = patch_winding_numbers(vertices, patches.oriented_faces, patches.face_patch, np.ones(4), points)
    assert np.all(full > 0.5)


@pytest.mark.parametrize("eps", [0.0, -1e-3, float("nan"), float("inf")])
def test_eps_must_be_positive(eps):
    with pytest.raises(ValueError, match="eps must be"):
        boundary_matrix_3d(REF_3D_VERTICES, REF_3D_EDGES, REF_3D_EDGE_PATCH, 2, eps=eps)
    with pytest.raises(InputError, match="eps must be"):
        assemble_instance(Instance(*sphere_with_gaps()), eps=eps)


def test_orders_and_rules_out_of_range():
    with pytest.raises(ValueError, match=r"order must be an integer in \[2, 32\]"):
        boundary_matrix_3d(REF_3D_VERTICES, REF_3D_EDGES, REF_3D_EDGE_PATCH, 2, order=1)
    with pytest.raises(ValueError, match=r"quadrature order must be an integer in \[1, 40\]"):
        facet_quadrature_matrix(REF_3D_VERTICES, [(0, 1, 2), (3, 4, 5)], [0, 1], 2, order=41)
    with pytest.raises(ValueError, match="Dunavant rules are tabled"):
        triangle_rule(7, "dunavant")
    with pytest.raises(ValueError, match="unknown triangle rule"):
        triangle_rule(3, "simpson")
    instance = Instance(*sphere_with_gaps())
    for method, order in (("boundary", 40), ("quadrature", 0), ("quadrature", 2.5)):
        with pytest.raises(InputError, match=f"--order for the {method} method"):
            assemble_instance(instance, method=method, order=order)


def test_unknown_method_and_missing_patches():
    instance = Instance(*sphere_with_gaps())
    with pytest.raises(InputError, match="unknown assembly method 'multipole'"):
        assemble_instance(instance, method="multipole")
    empty = extract_patches(instance)
    empty = type(empty)(dim=3, n_patches=0, face_patch=np.zeros(0, np.int64), patch_flip=np.zeros(0, bool),
                        oriented_faces=np.zeros((0, 3), np.int64), boundary_edges=np.zeros((0, 2), np.int64),
                        boundary_patch=np.zeros(0, np.int64))
    with pytest.raises(InputError, match="no patches"):
        assemble_instance(instance, patches=empty)


def test_bad_arrays_are_named():
    with pytest.raises(ValueError, match="boundary_patch has entries outside"):
        boundary_matrix_3d(REF_3D_VERTICES, REF_3D_EDGES, REF_3D_EDGE_PATCH + 1, 2)
    with pytest.raises(ValueError, match="boundary_edges must have shape"):
        boundary_matrix_3d(REF_3D_VERTICES, REF_3D_EDGES[:, :1], REF_3D_EDGE_PATCH, 2)
    with pytest.raises(ValueError, match="endpoint_charge must be"):
        boundary_matrix_2d(REF_3D_VERTICES[:, :2], [0, 1], [0, 1], [0, 0], 1)
    with pytest.raises(ValueError, match="zero-size bounding box"):
        boundary_matrix_2d(np.zeros((2, 2)), [0, 1], [-1, 1], [0, 0], 1)


def test_zero_length_edges_are_skipped():
    vertices = np.vstack([REF_3D_VERTICES, REF_3D_VERTICES[1]])  # vertex 6 duplicates vertex 1
    edges = np.vstack([REF_3D_EDGES, [(1, 6)]])
    plain = boundary_matrix_3d(REF_3D_VERTICES, REF_3D_EDGES, REF_3D_EDGE_PATCH, 2)
    padded = boundary_matrix_3d(vertices, edges, np.r_[REF_3D_EDGE_PATCH, 0], 2)
    np.testing.assert_array_equal(plain.Q, padded.Q)
    assert padded.info["n_skipped_zero_length"] == 1


def test_energy_model_fields():
    instance = Instance(*sphere_with_gaps())
    model = assemble_instance(instance, eps=2e-3)
    assert model.problem.n == model.patches.n_patches == 4
    assert model.eps_rel == 2e-3 and model.eps_abs == pytest.approx(2e-3 * 2 * math.sqrt(3) * 0.9999, rel=1e-3)
    assert model.method == "boundary" and model.order == 8
    assert set(model.timings) >= {"patches", "assembly", "kernel"}
    assert np.all(np.diag(model.Lambda) > 0) and np.allclose(model.Lambda - np.diag(np.diag(model.Lambda)), 0)
    quadrature = assemble_instance(instance, method="quadrature", order=3)
    assert math.isnan(quadrature.eps_abs) and np.all(np.diag(quadrature.Q) == 0)


def test_cli_writes_every_format(tmp_path, capsys):
    vertices, faces = sphere_with_gaps(subdivisions=1, gap=0.2)
    source = tmp_path / "gaps.npz"
    save_instance(Instance(vertices, faces, meta={"family": "test"}), source)
    out = tmp_path / "energy.npz"
    assert cli_main(["assemble", str(source), "-o", str(out), "--eps", "2e-4"]) == 0
    problem = formats.read_energy_npz(out)
    with np.load(out, allow_pickle=False) as data:
        assert {"Q", "h", "offset", "Lambda", "face_patch", "patch_flip", "eps_abs", "eps_rel", "method", "meta"} <= set(data.files)
        assert str(data["method"]) == "boundary" and float(data["eps_rel"]) == 2e-4
        assert data["face_patch"].shape == (len(faces),) and data["patch_flip"].dtype == bool
        meta = json.loads(str(data["meta"]))
        assert meta["n_patches"] == problem.n and meta["instance_meta"]["family"] == "test"
    spins = np.random.default_rng(0).choice([-1, 1], (20, problem.n))
    energies = problem.energies(spins)
    readers = {"bqm": formats.read_bqm, "orlib": formats.read_orlib, "mqlib": formats.read_mqlib}
    capsys.readouterr()
    for name, reader in readers.items():
        path = tmp_path / f"energy.{name}"
        assert cli_main(["assemble", str(source), "-o", str(path), "--format", name, "--eps", "2e-4"]) == 0
        out = capsys.readouterr().out
        # BQM files keep the constant, MQLib files in a comment; OR-Library files cannot, so the command prints it
        constant = float(out.split("E(s) = ")[1].split(" ")[0]) if name == "orlib" else 0.0
        np.testing.assert_allclose(constant + reader(path).energies(spins), energies, rtol=1e-12, atol=1e-12)
        assert ("E(s) = " in out) == (name != "bqm")


@pytest.mark.parametrize("args,message", [
    (["--method", "fmm"], "unknown assembly method"),
    (["--eps", "0"], "eps must be"),
    (["--order", "1"], "--order for the boundary method"),
    (["--method", "quadrature", "--order", "99"], "--order for the quadrature method"),
    (["--format", "csv"], "unknown --format"),
])
def test_cli_bad_input_is_one_line(tmp_path, capsys, args, message):
    source = tmp_path / "gaps.npz"
    save_instance(Instance(*sphere_with_gaps(subdivisions=1, gap=0.2)), source)
    assert cli_main(["assemble", str(source), "-o", str(tmp_path / "x.npz"), *args]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]
    assert not (tmp_path / "x.npz").exists()


def test_console_entry_point_reports_one_line(tmp_path):
    source = tmp_path / "gaps.npz"
    save_instance(Instance(*sphere_with_gaps(subdivisions=1, gap=0.2)), source)
    run = subprocess.run([sys.executable, "-m", "qubo_bench", "assemble", str(source), "-o", str(tmp_path / "x.npz"),
                          "--eps", "-1"], capture_output=True, text=True)
    assert run.returncode == 2 and run.stderr.strip() == (
        "qubo-bench: error: eps must be a finite number > 0 (relative to the bounding-box diagonal), got -1.0")


def test_cli_refuses_a_file_without_geometry(tmp_path, capsys):
    energy = tmp_path / "q.npz"
    np.savez(energy, Q=np.eye(2))
    assert cli_main(["assemble", str(energy), "-o", str(tmp_path / "out.npz")]) == 2
    assert "not an instance file" in capsys.readouterr().err


def test_face_flips_combines_patch_flip_and_spins():
    vertices, faces = sphere_with_gaps()
    flips = np.zeros(len(faces), bool)
    flips[[0, 5, 9]] = True
    patches = extract_patches(Instance(vertices, np.where(flips[:, None], faces[:, ::-1], faces)))
    spins = np.array([1, -1, 1, 1])
    expected = patches.patch_flip ^ (spins[patches.face_patch] == -1)
    np.testing.assert_array_equal(face_flips(patches, spins), expected)
    with pytest.raises(ValueError, match="spins must be"):
        face_flips(patches, np.array([1, 0, 1, 1]))


def _exhaustive_minimum(Q):
    n = len(Q)
    states = 1 - 2 * ((np.arange(2**n)[:, None] >> np.arange(n)) & 1)
    energies = np.einsum("ij,jk,ik->i", states, Q, states)
    return states[np.argmin(energies)]


@pytest.mark.parametrize("dim", [2, 3])
def test_energy_minimum_oriented_outward_recovers_the_truth(dim):
    rng = np.random.default_rng(dim)
    if dim == 3:
        vertices, faces = sphere_with_gaps()
    else:
        angles = np.linspace(0, 2 * np.pi, 61)[:-1]
        vertices = np.column_stack([np.cos(angles), np.sin(angles)])
        faces = np.array([(i, (i + 1) % 60) for i in range(60) if i % 15 != 7])  # counter-clockwise, with gaps
    truth_flipped = rng.uniform(size=len(faces)) < 0.4
    instance = Instance(vertices, np.where(truth_flipped[:, None], faces[:, ::-1], faces), truth_flipped)
    model = assemble_instance(instance)
    assert model.problem.n == 4
    spins = _exhaustive_minimum(model.Q)
    for start in (spins, -spins):
        oriented, info = outward_spins(instance, model.patches, start)
        np.testing.assert_array_equal(face_flips(model.patches, oriented), truth_flipped)
        assert info["winding_score"] > 0.2
