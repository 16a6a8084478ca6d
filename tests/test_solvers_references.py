"""Reference solvers: rank2 (built-in), gurobi and openjij (optional) — conformance, kernels, specifics."""

import importlib.util
import sys

import numpy as np
import pytest

from solvers.testing import enumerate_minimum as brute_force, parametrize_with_checks, random_problem
from solvers._rank2_kernel import best_cut, coordinate_sweeps, one_flip_descent, relaxed_energy
from solvers.bounds import homogenized_matrix
from solvers.harness import checked_solve
from solvers.problem import IsingProblem
from solvers.rank2 import Rank2Solver
from solvers.registry import list_solvers, solver_info

HAVE_GUROBI = importlib.util.find_spec("gurobipy") is not None
HAVE_OPENJIJ = importlib.util.find_spec("openjij") is not None

#: Registry names this file covers (tests/test_conformance.py checks every other built-in).
REFERENCE_SOLVERS = ("rank2", "gurobi", "openjij-sqa", "openjij-sa")


def _solvers():
    solvers = [Rank2Solver(), Rank2Solver(restarts=20, max_failures=5, perturbation=0.3)]
    if HAVE_GUROBI:
        from solvers.gurobi import GurobiSolver

        solvers += [GurobiSolver(), GurobiSolver(presolve=0, threads=2)]
    if HAVE_OPENJIJ:
        from solvers.openjij import OpenJijSASolver, OpenJijSQASolver

        solvers += [OpenJijSQASolver(), OpenJijSASolver()]
    return solvers


@parametrize_with_checks(_solvers())
def test_reference_solver_conforms(solver, check):
    check(solver)


# ------------------------------------------------------------------------------ rank2 kernels


def _random_matrix(m, seed):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((m, m))
    M = A + A.T
    np.fill_diagonal(M, 0.0)
    return M, rng


def _naive_best_cut(M, theta):
    """Every cut of the circle by a line at angle α, for α just past each critical angle."""
    phi = theta % (2 * np.pi)
    best = np.inf
    for alpha in np.concatenate((phi % np.pi, [0.0])):
        for a in (alpha, alpha + 1e-9):
            t = np.where((phi - a) % (2 * np.pi) < np.pi, 1.0, -1.0)
            best = min(best, t @ M @ t)
    return best


@pytest.mark.parametrize("m,seed", [(2, 0), (3, 1), (7, 2), (15, 3), (40, 4)])
def test_best_cut_matches_every_line_through_the_origin(m, seed):
    M, rng = _random_matrix(m, seed)
    theta = rng.uniform(-7.0, 7.0, m)
    t, value = best_cut(M, theta)
    assert np.all(np.abs(t) == 1.0)
    assert value == pytest.approx(t @ M @ t, abs=1e-9)
    assert value == pytest.approx(_naive_best_cut(M, theta), abs=1e-9)


@pytest.mark.parametrize("m,seed", [(2, 5), (6, 6), (25, 7)])
def test_coordinate_sweeps_lower_the_relaxation_and_report_it(m, seed):
    M, rng = _random_matrix(m, seed)
    theta = rng.uniform(0.0, 6.0, m)
    before = float(np.sum(M * np.cos(theta[:, None] - theta[None, :])))
    assert relaxed_energy(M, theta) == pytest.approx(before, rel=1e-12)
    value, sweeps = coordinate_sweeps(M, theta, 50, 0.0)
    after = float(np.sum(M * np.cos(theta[:, None] - theta[None, :])))
    assert value == pytest.approx(after, rel=1e-9, abs=1e-9) and after <= before + 1e-12
    # at a fixed point each angle is its own exact minimiser: θ_i ∥ −(M e^{iθ})_i
    z = M @ np.exp(1j * theta)
    if sweeps < 50:
        np.testing.assert_allclose(np.exp(1j * theta), -z / np.abs(z), atol=1e-5)


@pytest.mark.parametrize("m,seed", [(3, 8), (10, 9), (30, 10)])
def test_one_flip_descent_ends_at_a_local_minimum(m, seed):
    M, rng = _random_matrix(m, seed)
    t = rng.choice([-1.0, 1.0], m)
    start = t @ M @ t
    value, flips = one_flip_descent(M, t)
    assert value == pytest.approx(t @ M @ t, abs=1e-9) and value <= start
    for k in range(m):
        flipped = t.copy()
        flipped[k] = -flipped[k]
        assert flipped @ M @ flipped >= value - 1e-9


def test_rank2_homogenises_fields_and_finds_small_optima():
    for seed in range(5):
        problem = random_problem(11, seed=seed, kind="integer", offset=3.0)
        assert homogenized_matrix(problem).shape == (12, 12)
        result = Rank2Solver().solve(problem, seed=seed)
        assert result.energy == pytest.approx(brute_force(problem)[0], abs=1e-9)


