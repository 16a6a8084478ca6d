"""Bridges to dimod: any ``dimod.Sampler`` as a solver, and any solver as a ``dimod.Sampler``.

- :class:`SamplerSolver` is the base of solvers that call a dimod sampler (neal, tabu,
  steepest descent): it converts the problem to a spin BQM once, runs the reads in chunks so that
  a time limit is honoured even by samplers without one (:func:`sample_in_chunks`), and
  recomputes every read's energy from the problem.
- :class:`DimodSolver` wraps an arbitrary sampler given as an instance or as ``"module:Class"``.
- :class:`TabuSolver` and :class:`SteepestDescentSolver` expose dwave-samplers' ``TabuSampler``
  and ``SteepestDescentSolver`` with explicit parameters.
- :class:`SolverSampler` (or :func:`as_sampler`) makes any solver a ``dimod.Sampler``.
"""

from __future__ import annotations

import importlib
import math

import dimod
import numpy as np

from solvers._params import ParameterError, check_bool, check_int
from solvers.base import Deadline, Solver, SolverOutput
from solvers.formats import bqm_to_problem, problem_to_bqm
from solvers.problem import IsingProblem

__all__ = [
    "sample_in_chunks",
    "SamplerSolver",
    "DimodSolver",
    "TabuSolver",
    "SteepestDescentSolver",
    "SolverSampler",
    "as_sampler",
]


def _ordered_samples(sampleset, n: int) -> np.ndarray:
    """(m, n) int8 samples with columns in variable order 0..n−1."""
    variables = list(sampleset.variables)
    columns = [variables.index(v) for v in range(n)]
    return np.asarray(sampleset.record.sample[:, columns], dtype=np.int8)


def _repeat_samples(sampleset, n: int) -> np.ndarray:
    """Samples with each row repeated by its ``num_occurrences`` (one row per read)."""
    samples = _ordered_samples(sampleset, n)
    occurrences = np.asarray(sampleset.record.num_occurrences, dtype=np.int64)
    return np.repeat(samples, occurrences, axis=0) if np.any(occurrences != 1) else samples


def sample_in_chunks(sampler, bqm, *, n: int, num_reads: int | None, deadline: Deadline, seed: int,
                     seed_parameter: str | None = "seed", **sample_kwargs):
    """Call ``sampler.sample(bqm, ...)`` in chunks of reads until done or out of time.

    Without a time limit all reads go in one call. With one, the first call makes one read and
    each next call as many as fit in half the remaining time (at most double the previous
    chunk); no call starts when a single read is not expected to fit. Each call gets its own
    seed in [0, 2³¹), drawn from ``numpy.random.default_rng(seed)``.

    Parameters
    ----------
    sampler : dimod.Sampler
    bqm : dimod.BinaryQuadraticModel
        Spin-valued, variables 0..n−1.
    num_reads : int or None
        None for samplers without ``num_reads``: then one call, whatever the time limit.
    seed_parameter : str or None
        Name of the sampler's seed keyword, None if it has none.

    Returns
    -------
    samples : (m, n) int8
        One row per read.
    chunks : list of (float, int)
        (seconds since start at the end of the call, reads in the call).
    """
    rng = np.random.default_rng(seed)
    chunks: list[tuple[float, int]] = []
    blocks = []
    done = 0
    while True:
        kwargs = dict(sample_kwargs)
        if seed_parameter is not None:
            kwargs[seed_parameter] = int(rng.integers(2**31))  # neal accepts seeds below 2^31 only
        if num_reads is None:
            size = None
        elif deadline.time_limit is None:
            size = num_reads - done
        elif not chunks:
            size = 1
        else:
            per_read = max(deadline.elapsed(), 1e-9) / max(done, 1)
            remaining = deadline.remaining()
            if remaining < per_read:
                break
            size = int(min(num_reads - done, 2 * chunks[-1][1], max(1, remaining / 2.0 / per_read)))
        if size is not None:
            kwargs["num_reads"] = size
        sampleset = sampler.sample(bqm, **kwargs)
        block = _repeat_samples(sampleset, n)
        blocks.append(block)
        done += len(block)
        chunks.append((deadline.elapsed(), len(block)))
        if num_reads is None or done >= num_reads or deadline.expired():
            break
    return np.concatenate(blocks, axis=0), chunks


