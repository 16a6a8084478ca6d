import numpy as np
import pytest

from solvers.problem import IsingProblem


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
