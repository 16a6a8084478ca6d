"""The runner: hard time limits, errors, skip rules, resume, the store and the export."""

import csv
import json
import math
import sqlite3

import pytest

from qubo_bench.campaign.executors import LocalExecutor
from qubo_bench.results.export import EXPORT_COLUMNS, export_results
from qubo_bench.campaign.prepared import random_ising_problem
from qubo_bench.campaign.runner import run_campaign
from qubo_bench.sandbox.process import Sandbox
from qubo_bench.campaign.toml_schema import parse_campaign
from qubo_bench.results.store import ResultStore, decode_spins

CAMPAIGN = """
[campaign]
name = "faults"
time_limit = 0.5
hard_limit = 1.5

[[instances]]
family = "random_ising"
grid = { n = [3, 6] }

[[solvers]]
name = "campaign_solvers:DescentSolver"
repetitions = 2

[[solvers]]
name = "campaign_solvers:HangingSolver"
max_n = 3

[[solvers]]
name = "campaign_solvers:CrashingSolver"

[[solvers]]
name = "campaign_solvers:DyingSolver"
max_n = 3

[[solvers]]
name = "campaign_solvers:SlowWarmupSolver"
max_n = 3
"""


@pytest.fixture(scope="module")
def faults_db(tmp_path_factory):
    db = tmp_path_factory.mktemp("faults") / "results.sqlite"
    campaign = parse_campaign(CAMPAIGN, path="faults.toml")
    with ResultStore(db) as store:
        outcome = run_campaign(campaign, store, LocalExecutor(2), progress=False)
        runs = store.runs()
    return db, campaign, outcome, runs


def _by_solver(runs):
    result = {}
    for run in runs:
        result.setdefault(run["solver"], []).append(run)
    return result


def test_campaign_completes_despite_faults(faults_db):
    _, _, outcome, runs = faults_db
    assert outcome.total == 9 and outcome.ran == 9 and outcome.not_applicable == 3
    assert len(runs) == 9 and len({r["run_key"] for r in runs}) == 9
    assert outcome.statuses == {"ok": 5, "timeout": 1, "error": 3}


def test_hanging_solver_is_killed_at_the_hard_limit(faults_db):
    (hang,) = [r for r in _by_solver(faults_db[3])["hanging"] if r["status"] != "skipped"]
    assert hang["status"] == "timeout" and hang["energy"] is None
    assert hang["wall_time"] >= 1.5  # killed no earlier than the limit; how much later depends on the load
    assert "hard wall-clock limit 1.5 s" in hang["message"]


def test_errors_are_recorded_with_their_message(faults_db):
    runs = _by_solver(faults_db[3])
    crashes = runs["crashing"]
    assert {r["status"] for r in crashes} == {"error"}
    assert {r["message"] for r in crashes} == {"RuntimeError: deliberate crash on n=3",
                                               "RuntimeError: deliberate crash on n=6"}
    (died,) = [r for r in runs["dying"] if r["status"] != "skipped"]
    assert died["status"] == "error" and "exit code 7" in died["message"]
    assert "dying solver says goodbye" in died["message"]


def test_warm_up_is_not_timed_and_not_limited_by_the_hard_limit(faults_db):
    # Warming up sleeps 1.5 s, as long as the hard limit; the run itself is instantaneous. Order,
    # not speed: the warm-up ended before the timed solve began, and the limit did not kill it.
    (run,) = [r for r in _by_solver(faults_db[3])["slow-warmup"] if r["status"] != "skipped"]
    assert run["status"] == "ok"
    assert run["info"]["warmed_up_at"] is not None
    assert run["info"]["warmed_up_at"] <= run["info"]["solve_started_at"]


def test_setup_limit_bounds_start_up_and_warm_up():
    # A solver whose warm_up() sleeps 30 s against a 3 s setup limit: status timeout, not error.
    problem = random_ising_problem(3, seed=0)
    task = {"instance_key": "k", "kind": "solver", "solver_name": "campaign_solvers:SlowWarmupSolver",
            "params": {"seconds": 30.0}, "seed": 0, "time_limit": 1.0, "hard_limit": 1.0, "warmup": True}
    sandbox = Sandbox(setup_limit=3.0)
    try:
        result = sandbox.execute(task, {"instance_key": "k", "problem": problem, "instance": None, "patches": None})
    finally:
        sandbox.close()
    assert result["status"] == "timeout" and "warm-up exceeded the setup limit 3 s" in result["message"]


def test_skip_rules_are_applied_at_plan_time_and_said_once(faults_db):
    _, _, outcome, runs = faults_db
    # No row for a run the campaign's rules exclude: the n = 6 instance has no run of the max_n = 3 solvers.
    assert not [r for r in runs if r["status"] == "skipped"]
    assert sorted(r["solver"] for r in runs if r["n"] == 6) == ["crashing", "descent", "descent"]
    assert outcome.not_applicable_text == ("3 runs excluded by the campaign's rules (dying: n above max_n = 3 ×1; "
                                           "hanging: n above max_n = 3 ×1; slow-warmup: n above max_n = 3 ×1)")


