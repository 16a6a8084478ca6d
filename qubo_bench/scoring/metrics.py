"""Per-run quantities: energy scale and tolerance, relative gap, success, TTS99 and its bootstrap.

Definitions (MATH.md §8, docs/campaigns.md):

- **Energy tolerance** ``tol = max(ENERGY_RTOL·|E*|, ENERGY_ATOL·scale)``, where ``scale`` is the
  instance's energy scale Σ|Q_ij| + Σ|h_i| + |offset| (it bounds |E(s)| for every s).
- **Relative gap** ``(E − E*)/|E*|``; when |E*| ≤ tol (E* = 0 up to round-off, common for
  Dirichlet energies of well-closed shapes) the gap is ``(E − E*)/scale`` instead, so it stays
  finite and comparable. Gaps within the tolerance are reported as 0. (Not
  :attr:`solvers.Result.bound_gap`, which is the absolute gap to a solver's own lower bound.)
- **Success**: a run *reached* E* when E ≤ E* + tol.
- **TTS99**: with success probability p per run and mean time t per run,
  ``t·ln(1 − 0.99)/ln(1 − p)``; p = 0 gives inf, and p ≥ 0.99 gives t (one run is needed).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ENERGY_RTOL", "ENERGY_ATOL", "TTS_TARGET", "SOLUTION_STATUSES", "FAILURE_STATUSES", "energy_scale", "reference_tolerance",
           "relative_gap", "reached_reference", "success_probability", "time_to_solution",
           "bootstrap_time_to_solution"]

#: Relative tolerance on energies when deciding whether a run reached the reference optimum.
ENERGY_RTOL = 1e-9
#: Absolute tolerance, as a fraction of the instance's energy scale (used when E* ≈ 0).
ENERGY_ATOL = 1e-12
#: Target probability of time to solution.
TTS_TARGET = 0.99
#: Statuses whose energy is a valid solution (a solver that honoured its own time limit reports
#: ``timeout`` together with the best solution it found).
SOLUTION_STATUSES = ("ok", "timeout")
#: Statuses of runs that ended without a result to score: ``failed`` (the harness proved a claim
#: false, :mod:`solvers.harness`) and ``error`` (the solver raised or its process died). They are
#: counted, with their messages, but left out of the statistics.
FAILURE_STATUSES = ("failed", "error")


def energy_scale(problem, h=None) -> float:
    """The instance's energy scale: :attr:`IsingProblem.energy_scale` (Σ|Q_ij| + Σ|h_i| + |offset|).

    Parameters
    ----------
    problem : IsingProblem or (n, n) float
        The problem, or its coupling matrix Q (then ``h`` may give the fields).
    h : (n,) float, optional

    Returns
    -------
    scale : float
        1.0 for an all-zero problem, so that it can always divide.
    """
    if not hasattr(problem, "energy_scale"):
        from solvers.problem import IsingProblem

        problem = IsingProblem(problem, h)
    scale = float(problem.energy_scale)
    return scale if scale > 0.0 else 1.0


def reference_tolerance(reference: float, scale: float) -> float:
    """Tolerance below which two energies near ``reference`` are considered equal."""
    return max(ENERGY_RTOL * abs(reference), ENERGY_ATOL * scale)


def relative_gap(energy: float, reference: float, scale: float) -> float:
    """Optimality gap of ``energy`` relative to the reference optimum.

    ``(E − E*)/|E*|``; when |E*| is within the tolerance of zero, ``(E − E*)/scale``. Gaps
    within the tolerance are 0 (never slightly negative from round-off). A missing energy
    (None or NaN) gives NaN.
    """
    if energy is None or reference is None or not math.isfinite(energy) or not math.isfinite(reference):
        return math.nan
    tol = reference_tolerance(reference, scale)
    difference = energy - reference
    if abs(difference) <= tol:
        return 0.0
    denominator = abs(reference) if abs(reference) > tol else scale
    return difference / denominator


def reached_reference(energy: float, reference: float, scale: float) -> bool:
    """True when ``energy`` ≤ E* + tolerance (False for a missing energy)."""
    if energy is None or reference is None or not math.isfinite(energy) or not math.isfinite(reference):
        return False
    return energy <= reference + reference_tolerance(reference, scale)


def success_probability(successes) -> float:
    """Share of runs that succeeded; NaN when there are no runs."""
    successes = np.asarray(successes, dtype=bool)
    return float(successes.mean()) if successes.size else math.nan


def time_to_solution(time_per_run: float, p: float, target: float = TTS_TARGET) -> float:
    """Expected time to reach the optimum with probability ``target`` by independent repeats.

    Parameters
    ----------
    time_per_run : float
        Mean wall time of one run (seconds).
    p : float
        Success probability of one run.
    target : float
        Wanted overall success probability.

    Returns
    -------
    tts : float
        ``t·ln(1 − target)/ln(1 − p)``; inf when p = 0, ``t`` when p ≥ target (at least one run is
        always needed), NaN when p is NaN.
    """
    if not 0.0 < target < 1.0:
        raise ValueError(f"target must lie in (0, 1), got {target}")
    if p is None or math.isnan(p):
        return math.nan
    if p <= 0.0:
        return math.inf
    if p >= target:
        return float(time_per_run)
    return float(time_per_run) * math.log(1.0 - target) / math.log(1.0 - p)


def bootstrap_time_to_solution(
    times, successes, *, target: float = TTS_TARGET, n_boot: int = 1000, confidence: float = 0.95, seed: int = 0
) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of TTS over the runs of one solver on one instance.

    Runs are resampled with replacement; each resample gives a success probability and a mean
    time, hence a TTS. With a single run, or all runs alike, the interval collapses to the point
    estimate (inf when no run succeeded).

    Parameters
    ----------
    times : (r,) float
        Wall time of each run.
    successes : (r,) bool
        Whether each run reached the reference optimum.
    target, n_boot, confidence : float, int, float
        TTS target probability, number of resamples, coverage of the interval.
    seed : int
        Seed of the resampling (the interval is deterministic for a given seed).

    Returns
    -------
    (low, high) : tuple of float
    """
    times = np.asarray(times, dtype=np.float64)
    successes = np.asarray(successes, dtype=bool)
    if times.shape != successes.shape or times.ndim != 1:
        raise ValueError("times and successes must be 1-D arrays of the same length")
    if times.size == 0:
        return (math.nan, math.nan)
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, times.size, size=(n_boot, times.size))  # (n_boot, r)
    p = successes[picks].mean(axis=1)
    t = times[picks].mean(axis=1)
    tts = np.sort([time_to_solution(ti, pi, target) for ti, pi in zip(t, p)])
    # Order statistics rather than interpolated percentiles: interpolating towards inf gives NaN.
    alpha = (1.0 - confidence) / 2.0
    low = tts[int(math.floor(alpha * (n_boot - 1)))]
    high = tts[int(math.ceil((1.0 - alpha) * (n_boot - 1)))]
    return (float(low), float(high))

