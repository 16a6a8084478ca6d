"""Problem files: round trips, exact QUBO <-> Ising conversion, and one clear error per bad file."""

import itertools

import dimod
import numpy as np
import pytest
import scipy.sparse

from solvers.testing import random_problem
from solvers import formats
from solvers.formats import energy_npz
from solvers.memory import InsufficientMemory
from solvers.problem import IsingProblem, sparsify

ALL_X = np.array(list(itertools.product((0, 1), repeat=5)), dtype=float)  # (32, 5)


def _energies(problem):
    return problem.energies(2 * ALL_X[:, : problem.n] - 1)


def _integer_problem(seed, n=5):
    return random_problem(n, seed=seed, kind="integer", offset=1.5)


def test_qubo_conversion_matches_the_maximisation_objective():
    rng = np.random.default_rng(0)
    A = rng.integers(-9, 10, size=(5, 5)).astype(float)
    W = np.triu(A) + np.triu(A, 1).T
    problem = formats.qubo_to_ising(W)
    f = np.einsum("ij,jk,ik->i", ALL_X, W, ALL_X)  # xᵀWx
    assert np.array_equal(_energies(problem), -f)
    back, constant = formats.ising_to_qubo(problem)
    assert np.array_equal(back, W) and constant == 0.0


def test_orlib_round_trip_with_several_instances(tmp_path):
    problems = [_integer_problem(1), _integer_problem(2), random_problem(5, seed=3)]
    path = tmp_path / "bqp.txt"
    constants = formats.write_orlib(path, problems)
    assert [p.n for p in formats.read_orlib_all(path)] == [5, 5, 5]
    for index, (original, constant) in enumerate(zip(problems, constants), start=1):
        read = formats.read_orlib(path, index=index)
        assert read.name == f"bqp.{index}" and read.meta["index"] == index
        np.testing.assert_allclose(_energies(read) + constant, _energies(original), rtol=0, atol=1e-12)
    exact = formats.read_orlib(path, index=1)
    assert np.array_equal(_energies(exact) + constants[0], _energies(problems[0]))  # integers: exact


def test_orlib_index_rules(tmp_path):
    path = tmp_path / "bqp.txt"
    formats.write_orlib(path, [_integer_problem(1), _integer_problem(2)])
    with pytest.raises(ValueError, match=r"index 3 out of range.*1\.\.2"):
        formats.read_orlib(path, index=3)
    with pytest.raises(ValueError, match="holds 2 problems; choose one"):
        formats.read_orlib(path)
    with pytest.raises(ValueError, match="index 0 out of range"):
        formats.read_orlib(path, index=0)
    single = tmp_path / "one.txt"
    formats.write_orlib(single, _integer_problem(4))
    assert formats.read_orlib(single).n == 5


def test_mqlib_qubo_and_maxcut(tmp_path):
    problem = _integer_problem(5)
    path = tmp_path / "q.mc"
    constant = formats.write_mqlib(path, problem, comment="generated\nby a test")
    read = formats.read_mqlib(path)
    assert constant != 0.0 and np.array_equal(_energies(read), _energies(problem))  # c read back from its comment
    stripped = tmp_path / "plain.mc"  # without the comment (another program's file): E(s) = −xᵀWx
    stripped.write_text("".join(line for line in path.read_text().splitlines(True) if not line.startswith("#")))
    assert np.array_equal(_energies(formats.read_mqlib(stripped)) + constant, _energies(problem))
    graph = tmp_path / "g.txt"
    graph.write_text("# triangle plus a pendant edge\n4 4\n1 2 1\n2 3 1\n1 3 1\n3 4 2.5\n")
    cut = formats.read_mqlib(graph, kind="maxcut")
    s = 2 * np.array(list(itertools.product((0, 1), repeat=4))) - 1
    edges = [(0, 1, 1.0), (1, 2, 1.0), (0, 2, 1.0), (2, 3, 2.5)]
    cut_weight = sum(w * (1 - s[:, i] * s[:, j]) / 2 for i, j, w in edges)
    assert np.array_equal(cut.energies(s), -cut_weight)
    assert -cut.energies(s).min() == 4.5


def test_bqm_round_trip_and_binary_models(tmp_path):
    problem = random_problem(5, seed=6, offset=-0.25)
    path = tmp_path / "p.bqm"
    formats.write_bqm(path, problem)
    read = formats.read_bqm(path)
    np.testing.assert_allclose(_energies(read), _energies(problem), rtol=0, atol=1e-12)
    binary = dimod.BQM({"x": 1.0, "y": -2.0}, {("x", "y"): 3.0}, 0.5, dimod.BINARY)
    with open(tmp_path / "b.bqm", "wb") as out, binary.to_file() as source:
        out.write(source.read())
    converted = formats.read_bqm(tmp_path / "b.bqm")
    assert converted.meta["variables"] == ["x", "y"]
    for x in itertools.product((0, 1), repeat=2):
        assert converted.energy(2 * np.array(x) - 1) == binary.energy(dict(zip("xy", x)))


