"""Run a solver on a problem: time it, and check everything it returns against the problem.

The harness trusts nothing a solver reports (:func:`checked_result`, also used by the
conformance kit). It measures the wall time itself, checks the spins, evaluates their energy with
:meth:`IsingProblem.energy`, and keeps what the solver claimed in ``info`` (``solver_energy``,
``solver_wall_time``). Then:

- a claim that the checks prove false makes the run ``failed``, with one line in
  ``info['error']``: spins that are not (n,) of ±1, a claimed energy that is not finite or differs
  from the spins' energy (``energy_mismatch``), a lower bound above that energy
  (``bound_violation``), read spins that are not (m, n) of ±1, or per-read energies that differ
  from their spins' (an unknown status is one too);
- per-read results count only with the spins of each read (``Result.read_spins``): their
  energies are recomputed into ``info['read_energies']`` and ``info['reads_verified']`` is set.
  Per-read energies given without their spins are removed (``info['read_energies_dropped']`` says
  why), so no read-based metric is computed for that run;
- the trace must be finite, its times ordered within [0, wall time] and its energies never below
  the final recomputed energy; otherwise it is dropped (``info['trace_dropped']`` says why);
- a run longer than its time limit by more than :func:`overrun_slack` has
  ``info['overrun_seconds']`` (wall time − limit): flagged in ``solve``, the store and the report.

Works for any object with ``solve(problem, *, time_limit, seed)``; the pre-run checks and the skip
decision are :func:`solvers.base.check_run`'s, the same as :meth:`solvers.Solver.solve`'s.

**Ties.** Spins are reported in a canonical form so that equal-energy minimizers never make
two runs differ: when h = 0, E(s) = E(−s) exactly (also in floating point: every product
changes sign twice), and the harness returns the member of {s, −s} with s₀ = +1. Solvers that
find several minimizers (the reads of neal, tabu, steepest descent; spectral's roundings) pick
:func:`canonical_minimizer`: among the candidates within :func:`recompute_tolerance` of the best,
the lexicographically smallest canonical vector (−1 < +1, spin 0 first). With h ≠ 0 there is
no sign symmetry; the lexicographically smallest minimizer is chosen without any sign change.
"""

from __future__ import annotations

import math

import numpy as np

from solvers.base import Deadline, SolverSkipped, check_budget, check_run
from solvers.component import display_label
from solvers.problem import IsingProblem
from solvers.result import SOLVER_STATUSES, Result

__all__ = ["checked_solve", "checked_result", "check_trace", "recompute_tolerance", "canonical_spins", "canonical_minimizer",
           "HarnessWarning", "OVERRUN_FRACTION", "OVERRUN_SECONDS", "overrun_slack", "overrun_seconds"]

#: A run overruns its time limit T when its wall time exceeds T + OVERRUN_FRACTION·T + OVERRUN_SECONDS
#: (10 % + 1 s: a start-up, a last read or a busy core fit, a solver that ignores its limit does not).
OVERRUN_FRACTION = 0.1
OVERRUN_SECONDS = 1.0


class HarnessWarning(UserWarning):
    """A run the harness kept with a flag: over its time limit, or with an untrusted claim dropped."""


def recompute_tolerance(problem: IsingProblem) -> float:
    """Absolute tolerance for comparing two evaluations of the same energy (1e-9 of the scale).

    Not :func:`qubo_bench.scoring.reference_tolerance`, which decides whether a run reached the
    reference optimum.
    """
    return 1e-9 * max(1.0, problem.energy_scale)


def canonical_spins(problem: IsingProblem, spins) -> np.ndarray:
    """``spins`` as int8, negated when h = 0 and s₀ = −1 (same energy, bit for bit)."""
    spins = np.asarray(spins).astype(np.int8)
    if spins.size and spins[0] == -1 and not problem.has_linear:
        spins = -spins
    return spins


def canonical_minimizer(problem: IsingProblem, samples, energies) -> int:
    """Row of ``samples`` to report: the lexicographically smallest canonical minimizer.

    Parameters
    ----------
    samples : (m, n) array of ±1
    energies : (m,) float
        Energies of the rows, recomputed from ``problem``.

    Returns
    -------
    int
        Index of the chosen row (its canonical form is :func:`canonical_spins` of it).
    """
    energies = np.asarray(energies, dtype=np.float64)
    best = float(energies.min())
    tied = np.flatnonzero(energies <= best + recompute_tolerance(problem))
    if len(tied) == 1:
        return int(tied[0])
    candidates = np.asarray(samples)[tied].astype(np.int8)  # (t, n)
    if not problem.has_linear:
        candidates = candidates * np.where(candidates[:, :1] == -1, -1, 1).astype(np.int8)
    order = np.lexsort(candidates[:, ::-1].T)  # last key is primary: spin 0 decides first
    return int(tied[order[0]])


