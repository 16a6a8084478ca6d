"""dimod bridges: samplers as solvers, solvers as samplers (dimod's own conformance tests)."""

import unittest

import dimod
import dimod.testing
import numpy as np
import pytest
from fake_clock import SteppingClock

from solvers.testing import enumerate_minimum as brute_force, random_problem
from solvers.dimod_solver import DimodSolver
from solvers.exhaustive import ExhaustiveSolver
from solvers.solver_sampler import SolverSampler, as_sampler
from solvers.steepest_descent import SteepestDescentSolver
from solvers.tabu import TabuSolver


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
    from solvers.steepest_descent import SteepestDescentSolver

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


def _spy_tabu_search(monkeypatch):
    """Every ``TabuSearch`` call's positional arguments, in order."""
    import solvers.tabu

    real, seen = solvers.tabu._tabu_search(), []

    def spy(*args):
        seen.append(args)
        return real(*args)

    monkeypatch.setattr(solvers.tabu, "_tabu_search", lambda: spy)
    return seen


def test_tabu_budget_is_deterministic_and_the_time_limit_reaches_timeout(monkeypatch):
    from solvers.tabu import TabuSolver

    problem = random_problem(14, seed=9)
    solver = TabuSolver(num_reads=6, num_restarts=2, coefficient_z_first=100, lower_bound_z=2000)
    first = solver.solve(problem, seed=11)
    second = solver.solve(problem, seed=11)
    assert first.info["read_energies"] == second.info["read_energies"] and first.status == "ok"
    assert first.info["chunks"] == 6 and first.info["reads_done"] == 6  # one call per read
    assert first.energy == pytest.approx(brute_force(problem)[0])
    seen = _spy_tabu_search(monkeypatch)  # (Q, start, tenure, timeout, num_restarts, seed, ...)
    solver.solve(problem, time_limit=3.0, seed=11)
    assert len(seen) == 6 and 1 <= seen[0][3] <= 500 and seen[0][4] == 2  # 3 s over 6 reads
    assert all(1 <= call[3] <= 3000 for call in seen)  # later reads share what earlier ones left
    solver.solve(problem, seed=11)
    assert seen[-1][3] == -1  # no timeout
    TabuSolver(timeout=40).solve(problem, time_limit=30.0, seed=0)
    assert seen[-1][3] == 40


def test_tabu_reads_are_tabu_samplers_reads():
    """The compiled search fed :func:`tabu_qubo` makes the reads ``TabuSampler`` makes from the BQM
    with the same starts and seeds (an integer problem: both QUBO matrices are exact)."""
    from dwave.samplers import TabuSampler

    from solvers.dimod_sampling import random_states
    from solvers.formats import problem_to_bqm
    from solvers.problem import IsingProblem

    rng = np.random.default_rng(3)
    J = np.triu(rng.integers(-4, 5, size=(16, 16)).astype(float), 1)
    problem = IsingProblem(J + J.T, rng.integers(-3, 4, size=16).astype(float))
    solver = TabuSolver(num_reads=4, num_restarts=1, coefficient_z_first=20, lower_bound_z=300)
    ours = solver.solve(problem, seed=5)
    bqm = problem_to_bqm(problem)
    bqm.change_vartype(dimod.BINARY, inplace=True)
    starts = (random_states(5, 4, 16) + 1) // 2
    seeds = np.random.default_rng([5, 3]).integers(0, 2**31, size=4)
    theirs = []
    for start, seed in zip(starts, seeds):
        sampleset = TabuSampler().sample(bqm, initial_states=(start[None, :], range(16)), seed=int(seed),
                                         num_restarts=1, coefficient_z_first=20, lower_bound_z=300)
        theirs.append(problem.energy(2 * np.array([sampleset.first.sample[v] for v in range(16)]) - 1))
    assert ours.info["read_energies"] == pytest.approx(theirs)


def test_tabu_qubo_is_the_binary_form():
    """xᵀBx = E(2x − 1) − E(−1) for every x (brute force), dense and sparse."""
    import itertools

    import scipy.sparse

    from solvers.problem import IsingProblem
    from solvers.tabu import tabu_qubo

    problem = random_problem(7, seed=2)
    problem = IsingProblem(problem.Q, np.linspace(-1.0, 1.0, 7), 0.5)
    for each in (problem, IsingProblem(scipy.sparse.csr_matrix(problem.Q), problem.h, 0.5)):
        B = tabu_qubo(each)
        assert np.allclose(B, B.T)
        base = problem.energy(-np.ones(7))
        for bits in itertools.product((0, 1), repeat=7):
            x = np.array(bits, dtype=float)
            assert x @ B @ x == pytest.approx(problem.energy(2 * x - 1) - base, abs=1e-9)


