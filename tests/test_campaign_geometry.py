"""A geometry campaign end to end: built-in solvers, orienters, ground-truth scores, the summary."""

import math

import pytest

from qubo_bench import scoring
from qubo_bench.campaign.executors import LocalExecutor
from qubo_bench.campaign.runner import run_campaign
from qubo_bench.campaign.toml_schema import parse_campaign
from qubo_bench.results.store import ResultStore, decode_spins

CAMPAIGN = """
[campaign]
name = "geometry"
time_limit = 5

[[instances]]
family = "gaps2d"        # the paper's success case: argmin E is the truth up to a global flip
params = { segments = 48 }
grid = { pieces = [4, 6] }

[[solvers]]
name = "exhaustive"
params = { num_threads = 1 }

[[solvers]]
name = "spectral"
repetitions = 2

[[orienters]]
name = "campaign_solvers:TruthOrienter"

[[orienters]]
name = "campaign_solvers:TruthOrienter"
params = { inverted = true }
"""


@pytest.fixture(scope="module")
def scored(tmp_path_factory):
    db = tmp_path_factory.mktemp("geometry") / "results.sqlite"
    campaign = parse_campaign(CAMPAIGN, path="geometry.toml")
    with ResultStore(db) as store:
        outcome = run_campaign(campaign, store, LocalExecutor(2), progress=False)
        runs, instances = store.runs(), store.instances()
    assert outcome.statuses == {"ok": 10}, outcome
    scored_runs, optima = scoring.score_runs(runs, instances)
    return scored_runs, instances, optima


def _runs(scored_runs, solver):
    runs = [r for r in scored_runs if r["solver"] == solver]
    assert runs, f"no runs of {solver}"
    return runs


def test_exhaustive_proves_the_truth_on_gaps(scored):
    scored_runs, instances, optima = scored
    assert {i["n"] for i in instances.values()} == {4, 6}
    for run in _runs(scored_runs, "exhaustive[num_threads=1]"):
        assert run["proven_optimal"] and run["reached"] and run["gap"] == 0.0
        # The global sign is chosen by the winding number, so the output is the truth itself.
        assert run["accuracy"] == pytest.approx(1.0) and run["accuracy_up_to_flip"] == pytest.approx(1.0)
        assert run["truth_mismatch"] is False
    assert all(ref.proven and ref.solver.startswith("exhaustive") for ref in optima.values())
    rows = scoring.instance_table(scored_runs, instances, optima)
    assert [r["argmin_differs_from_truth"] for r in rows] == [False, False]
    # The store keeps E(truth), which equals the proven optimum on these instances.
    for key, inst in instances.items():
        assert inst["meta"]["truth_energy"] == pytest.approx(optima[key].energy, abs=1e-9)


def test_orienters_are_scored_on_truth_and_energy(scored):
    scored_runs, _, _ = scored
    for run in _runs(scored_runs, "truth"):
        assert run["kind"] == "orienter" and run["accuracy"] == 1.0 and run["truth_mismatch"] is False
        assert run["reached"]  # the truth is the optimum here, so its energy is E*
        assert len(decode_spins(run["spins"])) == run["n"]
    for run in _runs(scored_runs, "truth[inverted=True]"):
        assert run["accuracy"] == 0.0 and run["accuracy_up_to_flip"] == 1.0 and run["truth_mismatch"] is False
        assert run["reached"]  # E(s) = E(-s)


def test_summary_rows(scored):
    scored_runs, instances, optima = scored
    summary = {r["solver"]: r for r in scoring.summary_table(scored_runs, instances, optima)}
    assert set(summary) == {"exhaustive[num_threads=1]", "spectral", "truth", "truth[inverted=True]"}
    exhaustive = summary["exhaustive[num_threads=1]"]
    assert exhaustive["proof_rate"] == 1.0 and exhaustive["success_rate"] == 1.0
    assert exhaustive["argmin_wrong"] == 0.0 and exhaustive["instances"] == 2
    assert summary["spectral"]["runs"] == 4 and not math.isnan(summary["spectral"]["accuracy"])
