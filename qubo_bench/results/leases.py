"""Leases: how runners sharing one store split the plan and never run a run twice.

Before it runs a run, a runner claims it with a lease row (owner, host, PID, heartbeat) in one
``BEGIN IMMEDIATE`` transaction; it renews its leases every :data:`LEASE_HEARTBEAT` seconds, and a
lease whose owner died (its PID is gone on this host, or its heartbeat is older than
:data:`LEASE_TIMEOUT`) is taken over by the next runner that asks. :class:`Leases` holds the
methods; :class:`~qubo_bench.results.store.ResultStore` has them (its ``_conn``, ``_lock`` and
``owner``).
"""

from __future__ import annotations

import os
import platform
import time

__all__ = ["Leases", "LEASE_HEARTBEAT", "LEASE_TIMEOUT"]

#: Seconds between a runner's lease renewals, and the age after which a lease counts as abandoned
#: (its owner's host cannot be asked whether the process lives).
LEASE_HEARTBEAT = 5.0
LEASE_TIMEOUT = 120.0


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, owned by someone else
        return True
    except OSError:
        return True
    return True


def _lease_alive(lease, now: float) -> bool:
    """Whether a lease's owner may still be running its run."""
    if lease["heartbeat"] is None or now - lease["heartbeat"] > LEASE_TIMEOUT:
        return False
    if lease["host"] == platform.node() and lease["pid"] is not None:
        return _pid_alive(int(lease["pid"]))
    return True


class Leases:
    """The lease methods of :class:`~qubo_bench.results.store.ResultStore` (a mixin)."""

    def claim_run(self, run_key: str) -> str:
        """Claim ``run_key`` for this process, atomically across processes sharing the file.

        Returns
        -------
        str
            ``"claimed"`` (run it), ``"done"`` (a row exists already) or ``"busy"`` (another
            live runner holds its lease). A lease whose owner died (its PID is gone on this
            host, or its heartbeat is older than :data:`LEASE_TIMEOUT` seconds) is taken over.
        """
        if self.owner is None:
            self.owner = f"{platform.node()}:{os.getpid()}:{os.urandom(6).hex()}"
        now = time.time()
        with self._lock, self._conn:
            self._conn.execute("BEGIN IMMEDIATE")
            if self._conn.execute("SELECT 1 FROM runs WHERE run_key = ?", (run_key,)).fetchone():
                return "done"
            lease = self._conn.execute("SELECT owner, host, pid, heartbeat FROM leases WHERE run_key = ?",
                                       (run_key,)).fetchone()
            if lease is not None and lease["owner"] != self.owner and _lease_alive(lease, now):
                return "busy"
            self._conn.execute(
                "INSERT OR REPLACE INTO leases (run_key, owner, host, pid, heartbeat) VALUES (?, ?, ?, ?, ?)",
                (run_key, self.owner, platform.node(), os.getpid(), now))
        return "claimed"

    def heartbeat(self) -> None:
        """Renew every lease this process holds (call at least every :data:`LEASE_HEARTBEAT` s)."""
        if self.owner is None:
            return
        with self._lock, self._conn:
            self._conn.execute("BEGIN IMMEDIATE")
            self._conn.execute("UPDATE leases SET heartbeat = ? WHERE owner = ?", (time.time(), self.owner))

    def release_leases(self) -> None:
        """Give up every lease this process still holds (runs it claimed but did not finish)."""
        if self.owner is None:
            return
        with self._lock, self._conn:
            self._conn.execute("BEGIN IMMEDIATE")
            self._conn.execute("DELETE FROM leases WHERE owner = ?", (self.owner,))

    def leases(self) -> list:
        """Current leases as dicts (``run_key``, ``owner``, ``host``, ``pid``, ``heartbeat``)."""
        with self._lock:
            return [dict(r) for r in self._conn.execute("SELECT * FROM leases ORDER BY run_key")]
