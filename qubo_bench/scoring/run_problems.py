"""What went wrong in the runs, per solver: failed checks, errors, kills, overruns, dropped claims.

The harness (:mod:`solvers.harness`) marks a run ``failed`` when one of its claims is proven false,
``error`` when the solver raised or its process died; the sandbox kills a run at its hard limit
(``timeout`` with a message). Independently of the status, ``info`` flags a run over its time limit
by more than the slack (``overrun_seconds``) and claims the harness dropped (``trace_dropped``,
``read_energies_dropped``). These tables count them, and list every distinct message with its count,
so a report never hides why runs did not count.
"""

from __future__ import annotations

from collections import Counter, defaultdict

__all__ = ["RUN_PROBLEM_COLUMNS", "run_problem_table", "failure_message_table"]

#: Columns of :func:`run_problem_table`, in display order.
RUN_PROBLEM_COLUMNS = ("solver", "runs", "failed", "errors", "killed", "overruns", "traces_dropped",
                       "reads_dropped")


def _killed(run) -> bool:
    return run.get("status") == "timeout" and bool(run.get("message"))


def run_problem_table(runs) -> list:
    """One row per solver with at least one problem (columns :data:`RUN_PROBLEM_COLUMNS`).

    ``runs`` counts the solver's runs that were not skipped; ``killed`` the timeouts ended by the
    sandbox (they carry a message); ``overruns`` the runs flagged ``info['overrun_seconds']``.
    """
    rows = defaultdict(Counter)
    for run in runs:
        if run.get("status") == "skipped":
            continue
        info = run.get("info") or {}
        row = rows[run["solver"]]
        row["runs"] += 1
        row["failed"] += run.get("status") == "failed"
        row["errors"] += run.get("status") == "error"
        row["killed"] += _killed(run)
        row["overruns"] += info.get("overrun_seconds") is not None
        row["traces_dropped"] += "trace_dropped" in info
        row["reads_dropped"] += "read_energies_dropped" in info
    out = []
    for solver, counts in sorted(rows.items()):
        if any(counts[key] for key in RUN_PROBLEM_COLUMNS[2:]):
            out.append({"solver": solver, **{key: counts[key] for key in RUN_PROBLEM_COLUMNS[1:]}})
    return out


def failure_message_table(runs) -> list:
    """Every distinct (solver, status, message) of the failed, error and killed runs, with its count.

    The messages of dropped claims are listed too (status ``ok``/``timeout``, the ``info`` text).
    Rows sorted by solver, then by decreasing count.
    """
    counts = Counter()
    for run in runs:
        status, info = run.get("status"), run.get("info") or {}
        if status in ("failed", "error") or _killed(run):
            counts[(run["solver"], status, run.get("message") or "(no message)")] += 1
        for key in ("trace_dropped", "read_energies_dropped"):
            if key in info:
                counts[(run["solver"], status, str(info[key]))] += 1
    ordered = sorted(counts.items(), key=lambda kv: (kv[0][0], -kv[1], kv[0][1], kv[0][2]))
    return [{"solver": solver, "status": status, "message": message, "count": count}
            for (solver, status, message), count in ordered]
