"""dwave-samplers' ``SteepestDescentSolver`` as a solver: greedy descents from seeded random starts."""

from __future__ import annotations

import itertools

import numpy as np

from solvers._dense_kernels import descend_dense
from solvers.params import check_bool, check_choice, check_int
from solvers.dimod_sampling import NumbaEngineMixin, PresetStartsMixin, SamplerSolver, random_states, sample_in_chunks

__all__ = ["SteepestDescentSolver", "DESCENT_UPDATE_RATE"]


#: Updates per second of a steepest descent from a random start, counting n flips of O(n +
#: degree) each: a read took 6 ms at n = 990 dense (load 4.5) against the 20 ms this predicts.
DESCENT_UPDATE_RATE = 1e8

#: Stored couplings from which ``engine="by-size"`` descends a dense Q with the numba kernel
#: (:func:`solvers._dense_kernels.descend_dense`): the BQM build and the sampler's conversion of
#: 10⁶ couplings take ~1 s a priori (at n = 10⁴ dense, 10 s and 50 s).
NUMBA_MIN_COUPLINGS = 10**6


class SteepestDescentSolver(NumbaEngineMixin, SamplerSolver):
    """dwave-samplers' ``SteepestDescentSolver``: greedy descent from random starts.

    The starts are drawn from the seed up front (descent itself is deterministic), so the reads
    are the same whatever the time limit's chunking. On a time budget, rounds of ``num_reads``
    descents (fresh starts each round) go on until the time limit.

    Parameters
    ----------
    num_reads : int
        Random starting states, each descended to a local minimum.
    large_sparse_opt : bool
        The sampler's optimisation for large sparse problems.
    engine : {"by-size", "dwave", "numba"}
        ``dwave``: dwave-samplers' sampler (a BQM, converted at each call); ``numba``: our kernel on
        the dense Q, from the same starts (the same local minima, up to ties), no set-up but each
        read's local fields; ``auto``: numba for dense problems from :data:`NUMBA_MIN_COUPLINGS`
        couplings. ``info["path"]`` says which ran.
    """

    name = "steepest-descent"
    requires = ("dwave.samplers",)
    supports_time_budget = True
    numba_min_couplings = NUMBA_MIN_COUPLINGS

    def __init__(self, *, num_reads: int = 100, large_sparse_opt: bool = False, engine: str = "by-size"):
        self.engine = check_choice(self.name, "engine", engine, self.ENGINES)
        self.num_reads = check_int(self.name, "num_reads", num_reads, minimum=1)
        self.large_sparse_opt = check_bool(self.name, "large_sparse_opt", large_sparse_opt)

    def _sampler(self):
        from dwave.samplers import SteepestDescentSolver as Sampler

        class _Sampler(PresetStartsMixin, Sampler):
            pass

        return _Sampler()

    def warm_up(self) -> None:
        descend_dense(*self.warm_up_arrays(), np.ones(2, np.int8))

    def build_seconds(self, problem) -> float:
        return 0.0 if self.uses_numba(problem) else super().build_seconds(problem)

    def setup_seconds(self, problem) -> float:
        return 0.0 if self.uses_numba(problem) else super().setup_seconds(problem)

    def memory_needed(self, problem) -> float:
        return self._sampler_bytes(problem) if self.uses_numba(problem) else super().memory_needed(problem)

    def _solve(self, problem, *, seed, deadline):
        if not self.uses_numba(problem):
            return super()._solve(problem, seed=seed, deadline=deadline)
        Q = np.ascontiguousarray(problem.Q, dtype=np.float64)
        h = np.ascontiguousarray(problem.h, dtype=np.float64)
        setup = deadline.elapsed()
        rows, chunks, energies, done = [], [], [], 0
        for round_number in itertools.count():
            for spins in random_states(seed, self.num_reads, problem.n, round_number):
                if done and deadline.time_limit is not None and deadline.remaining() < (deadline.elapsed() - setup) / done:
                    break  # the next read is not expected to end in time
                spins = spins.copy()
                descend_dense(Q, h, spins)
                rows.append(spins)
                energies.append(problem.energy(spins))  # inside the pacing, as neal's numba reads
                chunks.append((deadline.elapsed(), 1))
                done += 1
            else:
                if deadline.time_budget and not deadline.expired():
                    continue
            break
        samples = np.stack(rows) if rows else np.zeros((0, problem.n), np.int8)
        output = self._reads_output(problem, samples, chunks, setup, energies if rows else None)
        output.info.update(path="numba", setup_seconds=setup)
        return output

    def _sample_kwargs(self, problem, deadline) -> dict:
        return {"large_sparse_opt": self.large_sparse_opt}

    def prior_cost(self, problem) -> tuple[float, float]:
        """A-priori (setup, per-read) seconds: the sampler's model conversion
        (:meth:`setup_seconds`), and a descent of at most ~n flips of O(n + degree) each at
        :data:`DESCENT_UPDATE_RATE`."""
        n, entries = problem.n, max(problem.nnz - problem.n, 0)
        return self.setup_seconds(problem), n * (n + entries / max(n, 1)) / DESCENT_UPDATE_RATE

    def first_read_seconds(self, problem, time_limit: float) -> float:
        return self.prior_cost(problem)[1]

    def _sample(self, sampler, bqm, problem, *, seed, deadline):
        """The reads; on a time budget, rounds of reads until the limit, each round's energies
        computed from the problem inside the limit (descents are cheap: 12 700 reads at n = 250
        in 2 s, whose energies took 0.55 s more at the end)."""
        blocks, chunks, energies = [], [], []
        for round_number in itertools.count():
            states = random_states(seed, self.num_reads, problem.n, round_number)
            samples, round_chunks = sample_in_chunks(
                sampler, bqm, n=problem.n, num_reads=self.num_reads, deadline=deadline, seed=seed,
                seed_parameter=None, initial_states=states, prior_cost=self.prior_cost(problem),
                **self._sample_kwargs(problem, deadline))
            blocks.append(samples)
            chunks += round_chunks
            if not deadline.time_budget:
                return samples, chunks
            energies.append(problem.energies(samples))
            if len(samples) < self.num_reads or deadline.expired():
                break
        return np.concatenate(blocks), chunks, np.concatenate(energies)


# --------------------------------------------------------------------------- solver -> sampler
