"""Scores across runs: reference optima, scored runs, and the per-instance, per-(instance, solver),
per-family and accuracy tables, all as plain rows (lists of dicts).

- **Reference optimum** E* of an instance: the proven optimum if some run proved one, else the
  best energy any counted run found. ``proven`` records which.
- A reference value from outside (an instance record's ``reference_value``, a published
  best-known, :mod:`qubo_bench.campaign.reference_values`) takes part: E* is the lower of it and
  the store's best; when the two agree within the tolerance the store's run stays the
  representative and the outside value's proof counts. A store energy below a *proven* outside
  value is a contradiction (wrong value, or the wrong instance): the store's recomputed energy is
  kept and a warning names the instance. ``source`` says where E* comes from.
"""

from __future__ import annotations

import math
import warnings
from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from qubo_bench.scoring.metrics import (
    FAILURE_STATUSES,
    SOLUTION_STATUSES,
    bootstrap_time_to_solution,
    reference_tolerance,
    reached_reference,
    relative_gap,
    success_probability,
    time_to_solution,
)
from qubo_bench.scoring.sizes import nominal_size
from qubo_bench.scoring.traces import (bootstrap_trace_time_to_solution, run_budget, setup_time, time_to_target,
                                       trace_time_to_solution)

__all__ = ["Reference", "reference_optima", "score_runs", "instance_table", "solver_instance_table", "run_read_statistics",
           "summary_table", "SUMMARY_COLUMNS", "accuracy_table", "field_metrics_table",
           "FIELD_METRIC_COLUMNS"]


@dataclass(frozen=True)
class Reference:
    """The reference optimum of one instance.

    Attributes
    ----------
    energy : float
        E*.
    proven : bool
        True when a run proved it optimal (or a lower bound meets it), False when it is only the
        best energy found.
    run_key : str
        The run that attains it (a proven one when there is one); its solution is the one compared
        with the truth for "argmin E ≠ truth".
    solver : str
        That run's solver label (None when E* comes from outside the store only).
    source : str
        ``"store"`` for a value found by a run of the store; the outside source when E* is an
        outside value, or ``"store = SOURCE"`` when the two agree.
    """

    energy: float
    proven: bool
    run_key: str | None
    solver: str | None
    source: str = "store"


def _has_solution(run) -> bool:
    energy = run.get("energy")
    return run.get("status") in SOLUTION_STATUSES and energy is not None and math.isfinite(energy)


def _matches_reference_solver(run, references) -> bool:
    if references is None:
        return True
    return run.get("solver") in references or run.get("solver_name") in references


def reference_optima(runs, instances, references=None) -> dict:
    """Reference optimum of every instance that has at least one counted solution.

    Parameters
    ----------
    runs : iterable of dict
        Run records with ``run_key``, ``instance_key``, ``solver``, ``solver_name``, ``status``,
        ``energy``, ``proven_optimal``, ``lower_bound``.
    instances : dict
        ``instance_key -> record`` with ``energy_scale``.
    references : collection of str, optional
        Solver labels or names whose runs count; all solvers when None. Proofs count from any
        solver.

    Returns
    -------
    dict
        ``instance_key -> Reference``.
    """
    by_instance = defaultdict(list)
    for run in runs:
        if _has_solution(run):
            by_instance[run["instance_key"]].append(run)
    result = {}
    for key, candidates in by_instance.items():
        scale = float(instances[key].get("energy_scale") or 1.0) if key in instances else 1.0
        proven_runs = [r for r in candidates if r.get("proven_optimal")]
        counted = [r for r in candidates if _matches_reference_solver(r, references)] + proven_runs
        if not counted:
            continue
        best = min(r["energy"] for r in counted)
        tol = reference_tolerance(best, scale)
        bounds = [r["lower_bound"] for r in candidates if r.get("lower_bound") is not None
                  and math.isfinite(r["lower_bound"])]
        proven = any(abs(r["energy"] - best) <= tol for r in proven_runs) or (
            bool(bounds) and max(bounds) >= best - tol
        )
        attaining = [r for r in counted if r["energy"] <= best + tol]
        # Deterministic choice of the representative run: a proof first, then the lowest energy.
        attaining.sort(key=lambda r: (not r.get("proven_optimal"), r["energy"], r["run_key"]))
        chosen = attaining[0]
        result[key] = Reference(float(best), bool(proven), chosen["run_key"], chosen["solver"])
    for key, record in instances.items():
        outside = record.get("reference_value")
        if outside:
            result[key] = _with_outside_value(result.get(key), outside, float(record.get("energy_scale") or 1.0),
                                              record.get("label", key))
    return result


