"""Solver base class and harness: parameters, seeds, limits, and never trusting a solver's report."""

import numpy as np
import pytest

from solvers.testing import random_problem
from solvers.base import ParameterError, Solver, SolverOutput, SolverSkipped
from solvers.harness import checked_solve
from solvers.result import Result


class Fixed(Solver):
    """Returns all +1 (or the spins it is told to), optionally lying about the energy."""

    name = "fixed"

    def __init__(self, *, value: int = 1, lie: float = 0.0, shape_error: bool = False, crash: bool = False):
        self.value = value
        self.lie = lie
        self.shape_error = shape_error
        self.crash = crash

    def solve(self, problem, *, time_limit=None, seed=None):
        result = super().solve(problem, time_limit=time_limit, seed=seed)
        result.energy -= self.lie
        if self.lie:
            result.lower_bound = result.energy
        return result

    def _solve(self, problem, *, seed, deadline):
        if self.crash:
            raise RuntimeError("solver exploded")
        n = problem.n + (1 if self.shape_error else 0)
        return SolverOutput(np.full(n, self.value, np.int8))

    def skip(self, problem):
        return (problem.n > 50, "too big")


def test_energy_is_recomputed_and_lies_flagged():
    problem = random_problem(6, seed=1)
    result = checked_solve(Fixed(lie=5.0), problem, seed=0)
    assert result.energy == pytest.approx(problem.energy(np.ones(6)))
    assert result.info["solver_energy"] == pytest.approx(result.energy - 5.0)
    assert result.info["energy_mismatch"] == pytest.approx(-5.0)
    assert result.status == "failed" and "but its spins' energy is" in result.info["error"]
    assert "bound_violation" not in result.info  # the claimed bound is below the true energy
    honest = checked_solve(Fixed(), problem, seed=0)
    assert "energy_mismatch" not in honest.info and honest.wall_time >= honest.info["solver_wall_time"]


def test_errors_and_skips_become_results_or_propagate():
    problem = random_problem(6, seed=2)
    crashed = checked_solve(Fixed(crash=True), problem)
    assert crashed.status == "error" and "solver exploded" in crashed.info["error"] and crashed.spins.size == 0
    with pytest.raises(RuntimeError, match="exploded"):
        checked_solve(Fixed(crash=True), problem, catch_errors=False)
    skipped = checked_solve(Fixed(), random_problem(51, seed=3))
    assert skipped.status == "skipped" and skipped.info["reason"] == "too big"
    with pytest.raises(SolverSkipped, match="too big"):
        checked_solve(Fixed(), random_problem(51, seed=3), catch_errors=False)


def test_bad_spins_fail_the_run():
    problem = random_problem(4, seed=4)

    class Zeros(Fixed):
        name = "zeros"

        def solve(self, problem, *, time_limit=None, seed=None):
            return Result(np.zeros(0, np.int8), 0.0, 0.0)

    assert checked_solve(Zeros(), problem).status == "failed"
    assert "shape" in checked_solve(Zeros(), problem).info["error"]


def test_parameters_are_explicit_keywords():
    with pytest.raises(ParameterError, match="has no parameter 'colour'; its parameters are: value, lie"):
        Fixed(colour=3)
    with pytest.raises(ParameterError, match="keyword parameters only"):
        Fixed(1)
    with pytest.raises(TypeError, match="keyword-only"):
        class Positional(Solver):  # noqa: F841 - defining it must fail
            name = "positional"

            def __init__(self, alpha=1):
                self.alpha = alpha
    solver = Fixed(value=-1)
    assert solver.get_params() == {"value": -1, "lie": 0.0, "shape_error": False, "crash": False}
    assert solver.label == "fixed[value=-1]" and Fixed().label == "fixed"
    assert solver.with_params(lie=1.0).get_params()["value"] == -1


