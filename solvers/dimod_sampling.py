"""Solvers that call a dimod sampler: the shared base and the chunked, time-limited sampling.

:class:`SamplerSolver` is the base of the solvers that call a dimod sampler (neal, tabu, steepest
descent, any sampler through :class:`~solvers.dimod_solver.DimodSolver`): it converts the problem
to a spin BQM once (inside the time limit), runs the reads (in chunks for samplers without a time
limit of their own: :func:`sample_in_chunks`), and recomputes every read's energy from the
problem. The a-priori rates here let a solver decline a time limit it cannot keep
(``skip_time_limit``) before anything uninterruptible starts.
"""

from __future__ import annotations

import math

import dimod
import numpy as np

from solvers.base import Deadline, Solver, SolverOutput
from solvers.formats import bqm_bytes, problem_to_bqm
from solvers.harness import canonical_minimizer
from solvers.memory import InsufficientMemory, require_memory
from solvers.problem import IsingProblem

__all__ = ["sample_in_chunks", "PresetStartsMixin", "bqm_build_seconds", "num_couplings", "BQM_BUILD_RATE", "SAMPLER_CONVERSION_RATE", "SamplerSolver", "repeat_samples", "random_states", "NumbaEngineMixin"]


def _ordered_samples(sampleset, n: int) -> np.ndarray:
    """(m, n) int8 samples with columns in variable order 0..n−1."""
    variables = sampleset.variables  # dimod Variables: index() is a hash look-up (a list's is O(n))
    columns = np.fromiter((variables.index(v) for v in range(n)), dtype=np.int64, count=n)
    if np.array_equal(columns, np.arange(n)):
        return np.asarray(sampleset.record.sample, dtype=np.int8)
    return np.asarray(sampleset.record.sample[:, columns], dtype=np.int8)


def repeat_samples(sampleset, n: int) -> np.ndarray:
    """Samples with each row repeated by its ``num_occurrences`` (one row per read)."""
    samples = _ordered_samples(sampleset, n)
    occurrences = np.asarray(sampleset.record.num_occurrences, dtype=np.int64)
    return np.repeat(samples, occurrences, axis=0) if np.any(occurrences != 1) else samples


#: Dense entries (n²) per second of the BQM build (:func:`solvers.formats.problem_to_bqm`: an
#: n × n copy, then dimod's ``add_quadratic_from_dense``, which no time limit can interrupt):
#: 10⁸ entries took 6.5 s at load 4.6 on the development machine, 16–21 s on a busier one.
BQM_BUILD_RATE = 1e7

#: Couplings (pairs i < j) per second of a dwave-samplers sampler's model conversion at each
#: call (its Cython entry copies the numpy vectors element by element into C++ vectors and
#: builds adjacency lists, outside any interrupt): neal took 45 s for 5·10⁷ couplings (n = 10⁴
#: dense, load 4.6; 1.1·10⁶/s) and 2.4 s for 4.5·10⁶ (n = 3 000; 1.9·10⁶/s).
SAMPLER_CONVERSION_RATE = 1e6


def bqm_build_seconds(problem: IsingProblem) -> float:
    """A-priori seconds to build the BQM of ``problem`` (n² dense entries, or the stored ones,
    at :data:`BQM_BUILD_RATE`)."""
    entries = float(problem.nnz) if problem.is_sparse else float(problem.n) ** 2
    return entries / BQM_BUILD_RATE


def num_couplings(problem: IsingProblem) -> int:
    """Stored off-diagonal pairs i < j (dense: n(n−1)/2)."""
    return max(problem.nnz - problem.n, 0) // 2


class PresetStartsMixin:
    """A dimod ``Initialized`` sampler that takes the given initial states as they are.

    dimod's ``parse_initial_states`` wraps the states in a SampleSet built with
    ``from_samples_bqm``, which evaluates every state's energy — num_reads × couplings
    operations before the first read, unused by the annealer or the descent and outside any
    interrupt (14 s for 10⁴ reads at n = 1 000 dense). Mixed in before the sampler class, this
    takes one state per read, in the model's vartype, and skips the energies.
    """

    def parse_initial_states(self, bqm, initial_states=None, initial_states_generator="random", num_reads=None,
                             seed=None, copy_always=False):
        from dimod.core.initialized import ParsedInputs

        if initial_states is None:
            raise ValueError(f"{type(self).__name__} takes one initial state per read (none given)")
        states, variables = initial_states
        states = np.asarray(states, dtype=np.int8)
        if num_reads is None:
            num_reads = len(states)
        if num_reads != len(states) or states.ndim != 2 or states.shape[1] != len(bqm):
            raise ValueError(f"{type(self).__name__} takes one initial state per read, of every variable")
        sampleset = dimod.SampleSet.from_samples((states, variables), bqm.vartype, energy=np.zeros(len(states)))
        return ParsedInputs(sampleset, "none", num_reads, seed)


