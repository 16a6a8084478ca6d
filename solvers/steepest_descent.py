"""dwave-samplers' ``SteepestDescentSolver`` as a solver: greedy descents from seeded random starts."""

from __future__ import annotations

from solvers.params import check_bool, check_int
from solvers.dimod_sampling import PresetStartsMixin, SamplerSolver, random_states, sample_in_chunks

__all__ = ["SteepestDescentSolver", "DESCENT_UPDATE_RATE"]


#: Updates per second of a steepest descent from a random start, counting n flips of O(n +
#: degree) each: a read took 6 ms at n = 990 dense (load 4.5) against the 20 ms this predicts.
DESCENT_UPDATE_RATE = 1e8


class SteepestDescentSolver(SamplerSolver):
    """dwave-samplers' ``SteepestDescentSolver``: greedy descent from random starts.

    The starts are drawn from the seed up front (descent itself is deterministic), so the reads
    are the same whatever the time limit's chunking.

    Parameters
    ----------
    num_reads : int
        Random starting states, each descended to a local minimum.
    large_sparse_opt : bool
        The sampler's optimisation for large sparse problems.
    """

    name = "steepest-descent"
    requires = ("dwave.samplers",)

    def __init__(self, *, num_reads: int = 100, large_sparse_opt: bool = False):
        self.num_reads = check_int(self.name, "num_reads", num_reads, minimum=1)
        self.large_sparse_opt = check_bool(self.name, "large_sparse_opt", large_sparse_opt)

    def _sampler(self):
        from dwave.samplers import SteepestDescentSolver as Sampler

        class _Sampler(PresetStartsMixin, Sampler):
            pass

        return _Sampler()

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
        states = random_states(seed, self.num_reads, problem.n)
        return sample_in_chunks(sampler, bqm, n=problem.n, num_reads=self.num_reads, deadline=deadline, seed=seed,
                                seed_parameter=None, initial_states=states, prior_cost=self.prior_cost(problem),
                                **self._sample_kwargs(problem, deadline))


# --------------------------------------------------------------------------- solver -> sampler
