"""The results store's schema: its tables and columns, and how a file is recognised as a store.

Tables: ``runs`` (one row per run), ``instances`` (one row per instance key), ``environments``
(package versions and machine information, referenced by each run), ``leases`` (runs being run
now) and ``reference_optima`` (each instance's E* and whether it is proven: derived from the runs,
rewritten after each campaign). :func:`inspect_store` reads a file's header and tables without
changing it; :class:`~qubo_bench.results.store.ResultStore` refuses a file that is neither empty
nor a store of this schema version.
"""

from __future__ import annotations

import os
import sqlite3

from qubo_bench.errors import InputError

__all__ = ["SCHEMA_VERSION", "RUN_COLUMNS", "WALL_CLOCK_COLUMNS", "WALL_CLOCK_INFO_KEYS", "without_wall_clock",
           "INSTANCE_COLUMNS", "NATURAL_KEY_COLUMNS", "NATURAL_KEY_INDEX", "duplicate_runs", "upgrade_runs_table", "SCHEMA_STATEMENTS", "inspect_store", "sqlite_uri", "read_only_uri"]

SCHEMA_VERSION = 1
#: Columns of the ``runs`` table, in order (documented in docs/campaigns.md).
RUN_COLUMNS = (
    "run_key", "campaign", "instance_key", "instance", "family", "dim", "n", "kind", "solver",
    "solver_name", "params", "seed", "time_limit", "budget", "status", "message", "energy", "spins",
    "wall_time", "proven_optimal", "lower_bound", "trace", "info", "accuracy",
    "accuracy_up_to_flip", "truth_mismatch", "environment_id", "finished_at",
)
#: Columns of ``runs`` whose values depend on the wall clock (and so on the machine and its load):
#: every other column is a function of the campaign alone. ``info`` is not one of them, but these
#: keys inside it are (timings the solvers report), and so is every key ending in ``_seconds`` or
#: ``_ns`` (``build_seconds``, ``bqm_seconds``, ``sampling_ns``, ...). CP-SAT's ``deterministic_time``
#: is a work count, not a time: it stays.
WALL_CLOCK_COLUMNS = ("wall_time", "trace", "finished_at")
WALL_CLOCK_INFO_KEYS = ("solver_wall_time", "timing", "stage_times", "chunks")
WALL_CLOCK_INFO_SUFFIXES = ("_seconds", "_ns")


def is_wall_clock_info_key(key: str) -> bool:
    """Whether the ``info`` key ``key`` holds a wall-clock measurement."""
    return key in WALL_CLOCK_INFO_KEYS or key.endswith(WALL_CLOCK_INFO_SUFFIXES)


def without_wall_clock(row: dict) -> dict:
    """A run row without its wall-clock columns and info keys: what two runs of a campaign share."""
    out = {k: v for k, v in row.items() if k not in WALL_CLOCK_COLUMNS}
    if isinstance(out.get("info"), dict):
        out["info"] = {k: v for k, v in out["info"].items() if not is_wall_clock_info_key(k)}
    return out


#: Columns of the ``instances`` table.
INSTANCE_COLUMNS = (
    "instance_key", "label", "family", "dim", "n", "n_faces", "energy_scale", "has_truth",
    "source", "meta",
)

SCHEMA_SQL = """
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
    time_limit REAL, budget TEXT, status TEXT NOT NULL, message TEXT, energy REAL, spins TEXT, wall_time REAL,
    proven_optimal INTEGER, lower_bound REAL, trace TEXT, info TEXT, accuracy REAL,
    accuracy_up_to_flip REAL, truth_mismatch INTEGER, environment_id TEXT, finished_at REAL
);
CREATE INDEX IF NOT EXISTS runs_by_instance ON runs (instance_key);
CREATE TABLE IF NOT EXISTS leases (
    run_key TEXT PRIMARY KEY, owner TEXT NOT NULL, host TEXT, pid INTEGER, heartbeat REAL
);
CREATE TABLE IF NOT EXISTS reference_optima (
    instance_key TEXT PRIMARY KEY,
    energy REAL, proven INTEGER, run_key TEXT, solver TEXT, updated_at REAL
);
"""


#: A run's natural key: what :func:`~qubo_bench.campaign.keys.run_key` hashes, as columns. The UNIQUE
#: index on it makes a duplicate run impossible by construction, whatever the hash does (a store
#: written before the index existed gets it when first opened for writing). NULL seeds and time
#: limits are compared as values, not as SQL's all-distinct NULLs; a NULL budget (orienter runs,
#: stores written before budgets) is a work budget.
NATURAL_KEY_COLUMNS = ("instance_key", "kind", "solver_name", "params", "seed", "time_limit", "budget")
_NATURAL_KEY_EXPRESSIONS = ("instance_key, kind, solver_name, IFNULL(params, ''), IFNULL(seed, -1), "
                            "IFNULL(time_limit, -1.0), IFNULL(budget, 'work')")
