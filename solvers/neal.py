"""Simulated annealing through dwave-neal's ``SimulatedAnnealingSampler``.

The reads run in deterministic **calls** of :func:`reads_per_call` reads each (one call for up to
2²⁶ / n reads: 67 000 at n = 1 000), each with its own seed and initial states drawn from the
solver's seed (:func:`call_seeds`): which reads are made depends on ``num_reads`` and n only,
never on the clock or the load. A time limit is honoured between reads through the sampler's
``interrupt_function`` and between calls, stopping before a read that is not expected to end in
time (the mean time per read so far): the reads returned are then the first reads of the
untimed run with the same seed, so a time limit can shorten a run but never change its reads.
The best read is returned; every read's energy (recomputed from the problem) is in
``info['read_energies']`` for success-probability and TTS statistics.

**Setup.** No BQM is built: the couplings go from Q (numpy, row blocks) straight into
dwave-samplers' compiled ``simulated_annealing`` — the function ``SimulatedAnnealingSampler``
calls after its Python preprocessing — as ``array.array`` vectors (:func:`coupling_vectors`),
which its Cython entry converts to C++ vectors ~3× faster than numpy arrays (at n = 10⁴ dense a
call's setup took 40–52 s through the sampler, 15 s here, and the BQM build 6.5–21 s more). When
that function cannot be imported the solver goes through the sampler
(:class:`_PresetStartSampler`), with the same reads. Either way the initial states are the
solver's, and dimod's ``parse_initial_states`` — which evaluated every initial state's energy
(num_reads × couplings operations, outside any interrupt: 14 s for 10⁴ reads at n = 1 000
dense, for reads of 30 ms each) — is skipped, so a call's setup does not grow with its reads.

The work budget is num_reads × num_sweeps sweeps, each read capped at ``max_sweep_work``
coupling updates (sweeps × couplings; :func:`default_num_sweeps`), so that one read — which
a time limit cannot interrupt — stays bounded on dense problems of 10⁴ spins and more: the
default 1000 sweeps up to 2 000 dense spins, 40 at 10⁴, 10 at 2·10⁴. Under a time limit T a
read also makes at most T·ASSUMED_UPDATE_RATE updates (a function of T, not of the load). neal's default inverse-temperature range is computed here with
numpy (:func:`default_beta_range`): neal's own Python loop over the couplings took 5 s at
n = 1 000 dense and minutes at 10⁴, outside any time limit.
"""

from __future__ import annotations

import array
import itertools
import math

import neal
import numpy as np

from solvers._dense_kernels import anneal_dense
from solvers.params import ParameterError, check_choice, check_float, check_int
from solvers.dimod_sampling import NumbaEngineMixin, PresetStartsMixin, SamplerSolver, num_couplings, repeat_samples
from solvers.memory import require_memory

__all__ = ["NealSolver", "default_num_sweeps", "default_beta_range", "reads_per_call", "call_seeds", "coupling_vectors",
           "beta_schedule", "SWEEP_WORK", "ASSUMED_UPDATE_RATE", "HOT_UPDATE_RATE", "STATE_BYTES_PER_CALL",
           "COUPLING_BUILD_RATE", "KERNEL_CONVERSION_RATE"]

#: Default ``max_sweep_work``: coupling updates per read (sweeps × stored couplings). At the
#: 1.1·10⁸ updates/s measured on the loaded development machine (n = 10⁴ dense, load 12), 2·10⁹
#: is a read of ~20 s.
SWEEP_WORK = 2e9

#: Couplings × sweeps per second assumed when a time limit caps the sweeps of a read: one read
#: must fit in the limit, since it cannot be interrupted. A hot sweep that accepts every flip
#: touches each coupling twice; 40 mostly hot sweeps at n = 10⁴ dense took 2.2 s each at load 6
#: (2.2·10⁷ couplings/s), so 10⁷ leaves a factor of two.
ASSUMED_UPDATE_RATE = 1e7


#: Coupling updates per second of one hot sweep (every flip accepted): measured 1·10⁸/s at β = 0
#: on n = 3 000 dense (load 3), halved. Only for deciding whether a first read can fit at all
#: (:meth:`NealSolver.first_read_seconds`); the sweeps of a read are capped at the slower
#: :data:`ASSUMED_UPDATE_RATE`.
HOT_UPDATE_RATE = 5e7