def _reads_that_fit(calls, seconds: float) -> int:
    """The most reads one more call can make in ``seconds`` by a safe bound on past calls.

    A call's time is setup + reads × per-read with both ≥ 0 (and no less for more reads), so a
    past call of k_j reads in t_j seconds bounds a call of k reads by t_j · max(1, k / k_j): the
    bound charges the setup to the reads, which a line fitted through noisy calls (1 and 2
    reads, setup ±50 %) cannot promise — such a fit once predicted 0.45 ms per read and started
    5 400 reads of 7 ms in a 5 s limit. 0 when no call fits.

    Parameters
    ----------
    calls : list of (int, float)
        (reads, seconds) of each past call.
    """
    fits = [int(seconds * reads / elapsed) if elapsed > 0 else 2**62 for reads, elapsed in calls if elapsed <= seconds]
    return max(fits, default=0)


def sample_in_chunks(sampler, bqm, *, n: int, num_reads: int | None, deadline: Deadline, seed: int,
                     seed_parameter: str | None = "seed", initial_states=None, prior_cost=None, **sample_kwargs):
    """Call ``sampler.sample(bqm, ...)`` in chunks of reads until done or out of time.

    Without a time limit all reads go in one call. With one, the first call makes one read, or
    as many as the a-priori ``prior_cost`` fits in half the time left; each later call makes as
    many reads as fit in 3/4 of the time left by a safe bound on the past calls
    (:func:`_reads_that_fit`: their seconds per read, setup included), so no call is expected to
    overrun even when the sampler's per-call model conversion costs as much as many reads; no
    call starts when one read is not expected to fit.

    Which reads come out does not depend on the chunking (so not on the machine's load) when
    every read's randomness is fixed in advance: pass ``initial_states`` for samplers whose only
    randomness is the start (steepest descent; neal and tabu make one call for all reads, see
    their classes). Otherwise each call gets its own seed, drawn from
    ``numpy.random.default_rng(seed)``, and a time limit can change the reads.

    Parameters
    ----------
    sampler : dimod.Sampler
    bqm : dimod.BinaryQuadraticModel
        Spin-valued, variables 0..n−1.
    num_reads : int or None
        None for samplers without ``num_reads``: then one call, whatever the time limit.
    seed_parameter : str or None
        Name of the sampler's seed keyword, None if it has none.
    initial_states : (num_reads, n) int8, optional
        Start of each read, sliced per call.
    prior_cost : (float, float), optional
        An a-priori (setup seconds, seconds per read): when all reads are expected to take at
        most 3/4 of the remaining time by it, they go in one call, without a probe; when not
        even one read is, no call starts.

    Returns
    -------
    samples : (m, n) int8
        One row per read, in read order.
    chunks : list of (float, int)
        (seconds since start at the end of the call, reads in the call).
    """
    rng = np.random.default_rng(seed)
    chunks: list[tuple[float, int]] = []
    calls: list[tuple[int, float]] = []  # (reads, seconds) of each call
    blocks = []
    done = 0
    while True:
        kwargs = dict(sample_kwargs)
        if num_reads is None:
            size = None
        elif deadline.time_limit is None:
            size = num_reads - done
        elif not calls:
            size = 1
            if prior_cost is not None:
                setup, per_read = prior_cost
                remaining = deadline.remaining()
                if setup + per_read * num_reads <= 0.75 * remaining:
                    size = num_reads
                elif setup + per_read > remaining:
                    break  # not even one read is expected to fit
                else:
                    size = int(min(num_reads, max(1.0, (0.5 * remaining - setup) / per_read)))
        else:
            left = num_reads - done
            size = min(left, _reads_that_fit(calls, 0.75 * deadline.remaining()))
            if size < 1:
                break  # one more read (with its call's setup) is not expected to fit
        if seed_parameter is not None:
            kwargs[seed_parameter] = int(rng.integers(2**31))  # neal accepts seeds below 2^31 only
        if size is not None:
            kwargs["num_reads"] = size
            if initial_states is not None:
                kwargs["initial_states"] = (initial_states[done : done + size], range(n))
        call_start = deadline.elapsed()
        sampleset = sampler.sample(bqm, **kwargs)
        block = repeat_samples(sampleset, n)
        blocks.append(block)
        done += len(block)
        chunks.append((deadline.elapsed(), len(block)))
        calls.append((len(block), max(chunks[-1][0] - call_start, 1e-9)))
        if num_reads is None or done >= num_reads or deadline.expired():
            break
    if not blocks:
        return np.zeros((0, n), np.int8), chunks
    return np.concatenate(blocks, axis=0), chunks