def test_time_limit_spent_on_the_bqm_returns_a_timeout(monkeypatch):
    from solvers.base import Deadline
    from solvers.neal import NealSolver

    monkeypatch.setattr(Deadline, "clock", staticmethod(SteppingClock(10.0)))
    result = NealSolver(num_reads=5, num_sweeps=10).solve(random_problem(6, seed=1), time_limit=5.0, seed=0)
    assert result.status == "timeout" and result.info["reads_done"] == 0 and "were built" in result.info["reason"]


def test_memory_beyond_the_machine_is_a_skip(monkeypatch):
    import solvers.memory
    from solvers.neal import NealSolver

    monkeypatch.setattr(solvers.memory, "available_bytes", lambda: 10_000)
    skipped, reason = NealSolver().skip(random_problem(40, seed=1))
    assert skipped and "neal on 40 spins" in reason and "needs" in reason


def test_reads_that_fit_is_a_safe_bound():
    from solvers.dimod_sampling import _reads_that_fit

    assert _reads_that_fit([(1, 2.0)], 10.0) == 5  # all charged to the reads
    assert _reads_that_fit([(1, 1.01), (2, 1.02)], 10.0) == 19  # a line would say 0.01 s per read: 900
    assert _reads_that_fit([(1, 1.0), (2, 0.9), (10, 1.5)], 3.0) == 20  # noise: the best past ratio
    assert _reads_that_fit([(100, 5.0), (1000, 8.0)], 6.0) == 120  # a call of 1 000 reads does not fit: 100 do
    assert _reads_that_fit([(100, 5.0)], 4.0) == 0  # nothing known to fit


def test_chunks_never_outgrow_the_safe_bound(monkeypatch):
    """With a sampler whose every call costs 1 s of setup plus 0.01 s per read (a fake clock),
    no call may be expected to end after the limit by the past calls' seconds per read."""
    import dimod

    from solvers.base import Deadline
    from solvers.steepest_descent import SteepestDescentSolver

    clock = SteppingClock(0.0)
    monkeypatch.setattr(Deadline, "clock", staticmethod(clock))
    real = SteepestDescentSolver()._sampler()
    sizes = []

    class Timed(dimod.Sampler):
        parameters = {"initial_states": [], "num_reads": [], "large_sparse_opt": []}
        properties = {}

        def sample(self, bqm, num_reads=1, **kwargs):
            sizes.append(num_reads)
            clock.now += 1.0 + 0.01 * num_reads
            ends.append(clock.now)
            return real.sample(bqm, num_reads=num_reads, **kwargs)

    ends = []
    monkeypatch.setattr(SteepestDescentSolver, "_sampler", lambda self: Timed())
    monkeypatch.setattr(SteepestDescentSolver, "prior_cost", lambda self, problem: (0.0, 1.0))  # 1 s per read
    monkeypatch.setattr(SteepestDescentSolver, "skip_time_limit", lambda self, problem, limit: (False, ""))
    result = SteepestDescentSolver(num_reads=10**4).solve(random_problem(8, seed=0), time_limit=20.0, seed=0)
    assert sizes[0] == 10  # the prior: as many reads as fit in half the limit
    assert sum(sizes) == result.info["reads_done"] and result.status == "timeout"
    assert max(ends) <= 20.0  # no call ends after the limit
    assert result.info["reads_done"] > 1000 and sizes[:3] == sorted(sizes[:3])  # calls grow as the setup amortises

def test_steepest_descent_does_not_start_a_read_that_cannot_fit(monkeypatch):
    from solvers.steepest_descent import SteepestDescentSolver

    from solvers.base import SolverSkipped

    monkeypatch.setattr(SteepestDescentSolver, "prior_cost", lambda self, problem: (1e9, 1e9))
    with pytest.raises(SolverSkipped, match="one read"):  # declined up front, a priori
        SteepestDescentSolver(num_reads=5).solve(random_problem(10, seed=2), time_limit=30.0, seed=0)
    monkeypatch.setattr(SteepestDescentSolver, "skip_time_limit", lambda self, problem, limit: (False, ""))
    result = SteepestDescentSolver(num_reads=5).solve(random_problem(10, seed=2), time_limit=30.0, seed=0)
    assert result.status == "timeout" and result.info["reads_done"] == 0  # and again before the first call
    assert "before one read" in result.info["reason"]


