"""The solver interface: a name, explicit keyword parameters, and ``solve(problem) -> Result``.

Modelled on scikit-learn's ``BaseEstimator`` (every parameter an explicit keyword, stored under
its own name, so ``get_params`` and ``clone`` work), on BenchOpt's ``Solver`` (``warm_up``,
``skip(problem) -> (bool, reason)``, names like ``neal[num_reads=100]``) and on dimod's
``Sampler`` (declared parameters, unknown ones refused with a clear message).

A subclass implements ``_solve``; :meth:`Solver.solve` validates the arguments, handles n = 0,
times the run and evaluates the energy through :mod:`solvers.problem`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from solvers.params import ParameterError, check_time_limit, resolve_seed
from solvers.component import Component, display_label
from solvers.problem import IsingProblem
from solvers.result import Result

__all__ = ["Solver", "SolverOutput", "Deadline", "ParameterError", "SolverSkipped", "check_problem", "check_run", "BUDGETS",
           "check_budget"]

#: The two kinds of budget. ``"work"``: the run ends on its work (reads, sweeps, restarts,
#: deterministic time), the time limit is a safety net, and the outcome does not depend on the
#: load. ``"time"``: a heuristic keeps searching (more restarts, more reads) until the time
#: limit, and reaching it is the plan (status ``ok``), not a ``timeout``.
BUDGETS = ("work", "time")


def check_budget(budget, time_limit, owner=None) -> str:
    """``budget`` checked (None is ``"work"``): one of :data:`BUDGETS`; a time budget needs a time
    limit, and ``owner`` (a solver), when given, must support it (``supports_time_budget``)."""
    budget = "work" if budget is None else budget
    if budget not in BUDGETS:
        raise ParameterError(f"budget must be 'work' or 'time', got {budget!r}")
    if budget == "time":
        if time_limit is None:
            raise ParameterError("a time budget needs a time limit")
        if owner is not None and not getattr(owner, "supports_time_budget", False):
            name = getattr(owner, "name", type(owner).__name__)
            raise ParameterError(f"{name} has no time budget (it ends on its work budget); use budget 'work'")
    return budget


class SolverSkipped(ValueError):
    """The solver declines this problem (for example: too many variables for exhaustive search)."""


def check_problem(problem) -> IsingProblem:
    """``problem`` if it is an :class:`IsingProblem`, else a clear ``TypeError``."""
    if not isinstance(problem, IsingProblem):
        raise TypeError(f"expected an IsingProblem, got {type(problem).__name__}")
    return problem


def check_run(solver, problem, time_limit=None) -> tuple[float | None, str | None]:
    """The checks before any run, the one home of them: ``(time_limit, reason)``.

    ``problem`` must be an :class:`IsingProblem` and ``time_limit`` None or > 0 seconds (else
    ``TypeError`` / :class:`ParameterError`). ``reason`` is None when the solver takes the problem,
    else why it declines: its ``skip(problem)``, a sparse problem for a solver that does not
    declare ``accepts_sparse`` (also when ``skip`` is overridden), then, with a time limit, its
    ``skip_time_limit(problem, time_limit)``. Used by :meth:`Solver.solve` and
    :func:`solvers.harness.checked_solve` (so by ``solve``, campaigns and the kit); works for any object
    with a ``solve`` method.
    """
    check_problem(problem)
    time_limit = check_time_limit(time_limit)
    skip = getattr(solver, "skip", None)
    skipped, reason = skip(problem) if skip is not None else (False, "")
    if not skipped and problem.is_sparse and not getattr(solver, "accepts_sparse", False):
        skipped, reason = True, (f"{display_label(solver)} needs a dense Q; this problem is sparse "
                                 f"({problem.nnz} stored entries)")
    skip_time_limit = getattr(solver, "skip_time_limit", None)
    if not skipped and time_limit is not None and skip_time_limit is not None:
        skipped, reason = skip_time_limit(problem, time_limit)
    return time_limit, (reason if skipped else None)


class Deadline:
    """A monotonic clock started at construction, with an optional time limit in seconds.

    Parameters
    ----------
    time_limit : float or None
    clock : callable, optional
        Seconds as a float, monotonic; :attr:`Deadline.clock` (``time.perf_counter``) by
        default. Tests replace the class attribute (``monkeypatch.setattr(Deadline, "clock",
        staticmethod(fake))``) to make time-limit behaviour independent of the machine's load.
    """

    clock = staticmethod(time.perf_counter)

    def __init__(self, time_limit: float | None, *, clock=None, budget: str = "work"):
        if clock is not None:
            self.clock = clock
        self.start = self.clock()
        self.time_limit = time_limit
        self.budget = budget

    @property
    def time_budget(self) -> bool:
        """The run is to keep searching until the time limit (``budget="time"``)."""
        return self.budget == "time" and self.time_limit is not None

    def elapsed(self) -> float:
        return self.clock() - self.start

    def remaining(self) -> float:
        """Seconds left (``inf`` without a limit, never negative)."""
        if self.time_limit is None:
            return float("inf")
        return max(0.0, self.time_limit - self.elapsed())

    def expired(self) -> bool:
        return self.time_limit is not None and self.elapsed() >= self.time_limit


@dataclass
class SolverOutput:
    """What ``_solve`` hands back; :meth:`Solver.solve` adds the energy and the wall time.

    Parameters
    ----------
    spins : (n,) array of ±1
    status : {"ok", "timeout"}
    proven_optimal : bool
    lower_bound : float or None
    trace : list of (seconds, energy)
        Seconds since the start of ``_solve`` (``deadline.elapsed()``), in order, and the best
        energy found by then (never below the final one).
    info : dict
        JSON-able details (numbers, strings, lists, dicts).
    read_spins : (m, n) array of ±1, optional
        Each read's spins (samplers): their energies are recomputed by the harness and become the
        run's per-read results.
    """

    spins: np.ndarray
    status: str = "ok"
    proven_optimal: bool = False
    lower_bound: float | None = None
    trace: list = field(default_factory=list)
    info: dict = field(default_factory=dict)
    read_spins: np.ndarray | None = None


class Solver(Component):
    """Base class of every solver.

    Subclasses set ``name``, take **every parameter as an explicit keyword-only argument** of
    ``__init__`` and store it under the same attribute name (:class:`solvers.component.Component`
    checks both), and implement ``_solve(problem, *, seed, deadline) -> SolverOutput``.

    Class attributes
    ----------------
    name : str
        Registry name.
    exact : bool
        The solver proves optimality when it finishes (exhaustive, cpsat).
    reaches_small_optima : bool
        A heuristic expected to find the optimum of any problem with n ≤ 12 with its defaults
        (used by the conformance kit).
    requires : tuple of str
        Modules that must import (:meth:`check_available`).
    supports_time_budget : bool
        The solver can run on a time budget (``solve(..., budget="time")``): it keeps searching
        until the time limit instead of ending on its work budget.
    """

    kind: ClassVar[str] = "solver"
    exact: ClassVar[bool] = False
    reaches_small_optima: ClassVar[bool] = False
    supports_time_budget: ClassVar[bool] = False

    # ------------------------------------------------------------------ skipping

    #: The solver works on a ``scipy.sparse`` Q (:attr:`IsingProblem.is_sparse`); others decline
    #: sparse problems in :meth:`skip`.
    accepts_sparse: ClassVar[bool] = False

    def skip(self, problem: IsingProblem) -> tuple[bool, str]:
        """(True, reason) if this solver declines ``problem``.

        The base declines sparse problems unless ``accepts_sparse``; subclasses that override
        this call ``super().skip(problem)`` first.
        """
        if problem.is_sparse and not self.accepts_sparse:
            return True, f"{self.name} needs a dense Q; this problem is sparse ({problem.nnz} stored entries)"
        return False, ""

    def skip_time_limit(self, problem: IsingProblem, time_limit: float) -> tuple[bool, str]:
        """(True, reason) if a run on ``problem`` cannot be expected to end within ``time_limit``.

        For solvers with an uninterruptible first step (a model build, a sampler's conversion,
        one read or one matrix–vector pass) that is not expected to fit. The estimate is a
        priori — from n, the stored entries and the parameters at stated rates — not measured,
        so the decision does not depend on the machine's load. Called by :meth:`solve` and
        :func:`solvers.harness.checked_solve` (through :func:`check_run`) after :meth:`skip`, only with a
        time limit. Default: never.
        """
        return False, ""

    def warm_up(self) -> None:
        """Compile or load whatever is compiled lazily, so that timing never includes it."""

    # ------------------------------------------------------------------ solving

    def solve(self, problem: IsingProblem, *, time_limit: float | None = None, seed: int | None = None,
              budget: str | None = None) -> Result:
        """Minimise E(s) = sᵀQs + hᵀs + offset.

        Parameters
        ----------
        problem : IsingProblem
        time_limit : float, optional
            Seconds for the whole call; the best spins so far are returned with status
            ``timeout`` when it is reached.
        seed : int, optional
            In [0, 2³²). Without one, a seed is drawn and recorded in ``info['seed']``.
        budget : {"work", "time"}, optional
            ``"work"`` (default): the run ends on the solver's work budget. ``"time"`` (needs a
            time limit and ``supports_time_budget``): the solver searches until the time limit;
            a run that found a solution and stopped at the limit is ``ok``, not ``timeout``.
            Recorded in ``info['budget']``.

        Returns
        -------
        Result

        Raises
        ------
        SolverSkipped
            If :meth:`skip` declines the problem.
        """
        time_limit, reason = check_run(self, problem, time_limit)
        budget = check_budget(budget, time_limit, self)
        seed = resolve_seed(seed)
        if reason is not None:
            raise SolverSkipped(reason)
        deadline = Deadline(time_limit, budget=budget)
        if problem.n == 0:
            output = SolverOutput(np.zeros(0, np.int8), proven_optimal=True, lower_bound=problem.offset)
        else:
            output = self._solve(problem, seed=seed, deadline=deadline)
        wall_time = deadline.elapsed()
        spins = np.asarray(output.spins)
        if spins.shape != (problem.n,):
            raise RuntimeError(f"{self.name}: _solve returned spins of shape {spins.shape}, expected ({problem.n},)")
        info = {"seed": seed, **output.info, "budget": budget}
        status = output.status
        if budget == "time" and status == "timeout" and output.trace:
            status = "ok"  # the budget was used, as planned
        return Result(
            spins=spins,
            energy=problem.energy(spins),
            wall_time=wall_time,
            status=status,
            proven_optimal=output.proven_optimal,
            lower_bound=output.lower_bound,
            trace=output.trace,
            info=info,
            solver=self.label,
            read_spins=None if output.read_spins is None else np.asarray(output.read_spins, dtype=np.int8),
        )

    def _solve(self, problem: IsingProblem, *, seed: int, deadline: Deadline) -> SolverOutput:
        raise NotImplementedError(f"{type(self).__name__} must implement _solve")
