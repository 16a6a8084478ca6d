"""The instance library: spec parsing, byte-identical builds, hash verification and best-known updates.

Every library here is a tiny spec written by the test (2D families, n ≈ 10), so the suite stays fast;
the shipped qb-lib-1 is only parsed, never built.
"""

from __future__ import annotations

import itertools
import json
import os

import numpy as np
import pytest

from qubo_bench.cli import main
from qubo_bench.errors import InputError
from qubo_bench.library.spec import load_library_spec, parse_library_spec

TINY = """
[library]
name = "tiny"
version = 1
[assembly]
method = "boundary"
eps = 1e-3
[[instances]]
family = "torso2d"
tier = 10
params = { segments = 60, pieces = 8 }
seeds = [0, 1]
[[instances]]
family = "gaps2d"
tier = 10
params = { segments = 60, pieces = 10 }
seeds = [0]
[[instances]]
family = "random2d"
tier = 10000
params = { shapes = 1000 }
seeds = [0]
"""


@pytest.fixture(scope="module")
def tiny_spec(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "tiny.toml"
    path.write_text(TINY)
    return str(path)


@pytest.fixture(scope="module")
def built(tmp_path_factory, tiny_spec):
    out = tmp_path_factory.mktemp("lib") / "tiny"
    assert main(["library", "build", tiny_spec, "-o", str(out), "--max-n", "100", "--formats", "orlib,bqm,qubo",
                 "--quiet"]) == 0
    return str(out)


def _manifest(directory):
    with open(os.path.join(directory, "manifest.json"), encoding="utf-8") as handle:
        return json.load(handle)


def _brute_force_minimum(problem):
    best = (np.inf, None)
    for bits in itertools.product((-1, 1), repeat=problem.n - 1):
        spins = np.array((1, *bits), dtype=np.int8)  # E(s) = E(-s): fix the first spin
        energy = problem.energy(spins)
        if energy < best[0]:
            best = (energy, spins)
    return best


def test_the_shipped_library_spec_parses_with_the_hard_families_well_represented():
    spec = load_library_spec("qb-lib-1")
    families = {inst.family for inst in spec.instances}
    assert {"nonmanifold3d", "attachments3d", "random2d", "torso2d", "soup3d", "gaps3d", "cracks3d",
            "open3d", "gaps2d"} <= families
    assert 100 <= len(spec.instances) <= 200
    assert len({inst.name for inst in spec.instances}) == len(spec.instances)
    hard = sum(inst.family in ("nonmanifold3d", "attachments3d", "random2d", "torso2d") for inst in spec.instances)
    assert hard > len(spec.instances) / 2
    assert {inst.tier for inst in spec.instances} == {100, 1000, 3000, 10000}
    assert len(spec.selected(10000)) - len(spec.selected(3000)) <= 6  # the 10^4 tier stays small


@pytest.mark.parametrize("text, message", [
    ("[library]\nname='x'\nversion=1\n[[instances]]\nfamily='nope'\ntier=10\nseeds=[0]\n", "unknown family"),
    ("[library]\nname='x'\nversion=1\n[[instances]]\nfamily='gaps2d'\ntier=10\nseeds=[0, 0]\n", "repeated"),
    ("[library]\nname='x'\n[[instances]]\nfamily='gaps2d'\ntier=10\nseeds=[0]\n", "version"),
    ("[library]\nname='x'\nversion=1\n[[instances]]\nfamily='gaps2d'\ntier=10\nseeds=[0]\ncolour=1\n", "unknown key"),
])
def test_a_bad_spec_is_one_clear_error(text, message):
    with pytest.raises(InputError, match=message):
        parse_library_spec(text)


def test_building_twice_gives_byte_identical_files(tmp_path, tiny_spec, built):
    again = tmp_path / "again"
    assert main(["library", "build", tiny_spec, "-o", str(again), "--max-n", "100", "--formats", "orlib,bqm,qubo",
                 "--quiet"]) == 0
    names = sorted(os.listdir(built))
    assert names == sorted(os.listdir(again))
    # three instances (the 10^4 tier is left out by --max-n), four formats each, two manifests
    assert len(names) == 3 * 5 + 2
    for name in names:
        with open(os.path.join(built, name), "rb") as a, open(again / name, "rb") as b:
            assert a.read() == b.read(), name


def test_an_interrupted_build_resumes_from_the_files_it_wrote(tmp_path, tiny_spec, built, capsys):
    import shutil

    again = tmp_path / "again"
    shutil.copytree(built, again)
    os.remove(again / "manifest.json")  # as if the build had stopped before its manifest
    os.remove(again / "gaps2d-n10-s0.mqlib")  # and before this instance's last file
    assert main(["library", "build", tiny_spec, "-o", str(again), "--max-n", "100", "--formats", "orlib,bqm,qubo"]) == 0
    err = capsys.readouterr().err
    assert err.count("files kept from an earlier build") == 2  # gaps2d-n10-s0 is built again
    for name in os.listdir(built):
        assert (again / name).read_bytes() == open(os.path.join(built, name), "rb").read(), name


def test_the_files_hold_one_problem_and_its_truth(built):
    from solvers.formats import read_bqm, read_energy_npz, read_mqlib, read_orlib, read_qubo

    manifest = _manifest(built)
    record = manifest["instances"][0]
    assert record["name"] == "torso2d-n10-s0" and record["family"] == "torso2d" and record["seed"] == 0
    files = {fmt: os.path.join(built, entry["file"]) for fmt, entry in record["files"].items()}
    problem = read_energy_npz(files["npz"])
    assert problem.n == record["n"]
    assert record["nonzero_couplings"] == np.count_nonzero(np.triu(problem.Q, 1))
    with np.load(files["npz"]) as archive:
        truth_spins = archive["truth_spins"]
        assert archive["truth_flipped"].shape == archive["face_measure"].shape == archive["face_patch"].shape
    assert problem.energy(truth_spins) == pytest.approx(record["truth_energy"], rel=1e-12)
    assert record["best_solver"] == "truth" and record["best_energy"] == record["truth_energy"]
    assert record["best_accuracy"] == pytest.approx(1.0)
    rng = np.random.default_rng(0)
    spins = rng.choice(np.array([-1, 1], dtype=np.int8), size=(5, problem.n))
    reference = np.array([problem.energy(s) for s in spins])
    for other in (read_mqlib(files["mqlib"]), read_orlib(files["orlib"]), read_bqm(files["bqm"]), read_qubo(files["qubo"])):
        energies = np.array([other.energy(s) for s in spins])
        # the QUBO text formats drop the constant: equal up to one offset for every assignment
        assert np.allclose(energies - reference, (energies - reference)[0], rtol=0, atol=1e-9 * np.abs(reference).max())


def test_verify_passes_on_the_built_library_and_reports_each_changed_file(tmp_path, built, capsys):
    import shutil

    assert main(["library", "verify", built]) == 0
    copy = tmp_path / "copy"
    shutil.copytree(built, copy)
    record = _manifest(copy)["instances"][1]
    target = copy / record["files"]["mqlib"]["file"]
    data = bytearray(target.read_bytes())
    data[-2] = ord("7") if data[-2] != ord("7") else ord("3")  # one digit of the last coefficient
    target.write_bytes(bytes(data))
    os.remove(copy / record["files"]["bqm"]["file"])
    capsys.readouterr()
    assert main(["library", "verify", str(copy)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2
    assert any(record["files"]["mqlib"]["file"] in line and "sha256" in line for line in lines)
    assert any(record["files"]["bqm"]["file"] in line and "missing" in line for line in lines)


def _store_with_runs(path, rows):
    from qubo_bench.results.store import ResultStore

    with ResultStore(path) as store:
        for row in rows:
            store.record_run({"campaign": "test", "kind": "solver", "status": "ok", "seed": 0, **row})
    return path


def test_update_takes_better_solutions_with_provenance_and_recomputes_energies(tmp_path, built):
    import shutil

    from qubo_bench.library.best_known import load_instance_truth

    library = tmp_path / "lib"
    shutil.copytree(built, library)
    record = _manifest(library)["instances"][0]
    truth = load_instance_truth(library / record["files"]["npz"]["file"])
    optimum, spins = _brute_force_minimum(truth.problem)
    assert optimum < record["truth_energy"]  # torso2d: the truth is not the minimizer
    worse = spins.copy()
    worse[-1] *= -1
    assert truth.problem.energy(worse) > optimum + 1e-9
    db = _store_with_runs(str(tmp_path / "a.sqlite"), [
        # a claimed energy that is a lie: the update must use the recomputed one
        {"run_key": "r-lie", "instance_key": record["problem_key"], "solver": "liar", "energy": -1e9,
         "spins": worse, "wall_time": 0.5},
        {"run_key": "r-best", "instance_key": record["instance_key"], "solver": "good", "energy": 0.0,
         "spins": spins, "wall_time": 2.0, "trace": [[0.1, 1e9], [1.5, float(optimum)]]},
    ])
    assert main(["library", "update", str(library), "--db", db, "--quiet"]) == 0
    updated = _manifest(library)["instances"][0]
    assert updated["best_energy"] == pytest.approx(optimum, rel=1e-12)
    assert (updated["best_solver"], updated["best_run"], updated["best_campaign"]) == ("good", "r-best", "test")
    assert updated["best_source"] == "store a.sqlite"
    assert updated["best_wall_time"] == 2.0 and updated["best_time_to_target"] == 1.5
    assert updated["optimality"] == "neither"  # no proof and no bound yet
    assert updated["argmin_differs_from_truth"] is True  # a solution beats the truth
    assert 0.0 < updated["best_accuracy"] < 1.0
    with open(library / "manifest.csv", encoding="utf-8") as handle:
        assert "r-best" in handle.read()
    assert main(["library", "verify", str(library)]) == 0  # the instance files are untouched


def test_update_never_lowers_a_proven_value(tmp_path, built, capsys):
    import shutil

    from qubo_bench.library.best_known import load_instance_truth
    from qubo_bench.library.manifest import write_manifest

    library = tmp_path / "lib"
    shutil.copytree(built, library)
    record = _manifest(library)["instances"][1]
    truth = load_instance_truth(library / record["files"]["npz"]["file"])
    optimum, spins = _brute_force_minimum(truth.problem)
    proof = _store_with_runs(str(tmp_path / "proof.sqlite"), [
        {"run_key": "r-proof", "instance_key": record["problem_key"], "solver": "exhaustive", "energy": optimum,
         "spins": spins, "wall_time": 1.0, "proven_optimal": True}])
    assert main(["library", "update", str(library), "--db", proof, "--quiet"]) == 0
    manifest = _manifest(library)
    proven = manifest["instances"][1]
    assert proven["optimality"] == "proven optimal" and proven["best_run"] == "r-proof"
    # A proven value that a later store contradicts (here: the proof made wrong by hand) is kept.
    proven["best_energy"] = optimum + 1.0
    write_manifest(library, manifest)
    other = _store_with_runs(str(tmp_path / "other.sqlite"), [
        {"run_key": "r-other", "instance_key": record["problem_key"], "solver": "neal", "energy": optimum,
         "spins": spins, "wall_time": 0.1}])
    assert main(["library", "update", str(library), "--db", other, "--quiet"]) == 0
    kept = _manifest(library)["instances"][1]
    assert kept["best_energy"] == optimum + 1.0 and kept["best_run"] == "r-proof"
    assert "proven value is kept" in capsys.readouterr().err


def test_update_refuses_a_library_whose_energy_file_changed(tmp_path, built, capsys):
    import shutil

    library = tmp_path / "lib"
    shutil.copytree(built, library)
    record = _manifest(library)["instances"][0]
    db = _store_with_runs(str(tmp_path / "a.sqlite"), [
        {"run_key": "r", "instance_key": record["problem_key"], "solver": "s", "energy": 0.0,
         "spins": np.ones(record["n"], dtype=np.int8), "wall_time": 0.1}])
    npz = library / record["files"]["npz"]["file"]
    data = bytearray(npz.read_bytes())
    data[len(data) // 2] ^= 0xFF
    npz.write_bytes(bytes(data))
    assert main(["library", "update", str(library), "--db", db]) == 2
    assert "library verify" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["library"], "needs an action"),
    (["library", "verify", "/nonexistent/dir"], "no such library directory"),
    (["library", "build", "/nonexistent/spec.toml", "-o", "/tmp/x"], "no such library spec"),
])
def test_library_command_errors_are_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
