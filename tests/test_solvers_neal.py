"""neal: parameters, per-read energies, chunked reads under a time limit."""

import numpy as np
import pytest

from qubo_bench.testing import brute_force, random_problem
from solvers.neal import NealSolver


def test_best_read_and_every_read_energy():
    problem = random_problem(12, seed=1)
    result = NealSolver(num_reads=20, num_sweeps=200).solve(problem, seed=3)
    energies = np.array(result.info["read_energies"])
    assert energies.shape == (20,) and result.info["reads_done"] == 20
    assert result.energy == pytest.approx(energies.min())
    assert result.energy == pytest.approx(brute_force(problem)[0])
    assert result.status == "ok"


def test_beta_range_is_used_and_validated():
    problem = random_problem(10, seed=2)
    frozen = NealSolver(num_reads=10, num_sweeps=10, beta_range=(50.0, 100.0)).solve(problem, seed=0)
    assert len(frozen.info["read_energies"]) == 10
    with pytest.raises(ValueError, match="increasing"):
        NealSolver(beta_range=(2.0, 1.0))
    with pytest.raises(ValueError, match="pair"):
        NealSolver(beta_range=3.0)
    with pytest.raises(ValueError, match="num_reads"):
        NealSolver(num_reads=0)


def test_time_limit_runs_reads_in_chunks():
    problem = random_problem(300, seed=3, linear=False)
    result = NealSolver(num_reads=100000, num_sweeps=100).solve(problem, time_limit=0.4, seed=0)
    assert result.status == "timeout"
    assert 1 <= result.info["reads_done"] < 100000 and result.info["chunks"] >= 2
    assert len(result.info["read_energies"]) == result.info["reads_done"]
    assert result.wall_time < 0.4 + 0.5


def test_different_seeds_differ():
    problem = random_problem(60, seed=4)
    a = NealSolver(num_reads=5, num_sweeps=20).solve(problem, seed=1).info["read_energies"]
    b = NealSolver(num_reads=5, num_sweeps=20).solve(problem, seed=2).info["read_energies"]
    assert a != b