#: Bytes of initial states (int8, reads × n) in one sampler call: bounds the memory of a call
#: (its states, its output samples) whatever ``num_reads``.
STATE_BYTES_PER_CALL = 2**26


#: Stored couplings from which ``engine="by-size"`` anneals a dense Q with the numba kernel
#: (:mod:`solvers._dense_kernels`) instead of neal's compiled annealer, whose per-call conversion
#: of the couplings (:data:`KERNEL_CONVERSION_RATE`) then costs more than a few seconds: 10⁶ is
#: n ≈ 1 400 dense (0.3 s of conversion); at n = 10⁴ it was 15 s per call, plus 5 s for
#: :func:`coupling_vectors`, before the first sweep.
NUMBA_MIN_COUPLINGS = 10**6

#: Dense entries (n²) per second of the numba kernel's hot sweeps (every flip accepted, each
#: updating n local fields), a priori for :meth:`NealSolver.first_read_seconds`.
NUMBA_HOT_RATE = 2e8

#: Bytes of initial states of one sampler call on a time budget (2²⁰: 4 194 reads at n = 250, 104
#: at 10⁴): calls of that many reads until the limit, each interrupted between reads. Not larger:
#: the compiled entry copies the states element by element (16 MB took 0.27 s at n = 250).
TIME_BUDGET_CALL_BYTES = 2**20


def _setup_seconds(read_ends) -> float | None:
    """Seconds before the first read began: its end less the median read (from the read ends);
    None with fewer than two reads."""
    if len(read_ends) < 2:
        return None
    durations = np.diff(np.asarray(read_ends, dtype=np.float64))
    return max(0.0, float(read_ends[0] - np.median(durations)))


