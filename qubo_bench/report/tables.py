"""The report's tables, computed by :mod:`qubo_bench.scoring` and labelled for people here.

Nothing is recomputed: each function calls the scoring function that owns the numbers and only
chooses columns, headers and formats (:class:`~qubo_bench.report.writers.Table`).
"""

from __future__ import annotations

from qubo_bench import scoring
from qubo_bench.report.writers import Column, Table

__all__ = ["summary", "per_instance", "per_solver_instance", "campaign_instances", "campaign_solvers",
           "environments", "params_text", "accuracy_by_method", "orienter_acceptance", "campaign_setup",
           "field_metrics", "reference_sources", "run_problems", "failure_messages"]

#: The first columns of every table with a row per instance.
_INSTANCE_KEY_COLUMNS = (Column("instance", "instance", ""), Column("family", "family", ""), Column("n", "n", "d"))

SUMMARY_HEADERS = {
    "family": Column("family", "family", ""),
    "size": Column("size", "n ≈", "d"),
    "solver": Column("solver", "solver", ""),
    "budget": Column("budget", "budget", ""),
    "instances": Column("instances", "instances", "d"),
    "runs": Column("runs", "runs", "d"),
    "mean_gap": Column("mean_gap", "mean gap", ".3g"),
    "success_rate": Column("success_rate", "P(success)", ".2f"),
    "median_tts99": Column("median_tts99", "median TTS99 [s]", ".3g", clock=True),
    "proof_rate": Column("proof_rate", "proof rate", ".2f"),
    "accuracy": Column("accuracy", "GT acc.", ".3f"),
    "accuracy_up_to_flip": Column("accuracy_up_to_flip", "GT acc. (up to flip)", ".3f"),
    "argmin_wrong": Column("argmin_wrong", "argmin E ≠ truth", ".2f"),
}


#: What the budget column means, under every table that has one.
BUDGET_NOTE = ("budget: work = the run ended on the solver's work budget (reads, sweeps, restarts, deterministic "
               "time; the same for a seed under any load), TTS99 = mean run time × ln(0.01)/ln(1 − P(success)); "
               "time = the solver searched until its time limit, TTS99 = min over τ of τ·ln(0.01)/ln(1 − p(τ)) "
               "with p(τ) the share of runs whose trace reached E* within search time τ (set-up not counted).")


def summary(scored_runs, instances, optima, *, n_boot=200, seed=0, by_size=False) -> Table:
    """The main table, per family × solver (× nominal size with ``by_size``):
    :func:`qubo_bench.scoring.summary_table`.

    Parameters
    ----------
    scored_runs, instances, optima
        As returned by :func:`qubo_bench.scoring.score_runs` and the store.
    n_boot, seed : int
        Bootstrap resamples and seed of the TTS99 intervals (the table is deterministic).
    by_size : bool
        A row per size too, the size as a column (budgets that depend on n,
        :func:`qubo_bench.scoring.budget_varies_with_size`).
    """
    rows = scoring.summary_table(scored_runs, instances, optima, n_boot=n_boot, seed=seed, by_size=by_size)
    keys = list(scoring.SUMMARY_COLUMNS)
    if by_size:
        keys.insert(1, "size")
    return Table(
        name="summary",
        title="Per family" + (", size" if by_size else "") + " and solver: mean relative gap, success "
              "probability, median TTS99, proof rate, ground-truth accuracy, and share of instances whose "
              "energy optimum differs from the truth by more than a global flip.",
        columns=[SUMMARY_HEADERS[key] for key in keys],
        rows=rows,
        notes=[BUDGET_NOTE, "GT acc.: area-weighted (length-weighted in 2D) share of faces oriented as in the "
               "truth, global sign chosen by the winding number; up to flip: max(a, 1 − a). "
               "argmin E ≠ truth is a property of the family (the reference optimum against the "
               "truth), repeated on each of its rows. — marks a value that does not apply "
               "(no ground truth, no solution)."],
    )