def overrun_slack(time_limit: float) -> float:
    """Seconds a run may exceed ``time_limit`` before it counts as an overrun (10 % + 1 s)."""
    return OVERRUN_FRACTION * time_limit + OVERRUN_SECONDS


def overrun_seconds(wall_time, time_limit) -> float | None:
    """``wall_time − time_limit`` when that exceeds :func:`overrun_slack`, else None (also without a limit)."""
    if time_limit is None or wall_time is None or not math.isfinite(wall_time):
        return None
    over = float(wall_time) - float(time_limit)
    return over if over > overrun_slack(time_limit) else None


def check_trace(trace, *, wall_time: float, energy: float, tol: float) -> str | None:
    """Why ``trace`` cannot be kept, or None when it is valid.

    Valid: (time, energy) pairs of finite numbers, times non-decreasing within [0, ``wall_time``],
    no energy below ``energy`` (the final recomputed energy) by more than ``tol``.
    """
    try:
        points = np.asarray([(float(t), float(e)) for t, e in trace], dtype=np.float64).reshape(-1, 2)
    except (TypeError, ValueError):
        return "its entries are not (time, energy) pairs of numbers"
    if not len(points):
        return None
    times, energies = points[:, 0], points[:, 1]
    if not np.all(np.isfinite(points)):
        return "it holds a value that is not finite"
    if times[0] < 0 or np.any(np.diff(times) < 0):
        return "its times are not ordered from 0"
    if times[-1] > wall_time:
        return f"its last time {times[-1]:.6g} s is after the run's end ({wall_time:.6g} s)"
    if energies.min() < energy - tol:
        return f"its energy {energies.min()!r} is below the final energy {energy!r} of the returned spins"
    return None


def _number(value) -> float | None:
    """``value`` as a float (NaN when it is not a number), None for None."""
    if value is None:
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _pm1(array, shape) -> bool:
    return array.shape == shape and bool(np.all((array == 1) | (array == -1)))


def _claim_failures(problem, claimed, energy, info, tol) -> list:
    """The solver's claims that the checks prove false, one phrase each; ``info`` is updated."""
    failures = []
    status = getattr(claimed, "status", "ok")
    if status not in SOLVER_STATUSES:
        failures.append(f"it returned status {status!r} with spins (expected one of {', '.join(SOLVER_STATUSES)})")
    info["solver_energy"] = _number(getattr(claimed, "energy", math.nan))
    if not math.isfinite(info["solver_energy"]):
        failures.append(f"it reported energy {info['solver_energy']!r}, not a finite number "
                        f"(its spins' energy is {energy!r})")
    elif not abs(info["solver_energy"] - energy) <= tol:
        info["energy_mismatch"] = info["solver_energy"] - energy
        failures.append(f"it reported energy {info['solver_energy']!r}, but its spins' energy is {energy!r}")
    lower_bound = _number(getattr(claimed, "lower_bound", None))
    if lower_bound is not None and not lower_bound <= energy + tol:
        info["bound_violation"] = lower_bound - energy
        failures.append(f"its lower bound {lower_bound!r} is not a number at or below the energy {energy!r} "
                        "of its spins")
    claimed_reads = info.pop("read_energies", None)
    read_spins = getattr(claimed, "read_spins", None)
    if read_spins is None:
        if claimed_reads:
            info["read_energies_dropped"] = "per-read energies without the spins of each read cannot be checked"
        return failures
    read_spins = np.asarray(read_spins)
    if read_spins.ndim != 2 or not _pm1(read_spins, (read_spins.shape[0], problem.n)):
        failures.append(f"its read spins have shape {read_spins.shape} or values other than ±1 "
                        f"(expected (reads, {problem.n}) of ±1)")
        return failures
    energies = problem.energies(read_spins) if len(read_spins) else np.zeros(0)  # one pass over Q for all reads
    if claimed_reads is not None:
        try:
            claimed_reads = np.asarray(claimed_reads, dtype=np.float64).ravel()
        except (TypeError, ValueError):
            claimed_reads = np.full(len(energies) + 1, np.nan)  # not numbers: every one differs
        if claimed_reads.shape != energies.shape or not np.all(np.abs(claimed_reads - energies) <= tol):
            wrong = len(energies) if claimed_reads.shape != energies.shape else int(
                np.sum(~(np.abs(claimed_reads - energies) <= tol)))
            failures.append(f"{wrong} of its {len(energies)} per-read energies differ from their spins' energies")
    info["read_energies"] = energies.tolist()
    info["reads_verified"] = True
    return failures


