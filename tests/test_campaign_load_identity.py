"""The same campaign gives the same rows under load (issue 10 §6).

A representative subset of the default campaign (every built-in solver on 2D and 3D families,
and an orienter) runs twice into two stores, the second time with both cores hogged by busy
loops. Every column except the wall-clock ones (:data:`~qubo_bench.results.sql_schema.WALL_CLOCK_COLUMNS`)
must be identical: work budgets, not the clock, end every run.
"""

import subprocess
import sys

from qubo_bench.campaign.executors import LocalExecutor
from qubo_bench.campaign.runner import run_campaign
from qubo_bench.campaign.toml_schema import parse_campaign
from qubo_bench.results.store import ResultStore
from qubo_bench.results.sql_schema import RUN_COLUMNS, WALL_CLOCK_COLUMNS, without_wall_clock


def _cpsat_entry() -> str:
    from solvers.registry import solver_info

    if "deterministic_time" not in solver_info("cpsat").solver_class.parameter_names():
        return ""  # this branch's cpsat has no deterministic budget yet: leave it out
    return """
[[solvers]]
name = "cpsat"
params = { num_workers = 1, deterministic_time = 1.0 }
repetitions = 1
"""


SUBSET = """
[campaign]
name = "subset"
time_limit = 120.0
hard_limit = 300.0
repetitions = 2

[assembly]
method = "boundary"
eps = 1e-3

[[instances]]
family = "gaps3d"
params = { faces = 320, patches = 6 }

[[instances]]
family = "cracks3d"
params = { faces = 320, patches = 8 }

[[instances]]
family = "gaps2d"
params = { segments = 96, pieces = 12 }

[[solvers]]
name = "exhaustive"
params = { num_threads = 1 }
repetitions = 1

[[solvers]]
name = "neal"
params = { num_reads = 10, num_sweeps = 200 }

[[solvers]]
name = "spectral"
params = { num_vectors = 3, num_samples = 20, polish = true }

[[orienters]]
name = "rays"
repetitions = 1
""" + _cpsat_entry()


def _rows(db):
    with ResultStore(db, readonly=True) as store:
        return {r["run_key"]: without_wall_clock(r) for r in store.runs()}


def _run(db):
    campaign = parse_campaign(SUBSET, path="subset.toml")
    with ResultStore(db) as store:
        outcome = run_campaign(campaign, store, LocalExecutor(2), progress=False)
    assert outcome.ran == outcome.total and outcome.statuses == {"ok": outcome.total}
    return _rows(db)


def test_wall_clock_columns_are_run_columns_and_only_those_are_dropped():
    assert set(WALL_CLOCK_COLUMNS) <= set(RUN_COLUMNS)
    row = {c: c for c in RUN_COLUMNS} | {"info": {"solver_wall_time": 1.0, "seed": 3}}
    kept = without_wall_clock(row)
    assert set(kept) == set(RUN_COLUMNS) - set(WALL_CLOCK_COLUMNS) and kept["info"] == {"seed": 3}


def test_rows_are_identical_with_both_cores_hogged(tmp_path):
    quiet = _run(tmp_path / "quiet.sqlite")
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        loaded = _run(tmp_path / "loaded.sqlite")
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    assert set(quiet) == set(loaded) and len(quiet) >= 10
    for key in quiet:
        assert quiet[key] == loaded[key], {c: (quiet[key][c], loaded[key][c]) for c in quiet[key]
                                           if quiet[key][c] != loaded[key][c]}
