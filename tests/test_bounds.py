"""The certified SDP lower bound (solvers.bounds) and its mixing-method kernel."""

import math

import numpy as np
import pytest

from qubo_bench.energy_model import assemble_instance
from qubo_bench.generators import generate
from solvers.testing import enumerate_minimum as brute_force, random_problem
from solvers._bounds_kernel import mixing_sweeps
from solvers.bounds import certified_min_eigenvalue, homogenized_matrix, lower_bound
from solvers.exhaustive import ExhaustiveSolver
from solvers.problem import IsingProblem


def _naive_sweep(M, V):
    """One mixing-method sweep written plainly: v_i = −normalise(Σ_{j≠i} M_ij v_j)."""
    V = V.copy()
    for i in range(M.shape[0]):
        g = sum(M[i, j] * V[j] for j in range(M.shape[0]) if j != i)
        norm = np.linalg.norm(g)
        if norm > 0:
            V[i] = -g / norm
    return V


@pytest.mark.parametrize("m,r", [(1, 1), (3, 2), (9, 4), (25, 7)])
def test_mixing_kernel_matches_naive_sweep(m, r):
    rng = np.random.default_rng(m)
    A = rng.standard_normal((m, m))
    M = A + A.T
    np.fill_diagonal(M, 0.0)
    V = rng.standard_normal((m, r))
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    expected = _naive_sweep(M, V)
    sweeps, _ = mixing_sweeps(M, V, 1, 0.0)
    assert sweeps == 1
    np.testing.assert_allclose(V, expected, rtol=1e-12, atol=1e-12)


def test_homogenized_matrix_reproduces_the_energy():
    problem = random_problem(7, seed=3, offset=1.5)
    M = homogenized_matrix(problem)
    rng = np.random.default_rng(0)
    for _ in range(5):
        s = rng.choice([-1.0, 1.0], problem.n)
        t = np.concatenate(([1.0], s))
        assert math.isclose(np.trace(problem.Q) + problem.offset + t @ M @ t, problem.energy(s), rel_tol=1e-12)


def _optimum(problem):
    if problem.n <= 16:
        return brute_force(problem)[0]
    result = ExhaustiveSolver().solve(problem, seed=0)
    assert result.proven_optimal
    return result.energy


@pytest.mark.parametrize("n,kind,linear,seed", [(1, "gaussian", True, 0), (2, "gaussian", False, 1),
                                                (8, "integer", True, 2), (12, "sparse", False, 3),
                                                (16, "gaussian", True, 4), (20, "gaussian", False, 5),
                                                (20, "integer", True, 6)])
def test_bound_never_exceeds_the_optimum_random(n, kind, linear, seed):
    problem = random_problem(n, seed=seed, kind=kind, linear=linear, offset=0.75)
    optimum = _optimum(problem)
    result = lower_bound(problem, seed=seed)
    assert result.rigorous and result.certificate == "cholesky"
    assert result.lower_bound <= optimum
    # and it is a real bound, not −∞: within the usual SDP gap
    assert result.lower_bound >= optimum - 0.5 * problem.energy_scale


GEOMETRIC = [("gaps2d", dict(segments=48, pieces=10)), ("torso2d", dict(pieces=3)),
             ("gaps3d", dict(faces=320, patches=12)), ("cracks3d", dict(faces=320, patches=10)),
             ("attachments3d", dict(faces=400, patches=5))]


@pytest.mark.parametrize("family,params", GEOMETRIC, ids=[f for f, _ in GEOMETRIC])
def test_bound_never_exceeds_the_optimum_geometric(family, params):
    problem = assemble_instance(generate(family, seed=1, **params)).problem
    assert 1 <= problem.n <= 20
    optimum = _optimum(problem)
    result = lower_bound(problem)
    assert result.lower_bound <= optimum
    exhaustive = ExhaustiveSolver().solve(problem, seed=0)
    with_spins = lower_bound(problem, spins=exhaustive.spins)
    assert with_spins.lower_bound <= optimum


