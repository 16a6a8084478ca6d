"""Spectral rounding: exact on planted problems, randomized rounding, polish reported separately."""

import numpy as np
import pytest

from solvers.testing import enumerate_minimum as brute_force, random_problem
from solvers.problem import IsingProblem
from solvers.spectral import SpectralSolver, greedy_descent


def _planted(n, seed, field=0.0):
    rng = np.random.default_rng(seed)
    u = rng.choice([-1.0, 1.0], size=n)
    Q = -np.outer(u, u)  # lowest eigenvector of offdiag(Q) is u: the ground state
    return IsingProblem(Q, -field * u), u


@pytest.mark.parametrize("field", [0.0, 0.5])
def test_planted_ground_state_is_found(field):
    problem, u = _planted(20, seed=1, field=field)
    result = SpectralSolver().solve(problem, seed=0)
    assert np.array_equal(result.spins, u) or (field == 0.0 and np.array_equal(result.spins, -u))
    if field == 0.0:
        assert result.lower_bound <= result.energy + 1e-9


def test_polish_is_reported_separately_and_never_worse():
    problem = random_problem(30, seed=2)
    plain = SpectralSolver().solve(problem, seed=0)
    polished = SpectralSolver(polish=True).solve(problem, seed=0)
    info = polished.info
    assert info["energy_before_polish"] == pytest.approx(plain.energy)
    assert info["energy_after_polish"] == pytest.approx(polished.energy)
    assert polished.energy <= plain.energy + 1e-12 and info["polish_flips"] >= 0
    assert np.all(problem.flip_energy_changes(polished.spins) >= -1e-9)  # a one-flip local minimum


def test_randomized_rounding_uses_more_vectors():
    problem = random_problem(12, seed=3)
    single = SpectralSolver().solve(problem, seed=0)
    multi = SpectralSolver(num_vectors=4, num_samples=200).solve(problem, seed=0)
    assert multi.info["roundings"] == 201 and len(multi.info["eigenvalues"]) == 4
    assert multi.energy <= single.energy + 1e-12
    assert multi.energy >= brute_force(problem)[0] - 1e-9


def test_greedy_descent_reaches_a_local_minimum():
    problem = random_problem(25, seed=4)
    start = np.ones(25, np.int8)
    spins, flips = greedy_descent(problem, start)
    assert flips > 0 and problem.energy(spins) < problem.energy(start)
    assert np.all(problem.flip_energy_changes(spins) >= -1e-9)


def test_flip_energy_changes_match_energies():
    problem = random_problem(6, seed=5)
    s = np.array([1, -1, -1, 1, 1, -1])
    for k, delta in enumerate(problem.flip_energy_changes(s)):
        flipped = s.copy()
        flipped[k] *= -1
        assert delta == pytest.approx(problem.energy(flipped) - problem.energy(s))


@pytest.mark.parametrize("linear", [True, False])
def test_eigenvalue_lower_bound_is_valid(linear):
    for seed in range(5):
        problem = random_problem(10, seed=20 + seed, linear=linear, offset=1.0)
        result = SpectralSolver().solve(problem, seed=0)
        assert result.lower_bound <= brute_force(problem)[0] <= result.energy + 1e-9


# --------------------------------------------------------------------------- Lanczos and sparse Q


def _naive_descent(problem, spins):
    """Reference: re-evaluate every one-flip change from scratch each step."""
    s = np.asarray(spins, dtype=np.int8).copy()
    while True:
        changes = np.array([problem.energy(np.where(np.arange(len(s)) == k, -s, s)) for k in range(len(s))])
        changes -= problem.energy(s)
        k = int(np.argmin(changes))
        if changes[k] >= -1e-12 * max(1.0, problem.energy_scale):
            return s
        s[k] = -s[k]


@pytest.mark.parametrize("sparse", [False, True])
def test_greedy_descent_matches_the_naive_reference(sparse):
    from solvers.problem import sparsify
    from solvers.spectral import greedy_descent

    problem = random_problem(25, seed=12)
    if sparse:
        problem = sparsify(problem, 0.6)
    start = np.where(np.random.default_rng(1).random(25) < 0.5, -1, 1)
    ours, _ = greedy_descent(problem, start)
    assert np.array_equal(ours, _naive_descent(problem, start))