class SamplerSolver(Solver):
    """Base of solvers backed by a dimod sampler; subclasses define the three hooks below.

    ``_sampler()`` returns the sampler, ``_sample_kwargs()`` the keywords of each call (without
    ``num_reads`` and the seed) and ``_num_reads()`` the total reads (None if the sampler has no
    ``num_reads``). ``info`` gets ``read_energies`` (every read, recomputed from the problem),
    ``reads_done`` and ``chunks``.
    """

    seed_parameter: str | None = "seed"

    def _sampler(self):
        raise NotImplementedError

    def _sample_kwargs(self) -> dict:
        return {}

    def _num_reads(self) -> int | None:
        return getattr(self, "num_reads", None)

    def _solve(self, problem: IsingProblem, *, seed: int, deadline: Deadline) -> SolverOutput:
        sampler = self._sampler()
        bqm = problem_to_bqm(problem)
        num_reads = self._num_reads()
        samples, chunks = sample_in_chunks(
            sampler, bqm, n=problem.n, num_reads=num_reads, deadline=deadline, seed=seed,
            seed_parameter=self.seed_parameter, **self._sample_kwargs(),
        )
        energies = problem.energies(samples)  # (m,)
        best = int(np.argmin(energies))
        trace, start, best_so_far = [], 0, math.inf
        for end_time, size in chunks:
            chunk_best = float(energies[start : start + size].min())
            if chunk_best < best_so_far:
                best_so_far = chunk_best
                trace.append((end_time, chunk_best))
            start += size
        reads_done = len(samples)
        status = "timeout" if num_reads is not None and reads_done < num_reads else "ok"
        info = {"read_energies": energies.tolist(), "reads_done": reads_done, "chunks": len(chunks)}
        return SolverOutput(samples[best], status, False, None, trace, info)


def _load_sampler(spec):
    if isinstance(spec, str):
        module_name, _, attr = spec.partition(":")
        if not attr:
            raise ParameterError(f"dimod: sampler must be 'module:Class', got {spec!r}")
        try:
            spec = getattr(importlib.import_module(module_name), attr)
        except (ImportError, AttributeError) as exc:
            raise ParameterError(f"dimod: cannot load sampler {spec!r}: {exc}") from None
    if isinstance(spec, type):
        spec = spec()
    if not hasattr(spec, "sample") or not hasattr(spec, "parameters"):
        raise ParameterError(f"dimod: {spec!r} is not a dimod.Sampler")
    return spec


class DimodSolver(SamplerSolver):
    """Any ``dimod.Sampler`` as a solver.

    Parameters
    ----------
    sampler : dimod.Sampler, sampler class, or str
        An instance, a class, or ``"module:Class"`` (e.g. ``"dwave.samplers:TabuSampler"``).
    sampler_params : dict, optional
        Extra keywords for every ``sample`` call; each must be one of the sampler's declared
        ``parameters``. ``num_reads`` and ``seed`` are set by the solver.
    num_reads : int, optional
        Total reads, when the sampler takes ``num_reads``; default 10.
    """

    name = "dimod"

    def __init__(self, *, sampler="dwave.samplers:SteepestDescentSolver", sampler_params: dict | None = None,
                 num_reads: int | None = 10):
        self.sampler = sampler
        self.sampler_params = sampler_params
        self.num_reads = check_int(self.name, "num_reads", num_reads, minimum=1, allow_none=True)
        instance = _load_sampler(sampler)
        params = dict(sampler_params or {})
        unknown = [k for k in params if k not in instance.parameters]
        if unknown:
            raise ParameterError(
                f"dimod: sampler {type(instance).__name__} has no parameter {unknown[0]!r}; "
                f"its parameters are: {', '.join(instance.parameters)}"
            )
        reserved = [k for k in params if k in ("num_reads", "seed")]
        if reserved:
            raise ParameterError(f"dimod: set {reserved[0]!r} through the solver, not sampler_params")
        self._instance = instance
        self.seed_parameter = "seed" if "seed" in instance.parameters else None

    @property
    def label(self) -> str:
        return f"dimod[{type(self._instance).__name__}]"

    def _sampler(self):
        return self._instance

    def _sample_kwargs(self) -> dict:
        return dict(self.sampler_params or {})

    def _num_reads(self) -> int | None:
        return self.num_reads if "num_reads" in self._instance.parameters else None


