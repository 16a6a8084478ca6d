"""neal: parameters, per-read energies, chunked reads under a time limit."""

import numpy as np
import pytest
from fake_clock import SteppingClock

from solvers.testing import enumerate_minimum as brute_force, random_problem
from solvers.base import Deadline
from solvers.neal import NealSolver, default_num_sweeps
from solvers.problem import sparsify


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


def test_time_limit_stops_between_reads_and_keeps_the_untimed_reads(monkeypatch):
    problem = random_problem(40, seed=3, linear=False)
    solver = NealSolver(num_reads=50, num_sweeps=20)
    untimed = solver.solve(problem, seed=7).info["read_energies"]
    monkeypatch.setattr(Deadline, "clock", staticmethod(SteppingClock(0.125)))  # exact binary steps
    result = solver.solve(problem, time_limit=1.0, seed=7)
    assert result.status == "timeout"
    done = result.info["reads_done"]
    assert 1 <= done < 50 and result.info["chunks"] == 1  # one sampler call (50 reads), interrupted
    assert len(result.info["read_energies"]) == done
    assert result.info["read_energies"] == untimed[:done]  # the limit shortens, never changes, the reads
    monkeypatch.setattr(Deadline, "clock", staticmethod(SteppingClock(0.125)))
    again = solver.solve(problem, time_limit=1.0, seed=7)
    assert again.info["reads_done"] == done  # same clock readings, same stop