def test_energy_npz_round_trip_with_extras(tmp_path):
    problem = random_problem(5, seed=7, offset=3.0)
    path = tmp_path / "e.npz"
    formats.write_energy_npz(path, problem, Lambda=np.eye(5), face_patch=np.arange(8) % 5,
                             patch_flip=np.zeros(8, bool), eps_abs=np.float64(1e-3), eps_rel=1e-4,
                             method="boundary", meta={"family": "gaps3d", "seed": 1})
    read = formats.read_energy_npz(path)
    assert np.array_equal(read.Q, problem.Q) and np.array_equal(read.h, problem.h) and read.offset == 3.0
    assert read.meta["family"] == "gaps3d" and read.meta["method"] == "boundary" and read.meta["eps_abs"] == 1e-3
    with np.load(path) as archive:
        assert np.array_equal(archive["Lambda"], np.eye(5)) and archive["face_patch"].shape == (8,)
    with pytest.raises(ValueError, match="may not be named"):
        formats.write_energy_npz(path, problem, Q=np.eye(5))


def test_an_older_energy_file_reads_its_absolute_eps_as_eps_abs(tmp_path):
    problem = random_problem(3, seed=1)
    path = tmp_path / "old.npz"
    formats.write_energy_npz(path, problem, eps=np.float64(2e-3), eps_rel=1e-3)  # the key before 0.2
    meta = formats.read_energy_npz(path).meta
    assert meta["eps_abs"] == 2e-3 and meta["eps_rel"] == 1e-3 and "eps" not in meta


@pytest.mark.parametrize("text,message", [
    ("1\n2 1\n1 2 x\n", "expected 'i j value'"),
    ("1\n2 2\n1 2 3\n", "announces 2 entries"),
    ("2\n2 1\n1 2 3\n", "announces 2 problems"),
    ("1\n2 1\n1 3 3\n", r"outside 1\.\.2"),
    ("1\n2 2\n1 2 3\n2 1 4\n", "must be symmetric"),
    ("1\n2 1\n1 2 nan\n", "not finite"),
    ("1\n2 1\n1 2 3\n9 9\n", "unexpected data"),
])
def test_malformed_orlib_files(tmp_path, text, message):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(formats.ProblemFileError, match=message):
        formats.read_orlib(path, index=1)


def test_symmetric_full_listing_is_accepted(tmp_path):
    path = tmp_path / "full.txt"
    path.write_text("1\n2 4\n1 1 2\n1 2 -3\n2 1 -3\n2 2 1\n")
    W = np.array([[2.0, -3.0], [-3.0, 1.0]])
    assert np.array_equal(formats.read_orlib(path).Q, formats.qubo_to_ising(W).Q)


def test_malformed_npz_and_bqm(tmp_path):
    np.savez(tmp_path / "asym.npz", Q=np.array([[0.0, 1.0], [2.0, 0.0]]))
    with pytest.raises(ValueError, match="not symmetric"):
        formats.read_energy_npz(tmp_path / "asym.npz")
    np.savez(tmp_path / "nan.npz", Q=np.zeros((2, 2)), h=np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="NaN"):
        formats.read_energy_npz(tmp_path / "nan.npz")
    np.savez(tmp_path / "noq.npz", vertices=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="no 'Q' array"):
        formats.read_energy_npz(tmp_path / "noq.npz")
    (tmp_path / "x.bqm").write_bytes(b"DIMODBQM garbage")
    with pytest.raises(ValueError, match="corrupt dimod BQM"):
        formats.read_bqm(tmp_path / "x.bqm")


