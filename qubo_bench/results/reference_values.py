"""The ``reference_values`` table of a results file: reference optima from outside, matched to its instances.

Written when a campaign that names a ``reference_values`` CSV runs
(:mod:`qubo_bench.campaign.reference_values` reads and matches the CSV); one row per instance key,
in the same SQLite file as the runs but through its own connection (like ``bounds``), so the
store's schema is untouched. :func:`attach_reference_values` copies each value into its instance
record as ``reference_value``, which :func:`qubo_bench.scoring.reference_optima` reads.
"""

from __future__ import annotations

import os
import sqlite3

__all__ = ["store_reference_values", "stored_reference_values", "attach_reference_values"]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS reference_values (
    instance_key TEXT PRIMARY KEY, value REAL, source TEXT, proven INTEGER, file TEXT
);
"""


def store_reference_values(db, matched: dict) -> None:
    """Write (replace) the matched reference values of a campaign into the store's ``reference_values`` table."""
    conn = sqlite3.connect(os.fspath(db), timeout=30.0, isolation_level=None)
    try:
        conn.executescript(_SCHEMA)
        with conn:
            conn.execute("BEGIN IMMEDIATE")
            conn.executemany("INSERT OR REPLACE INTO reference_values (instance_key, value, source, proven, file) "
                             "VALUES (?, ?, ?, ?, ?)",
                             [(k, v["value"], v["source"], int(v["proven"]), v["file"]) for k, v in sorted(matched.items())])
    finally:
        conn.close()


def stored_reference_values(db) -> dict:
    """``instance_key -> {"value", "source", "proven", "file"}`` as stored; {} without the table. Reads only."""
    from qubo_bench.results.sql_schema import read_only_uri

    if not os.path.isfile(os.fspath(db)):
        return {}
    conn = sqlite3.connect(read_only_uri(os.fspath(db)), uri=True, timeout=30.0)
    conn.row_factory = sqlite3.Row
    try:
        if conn.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'reference_values'").fetchone() \
                is None:
            return {}
        return {r["instance_key"]: {"value": r["value"], "source": r["source"], "proven": bool(r["proven"]),
                                    "file": r["file"]} for r in conn.execute("SELECT * FROM reference_values")}
    finally:
        conn.close()


def attach_reference_values(instances: dict, db) -> dict:
    """Copies of the instance records with ``reference_value`` (a dict) where the store holds one."""
    values = stored_reference_values(db)
    return {key: ({**record, "reference_value": values[key]} if key in values else record)
            for key, record in instances.items()}
