"""dimod bridges: samplers as solvers, solvers as samplers (dimod's own conformance tests)."""

import unittest

import dimod
import dimod.testing
import numpy as np
import pytest
from fake_clock import SteppingClock

from qubo_bench.testing import brute_force, random_problem
from solvers.dimod_adapters import DimodSolver, SolverSampler, as_sampler
from solvers.exhaustive import ExhaustiveSolver


@dimod.testing.load_sampler_bqm_tests(SolverSampler(ExhaustiveSolver()))
class TestExhaustiveAsSampler(unittest.TestCase):
    pass


@dimod.testing.load_sampler_bqm_tests(as_sampler("cpsat"))
class TestCPSATAsSampler(unittest.TestCase):
    pass


@dimod.testing.load_sampler_bqm_tests(as_sampler("neal", num_reads=5, num_sweeps=50))
class TestNealAsSampler(unittest.TestCase):
    pass


@pytest.mark.parametrize("name", ["exhaustive", "neal", "cpsat", "spectral", "tabu", "steepest-descent"])
def test_every_builtin_is_a_dimod_sampler(name):
    sampler = as_sampler(name)
    dimod.testing.assert_sampler_api(sampler)
    bqm = dimod.BQM({"a": 1.0, "b": -0.5}, {("a", "b"): -2.0, ("b", "c"): 1.0}, 0.5, dimod.BINARY)
    sampleset = sampler.sample(bqm, seed=1)
    dimod.testing.assert_sampleset_energies(sampleset, bqm)
    assert set(sampleset.variables) == {"a", "b", "c"}
    assert sampleset.info["status"] in ("ok", "timeout")


def test_sampler_finds_the_optimum_of_labelled_models():
    bqm = dimod.generators.ran_r(3, 10, seed=1)  # ±1..3 couplings, integer labels
    exact = dimod.ExactSolver().sample(bqm).first.energy
    assert as_sampler("exhaustive").sample(bqm).first.energy == exact
    assert as_sampler("cpsat").sample(bqm).first.energy == exact


def test_sampler_refuses_unknown_parameters():
    with pytest.raises(ValueError, match="has no parameter 'bogus'"):
        as_sampler("neal").sample(dimod.BQM.from_ising({0: 1.0}, {}), bogus=3)


def test_any_dimod_sampler_as_a_solver():
    problem = random_problem(8, seed=2)
    optimum = brute_force(problem)[0]
    exact = DimodSolver(sampler=dimod.ExactSolver(), num_reads=None).solve(problem, seed=0)
    assert exact.energy == pytest.approx(optimum) and exact.info["reads_done"] == 2**8
    tabu = DimodSolver(sampler="dwave.samplers:TabuSampler", sampler_params={"timeout": 5}, num_reads=3)
    result = tabu.solve(problem, seed=0)
    assert result.info["reads_done"] == 3 and result.energy == pytest.approx(optimum)


def test_dimod_solver_checks_its_parameters():
    with pytest.raises(ValueError, match="TabuSampler has no parameter 'temperature'"):
        DimodSolver(sampler="dwave.samplers:TabuSampler", sampler_params={"temperature": 1})
    with pytest.raises(ValueError, match="through the solver"):
        DimodSolver(sampler="dwave.samplers:TabuSampler", sampler_params={"seed": 1})
    with pytest.raises(ValueError, match="cannot load sampler"):
        DimodSolver(sampler="dwave.samplers:NoSuchSampler")
    with pytest.raises(ValueError, match="not a dimod.Sampler"):
        DimodSolver(sampler=np.eye(2))


# --------------------------------------------------------------------------- deterministic budgets


