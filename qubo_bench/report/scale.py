"""The scale report's numbers: time to target from the anytime traces, best energies, winners.

Pure functions of scored run records (:func:`qubo_bench.scoring.score_runs`) and instance records;
nothing here reads a file or draws (:mod:`qubo_bench.report.scale_section` writes and draws).

- Runs are grouped by **solver label** (``solver``): the scale campaign gives every solver one
  entry whose budget is a rule of n, so a label is a solver at every size.
- An instance's **size** is its number of spins rounded to the nearest of 1, 2, 3, 5 × 10^k on a log
  scale (:func:`~qubo_bench.scoring.sizes.nominal_size`): n = 939 and n = 1 000 are both "1000".
- The **reference** E* of an instance is :func:`qubo_bench.scoring.reference_optima`'s: the best
  energy any solver found, or a proven optimum where one exists.
- A run is **within x** of E* at search time t when its best energy so far, read from its trace
  ``[(seconds, energy), ...]``, has :func:`qubo_bench.scoring.relative_gap` ≤ x (the gap is relative
  to |E*|, or to the energy scale when E* = 0): :func:`qubo_bench.scoring.time_to_target`, which
  every report uses (the set-up a solver records is not counted; a trace energy below the run's
  recomputed final energy is not believed).
- Rows skipped by a campaign rule, which stores of older campaigns hold (runs no longer store
  them: the planner leaves them out), are left out; a solver's own decline (``skip()``) counts as
  a run that never reaches any target.
"""

from __future__ import annotations

import math
import re
from collections import defaultdict

import numpy as np

from qubo_bench.report.curves_data import Curve, Series
from qubo_bench.scoring.sizes import nominal_size
from qubo_bench.scoring.traces import time_to_target
from qubo_bench.values import is_missing

__all__ = [
    "SCALE_CAMPAIGN_PREFIX",
    "TARGETS",
    "is_rule_skip",
    "scale_runs",
    "time_to_target_curve",
    "target_name",
    "target_title",
    "best_energy_rows",
    "solver_rank",
    "winner_rows",
    "gap_pivot_rows",
    "difficulty_rows",
]

#: Campaigns whose runs the scale sections describe (``scale``, ``scale-small``, ...).
SCALE_CAMPAIGN_PREFIX = "scale"
#: Target gaps of the time-to-target figures: reaching E* itself, and within 1 %.
TARGETS = (0.0, 0.01)

_RULE_SKIP = re.compile(
    r"^(n = \d+ [<>] (max|min)_n = \d+|family \S+ not in \[.*\]|dimension \S+ not in \[.*\]"
    r"|orienters need geometry|the orienter takes dimension .*)$"
)
#: Seconds at which the time axis of the time-to-target curves starts at the latest.
MIN_TIME = 1e-4


def is_rule_skip(run) -> bool:
    """True for a row the campaign skipped by one of its rules (max_n, min_n, families, dims)."""
    return run.get("status") == "skipped" and bool(_RULE_SKIP.match(run.get("message") or ""))


def scale_runs(scored_runs, prefix: str = SCALE_CAMPAIGN_PREFIX) -> list:
    """QUBO solver runs of the scale campaigns, without the rows skipped by campaign rules."""
    return [r for r in scored_runs if str(r.get("campaign") or "").startswith(prefix)
            and r.get("kind", "solver") == "solver" and not is_rule_skip(r)]


def target_name(target: float) -> str:
    """``best`` for E* itself, ``1pct`` for within 1 %: the file-name part of a target."""
    return "best" if target == 0 else f"{target * 100:g}pct"


def target_title(target: float) -> str:
    """``Share of runs that reach E*`` (or get within x of it), against time."""
    what = "reach E*" if target == 0 else f"get within {target:.0%} of E*"
    return f"Share of runs that {what}, against time, per size"


