"""Certified lower bounds of a campaign's instances, stored in their own table of the results file.

The table ``bounds`` (one row per instance key) lives in the same SQLite file as the runs but is
written through its own connection, so the store's schema is untouched. Each bound is computed by
:func:`solvers.bounds.lower_bound` with the best spins any run found for the instance (they prove
optimality when the relaxation is tight there) and records its own wall time. Bounds are
recomputed only when missing, or when a run has since found better spins than the ones used.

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
import warnings

import numpy as np

__all__ = ["BOUND_COLUMNS", "DEFAULT_MAX_N", "compute_bounds", "stored_bounds", "attach_bounds", "best_spins"]

#: Columns of the ``bounds`` table.
BOUND_COLUMNS = ("instance_key", "lower_bound", "wall_time", "certificate", "rigorous", "source",
                 "spins_energy", "info", "computed_at")
#: Largest n bounded by default (the dense, rigorous Cholesky certificate).
DEFAULT_MAX_N = 5000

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
    from qubo_bench.campaign.store_schema import read_only_uri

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
    from qubo_bench.campaign.store import decode_spins

    best = (math.inf, None)
    for run in runs:
        if run.get("instance_key") != instance_key or run.get("status") not in ("ok", "timeout"):
            continue
        energy = run.get("energy")
        if energy is None or not math.isfinite(energy) or not run.get("spins") or energy >= best[0]:
            continue
        best = (float(energy), np.array(decode_spins(run["spins"]), dtype=np.int8))
    return best


def compute_bounds(db, prepared, runs, *, max_n: int = DEFAULT_MAX_N, seed: int = 0) -> dict:
    """Compute and store the bound of every prepared instance with 1 ≤ n ≤ ``max_n`` that needs one.

    Parameters
    ----------
    db : path
        The results SQLite file.
    prepared : list of PreparedInstance
        ``key``, ``n`` and ``problem`` are used.
    runs : list of dict
        Run records (the best spins of each instance are taken from them).
    max_n : int
    seed : int

    Returns
    -------
    dict
        ``instance_key -> BoundResult`` of the bounds computed now.
    """
    from solvers.bounds import BoundFailed, lower_bound

    existing = stored_bounds(db)
    computed = {}
    conn = _connect(db)
    try:
        for inst in prepared:
            if not 1 <= inst.n <= max_n:
                continue
            energy, spins = best_spins(runs, inst.key)
            old = existing.get(inst.key)
            if old is not None and not (energy < (old["spins_energy"] if old["spins_energy"] is not None else math.inf)):
                continue
            if spins is not None and spins.shape != (inst.problem.n,):
                spins = None
            try:
                result = lower_bound(inst.problem, spins=spins, seed=seed)
            except BoundFailed as exc:  # no bound for this instance; the others still get theirs
                warnings.warn(f"instance {inst.key[:12]} (n = {inst.n}): {exc}", stacklevel=2)
                continue
            computed[inst.key] = result
            row = (inst.key, result.lower_bound, result.wall_time, result.certificate, int(result.rigorous),
                   result.source, energy if spins is not None else None,
                   json.dumps(result.info, default=float), time.time())
            with conn:
                conn.execute("BEGIN IMMEDIATE")
                conn.execute(f"INSERT OR REPLACE INTO bounds ({', '.join(BOUND_COLUMNS)}) "
                             f"VALUES ({', '.join('?' * len(BOUND_COLUMNS))})", row)
    finally:
        conn.close()
    return computed