@pytest.mark.parametrize("n,linear", [(6, False), (40, True), (200, False)])
def test_bound_equals_the_optimum_of_a_gauge_ferromagnet(n, linear):
    rng = np.random.default_rng(n)
    J = np.triu(rng.random((n, n)) * (rng.random((n, n)) < 0.5), 1)
    J = J + J.T
    gauge = rng.choice([-1.0, 1.0], n)
    Q = -(gauge[:, None] * J * gauge[None, :]) + np.diag(rng.random(n))
    h = -0.3 * gauge * rng.random(n) if linear else None  # fields favouring the gauge keep it tight
    problem = IsingProblem(Q, h, offset=2.0)
    optimum = problem.energy(gauge)
    if n <= 16:
        assert math.isclose(brute_force(problem)[0], optimum, rel_tol=1e-12)
    result = lower_bound(problem, seed=1)
    assert result.lower_bound <= optimum
    assert optimum - result.lower_bound <= 1e-9 * abs(optimum)
    proof = lower_bound(problem, spins=gauge, max_sweeps=0)
    assert proof.source == "spins"
    assert 0.0 <= optimum - proof.lower_bound <= 1e-9 * abs(optimum)


def test_spins_that_are_not_optimal_do_not_give_a_false_proof():
    problem = random_problem(12, seed=9)
    optimum = brute_force(problem)[0]
    bad = -np.ones(problem.n, dtype=np.int8)
    assert lower_bound(problem, spins=bad, max_sweeps=0).lower_bound <= optimum