def per_instance(scored_runs, instances, optima) -> Table:
    """One row per instance: :func:`qubo_bench.scoring.instance_table`."""
    rows = scoring.instance_table(scored_runs, instances, optima)
    return Table(
        name="instances",
        title="Instances: size, reference optimum E* (proven or best found), and whether argmin E "
              "differs from the truth.",
        columns=[
            *_INSTANCE_KEY_COLUMNS,
            Column("reference_energy", "E*", ".6g"),
            Column("reference_proven", "proven", ""),
            Column("reference_solver", "found by", ""),
            Column("reference_source", "source", ""),
            Column("argmin_differs_from_truth", "argmin E ≠ truth", ""),
        ],
        rows=rows,
    )


def field_metrics(pair_rows, optima, instances) -> Table:
    """The field's metrics per family and over all instances: :func:`qubo_bench.scoring.field_metrics_table`."""
    rows = scoring.field_metrics_table(pair_rows, optima, instances)
    return Table(
        name="field_metrics",
        title="The field's metrics (MQLib's first-equal, first-strict and mean deviation; mean rank), per "
              "family and over all instances, each solver by its best energy over its seeds.",
        columns=[Column("family", "instances of", ""), Column("solver", "solver", ""),
                 Column("instances", "instances", "d"), Column("first_equal", "first-equal", ".2f"),
                 Column("first_strict", "first-strict", ".2f"), Column("mean_deviation", "mean deviation", ".3g"),
                 Column("mean_rank", "mean rank", ".2f")],
        rows=rows,
        notes=["first-equal: share of instances where the solver's best equals the best of the compared "
               "solvers; first-strict: where it beats every other solver (by more than the energy "
               "tolerance); mean deviation: mean relative gap of its best to the best-known E*, outside "
               "reference values included; mean rank: 1 = best, ties share the mean rank, no solution "
               "ranks last. Only QUBO solvers are compared, each at its own time limit."],
    )


def reference_sources(instances, optima) -> Table:
    """Where each reference optimum comes from, when any comes from outside the store."""
    rows = []
    for key, ref in sorted(optima.items(), key=lambda kv: str(instances.get(kv[0], {}).get("label", kv[0]))):
        outside = instances.get(key, {}).get("reference_value")
        if outside is None:
            continue
        inst = instances.get(key, {})
        rows.append({"instance": inst.get("label", key), "family": inst.get("family"), "n": inst.get("n"),
                     "outside_value": outside["value"], "outside_source": outside["source"],
                     "outside_proven": outside["proven"], "reference_energy": ref.energy,
                     "reference_proven": ref.proven, "reference_source": ref.source,
                     "reference_solver": ref.solver})
    return Table(
        name="reference_sources",
        title="Reference optima from outside the store (the campaign's reference_values) beside the store's own.",
        columns=[*_INSTANCE_KEY_COLUMNS, Column("outside_value", "outside value", ".10g"),
                 Column("outside_source", "its source", ""), Column("outside_proven", "proven", ""),
                 Column("reference_energy", "E* used", ".10g"), Column("reference_proven", "E* proven", ""),
                 Column("reference_source", "E* from", ""), Column("reference_solver", "found by", "")],
        rows=rows,
    )