def time_to_target_curve(runs, size: int, target: float) -> Curve:
    """Share of runs within ``target`` of E* against time, per solver, at one nominal size.

    Parameters
    ----------
    runs : list of dict
        :func:`scale_runs` output.
    size : int
        A :func:`nominal_size`.
    target : float
        Relative gap (0: E* itself).

    Returns
    -------
    Curve
        Step series, one per solver label; y is the share of the solver's runs at that size (all
        families, all seeds; declines and failures count as never), x the seconds since the solver
        call began. Titled by the size (the panels of one figure per target).
    """
    sized = [r for r in runs if nominal_size(int(r["n"])) == size]
    groups = defaultdict(list)
    for run in sized:
        groups[run["solver"]].append(run)
    arrivals = {solver: np.sort([time_to_target(r, target) for r in group]) for solver, group in groups.items()}
    finite = np.concatenate([t[np.isfinite(t)] for t in arrivals.values()] + [np.empty(0)])
    # Log time axis: arrivals at 0 s (timer resolution) are drawn at the floor.
    floor = max(MIN_TIME, float(finite[finite > 0].min()) / 2 if (finite > 0).any() else MIN_TIME)
    end = max([floor * 2, *finite.tolist(), *[float(r.get("wall_time") or 0.0) for r in sized]]) * 1.05
    series = []
    for solver in sorted(groups):
        times = arrivals[solver]
        hits = np.maximum(times[np.isfinite(times)], floor)
        share = np.arange(1, hits.size + 1) / len(times)
        # A step at every arrival, from 0 at the floor to the share that ever arrived at the end.
        x = np.concatenate([[floor], hits, [end]])
        y = np.concatenate([[0.0], share, [share[-1] if share.size else 0.0]])
        series.append(Series(solver, x, y))
    return Curve(
        name=f"time_to_target_n{size}_{target_name(target)}",
        title=f"n ≈ {size} ({len({r['instance_key'] for r in sized})} instances, {len(sized)} runs)",
        xlabel="time since the solver call began [s]",
        ylabel="share of runs",
        series=series,
        kind="step",
        xscale="log",
        ylim=(-0.02, 1.02),
        note="From the stored anytime traces (times as the solvers report them: per batch of reads for the "
             "dimod samplers); E* = best energy any solver found (or a proof); gap relative to |E*| (to the "
             "energy scale when E* = 0). Declines and failed runs count as never.",
    )


def _median(values) -> float:
    values = [v for v in values if not is_missing(v)]
    return float(np.median(values)) if values else math.nan


def best_energy_rows(runs, instances) -> list:
    """One row per (instance, solver): the best energy, gaps, share reaching E*, time to E*.

    Returns
    -------
    list of dict
        ``family``, ``size``, ``n``, ``instance``, ``instance_key``, ``solver``, ``runs``, ``declined`` (the solver's own skips),
        ``failed`` (errors and hard timeouts), ``best_energy``, ``reference_energy``, ``best_gap``,
        ``median_gap``, ``reached`` (share of runs reaching E*), ``median_time_to_best`` (seconds, over
        the runs that reached E*; inf when none did).
    """
    groups = defaultdict(list)
    for run in runs:
        groups[(run["instance_key"], run["solver"])].append(run)
    rows = []
    for (key, solver), group in groups.items():
        energies = [r["energy"] for r in group if r.get("status") in ("ok", "timeout") and r.get("energy") is not None
                    and math.isfinite(r["energy"])]
        solved = [r for r in group if r.get("status") in ("ok", "timeout") and r.get("energy") is not None]
        times = [time_to_target(r, 0.0) for r in group]
        reached = [t for t in times if math.isfinite(t)]
        record = instances.get(key, {})
        n = int(group[0]["n"])
        best = min(energies) if energies else math.nan
        rows.append({
            "family": group[0].get("family") or record.get("family"),
            "size": nominal_size(n),
            "n": n,
            "instance": group[0].get("instance") or record.get("label"),
            "instance_key": key,
            "solver": solver,
            "runs": len(group),
            "declined": sum(r.get("status") == "skipped" for r in group),
            "failed": sum(r.get("status") in ("failed", "error") or (r.get("status") == "timeout" and r.get("energy") is None)
                          for r in group),
            "best_energy": best,
            "reference_energy": group[0].get("reference_energy", math.nan),
            "best_gap": min((r["gap"] for r in solved if not math.isnan(r.get("gap", math.nan))), default=math.nan),
            "median_gap": _median([r.get("gap") for r in solved]),
            "reached": len(reached) / len(group),
            "median_time_to_best": float(np.median(reached)) if reached else math.inf,
        })
    rows.sort(key=lambda r: (r["size"], r["family"] or "", r["n"], r["solver"]))
    return rows


def solver_rank(row) -> tuple:
    """Sort key of a solver on an instance or a cell (best first): the larger share of runs at E*
    (``reached``), then the lower ``median_time_to_best``, then the lower ``median_gap``, then the name."""
    gap = row["median_gap"]
    return (-row["reached"], row["median_time_to_best"], math.inf if math.isnan(gap) else gap, row["solver"])