def test_steepest_descent_reads_do_not_depend_on_the_chunking(monkeypatch):
    from solvers.base import Deadline
    from solvers.dimod_adapters import SteepestDescentSolver

    problem = random_problem(30, seed=8, linear=False)
    solver = SteepestDescentSolver(num_reads=40)
    untimed = solver.solve(problem, seed=4)
    assert untimed.info["chunks"] == 1
    small = solver.solve(problem, time_limit=1000.0, seed=4)
    assert small.info["chunks"] == 1  # the a-priori estimate fits: no probe
    # A fake clock that makes each read look slow, and no a-priori estimate: several chunks.
    monkeypatch.setattr(Deadline, "clock", staticmethod(SteppingClock(0.0625)))
    monkeypatch.setattr(SteepestDescentSolver, "prior_cost", lambda self, problem: (0.0, 100.0))  # one read fits, 40 do not
    chunked = solver.solve(problem, time_limit=1000.0, seed=4)
    assert chunked.info["chunks"] > 1 and chunked.status == "ok"
    assert chunked.info["read_energies"] == untimed.info["read_energies"]
    assert np.array_equal(chunked.spins, untimed.spins)


def test_tabu_budget_is_deterministic_and_the_time_limit_reaches_timeout(monkeypatch):
    from dwave.samplers import TabuSampler

    from solvers.dimod_adapters import TabuSolver

    problem = random_problem(14, seed=9)
    solver = TabuSolver(num_reads=6, num_restarts=2, coefficient_z_first=100, lower_bound_z=2000)
    first = solver.solve(problem, seed=11)
    second = solver.solve(problem, seed=11)
    assert first.info["read_energies"] == second.info["read_energies"] and first.status == "ok"
    assert first.info["chunks"] == 1 and first.info["reads_done"] == 6
    assert first.energy == pytest.approx(brute_force(problem)[0])
    seen = []
    original = TabuSampler.sample

    def spy(self, bqm, **kwargs):
        seen.append(kwargs)
        return original(self, bqm, **kwargs)

    monkeypatch.setattr(TabuSampler, "sample", spy)
    solver.solve(problem, time_limit=3.0, seed=11)
    assert 1 <= seen[-1]["timeout"] <= 500 and seen[-1]["num_restarts"] == 2  # 3 s over 6 reads
    solver.solve(problem, seed=11)
    assert seen[-1]["timeout"] is None
    TabuSolver(timeout=40).solve(problem, time_limit=30.0, seed=0)
    assert seen[-1]["timeout"] == 40


def test_time_limit_spent_on_the_bqm_returns_a_timeout(monkeypatch):
    from solvers.base import Deadline
    from solvers.neal import NealSolver

    monkeypatch.setattr(Deadline, "clock", staticmethod(SteppingClock(10.0)))
    result = NealSolver(num_reads=5, num_sweeps=10).solve(random_problem(6, seed=1), time_limit=5.0, seed=0)
    assert result.status == "timeout" and result.info["reads_done"] == 0 and "BQM" in result.info["reason"]


def test_memory_beyond_the_machine_is_a_skip(monkeypatch):
    import solvers.memory
    from solvers.neal import NealSolver

    monkeypatch.setattr(solvers.memory, "available_bytes", lambda: 10_000)
    skipped, reason = NealSolver().skip(random_problem(40, seed=1))
    assert skipped and "neal on 40 spins" in reason and "needs" in reason


def test_call_cost_separates_setup_from_reads():
    from solvers.dimod_adapters import _call_cost

    assert _call_cost([(1, 2.0)]) == (0.0, 2.0)  # one size: all charged to the reads
    setup, per_read = _call_cost([(1, 1.01), (2, 1.02)])
    assert setup == pytest.approx(1.0) and per_read == pytest.approx(0.01)
    setup, per_read = _call_cost([(1, 1.0), (2, 0.9)])  # noise: never a negative cost per read
    assert per_read > 0 and setup >= 0


def test_steepest_descent_does_not_start_a_read_that_cannot_fit(monkeypatch):
    from solvers.dimod_adapters import SteepestDescentSolver

    monkeypatch.setattr(SteepestDescentSolver, "prior_cost", lambda self, problem: (1e9, 1e9))
    result = SteepestDescentSolver(num_reads=5).solve(random_problem(10, seed=2), time_limit=30.0, seed=0)
    assert result.status == "timeout" and result.info["reads_done"] == 0
    assert "before one read" in result.info["reason"]
