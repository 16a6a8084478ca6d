"""'qubo-bench solve' and load_problem: JSON output, every problem format, one-line errors."""

import json

import numpy as np
import pytest

from qubo_bench.cli import main
from qubo_bench.commands._options import parse_params
from qubo_bench.errors import InputError
from qubo_bench.problem_files import load_problem
from solvers.testing import enumerate_minimum as brute_force, random_problem
from solvers import formats


@pytest.fixture
def files(tmp_path):
    problem = random_problem(8, seed=1, kind="integer")
    paths = {"npz": tmp_path / "p.npz", "bqm": tmp_path / "p.bqm", "orlib": tmp_path / "p.txt", "mqlib": tmp_path / "p.mc"}
    formats.write_energy_npz(paths["npz"], problem)
    formats.write_bqm(paths["bqm"], problem)
    formats.write_orlib(paths["orlib"], [random_problem(4, seed=2, kind="integer"), problem])
    formats.write_mqlib(paths["mqlib"], problem)
    return problem, paths


def test_solve_json_has_the_documented_fields(files, capsys):
    problem, paths = files
    code = main(["solve", str(paths["npz"]), "--solver", "cpsat", "--seed", "3", "--time-limit", "10", "--json"])
    assert code == 0
    payload = json.loads(capsys.readouterr().out)
    for key in ("energy", "spins", "status", "proven_optimal", "lower_bound", "wall_time"):
        assert key in payload
    assert payload["energy"] == brute_force(problem)[0] and payload["proven_optimal"] is True
    assert problem.energy(np.array(payload["spins"])) == payload["energy"]
    assert payload["info"]["seed"] == 3


def test_every_format_loads_to_the_same_minimum(files):
    problem, paths = files
    optimum = brute_force(problem)[0]
    constants = {"orlib": formats.ising_to_qubo(problem)[1]}  # MQLib files keep it in a comment
    for kind, path in paths.items():
        loaded = load_problem(path, index=2 if kind == "orlib" else None)
        assert brute_force(loaded)[0] + constants.get(kind, 0.0) == optimum, kind


def test_text_output_and_params(files, capsys):
    _, paths = files
    assert main(["solve", str(paths["orlib"]), "--index", "2", "--solver", "neal",
                 "--param", "num_reads=5", "--param", "beta_range=0.1,5"]) == 0
    out = capsys.readouterr().out
    assert "neal[num_reads=5,beta_range=(0.1, 5.0)]" in out and "status      ok" in out
    assert parse_params(["a=1", "b=2.5", "c=true", "d=none", "e=x", "f=[1,2]"]) == {
        "a": 1, "b": 2.5, "c": True, "d": None, "e": "x", "f": (1, 2)}