def test_rows_carry_results_and_environment(faults_db):
    db, _, _, runs = faults_db
    descent = _by_solver(runs)["descent"]
    for run in descent:
        spins = decode_spins(run["spins"])
        assert len(spins) == run["n"] and set(spins) <= {-1, 1}
        assert math.isfinite(run["energy"]) and run["wall_time"] >= 0 and run["params"] == {"restarts": 3}
    with ResultStore(db) as store:
        (env,) = store.environments().values()
        instances = store.instances()
    assert env["packages"]["numpy"] and env["machine"]["cpu_count"] >= 1
    assert all(r["environment_id"] == env["environment_id"] for r in runs if r["status"] != "skipped")
    assert {i["n"] for i in instances.values()} == {3, 6}
    with ResultStore(db) as store:
        references = store.reference_optima()
    assert set(references) == set(instances)
    for key, ref in references.items():
        best = min(r["energy"] for r in descent if r["instance_key"] == key)
        assert ref["energy"] == best and ref["proven"] is False and ref["solver"] == "descent"
    # The schema itself forbids duplicate run keys.
    with sqlite3.connect(db) as conn, pytest.raises(sqlite3.IntegrityError):
        conn.execute("INSERT INTO runs (run_key, instance_key, kind, solver, status) VALUES (?, 'x', 'solver', 's', 'ok')",
                     (runs[0]["run_key"],))


def test_resume_runs_nothing_twice(faults_db, tmp_path):
    db, campaign, _, runs = faults_db
    with ResultStore(db) as store:
        outcome = run_campaign(campaign, store, LocalExecutor(1), progress=False)
        assert outcome.already_done == 9 and outcome.ran == 0 and outcome.not_applicable == 3
        assert store.count_runs() == 9
    # One more seed: only the new runs happen.
    bigger = parse_campaign(CAMPAIGN.replace("repetitions = 2", "repetitions = 3"), path="faults.toml")
    with ResultStore(db) as store:
        outcome = run_campaign(bigger, store, LocalExecutor(1), progress=False)
        assert outcome.already_done == 9 and outcome.ran == 2
        assert store.count_runs() == 11


def test_export_csv_and_json(faults_db, tmp_path, capsys):
    db = faults_db[0]
    out = tmp_path / "runs.csv"
    assert export_results(db, "csv", out) >= 9
    with open(out, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == EXPORT_COLUMNS
    descent = [r for r in rows if r["solver"] == "descent"]
    assert all(r["reached"] == "1" and float(r["gap"]) == 0.0 for r in descent)  # the only solutions
    export_results(db, "json", None)
    data = json.loads(capsys.readouterr().out)
    assert len(data) == len(rows) and {"gap", "accuracy", "accuracy_up_to_flip"} <= set(data[0])
    timeouts = [r for r in data if r["status"] == "timeout"]
    assert timeouts and timeouts[0]["energy"] is None and timeouts[0]["gap"] is None
    with pytest.raises(ValueError, match="unknown export format"):
        export_results(db, "xml", None)


def test_store_keeps_a_row_once(tmp_path):
    with ResultStore(tmp_path / "s.sqlite") as store:
        row = dict(run_key="k", instance_key="i", kind="solver", solver="s", status="ok", energy=1.0)
        assert store.record_run(row) is True
        assert store.record_run({**row, "energy": 2.0}) is False
        assert store.count_runs() == 1 and store.runs()[0]["energy"] == 1.0
    with pytest.raises(ValueError, match="not a qubo-bench results database"):
        (tmp_path / "junk.sqlite").write_bytes(b"this is not sqlite" * 100)
        ResultStore(tmp_path / "junk.sqlite")


def test_runs_are_keyed_by_content_not_by_entry(tmp_path):
    text = """
[[instances]]
family = "random_ising"
params = { n = 4 }

[[instances]]
family = "random_ising"
params = { n = 4, density = 1.0 }   # the same numbers, spelled differently

[[solvers]]
name = "campaign_solvers:InstantSolver"

[[solvers]]
name = "campaign_solvers:InstantSolver"
params = { delay = 0.0 }            # the default, spelled out
label = "instant-again"
"""
    campaign = parse_campaign(text, path="dup.toml")
    assert len(campaign.instances) == 2 and len(campaign.solvers) == 2
    with ResultStore(tmp_path / "dup.sqlite") as store:
        outcome = run_campaign(campaign, store, LocalExecutor(1), progress=False)
        assert outcome.total == 1 and outcome.ran == 1 and store.count_runs() == 1
