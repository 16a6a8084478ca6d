"""dwave-samplers' tabu search as a solver: its compiled ``TabuSearch``, one read per call, fed a
dense QUBO built straight from Q, with preset, seeded starts."""

from __future__ import annotations

import numpy as np

from solvers.params import check_int
from solvers.dimod_sampling import SamplerSolver, random_states
from solvers.memory import require_memory

__all__ = ["TabuSolver", "tabu_qubo", "TABU_QUBO_RATE", "TABU_READ_SETUP_RATE"]

#: Dense entries (n²) per second of the set-up of one tabu read outside its ``timeout`` (the C++
#: search copies the matrix twice, allocates and fills an n × n coefficient matrix; dimod
#: evaluates the start and the result): 16–25 s per read at n = 10⁴ (4–6·10⁶/s; a default
#: read with a 60 s limit ended at 68 s with 10⁷/s here), 0.45 s at 3 000 (2·10⁷/s), load 3–5;
#: ``TabuSearch`` alone, with a 1 ms timeout: 18.4 s at 10⁴, 0.45 s at 3 000 (load 3.9); ~43 s at
#: 10⁴ under load 24, when a 30 s time budget at 5·10⁶/s ended at 55 s. Half the loaded rate of
#: load 3–5, as the other a-priori rates: 40 s at 10⁴, 3.6 s at 3 000.
#: After the first read, the largest measured overhead replaces it.
TABU_READ_SETUP_RATE = 2.5e6


def _tabu_search():
    """dwave-samplers' compiled ``TabuSearch`` (the class ``TabuSampler.sample`` calls once per
    read, after building a BQM and its dense QUBO in Python), or None when it cannot be imported.
    Its arguments: (Q, initial 0/1 state, tenure, timeout ms or −1, num_restarts, seed,
    energy_threshold, coefficient_z_first, coefficient_z_restart, lower_bound_z)."""
    try:
        from dwave.samplers.tabu.tabu_search import TabuSearch
    except ImportError:
        return None
    return TabuSearch


def tabu_qubo(problem) -> np.ndarray:
    """The (n, n) symmetric QUBO matrix B with xᵀBx = E(2x − 1) − E(−1) that ``TabuSearch`` takes.

    s = 2x − 1 turns a pair term 2Q_ij s_i s_j into 8Q_ij x_i x_j − 4Q_ij (x_i + x_j) + const,
    so B_ij = 4Q_ij (i ≠ j) and B_ii = 2h_i − 4 Σ_{j≠i} Q_ij: one n × n array built from Q in
    place of dimod's BQM and ``TabuSampler``'s conversion (3 n² arrays and 12–27 s at n = 10⁴).
    """
    Q = problem.Q.toarray() if problem.is_sparse else problem.Q
    B = np.multiply(Q, 4.0)  # (n, n)
    diagonal = np.diag(Q)
    row_sums = Q.sum(axis=1) - diagonal
    B[np.diag_indices_from(B)] = 2.0 * np.asarray(problem.h, dtype=np.float64) - 4.0 * row_sums
    return B


#: Dense entries (n²) per second of :func:`tabu_qubo` (one scaled copy of Q and its row sums):
#: 9.9 s at n = 10⁴ under load 24 (10⁷/s), 0.2 s at 3 000 under load 17 (4.5·10⁷/s); a priori
#: at the loaded rate.
TABU_QUBO_RATE = 1e7


