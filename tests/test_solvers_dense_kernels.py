"""neal's numba engine (solvers._dense_kernels.py) against a slow, obvious reference that replays
the same random stream, and the engine inside the solver."""

import math

import numpy as np
import pytest

from solvers.testing import enumerate_minimum as brute_force, random_problem
from solvers._dense_kernels import anneal_dense, descend_dense, splitmix64
from solvers.neal import NealSolver
from solvers.problem import IsingProblem

MASK = (1 << 64) - 1


def reference_splitmix64(state: int) -> tuple[int, int]:
    state = (state + 0x9E3779B97F4A7C15) & MASK
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return state, z ^ (z >> 31)


def reference_anneal(Q, h, spins, betas, seed):
    """Metropolis sweeps in spin order, every ΔE from the energy itself (no local fields)."""
    s = np.array(spins, dtype=np.float64)

    def energy(x):
        return float(x @ Q @ x + h @ x)

    state, accepted = seed, 0
    for beta in betas:
        for i in range(len(s)):
            flipped = s.copy()
            flipped[i] = -flipped[i]
            delta = energy(flipped) - energy(s)
            state, bits = reference_splitmix64(state)
            u = (bits >> 11) / 2.0**53
            if delta <= 0.0 or u < math.exp(-beta * delta):
                s, accepted = flipped, accepted + 1
    return s.astype(np.int8), accepted


def test_splitmix64_matches_its_reference():
    state = 12345
    numba_state = np.uint64(state)
    for _ in range(5):
        state, out = reference_splitmix64(state)
        numba_state, numba_out = splitmix64(np.uint64(numba_state))
        assert (int(numba_state), int(numba_out)) == (state, out)
    assert int(splitmix64(np.uint64(0))[1]) == 0xE220A8397B1DCDAF  # the published first output for seed 0


@pytest.mark.parametrize("n, seed", [(1, 0), (2, 1), (5, 2), (7, 3)])
def test_anneal_dense_matches_the_reference(n, seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    Q = (A + A.T) / 2
    h = rng.normal(size=n) if seed % 2 else np.zeros(n)
    start = (2 * rng.integers(0, 2, size=n) - 1).astype(np.int8)
    betas = np.geomspace(0.1, 3.0, 12)
    expected, accepted = reference_anneal(Q, h, start, betas, 99 + seed)
    spins = start.copy()
    assert anneal_dense(Q, h, spins, betas, np.uint64(99 + seed)) == accepted
    assert np.array_equal(spins, expected)


def test_numba_engine_finds_small_optima_and_repeats_for_a_seed():
    problem = random_problem(10, seed=6)
    problem = IsingProblem(problem.Q, np.linspace(-0.5, 0.5, 10))
    solver = NealSolver(num_reads=20, num_sweeps=200, engine="numba")
    first, second = solver.solve(problem, seed=3), solver.solve(problem, seed=3)
    assert first.info["path"] == "numba" and first.info["reads_done"] == 20
    assert first.info["read_energies"] == second.info["read_energies"]
    assert first.energy == pytest.approx(brute_force(problem)[0])
    assert first.info["read_energies"] != solver.solve(problem, seed=4).info["read_energies"]


def test_auto_engine_picks_numba_for_large_dense_problems_only():
    import scipy.sparse

    small, large = random_problem(20, seed=0), IsingProblem(np.zeros((1500, 1500)))
    assert not NealSolver().uses_numba(small) and NealSolver().uses_numba(large)  # 1 124 250 couplings
    assert not NealSolver().uses_numba(IsingProblem(scipy.sparse.csr_matrix(np.eye(1500))))
    assert NealSolver(engine="numba").uses_numba(small) and not NealSolver(engine="dwave").uses_numba(large)
    assert NealSolver(engine="numba").skip(IsingProblem(scipy.sparse.csr_matrix(np.eye(3))))[0]


def reference_descent(Q, h, spins):
    """Flip the spin whose flip lowers E most (lowest index among equals) until none does."""
    s = np.array(spins, dtype=np.float64)
    energy = lambda x: float(x @ Q @ x + h @ x)  # noqa: E731
    flips = 0
    while True:
        deltas = []
        for i in range(len(s)):
            flipped = s.copy()
            flipped[i] = -flipped[i]
            deltas.append(energy(flipped) - energy(s))
        best = int(np.argmin(deltas))
        if deltas[best] >= -1e-12:
            return s.astype(np.int8), flips
        s[best] = -s[best]
        flips += 1


@pytest.mark.parametrize("n, seed", [(1, 0), (3, 1), (6, 2), (9, 3)])
def test_descend_dense_matches_the_reference(n, seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    Q, h = (A + A.T) / 2, rng.normal(size=n)
    start = (2 * rng.integers(0, 2, size=n) - 1).astype(np.int8)
    expected, flips = reference_descent(Q, h, start)
    spins = start.copy()
    assert descend_dense(Q, h, spins) == flips
    assert np.array_equal(spins, expected)


def test_steepest_descent_engines_reach_the_same_minima():
    """The same starts descend to the same local minima through dwave-samplers and the kernel."""
    from solvers.steepest_descent import SteepestDescentSolver

    problem = random_problem(30, seed=5)
    dwave = SteepestDescentSolver(num_reads=15, engine="dwave").solve(problem, seed=7)
    numba = SteepestDescentSolver(num_reads=15, engine="numba").solve(problem, seed=7)
    assert numba.info["path"] == "numba" and numba.info["reads_done"] == 15
    assert numba.info["read_energies"] == pytest.approx(dwave.info["read_energies"])
