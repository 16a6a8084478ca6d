"""The generate, info and export commands, and every bad input from the issue via the CLI."""

import json
import subprocess
import sys
import types

import numpy as np
import pytest

from qubo_bench import cli
from qubo_bench.geometry_io import load_geometry
from qubo_bench.instance import load_instance
from qubo_bench.patches import extract_patches, manifold_adjacency


def run_cli(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_generate_info_export_round_trip(tmp_path, capsys):
    instance_path = tmp_path / "g.npz"
    code, out, err = run_cli(capsys, "generate", "gaps3d", "--seed", 3, "--patches", 5, "--param", "gap=2", "-o", instance_path)
    assert code == 0 and err == "" and str(instance_path) in out
    instance = load_instance(instance_path)
    assert instance.meta["params"]["patches"] == 5 and instance.meta["params"]["gap"] == 2
    code, out, _ = run_cli(capsys, "info", instance_path, "--json")
    facts = json.loads(out)
    patches = extract_patches(instance)
    assert code == 0
    assert facts["dimension"] == 3 and facts["faces"] == instance.n_faces and facts["patches"] == patches.n_patches
    assert facts["boundary_edges"] == patches.n_boundary_edges > 0
    assert facts["nonmanifold_edges"] == 0 and facts["orientability_cuts"] == 0
    assert facts["truly_flipped_faces"] == int(instance.truth_flipped.sum())
    assert facts["degenerate_faces_dropped"] == 0 and facts["family"] == "gaps3d" and facts["seed"] == 3
    code, out, _ = run_cli(capsys, "info", instance_path)
    assert code == 0 and "truly flipped faces" in out and "boundary edges" in out
    mesh_path = tmp_path / "true.obj"
    code, _, _ = run_cli(capsys, "export", instance_path, "-o", mesh_path, "--apply-truth")
    assert code == 0
    exported = load_geometry(mesh_path)
    assert np.allclose(exported.vertices, instance.vertices)
    assert np.array_equal(exported.faces, instance.with_truth_applied().faces)
    _, _, needs_flip, _ = manifold_adjacency(exported.faces, len(exported.vertices))
    assert not needs_flip.any()


def test_generate_is_deterministic_through_the_cli(tmp_path, capsys):
    for name in ("a.npz", "b.npz"):
        assert run_cli(capsys, "generate", "torso2d", "--seed", 7, "-o", tmp_path / name)[0] == 0
    a, b = load_instance(tmp_path / "a.npz"), load_instance(tmp_path / "b.npz")
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)
    assert np.array_equal(a.truth_flipped, b.truth_flipped) and a.meta == b.meta


def test_generate_with_a_user_mesh_and_list(tmp_path, capsys):
    import trimesh

    trimesh.creation.icosphere(subdivisions=2).export(tmp_path / "ball.ply")
    code, _, err = run_cli(capsys, "generate", "cracks3d", "--mesh", tmp_path / "ball.ply", "--patches", 4, "-o", tmp_path / "m.npz")
    assert code == 0, err
    assert extract_patches(load_instance(tmp_path / "m.npz")).n_patches == 4
    code, out, _ = run_cli(capsys, "generate", "--list")
    assert code == 0 and all(name in out for name in ("gaps3d", "torso2d", "attachments3d", "random2d"))


def test_export_2d_svg_with_truth(tmp_path, capsys):
    run_cli(capsys, "generate", "gaps2d", "-o", tmp_path / "c.npz")
    code, _, _ = run_cli(capsys, "export", tmp_path / "c.npz", "-o", tmp_path / "c.svg", "--apply-truth")
    assert code == 0
    drawing = load_geometry(tmp_path / "c.svg")
    assert drawing.dim == 2 and drawing.n_faces == load_instance(tmp_path / "c.npz").n_faces


def test_export_db_calls_the_campaign_exporter(tmp_path, capsys, monkeypatch):
    calls = []
    fake = types.ModuleType("qubo_bench.results.export")
    fake.export_results = lambda db_path, fmt, out_path, table: calls.append((db_path, fmt, out_path, table))
    monkeypatch.setitem(sys.modules, "qubo_bench.results.export", fake)
    db = tmp_path / "results.db"
    db.write_bytes(b"")
    assert run_cli(capsys, "export", "--db", db)[0] == 0
    assert run_cli(capsys, "export", "--db", db, "--format", "json", "-o", tmp_path / "r.txt")[0] == 0
    assert run_cli(capsys, "export", "--db", db, "-o", tmp_path / "r.json")[0] == 0
    assert calls == [(str(db), "csv", None, "runs"), (str(db), "json", str(tmp_path / "r.txt"), "runs"),
                     (str(db), "json", str(tmp_path / "r.json"), "runs")]