def checked_result(problem: IsingProblem, claimed, *, wall_time: float, time_limit: float | None = None,
                   name: str = "") -> Result:
    """The :class:`Result` the harness keeps of what a solver returned (see the module docstring).

    Parameters
    ----------
    problem : IsingProblem
    claimed : Result or any object with ``spins`` (and optionally ``energy``, ``status``,
        ``trace``, ``info``, ``lower_bound``, ``proven_optimal``, ``read_spins``)
    wall_time : float
        Seconds, measured by the caller around ``solve``.
    time_limit : float, optional
    name : str
        The solver's label, for messages and ``Result.solver``.

    Returns
    -------
    Result
        ``status`` ``failed`` (spins kept when valid, message in ``info['error']``) when a check
        fails; otherwise the solver's status with the energy recomputed and the trace and reads
        kept only when verified. ``read_spins`` is not kept (their energies are, in ``info``).
    """
    info = dict(getattr(claimed, "info", {}) or {}) if isinstance(getattr(claimed, "info", {}), dict) else {}
    info["solver_wall_time"] = _number(getattr(claimed, "wall_time", math.nan))
    over = overrun_seconds(wall_time, time_limit)
    if over is not None:
        info["overrun_seconds"] = over
    solver = str(getattr(claimed, "solver", "") or name)
    spins = np.asarray(getattr(claimed, "spins", None))
    if not _pm1(spins, (problem.n,)):
        info["error"] = f"failed the harness's checks: it returned spins of shape {spins.shape} (expected ({problem.n},) of ±1)"
        return Result(np.zeros(0, np.int8), math.nan, wall_time, status="failed", info=info, solver=solver)
    spins = canonical_spins(problem, spins)
    energy = problem.energy(spins)
    tol = recompute_tolerance(problem)
    failures = _claim_failures(problem, claimed, energy, info, tol)
    trace = getattr(claimed, "trace", None) or []
    why = check_trace(trace, wall_time=wall_time, energy=energy, tol=tol)
    if why is not None:
        info["trace_dropped"] = f"the trace was dropped: {why}"
        trace = []
    if failures:
        info["error"] = "failed the harness's checks: " + "; ".join(failures)
    lower_bound = _number(getattr(claimed, "lower_bound", None))
    return Result(
        spins=spins,
        energy=energy,
        wall_time=wall_time,
        status="failed" if failures else getattr(claimed, "status", "ok"),
        proven_optimal=bool(getattr(claimed, "proven_optimal", False)) and not failures,
        lower_bound=None if lower_bound is None or failures else lower_bound,
        trace=trace,
        info=info,
        solver=solver,
    )


def _no_spins(status, wall_time, name, info) -> Result:
    return Result(np.zeros(0, np.int8), math.nan, wall_time, status=status, info=info, solver=name)


def checked_solve(solver, problem: IsingProblem, *, time_limit: float | None = None, seed: int | None = None,
        catch_errors: bool = True, budget: str | None = None) -> Result:
    """Solve ``problem`` with ``solver`` and return a checked :class:`Result`.

    Parameters
    ----------
    solver : Solver or any object with ``solve(problem, *, time_limit, seed)``
    problem : IsingProblem
    time_limit : float, optional
    seed : int, optional
    catch_errors : bool
        When True, an exception from the solver becomes a ``status="error"`` result (message in
        ``info['error']``) and a declined problem a ``status="skipped"`` one (``info['reason']``);
        when False they propagate. A ``failed`` result (:func:`checked_result`) is returned
        either way.
    budget : {"work", "time"}, optional
        Passed to ``solve`` when ``"time"`` (:data:`solvers.base.BUDGETS`; the solver must have
        ``supports_time_budget``); recorded by the harness in ``info['budget']``.

    Returns
    -------
    Result
        ``energy`` is recomputed from ``problem``; ``wall_time`` is measured around ``solve``.
    """
    name = display_label(solver)
    time_limit, reason = check_run(solver, problem, time_limit)
    budget = check_budget(budget, time_limit, solver if budget == "time" else None)
    if reason is not None:
        if not catch_errors:
            raise SolverSkipped(f"solver {name!r} skipped the problem: {reason}")
        return _no_spins("skipped", 0.0, name, {"reason": reason, "budget": budget})
    clock = Deadline.clock  # the clock of the solver's deadline and of its trace's times
    start = clock()
    try:
        extra = {"budget": budget} if budget == "time" else {}
        claimed = solver.solve(problem, time_limit=time_limit, seed=seed, **extra)
    except Exception as exc:
        if not catch_errors:
            raise
        wall_time = clock() - start
        info = {"error": f"{type(exc).__name__}: {exc}", "budget": budget}
        over = overrun_seconds(wall_time, time_limit)
        if over is not None:
            info["overrun_seconds"] = over
        return _no_spins("error", wall_time, name, info)
    wall_time = clock() - start
    result = checked_result(problem, claimed, wall_time=wall_time, time_limit=time_limit, name=name)
    result.info["budget"] = budget  # what the harness asked for, whatever the solver says
    return result
