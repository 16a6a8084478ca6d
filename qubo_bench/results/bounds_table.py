"""The ``bounds`` table of a results file: certified lower bounds, one row per instance key.

The table lives in the same SQLite file as the runs but is written through its own connection, so
the store's schema is untouched. :mod:`qubo_bench.campaign.certify` computes the bounds (after a
campaign's runs) and writes them with :func:`write_bound`; readers use :func:`stored_bounds`.

``attach_bounds`` copies ``lower_bound``, ``bound_time``, ``bound_certificate`` and
``bound_rigorous`` into instance records, which is what scoring and the report read
(:mod:`qubo_bench.scoring.certificates`).
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
import time

import numpy as np

from qubo_bench.results.sql_schema import read_only_uri
from qubo_bench.results.store import decode_spins

__all__ = ["BOUND_COLUMNS", "stored_bounds", "attach_bounds", "best_spins", "write_bound"]

#: Columns of the ``bounds`` table.
BOUND_COLUMNS = ("instance_key", "lower_bound", "wall_time", "certificate", "rigorous", "source",
                 "spins_energy", "info", "computed_at")
_SCHEMA = """
CREATE TABLE IF NOT EXISTS bounds (
    instance_key TEXT PRIMARY KEY,
    lower_bound REAL, wall_time REAL, certificate TEXT, rigorous INTEGER, source TEXT,
    spins_energy REAL, info TEXT, computed_at REAL
);
"""


def _connect(db) -> sqlite3.Connection:
    conn = sqlite3.connect(str(db), timeout=30.0, isolation_level=None)
    conn.row_factory = sqlite3.Row
    conn.executescript(_SCHEMA)
    return conn


def _read_only(db) -> sqlite3.Connection:
    """A read-only connection that changes nothing on disk (as ``ResultStore(readonly=True)``)."""
    conn = sqlite3.connect(read_only_uri(os.fspath(db)), uri=True, timeout=30.0)
    conn.row_factory = sqlite3.Row
    return conn


def stored_bounds(db) -> dict:
    """``instance_key -> row`` of every stored bound (``info`` decoded); {} without a bounds table.

    Reads only: the file is opened read-only and never changed.
    """
    if not os.path.isfile(os.fspath(db)):
        return {}
    conn = _read_only(db)
    try:
        if conn.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'bounds'").fetchone() is None:
            return {}
        rows = {}
        for r in conn.execute("SELECT * FROM bounds"):
            row = dict(r)
            row["info"] = json.loads(row["info"]) if row["info"] else {}
            row["rigorous"] = bool(row["rigorous"])
            rows[row.pop("instance_key")] = row
        return rows
    finally:
        conn.close()


def attach_bounds(instances: dict, db) -> dict:
    """Copies of the instance records with ``lower_bound``, ``bound_time``, ``bound_certificate``
    and ``bound_rigorous`` from the bounds table (records without a bound are copied unchanged)."""
    bounds = stored_bounds(db)
    out = {}
    for key, record in instances.items():
        record = dict(record)
        row = bounds.get(key)
        if row is not None:
            record.update(lower_bound=row["lower_bound"], bound_time=row["wall_time"],
                          bound_certificate=row["certificate"], bound_rigorous=row["rigorous"])
        out[key] = record
    return out


def best_spins(runs, instance_key) -> tuple:
    """(energy, spins (n,) int8) of the lowest-energy run of the instance with spins, or (inf, None)."""
    best = (math.inf, None)
    for run in runs:
        if run.get("instance_key") != instance_key or run.get("status") not in ("ok", "timeout"):
            continue
        energy = run.get("energy")
        if energy is None or not math.isfinite(energy) or not run.get("spins") or energy >= best[0]:
            continue
        best = (float(energy), np.array(decode_spins(run["spins"]), dtype=np.int8))
    return best


def write_bound(db, instance_key: str, result, spins_energy) -> None:
    """Store (insert or replace) the bound of one instance, in its own transaction.

    Parameters
    ----------
    db : path
        The results SQLite file (the table is created when missing).
    instance_key : str
    result : solvers.bounds.BoundResult
        ``lower_bound``, ``wall_time``, ``certificate``, ``rigorous``, ``source`` and ``info`` are stored.
    spins_energy : float or None
        Energy of the spins the bound was computed with (None: without spins).
    """
    row = (instance_key, result.lower_bound, result.wall_time, result.certificate, int(result.rigorous),
           result.source, spins_energy, json.dumps(result.info, default=float), time.time())
    conn = _connect(db)
    try:
        with conn:
            conn.execute("BEGIN IMMEDIATE")
            conn.execute(f"INSERT OR REPLACE INTO bounds ({', '.join(BOUND_COLUMNS)}) "
                         f"VALUES ({', '.join('?' * len(BOUND_COLUMNS))})", row)
    finally:
        conn.close()