def per_solver_instance(pair_rows) -> Table:
    """One row per (instance, solver): :func:`qubo_bench.scoring.solver_instance_table` rows."""
    return Table(
        name="solver_instance",
        title="Per instance and solver: success probability, TTS99 with its 95 % bootstrap "
              "interval (from whole runs or from the traces, by the budget), time to E* from the traces, "
              "set-up time, per-read success and TTS99 in reads, median time, proof rate and accuracy.",
        columns=[
            *_INSTANCE_KEY_COLUMNS,
            Column("solver", "solver", ""),
            Column("budget", "budget", ""),
            Column("runs", "runs", "d"),
            Column("errors", "errors", "d"),
            Column("timeouts", "timeouts", "d"),
            Column("success_probability", "P(success)", ".2f"),
            Column("tts99", "TTS99 [s]", ".3g", clock=True),
            Column("tts99_low", "TTS99 low [s]", ".3g", clock=True),
            Column("tts99_high", "TTS99 high [s]", ".3g", clock=True),
            Column("tts_basis", "TTS99 from", ""),
            Column("median_time_to_target", "median time to E* [s]", ".3g", clock=True),
            Column("median_setup_time", "median set-up [s]", ".3g", clock=True),
            Column("read_success_probability", "P(success) per read", ".2f"),
            Column("tts99_reads", "TTS99 by reads [s]", ".3g", clock=True),
            Column("median_time", "median time [s]", ".3g", clock=True),
            Column("proof_rate", "proof rate", ".2f"),
            Column("mean_gap", "mean gap", ".3g"),
            Column("accuracy", "GT acc.", ".3f"),
            Column("accuracy_up_to_flip", "GT acc. (up to flip)", ".3f"),
        ],
        rows=pair_rows,
        notes=[BUDGET_NOTE, "time to E*: search seconds until the run's trace reached E* (inf: never). TTS99 by "
               "reads: per-read success counted over every read of the runs, a read costing the run's search time "
               "over its reads (— for solvers that report no reads)."],
    )


# ------------------------------------------------------------------ what went wrong


def run_problems(runs) -> Table:
    """Per solver with problems: :func:`qubo_bench.scoring.run_problem_table` (no rows: none)."""
    return Table(
        name="run_problems",
        title="Runs that did not count, or counted with a flag, per solver.",
        columns=[
            Column("solver", "solver", ""),
            Column("runs", "runs", "d"),
            Column("failed", "failed checks", "d"),
            Column("errors", "errors", "d"),
            Column("killed", "killed at the hard limit", "d"),
            Column("overruns", "over the time limit", "d"),
            Column("traces_dropped", "traces dropped", "d"),
            Column("reads_dropped", "read energies dropped", "d"),
        ],
        rows=scoring.run_problem_table(runs),
        notes=["failed: the harness proved a claim false (an energy that is NaN or not its spins', bad spins, a "
               "bound above the energy, per-read energies not their spins'); failed and error runs are left out "
               "of every statistic. Over the time limit: wall time above the limit by more than 10 % + 1 s "
               "(depends on the machine's load). Dropped: a trace that is not finite, not ordered within the run "
               "or below the final energy, or per-read energies without the spins of each read; the run counts, "
               "the claim does not."],
    )


def failure_messages(runs) -> Table:
    """Each distinct failure message per solver with its count: :func:`qubo_bench.scoring.failure_message_table`."""
    return Table(
        name="failure_messages",
        title="Distinct failure messages per solver, with their counts.",
        columns=[Column("solver", "solver", ""), Column("status", "status", ""), Column("count", "runs", "d"),
                 Column("message", "message", "")],
        rows=scoring.failure_message_table(runs),
    )


# ------------------------------------------------------------------ what the campaign was


def _span(values) -> str:
    values = sorted(v for v in values if v is not None)
    if not values:
        return "—"
    return str(values[0]) if values[0] == values[-1] else f"{values[0]}–{values[-1]}"


def _instance_params(record) -> dict:
    """Generator parameters of an instance record (its ``meta``), without bookkeeping keys."""
    meta = record.get("meta") or {}
    params = meta.get("params") if isinstance(meta.get("params"), dict) else {
        k: v for k, v in meta.items() if k not in ("family", "seed", "source", "assembly")}
    return {k: v for k, v in params.items() if isinstance(v, (int, float, str, bool))}


def _sorted_values(values) -> list:
    """Numbers in numeric order, then everything else by its text."""
    numbers = sorted(v for v in values if isinstance(v, (int, float)) and not isinstance(v, bool))
    return numbers + sorted((v for v in values if v not in numbers), key=str)


