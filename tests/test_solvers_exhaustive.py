"""Exhaustive solver: exact minimum and degeneracy against dimod.ExactSolver and brute force."""

import dimod
import numpy as np
import pytest

import solvers.exhaustive as exhaustive_module
from solvers.testing import enumerate_minimum as brute_force, random_problem
from solvers.base import Deadline, SolverSkipped
from solvers.exhaustive import ExhaustiveSolver
from solvers.formats import problem_to_bqm


@pytest.fixture(scope="module")
def solver():
    s = ExhaustiveSolver()
    s.warm_up()
    return s


def _exact_solver_reference(problem):
    energies = dimod.ExactSolver().sample(problem_to_bqm(problem)).record.energy
    best = energies.min()
    return best, int(np.sum(np.abs(energies - best) <= 1e-9 * max(1.0, abs(best))))


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8, 11, 14])
@pytest.mark.parametrize("kind,linear", [("gaussian", True), ("gaussian", False), ("integer", True), ("integer", False)])
def test_matches_dimod_exact_solver(solver, n, kind, linear):
    problem = random_problem(n, seed=100 + n, kind=kind, linear=linear, offset=0.75)
    result = solver.solve(problem, seed=0)
    best, degeneracy = _exact_solver_reference(problem)
    assert result.energy == pytest.approx(best, abs=1e-9)
    assert result.proven_optimal and result.status == "ok"
    assert result.lower_bound == pytest.approx(result.energy)
    assert result.info["degeneracy"] == degeneracy
    assert result.info["fixed_spin"] == (not problem.has_linear)


def test_degeneracy_counts_the_full_space(solver):
    # Ferromagnetic ring with h = 0: all-up and all-down are the two ground states.
    n = 6
    Q = np.zeros((n, n))
    for i in range(n):
        Q[i, (i + 1) % n] = Q[(i + 1) % n, i] = -1.0
    from solvers.problem import IsingProblem

    result = solver.solve(IsingProblem(Q), seed=0)
    assert result.info["degeneracy"] == 2
    assert result.energy == -2.0 * n
    # All couplings zero: every one of the 2^n assignments is optimal.
    assert solver.solve(IsingProblem(np.zeros((n, n))), seed=0).info["degeneracy"] == 2**n


@pytest.mark.parametrize("block_bits", [3, 7])
@pytest.mark.parametrize("linear", [True, False])
def test_parallel_blocks_merge_correctly(monkeypatch, solver, linear, block_bits):
    # Small blocks force many prefixes (e.g. 2^7 blocks of 2^3 settings), exercising the merge;
    # 7 bits also exercises the Gray-coded spins above the table spins inside a block.
    monkeypatch.setattr(exhaustive_module, "_BLOCK_BITS", block_bits)
    problem = random_problem(11, seed=7, kind="integer", linear=linear)
    result = solver.solve(problem, seed=0)
    optimum, degeneracy, _ = brute_force(problem)
    assert result.info["blocks"] > 1
    assert result.energy == pytest.approx(optimum)
    assert result.info["degeneracy"] == degeneracy


def test_thread_count_does_not_change_the_answer(monkeypatch):
    monkeypatch.setattr(exhaustive_module, "_BLOCK_BITS", 4)
    problem = random_problem(12, seed=8, kind="integer", linear=False)
    one = ExhaustiveSolver(num_threads=1).solve(problem, seed=0)
    two = ExhaustiveSolver(num_threads=2).solve(problem, seed=0)
    assert one.energy == two.energy and one.info["degeneracy"] == two.info["degeneracy"]


def test_refuses_large_problems_with_a_clear_message():
    problem = random_problem(13, seed=1)
    solver = ExhaustiveSolver(max_n=12)
    skipped, reason = solver.skip(problem)
    assert skipped and "n = 13 > max_n = 12" in reason
    with pytest.raises(SolverSkipped, match="max_n"):
        solver.solve(problem)


def test_time_limit_returns_best_so_far(solver, monkeypatch):
    problem = random_problem(33, seed=9, linear=False)
    clock = iter(np.arange(1, 10**6) * 0.25)  # each reading a quarter second later: no wall-clock luck
    monkeypatch.setattr(Deadline, "clock", staticmethod(lambda: float(next(clock))))
    result = solver.solve(problem, time_limit=2.0, seed=0)
    assert result.status == "timeout" and not result.proven_optimal
    assert result.info["degeneracy"] is None and 0 < result.info["blocks_done"] < result.info["blocks"]
    assert result.energy == pytest.approx(problem.energy(result.spins))
