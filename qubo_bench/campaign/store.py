"""The results store: one SQLite file, one tidy row per run, safe to kill at any moment.

Safety comes from SQLite itself: write-ahead logging, one transaction per recorded run, and a
primary key on the run key with ``INSERT OR IGNORE``. A process killed mid-write (even by
SIGKILL) leaves every committed run intact and never a duplicate; running the campaign again
skips the runs already stored (resume). Only the campaign's main process writes.

Tables: ``runs`` (one row per run), ``instances`` (one row per instance key), ``environments``
(package versions and machine information, referenced by each run), and ``reference_optima``
(each instance's E* and whether it is proven: derived from the runs, rewritten after each
campaign).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import platform
import sqlite3
import sys
import time

from qubo_bench.errors import InputError

__all__ = ["ResultStore", "RUN_COLUMNS", "INSTANCE_COLUMNS", "environment_info", "encode_spins", "decode_spins"]

SCHEMA_VERSION = 1

#: Columns of the ``runs`` table, in order (documented in docs/campaigns.md).
RUN_COLUMNS = (
    "run_key", "campaign", "instance_key", "instance", "family", "dim", "n", "kind", "solver",
    "solver_name", "params", "seed", "time_limit", "status", "message", "energy", "spins",
    "wall_time", "proven_optimal", "lower_bound", "trace", "info", "accuracy",
    "accuracy_up_to_flip", "truth_mismatch", "environment_id", "finished_at",
)
#: Columns of the ``instances`` table.
INSTANCE_COLUMNS = (
    "instance_key", "label", "family", "dim", "n", "n_faces", "energy_scale", "has_truth",
    "source", "meta",
)

_JSON_COLUMNS = ("params", "trace", "info")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS schema (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS environments (
    environment_id TEXT PRIMARY KEY,
    python TEXT, platform TEXT, machine TEXT, packages TEXT
);
CREATE TABLE IF NOT EXISTS instances (
    instance_key TEXT PRIMARY KEY,
    label TEXT, family TEXT, dim INTEGER, n INTEGER, n_faces INTEGER,
    energy_scale REAL, has_truth INTEGER, source TEXT, meta TEXT
);
CREATE TABLE IF NOT EXISTS runs (
    run_key TEXT PRIMARY KEY,
    campaign TEXT, instance_key TEXT NOT NULL, instance TEXT, family TEXT, dim INTEGER, n INTEGER,
    kind TEXT NOT NULL, solver TEXT NOT NULL, solver_name TEXT, params TEXT, seed INTEGER,
    time_limit REAL, status TEXT NOT NULL, message TEXT, energy REAL, spins TEXT, wall_time REAL,
    proven_optimal INTEGER, lower_bound REAL, trace TEXT, info TEXT, accuracy REAL,
    accuracy_up_to_flip REAL, truth_mismatch INTEGER, environment_id TEXT, finished_at REAL
);
CREATE INDEX IF NOT EXISTS runs_by_instance ON runs (instance_key);
CREATE TABLE IF NOT EXISTS reference_optima (
    instance_key TEXT PRIMARY KEY,
    energy REAL, proven INTEGER, run_key TEXT, solver TEXT, updated_at REAL
);
"""

#: Packages whose versions are recorded with every run.
RECORDED_PACKAGES = (
    "qubo-bench", "numpy", "scipy", "numba", "dimod", "dwave-neal", "dwave-samplers", "ortools",
    "trimesh", "dask", "distributed",
)