def _with_outside_value(ref, outside: dict, scale: float, label: str) -> Reference:
    """The reference optimum given the store's (``ref``, or None) and an outside value (module docstring)."""
    value, source = float(outside["value"]), outside.get("source") or "outside value"
    if ref is None:
        return Reference(value, bool(outside.get("proven")), None, None, source)
    tol = reference_tolerance(min(ref.energy, value), scale)
    if value < ref.energy - tol:
        return Reference(value, bool(outside.get("proven")), None, None, source)
    if value <= ref.energy + tol:
        return Reference(ref.energy, ref.proven or bool(outside.get("proven")), ref.run_key, ref.solver,
                         f"store = {source}")
    if outside.get("proven"):
        warnings.warn(f"instance {label}: a run reached E = {ref.energy!r}, below the proven outside value "
                      f"{value!r} ({source}); the run's recomputed energy is used", stacklevel=3)
    return ref


def score_runs(runs, instances, references=None) -> tuple[list, dict]:
    """Add ``gap``, ``reached`` and ``reference_energy`` to copies of the run records.

    Instances whose record carries a certified ``lower_bound`` also give their runs
    ``certified_gap`` and ``certified_optimal``, and a reference optimum the bound certifies
    counts as proven (:func:`qubo_bench.scoring.certificates.apply_bounds`).

    Runs without a solution (hard timeouts, errors, skips) get ``gap`` NaN and ``reached`` False.

    Returns
    -------
    scored : list of dict
    optima : dict
        The :func:`reference_optima` used.
    """
    runs = list(runs)
    optima = reference_optima(runs, instances, references)
    scored = []
    for run in runs:
        row = dict(run)
        ref = optima.get(run["instance_key"])
        scale = float(instances.get(run["instance_key"], {}).get("energy_scale") or 1.0)
        row["energy_scale"] = scale
        if ref is None or not _has_solution(run):
            row.update(gap=math.nan, reached=False, reference_energy=ref.energy if ref else math.nan)
        else:
            row.update(
                gap=relative_gap(run["energy"], ref.energy, scale),
                reached=reached_reference(run["energy"], ref.energy, scale),
                reference_energy=ref.energy,
            )
        scored.append(row)
    # Certified gaps against each instance's stored lower bound (qubo_bench/scoring/certificates.py).
    from qubo_bench.scoring.certificates import apply_bounds

    optima = apply_bounds(scored, optima, instances)
    return scored, optima


def _nanmean(values) -> float:
    values = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return float(np.mean(values)) if values else math.nan


def _nanmin(values) -> float:
    values = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return float(min(values)) if values else math.nan


def _nanmedian(values) -> float:
    values = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return float(np.median(values)) if values else math.nan