@pytest.mark.parametrize("linear", [False, True])
def test_lanczos_finds_the_dense_eigenpairs(linear):
    problem = random_problem(300, seed=13, linear=linear)
    dense = SpectralSolver(num_vectors=3, eigensolver="dense").solve(problem, seed=0)
    lanczos = SpectralSolver(num_vectors=3, eigensolver="lanczos").solve(problem, seed=0)
    assert np.allclose(dense.info["eigenvalues"], lanczos.info["eigenvalues"], rtol=1e-8, atol=1e-8)
    assert lanczos.info["eigensolver"] == "lanczos" and lanczos.lower_bound is None
    single = SpectralSolver(eigensolver="lanczos").solve(problem, seed=0)
    assert single.energy == SpectralSolver(eigensolver="dense").solve(problem, seed=0).energy
    assert SpectralSolver(dense_max_n=100).uses_lanczos(problem) and not SpectralSolver().uses_lanczos(problem)


def test_sparse_problem_is_solved_and_never_below_the_minimum():
    from solvers.testing import enumerate_minimum as brute_force
    from solvers.problem import sparsify

    problem = sparsify(random_problem(11, seed=14), 0.5)
    result = SpectralSolver(polish=True).solve(problem, seed=0)
    assert result.info["eigensolver"] == "lanczos"
    assert result.energy >= brute_force(problem)[0] - 1e-9
    assert SpectralSolver(eigensolver="dense").skip(problem)[0]


def test_lanczos_stops_at_the_time_limit(monkeypatch):
    from solvers.base import Deadline

    clock = iter(np.arange(1, 10**6) * 0.25)
    monkeypatch.setattr(Deadline, "clock", staticmethod(lambda: float(next(clock))))
    problem = random_problem(200, seed=15, linear=False)
    result = SpectralSolver(eigensolver="lanczos").solve(problem, time_limit=2.0, seed=0)
    assert result.status == "timeout" and "Lanczos" in result.info["reason"]
    assert result.energy == pytest.approx(problem.energy(result.spins))


class _Ticks:
    """A fake clock advancing one second per reading."""

    def __init__(self):
        self.now = 0.0

    def __call__(self):
        self.now += 1.0
        return self.now


def test_lanczos_keeps_the_reserve_for_roundings_and_the_result(monkeypatch):
    from solvers.base import Deadline
    from solvers.spectral import RESERVED_PASSES

    ticks = _Ticks()
    monkeypatch.setattr(Deadline, "clock", staticmethod(ticks))
    problem = random_problem(200, seed=16, linear=False)
    solver = SpectralSolver(eigensolver="lanczos", num_vectors=3, num_samples=40, polish=True)
    result = solver.solve(problem, time_limit=20.0, seed=0)
    # each pass is measured as one tick: the iteration ends with ≥ RESERVED_PASSES ticks left
    assert result.status == "timeout" and "Lanczos" in result.info["reason"]
    assert result.info["roundings"] == 1  # no block of random roundings is expected to fit beside the reserve
    assert result.energy == pytest.approx(problem.energy(result.spins))
    untimed = solver.solve(problem, seed=0)
    assert untimed.info["roundings"] == 41 and untimed.status == "ok"
    assert RESERVED_PASSES >= 3


def test_rounding_blocks_are_a_prefix_of_the_untimed_roundings(monkeypatch):
    """The dense eigensolver makes no pass; each block costs one tick of a fake clock."""
    from solvers import spectral
    from solvers.base import Deadline

    problem = random_problem(40, seed=17)
    solver = SpectralSolver(num_vectors=3, num_samples=40)
    untimed = solver.solve(problem, seed=3)
    ticks = _Ticks()
    monkeypatch.setattr(Deadline, "clock", staticmethod(ticks))
    timed = solver.solve(problem, time_limit=6.0, seed=3)
    done = timed.info["roundings"]
    assert 1 < done < 41 and (done - 1) % spectral.ROUNDING_BLOCK == 0
    assert timed.energy >= untimed.energy - 1e-12


def test_spectral_declines_when_one_pass_and_the_reserve_cannot_fit():
    from solvers.spectral import MATVEC_RATE, RESERVED_PASSES

    problem = random_problem(300, seed=1)
    solver = SpectralSolver(eigensolver="lanczos")
    seconds = (1 + RESERVED_PASSES) * 300**2 / MATVEC_RATE
    skipped, reason = solver.skip_time_limit(problem, 0.5 * seconds)
    assert skipped and "Lanczos" in reason and "time limit" in reason
    assert solver.skip_time_limit(problem, 2 * seconds) == (False, "")
    assert SpectralSolver().skip_time_limit(problem, 1e-9) == (False, "")  # the dense path is not declined
