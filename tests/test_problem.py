import numpy as np
import pytest
import scipy.sparse

from solvers.testing import random_problem
from solvers.problem import IsingProblem, sparsify


def test_energy_matches_explicit_sum():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(5, 5))
    Q = A + A.T
    h = rng.normal(size=5)
    problem = IsingProblem(Q, h, 1.5)
    s = rng.choice([-1, 1], size=5)
    explicit = sum(Q[i, j] * s[i] * s[j] for i in range(5) for j in range(5)) + h @ s + 1.5
    assert problem.energy(s) == pytest.approx(explicit)
    J, hh, off = problem.couplings()
    dimod_form = sum(J[i, j] * s[i] * s[j] for i in range(5) for j in range(i + 1, 5)) + hh @ s + off
    assert dimod_form == pytest.approx(explicit)


@pytest.mark.parametrize("Q", [np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[np.nan]]), np.ones((2, 3))])
def test_bad_problems_are_rejected(Q):
    with pytest.raises(ValueError):
        IsingProblem(Q)


def test_problems_are_hashable_and_identified_by_content():
    a = IsingProblem(np.eye(2))
    b = IsingProblem(np.eye(2))
    assert len({a, b}) == 2  # identity semantics; content identity is content_hash()
    assert a.content_hash() == b.content_hash()
    assert a.content_hash() != IsingProblem(2 * np.eye(2)).content_hash()


# --------------------------------------------------------------------------- real input only


@pytest.mark.parametrize("bad", [np.eye(2) * (1 + 1j), np.array([["1", "0"], ["0", "1"]]), np.array([[None]])])
def test_complex_and_string_couplings_are_refused(bad):
    with pytest.raises(ValueError, match="complex|real numbers"):
        IsingProblem(bad)


def test_complex_fields_and_offset_are_refused():
    with pytest.raises(ValueError, match="h is complex"):
        IsingProblem(np.eye(2), np.array([1j, 0]))
    with pytest.raises(ValueError, match="offset is complex"):
        IsingProblem(np.eye(2), None, 1 + 2j)


def test_large_dense_symmetrisation_is_the_plain_mean():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(1500, 1500))  # more than one block of the blockwise check
    Q = A + A.T * (1 + 1e-14)
    assert np.array_equal(IsingProblem(Q).Q, 0.5 * (Q + Q.T))
    Q[1400, 3] += 1e-6
    with pytest.raises(ValueError, match=r"Q\[3,1400\]|Q\[1400,3\]"):
        IsingProblem(Q)


# --------------------------------------------------------------------------- sparse problems


def _all_spins(n):
    import itertools

    return np.array(list(itertools.product((-1, 1), repeat=n)), dtype=np.int8)


@pytest.mark.parametrize("threshold", [0.0, 0.3, 1.0, 100.0])
def test_sparsified_energy_error_is_within_the_dropped_mass(threshold):
    dense = random_problem(9, seed=4, offset=0.5)
    sparse = sparsify(dense, threshold)
    assert sparse.is_sparse and sparse.n == 9
    S = _all_spins(9)
    error = np.abs(sparse.energies(S) - dense.energies(S))
    assert error.max() <= sparse.dropped_mass + 1e-12
    off = ~np.eye(9, dtype=bool)
    expected = np.abs(dense.Q[off & (np.abs(dense.Q) < threshold)]).sum()
    assert sparse.dropped_mass == pytest.approx(expected, rel=1e-15, abs=0.0) and sparse.dropped_mass >= expected
    if threshold == 0.0:
        assert sparse.dropped_mass == 0.0 and np.allclose(error, 0.0, atol=1e-12)
    assert np.allclose(sparse.Q.diagonal(), np.diag(dense.Q))  # the diagonal is never dropped


def test_sparse_problem_api_matches_dense():
    dense = random_problem(12, seed=5)
    sparse = IsingProblem(scipy.sparse.csr_matrix(dense.Q), dense.h, dense.offset)
    S = _all_spins(12)[::37]
    assert np.allclose(sparse.energies(S), dense.energies(S), atol=1e-12)
    s = S[3]
    assert np.allclose(sparse.local_fields(s), dense.local_fields(s))
    assert sparse.energy_scale == pytest.approx(dense.energy_scale)
    J_sparse, h, offset = sparse.couplings()
    J_dense, _, offset_dense = dense.couplings()
    assert np.allclose(J_sparse.toarray(), J_dense) and offset == pytest.approx(offset_dense)
    assert sparse.content_hash() != dense.content_hash()
    assert sparsify(sparse, 0.4).content_hash() != sparse.content_hash()
    with pytest.raises(ValueError, match="not symmetric"):
        IsingProblem(scipy.sparse.csr_matrix(np.triu(dense.Q, 1)))
    with pytest.raises(ValueError, match="complex"):
        IsingProblem(scipy.sparse.csr_matrix(dense.Q * 1j))