def instance_table(scored_runs, instances, optima) -> list:
    """One row per instance: family, n, E*, whether it is proven, and whether argmin E ≠ truth.

    ``argmin_differs_from_truth`` is read from the run that attains the reference optimum (the
    proven one when there is one): None when the instance has no ground truth or no optimum.
    When the instance records the energy of its truth (``meta["truth_energy"]``) and that energy
    reaches E*, the truth is itself a minimizer and the answer is False, whichever of the tied
    minimizers the run returned (closed patches, with zero rows of Q, always tie).
    """
    runs_by_key = {r["run_key"]: r for r in scored_runs}
    rows = []
    for key, inst in sorted(instances.items(), key=lambda kv: (kv[1].get("family", ""), kv[1].get("label", ""))):
        ref = optima.get(key)
        differs = None
        if ref is not None and inst.get("has_truth"):
            differs = runs_by_key.get(ref.run_key, {}).get("truth_mismatch")
            differs = None if differs is None else bool(differs)
            truth_energy = (inst.get("meta") or {}).get("truth_energy")
            if differs and truth_energy is not None and reached_reference(
                    truth_energy, ref.energy, inst.get("energy_scale", 1.0)):
                differs = False
        rows.append({
            "instance": inst.get("label", key),
            "instance_key": key,
            "family": inst.get("family"),
            "n": inst.get("n"),
            "reference_energy": ref.energy if ref else math.nan,
            "reference_proven": ref.proven if ref else False,
            "reference_solver": ref.solver if ref else None,
            "reference_source": ref.source if ref else None,
            "argmin_differs_from_truth": differs,
        })
    return rows


def _group_budget(runs) -> str:
    """``"time"``, ``"work"`` or ``"mixed"``: the budget of a group of runs."""
    budgets = {run_budget(r) for r in runs}
    return budgets.pop() if len(budgets) == 1 else "mixed"


def solver_instance_table(scored_runs, *, n_boot: int = 1000, seed: int = 0) -> list:
    """One row per (instance, solver): success probability, TTS99 with CI, median time, proofs.

    ``budget`` says the runs' kind of budget (:func:`~qubo_bench.scoring.traces.run_budget`).
    On a work budget TTS99 counts whole runs (:func:`time_to_solution` of the mean wall time); on
    a time budget, where every run lasts its limit, it comes from the traces
    (:func:`~qubo_bench.scoring.traces.trace_time_to_solution`, search time, set-up apart);
    ``tts_basis`` says which (``runs`` or ``trace``). ``median_time_to_target`` (search seconds to
    E* from the traces, inf when a run never got there) and ``median_setup_time`` are given for
    both.

    For samplers whose every read the harness verified (``info["read_energies"]`` recomputed from
    the spins of each read, ``info["reads_verified"]``, e.g. neal), the rows also give
    ``read_success_probability`` and ``tts99_reads`` (TTS99 counted in reads, each
    costing the run time divided by the reads); NaN for other solvers.

    Skipped runs are left out. Errors and failed runs (``errors``, ``failed``) are counted but
    left out of the statistics; ``overruns`` counts the runs flagged as over their time limit; hard timeouts
    count as unsuccessful runs that took their whole time. The bootstrap of every row uses
    ``seed``, so the table is deterministic.
    """
    groups = defaultdict(list)
    for run in scored_runs:
        if run.get("status") == "skipped":
            continue
        groups[(run["instance_key"], run["solver"])].append(run)
    rows = []
    for (key, solver), runs in sorted(groups.items(), key=lambda kv: kv[0]):
        valid = [r for r in runs if r.get("status") not in FAILURE_STATUSES]
        times = np.array([float(r.get("wall_time") or 0.0) for r in valid])
        successes = np.array([bool(r.get("reached")) for r in valid])
        p = success_probability(successes)
        budget = _group_budget(valid or runs)
        arrivals = np.array([time_to_target(r) for r in valid])
        if valid and budget == "time":
            tts = trace_time_to_solution(arrivals)
            low, high = bootstrap_trace_time_to_solution(arrivals, n_boot=n_boot, seed=seed)
        elif valid:
            tts = time_to_solution(float(times.mean()), p)
            low, high = bootstrap_time_to_solution(times, successes, n_boot=n_boot, seed=seed)
        else:
            tts = low = high = math.nan
        read_p, read_tts = _per_read_statistics(valid, runs[0].get("reference_energy"),
                                                runs[0].get("energy_scale") or 1.0)
        first = runs[0]
        rows.append({
            "instance": first.get("instance"),
            "instance_key": key,
            "family": first.get("family"),
            "n": first.get("n"),
            "solver": solver,
            "kind": first.get("kind", "solver"),
            "budget": budget,
            "runs": len(runs),
            "errors": sum(r.get("status") == "error" for r in runs),
            "failed": sum(r.get("status") == "failed" for r in runs),
            "overruns": sum((r.get("info") or {}).get("overrun_seconds") is not None for r in runs),
            "timeouts": sum(r.get("status") == "timeout" for r in runs),
            "success_probability": p,
            "tts99": tts,
            "tts99_low": low,
            "tts99_high": high,
            "tts_basis": "trace" if budget == "time" else "runs",
            "median_time_to_target": float(np.median(arrivals)) if arrivals.size else math.nan,
            "median_setup_time": _nanmedian([setup_time(r) for r in valid]),
            "median_time": _nanmedian([r.get("wall_time") for r in valid]),
            "proof_rate": success_probability([bool(r.get("proven_optimal")) for r in valid]),
            "mean_gap": _nanmean([r.get("gap") for r in valid]),
            "best_energy": min((float(r["energy"]) for r in valid if _has_solution(r)), default=math.nan),
            "best_gap": _nanmin([r.get("gap") for r in valid]),
            "accuracy": _nanmean([r.get("accuracy") for r in valid]),
            "accuracy_up_to_flip": _nanmean([r.get("accuracy_up_to_flip") for r in valid]),
            "read_success_probability": read_p,
            "tts99_reads": read_tts,
        })
    return rows


