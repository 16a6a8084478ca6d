"""Resume after SIGKILL: a killed campaign loses no stored run, and finishing it adds no duplicate."""

import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

TESTS = os.path.dirname(os.path.abspath(__file__))

CAMPAIGN = """
[campaign]
name = "killme"
time_limit = 5

[[instances]]
family = "random_ising"
grid = { n = [3, 4, 5, 6] }

[[solvers]]
name = "campaign_solvers:InstantSolver"
params = { delay = 0.04 }
repetitions = 10
"""
TOTAL = 40


def _count(db):
    if not os.path.exists(db):
        return 0
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as conn:
            return conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    except sqlite3.OperationalError:  # the tables are not created yet
        return 0


@pytest.fixture
def start_campaign():
    """Start ``qubo-bench run`` in its own process group; whatever is left is killed at teardown."""
    started = []

    def start(campaign, db):
        env = {**os.environ, "PYTHONPATH": TESTS + os.pathsep + os.environ.get("PYTHONPATH", "")}
        proc = subprocess.Popen([sys.executable, "-m", "qubo_bench", "run", str(campaign), "--db", str(db),
                                 "--workers", "1", "--quiet"],
                                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
        started.append(proc)
        return proc

    yield start
    for proc in started:  # a failed assertion must not leave a campaign (and its workers) running
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()


def test_sigkill_then_resume_gives_exact_rows(tmp_path, start_campaign):
    campaign = tmp_path / "killme.toml"
    campaign.write_text(CAMPAIGN)
    db = str(tmp_path / "results.sqlite")
    for kill_at in (6, 20):
        proc = start_campaign(campaign, db)
        deadline = time.monotonic() + 90
        while _count(db) < kill_at and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert proc.poll() is None, "the campaign finished before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its worker process, mid-campaign
        proc.wait()
        stored = _count(db)
        assert kill_at <= stored < TOTAL
    proc = start_campaign(campaign, db)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr.decode()
    assert f"{TOTAL} runs ({stored} already in" in stderr.decode()
    with sqlite3.connect(db) as conn:
        count, distinct = conn.execute("SELECT COUNT(*), COUNT(DISTINCT run_key) FROM runs").fetchone()
        statuses = {s for (s,) in conn.execute("SELECT DISTINCT status FROM runs")}
        seeds = conn.execute("SELECT COUNT(DISTINCT instance_key || ':' || seed) FROM runs").fetchone()[0]
    assert count == distinct == seeds == TOTAL
    assert statuses == {"ok"}


def _children(pid):
    """Child processes of ``pid``, whichever of its threads started them."""
    children = []
    try:
        for tid in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{tid}/children") as handle:
                children += [int(c) for c in handle.read().split()]
    except OSError:
        pass
    return children


def test_worker_exits_when_the_campaign_is_killed(tmp_path, start_campaign):
    campaign = tmp_path / "hang.toml"
    campaign.write_text(CAMPAIGN.replace("InstantSolver", "HangingSolver").replace("params = { delay = 0.04 }", "")
                        .replace("time_limit = 5", "time_limit = 60"))
    proc = start_campaign(campaign, tmp_path / "hang.sqlite")
    deadline = time.monotonic() + 60
    workers = []
    while not workers and time.monotonic() < deadline:
        workers = _children(proc.pid)
        time.sleep(0.05)
    assert workers, "no worker process started"
    time.sleep(0.5)  # the worker is now inside the hanging solver
    os.kill(proc.pid, signal.SIGKILL)  # the campaign only, not its worker
    proc.wait()
    deadline = time.monotonic() + 10
    while any(os.path.exists(f"/proc/{w}") and _state(w) != "Z" for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(os.path.exists(f"/proc/{w}") and _state(w) != "Z" for w in workers)


def _state(pid):
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().rsplit(")", 1)[1].split()[0]
    except OSError:
        return "gone"