class SamplerSolver(Solver):
    """Base of solvers backed by a dimod sampler; subclasses define the hooks below.

    ``_sampler()`` returns the sampler, ``_sample_kwargs(problem, deadline)`` the keywords of
    each call (without ``num_reads`` and the seed) and ``_num_reads()`` the total reads (None if
    the sampler has no ``num_reads``); ``_sample(...)`` may replace the chunked sampling
    (neal samples in one interruptible call) and may return (samples, chunks, energies) when it
    computed the reads' energies from the problem as they came. The BQM is built once per solve, inside the time
    limit; ``skip`` declines a problem whose BQM (plus ``_sampler_bytes``) would not fit in
    memory. ``info`` gets ``read_energies`` (every read, recomputed from the problem),
    ``reads_done``, ``chunks`` and ``timing`` (``bqm_seconds``: wall clock, kept apart so
    that campaign rows compare without it). Sparse problems are accepted (the BQM is
    built from the CSR entries).
    """

    seed_parameter: str | None = "seed"
    accepts_sparse = True

    def _sampler(self):
        raise NotImplementedError

    def _sample_kwargs(self, problem: IsingProblem, deadline: Deadline) -> dict:
        return {}

    def _num_reads(self) -> int | None:
        return getattr(self, "num_reads", None)

    def _sampler_bytes(self, problem: IsingProblem) -> float:
        """Bytes the sampler allocates beyond the BQM (a dense copy, the samples)."""
        reads = self._num_reads() or 1
        return float(reads) * problem.n * 9  # int8 samples and their float64 energies per row

    def memory_needed(self, problem: IsingProblem) -> float:
        """Peak bytes of one solve: the BQM, the sampler's own arrays."""
        return bqm_bytes(problem) + self._sampler_bytes(problem)

    def skip(self, problem: IsingProblem) -> tuple[bool, str]:
        skipped, reason = super().skip(problem)
        if skipped:
            return skipped, reason
        try:
            require_memory(self.memory_needed(problem), f"{self.name} on {problem.n} spins (BQM and samples)")
        except InsufficientMemory as exc:
            return True, str(exc)
        return False, ""

    def build_seconds(self, problem: IsingProblem) -> float:
        """A-priori seconds to build the model handed to the sampler (the BQM)."""
        return bqm_build_seconds(problem)

    def setup_seconds(self, problem: IsingProblem) -> float:
        """A-priori seconds of the sampler's own model conversion at its first call."""
        return num_couplings(problem) / SAMPLER_CONVERSION_RATE

    def first_read_seconds(self, problem: IsingProblem, time_limit: float) -> float:
        """A-priori seconds of the shortest read the solver would start under ``time_limit``."""
        return 0.0

    def skip_time_limit(self, problem: IsingProblem, time_limit: float) -> tuple[bool, str]:
        """Decline when the BQM build, the sampler's conversion and one read, none of which a
        time limit can interrupt, are not expected to end in ``time_limit`` (a-priori rates:
        :data:`BQM_BUILD_RATE`, :data:`SAMPLER_CONVERSION_RATE`, the solver's read model)."""
        build, setup = self.build_seconds(problem), self.setup_seconds(problem)
        read = self.first_read_seconds(problem, time_limit)
        if build + setup + read <= time_limit:
            return False, ""
        return True, (
            f"{self.name}: the model build (~{build:.3g} s), the sampler's model conversion (~{setup:.3g} s) and one "
            f"read (~{read:.3g} s), which no time limit interrupts, are expected to take ~{build + setup + read:.3g} s "
            f"on n = {problem.n} ({num_couplings(problem)} couplings), more than the time limit of {time_limit:g} s"
        )

    def _sample(self, sampler, bqm, problem: IsingProblem, *, seed: int, deadline: Deadline):
        return sample_in_chunks(
            sampler, bqm, n=problem.n, num_reads=self._num_reads(), deadline=deadline, seed=seed,
            seed_parameter=self.seed_parameter, **self._sample_kwargs(problem, deadline),
        )

    def _solve(self, problem: IsingProblem, *, seed: int, deadline: Deadline) -> SolverOutput:
        sampler = self._sampler()
        bqm = problem_to_bqm(problem)
        bqm_seconds = deadline.elapsed()
        if deadline.expired():
            return self._built_too_late(problem, bqm_seconds, "the time limit ended while the BQM was built")
        samples, chunks, *energies = self._sample(sampler, bqm, problem, seed=seed, deadline=deadline)
        return self._reads_output(problem, samples, chunks, bqm_seconds, *energies)

    @staticmethod
    def _built_too_late(problem: IsingProblem, bqm_seconds: float, reason: str) -> SolverOutput:
        info = {"read_energies": [], "reads_done": 0, "chunks": 0, "timing": {"bqm_seconds": bqm_seconds},
                "reason": reason}
        return SolverOutput(np.ones(problem.n, np.int8), "timeout", False, None, [], info)

    def _reads_output(self, problem: IsingProblem, samples, chunks, bqm_seconds: float, energies=None) -> SolverOutput:
        """The best read, every read's energy (recomputed from the problem unless ``energies``, the
        (m,) energies computed by ``_sample`` as the reads came), the trace per chunk of reads."""
        num_reads = self._num_reads()
        if len(samples) == 0:
            info = {"read_energies": [], "reads_done": 0, "chunks": len(chunks), "timing": {"bqm_seconds": bqm_seconds},
                    "reason": "the time limit ends before one read is expected to finish"}
            return SolverOutput(np.ones(problem.n, np.int8), "timeout", False, None, [], info)
        energies = problem.energies(samples) if energies is None else np.asarray(energies, dtype=np.float64)  # (m,)
        best = canonical_minimizer(problem, samples, energies)
        trace, start, best_so_far = [], 0, math.inf
        for end_time, size in chunks:
            chunk_best = float(energies[start : start + size].min())
            if chunk_best < best_so_far:
                best_so_far = chunk_best
                trace.append((end_time, chunk_best))
            start += size
        reads_done = len(samples)
        status = "timeout" if num_reads is not None and reads_done < num_reads else "ok"
        info = {"read_energies": energies.tolist(), "reads_done": reads_done, "chunks": len(chunks),
                "timing": {"bqm_seconds": bqm_seconds}}
        return SolverOutput(samples[best], status, False, None, trace, info, read_spins=samples)