@pytest.mark.parametrize("args,message", [
    (["--solver", "nope"], "unknown solver 'nope'"),
    (["--solver", "neal", "--param", "num_reads"], "malformed parameter"),
    (["--solver", "neal", "--param", "temperature=3"], "has no parameter 'temperature'"),
    (["--solver", "neal", "--param", "num_reads=many"], "must be an integer"),
    (["--solver", "neal", "--index", "2"], "--index applies to OR-Library files only"),
])
def test_bad_input_is_one_line(files, capsys, args, message):
    _, paths = files
    assert main(["solve", str(paths["npz"]), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("qubo-bench: error:") and message in err


def test_bad_problem_files_are_one_line(files, tmp_path, capsys):
    _, paths = files
    np.savez(tmp_path / "asym.npz", Q=np.array([[0.0, 1.0], [3.0, 0.0]]))
    np.savez(tmp_path / "nan.npz", Q=np.array([[np.nan]]))
    (tmp_path / "broken.txt").write_text("1\n3 2\n1 2 4\n")
    cases = [
        ([str(tmp_path / "asym.npz")], "not symmetric"),
        ([str(tmp_path / "nan.npz")], "NaN"),
        ([str(tmp_path / "broken.txt")], "announces 2 entries"),
        ([str(paths["orlib"]), "--index", "3"], "index 3 out of range"),
        ([str(tmp_path / "missing.npz")], "no such file"),
    ]
    for args, message in cases:
        assert main(["solve", *args, "--solver", "spectral"]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and message in err, err


def test_exhaustive_refusal_is_one_line(tmp_path, capsys):
    formats.write_energy_npz(tmp_path / "big.npz", random_problem(40, seed=3))
    assert main(["solve", str(tmp_path / "big.npz"), "--solver", "exhaustive"]) == 2
    assert "refuses n = 40 > max_n = 36" in capsys.readouterr().err


def test_time_limit_decline_is_one_line(tmp_path, capsys):
    formats.write_energy_npz(tmp_path / "p.npz", random_problem(300, seed=3))
    args = ["solve", str(tmp_path / "p.npz"), "--solver", "spectral", "--param", "eigensolver=lanczos"]
    assert main([*args, "--time-limit", "1e-6"]) == 2  # one matrix-vector pass and the reserve cannot fit
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Lanczos" in err and "time limit of 1e-06 s" in err


def test_geometry_options_only_for_geometry(files):
    _, paths = files
    with pytest.raises(InputError, match="geometry only"):
        load_problem(paths["bqm"], eps=1e-3)


def test_geometry_is_assembled_with_the_defaults(tmp_path):
    generators = pytest.importorskip("qubo_bench.generators")
    from qubo_bench.instance import save_instance

    instance = generators.generate("random2d", seed=0)
    path = tmp_path / "instance.npz"
    save_instance(instance, path)
    problem = load_problem(path)
    assert problem.n >= 1 and np.allclose(problem.Q, problem.Q.T)
    assert not problem.has_linear  # the Dirichlet energy is sᵀQs


def test_sparse_threshold_assembles_a_sparse_file_that_solve_reads(tmp_path, capsys):
    generators = pytest.importorskip("qubo_bench.generators")
    from qubo_bench.instance import save_instance

    instance = generators.generate("random2d", seed=0)
    source = tmp_path / "instance.npz"
    save_instance(instance, source)
    dense_path, sparse_path = tmp_path / "dense.npz", tmp_path / "sparse.npz"
    assert main(["assemble", str(source), "-o", str(dense_path), "--quiet"]) == 0
    dense = formats.read_energy_npz(dense_path)
    threshold = float(np.median(np.abs(dense.Q)))
    assert main(["assemble", str(source), "-o", str(sparse_path), "--sparse-threshold", repr(threshold)]) == 0
    assert "entries kept" in capsys.readouterr().out
    sparse = formats.read_energy_npz(sparse_path)
    assert sparse.is_sparse and sparse.dropped_mass > 0 and sparse.nnz < dense.n**2
    spins = np.where(np.random.default_rng(0).random((50, dense.n)) < 0.5, -1, 1)
    assert np.abs(sparse.energies(spins) - dense.energies(spins)).max() <= sparse.dropped_mass
    assert main(["solve", str(sparse_path), "--solver", "neal", "--seed", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "ok"
    assert main(["solve", str(sparse_path), "--solver", "cpsat"]) == 2
    assert "needs a dense Q" in capsys.readouterr().err
    assert main(["assemble", str(source), "-o", str(tmp_path / "x.txt"), "--format", "orlib",
                 "--sparse-threshold", "0.1"]) == 2
    assert "--sparse-threshold needs --format npz or bqm" in capsys.readouterr().err


def test_huge_integer_parameter_is_named(files, capsys):
    _, paths = files
    assert main(["solve", str(paths["npz"]), "--solver", "neal", "--param", "num_sweeps=99999999999999999999"]) == 2
    err = capsys.readouterr().err
    assert "num_sweeps" in err and "2147483647" in err and err.count("\n") == 1
