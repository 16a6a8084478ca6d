"""Run a solver on a problem: time it, and recompute the energy from the problem.

The harness trusts nothing a solver reports. It measures the wall time itself, checks the spins,
evaluates their energy with :meth:`IsingProblem.energy`, and keeps what the solver claimed in
``info`` (``solver_energy``, ``solver_wall_time``) with a flag when a claim is inconsistent
(``energy_mismatch``, ``bound_violation``). Works for any object with ``solve(problem, *,
time_limit, seed)``; ``skip(problem)`` and, with a time limit, ``skip_time_limit(problem,
time_limit)`` are honoured when present.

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
import time

import numpy as np

from solvers._params import check_time_limit
from solvers.base import SolverSkipped, check_budget, check_problem
from solvers.component import display_label
from solvers.problem import IsingProblem
from solvers.result import Result

__all__ = ["run", "recompute_tolerance", "canonical_spins", "canonical_minimizer"]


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



def _no_spins(status, wall_time, name, info) -> Result:
    return Result(np.zeros(0, np.int8), math.nan, wall_time, status=status, info=info, solver=name)


def run(solver, problem: IsingProblem, *, time_limit: float | None = None, seed: int | None = None,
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
        when False they propagate.
    budget : {"work", "time"}, optional
        Passed to ``solve`` when ``"time"`` (:data:`solvers.base.BUDGETS`; the solver must have
        ``supports_time_budget``); recorded by the harness in ``info['budget']``.

    Returns
    -------
    Result
        ``energy`` is recomputed from ``problem``; ``wall_time`` is measured around ``solve``.
    """
    check_problem(problem)
    time_limit = check_time_limit(time_limit)
    budget = check_budget(budget, time_limit, solver if budget == "time" else None)
    name = display_label(solver)
    skip = getattr(solver, "skip", None)
    if problem.is_sparse and not getattr(solver, "accepts_sparse", False):
        skip = lambda _: (True, f"{name} does not declare accepts_sparse; this problem is sparse")  # noqa: E731
    if skip is not None:
        skipped, reason = skip(problem)
        skip_time_limit = getattr(solver, "skip_time_limit", None)
        if not skipped and time_limit is not None and skip_time_limit is not None:
            skipped, reason = skip_time_limit(problem, time_limit)
        if skipped:
            if not catch_errors:
                raise SolverSkipped(f"solver {name!r} skipped the problem: {reason}")
            return _no_spins("skipped", 0.0, name, {"reason": reason, "budget": budget})
    start = time.perf_counter()
    try:
        extra = {"budget": budget} if budget == "time" else {}
        claimed = solver.solve(problem, time_limit=time_limit, seed=seed, **extra)
    except Exception as exc:
        if not catch_errors:
            raise
        wall_time = time.perf_counter() - start
        return _no_spins("error", wall_time, name, {"error": f"{type(exc).__name__}: {exc}", "budget": budget})
    wall_time = time.perf_counter() - start

    spins = np.asarray(getattr(claimed, "spins", None))
    if spins.shape != (problem.n,) or not np.all((spins == 1) | (spins == -1)):
        message = f"solver returned spins of shape {spins.shape} (expected ({problem.n},) of ±1)"
        if not catch_errors:
            raise RuntimeError(f"{name}: {message}")
        return _no_spins("error", wall_time, name, {"error": message, "budget": budget})

    spins = canonical_spins(problem, spins)
    energy = problem.energy(spins)
    info = dict(getattr(claimed, "info", {}) or {})
    info["solver_energy"] = float(getattr(claimed, "energy", math.nan))
    info["solver_wall_time"] = float(getattr(claimed, "wall_time", math.nan))
    info["budget"] = budget  # what the harness asked for, whatever the solver says
    tol = recompute_tolerance(problem)
    if not abs(info["solver_energy"] - energy) <= tol:
        info["energy_mismatch"] = info["solver_energy"] - energy
    lower_bound = getattr(claimed, "lower_bound", None)
    if lower_bound is not None and lower_bound > energy + tol:
        info["bound_violation"] = float(lower_bound) - energy
    return Result(
        spins=spins,
        energy=energy,
        wall_time=wall_time,
        status=getattr(claimed, "status", "ok"),
        proven_optimal=bool(getattr(claimed, "proven_optimal", False)),
        lower_bound=lower_bound,
        trace=list(getattr(claimed, "trace", []) or []),
        info=info,
        solver=str(getattr(claimed, "solver", "") or name),
    )