class NumbaEngineMixin:
    """``engine`` ∈ {"by-size", "dwave", "numba"} for a sampler solver with a numba kernel on a dense Q
    (:mod:`solvers._dense_kernels`): ``auto`` takes the kernel for dense problems with at least
    ``numba_min_couplings`` couplings, where the sampler's model conversion costs seconds."""

    ENGINES = ("by-size", "dwave", "numba")
    numba_min_couplings = 10**6

    def uses_numba(self, problem: IsingProblem) -> bool:
        """Whether :meth:`solve` runs ``problem`` with the numba kernel (see ``engine``)."""
        if self.engine == "by-size":
            return not problem.is_sparse and num_couplings(problem) >= self.numba_min_couplings
        return self.engine == "numba"

    def skip(self, problem: IsingProblem) -> tuple[bool, str]:
        if self.engine == "numba" and problem.is_sparse:
            return True, f"{self.name}'s numba engine needs a dense Q; this problem is sparse (use engine='dwave')"
        return super().skip(problem)

    @staticmethod
    def warm_up_arrays() -> tuple[np.ndarray, np.ndarray]:
        """A (2, 2) Q and (2,) h, read-only as :class:`IsingProblem` holds them (numba compiles
        read-only arrays apart), for a kernel's warm-up call."""
        Q, h = np.zeros((2, 2)), np.zeros(2)
        for array in (Q, h):
            array.flags.writeable = False
        return Q, h


def random_states(seed: int, num_reads: int, n: int, round_number: int = 0) -> np.ndarray:
    """(num_reads, n) int8 of ±1, read k's start; the same rows whatever the chunking.
    ``round_number`` > 0: the starts of a later round of reads (a time budget), another stream."""
    require_memory(float(num_reads) * n, f"{num_reads} initial states of {n} spins")
    rng = np.random.default_rng([seed, 1] + ([round_number] if round_number else []))  # apart from the calls' seeds
    return (2 * rng.integers(0, 2, size=(num_reads, n), dtype=np.int8) - 1).astype(np.int8)
