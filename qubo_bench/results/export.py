"""Writing the stored runs out as CSV or JSON, scored (gap, reached) against the reference optima.

The columns (:data:`EXPORT_COLUMNS`) are documented in docs/campaigns.md. The ``export``
subcommand calls :func:`export_results` when it is given ``--db``; ``table="field"`` writes the
field's metrics per family and solver instead (:func:`qubo_bench.scoring.field_metrics_table`).
"""

from __future__ import annotations

import csv
import io
import json
import os
import sys

from qubo_bench import scoring
from qubo_bench.results.scored import read_scored
from qubo_bench.errors import InputError
from qubo_bench.scoring.aggregation import run_read_statistics
from qubo_bench.scoring.traces import run_budget, setup_time, time_to_target
from qubo_bench.values import csv_cell, json_safe

__all__ = ["EXPORT_COLUMNS", "EXPORT_TABLES", "export_rows", "field_rows", "export_results"]

#: What ``export --db`` can write: one row per run, or the field's metrics per family and solver.
EXPORT_TABLES = ("runs", "field")

#: Exported columns, in order.
EXPORT_COLUMNS = (
    "instance", "family", "dim", "n", "solver", "kind", "solver_name", "params", "seed", "status",
    "message", "energy", "reference_energy", "reference_proven", "reference_source", "gap", "reached", "wall_time",
    "time_limit", "budget", "setup_time", "time_to_target", "read_success_probability", "tts99_reads",
    "proven_optimal", "lower_bound", "accuracy", "accuracy_up_to_flip", "truth_mismatch",
    "instance_key", "run_key", "campaign", "environment_id", "finished_at", "spins", "trace", "info",
)


def export_rows(db_path, *, references=None) -> list:
    """The runs of the store at ``db_path``, scored, as dicts with :data:`EXPORT_COLUMNS`.

    Parameters
    ----------
    db_path : path
    references : collection of str, optional
        Solvers whose best energies define the reference optimum (all when None).
    """
    read = read_scored(db_path, references=references)
    scored, optima = read.scored, read.optima
    rows = []
    for run in scored:
        ref = optima.get(run["instance_key"])
        row = {column: run.get(column) for column in EXPORT_COLUMNS}
        row["reference_proven"] = None if ref is None else ref.proven
        row["reference_source"] = None if ref is None else ref.source
        if run.get("kind", "solver") == "solver":
            row["budget"], row["setup_time"] = run_budget(run), setup_time(run)
            row["time_to_target"] = time_to_target(run)
            row["read_success_probability"], row["tts99_reads"] = run_read_statistics(run)
        rows.append(row)
    return rows


def field_rows(db_path, *, references=None) -> list:
    """The field's metrics of the store at ``db_path`` (:data:`scoring.FIELD_METRIC_COLUMNS`)."""
    read = read_scored(db_path, references=references)
    pairs = scoring.solver_instance_table(read.scored, n_boot=1)
    return scoring.field_metrics_table(pairs, read.optima, read.instances)


def export_results(db_path, fmt: str, out_path=None, *, references=None, table: str = "runs") -> int:
    """Write the stored runs to ``out_path`` (stdout when None) as ``csv`` or ``json``.

    Parameters
    ----------
    db_path : path
        The results SQLite file.
    fmt : {"csv", "json"}
        CSV: one line per run, nested values (params, trace, info) as JSON text. JSON: a list of
        objects, NaN written as null.
    out_path : path, optional
    references : collection of str, optional
        As in :func:`export_rows`.
    table : {"runs", "field"}
        One row per run, or the field's metrics per family and solver.

    Returns
    -------
    int
        Number of runs written.
    """
    if fmt not in ("csv", "json"):
        raise InputError(f"unknown export format {fmt!r}; choose csv or json")
    if table not in EXPORT_TABLES:
        raise InputError(f"unknown export table {table!r}; choose {' or '.join(EXPORT_TABLES)}")
    if table == "runs":
        rows, columns = export_rows(db_path, references=references), EXPORT_COLUMNS
    else:
        rows, columns = field_rows(db_path, references=references), scoring.FIELD_METRIC_COLUMNS
    buffer = io.StringIO()
    if fmt == "csv":
        writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: csv_cell(v) for k, v in row.items()})
    else:
        json.dump(json_safe(rows), buffer, indent=1, allow_nan=False)
        buffer.write("\n")
    if out_path is None:
        sys.stdout.write(buffer.getvalue())
    else:
        out_path = os.fspath(out_path)
        tmp = f"{out_path}.tmp-{os.getpid()}"
        with open(tmp, "w", encoding="utf-8", newline="") as handle:
            handle.write(buffer.getvalue())
        os.replace(tmp, out_path)
    return len(rows)