def test_tabu_time_limit_keeps_the_untimed_reads(monkeypatch):
    from solvers.base import Deadline
    from solvers.tabu import TabuSolver

    problem = random_problem(30, seed=4)
    solver = TabuSolver(num_reads=12, num_restarts=1, coefficient_z_first=50, lower_bound_z=500)
    untimed = solver.solve(problem, seed=2)
    assert len(set(untimed.info["read_energies"])) >= 1 and untimed.info["reads_done"] == 12
    monkeypatch.setattr(Deadline, "clock", staticmethod(SteppingClock(0.25)))
    timed = solver.solve(problem, time_limit=4.0, seed=2)
    done = timed.info["reads_done"]
    assert timed.status == "timeout" and 1 <= done < 12
    assert timed.info["read_energies"] == untimed.info["read_energies"][:done]


def test_tabu_builds_its_qubo_once_per_solve(monkeypatch):
    import solvers.tabu
    from solvers.tabu import TabuSolver

    calls = []
    original = solvers.tabu.tabu_qubo

    def counting(problem):
        calls.append(1)
        return original(problem)

    monkeypatch.setattr(solvers.tabu, "tabu_qubo", counting)
    TabuSolver(num_reads=5, num_restarts=1, lower_bound_z=200).solve(random_problem(12, seed=1), seed=0)
    assert len(calls) == 1


def test_preset_starts_skip_the_energy_of_every_start(monkeypatch):
    import dimod

    from solvers.steepest_descent import SteepestDescentSolver

    problem = random_problem(25, seed=3)
    expected = SteepestDescentSolver(num_reads=30).solve(problem, seed=1)

    def refuse(*args, **kwargs):
        raise AssertionError("initial states evaluated")

    monkeypatch.setattr(dimod.SampleSet, "from_samples_bqm", staticmethod(refuse))
    result = SteepestDescentSolver(num_reads=30).solve(problem, seed=1)
    assert result.info["read_energies"] == expected.info["read_energies"]


def test_setup_that_cannot_fit_is_a_time_limit_skip(monkeypatch):
    """A-priori costs decide (no clock): the BQM build, the conversion and one read."""
    import solvers.dimod_sampling as sampling
    from solvers.base import SolverSkipped
    from solvers.harness import checked_solve
    from solvers.neal import NealSolver

    problem = random_problem(100, seed=0)  # 4 950 couplings, 10⁴ dense entries
    neal, tabu, descent = NealSolver(), TabuSolver(), SteepestDescentSolver()
    for solver in (neal, tabu, descent):
        assert solver.skip_time_limit(problem, 10.0) == (False, "")
    assert tabu.skip_time_limit(problem, 1e-4)[0] and descent.skip_time_limit(problem, 1e-4)[0]
    import solvers.neal as neal_module

    import solvers.tabu as tabu_module

    monkeypatch.setattr(tabu_module, "TABU_QUBO_RATE", 1e3)  # 10 s for tabu's dense QUBO (it builds no BQM)
    skipped, reason = tabu.skip_time_limit(problem, 5.0)
    assert skipped and "model build (~10 s)" in reason and "time limit of 5 s" in reason
    assert not tabu.skip_time_limit(problem, 20.0)[0]
    monkeypatch.setattr(sampling, "BQM_BUILD_RATE", 1e3)  # 10 s for this BQM
    monkeypatch.setattr(neal_module, "COUPLING_BUILD_RATE", 495.0)  # neal builds no BQM: 10 s for its vectors
    assert neal.skip_time_limit(problem, 5.0)[0] and not neal.skip_time_limit(problem, 20.0)[0]
    result = checked_solve(neal, problem, time_limit=5.0, seed=0)
    assert result.status == "skipped" and "model build" in result.info["reason"]
    with pytest.raises(SolverSkipped, match="model build"):
        neal.solve(problem, time_limit=5.0, seed=0)
    assert neal.solve(problem, seed=0).status == "ok"  # no time limit: no such skip
    monkeypatch.setattr(sampling, "BQM_BUILD_RATE", 1e7)
    monkeypatch.setattr(sampling, "SAMPLER_CONVERSION_RATE", 1e3)  # 4.95 s
    assert descent.skip_time_limit(problem, 4.0)[0] and not descent.skip_time_limit(problem, 6.0)[0]


def test_neal_first_read_cost_uses_the_capped_sweeps():
    from solvers.neal import HOT_UPDATE_RATE, NealSolver

    problem = random_problem(100, seed=0)
    solver = NealSolver(num_sweeps=1000)
    assert solver.first_read_seconds(problem, 1e-3) == pytest.approx(10 * 4950 / HOT_UPDATE_RATE)  # 10 sweeps floor
    assert solver.first_read_seconds(problem, 1e3) == pytest.approx(1000 * 4950 / HOT_UPDATE_RATE)
