"""Roof duality: fixed spins agree with every minimiser, the bound is below the optimum."""

import itertools

import numpy as np
import pytest

from qubo_bench.energy_model import assemble_instance
from qubo_bench.generators import generate
from solvers.testing import random_problem
from solvers.harness import recompute_tolerance
from solvers.problem import IsingProblem
from solvers.roof_duality import condition_last_spin, roof_duality


def _minimisers(problem):
    S = np.array(list(itertools.product((-1, 1), repeat=problem.n)), dtype=np.int8)
    energies = problem.energies(S)
    return S[energies <= energies.min() + recompute_tolerance(problem)], float(energies.min())


def test_conditioning_keeps_energies():
    problem = random_problem(7, seed=1, linear=True, offset=0.5)
    reduced = condition_last_spin(problem)
    for s in itertools.product((-1, 1), repeat=6):
        assert reduced.energy(np.array(s)) == pytest.approx(problem.energy(np.array(s + (1,))), abs=1e-12)


PROBLEMS = [random_problem(10, seed=2, kind="integer"), random_problem(9, seed=3, kind="sparse", linear=False),
            assemble_instance(generate("gaps2d", seed=1, segments=48, pieces=10)).problem,
            assemble_instance(generate("gaps3d", seed=1, faces=320, patches=12)).problem]


@pytest.mark.parametrize("problem", PROBLEMS, ids=["integer", "sparse-symmetric", "gaps2d", "gaps3d"])
def test_fixed_spins_hold_in_every_minimiser(problem):
    result = roof_duality(problem)
    minimisers, optimum = _minimisers(problem)
    if result.symmetry_fixed:
        minimisers = minimisers[minimisers[:, -1] == 1]
    for k, value in result.fixed.items():
        assert np.all(minimisers[:, k] == value)
    assert result.lower_bound <= optimum + recompute_tolerance(problem)
    assert 0.0 <= result.fraction_fixed <= 1.0


def test_gap_instances_are_mostly_fixed_and_symmetric_problems_condition():
    problem = PROBLEMS[3]
    result = roof_duality(problem)
    assert result.symmetry_fixed and result.n_fixed >= problem.n // 2
    one = roof_duality(IsingProblem(np.zeros((1, 1)), None, 2.0))
    assert one.n_fixed == 0 and one.lower_bound == 2.0