def campaign_setup(runs, instances) -> list:
    """Lines on the campaign as a whole: its name, the assembly options, the time limits."""
    names = sorted({r.get("campaign") for r in runs if r.get("campaign")})
    assembly = sorted({(a.get("method"), a.get("eps_rel"), a.get("order"))
                       for a in ((i.get("meta") or {}).get("assembly") for i in instances.values())
                       if isinstance(a, dict)}, key=str)
    limits = _span(r.get("time_limit") for r in runs)
    lines = [f"- Campaign: {', '.join(f'`{n}`' for n in names) or '—'}; time limit per run: {limits} s."]
    for method, eps, order in assembly:
        lines.append(f"- Assembly: {method} method, ε = {eps:g} of the bounding-box diagonal"
                     + (f", order {order}" if order is not None else "") + "." if eps is not None
                     else f"- Assembly: {method} method.")
    return lines


def campaign_instances(instances) -> Table:
    """Instance sets by family: how many, dimension, n and face ranges, seeds and parameter values."""
    by_family = {}
    for record in instances.values():
        by_family.setdefault(record.get("family") or "file", []).append(record)
    rows = []
    for family, records in sorted(by_family.items()):
        params = {}
        for record in records:
            for key, value in _instance_params(record).items():
                params.setdefault(key, set()).add(value)
        seeds = [(r.get("meta") or {}).get("seed") for r in records]
        rows.append({
            "family": family,
            "dim": _span(r.get("dim") for r in records),
            "instances": len(records),
            "n": _span(r.get("n") for r in records),
            "faces": _span(r.get("n_faces") for r in records),
            "seeds": _span(s for s in seeds if isinstance(s, int)),
            "parameters": "; ".join(f"{k} ∈ {{{', '.join(map(str, _sorted_values(v)))}}}"
                                    for k, v in sorted(params.items())) or "—",
        })
    return Table(
        name="campaign_instances",
        title="Instances of the campaign, by family.",
        columns=[Column("family", "family", ""), Column("dim", "dim", ""),
                 Column("instances", "instances", "d"), Column("n", "n (patches)", ""),
                 Column("faces", "faces", ""), Column("seeds", "seeds", ""),
                 Column("parameters", "generator parameters", "")],
        rows=rows,
    )


def campaign_solvers(runs) -> Table:
    """Solvers (and orienters) of the campaign: parameters, repetitions, time limit, run statuses."""
    by_solver = {}
    for run in runs:
        by_solver.setdefault(run["solver"], []).append(run)
    rows = []
    for label, group in sorted(by_solver.items()):
        statuses = {}
        for run in group:
            statuses[run["status"]] = statuses.get(run["status"], 0) + 1
        budgets = _budgets_by_size(group)
        rows.append({
            "solver": label,
            "kind": group[0].get("kind", "solver"),
            "name": group[0].get("solver_name") or label,
            "params": " | ".join(f"n ≈ {size}: {text}" for size, text in budgets) if len(budgets) > 1
            else budgets[0][1],
            "seeds": len({run.get("seed") for run in group}),
            "budget": (", ".join(sorted({scoring.run_budget(run) for run in group}))
                       if group[0].get("kind", "solver") == "solver" else "—"),
            "time_limit": _span(run.get("time_limit") for run in group),
            "runs": len(group),
            "statuses": ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())),
        })
    return Table(
        name="campaign_solvers",
        title="Solvers and orienters of the campaign: parameters, seeds per instance, time limit "
              "per run [s], and run statuses.",
        columns=[Column("solver", "label", ""), Column("kind", "kind", ""), Column("name", "solver", ""),
                 Column("params", "parameters", ""), Column("seeds", "seeds", "d"),
                 Column("budget", "budget", ""), Column("time_limit", "time limit [s]", ""), Column("runs", "runs", "d"),
                 Column("statuses", "statuses", "")],
        rows=rows,
    )


def _budgets_by_size(group) -> list:
    """``[(nominal size, parameters text)]`` of one label's runs, one entry per distinct budget
    (parameters and time limit), sizes ascending: the budget each size got."""
    seen = {}
    for run in sorted(group, key=lambda r: r.get("n") or 0):
        text = params_text(run.get("params"))
        limit = run.get("time_limit")
        key = (text, limit)
        if key not in seen:
            seen[key] = scoring.nominal_size(int(run["n"])) if run.get("n") is not None else None
    if len(seen) == 1:
        return [(None, next(iter(seen))[0])]
    return [(size, f"{text}, {limit:g} s" if limit is not None else text) for (text, limit), size in seen.items()]