def test_detect_format(tmp_path):
    problem = _integer_problem(8)
    formats.write_orlib(tmp_path / "a", problem)
    formats.write_mqlib(tmp_path / "b", problem)
    formats.write_bqm(tmp_path / "c", problem)
    formats.write_energy_npz(tmp_path / "d", problem)
    np.savez(tmp_path / "geometry.npz", vertices=np.zeros((3, 3)))
    (tmp_path / "mesh.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    found = {name: formats.detect_format(tmp_path / name) for name in ("a", "b", "c", "d", "geometry.npz", "mesh.obj")}
    assert found == {"a": "orlib", "b": "mqlib", "c": "bqm", "d": "energy-npz", "geometry.npz": None, "mesh.obj": None}


def test_empty_problem_round_trips(tmp_path):
    empty = IsingProblem(np.zeros((0, 0)), None, 2.0)
    formats.write_energy_npz(tmp_path / "e.npz", empty)
    assert formats.read_energy_npz(tmp_path / "e.npz").n == 0
    formats.write_bqm(tmp_path / "e.bqm", empty)
    assert formats.read_bqm(tmp_path / "e.bqm").offset == 2.0


# --------------------------------------------------------------------------- sizes, sparse files, real input


def test_huge_qubo_header_is_refused_before_allocating(tmp_path):
    path = tmp_path / "huge.mqlib"
    path.write_text("10000000 1\n1 2 3\n")
    with pytest.raises(InsufficientMemory, match=r"n = 10000000 variables \(dense float64\) needs 2\.4e03 TB; .* available"):
        formats.read_mqlib(path)
    (tmp_path / "huge.bqp").write_text("1\n10000000 1\n1 2 3\n")
    with pytest.raises(InsufficientMemory, match="needs"):
        formats.read_orlib(tmp_path / "huge.bqp")


def test_complex_and_string_energy_files_are_refused(tmp_path):
    np.savez(tmp_path / "c.npz", Q=np.eye(2) * (1 + 1j))
    with pytest.raises(formats.ProblemFileError, match="complex"):
        formats.read_energy_npz(tmp_path / "c.npz")
    np.savez(tmp_path / "s.npz", Q=np.array([["1", "0"], ["0", "1"]]))
    with pytest.raises(formats.ProblemFileError, match="real numbers"):
        formats.read_energy_npz(tmp_path / "s.npz")
    np.savez(tmp_path / "h.npz", Q=np.eye(2), h=np.array([1j, 0]))
    with pytest.raises(formats.ProblemFileError, match="h is complex"):
        formats.read_energy_npz(tmp_path / "h.npz")


def test_sparse_energy_file_round_trip_keeps_the_bound(tmp_path):
    dense = random_problem(8, seed=9, offset=1.0)
    sparse = sparsify(dense, 0.7)
    path = tmp_path / "sparse.npz"
    Lambda = scipy.sparse.csr_matrix(np.diag(np.arange(8.0)))
    formats.write_energy_npz(path, sparse, Lambda=Lambda, method="boundary")
    assert formats.detect_format(path) == "energy-npz"
    read = formats.read_energy_npz(path)
    assert read.is_sparse and read.dropped_mass == sparse.dropped_mass > 0
    assert read.content_hash() == sparse.content_hash()
    assert (read.Q != sparse.Q).nnz == 0 and read.meta["method"] == "boundary"
    with np.load(path) as archive:
        assert "Q" not in archive.files and archive["Lambda_data"].shape == (7,)
    with np.load(path) as archive:
        arrays = dict(archive)
    arrays["Q_indptr"] = arrays["Q_indptr"][:-1]
    np.savez(tmp_path / "broken.npz", **arrays)
    with pytest.raises(formats.ProblemFileError, match="inconsistent sparse Q"):
        formats.read_energy_npz(tmp_path / "broken.npz")


def test_large_energy_files_are_stored_uncompressed_and_read_exactly(tmp_path, monkeypatch):
    problem = random_problem(40, seed=2)
    monkeypatch.setattr(energy_npz, "COMPRESS_BELOW_BYTES", 1000)
    path = tmp_path / "big.npz"
    formats.write_energy_npz(path, problem)
    import zipfile

    with zipfile.ZipFile(path) as archive:
        assert {info.compress_type for info in archive.infolist()} == {zipfile.ZIP_STORED}
    read = formats.read_energy_npz(path)
    assert np.array_equal(read.Q, problem.Q) and read.content_hash() == problem.content_hash()
    np.savez_compressed(tmp_path / "old.npz", Q=problem.Q, h=problem.h, offset=problem.offset)  # older writers
    assert formats.read_energy_npz(tmp_path / "old.npz").content_hash() == problem.content_hash()


def test_dense_energy_file_memory_is_checked_before_loading(tmp_path, monkeypatch):
    problem = random_problem(20, seed=2)
    path = tmp_path / "e.npz"
    formats.write_energy_npz(path, problem)
    import solvers.memory

    monkeypatch.setattr(solvers.memory, "available_bytes", lambda: 1000)
    with pytest.raises(InsufficientMemory, match="Q of 20 spins .* needs 6.4 kB"):
        formats.read_energy_npz(path)


def test_bqm_from_dense_and_sparse_problems_has_the_same_energies():
    dense = random_problem(9, seed=3, offset=0.25)
    S = np.where(np.random.default_rng(0).random((30, 9)) < 0.5, -1, 1)
    for problem in (dense, sparsify(dense, 0.5), sparsify(dense, 0.0)):
        bqm = formats.problem_to_bqm(problem)
        assert np.allclose(bqm.energies((S, range(9))), problem.energies(S), atol=1e-12)
