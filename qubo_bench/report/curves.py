"""Curve data for the report's figures, computed from scored runs (no drawing here).

Every function takes the outputs of :mod:`qubo_bench.scoring` (scored run records and the per
(instance, solver) rows of :func:`~qubo_bench.scoring.solver_instance_table`) and returns a
:class:`~qubo_bench.report.curves_data.Curve`. Success, TTS99 and gaps are never recomputed here.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

from qubo_bench.report.curves_data import Curve, Series
from qubo_bench.scoring.sizes import nominal_size
from qubo_bench.values import is_missing

__all__ = [
    "solver_rows",
    "performance_profile",
    "performance_profiles_by_size",
    "tts_vs_n",
    "gap_vs_n",
    "success_vs_n",
    "gap_distribution",
    "accuracy_vs_gap",
    "assembly_time_vs_n",
    "n_bins",
]

#: At most this many distinct sizes are plotted point by point; beyond it sizes are binned.
MAX_SIZE_POINTS = 12

#: The x axis of the figures against problem size.
SIZE_AXIS = {"xlabel": "n (patches = spins)", "xscale": "log"}
#: The x axis of the figures against the relative optimality gap (linear below 1e-6).
GAP_AXIS = {"xlabel": "relative gap (E − E*)/|E*|", "xscale": "symlog"}


def solver_rows(pair_rows):
    """The rows of QUBO solvers only (orienters have no energy and no TTS)."""
    return [r for r in pair_rows if r.get("kind", "solver") == "solver"]


def _present_by_solver(records, *columns) -> dict:
    """Per solver label: the tuples of ``columns`` of the records in which no value is missing."""
    per_solver = defaultdict(list)
    for record in records:
        values = tuple(record.get(column) for column in columns)
        if not any(is_missing(v) for v in values):
            per_solver[record["solver"]].append(values)
    return per_solver


def _finite(values):
    values = np.asarray(values, dtype=np.float64)
    return values[np.isfinite(values)]


def performance_profiles_by_size(pair_rows, *, measure="tts99") -> list:
    """One performance profile per nominal size (:func:`~qubo_bench.scoring.sizes.nominal_size`),
    over the instances of that size only: the panels of a campaign whose budgets follow n.

    Returns
    -------
    list of Curve
        Sizes ascending; each titled ``n ≈ SIZE (K of M instances)``: the profile counts the K
        instances that some solver solved, of the M of that size.
    """
    by_size = defaultdict(list)
    for row in solver_rows(pair_rows):
        if row.get("n") is not None:
            by_size[nominal_size(int(row["n"]))].append(row)
    panels = []
    for size in sorted(by_size):
        curve = performance_profile(by_size[size], measure=measure)
        instances = len({row["instance_key"] for row in by_size[size]})
        counted = curve.title.rsplit(", ", 1)[-1].split(" ")[0]  # the instances some solver solved
        curve.title = f"n ≈ {size} ({counted} of {instances} instances)"
        panels.append(curve)
    return panels


def performance_profile(pair_rows, *, measure="tts99") -> Curve:
    """Dolan–Moré performance profiles of the solvers on ``measure`` (smaller is better).

    For instance p and solver s, r_ps = t_ps / min_s t_ps; ρ_s(τ) is the share of instances with
    r_ps ≤ τ. A solver that never reached the optimum on p has t_ps = inf and never counts.
    Instances where no solver reached it are left out.

    Parameters
    ----------
    pair_rows : list of dict
        :func:`~qubo_bench.scoring.solver_instance_table` rows.
    measure : str
        The column compared, ``tts99`` by default.

    Returns
    -------
    Curve
    """
    rows = solver_rows(pair_rows)
    by_instance = defaultdict(dict)
    for row in rows:
        value = row.get(measure)
        by_instance[row["instance_key"]][row["solver"]] = math.inf if is_missing(value) else value
    solvers = sorted({row["solver"] for row in rows})
    ratios = defaultdict(list)
    for values in by_instance.values():
        best = min(values.values())
        if not math.isfinite(best) or best < 0:
            continue
        for solver in solvers:
            t = values.get(solver, math.inf)
            # A zero best time (timer resolution) makes every ratio of a zero time 1.
            ratios[solver].append(1.0 if t == best else (t / best if best > 0 else math.inf))
    n_problems = len(next(iter(ratios.values()), []))
    if n_problems == 0:
        solvers = []
    finite = _finite([r for rs in ratios.values() for r in rs])
    tau_max = max(2.0, float(finite.max()) * 1.25) if finite.size else 2.0
    series = []
    for solver in solvers:
        r = np.sort(np.asarray(ratios[solver], dtype=np.float64))
        taus = np.unique(np.r_[1.0, r[np.isfinite(r)], tau_max])
        rho = np.searchsorted(r, taus, side="right") / n_problems
        series.append(Series(solver, taus, rho))
    return Curve(
        name="performance_profile",
        title=f"Performance profile ({measure.upper()}, {n_problems} instances)",
        xlabel="τ (ratio to the best solver's " + measure.upper() + ")",
        ylabel="share of instances within τ",
        series=series,
        kind="step",
        xscale="log",
        ylim=(0.0, 1.02),
        note="Dolan–Moré: ρ(τ) = share of instances on which the solver is within a factor τ of the "
             "best; a solver that never reached E* on an instance never counts there.",
    )


def n_bins(sizes, max_points=MAX_SIZE_POINTS):
    """Group sizes for plotting: their nominal sizes (1, 2, 3, 5 × 10^k,
    :func:`~qubo_bench.scoring.sizes.nominal_size`), or geometric bins when there are more than
    ``max_points`` of those.

    Returns
    -------
    centers : (b,) float
        The representative n of each bin (the geometric mean of its members).
    which : dict
        n -> bin index.
    """
    distinct = np.unique(np.asarray(list(sizes), dtype=np.float64))
    nominal = sorted({nominal_size(int(n)) for n in distinct})
    if len(nominal) <= max_points:
        # Instances made for a few target sizes (n = 939 and 1 000, of two families): one point per
        # target, so that a solver's line joins sizes rather than zigzagging between families.
        return np.asarray(nominal, dtype=np.float64), {float(n): nominal.index(nominal_size(int(n))) for n in distinct}
    edges = np.geomspace(distinct.min(), distinct.max() * (1 + 1e-9), max_points + 1)
    index = np.clip(np.searchsorted(edges, distinct, side="right") - 1, 0, max_points - 1)
    used = np.unique(index)
    remap = {b: k for k, b in enumerate(used)}
    centers = np.array([np.exp(np.log(distinct[index == b]).mean()) for b in used])
    return centers, {float(n): remap[b] for n, b in zip(distinct, index)}


def _median_by_size(pair_rows, key, lo_key=None, hi_key=None):
    """Per QUBO solver: the median of ``key`` (and of the band columns) over the instances of each size
    bin, leaving out the rows where ``key`` is missing."""
    rows = [r for r in solver_rows(pair_rows) if r.get("n") is not None and not is_missing(r.get(key))]
    centers, which = n_bins(r["n"] for r in rows)
    per_solver = defaultdict(lambda: defaultdict(list))
    for row in rows:
        per_solver[row["solver"]][which[float(row["n"])]].append(row)
    series = []
    for solver in sorted(per_solver):
        bins = sorted(per_solver[solver])
        def med(column):
            return np.array([np.median([r[column] for r in per_solver[solver][b]]) for b in bins])
        series.append(Series(solver, centers[bins], med(key),
                             med(lo_key) if lo_key else None, med(hi_key) if hi_key else None))
    return series


def tts_vs_n(pair_rows) -> Curve:
    """TTS99 against the number of patches n per solver, with the bootstrap confidence band.

    The line is the median TTS99 over the instances of each size; the band is the median of their
    95 % bootstrap interval endpoints. Sizes where the median is infinite (the optimum was not
    reached in most instances) leave a gap in the line.
    """
    return Curve(
        name="tts_vs_n",
        title="Time to solution (99 %) against problem size",
        ylabel="TTS99 [s]",
        series=_median_by_size(pair_rows, "tts99", "tts99_low", "tts99_high"),
        yscale="log",
        **SIZE_AXIS,
        note="Median over instances of each size; band: median of the per-instance 95 % bootstrap "
             "intervals, clipped at the top where unbounded (p = 0 in some resamples). Gaps: TTS99 = ∞.",
    )


def gap_vs_n(pair_rows) -> Curve:
    """The relative gap to E* against n, per solver: the median over the instances of each size of
    the per-instance mean gap (runs with a solution)."""
    return Curve(
        name="gap_vs_n",
        title="Gap to E* against problem size",
        ylabel="median gap (E − E*)/|E*|",
        series=_median_by_size(pair_rows, "mean_gap"),
        yscale="symlog",
        **SIZE_AXIS,
        note="Median over the instances of each size of the mean gap of the solver's runs with a solution "
             "(E* = best energy any run found, or a proof); y linear below 1e-6, 0 = at E*.",
    )


def success_vs_n(pair_rows) -> Curve:
    """Success probability (share of runs reaching E*) against n, per solver (median over instances)."""
    return Curve(
        name="success_vs_n",
        title="Success probability against problem size",
        ylabel="P(run reaches E*)",
        series=_median_by_size(pair_rows, "success_probability"),
        ylim=(-0.03, 1.03),
        **SIZE_AXIS,
        note="Median over the instances of each size of the share of runs with E ≤ E* + tolerance.",
    )


def gap_distribution(scored_runs) -> Curve:
    """Empirical distribution function of the relative optimality gap, per solver, over all runs."""
    per_solver = {s: [g for g, in gaps] for s, gaps in _present_by_solver(solver_rows(scored_runs), "gap").items()}
    series = []
    # Every distribution is drawn out to the largest gap of any solver, so that a solver whose runs
    # all have gap 0 shows as a line at 1 rather than a single point.
    right = max((max(g) for g in per_solver.values()), default=0.0) or 1.0
    for solver in sorted(per_solver):
        gaps = np.sort(per_solver[solver])
        values = np.unique(gaps)
        shares = np.searchsorted(gaps, values, side="right") / gaps.size
        if values[-1] < right:
            values, shares = np.r_[values, right], np.r_[shares, 1.0]
        series.append(Series(solver, values, shares))
    return Curve(
        name="gap_distribution",
        title="Distribution of the optimality gap over runs",
        ylabel="share of runs with gap ≤ x",
        series=series,
        kind="step",
        ylim=(0.0, 1.02),
        **GAP_AXIS,
        note="Runs without a solution (hard timeouts, errors) are left out. x-axis linear below 1e-6.",
    )


def accuracy_vs_gap(scored_runs) -> Curve:
    """Ground-truth accuracy (as output) against the relative energy gap, one point per run."""
    per_solver = _present_by_solver(scored_runs, "gap", "accuracy")
    series = [Series(s, [g for g, _ in pts], [a for _, a in pts]) for s, pts in sorted(per_solver.items())]
    return Curve(
        name="accuracy_vs_gap",
        title="Ground-truth accuracy against the energy gap",
        ylabel="area-weighted accuracy (sign by w)",
        series=series,
        kind="scatter",
        ylim=(-0.03, 1.03),
        **GAP_AXIS,
        note="One point per run on instances with ground truth. Accuracy < 1 at gap 0 is the energy's "
             "own error (argmin E ≠ truth).",
    )


def assembly_time_vs_n(assembly_rows) -> Curve:
    """Assembly wall time against n, one point per instance as the campaign stored it, a series per
    method and dimension.

    The report re-times nothing: a comparison of the assembly methods on the same instances is
    ``benchmarks/bench_assembly.py``'s job.

    Parameters
    ----------
    assembly_rows : list of dict
        One row per instance with ``method``, ``n``, ``assembly_time`` (seconds) and optionally ``dim``.
    """
    per_series = defaultdict(list)
    for r in assembly_rows:
        if r.get("assembly_time") is not None and r.get("n"):
            label = r["method"] + (f", {r['dim']}D" if r.get("dim") else "")
            per_series[label].append((r["n"], r["assembly_time"]))
    series = [Series(label, *zip(*sorted(points))) for label, points in sorted(per_series.items())]
    return Curve(
        name="assembly_time_vs_n",
        title="Assembly time against problem size",
        xlabel="n (patches)",
        ylabel="assembly wall time [s]",
        series=series,
        kind="scatter",
        xscale="log",
        yscale="log",
        note="One point per instance: the wall time of patch extraction plus assembly that the campaign "
             "recorded with its one method (wall clock: depends on the machine and its load). Comparing "
             "methods is benchmarks/bench_assembly.py's job.",
    )