def run_read_statistics(run) -> tuple[float, float]:
    """(success probability per read, TTS99 by reads) of one scored run, from its own reads
    (:func:`_per_read_statistics`; NaN for runs that report no reads)."""
    return _per_read_statistics([run], run.get("reference_energy"), run.get("energy_scale") or 1.0)


def _per_read_statistics(runs, reference, scale) -> tuple[float, float]:
    """Success probability per read and TTS99 by reads, for samplers that report every read.

    A run of a sampler such as neal is many independent reads; ``info["read_energies"]`` lists
    their energies, recomputed by the harness from each read's spins (``info["reads_verified"]``;
    a solver's own per-read energies never count). With r reads per run and run time t (less the
    set-up the run recorded), a read costs t/r, so TTS99 = (t/r)·ln(0.01)/ln(1 − p_read). NaN
    when any run lacks verified reads.
    """
    if not runs or reference is None or not math.isfinite(reference):
        return math.nan, math.nan
    successes, per_read_times = [], []
    for run in runs:
        info = run.get("info") or {}
        energies = info.get("read_energies") if info.get("reads_verified") else None
        if not energies or run.get("status") not in SOLUTION_STATUSES:
            return math.nan, math.nan
        successes += [reached_reference(float(e), reference, scale) for e in energies if e is not None]
        per_read_times.append(max(0.0, float(run.get("wall_time") or 0.0) - setup_time(run)) / len(energies))
    p = success_probability(successes)
    return p, time_to_solution(float(np.mean(per_read_times)), p)


#: Columns of :func:`summary_table`, in display order.
SUMMARY_COLUMNS = (
    "family", "solver", "budget", "instances", "runs", "mean_gap", "success_rate", "median_tts99",
    "proof_rate", "accuracy", "accuracy_up_to_flip", "argmin_wrong",
)