def environment_info() -> dict:
    """Package versions and machine information of the current process.

    Returns
    -------
    dict
        ``environment_id`` (a hash of the rest), ``python``, ``platform``, ``machine`` (host name,
        architecture, processor, CPU count) and ``packages`` (name -> version or None).
    """
    from importlib import metadata

    packages = {}
    for name in RECORDED_PACKAGES:
        try:
            packages[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            packages[name] = None
    machine = {
        "node": platform.node(),
        "architecture": platform.machine(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
    }
    info = {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "machine": json.dumps(machine, sort_keys=True),
        "packages": json.dumps(packages, sort_keys=True),
    }
    info["environment_id"] = hashlib.sha256(json.dumps(info, sort_keys=True).encode()).hexdigest()[:16]
    return info


def encode_spins(spins) -> str | None:
    """Spins (n,) of ±1 as a string of ``+`` and ``-`` (compact and readable in exports)."""
    if spins is None:
        return None
    return "".join("+" if int(s) > 0 else "-" for s in spins)


def decode_spins(text):
    """Inverse of :func:`encode_spins`: a list of ±1 ints (None stays None)."""
    if text is None:
        return None
    return [1 if c == "+" else -1 for c in text]


def _to_sql(value):
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


class ResultStore:
    """An open results database.

    Parameters
    ----------
    path : str or path-like
        The SQLite file; created with its tables when missing.

    Notes
    -----
    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, path):
        self.path = os.fspath(path)
        try:
            self._conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            self._conn.row_factory = sqlite3.Row
            self._conn.execute("PRAGMA journal_mode=WAL")
            self._conn.execute("PRAGMA synchronous=FULL")
            self._conn.executescript(_SCHEMA)
            if self._conn.execute("SELECT COUNT(*) FROM schema").fetchone()[0] == 0:
                self._conn.execute("INSERT INTO schema (version) VALUES (?)", (SCHEMA_VERSION,))
            version = self._conn.execute("SELECT MAX(version) FROM schema").fetchone()[0]
        except sqlite3.DatabaseError as exc:
            raise InputError(f"{self.path}: not a usable results database ({exc})") from None
        if version != SCHEMA_VERSION:
            raise InputError(f"{self.path}: results schema version {version}, expected {SCHEMA_VERSION}")
        self._known_environments = set()

    def close(self) -> None:
        self._conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -------------------------------------------------------------------------- writing

    def _insert(self, table: str, columns, row: dict) -> bool:
        values = [_to_sql(row.get(c)) for c in columns]
        sql = f"INSERT OR IGNORE INTO {table} ({', '.join(columns)}) VALUES ({', '.join('?' * len(columns))})"
        with self._conn:  # one transaction: the row is either fully stored or not at all
            self._conn.execute("BEGIN IMMEDIATE")
            cursor = self._conn.execute(sql, values)
        return cursor.rowcount == 1

    def record_instance(self, record: dict) -> None:
        """Store an instance's description (ignored when its key is already stored)."""
        row = dict(record)
        for column in ("source", "meta"):
            if not isinstance(row.get(column), (str, type(None))):
                row[column] = json.dumps(row[column], sort_keys=True, default=str)
        self._insert("instances", INSTANCE_COLUMNS, row)

    def record_environment(self, environment: dict) -> str:
        """Store an :func:`environment_info` dict once; return its id."""
        key = environment["environment_id"]
        if key not in self._known_environments:
            self._insert("environments", ("environment_id", "python", "platform", "machine", "packages"), environment)
            self._known_environments.add(key)
        return key

    def record_run(self, row: dict) -> bool:
        """Store one finished run; False when a run with the same key is already stored."""
        row = dict(row)
        for column in _JSON_COLUMNS:
            if not isinstance(row.get(column), (str, type(None))):
                row[column] = json.dumps(row[column], sort_keys=True, default=_json_default)
        if not isinstance(row.get("spins"), (str, type(None))):
            row["spins"] = encode_spins(row["spins"])
        row.setdefault("finished_at", time.time())
        return self._insert("runs", RUN_COLUMNS, row)

    def record_references(self, optima: dict) -> None:
        """Replace the stored reference optima (derived data, rewritten after each campaign).

        Parameters
        ----------
        optima : dict
            ``instance_key -> scoring.Reference``.
        """
        now = time.time()
        with self._conn:
            self._conn.execute("BEGIN IMMEDIATE")
            self._conn.execute("DELETE FROM reference_optima")
            self._conn.executemany(
                "INSERT INTO reference_optima (instance_key, energy, proven, run_key, solver, updated_at) "
                "VALUES (?, ?, ?, ?, ?, ?)",
                [(key, ref.energy, int(ref.proven), ref.run_key, ref.solver, now) for key, ref in optima.items()],
            )

    # -------------------------------------------------------------------------- reading

    def reference_optima(self) -> dict:
        """``instance_key -> {energy, proven, run_key, solver, updated_at}`` as last stored."""
        result = {}
        for r in self._conn.execute("SELECT * FROM reference_optima"):
            row = dict(r)
            row["proven"] = bool(row["proven"])
            result[row.pop("instance_key")] = row
        return result

    def finished_run_keys(self) -> set:
        """Keys of every stored run (these are skipped when a campaign resumes)."""
        return {r[0] for r in self._conn.execute("SELECT run_key FROM runs")}

    def count_runs(self) -> int:
        return int(self._conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])

    def runs(self, campaign: str | None = None) -> list:
        """Run records as dicts, JSON columns decoded; optionally only one campaign's."""
        sql = "SELECT * FROM runs"
        args = ()
        if campaign is not None:
            sql, args = sql + " WHERE campaign = ?", (campaign,)
        rows = []
        for r in self._conn.execute(sql + " ORDER BY family, instance, solver, seed, run_key", args):
            row = dict(r)
            for column in _JSON_COLUMNS:
                row[column] = json.loads(row[column]) if row[column] is not None else None
            for column in ("proven_optimal", "truth_mismatch"):
                row[column] = None if row[column] is None else bool(row[column])
            rows.append(row)
        return rows

    def instances(self) -> dict:
        """``instance_key -> record`` for every stored instance."""
        result = {}
        for r in self._conn.execute("SELECT * FROM instances"):
            row = dict(r)
            row["has_truth"] = bool(row["has_truth"])
            for column in ("source", "meta"):
                row[column] = json.loads(row[column]) if row[column] else None
            result[row["instance_key"]] = row
        return result

    def environments(self) -> dict:
        """``environment_id -> record`` (machine and packages decoded)."""
        result = {}
        for r in self._conn.execute("SELECT * FROM environments"):
            row = dict(r)
            row["machine"] = json.loads(row["machine"])
            row["packages"] = json.loads(row["packages"])
            result[row["environment_id"]] = row
        return result


def _json_default(value):
    import numpy as np

    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return str(value)
