"""Time to target from the anytime traces, and the time to solution of time-budget runs.

A run's **trace** is its list of (seconds since the solver call began, energy) improvements. Its
**set-up** is the time before the search began (``info["setup_seconds"]``: building and converting
the model, which a solver records apart), counted at most up to the trace's first point: a
solution cannot come before the search. **Search time** is trace time less the set-up.

- **Time to target** (:func:`time_to_target`): the search time at which the run was first within
  a relative gap ``target`` of its instance's E*; a trace energy below the run's recomputed final
  energy is not believed (the final energy bounds it from below).
- **TTS99 from the traces** (:func:`trace_time_to_solution`), for runs on a *time budget*, which
  all search until their limit and whose wall time is that limit whatever they found: with p(τ)
  the share of the runs within target by search time τ, restarting the solver every τ seconds
  reaches the target with probability 0.99 after τ·ln(0.01)/ln(1 − p(τ)); TTS99 is the smallest
  over the τ at which some run arrived (inf when none did). On a *work budget* TTS99 keeps the
  run-based definition of :func:`~qubo_bench.scoring.metrics.time_to_solution`.
"""

from __future__ import annotations

import math

import numpy as np

from qubo_bench.scoring.metrics import SOLUTION_STATUSES, TTS_TARGET, relative_gap, time_to_solution

__all__ = ["run_budget", "setup_time", "time_to_target", "trace_time_to_solution",
           "bootstrap_trace_time_to_solution"]


def run_budget(run) -> str:
    """``"time"`` or ``"work"``: the budget the harness recorded in the run's ``info`` (runs stored
    before budgets had a kind, and orienters, are ``"work"``)."""
    return "time" if (run.get("info") or {}).get("budget") == "time" else "work"


def setup_time(run) -> float:
    """Seconds of set-up the run recorded (``info["setup_seconds"]``), within [0, first trace time]."""
    setup = (run.get("info") or {}).get("setup_seconds")
    if not isinstance(setup, (int, float)) or isinstance(setup, bool) or not math.isfinite(setup):
        return 0.0
    trace = run.get("trace") or []
    first = float(trace[0][0]) if trace else float(run.get("wall_time") or 0.0)
    return float(min(max(setup, 0.0), max(first, 0.0)))


def time_to_target(run, target: float = 0.0) -> float:
    """Search seconds until ``run`` was within ``target`` (a relative gap) of its instance's E*.

    Parameters
    ----------
    run : dict
        A scored run record: ``status``, ``energy``, ``wall_time``, ``trace``, ``info``,
        ``reference_energy``, ``energy_scale``.
    target : float
        0 means reaching E* (within the scoring tolerance).

    Returns
    -------
    float
        inf if never (and for runs without a solution).
    """
    reference, scale = run.get("reference_energy"), run.get("energy_scale") or 1.0
    final = run.get("energy")
    if run.get("status") not in SOLUTION_STATUSES or final is None or not math.isfinite(final):
        return math.inf
    if reference is None or not math.isfinite(reference):
        return math.inf
    setup = setup_time(run)
    for t, energy in run.get("trace") or []:
        if relative_gap(max(float(energy), final), reference, scale) <= target:
            return max(0.0, float(t) - setup)
    if relative_gap(final, reference, scale) <= target:
        return max(0.0, float(run.get("wall_time") or 0.0) - setup)
    return math.inf


def trace_time_to_solution(arrivals, target: float = TTS_TARGET) -> float:
    """TTS from the search times at which runs reached the target (inf: never).

    Parameters
    ----------
    arrivals : (r,) float
        :func:`time_to_target` of each run (inf for those that never arrived).
    target : float
        Wanted overall success probability.

    Returns
    -------
    float
        min over arrival times τ of :func:`time_to_solution` (τ, p(τ)), p(τ) the share of runs
        arrived by τ; inf when no run arrived, NaN without runs.
    """
    arrivals = np.sort(np.asarray(arrivals, dtype=np.float64))
    if arrivals.size == 0:
        return math.nan
    finite = arrivals[np.isfinite(arrivals)]
    if finite.size == 0:
        return math.inf
    shares = np.arange(1, finite.size + 1) / arrivals.size  # p just after each arrival
    return float(min(time_to_solution(tau, p, target) for tau, p in zip(finite, shares)))


def bootstrap_trace_time_to_solution(arrivals, *, target: float = TTS_TARGET, n_boot: int = 1000,
                                     confidence: float = 0.95, seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of :func:`trace_time_to_solution` over the runs (resampled
    with replacement; deterministic for a seed; order statistics, as
    :func:`~qubo_bench.scoring.metrics.bootstrap_time_to_solution`)."""
    arrivals = np.asarray(arrivals, dtype=np.float64)
    if arrivals.size == 0:
        return (math.nan, math.nan)
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, arrivals.size, size=(n_boot, arrivals.size))  # (n_boot, r)
    tts = np.sort([trace_time_to_solution(arrivals[row], target) for row in picks])
    alpha = (1.0 - confidence) / 2.0
    return (float(tts[int(math.floor(alpha * (n_boot - 1)))]), float(tts[int(math.ceil((1.0 - alpha) * (n_boot - 1)))]))
