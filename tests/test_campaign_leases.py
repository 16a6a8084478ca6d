"""Runners sharing one store split the plan through leases; a dead runner's lease is taken over.

Executions are counted by ``campaign_solvers:CountingSolver``, which appends one line per finished
solve to a log file. Gates (files whose existence holds a run) make the interleavings certain
rather than a matter of timing.
"""

import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from collections import Counter

import pytest

from qubo_bench.results.store import ResultStore

TESTS = os.path.dirname(os.path.abspath(__file__))
INSTANCES = 4
SEEDS = 6
TOTAL = INSTANCES * SEEDS


def _campaign(tmp_path, hold_seed: int) -> str:
    log, gate = tmp_path / "executions.log", tmp_path / "gate"
    text = f"""
[campaign]
name = "shared"
time_limit = 30
hard_limit = 120

[[instances]]
family = "random_ising"
grid = {{ n = [3, 4, 5, 6] }}

[[solvers]]
name = "campaign_solvers:CountingSolver"
params = {{ log = "{log}", gate = "{gate}", hold_seed = {hold_seed}, delay = 0.02 }}
repetitions = {SEEDS}
"""
    path = tmp_path / "shared.toml"
    path.write_text(text)
    gate.write_text("")
    return str(path)


def _lines(path) -> list:
    if not os.path.exists(path):
        return []
    with open(path) as handle:
        return handle.read().splitlines()


def _count(db) -> int:
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as conn:
            return conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


def _wait(condition, what, procs, seconds=180):
    deadline = time.monotonic() + seconds
    while not condition():
        assert all(p.poll() is None for p in procs), f"a runner ended before {what}"
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.02)


@pytest.fixture
def start_runner():
    started = []

    def start(campaign, db):
        env = {**os.environ, "PYTHONPATH": TESTS + os.pathsep + os.environ.get("PYTHONPATH", "")}
        proc = subprocess.Popen([sys.executable, "-m", "qubo_bench", "run", campaign, "--db", str(db),
                                 "--workers", "1", "--quiet"], env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, start_new_session=True)
        started.append(proc)
        return proc

    yield start
    for proc in started:  # nothing may outlive a failed assertion
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()


def _summary(stderr: bytes) -> dict:
    text = stderr.decode()
    match = re.search(r"(\d+) runs \((\d+) already in [^,]*?(?:, (\d+) being run by another "
                      r"runner on .*?)?, (\d+) run now by this process", text)
    assert match, text
    total, done, others, ran = (int(g or 0) for g in match.groups())
    return {"total": total, "done": done, "others": others, "ran": ran}


def test_two_concurrent_runners_run_every_run_exactly_once(tmp_path, start_runner):
    campaign = _campaign(tmp_path, hold_seed=0)
    db = tmp_path / "results.sqlite"
    log = tmp_path / "executions.log"
    first = start_runner(campaign, db)
    second = start_runner(campaign, db)
    # Each runner (one worker each) stops at the first seed-0 run it claims: once two are held,
    # both runners are certainly running at the same time.
    _wait(lambda: len(_lines(str(log) + ".started")) >= 2, "both runners to hold a run", [first, second])
    os.unlink(tmp_path / "gate")
    summaries = []
    for proc in (first, second):
        _, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, stderr.decode()
        summaries.append(_summary(stderr))
    executions = Counter(_lines(log))
    assert len(executions) == TOTAL and set(executions.values()) == {1}
    assert _count(db) == TOTAL
    # Each summary is honest: what this process ran, and no more.
    assert sum(s["ran"] for s in summaries) == TOTAL
    assert all(s["ran"] >= 1 for s in summaries)
    for s in summaries:
        assert s["total"] == TOTAL == s["done"] + s["others"] + s["ran"]
    with ResultStore(db, readonly=True) as store:
        assert store.leases() == []


def test_kill_9_then_resume_loses_nothing_and_repeats_nothing(tmp_path, start_runner):
    campaign = _campaign(tmp_path, hold_seed=3)
    db = tmp_path / "results.sqlite"
    log = tmp_path / "executions.log"
    proc = start_runner(campaign, db)
    # The runner is held in the middle of its first seed-3 run, every earlier run stored.
    _wait(lambda: _lines(str(log) + ".started") and _count(db) == len(_lines(log)) > 0, "a held run", [proc])
    os.killpg(proc.pid, signal.SIGKILL)  # the runner and its worker, mid-run
    proc.wait()
    stored = _count(db)
    with ResultStore(db, readonly=True) as store:
        (lease,) = store.leases()  # the run being executed, its owner now dead
    assert lease["pid"] == proc.pid
    os.unlink(tmp_path / "gate")
    resumed = start_runner(campaign, db)
    _, stderr = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, stderr.decode()
    summary = _summary(stderr)
    assert summary["done"] == stored and summary["ran"] == TOTAL - stored and summary["others"] == 0
    executions = Counter(_lines(log))
    assert len(executions) == TOTAL and set(executions.values()) == {1}
    assert _count(db) == TOTAL


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_lease_rules(tmp_path):
    import platform

    with ResultStore(tmp_path / "s.sqlite") as store:
        conn = store._conn

        def lease(key, host, pid, age):
            conn.execute("INSERT OR REPLACE INTO leases VALUES (?, 'someone-else', ?, ?, ?)",
                         (key, host, pid, time.time() - age))

        lease("live-here", platform.node(), os.getppid(), 0)
        lease("dead-here", platform.node(), _dead_pid(), 0)
        lease("live-elsewhere", "another-host", 1, 0)
        lease("stale-elsewhere", "another-host", 1, 10**6)
        assert store.claim_run("live-here") == "busy"
        assert store.claim_run("dead-here") == "claimed"
        assert store.claim_run("live-elsewhere") == "busy"
        assert store.claim_run("stale-elsewhere") == "claimed"
        assert store.claim_run("fresh") == "claimed" and store.claim_run("fresh") == "claimed"  # ours already
        store.record_run(dict(run_key="fresh", instance_key="i", kind="solver", solver="s", status="ok"))
        assert store.claim_run("fresh") == "done"
        assert {r["run_key"] for r in store.leases() if r["owner"] == store.owner} == {"dead-here", "stale-elsewhere"}
    with ResultStore(tmp_path / "s.sqlite", readonly=True) as store:  # closing released ours
        assert {r["run_key"] for r in store.leases()} == {"live-here", "live-elsewhere"}