def summary_table(scored_runs, instances, optima, *, n_boot: int = 200, seed: int = 0, by_size: bool = False) -> list:
    """The summary per family and solver (and nominal size, with ``by_size``).

    With ``by_size`` the rows are per family, :func:`~qubo_bench.scoring.sizes.nominal_size` of the
    instances' n (column ``size``) and solver: what a campaign whose budgets depend on n needs, where
    a number over all sizes would mix budgets.

    Columns (:data:`SUMMARY_COLUMNS`): the runs' budget (``work``, ``time``); the mean gap over
    runs with a solution; the success rate (share of runs that reached E*); the median over
    instances of TTS99 (run-based on a work budget, from the traces on a time budget: see
    :func:`solver_instance_table`); the proof rate; the mean
    GT accuracy (global sign by the winding number) and up to a global flip; and
    ``argmin_wrong``, the share of the family's instances with ground truth whose reference
    optimum differs from the truth by more than a global flip (a property of the family, repeated
    on each of its rows).
    """
    per_pair = solver_instance_table(scored_runs, n_boot=n_boot, seed=seed)
    wrong_by_family = defaultdict(list)
    for row in instance_table(scored_runs, instances, optima):
        if row["argmin_differs_from_truth"] is not None:
            wrong_by_family[row["family"]].append(row["argmin_differs_from_truth"])
    def group(record):
        size = nominal_size(int(record["n"])) if by_size and record.get("n") is not None else None
        return record.get("family"), size, record["solver"]

    runs_by_group = defaultdict(list)
    for run in scored_runs:
        if run.get("status") not in ("skipped", *FAILURE_STATUSES):
            runs_by_group[group(run)].append(run)
    pairs_by_group = defaultdict(list)
    for row in per_pair:
        pairs_by_group[group(row)].append(row)
    rows = []
    for (family, size, solver), pairs in sorted(pairs_by_group.items(),
                                                key=lambda kv: (str(kv[0][0]), kv[0][1] or 0, kv[0][2])):
        runs = runs_by_group.get((family, size, solver), [])
        wrong = wrong_by_family.get(family)
        rows.append({
            "family": family,
            **({"size": size} if by_size else {}),
            "solver": solver,
            "budget": _group_budget(runs) if runs else pairs[0]["budget"],
            "instances": len(pairs),
            "runs": len(runs),
            "mean_gap": _nanmean([r.get("gap") for r in runs]),
            "success_rate": success_probability([bool(r.get("reached")) for r in runs]),
            "median_tts99": _nanmedian([p["tts99"] for p in pairs]),
            "proof_rate": success_probability([bool(r.get("proven_optimal")) for r in runs]),
            "accuracy": _nanmean([r.get("accuracy") for r in runs]),
            "accuracy_up_to_flip": _nanmean([r.get("accuracy_up_to_flip") for r in runs]),
            "argmin_wrong": float(np.mean(wrong)) if wrong else math.nan,
        })
    return rows



def _share_true(flags) -> float:
    """Share of True among ``flags``; NaN when empty or when any is unknown (None)."""
    if not flags or any(flag is None for flag in flags):
        return math.nan
    return float(np.mean([bool(flag) for flag in flags]))


def accuracy_table(rows) -> list:
    """Mean and worst-case accuracy per (family, orienter), in the order first met.

    Parameters
    ----------
    rows : list of dict
        ``family``, ``orienter`` (any method label), ``status`` (``"ok"`` counts), ``accuracy``,
        ``accuracy_up_to_flip``, ``wall_time`` and optionally ``truth_mismatch``.

    Returns
    -------
    table : list of dict
        ``family``, ``orienter``, ``runs``, ``errors``, ``mean``, ``worst`` (area-weighted
        accuracy after the global sign), ``mean_up_to_flip``, ``worst_up_to_flip``,
        ``mismatch`` (share of runs differing from the truth beyond a global flip; for the
        Dirichlet energy with an exact solver, "energy-optimal but wrong", MATH.md §8; NaN when
        the rows do not say) and ``mean_time``.
    """
    groups: dict[tuple, list] = {}
    for row in rows:
        groups.setdefault((row["family"], row["orienter"]), []).append(row)
    table = []
    for (family, label), group in groups.items():
        ok = [r for r in group if r["status"] == "ok"]
        acc = np.array([r["accuracy"] for r in ok])
        up = np.array([r["accuracy_up_to_flip"] for r in ok])
        times = np.array([r["wall_time"] for r in ok])
        table.append({
            "family": family, "orienter": label, "runs": len(group), "errors": len(group) - len(ok),
            "mean": float(acc.mean()) if len(ok) else math.nan,
            "worst": float(acc.min()) if len(ok) else math.nan,
            "mean_up_to_flip": float(up.mean()) if len(ok) else math.nan,
            "worst_up_to_flip": float(up.min()) if len(ok) else math.nan,
            "mismatch": _share_true([r.get("truth_mismatch") for r in ok]),
            "mean_time": float(times.mean()) if len(ok) else math.nan,
        })
    return table