class TabuSolver(SamplerSolver):
    """dwave-samplers' multistart tabu search (``TabuSearch``, what ``TabuSampler`` runs) with a
    deterministic budget.

    Each read is one ``TabuSearch`` run on the dense QUBO of :func:`tabu_qubo` (built once per
    solve straight from Q: no BQM, no dimod conversion), with its start and seed drawn from the
    solver's seed; each read stops after ``num_restarts`` restarts (a deterministic amount of
    work: every simple tabu search stage makes max(n·coefficient_z_first, lower_bound_z) variable
    updates, see dwave-samplers) or, as a safety net, after ``timeout`` ms. Under a time limit
    no read starts that is not expected to end in time (the mean of the reads so far), so the
    reads are the first reads of the untimed run; each read's ``timeout`` is its share of the
    time left after the reads' set-up (n² work per read outside the timeout,
    :data:`TABU_READ_SETUP_RATE` a priori, then as measured). On a time budget the reads go on
    until the time limit, each with the whole time left (less one read's set-up) as its timeout.

    Parameters
    ----------
    num_reads : int
        Independent tabu runs (the work budget, with ``num_restarts``).
    num_restarts : int
        Restarts per read: the work budget.
    timeout : int, optional
        Safety limit in milliseconds per read; default the time limit split over the reads, or
        none without a time limit. A read that hits it is load-dependent.
    tenure : int, optional
        Tabu tenure; default min(20, n/4).
    coefficient_z_first, lower_bound_z : int, optional
        dwave-samplers' stage lengths: each simple tabu search stage makes
        max(n·coefficient_z_first, lower_bound_z) variable updates (restarts a quarter of that),
        each costing O(n). Defaults 10 000 (25 000 above 500 variables) and 500 000: set them
        smaller for a deterministic budget at n ≥ 10³.
    """

    name = "tabu"
    requires = ("dwave.samplers",)
    reaches_small_optima = True
    supports_time_budget = True

    def __init__(self, *, num_reads: int = 1, num_restarts: int = 10, timeout: int | None = None,
                 tenure: int | None = None, coefficient_z_first: int | None = None, lower_bound_z: int | None = None):
        self.num_reads = check_int(self.name, "num_reads", num_reads, minimum=1)
        self.num_restarts = check_int(self.name, "num_restarts", num_restarts, minimum=0)
        self.timeout = check_int(self.name, "timeout", timeout, minimum=1, allow_none=True)
        self.tenure = check_int(self.name, "tenure", tenure, minimum=0, allow_none=True)
        self.coefficient_z_first = check_int(self.name, "coefficient_z_first", coefficient_z_first, minimum=1,
                                             allow_none=True)
        self.lower_bound_z = check_int(self.name, "lower_bound_z", lower_bound_z, minimum=1, allow_none=True)

    def memory_needed(self, problem) -> float:
        # tabu_qubo's matrix; the compiled entry's copy into nested vectors, the C++ search's copy
        # and its coefficient matrix; the samples
        return 4 * 8.0 * problem.n**2 + self._sampler_bytes(problem)

    def build_seconds(self, problem) -> float:
        return float(problem.n) ** 2 / TABU_QUBO_RATE

    def setup_seconds(self, problem) -> float:
        return 0.0  # no sampler-side conversion: each read's set-up is read_setup_seconds

    def read_setup_seconds(self, problem) -> float:
        """A-priori seconds of one read outside its timeout (n² at :data:`TABU_READ_SETUP_RATE`)."""
        return float(problem.n) ** 2 / TABU_READ_SETUP_RATE

    def first_read_seconds(self, problem, time_limit: float) -> float:
        return self.read_setup_seconds(problem) + 1e-3  # the smallest timeout, 1 ms

    def _solve(self, problem, *, seed, deadline):
        search = _tabu_search()
        require_memory(self.memory_needed(problem), f"tabu on {problem.n} spins (dense QUBO and its copies)")
        qubo = tabu_qubo(problem)  # (n, n)
        build_seconds = deadline.elapsed()
        if deadline.expired():
            return self._built_too_late(problem, build_seconds, "the time limit ended while the QUBO was built")
        samples, chunks = self._reads(search, qubo, problem, seed=seed, deadline=deadline)
        output = self._reads_output(problem, samples, chunks, build_seconds)
        output.info["setup_seconds"] = build_seconds
        return output

    def _starts(self, seed: int, n: int, time_budget: bool):
        """Each read's (0/1 start, seed), in read order; endless on a time budget."""
        if not time_budget:
            states = (random_states(seed, self.num_reads, n) + 1) // 2  # (reads, n) 0/1
            read_seeds = np.random.default_rng([seed, 3]).integers(0, 2**31, size=self.num_reads)
            yield from zip(states, read_seeds)
            return
        rng = np.random.default_rng([seed, 4])
        while True:
            yield rng.integers(0, 2, size=n, dtype=np.int8), int(rng.integers(0, 2**31))

    def _reads(self, search, qubo, problem, *, seed, deadline):
        n = problem.n
        tenure = min(20, n // 4) if self.tenure is None else min(self.tenure, max(n - 1, 0))
        blocks, chunks = [], []
        start, overheads = deadline.elapsed(), []  # seconds of each read outside its timeout
        for k, (state, read_seed) in enumerate(self._starts(seed, n, deadline.time_budget)):
            if not deadline.time_budget and k == self.num_reads:
                break
            timeout = self.timeout
            if deadline.time_limit is not None:
                remaining = deadline.remaining()
                left = 1 if deadline.time_budget else self.num_reads - k
                if k and remaining < (deadline.elapsed() - start) / k and not deadline.time_budget:
                    break  # the next read is not expected to end in time
                overhead = max(overheads) if overheads else self.read_setup_seconds(problem)
                share = int(1000 * (remaining - left * overhead) / left)
                if share < 1 and (k == 0 and remaining < overhead or k and deadline.time_budget):
                    break  # not even a read of 1 ms is expected to fit
                timeout = max(1, share) if timeout is None else max(1, min(timeout, share))
            read_start = deadline.elapsed()
            # TabuSampler draws each read's C++ seed from the read's seed the same way.
            c_seed = int(np.random.default_rng(int(read_seed)).integers(2**32, dtype=np.uint32))
            result = search(qubo, np.asarray(state, dtype=np.intc), tenure, -1 if timeout is None else timeout,
                            self.num_restarts, c_seed, None, self.coefficient_z_first, None, self.lower_bound_z)
            blocks.append((2 * np.asarray(result.bestSolution(), dtype=np.int8) - 1)[None, :])
            chunks.append((deadline.elapsed(), 1))
            used = (timeout or 0) / 1000.0
            overheads.append(max(0.0, chunks[-1][0] - read_start - used))
        samples = np.concatenate(blocks) if blocks else np.zeros((0, n), np.int8)
        return samples, chunks
