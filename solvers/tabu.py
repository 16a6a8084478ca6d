"""dwave-samplers' ``TabuSampler`` as a solver, one read per call with preset, seeded starts."""

from __future__ import annotations

import dimod
import numpy as np

from solvers._params import check_int
from solvers.dimod_sampling import PresetStartsMixin, SamplerSolver, random_states, repeat_samples

__all__ = ["TabuSolver", "TABU_CONVERSION_RATE", "TABU_READ_SETUP_RATE"]


#: Dense entries (n²) per second of TabuSampler's model conversion (a dense QUBO matrix from the
#: BQM, once per solve here): 5.7 s at n = 10⁴ (1.8·10⁷/s), 0.22 s at 3 000 (4·10⁷/s).
TABU_CONVERSION_RATE = 1.5e7

#: Dense entries (n²) per second of the set-up of one tabu read outside its ``timeout`` (the C++
#: search copies the matrix twice, allocates and fills an n × n coefficient matrix; dimod
#: evaluates the start and the result): 16–25 s per read at n = 10⁴ (4–6·10⁶/s; a default
#: read with a 60 s limit ended at 68 s with 10⁷/s here), 0.45 s at 3 000 (2·10⁷/s), load 3–5.
#: After the first read, the largest measured overhead replaces it.
TABU_READ_SETUP_RATE = 5e6


def _tabu_sampler():
    """TabuSampler taking preset starts, with its dense QUBO converted once per model.

    ``TabuSampler._bqm_to_tabu_qubo`` (private) builds an n × n matrix at every call; the solver
    calls once per read, so it is cached for the model of the last call. Should dwave-samplers
    rename it, the override is unused and each call converts again: slower, the same reads.
    """
    from dwave.samplers import TabuSampler

    class _Sampler(PresetStartsMixin, TabuSampler):
        _cache: tuple = (None, None)

        def _bqm_to_tabu_qubo(self, bqm):
            if self._cache[0] is not bqm:
                self._cache = (bqm, TabuSampler._bqm_to_tabu_qubo(bqm))
            return self._cache[1]

    return _Sampler()


class TabuSolver(SamplerSolver):
    """dwave-samplers' ``TabuSampler`` (multistart tabu search) with a deterministic budget.

    Each read is one sampler call (the dense QUBO converted once, :func:`_tabu_sampler`), with
    its start and seed drawn from the solver's seed; each read stops after ``num_restarts``
    restarts (a deterministic amount of work: every simple tabu search stage makes
    max(n·coefficient_z_first, lower_bound_z) variable updates, see dwave-samplers) or, as a
    safety net, after ``timeout`` ms. Under a time limit no read starts that is not expected to
    end in time (the mean of the reads so far), so the reads are the first reads of the untimed
    run; each read's ``timeout`` is its share of the time left after the reads' set-up (n² work
    per read outside the timeout, :data:`TABU_READ_SETUP_RATE` a priori, then as measured).

    Parameters
    ----------
    num_reads : int
        Independent tabu runs.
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

    def __init__(self, *, num_reads: int = 1, num_restarts: int = 10, timeout: int | None = None,
                 tenure: int | None = None, coefficient_z_first: int | None = None, lower_bound_z: int | None = None):
        self.num_reads = check_int(self.name, "num_reads", num_reads, minimum=1)
        self.num_restarts = check_int(self.name, "num_restarts", num_restarts, minimum=0)
        self.timeout = check_int(self.name, "timeout", timeout, minimum=1, allow_none=True)
        self.tenure = check_int(self.name, "tenure", tenure, minimum=0, allow_none=True)
        self.coefficient_z_first = check_int(self.name, "coefficient_z_first", coefficient_z_first, minimum=1,
                                             allow_none=True)
        self.lower_bound_z = check_int(self.name, "lower_bound_z", lower_bound_z, minimum=1, allow_none=True)

    def _sampler(self):
        return _tabu_sampler()

    def _sampler_bytes(self, problem) -> float:
        return super()._sampler_bytes(problem) + 3 * 8.0 * problem.n**2  # its dense QUBO and a copy

    def setup_seconds(self, problem) -> float:
        return float(problem.n) ** 2 / TABU_CONVERSION_RATE

    def read_setup_seconds(self, problem) -> float:
        """A-priori seconds of one read outside its timeout (n² at :data:`TABU_READ_SETUP_RATE`)."""
        return float(problem.n) ** 2 / TABU_READ_SETUP_RATE

    def first_read_seconds(self, problem, time_limit: float) -> float:
        return self.read_setup_seconds(problem) + 1e-3  # the smallest timeout, 1 ms

    def _sample_kwargs(self, problem, deadline) -> dict:
        kwargs = {"num_restarts": self.num_restarts}
        for key in ("coefficient_z_first", "lower_bound_z"):
            if getattr(self, key) is not None:
                kwargs[key] = getattr(self, key)
        if self.tenure is not None:
            kwargs["tenure"] = min(self.tenure, max(problem.n - 1, 0))
        return kwargs

    def _sample(self, sampler, bqm, problem, *, seed, deadline):
        # TabuSampler converts a spin model through dimod's Python-level binary view (3 s per
        # call at n = 1 000 dense); a binary model goes through the compiled path.
        bqm.change_vartype(dimod.BINARY, inplace=True)
        states = (random_states(seed, self.num_reads, problem.n) + 1) // 2  # (reads, n) 0/1
        read_seeds = np.random.default_rng([seed, 3]).integers(0, 2**31, size=self.num_reads)
        kwargs = self._sample_kwargs(problem, deadline)
        blocks, chunks = [], []
        start, overheads = deadline.elapsed(), []  # seconds of each read outside its timeout
        for k in range(self.num_reads):
            timeout = self.timeout
            if deadline.time_limit is not None:
                remaining, left = deadline.remaining(), self.num_reads - k
                if k and remaining < (deadline.elapsed() - start) / k:
                    break  # the next read is not expected to end in time
                overhead = max(overheads) if overheads else self.setup_seconds(problem) + self.read_setup_seconds(problem)
                share = int(1000 * (remaining - left * overhead) / left)
                if k == 0 and share < 1 and remaining < overhead:
                    break
                timeout = max(1, share) if timeout is None else max(1, min(timeout, share))
            read_start = deadline.elapsed()
            sampleset = sampler.sample(bqm, num_reads=1, seed=int(read_seeds[k]), timeout=timeout,
                                       initial_states=(states[k : k + 1], range(problem.n)), **kwargs)
            blocks.append((2 * repeat_samples(sampleset, problem.n) - 1).astype(np.int8))
            chunks.append((deadline.elapsed(), 1))
            used = (timeout or 0) / 1000.0
            overheads.append(max(0.0, chunks[-1][0] - read_start - used))
        samples = np.concatenate(blocks) if blocks else np.zeros((0, problem.n), np.int8)
        return samples, chunks