def _symmetric_with_multipliers(m, seed):
    """A random symmetric (m, m) M with zero diagonal, multipliers y (m,), and λ_min(M − Diag y)."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((m, m))
    M = A + A.T
    np.fill_diagonal(M, 0.0)
    y = rng.standard_normal(m)
    return M, y, np.linalg.eigvalsh(M - np.diag(y))[0]


def test_certificate_is_below_the_true_eigenvalue_and_close_to_it():
    M, y, exact = _symmetric_with_multipliers(60, seed=4)
    lam, info = certified_min_eigenvalue(M, y)
    assert lam <= exact
    assert exact - lam <= 1e-9 * np.abs(M).sum(axis=1).max()
    assert info["rigorous"]


def test_lanczos_certificate_is_marked_not_rigorous():
    problem = random_problem(30, seed=2, linear=False)
    result = lower_bound(problem, dense_limit=10)
    assert result.certificate == "lanczos" and not result.rigorous
    assert result.lower_bound <= lower_bound(problem).lower_bound + 1e-6 * problem.energy_scale


def test_same_seed_same_bound_and_empty_problem():
    problem = random_problem(15, seed=5)
    assert lower_bound(problem, seed=3).lower_bound == lower_bound(problem, seed=3).lower_bound
    empty = lower_bound(IsingProblem(np.zeros((0, 0)), None, 1.25))
    assert empty.lower_bound == 1.25 and empty.n == 0


def test_bad_arguments_are_refused():
    problem = random_problem(4, seed=0)
    with pytest.raises(ValueError, match="spins"):
        lower_bound(problem, spins=[1, 1])
    with pytest.raises(ValueError, match="max_sweeps"):
        lower_bound(problem, max_sweeps=0)
    with pytest.raises(ValueError, match="rank"):
        lower_bound(problem, rank=0)


def test_sparse_problem_gets_the_same_bound_as_its_dense_copy():
    import scipy.sparse

    dense = random_problem(12, seed=8, kind="sparse")
    sparse = IsingProblem(scipy.sparse.csr_matrix(dense.Q), dense.h, dense.offset)
    assert sparse.is_sparse
    a, b = lower_bound(dense, seed=2), lower_bound(sparse, seed=2)
    assert a.lower_bound == pytest.approx(b.lower_bound, rel=1e-12) and b.lower_bound <= brute_force(dense)[0]


def test_lanczos_that_does_not_converge_falls_back_to_the_dense_eigensolver(monkeypatch):
    """ARPACK's failure (seen on a 3 000-spin instance of the scale campaign) is not the end of the
    bound: up to the dense limit the dense eigensolver gives the estimate, which the Cholesky
    certificate then checks; above it the bound fails with BoundFailed, never an internal error."""
    import scipy.sparse.linalg

    from solvers.bounds import BoundFailed

    M, y, exact = _symmetric_with_multipliers(450, seed=5)

    def no_convergence(*args, **kwargs):
        raise scipy.sparse.linalg.ArpackNoConvergence("no convergence", np.zeros(0), np.zeros((450, 0)))

    import solvers.bounds

    monkeypatch.setattr(solvers.bounds, "DENSE_EIGEN_ROWS", 400)  # 450 rows: Lanczos first
    monkeypatch.setattr(scipy.sparse.linalg, "eigsh", no_convergence)
    lam, info = certified_min_eigenvalue(M, y)
    assert info["rigorous"] and lam <= exact and exact - lam <= 1e-9 * np.abs(M).sum(axis=1).max()
    with pytest.raises(BoundFailed, match="Lanczos did not converge"):
        certified_min_eigenvalue(M, y, dense_limit=400)


def test_a_failed_bound_leaves_the_other_instances_theirs(tmp_path, monkeypatch):
    import solvers.bounds
    from qubo_bench.campaign.certify import compute_bounds
    from qubo_bench.results.store import ResultStore

    class Prepared:
        def __init__(self, key, problem):
            self.key, self.problem, self.n = key, problem, problem.n

    store = ResultStore(str(tmp_path / "r.sqlite"))
    good, bad = random_problem(8, seed=1), random_problem(9, seed=2)
    real = solvers.bounds.lower_bound

    def failing_for_bad(problem, **kwargs):
        if problem.n == 9:
            raise solvers.bounds.BoundFailed("bound: test failure")
        return real(problem, **kwargs)

    monkeypatch.setattr(solvers.bounds, "lower_bound", failing_for_bad)
    with pytest.warns(UserWarning) as caught:  # the CLI prints it as one 'qubo-bench: warning:' line
        computed = compute_bounds(store.path, [Prepared("a" * 64, good), Prepared("b" * 64, bad)], [])
    assert set(computed) == {"a" * 64}
    assert "test failure" in " ".join(str(w.message) for w in caught)


def test_sweeps_in_chunks_give_the_bound_of_one_kernel_call(monkeypatch):
    """The sweeps run in chunks (for the time limit and progress): the result does not depend on them."""
    import solvers.bounds as bounds

    problem = random_problem(40, seed=3)
    whole = lower_bound(problem, seed=1, max_sweeps=60)
    monkeypatch.setattr(bounds, "_SWEEP_CHUNK_SECONDS", 0.0)  # one sweep per kernel call
    told = []
    chunked = lower_bound(problem, seed=1, max_sweeps=60, progress=told.append)
    assert chunked.lower_bound == whole.lower_bound and chunked.info["sweeps"] == whole.info["sweeps"]
    assert any("SDP sweep" in text for text in told) and "stopped_by" not in chunked.info


def test_a_time_limit_stops_the_sweeps_and_still_certifies(monkeypatch):
    import solvers.bounds as bounds

    problem = random_problem(14, seed=4)
    monkeypatch.setattr(bounds, "_SWEEP_CHUNK_SECONDS", 0.0)
    clock = iter(range(0, 10**6, 10))  # every reading 10 s later: the deadline passes after one chunk
    monkeypatch.setattr(bounds.time, "perf_counter", lambda: float(next(clock)))
    stopped = lower_bound(problem, seed=1, max_sweeps=500, tol=0.0, time_limit=5.0)
    assert stopped.info["stopped_by"] == "time_limit" and stopped.info["sweeps"] < 500
    assert stopped.lower_bound <= brute_force(problem)[0] + 1e-9
    with pytest.raises(ValueError, match="time_limit"):
        lower_bound(problem, time_limit=float("inf"))