def reads_per_call(num_reads: int, n: int) -> list[int]:
    """Reads of each sampler call, in order: at most STATE_BYTES_PER_CALL / n per call.

    A function of ``num_reads`` and ``n`` only, so the reads are the same with or without a
    time limit and under any load.
    """
    per_call = max(1, STATE_BYTES_PER_CALL // max(n, 1))
    full, rest = divmod(int(num_reads), per_call)
    return [per_call] * full + ([rest] if rest else [])


def call_seeds(seed: int, call: int) -> tuple[int, np.random.Generator]:
    """(neal seed, generator of the initial states) of sampler call number ``call``."""
    rng = np.random.default_rng([seed, 2, call])  # streams apart from other solvers' ([seed, 1])
    return int(rng.integers(0, 2**31)), rng


#: Pairs per second of :func:`coupling_vectors` from a dense Q (numpy, row blocks): 5·10⁷ pairs
#: in 5.2 s at n = 10⁴ (load 5). The BQM it replaces took 6.5–21 s and 4 GB more.
COUPLING_BUILD_RATE = 1e7

#: Couplings per second of the compiled annealer's conversion of :func:`coupling_vectors` into
#: C++ vectors at each call (array.array iterates ~3× faster than numpy arrays): one call with
#: one 10-sweep read took 15.5 s at n = 10⁴ dense (5·10⁷ couplings, load 5) against 40–52 s
#: through the sampler.
KERNEL_CONVERSION_RATE = 3e6


def _compiled_annealer():
    """dwave-samplers' compiled ``simulated_annealing`` — the function ``SimulatedAnnealingSampler.
    sample`` calls after its Python preprocessing — or None when it cannot be imported (then the
    solver goes through the sampler). Its arguments: (num_reads, h, coupler_starts,
    coupler_ends, coupler_weights, sweeps_per_beta, beta_schedule, seed, initial_states,
    randomize_order, proposal_acceptance_criteria, interrupt_function)."""
    try:
        from dwave.samplers.sa.simulated_annealing import simulated_annealing
    except ImportError:
        return None
    return simulated_annealing


def coupling_vectors(problem) -> tuple:
    """(h, rows, cols, weights) of the Ising form, J_ij = 2 Q_ij for the stored pairs i < j.

    ``array.array`` ('d', 'i', 'i', 'd'): the compiled annealer converts its arguments to C++
    vectors by iteration, ~3× faster over an array.array than over a numpy array. Built from
    dense Q in row blocks of ~4 M entries (no n² temporary), in row-major order.
    """
    n = problem.n
    h = array.array("d", np.ascontiguousarray(problem.h, dtype=np.float64).tobytes())
    rows, cols, weights = array.array("i"), array.array("i"), array.array("d")
    if problem.is_sparse:
        import scipy.sparse

        upper = scipy.sparse.triu(problem.Q, k=1).tocoo()
        keep = upper.data != 0.0
        parts = [(upper.row[keep], upper.col[keep], 2.0 * upper.data[keep])]
    else:
        block = max(1, (1 << 22) // max(n, 1))
        parts = (_upper_block(problem.Q, start, block) for start in range(0, n, block))
    for r, c, w in parts:
        rows.frombytes(np.asarray(r, dtype=np.int32).tobytes())
        cols.frombytes(np.asarray(c, dtype=np.int32).tobytes())
        weights.frombytes(np.ascontiguousarray(w, dtype=np.float64).tobytes())
    return h, rows, cols, weights


def _upper_block(Q, start: int, block: int):
    part = Q[start : start + block]  # (b, n)
    r, c = np.nonzero(part)
    keep = c > r + start
    r, c = r[keep], c[keep]
    return r + start, c, 2.0 * part[r, c]


def beta_schedule(beta_range, num_sweeps: int) -> np.ndarray:
    """neal's default schedule: geometric from hot to cold, one sweep per β (one β: the cold one)."""
    hot, cold = beta_range
    if num_sweeps == 1:
        return np.array([cold], dtype=np.float64)
    return np.geomspace(hot, cold, num=num_sweeps)


class _PresetStartSampler(PresetStartsMixin, neal.SimulatedAnnealingSampler):
    """neal's sampler, taking the solver's initial states without evaluating their energies."""


def default_num_sweeps(num_couplings: int, num_sweeps: int = 1000, max_sweep_work: float | None = SWEEP_WORK) -> int:
    """Sweeps per read: ``num_sweeps``, capped at max_sweep_work / couplings (at least 10)."""
    if max_sweep_work is None:
        return int(num_sweeps)
    return int(max(min(10, num_sweeps), min(num_sweeps, max_sweep_work // max(num_couplings, 1))))


class _ReadPacer:
    """neal's ``interrupt_function``: stop before a read that is not expected to end in time.

    Called after each read; the time per read is the mean of the reads so far, so a limit is
    overrun by at most the difference between one read and that mean.
    """

    def __init__(self, deadline):
        self.deadline, self.start, self.reads = deadline, deadline.elapsed(), 0
        self.read_ends = []  # seconds since the start of the run at the end of each read

    def __call__(self) -> bool:
        self.reads += 1
        now = self.deadline.elapsed()
        self.read_ends.append(now)
        return self.out_of_time(now)

    def out_of_time(self, now: float | None = None) -> bool:
        """Is the next read expected to end after the limit? (never before a first read)"""
        if self.deadline.time_limit is None or self.reads == 0:
            return False
        now = self.deadline.elapsed() if now is None else now
        per_read = (now - self.start) / self.reads  # setup of the calls included
        return self.deadline.time_limit - now < per_read


def default_beta_range(problem, max_single_qubit_excitation_rate: float = 0.01) -> list[float]:
    """neal's default (hot, cold) inverse temperatures, computed with numpy.

    The same rule as ``dwave.samplers.sa.sampler._default_ising_beta_range`` (hot: every spin
    flips with probability ≥ 1/2; cold: excitations of the smallest gaps ≤ 1 %), which loops in
    Python over every coupling (5 s at n = 1 000 dense, minutes at 10⁴). Equal up to the order
    of floating-point summation.

    Parameters
    ----------
    problem : IsingProblem
        Dense or sparse; J_ij = 2 Q_ij (i ≠ j).
    """
    n = problem.n
    h = np.abs(problem.h)
    sum_abs = h.copy()  # (n,) |h_i| + Σ_j |J_ij|
    min_abs = np.where(h != 0.0, h, np.inf)  # (n,) smallest non-zero |h_i| or |J_ij|
    if problem.is_sparse:
        coo = problem.Q.tocoo()
        off = coo.row != coo.col
        rows, values = coo.row[off], 2.0 * np.abs(coo.data[off])
        np.add.at(sum_abs, rows, values)
        nonzero = values != 0.0
        np.minimum.at(min_abs, rows[nonzero], values[nonzero])
    else:
        block = max(1, (1 << 22) // max(n, 1))
        for start in range(0, n, block):
            part = 2.0 * np.abs(problem.Q[start : start + block])  # (b, n)
            part[np.arange(part.shape[0]), np.arange(start, start + part.shape[0])] = 0.0
            sum_abs[start : start + block] += part.sum(axis=1)
            part[part == 0.0] = np.inf
            min_abs[start : start + block] = np.minimum(min_abs[start : start + block], part.min(axis=1))
    finite = min_abs[np.isfinite(min_abs)]
    if finite.size == 0:
        return [0.1, 1.0]
    max_field = float(sum_abs.max())
    hot = math.log(2) / (2 * max_field) if max_field > 0 else 1.0
    smallest = float(finite.min())
    count = int(np.sum(finite == smallest))
    cold = math.log(count / max_single_qubit_excitation_rate) / (2 * smallest)
    return [hot, cold]


class NealSolver(NumbaEngineMixin, SamplerSolver):
    """Simulated annealing (dwave-neal).

    Parameters
    ----------
    num_reads : int
        Independent anneals.
    num_sweeps : int
        Sweeps (n spin updates each) per anneal, at most ``max_sweep_work`` / couplings.
    max_sweep_work : float or None
        Cap on one read's coupling updates (sweeps × couplings), default 2·10⁹: 1000 sweeps up to
        2 000 dense spins, 40 at 10⁴; None: no cap. Under a time limit T the cap is also
        T·:data:`ASSUMED_UPDATE_RATE`. ``info['num_sweeps']`` has the sweeps run.
    beta_range : (float, float), optional
        Inverse temperatures (hot, cold), 0 < hot < cold; default neal's rule on the problem's
        coefficients (:func:`default_beta_range`, vectorised).
    engine : {"by-size", "dwave", "numba"}
        ``dwave``: neal's compiled annealer (its couplings converted at each call); ``numba``: our
        kernel on the dense Q (:mod:`solvers._dense_kernels`, the same schedule and Metropolis
        rule, no set-up but the local fields; dense problems only); ``auto``: numba for dense
        problems with at least :data:`NUMBA_MIN_COUPLINGS` couplings, dwave otherwise. Either
        way the reads are a function of the seed (``info["path"]`` says which ran).
    """

    name = "neal"
    requires = ("neal",)
    reaches_small_optima = True
    supports_time_budget = True
    numba_min_couplings = NUMBA_MIN_COUPLINGS

    def __init__(self, *, num_reads: int = 100, num_sweeps: int = 1000, beta_range: tuple | None = None,
                 max_sweep_work: float | None = SWEEP_WORK, engine: str = "by-size"):
        self.engine = check_choice(self.name, "engine", engine, self.ENGINES)
        self.num_reads = check_int(self.name, "num_reads", num_reads, minimum=1)
        self.num_sweeps = check_int(self.name, "num_sweeps", num_sweeps, minimum=1)
        self.max_sweep_work = check_float(self.name, "max_sweep_work", max_sweep_work, positive=True,
                                          allow_none=True)
        if beta_range is not None:
            try:
                hot, cold = beta_range
            except (TypeError, ValueError):
                raise ParameterError(f"neal: parameter beta_range must be a pair (hot, cold), got {beta_range!r}") from None
            hot = check_float(self.name, "beta_range[0]", hot, positive=True)
            cold = check_float(self.name, "beta_range[1]", cold, positive=True)
            if hot > cold:
                raise ParameterError(f"neal: beta_range must be increasing (hot, cold), got {beta_range!r}")
            beta_range = (hot, cold)
        self.beta_range = beta_range

    def sweeps_for(self, problem, time_limit: float | None = None) -> int:
        """Sweeps per read on ``problem``: ``num_sweeps`` within the ``max_sweep_work`` cap and,
        with a ``time_limit``, within what that limit allows at :data:`ASSUMED_UPDATE_RATE`."""
        work = self.max_sweep_work
        if time_limit is not None:
            allowed = time_limit * ASSUMED_UPDATE_RATE
            work = allowed if work is None else min(work, allowed)
        return default_num_sweeps(num_couplings(problem), self.num_sweeps, work)

    def _sampler(self):
        return _PresetStartSampler()

    def warm_up(self) -> None:
        anneal_dense(*self.warm_up_arrays(), np.ones(2, np.int8), np.ones(1), np.uint64(0))

    def first_read_seconds(self, problem, time_limit: float) -> float:
        """A read of :meth:`sweeps_for` sweeps, all hot, at :data:`HOT_UPDATE_RATE` (numba:
        n² per sweep at :data:`NUMBA_HOT_RATE`)."""
        if self.uses_numba(problem):
            return self.sweeps_for(problem, time_limit) * float(problem.n) ** 2 / NUMBA_HOT_RATE
        return self.sweeps_for(problem, time_limit) * num_couplings(problem) / HOT_UPDATE_RATE

    def _sampler_bytes(self, problem) -> float:
        call = max(reads_per_call(self.num_reads, problem.n))
        # one call's initial states and output samples (int8) and every read's energy
        return 2.0 * call * problem.n + 16.0 * self.num_reads + 8.0 * self.sweeps_for(problem)

    def _sample_kwargs(self, problem, deadline) -> dict:
        beta_range = list(self.beta_range) if self.beta_range is not None else default_beta_range(problem)
        return {"num_sweeps": self.sweeps_for(problem, deadline.time_limit), "beta_range": beta_range}

    def _sample(self, sampler, bqm, problem, *, seed, deadline):
        kwargs = self._sample_kwargs(problem, deadline)

        def call(size, call_seed, states, interrupt):
            extra = {} if interrupt is None else {"interrupt_function": interrupt}
            sampleset = sampler.sample(bqm, num_reads=size, seed=call_seed, initial_states=(states, range(problem.n)),
                                       **kwargs, **extra)
            return repeat_samples(sampleset, problem.n)

        return self._anneal(call, problem, seed=seed, deadline=deadline)

    def _anneal(self, call, problem, *, seed, deadline):
        """The reads in :func:`reads_per_call` calls of ``call(size, seed, states, interrupt)``.

        On a time budget the calls go on until the time limit, each of :data:`TIME_BUDGET_CALL_BYTES`
        of initial states (one call, so one model conversion, on most problems); every read is then
        a chunk of its own, timed at its end by the ``interrupt_function``, so the trace has the
        time of every improving read.
        """
        pacer = _ReadPacer(deadline)
        interrupt = pacer if deadline.time_limit is not None else None
        if deadline.time_budget:
            per_call = max(1, TIME_BUDGET_CALL_BYTES // max(problem.n, 1))
            sizes = (per_call for _ in itertools.count())
        else:
            sizes = reads_per_call(self.num_reads, problem.n)
        blocks, chunks = [], []
        for number, size in enumerate(sizes):
            if pacer.out_of_time() or (deadline.time_budget and deadline.expired()):
                break
            call_seed, rng = call_seeds(seed, number)
            states = (2 * rng.integers(0, 2, size=(size, problem.n), dtype=np.int8) - 1).astype(np.int8)
            before = len(pacer.read_ends)
            blocks.append(np.asarray(call(size, call_seed, states, interrupt), dtype=np.int8))
            del states
            if deadline.time_budget:
                ends = pacer.read_ends[before : before + len(blocks[-1])]
                ends += [deadline.elapsed()] * (len(blocks[-1]) - len(ends))
                chunks += [(t, 1) for t in ends]
                continue
            chunks.append((deadline.elapsed(), len(blocks[-1])))
            if len(blocks[-1]) < size:
                break  # interrupted
        samples = np.concatenate(blocks) if blocks else np.zeros((0, problem.n), np.int8)
        return samples, chunks

    def _solve_compiled(self, kernel, problem, *, seed, deadline):
        """The reads through the compiled annealer, from :func:`coupling_vectors` (no BQM)."""
        couplings = coupling_vectors(problem)
        build_seconds = deadline.elapsed()
        if deadline.expired():
            return self._built_too_late(problem, build_seconds, "the time limit ended while the couplings were built")
        kwargs = self._sample_kwargs(problem, deadline)
        schedule = beta_schedule(kwargs["beta_range"], kwargs["num_sweeps"])

        def call(size, call_seed, states, interrupt):
            samples, _ = kernel(size, *couplings, 1, schedule, call_seed, states, False, "Metropolis", interrupt)
            return samples

        samples, chunks = self._anneal(call, problem, seed=seed, deadline=deadline)
        output = self._reads_output(problem, samples, chunks, build_seconds)
        output.info["path"] = "compiled"
        return output

    def _reads_output(self, problem, samples, chunks, bqm_seconds):
        output = super()._reads_output(problem, samples, chunks, bqm_seconds)
        if len(chunks) >= 2 and all(size == 1 for _, size in chunks):  # every read timed (a time budget)
            output.info["setup_seconds"] = _setup_seconds([t for t, _ in chunks])  # couplings built and converted
        return output

    def _solve_numba(self, problem, *, seed, deadline):
        """The reads through :func:`solvers._dense_kernels.anneal_dense` on the dense Q.

        Read k's start and kernel seed come from ``numpy.random.default_rng([seed, 5])`` in read
        order, so the reads of a time-limited run are the first reads of the untimed one; under
        a time limit no read starts that is not expected to end in time (the mean read so far);
        on a time budget the reads go on until the limit.
        """
        kwargs = self._sample_kwargs(problem, deadline)
        schedule = beta_schedule(kwargs["beta_range"], kwargs["num_sweeps"])
        Q = np.ascontiguousarray(problem.Q, dtype=np.float64)
        h = np.ascontiguousarray(problem.h, dtype=np.float64)
        rng = np.random.default_rng([seed, 5])
        setup = deadline.elapsed()  # the β range: no couplings to convert
        rows, chunks, energies = [], [], []
        reads = itertools.count() if deadline.time_budget else range(self.num_reads)
        for k in reads:
            if k and deadline.time_limit is not None and deadline.remaining() < (deadline.elapsed() - setup) / k:
                break  # the next read is not expected to end in time
            spins = (2 * rng.integers(0, 2, size=problem.n, dtype=np.int8) - 1).astype(np.int8)
            anneal_dense(Q, h, spins, schedule, np.uint64(rng.integers(0, 2**63)))
            rows.append(spins)
            energies.append(problem.energy(spins))  # inside the pacing: n² each (1.4 s for 14 reads at 10⁴)
            chunks.append((deadline.elapsed(), 1))
        samples = np.stack(rows) if rows else np.zeros((0, problem.n), np.int8)
        output = SamplerSolver._reads_output(self, problem, samples, chunks, setup, energies if rows else None)
        output.info.update(path="numba", setup_seconds=setup)
        return output

    def build_seconds(self, problem) -> float:
        if self.uses_numba(problem):
            return float(problem.n) ** 2 / COUPLING_BUILD_RATE  # the β range: one pass over Q
        if _compiled_annealer() is None:
            return super().build_seconds(problem)
        return num_couplings(problem) / COUPLING_BUILD_RATE

    def setup_seconds(self, problem) -> float:
        if self.uses_numba(problem):
            return 0.0
        if _compiled_annealer() is None:
            return super().setup_seconds(problem)
        return num_couplings(problem) / KERNEL_CONVERSION_RATE

    def memory_needed(self, problem) -> float:
        if self.uses_numba(problem):
            return 9.0 * self.num_reads * problem.n + 8.0 * (1 << 22) * 3  # the reads; a row block of the β range
        if _compiled_annealer() is None:
            return super().memory_needed(problem)
        # the vectors (16 B per pair), the kernel's copies and adjacency lists (~40 B), a row block
        return 56.0 * num_couplings(problem) + 8.0 * (1 << 22) * 3 + self._sampler_bytes(problem)

    def _solve(self, problem, *, seed, deadline):
        kernel = _compiled_annealer()
        if self.uses_numba(problem):
            output = self._solve_numba(problem, seed=seed, deadline=deadline)
        elif kernel is None:
            output = super()._solve(problem, seed=seed, deadline=deadline)
        else:
            require_memory(self.memory_needed(problem), f"neal on {problem.n} spins (couplings and samples)")
            output = self._solve_compiled(kernel, problem, seed=seed, deadline=deadline)
        output.info["num_sweeps"] = self.sweeps_for(problem, deadline.time_limit)
        return output