class TabuSolver(SamplerSolver):
    """dwave-samplers' ``TabuSampler`` (multistart tabu search).

    Parameters
    ----------
    num_reads : int
        Independent tabu runs.
    timeout : int
        Milliseconds per read (tabu restarts until then).
    tenure : int, optional
        Tabu tenure; default min(20, n/4).
    """

    name = "tabu"
    requires = ("dwave.samplers",)
    reaches_small_optima = True

    def __init__(self, *, num_reads: int = 1, timeout: int = 20, tenure: int | None = None):
        self.num_reads = check_int(self.name, "num_reads", num_reads, minimum=1)
        self.timeout = check_int(self.name, "timeout", timeout, minimum=1)
        self.tenure = check_int(self.name, "tenure", tenure, minimum=0, allow_none=True)

    def _sampler(self):
        from dwave.samplers import TabuSampler

        return TabuSampler()

    def _sample_kwargs(self) -> dict:
        kwargs = {"timeout": self.timeout}
        if self.tenure is not None:
            kwargs["tenure"] = self.tenure
        return kwargs


class SteepestDescentSolver(SamplerSolver):
    """dwave-samplers' ``SteepestDescentSolver``: greedy descent from random starts.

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

        return Sampler()

    def _sample_kwargs(self) -> dict:
        return {"large_sparse_opt": self.large_sparse_opt}


# --------------------------------------------------------------------------- solver -> sampler


class SolverSampler(dimod.Sampler):
    """A qubo-bench solver as a ``dimod.Sampler`` (one sample: the solver's best spins).

    Parameters
    ----------
    solver : Solver or str
        An instance, or a registry name (made with its default parameters).

    ``sample(bqm, *, time_limit=None, seed=None, **solver_params)`` accepts the solver's
    parameters (unknown ones are refused, not just warned about) and returns a one-row
    ``SampleSet`` whose energy dimod computes from ``bqm``; ``info`` holds the
    :class:`~solvers.result.Result` fields (without the spins).
    """

    def __init__(self, solver):
        if isinstance(solver, str):
            from solvers.registry import make_solver

            solver = make_solver(solver)
        self.solver = solver

    @property
    def parameters(self) -> dict:
        params = {name: [] for name in self.solver.parameter_names()}
        params.update(time_limit=[], seed=[])
        return params

    @property
    def properties(self) -> dict:
        return {"solver": self.solver.name, "exact": bool(self.solver.exact)}

    def sample(self, bqm, *, time_limit=None, seed=None, **solver_params):
        from solvers.harness import run

        solver = self.solver.with_params(**solver_params) if solver_params else self.solver
        problem, labels = bqm_to_problem(bqm)
        result = run(solver, problem, time_limit=time_limit, seed=seed, catch_errors=False)
        values = result.spins.astype(np.int8)
        if bqm.vartype is dimod.BINARY:
            values = (values + 1) // 2
        info = result.to_dict(spins=False)
        return dimod.SampleSet.from_samples_bqm((values.reshape(1, -1), labels), bqm, info=info)


def as_sampler(solver, **params):
    """``solver`` (instance or registry name, with ``params``) as a ``dimod.Sampler``."""
    if isinstance(solver, str):
        from solvers.registry import make_solver

        solver = make_solver(solver, **params)
    elif params:
        solver = solver.with_params(**params)
    return SolverSampler(solver)
