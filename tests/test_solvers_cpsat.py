"""CP-SAT: proofs of known optima, integer scaling and its rounding bound, bounds under a time limit."""

import itertools

import numpy as np
import pytest

from solvers.testing import enumerate_minimum as brute_force, random_problem
from solvers.cpsat import CPSATSolver, binary_form, integer_scaling
from solvers.problem import IsingProblem, sparsify


@pytest.mark.parametrize("seed", range(4))
def test_proves_integer_optima_exactly(seed):
    problem = random_problem(10, seed=seed, kind="integer", linear=seed % 2 == 0)
    optimum, _, _ = brute_force(problem)
    result = CPSATSolver().solve(problem, seed=0)
    assert result.proven_optimal and result.status == "ok"
    assert result.energy == optimum
    assert result.info["rounding_error_bound"] == 0.0
    assert result.lower_bound == optimum  # nothing rounded: the bound is exact


@pytest.mark.parametrize("seed", range(4))
def test_proves_float_optima_within_the_rounding_bound(seed):
    problem = random_problem(9, seed=10 + seed, kind="sparse" if seed % 2 else "gaussian")
    optimum, _, _ = brute_force(problem)
    result = CPSATSolver().solve(problem, seed=0)
    delta = result.info["rounding_error_bound"]
    assert result.proven_optimal
    assert 0.0 < delta < 1e-5
    tol = 1e-9  # two float evaluations of the same energy
    assert optimum - tol <= result.energy <= optimum + 2 * delta + tol
    assert result.lower_bound <= optimum + tol
    assert optimum <= result.lower_bound + 2 * delta + tol


def test_binary_form_is_the_same_energy():
    problem = random_problem(6, seed=3, offset=1.5)
    a, b, c0, _ = binary_form(problem)
    for bits in itertools.product((0, 1), repeat=6):
        x = np.array(bits, dtype=float)
        assert c0 + b @ x + x @ a @ x == pytest.approx(problem.energy(2 * x - 1), abs=1e-12)


def test_integer_scaling():
    assert integer_scaling([3.0, -7.0, 0.0], 2**30) == (0, 0.0)
    assert integer_scaling([0.5, 0.25, -3.0], 2**30) == (2, 0.0)  # smallest exact power of two
    k, error = integer_scaling([0.1, 1 / 3], 2**20)
    assert 2.0**k / 3 <= 2**20 < 2.0 ** (k + 1) / 3 and error > 0
    assert integer_scaling([2.0**50], 2**30)[0] == -20  # large integers scale down exactly


def test_rounding_bound_holds_for_every_assignment():
    problem = random_problem(7, seed=4)
    a, b, c0, float_error = binary_form(problem)
    rows, cols = np.nonzero(a)
    k, scaled_error = integer_scaling(np.concatenate((a[rows, cols], b)), 2**12)
    delta = scaled_error / 2.0**k + float_error
    A = np.zeros_like(a)
    A[rows, cols] = np.rint(np.ldexp(a[rows, cols], k)) / 2.0**k
    B = np.rint(np.ldexp(b, k)) / 2.0**k
    for bits in itertools.product((0, 1), repeat=7):
        x = np.array(bits, dtype=float)
        assert abs((c0 + B @ x + x @ A @ x) - problem.energy(2 * x - 1)) <= delta


def test_coarse_scaling_still_gives_a_valid_bound():
    problem = random_problem(8, seed=5)
    optimum, _, _ = brute_force(problem)
    result = CPSATSolver(max_coefficient=64).solve(problem, seed=0)
    tol = 1e-9
    assert result.lower_bound <= optimum + tol and optimum <= result.energy + tol
    assert result.energy - optimum <= 2 * result.info["rounding_error_bound"] + tol


def test_hint_is_used_and_checked():
    problem = random_problem(8, seed=6, kind="integer")
    _, _, argmin = brute_force(problem)
    result = CPSATSolver(hint=argmin).solve(problem, seed=0)
    assert result.energy == problem.energy(argmin)
    with pytest.raises(ValueError, match="hint has 3 spins"):
        CPSATSolver(hint=[1, -1, 1]).solve(problem)
    with pytest.raises(ValueError, match="±1"):
        CPSATSolver(hint=[0, 1])


def test_time_limit_reports_a_valid_bound():
    problem = random_problem(40, seed=7, linear=False)
    result = CPSATSolver().solve(problem, time_limit=0.3, seed=0)
    assert result.status == "timeout" and not result.proven_optimal
    if result.lower_bound is not None:
        assert result.lower_bound <= result.energy
        assert result.info["gap"] == pytest.approx(result.energy - result.lower_bound)


def test_zero_problem():
    result = CPSATSolver().solve(IsingProblem(np.zeros((3, 3)), None, 2.0), seed=0)
    assert result.energy == 2.0 and result.proven_optimal and result.lower_bound == 2.0


def test_deterministic_time_is_a_reproducible_budget():
    problem = random_problem(40, seed=7, linear=False)
    solver = CPSATSolver(deterministic_time=0.05)
    first = solver.solve(problem, seed=3)
    second = solver.solve(problem, seed=3)
    assert first.status == "timeout" and not first.proven_optimal
    assert first.info["deterministic_time"] == pytest.approx(0.05, rel=0.5)
    assert np.array_equal(first.spins, second.spins) and first.lower_bound == second.lower_bound
    with pytest.raises(ValueError, match="deterministic_time"):
        CPSATSolver(deterministic_time=0)


def test_declines_models_beyond_max_products():
    problem = random_problem(30, seed=1)
    solver = CPSATSolver(max_products=100)
    assert solver.count_products(problem) == 30 * 29 // 2
    skipped, reason = solver.skip(problem)
    assert skipped and "435 product terms" in reason and "max_products = 100" in reason
    assert not CPSATSolver().skip(problem)[0]
    sparse = sparsify(problem, 10.0)  # every coupling dropped
    assert CPSATSolver().skip(sparse)[0]  # cpsat needs a dense Q


def test_trace_holds_the_improving_incumbents_down_to_the_result():
    problem = random_problem(24, seed=7)
    result = CPSATSolver().solve(problem, time_limit=30.0, seed=0)
    times = [t for t, _ in result.trace]
    energies = [e for _, e in result.trace]
    assert len(result.trace) >= 1 and times == sorted(times)
    assert all(a > b for a, b in zip(energies, energies[1:]))  # improving only
    assert energies[-1] == pytest.approx(result.energy, abs=1e-12)


def test_trace_without_any_solution_holds_the_fallback(monkeypatch):
    from ortools.sat.python import cp_model

    original = cp_model.CpSolver.solve

    def presolve_only(self, model, callback=None):
        self.parameters.stop_after_presolve = True  # CP-SAT stops before any solution: UNKNOWN
        return original(self, model, callback)

    monkeypatch.setattr(cp_model.CpSolver, "solve", presolve_only)
    problem = random_problem(10, seed=8)
    result = CPSATSolver().solve(problem, time_limit=5.0, seed=0)
    assert result.info["cp_sat_status"] == "UNKNOWN" and result.status == "timeout" and len(result.trace) == 1
    assert result.trace[0][1] == pytest.approx(result.energy)


def test_a_model_that_cannot_be_built_in_time_is_declined():
    from solvers.cpsat import BUILD_RATE

    problem = random_problem(40, seed=1)  # 780 products
    skipped, reason = CPSATSolver().skip_time_limit(problem, 0.5 * 780 / BUILD_RATE)
    assert skipped and "780 product terms" in reason
    assert CPSATSolver().skip_time_limit(problem, 2 * 780 / BUILD_RATE) == (False, "")