def params_text(params) -> str:
    """Parameters as a short ``k=v`` string, sorted by key (``—`` when there are none)."""
    if not params:
        return "—"
    return ", ".join(f"{k}={v}" for k, v in sorted(params.items()))


def environments(environments_by_id) -> Table:
    """Machines and package versions the runs were recorded on."""
    rows = []
    for env_id, env in sorted(environments_by_id.items()):
        machine = env.get("machine") or {}
        packages = env.get("packages") or {}
        rows.append({
            "environment": env_id,
            "python": env.get("python"),
            "platform": env.get("platform"),
            "machine": f"{machine.get('architecture', '?')}, {machine.get('cpu_count', '?')} CPUs"
                       + (f", {machine['processor']}" if machine.get("processor") else ""),
            "packages": ", ".join(f"{k} {v}" for k, v in sorted(packages.items()) if v),
        })
    return Table(
        name="environments",
        title="Environments (package versions and machine) the runs were recorded on.",
        columns=[Column("environment", "id", ""), Column("python", "Python", ""),
                 Column("platform", "platform", ""), Column("machine", "machine", ""),
                 Column("packages", "packages", "")],
        rows=rows,
    )


# ---------------------------------------------------------------- accuracy per method


ACCURACY_COLUMNS = [
    Column("family", "family", ""), Column("orienter", "method", ""), Column("runs", "runs", "d"),
    Column("errors", "errors", "d"), Column("mean", "mean acc.", ".3f"), Column("worst", "worst acc.", ".3f"),
    Column("mean_up_to_flip", "mean acc. (up to flip)", ".3f"),
    Column("worst_up_to_flip", "worst acc. (up to flip)", ".3f"), Column("mean_time", "mean time [s]", ".3g", clock=True),
]


def _accuracy_rows(runs, instances, kinds) -> list:
    """Accuracy rows (:func:`scoring.accuracy_table`) of the runs of ``kinds`` with ground truth.

    A run without a scored solution (error, hard timeout) counts as an error.
    """
    rows = []
    for r in runs:
        if r.get("kind", "solver") not in kinds or r.get("status") == "skipped" \
                or not instances.get(r["instance_key"], {}).get("has_truth"):
            continue
        scored = r.get("status") in scoring.SOLUTION_STATUSES and r.get("accuracy") is not None
        rows.append({"family": r.get("family"), "orienter": r["solver"], "wall_time": r.get("wall_time"),
                     "status": "ok" if scored else "error", "accuracy": r.get("accuracy"),
                     "accuracy_up_to_flip": r.get("accuracy_up_to_flip")})
    return sorted(scoring.accuracy_table(rows), key=lambda r: (str(r["family"]), r["orienter"]))


def accuracy_by_method(runs, instances) -> Table:
    """Ground-truth accuracy (mean and worst case) per family and method, from the campaign's runs.

    Every solver and orienter run on an instance with ground truth counts; the aggregation is
    :func:`qubo_bench.scoring.accuracy_table`.
    """
    return Table(
        name="accuracy_by_method",
        title="Ground-truth accuracy per family and method in the campaign (area-weighted; mean and worst "
              "case over runs; errors: runs without a scored solution).",
        columns=ACCURACY_COLUMNS,
        rows=_accuracy_rows(runs, instances, ("solver", "orienter")),
    )


def orienter_acceptance(runs, instances) -> Table:
    """Issue 7's table, from the store: accuracy of every orienter the campaign ran.

    Orienters are campaign methods (``kind = "orienter"``); the table is their rows of
    :func:`accuracy_by_method`, so a report computes nothing the campaign did not store.
    """
    rows = _accuracy_rows(runs, instances, ("orienter",))
    return Table(
        name="orienters",
        title="Orienters in the campaign, as issue 7 asks (area-weighted accuracy; mean and worst case over "
              "runs): " + ", ".join(dict.fromkeys(r["orienter"] for r in rows)) + ".",
        columns=ACCURACY_COLUMNS,
        rows=rows,
    )