def winner_rows(best_rows) -> list:
    """Per (size, family): the solver that wins, and how.

    The winner reaches E* in the largest share of its runs; ties go to the lower median time to E*,
    then to the lower median gap. With no run at E* (only when E* is a bound no run met) the lowest
    median gap wins.

    Returns
    -------
    list of dict
        ``size``, ``family``, ``n``, ``winner``, ``reached``, ``median_time_to_best``, ``runner_up``,
        ``also_reaching`` (other solvers with at least one run at E*, comma-separated).
    """
    groups = defaultdict(list)
    for row in best_rows:
        groups[(row["size"], row["family"], row["n"])].append(row)
    out = []
    for (size, family, n), rows in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1] or "", kv[0][2])):
        ranked = sorted(rows, key=solver_rank)
        winner = ranked[0]
        out.append({
            "size": size,
            "family": family,
            "n": n,
            "winner": winner["solver"],
            "reached": winner["reached"],
            "median_time_to_best": winner["median_time_to_best"],
            "runner_up": ranked[1]["solver"] if len(ranked) > 1 else None,
            "also_reaching": ", ".join(r["solver"] for r in ranked[1:] if r["reached"] > 0),
        })
    return out


def gap_pivot_rows(best_rows) -> tuple:
    """The median gap of every solver side by side, one row per (size, family).

    Returns
    -------
    solvers : list of str
        Column order (sorted).
    rows : list of dict
        ``size``, ``family``, ``n``, ``reference_energy`` and one key per solver: its median gap
        (NaN when it declined or failed in every run).
    """
    solvers = sorted({row["solver"] for row in best_rows})
    groups = {}
    for row in best_rows:
        key = (row["size"], row["family"], row["n"])
        entry = groups.setdefault(key, {"size": row["size"], "family": row["family"], "n": row["n"],
                                        "reference_energy": row["reference_energy"]})
        entry[row["solver"]] = row["median_gap"]
    rows = [groups[key] for key in sorted(groups, key=lambda k: (k[0], k[1] or "", k[2]))]
    for row in rows:
        for solver in solvers:
            row.setdefault(solver, math.nan)
    return solvers, rows


def difficulty_rows(best_rows, runs) -> list:
    """Per (family, size): how hard the instance was for the solvers, and whether E* is certified.

    A solver *ran* when at least one of its runs returned a solution (declines and failures do not
    count). The instance is **easy** when at least half of the solvers that ran reached E* in every
    run and at least two did, **hard** when at most one solver reached E* in any run, and **mixed**
    otherwise.

    Parameters
    ----------
    best_rows : list of dict
        :func:`best_energy_rows`.
    runs : list of dict
        The scored runs (:func:`scale_runs`), for the certified gaps of E* (``certified_gap`` of a
        run at E*; absent without a stored bound).

    Returns
    -------
    list of dict
        ``family``, ``size``, ``n``, ``verdict`` (easy, mixed, hard), ``ran`` (solvers with a
        solution), ``always`` (solvers at E* in every run), ``ever`` (solvers at E* in some run),
        ``declined`` (solvers with no solution), ``certified_gap`` (of E* against the stored lower
        bound; NaN without one), sorted by family, then size.
    """
    certified = {}
    for run in runs:
        gap = run.get("certified_gap")
        if run.get("reached") and not is_missing(gap):
            key = run["instance_key"]
            certified[key] = min(certified.get(key, math.inf), float(gap))
    groups = defaultdict(list)
    for row in best_rows:
        groups[(row["family"], row["size"], row["n"])].append(row)
    out = []
    for (family, size, n), rows in sorted(groups.items(), key=lambda kv: (kv[0][0] or "", kv[0][1], kv[0][2])):
        ran = sorted(r["solver"] for r in rows if r["runs"] > r["declined"] + r["failed"])
        always = sorted(r["solver"] for r in rows if r["solver"] in ran and r["reached"] >= 1.0)
        ever = sorted(r["solver"] for r in rows if r["solver"] in ran and r["reached"] > 0.0)
        if len(always) >= 2 and 2 * len(always) >= len(ran):
            verdict = "easy"
        elif len(ever) <= 1:
            verdict = "hard"
        else:
            verdict = "mixed"
        out.append({
            "family": family, "size": size, "n": n, "verdict": verdict, "ran": ran, "always": always,
            "ever": ever, "declined": sorted(r["solver"] for r in rows if r["solver"] not in ran),
            "certified_gap": certified.get(rows[0]["instance_key"], math.nan),
        })
    return out