def test_seed_and_time_limit_are_validated_and_recorded():
    problem = random_problem(3, seed=5)
    assert checked_solve(Fixed(), problem, seed=42).info["seed"] == 42
    assert 0 <= Fixed().solve(problem).info["seed"] < 2**32  # drawn and recorded
    for bad in (-1, 2**32, 1.5, True):
        with pytest.raises(ValueError, match="seed"):
            Fixed().solve(problem, seed=bad)
    for bad in (0, -1.0, float("nan"), "1"):
        with pytest.raises(ValueError, match="time_limit"):
            checked_solve(Fixed(), problem, time_limit=bad)


def test_result_validation_and_json():
    with pytest.raises(ValueError, match="status"):
        Result(np.ones(2), 0.0, 0.0, status="done")
    with pytest.raises(ValueError, match="±1|-1 or \\+1"):
        Result(np.array([1, 0]), 0.0, 0.0)
    result = Result(np.array([1, -1]), -1.0, 0.5, lower_bound=-2.0, trace=[(0.1, -1.0)], info={"a": np.float64(2)})
    payload = result.to_dict()
    assert payload["spins"] == [1, -1] and payload["bound_gap"] == 1.0 and payload["info"]["a"] == 2.0


def test_non_problem_is_rejected():
    with pytest.raises(TypeError, match="IsingProblem"):
        checked_solve(Fixed(), np.eye(3))


# --------------------------------------------------------------------------- deterministic ties


def test_canonical_spins_pick_the_s0_plus_twin_only_without_fields():
    from solvers.harness import canonical_spins
    from solvers.problem import IsingProblem

    symmetric = random_problem(4, seed=1, linear=False)
    assert canonical_spins(symmetric, [-1, 1, 1, -1]).tolist() == [1, -1, -1, 1]
    assert symmetric.energy([-1, 1, 1, -1]) == symmetric.energy([1, -1, -1, 1])  # bit for bit
    with_fields = random_problem(4, seed=1)
    assert canonical_spins(with_fields, [-1, 1, 1, -1]).tolist() == [-1, 1, 1, -1]
    assert canonical_spins(IsingProblem(np.zeros((0, 0))), []).shape == (0,)


def test_canonical_minimizer_is_the_smallest_tied_vector():
    from solvers.harness import canonical_minimizer
    from solvers.problem import IsingProblem

    problem = IsingProblem(np.zeros((3, 3)))  # every vector ties
    samples = np.array([[1, 1, -1], [-1, -1, -1], [1, -1, 1], [-1, 1, 1]])
    # canonical forms: [1,1,-1], [1,1,1], [1,-1,1], [1,-1,-1] -> the smallest is row 3
    assert canonical_minimizer(problem, samples, problem.energies(samples)) == 3
    fields = IsingProblem(np.zeros((3, 3)), np.array([0.0, 0.0, 1e-30]))  # no symmetry, still all ties in tol
    assert canonical_minimizer(fields, samples, fields.energies(samples)) == 1  # [-1,-1,-1], no sign change
    lower = np.array([0.0, 0.0, -1.0, 0.0])
    assert canonical_minimizer(problem, samples, lower) == 2  # a strictly better read wins


def test_harness_reports_the_canonical_twin():
    symmetric = random_problem(5, seed=2, linear=False)
    result = checked_solve(Fixed(value=-1), symmetric)
    assert result.spins.tolist() == [1] * 5 and result.energy == symmetric.energy(-np.ones(5))
    assert checked_solve(Fixed(value=-1), random_problem(5, seed=2)).spins.tolist() == [-1] * 5


def test_sparse_problems_are_declined_by_solvers_without_accepts_sparse():
    from solvers.problem import sparsify

    sparse = sparsify(random_problem(5, seed=2), 0.5)
    result = checked_solve(Fixed(), sparse)
    assert result.status == "skipped" and "sparse" in result.info["reason"]
    with pytest.raises(SolverSkipped, match="sparse"):
        Fixed().solve(sparse)