#: Columns of :func:`field_metrics_table`, in display order.
FIELD_METRIC_COLUMNS = ("family", "solver", "instances", "first_equal", "first_strict", "mean_deviation",
                        "mean_rank")


def _ranks(values, tolerances) -> list:
    """Fractional ranks (1 = best) of ``values``, lower is better; values within the tolerance of
    the best of their group tie and share the mean of their positions; NaN (no solution) ties last."""
    order = sorted(range(len(values)), key=lambda k: (math.isnan(values[k]), values[k]))
    ranks = [0.0] * len(values)
    position = 0
    while position < len(order):
        first = order[position]
        group = [first]
        while position + len(group) < len(order):
            nxt = order[position + len(group)]
            same = (math.isnan(values[first]) and math.isnan(values[nxt])) or (
                not math.isnan(values[nxt]) and values[nxt] <= values[first] + tolerances[first])
            if not same:
                break
            group.append(nxt)
        for k in group:
            ranks[k] = position + (len(group) + 1) / 2.0
        position += len(group)
    return ranks


def field_metrics_table(pair_rows, optima, instances) -> list:
    """The field's metrics per solver over each family's instances and over all instances.

    Computed from the (instance, solver) rows of :func:`solver_instance_table`, each solver
    represented on an instance by its best energy over its runs (seeds); only QUBO solvers
    (``kind == "solver"``) are compared, on the instances where they ran (skips are left out;
    errors and runs without a solution count as no solution):

    - ``first_equal`` (MQLib): share of the instances on which the solver's best energy equals the
      best of all compared solvers (within the energy tolerance);
    - ``first_strict`` (MQLib): share of the instances on which it is lower than every other
      solver's by more than the tolerance (instances with at least two solvers);
    - ``mean_deviation``: mean over the instances with a solution of the relative gap of its best
      energy to the best-known E* (the reference optimum, outside values included), as ``mean_gap``;
    - ``mean_rank``: mean over instances of its rank among the compared solvers (1 = best; ties
      within the tolerance share the mean rank, no solution ranks last).

    Rows have ``family = "all"`` for the whole instance set.
    """
    by_instance = defaultdict(list)
    for row in pair_rows:
        if row.get("kind", "solver") == "solver":
            by_instance[row["instance_key"]].append(row)
    per_solver = defaultdict(lambda: defaultdict(list))  # group -> solver -> [(equal, strict, deviation, rank)]
    for key, rows in by_instance.items():
        scale = float(instances.get(key, {}).get("energy_scale") or 1.0)
        values = [float(r["best_energy"]) if r.get("best_energy") is not None else math.nan for r in rows]
        finite = [v for v in values if not math.isnan(v)]
        best = min(finite) if finite else math.nan
        tolerances = [reference_tolerance(v, scale) if not math.isnan(v) else 0.0 for v in values]
        ranks = _ranks(values, tolerances)
        ref = optima.get(key)
        for k, row in enumerate(rows):
            value = values[k]
            equal = not math.isnan(value) and reached_reference(value, best, scale)
            others = [v for j, v in enumerate(values) if j != k]
            strict = None if not others else bool(
                equal and all(math.isnan(v) or v > value + reference_tolerance(value, scale) for v in others))
            deviation = relative_gap(value, ref.energy, scale) if ref is not None else math.nan
            entry = (equal, strict, deviation, ranks[k])
            for group in (row.get("family"), "all"):
                per_solver[group][row["solver"]].append(entry)
    out = []
    for group in sorted(per_solver, key=lambda g: (g == "all", str(g))):
        for solver in sorted(per_solver[group]):
            entries = per_solver[group][solver]
            strict = [e[1] for e in entries if e[1] is not None]
            out.append({
                "family": group,
                "solver": solver,
                "instances": len(entries),
                "first_equal": success_probability([e[0] for e in entries]),
                "first_strict": success_probability(strict) if strict else math.nan,
                "mean_deviation": _nanmean([e[2] for e in entries]),
                "mean_rank": float(np.mean([e[3] for e in entries])),
            })
    return out
