"""dimod bridges: samplers as solvers, solvers as samplers (dimod's own conformance tests)."""

import unittest

import dimod
import dimod.testing
import numpy as np
import pytest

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
