"""The Dask executor on a LocalCluster gives the same results as the local executor."""

import pytest

from qubo_bench.campaign.executors import DaskExecutor, LocalExecutor
from qubo_bench.campaign.runner import run_campaign
from qubo_bench.campaign.toml_schema import parse_campaign
from qubo_bench.results.store import ResultStore

distributed = pytest.importorskip("distributed")

CAMPAIGN = """
[campaign]
name = "dask"
time_limit = 2
hard_limit = 2

[[instances]]
family = "random_ising"
grid = { n = [6, 9] }
seeds = [0, 1]

[[solvers]]
name = "campaign_solvers:DescentSolver"
params = { restarts = 1 }
repetitions = 3

[[solvers]]
name = "campaign_solvers:HangingSolver"
max_n = 6
seeds = [0]
"""

COMPARED = ("status", "energy", "spins", "proven_optimal", "n", "instance_key", "solver", "seed", "params")


def _run(executor, db):
    campaign = parse_campaign(CAMPAIGN, path="dask.toml")
    with ResultStore(db) as store:
        outcome = run_campaign(campaign, store, executor, progress=False)
        runs = store.runs()
    return outcome, {r["run_key"]: {c: r[c] for c in COMPARED} for r in runs}


def test_dask_matches_local(tmp_path):
    _, local = _run(LocalExecutor(2), tmp_path / "local.sqlite")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        outcome, remote = _run(DaskExecutor(client=client), tmp_path / "dask.sqlite")
    assert outcome.ran == 14 and outcome.statuses == {"ok": 12, "timeout": 2}
    assert remote == local
    # Different seeds really do give different runs here, so the equality above means something.
    assert len({(r["instance_key"], r["spins"]) for r in local.values() if r["solver"].startswith("descent")}) > 4