def test_rank2_trace_ends_at_the_returned_energy():
    problem = random_problem(60, seed=3)
    result = Rank2Solver(restarts=3).solve(problem, seed=1)
    assert result.trace and result.trace[-1][1] == result.energy
    assert all(b[1] <= a[1] for a, b in zip(result.trace, result.trace[1:]))


# ------------------------------------------------------------------------------------- gurobi


@pytest.mark.skipif(not HAVE_GUROBI, reason="gurobipy is not installed")
def test_rank2_keeps_one_cut_before_the_limit(monkeypatch):
    """A fake clock moved only by the kernels (a chunk of sweeps 1 s, a cut 5 s): no cut starts
    that the slowest cut so far says would end after the limit."""
    from solvers import rank2
    from solvers.base import Deadline

    clock = {"now": 0.0}
    monkeypatch.setattr(Deadline, "clock", staticmethod(lambda: clock["now"]))

    def slow(kernel, seconds):
        def call(*args):
            clock["now"] += seconds
            return kernel(*args)
        return call

    monkeypatch.setattr(rank2, "coordinate_sweeps", slow(rank2.coordinate_sweeps, 1.0))
    monkeypatch.setattr(rank2, "best_cut", slow(rank2.best_cut, 5.0))
    monkeypatch.setattr(rank2, "CUT_RATE", 30.0**2 / 5.0)  # the a-priori cut: 5 s too
    problem = random_problem(30, seed=1, linear=False)
    result = Rank2Solver(restarts=10**6).solve(problem, time_limit=43.0, seed=0)
    assert result.status == "timeout" and result.info["cuts"] >= 2
    assert result.wall_time <= 43.0  # without the reserve the last cut would end after the limit
    assert result.energy == pytest.approx(problem.energy(result.spins))


def test_rank2_declines_when_one_cut_cannot_fit():
    from solvers.rank2 import CUT_RATE

    problem = random_problem(300, seed=1)
    skipped, reason = Rank2Solver().skip_time_limit(problem, 0.5 * 300**2 / CUT_RATE)
    assert skipped and "one cut" in reason
    assert Rank2Solver().skip_time_limit(problem, 2 * 300**2 / CUT_RATE) == (False, "")


def test_gurobi_timeout_keeps_incumbent_and_bound():
    from solvers.gurobi import GurobiSolver

    problem = random_problem(45, seed=4, linear=False)
    result = checked_solve(GurobiSolver(), problem, time_limit=0.5, seed=0)
    assert result.status == "timeout" and not result.proven_optimal
    assert result.lower_bound is not None and result.lower_bound <= result.energy
    assert result.info["gurobi_status"] == "TIME_LIMIT"


@pytest.mark.skipif(not HAVE_GUROBI, reason="gurobipy is not installed")
def test_gurobi_proof_and_exact_conversion_with_offset():
    from solvers.gurobi import GurobiSolver

    problem = random_problem(14, seed=6, kind="integer", offset=-7.25)
    result = GurobiSolver().solve(problem, seed=0)
    assert result.proven_optimal and result.energy == brute_force(problem)[0]
    assert result.lower_bound <= result.energy <= result.info["obj_bound"] + 1e-9


@pytest.mark.skipif(not HAVE_GUROBI, reason="gurobipy is not installed")
def test_gurobi_declines_models_beyond_the_license(monkeypatch):
    import solvers.gurobi as gurobi

    monkeypatch.setattr(gurobi, "license_variable_limit", lambda quadratic=True: 10 if quadratic else 20)
    result = checked_solve(gurobi.GurobiSolver(), random_problem(11, seed=0), seed=0)
    assert result.status == "skipped" and "size-limited license" in result.info["reason"]
    assert not gurobi.GurobiSolver().skip(random_problem(10, seed=0))[0]
    fields_only = IsingProblem(np.eye(15), np.ones(15))  # no products: the linear limit applies
    assert not gurobi.GurobiSolver().skip(fields_only)[0]


@pytest.mark.skipif(not HAVE_GUROBI, reason="gurobipy is not installed")
def test_gurobi_license_limit_is_what_the_license_accepts():
    from solvers.gurobi import _accepted, license_variable_limit

    limit = license_variable_limit(True)
    if limit is not None:  # the size-limited pip license
        assert _accepted(limit, True) and not _accepted(limit + 1, True)


@pytest.mark.parametrize("module,name", [("gurobipy", "gurobi"), ("openjij", "openjij-sqa")])
def test_missing_optional_dependency_is_listed_with_the_reason(monkeypatch, module, name):
    monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError
    entry = solver_info(name)
    assert not entry.available and module in entry.reason
    assert name in {e.name for e in list_solvers()}


@pytest.mark.timeout(120)
def test_rank2_warm_up_ignores_an_unbounded_restart_budget():
    # A campaign gives rank2 "restarts until the time limit"; its warm-up has no limit, so it must
    # not run the budget (it ran 10⁶ restarts and hit the 300 s setup limit).
    from solvers.rank2 import Rank2Solver

    solver = Rank2Solver(restarts=10**9)
    solver.warm_up()
    assert solver.restarts == 10**9