#: The index's name: ``runs_natural_key`` was its name before the budget was part of the key.
NATURAL_KEY_INDEX = "runs_natural_key_budget"
NATURAL_KEY_INDEX_SQL = f"CREATE UNIQUE INDEX IF NOT EXISTS {NATURAL_KEY_INDEX} ON runs ({_NATURAL_KEY_EXPRESSIONS});"
#: The statements of :data:`SCHEMA_SQL` one by one, so that a writer runs them and
#: :func:`upgrade_runs_table` in one transaction.
SCHEMA_STATEMENTS = tuple(s.strip() for s in SCHEMA_SQL.split(";") if s.strip())


def upgrade_runs_table(conn) -> None:
    """Give a store written by an older qubo-bench what this one writes: the ``budget`` column and
    the natural-key index with it (the older index without the budget is dropped). Idempotent."""
    columns = {row[1] for row in conn.execute("PRAGMA table_info(runs)")}
    if "budget" not in columns:
        conn.execute("ALTER TABLE runs ADD COLUMN budget TEXT")
    conn.execute("DROP INDEX IF EXISTS runs_natural_key")
    conn.execute(NATURAL_KEY_INDEX_SQL)


def duplicate_runs(conn) -> int:
    """How many stored runs repeat another's natural key (0 in any store with the UNIQUE index)."""
    columns = {row[1] for row in conn.execute("PRAGMA table_info(runs)")}
    key = _NATURAL_KEY_EXPRESSIONS if "budget" in columns else _NATURAL_KEY_EXPRESSIONS.rsplit(", IFNULL(budget", 1)[0]
    sql = f"SELECT COALESCE(SUM(c - 1), 0) FROM (SELECT COUNT(*) AS c FROM runs GROUP BY {key} HAVING c > 1)"
    return int(conn.execute(sql).fetchone()[0])


def sqlite_uri(path: str, **query) -> str:
    """The ``file:`` URI of ``path`` (quoted) with ``query`` parameters, e.g. ``mode=ro``."""
    from urllib.parse import quote

    suffix = "?" + "&".join(f"{k}={v}" for k, v in query.items()) if query else ""
    return "file:" + quote(os.path.abspath(path)) + suffix


def read_only_uri(path: str) -> str:
    """The URI that opens ``path`` read-only and changes nothing on disk.

    Without a -wal file nobody is writing the store: it is read as immutable, which leaves no -wal/-shm
    files behind (a plain ``mode=ro`` connection would create and keep them).
    """
    query = {"mode": "ro"} if os.path.exists(path + "-wal") else {"mode": "ro", "immutable": "1"}
    return sqlite_uri(path, **query)


def inspect_store(path) -> str:
    """What the file at ``path`` is, read without changing a byte of it.

    Returns
    -------
    str
        ``"missing"``, ``"empty"`` (0 bytes, or an SQLite file without tables) or ``"store"``
        (a qubo-bench results store of this schema version).

    Raises
    ------
    InputError
        Not an SQLite file, an SQLite file holding other tables, or a store of another schema
        version: one line naming the file.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        return "missing"
    if os.path.isdir(path):
        raise InputError(f"{path}: is a directory, not a results database")
    try:
        with open(path, "rb") as handle:
            header = handle.read(16)
    except OSError as exc:
        raise InputError(f"{path}: unreadable ({exc.strerror or exc})") from None
    if not header:
        return "empty"
    if header != b"SQLite format 3\x00":
        raise InputError(f"{path}: not a qubo-bench results database (not an SQLite file)")
    try:
        conn = sqlite3.connect(read_only_uri(path), uri=True, timeout=30.0)
        try:
            tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            version = None
            if "schema" in tables:
                version = conn.execute("SELECT MAX(version) FROM schema").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.DatabaseError as exc:
        raise InputError(f"{path}: not a usable SQLite database ({exc})") from None
    if not tables:
        return "empty"
    if not {"schema", "runs", "instances"} <= tables:
        shown = ", ".join(sorted(tables)[:5]) + (", ..." if len(tables) > 5 else "")
        raise InputError(f"{path}: an SQLite database of something else (tables {shown}), "
                         "not a qubo-bench results store; left unchanged")
    if version != SCHEMA_VERSION:
        newer = isinstance(version, int) and version > SCHEMA_VERSION
        raise InputError(f"{path}: results store of schema version {version}"
                         + (", written by a newer qubo-bench" if newer else "")
                         + f"; this qubo-bench reads version {SCHEMA_VERSION}; left unchanged")
    return "store"
