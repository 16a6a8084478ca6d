"""The results store: one SQLite file, one tidy row per run, safe to kill at any moment.

Safety comes from SQLite itself: write-ahead logging, one transaction per recorded run, and a
primary key on the run key with ``INSERT OR IGNORE``, and a UNIQUE index on the run's natural key
(instance key, kind, solver, parameters, seed, time limit: ``NATURAL_KEY_COLUMNS``), so that no
two rows can describe the same run even if two run keys were ever computed for it. A process killed mid-write (even by
SIGKILL) leaves every committed run intact and never a duplicate; running the campaign again
skips the runs already stored (resume). Only the campaign's main process writes.

Several campaigns may share one file: before it runs a run, a runner claims it with a lease row
(:mod:`~qubo_bench.results.leases`), so concurrent runners split the plan, and a lease whose owner
died is taken over by the next runner that starts.

The tables and columns are in :mod:`~qubo_bench.results.sql_schema`. Nothing but a store is
ever written: :func:`~qubo_bench.results.sql_schema.inspect_store` reads a file's header and
tables without changing it, and a file that is neither empty nor a store of this schema is
refused. Readers (``export``, ``report``) open it with ``mode=ro``.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
import threading
import time

from qubo_bench.results.leases import Leases
from qubo_bench.results.sql_schema import (INSTANCE_COLUMNS, RUN_COLUMNS, SCHEMA_STATEMENTS, SCHEMA_VERSION, duplicate_runs,
                                           inspect_store, read_only_uri, upgrade_runs_table)
from qubo_bench.errors import InputError

__all__ = ["ResultStore", "encode_spins", "decode_spins"]

_JSON_COLUMNS = ("params", "trace", "info")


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


class ResultStore(Leases):
    """An open results database.

    Parameters
    ----------
    path : str or path-like
        The SQLite file. Writable (the default): created with its tables when missing or empty;
        any other file that is not a store of this schema is refused, unchanged.
    readonly : bool
        Open an existing store read-only (``mode=ro``): what ``export`` and ``report`` use. A
        missing or empty file is refused like a foreign one.

    Notes
    -----
    Use as a context manager, or call :meth:`close`. The connection may be shared by threads
    (the runner's workers claim runs while its main thread records them); each call holds a lock.
    """

    def __init__(self, path, *, readonly: bool = False):
        self.path = os.fspath(path)
        self.readonly = readonly
        self._lock = threading.RLock()
        self.owner = None
        self._created = []
        state = inspect_store(self.path)
        if readonly and state == "missing":
            raise InputError(f"{self.path}: no such results database")
        if readonly and state != "store":
            raise InputError(f"{self.path}: an empty file, not a qubo-bench results database; left unchanged")
        try:
            if readonly:
                self._conn = sqlite3.connect(read_only_uri(self.path), uri=True, timeout=30.0,
                                             isolation_level=None, check_same_thread=False)
                self._conn.row_factory = sqlite3.Row
                self._conn.execute("SELECT COUNT(*) FROM runs").fetchone()
            else:
                self._open_for_writing(state)
        except sqlite3.DatabaseError as exc:
            raise InputError(f"{self.path}: not a usable results database ({exc})") from None
        self._known_environments = set()

    def _open_for_writing(self, state: str) -> None:
        """Connect, create the tables (or add what an older store lacks: the natural-key index).

        A failure leaves no file behind that was not there before (the store, its -wal, its -shm).
        """
        self._created = [p for p in (self.path, self.path + "-wal", self.path + "-shm") if not os.path.exists(p)]
        self._conn = None
        try:
            self._conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None, check_same_thread=False)
            self._conn.row_factory = sqlite3.Row
            self._conn.execute("PRAGMA journal_mode=WAL")
            self._conn.execute("PRAGMA synchronous=FULL")
            if state == "store":
                duplicates = duplicate_runs(self._conn)
                if duplicates:
                    raise InputError(
                        f"{self.path}: written by an older qubo-bench, it holds {duplicates} duplicate runs (the same "
                        "instance, solver, parameters, seed and time limit); it can still be read (report, export) but "
                        "not written: run into a new --db")
            # One transaction: a runner creating the same store at the same moment sees no tables
            # (an empty file) or every table with its version, never tables without a version.
            self._conn.execute("BEGIN IMMEDIATE")
            try:
                for statement in SCHEMA_STATEMENTS:
                    self._conn.execute(statement)
                self._conn.execute(f"INSERT INTO schema (version) SELECT {SCHEMA_VERSION} "
                                   "WHERE NOT EXISTS (SELECT 1 FROM schema)")
                upgrade_runs_table(self._conn)  # an older store gets the budget column and the natural key
                self._conn.execute("COMMIT")
            except BaseException:
                self._conn.execute("ROLLBACK")
                raise
        except (sqlite3.Error, InputError) as exc:
            if self._conn is not None:
                self._conn.close()
            self._remove_created()
            if isinstance(exc, sqlite3.Error):
                raise InputError(f"{self.path}: cannot write the results database ({exc})") from None
            raise

    def _remove_created(self) -> None:
        for path in self._created:
            try:
                os.remove(path)
            except OSError:
                pass

    def discard_if_unused(self) -> None:
        """Close, and remove the store's files if this object created them and no run was stored.

        For a command that fails before its first run: it leaves no empty store, -wal or -shm file.
        """
        with self._lock:
            unused = (self.path in self._created and self.count_runs() == 0
                      and not self._conn.execute("SELECT 1 FROM leases LIMIT 1").fetchone())  # nobody else uses it
        self.close()
        if unused:
            self._remove_created()

    def close(self) -> None:
        with self._lock:
            if self.owner is not None and not self.readonly:
                try:
                    self.release_leases()
                except sqlite3.Error:
                    pass
            self._conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -------------------------------------------------------------------------- writing

    def _insert(self, table: str, columns, row: dict) -> bool:
        values = [_to_sql(row.get(c)) for c in columns]
        sql = f"INSERT OR IGNORE INTO {table} ({', '.join(columns)}) VALUES ({', '.join('?' * len(columns))})"
        with self._lock, self._conn:  # one transaction: the row is either fully stored or not at all
            self._conn.execute("BEGIN IMMEDIATE")
            cursor = self._conn.execute(sql, values)
            inserted = cursor.rowcount == 1
            if table == "runs":  # the run is finished: its lease (anyone's) has no more use
                self._conn.execute("DELETE FROM leases WHERE run_key = ?", (row["run_key"],))
        return inserted

    def record_instance(self, record: dict) -> None:
        """Store an instance's description (ignored when its key is already stored)."""
        row = dict(record)
        for column in ("source", "meta"):
            if not isinstance(row.get(column), (str, type(None))):
                row[column] = json.dumps(row[column], sort_keys=True, default=str)
        self._insert("instances", INSTANCE_COLUMNS, row)

    def record_environment(self, environment: dict) -> str:
        """Store an :func:`~qubo_bench.sandbox.environment.environment_info` dict once; return its id."""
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
        with self._lock, self._conn:
            self._conn.execute("BEGIN IMMEDIATE")
            self._conn.execute("DELETE FROM reference_optima")
            self._conn.executemany(
                "INSERT INTO reference_optima (instance_key, energy, proven, run_key, solver, updated_at) "
                "VALUES (?, ?, ?, ?, ?, ?)",
                [(key, ref.energy, int(ref.proven), ref.run_key, ref.solver, now) for key, ref in optima.items()],
            )

    # -------------------------------------------------------------------------- reading

    def _read(self, sql: str, args=(), *, json_columns=(), flags=()) -> list:
        """The rows of ``sql`` as dicts: ``json_columns`` decoded, ``flags`` (0/1) as bool, NULL as None."""
        with self._lock:
            records = self._conn.execute(sql, args).fetchall()
        rows = []
        for record in records:
            row = dict(record)
            for column in json_columns:
                row[column] = json.loads(row[column]) if row[column] else None
            for column in flags:
                row[column] = None if row[column] is None else bool(row[column])
            rows.append(row)
        return rows

    def reference_optima(self) -> dict:
        """``instance_key -> {energy, proven, run_key, solver, updated_at}`` as last stored."""
        return {row.pop("instance_key"): row
                for row in self._read("SELECT * FROM reference_optima", flags=("proven",))}

    def finished_run_keys(self) -> set:
        """Keys of every stored run (these are skipped when a campaign resumes)."""
        with self._lock:
            return {r[0] for r in self._conn.execute("SELECT run_key FROM runs")}

    def count_runs(self) -> int:
        with self._lock:
            return int(self._conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])

    def runs(self, campaign: str | None = None) -> list:
        """Run records as dicts, JSON columns decoded; optionally only one campaign's."""
        where, args = ("", ()) if campaign is None else (" WHERE campaign = ?", (campaign,))
        return self._read(f"SELECT * FROM runs{where} ORDER BY family, instance, solver, seed, run_key", args,
                          json_columns=_JSON_COLUMNS, flags=("proven_optimal", "truth_mismatch"))

    def instances(self) -> dict:
        """``instance_key -> record`` for every stored instance."""
        rows = self._read("SELECT * FROM instances", json_columns=("source", "meta"), flags=("has_truth",))
        return {row["instance_key"]: row for row in rows}

    def environments(self) -> dict:
        """``environment_id -> record`` (machine and packages decoded)."""
        rows = self._read("SELECT * FROM environments", json_columns=("machine", "packages"))
        return {row["environment_id"]: row for row in rows}


def _json_default(value):
    import numpy as np

    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return str(value)