BAD_FILES = {
    "garbage.ply": b"\x00\x01\x02 not a ply",
    "broken.npz": b"PK\x03\x04 truncated",
    "model.xyz": b"1 2 3\n",
    "nan.obj": b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "range.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
    "empty.obj": b"# nothing\n",
    "empty.off": b"OFF\n0 0 0\n",
}


def write_bad_npz(tmp_path):
    paths = {}
    paths["nan.npz"] = tmp_path / "nan.npz"
    np.savez(paths["nan.npz"], vertices=np.array([[0, 0, np.inf], [1, 0, 0], [0, 1, 0]]), faces=np.array([[0, 1, 2]]))
    paths["shape.npz"] = tmp_path / "shape.npz"
    np.savez(paths["shape.npz"], vertices=np.eye(3), faces=np.array([[0, 1, 2, 0]]))
    paths["range.npz"] = tmp_path / "range.npz"
    np.savez(paths["range.npz"], vertices=np.eye(3), faces=np.array([[0, 1, 3]]))
    paths["empty.npz"] = tmp_path / "empty.npz"
    np.savez(paths["empty.npz"], vertices=np.eye(3), faces=np.zeros((0, 3), int))
    return paths


@pytest.mark.parametrize("command", ["info", "export"])
def test_every_bad_input_gives_one_line_and_a_nonzero_exit(tmp_path, capsys, command):
    paths = {name: tmp_path / name for name in BAD_FILES}
    for name, content in BAD_FILES.items():
        paths[name].write_bytes(content)
    paths.update(write_bad_npz(tmp_path))
    paths["missing.obj"] = tmp_path / "missing.obj"
    expected = {
        "garbage.ply": "not a PLY file",
        "broken.npz": "unreadable",
        "model.xyz": "unknown format",
        "nan.obj": "NaN",
        "range.obj": "out of range",
        "empty.obj": "empty",
        "empty.off": "empty",
        "nan.npz": "NaN or infinite",
        "shape.npz": "shape",
        "range.npz": "out of range",
        "empty.npz": "empty",
        "missing.obj": "no such file",
    }
    for name, message in expected.items():
        extra = ["-o", tmp_path / "out.obj"] if command == "export" else []
        code, out, err = run_cli(capsys, command, paths[name], *extra)
        lines = err.strip().splitlines()
        assert code != 0, name
        assert len(lines) == 1 and lines[0].startswith("qubo-bench: error:"), (name, err)
        assert message in lines[0] and str(paths[name]) in lines[0], (name, lines[0])
        assert "Traceback" not in err and out == ""


@pytest.mark.parametrize(
    "argv, message",
    [
        (["generate", "nope", "-o", "x.npz"], "unknown family"),
        (["generate", "gaps3d", "--param", "gap", "-o", "x.npz"], "KEY=VALUE"),
        (["generate", "gaps3d", "--segments", "9", "-o", "x.npz"], "no parameter 'segments'"),
        (["generate", "gaps2d", "--mesh", "m.obj", "-o", "x.npz"], "does not take --mesh"),
        (["generate", "gaps3d"], "needs -o"),
        (["generate", "gaps3d", "-o", "x.obj"], "must end in .npz"),
        (["export"], "exactly one of INPUT"),
        (["export", "a.npz", "--db", "r.db"], "exactly one of INPUT"),
        (["export", "--db", "missing.db"], "no such file"),
        (["export", "in.npz"], "needs -o"),
    ],
)
def test_bad_command_lines_give_one_line(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "in.npz").write_bytes(b"")
    code, _, err = run_cli(capsys, *argv)
    assert code != 0 and len(err.strip().splitlines()) == 1 and message in err, err


def test_apply_truth_needs_truth(tmp_path, capsys):
    (tmp_path / "t.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    code, _, err = run_cli(capsys, "export", tmp_path / "t.obj", "-o", tmp_path / "o.obj", "--apply-truth")
    assert code != 0 and "ground truth" in err


def test_degenerate_faces_warn_on_one_line_and_are_counted_by_info(tmp_path):
    path = tmp_path / "d.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\nf 1 2 4\n")
    done = subprocess.run(
        [sys.executable, "-m", "qubo_bench", "info", str(path), "--json"], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0
    assert json.loads(done.stdout)["degenerate_faces_dropped"] == 2
    assert done.stderr.strip().splitlines() == [f"warning: {path}: dropped 2 degenerate face(s) (repeated vertex or zero area)"]