def test_default_sweeps_scale_with_the_couplings():
    assert default_num_sweeps(1000) == 1000
    assert default_num_sweeps(2_000 * 1_999 // 2) == 1000
    assert default_num_sweeps(10_000 * 9_999 // 2) == 40
    assert default_num_sweeps(20_000 * 19_999 // 2) == 10
    assert default_num_sweeps(10**12) == 10
    big = sparsify(random_problem(60, seed=0), 0.0)  # 1 770 couplings
    assert NealSolver(max_sweep_work=None).sweeps_for(big, time_limit=5e-3) == 28  # 5e4 updates / 1 770
    assert NealSolver().sweeps_for(big, time_limit=None) == 1000
    assert default_num_sweeps(10**12, 5) == 5 and default_num_sweeps(10**12, 3000, None) == 3000
    assert NealSolver().sweeps_for(random_problem(30, seed=0)) == 1000
    assert NealSolver(num_sweeps=7).sweeps_for(random_problem(30, seed=0)) == 7
    assert NealSolver(max_sweep_work=300).sweeps_for(random_problem(30, seed=0)) == 10  # 435 couplings
    result = NealSolver(num_reads=2, max_sweep_work=4350).solve(random_problem(30, seed=0), seed=0)
    assert result.info["num_sweeps"] == 10


def test_default_beta_range_is_neals_rule():
    from dwave.samplers.sa.sampler import _default_ising_beta_range

    from solvers.formats import problem_to_bqm
    from solvers.neal import default_beta_range

    for problem in (random_problem(30, seed=1), random_problem(20, seed=2, kind="integer"),
                    sparsify(random_problem(25, seed=3), 0.8), random_problem(10, seed=4, kind="sparse", linear=False)):
        bqm = problem_to_bqm(problem)
        assert default_beta_range(problem) == pytest.approx(_default_ising_beta_range(bqm.linear, bqm.quadratic),
                                                            rel=1e-12)


def test_huge_parameter_is_named():
    with pytest.raises(ValueError, match="num_sweeps must be ≤ 2147483647"):
        NealSolver(num_sweeps=99999999999999999999)


def test_sparse_problem_is_accepted_and_exact_at_small_n():
    problem = sparsify(random_problem(12, seed=5), 0.5)
    assert problem.is_sparse
    result = NealSolver(num_reads=30, num_sweeps=200).solve(problem, seed=1)
    assert result.energy == pytest.approx(brute_force(problem)[0])


def test_different_seeds_differ():
    problem = random_problem(60, seed=4)
    a = NealSolver(num_reads=5, num_sweeps=20).solve(problem, seed=1).info["read_energies"]
    b = NealSolver(num_reads=5, num_sweeps=20).solve(problem, seed=2).info["read_energies"]
    assert a != b


def test_reads_per_call_depends_on_reads_and_n_only(monkeypatch):
    from solvers import neal as neal_module
    from solvers.neal import reads_per_call

    assert reads_per_call(10_000, 1_000) == [10_000]  # one call up to 2^26 / n reads
    assert reads_per_call(10**6, 1_000) == [67_108] * 14 + [10**6 - 14 * 67_108]
    assert sum(reads_per_call(12_345, 20_000)) == 12_345 and max(reads_per_call(12_345, 20_000)) == 3_355
    monkeypatch.setattr(neal_module, "STATE_BYTES_PER_CALL", 400)
    assert reads_per_call(23, 40) == [10, 10, 3]


def test_time_limit_between_calls_keeps_the_untimed_reads(monkeypatch):
    from solvers import neal as neal_module

    monkeypatch.setattr(neal_module, "STATE_BYTES_PER_CALL", 40 * 7)  # 7 reads per call at n = 40
    problem = random_problem(40, seed=3, linear=False)
    solver = NealSolver(num_reads=30, num_sweeps=20)
    untimed = solver.solve(problem, seed=5)
    assert untimed.info["chunks"] == 5 and untimed.info["reads_done"] == 30
    assert len(set(untimed.info["read_energies"])) > 10  # the calls' seeds differ
    monkeypatch.setattr(Deadline, "clock", staticmethod(SteppingClock(0.125)))
    result = solver.solve(problem, time_limit=3.0, seed=5)
    done = result.info["reads_done"]
    assert result.status == "timeout" and 7 < done < 30 and result.info["chunks"] >= 2
    assert result.info["read_energies"] == untimed.info["read_energies"][:done]
    assert [t for t, _ in result.trace] == sorted(t for t, _ in result.trace)


def test_initial_states_are_not_evaluated(monkeypatch):
    """dimod evaluates every initial state's energy in parse_initial_states (one sweep's cost per
    read before the first read, 14 s for 10⁴ reads at n = 1 000): the solver's sampler must not."""
    import dimod

    def refuse(*args, **kwargs):
        raise AssertionError("initial states evaluated")

    problem = random_problem(30, seed=6)
    expected = NealSolver(num_reads=40, num_sweeps=50).solve(problem, seed=2)
    monkeypatch.setattr(dimod.SampleSet, "from_samples_bqm", staticmethod(refuse))
    monkeypatch.setattr(dimod.BinaryQuadraticModel, "energies", refuse)
    result = NealSolver(num_reads=40, num_sweeps=50).solve(problem, seed=2)
    assert result.info["read_energies"] == expected.info["read_energies"]


def test_preset_start_sampler_anneals_from_the_given_states():
    import neal as neal_package

    from solvers.formats import problem_to_bqm
    from solvers.neal import _PresetStartSampler, call_seeds

    problem = random_problem(30, seed=7)
    bqm = problem_to_bqm(problem)
    _, rng = call_seeds(9, 0)
    states = (2 * rng.integers(0, 2, size=(5, 30), dtype=np.int8) - 1).astype(np.int8)
    sampler = _PresetStartSampler()
    assert isinstance(sampler, neal_package.SimulatedAnnealingSampler)
    parsed = sampler.parse_initial_states(bqm, initial_states=(states, range(30)), num_reads=5, seed=1)
    assert np.array_equal(parsed.initial_states.record.sample, states) and parsed.num_reads == 5
    cold = {"num_sweeps": 1, "beta_range": [1e3, 1e3], "seed": 1}  # one sweep: the start shows through
    a = sampler.sample(bqm, num_reads=5, initial_states=(states, range(30)), **cold).record.sample
    b = sampler.sample(bqm, num_reads=5, initial_states=(-states, range(30)), **cold).record.sample
    assert not np.array_equal(a, b)
    with pytest.raises(ValueError, match="one initial state per read"):
        sampler.parse_initial_states(bqm, initial_states=(states, range(30)), num_reads=4)


@pytest.mark.parametrize("sparse", [False, True])
def test_compiled_path_makes_the_sampler_paths_reads(monkeypatch, sparse):
    """The compiled annealer on coupling_vectors (no BQM) and neal's sampler on the BQM: the
    same states, seeds and schedule, so the same reads."""
    from solvers import neal as neal_module

    problem = random_problem(40, seed=11)
    if sparse:
        problem = sparsify(problem, 0.5)
    solver = NealSolver(num_reads=25, num_sweeps=60)
    compiled = solver.solve(problem, seed=4)
    assert compiled.info["path"] == "compiled"
    monkeypatch.setattr(neal_module, "_compiled_annealer", lambda: None)
    through_sampler = solver.solve(problem, seed=4)
    assert "path" not in through_sampler.info
    assert compiled.info["read_energies"] == pytest.approx(through_sampler.info["read_energies"], abs=1e-9)
    assert np.array_equal(compiled.spins, through_sampler.spins)


def test_coupling_vectors_are_the_upper_ising_couplings():
    from solvers.neal import coupling_vectors

    problem = random_problem(9, seed=12)
    h, rows, cols, weights = coupling_vectors(problem)
    J = np.zeros((9, 9))
    J[np.array(rows), np.array(cols)] = np.array(weights)
    assert np.all(np.array(rows) < np.array(cols)) and np.allclose(np.array(h), problem.h)
    assert np.allclose(J, 2.0 * np.triu(problem.Q, 1))
    s = np.random.default_rng(0).choice([-1.0, 1.0], size=9)
    ising = s @ J @ s + np.array(h) @ s + problem.offset + problem.trace()
    assert ising == pytest.approx(problem.energy(s.astype(np.int8)))


def test_beta_schedule_is_neals_geometric_default():
    from solvers.neal import beta_schedule

    assert np.allclose(beta_schedule((0.1, 10.0), 3), [0.1, 1.0, 10.0])
    assert beta_schedule((0.1, 10.0), 1).tolist() == [10.0]
