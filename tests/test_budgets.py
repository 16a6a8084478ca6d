"""Two kinds of budget (issue 22 §3): a time budget searches until the limit and ends ``ok``; a work
budget ends on its work. Fake clocks only: no assertion on wall-clock time."""

import json
import math

import numpy as np
import pytest
from fake_clock import SteppingClock

from qubo_bench import scoring
from qubo_bench.errors import InputError
from solvers.testing import random_problem
from solvers import make_solver
from solvers.base import Deadline, ParameterError
from solvers.harness import checked_solve

#: Each heuristic's work budget, small, and the info key counting its units of work.
WORK = {
    "rank2": ({"restarts": 2, "max_failures": 1}, "restarts_done"),
    "neal": ({"num_reads": 3, "num_sweeps": 20}, "reads_done"),
    "tabu": ({"num_reads": 2, "num_restarts": 1, "coefficient_z_first": 20, "lower_bound_z": 200}, "reads_done"),
    "steepest-descent": ({"num_reads": 3}, "reads_done"),
}


@pytest.mark.parametrize("name", sorted(WORK))
def test_a_time_budget_runs_past_the_work_budget_and_ends_ok(name, monkeypatch):
    params, done_key = WORK[name]
    solver = make_solver(name, **params)
    problem = random_problem(10, seed=3)
    monkeypatch.setattr(Deadline, "clock", staticmethod(SteppingClock(0.01)))
    work = checked_solve(solver, problem, time_limit=20.0, seed=1)
    timed = checked_solve(solver, problem, time_limit=20.0, seed=1, budget="time")
    assert work.status == "ok" and work.info["budget"] == "work" and work.info[done_key] == max(
        params.get("restarts", 0), params.get("num_reads", 0))
    assert timed.status == "ok" and timed.info["budget"] == "time"  # the limit reached: the budget used
    assert timed.info[done_key] > work.info[done_key]  # it kept going: more restarts, more reads
    assert timed.energy <= work.energy + 1e-9 * problem.energy_scale
    assert timed.trace and all(t <= 20.0 + 1.0 for t, _ in timed.trace)


def test_a_work_budget_is_the_same_under_any_clock(monkeypatch):
    problem = random_problem(10, seed=4)
    solver = make_solver("rank2", restarts=3)
    untimed = checked_solve(solver, problem, seed=2)
    monkeypatch.setattr(Deadline, "clock", staticmethod(SteppingClock(0.001)))
    timed = checked_solve(solver, problem, time_limit=1e6, seed=2)
    assert timed.info["restarts_done"] == untimed.info["restarts_done"] == 3
    assert np.array_equal(timed.spins, untimed.spins)


def test_time_budget_needs_a_limit_and_a_solver_that_has_one():
    problem = random_problem(6, seed=0)
    with pytest.raises(ParameterError, match="needs a time limit"):
        checked_solve(make_solver("rank2"), problem, budget="time")
    with pytest.raises(ParameterError, match="cpsat has no time budget"):
        checked_solve(make_solver("cpsat"), problem, time_limit=1.0, budget="time")
    with pytest.raises(ParameterError, match="'work' or 'time'"):
        checked_solve(make_solver("rank2"), problem, time_limit=1.0, budget="fast")
    assert checked_solve(make_solver("cpsat"), problem, time_limit=5.0).info["budget"] == "work"


CAMPAIGN = """
[campaign]
name = "mine"
time_limit = 0.3
repetitions = 2

[[instances]]
family = "random_ising"
params = {{ n = 8 }}

[[solvers]]
name = "rank2"
params = {{ restarts = 1, max_failures = 0 }}
{extra}
"""


def test_campaign_budget_key_is_validated():
    from qubo_bench.campaign.toml_schema import parse_campaign

    work = parse_campaign(CAMPAIGN.format(extra=""), path="c.toml").solvers[0]
    timed = parse_campaign(CAMPAIGN.format(extra='budget = "time"'), path="c.toml").solvers[0]
    assert work.budget == "work" and timed.budget == "time"
    assert timed.label == work.label + "/time"
    with pytest.raises(InputError, match="budget.*must be one of"):
        parse_campaign(CAMPAIGN.format(extra='budget = "fast"'), path="c.toml")
    with pytest.raises(InputError, match="cpsat has no time budget"):
        parse_campaign(CAMPAIGN.format(extra='[[solvers]]\nname = "cpsat"\nbudget = "time"'), path="c.toml")
    with pytest.raises(InputError, match="orienters have no budget"):
        parse_campaign(CAMPAIGN.format(extra='[[orienters]]\nname = "rays"\nbudget = "work"'), path="c.toml")


def test_shipped_default_campaign_is_on_work_budgets():
    from qubo_bench.campaign.toml_schema import load_campaign

    solvers = [s for s in load_campaign().solvers if s.kind == "solver"]
    assert solvers and all(s.budget == "work" for s in solvers)


def test_work_budget_run_keys_are_those_of_before_budgets():
    from qubo_bench.campaign.keys import canonical_json, run_key

    import hashlib

    before = hashlib.sha256(canonical_json({"instance": "i", "kind": "solver", "solver": "neal", "params": {},
                                            "seed": 0, "time_limit": 1.0}).encode()).hexdigest()
    assert run_key("i", "solver", "neal", {}, 0, 1.0) == run_key("i", "solver", "neal", {}, 0, 1.0, "work") == before
    assert run_key("i", "solver", "neal", {}, 0, 1.0, "time") != before


def test_the_store_records_the_budget_and_the_report_reads_tts_from_traces(tmp_path):
    """Both budgets of rank2 in one campaign (not named scale*): the store's rows say their budget,
    and the time-budget row of the per-(instance, solver) table takes its TTS99 from the traces."""
    from qubo_bench.campaign.executors import LocalExecutor
    from qubo_bench.results.export import export_rows
    from qubo_bench.results.scored import read_scored
    from qubo_bench.campaign.runner import run_campaign
    from qubo_bench.campaign.toml_schema import parse_campaign
    from qubo_bench.results.store import ResultStore

    text = CAMPAIGN.format(extra='[[solvers]]\nname = "rank2"\nparams = { restarts = 1, max_failures = 0 }\n'
                                 'budget = "time"\n')
    campaign = parse_campaign(text, path="mine.toml")
    db = tmp_path / "r.sqlite"
    with ResultStore(db) as store:
        run_campaign(campaign, store, LocalExecutor(1), progress=False)
        runs = store.runs()
    budgets = {(r["solver"], r["info"]["budget"]) for r in runs}
    label = campaign.solvers[0].label
    assert budgets == {(label, "work"), (label + "/time", "time")}
    timed = [r for r in runs if r["info"]["budget"] == "time"]
    assert all(r["status"] == "ok" and r["info"]["restarts_done"] > 1 for r in timed)
    read = read_scored(db)
    pairs = {p["solver"]: p for p in scoring.solver_instance_table(read.scored, n_boot=20)}
    assert pairs[label]["budget"] == "work" and pairs[label]["tts_basis"] == "runs"
    assert pairs[label + "/time"]["budget"] == "time" and pairs[label + "/time"]["tts_basis"] == "trace"
    scored_timed = [r for r in read.scored if r["solver"] == label + "/time"]
    arrivals = [scoring.time_to_target(r) for r in scored_timed]
    assert pairs[label + "/time"]["tts99"] == scoring.trace_time_to_solution(arrivals)
    exported = {r["run_key"]: r for r in export_rows(db)}
    assert {exported[r["run_key"]]["budget"] for r in timed} == {"time"}
    json.dumps([exported[r["run_key"]]["time_to_target"] for r in timed])  # numbers, not objects


def _run(trace, *, energy=1.0, budget="time", setup=None, wall_time=5.0, campaign="mine"):
    info = {"budget": budget}
    if setup is not None:
        info["setup_seconds"] = setup
    return {"run_key": f"r{len(trace)}{energy}{setup}{wall_time}", "instance_key": "i", "instance": "i",
            "family": "f", "n": 4, "solver": "s", "solver_name": "s", "kind": "solver", "campaign": campaign,
            "status": "ok", "energy": energy, "wall_time": wall_time, "trace": trace, "info": info,
            "proven_optimal": False, "lower_bound": None}


def test_trace_tts_is_the_best_restart_time():
    """Four time-budget runs reach E* = 1 at search times 1, 2, 4 and never: restarting every τ
    succeeds with p(τ) = 1/4, 2/4, 3/4, so TTS99 = min τ·ln(0.01)/ln(1 − p(τ))."""
    expected = min(t * math.log(0.01) / math.log(1 - p) for t, p in ((1, 0.25), (2, 0.5), (4, 0.75)))
    assert scoring.trace_time_to_solution([1.0, 2.0, 4.0, math.inf]) == pytest.approx(expected)
    assert scoring.trace_time_to_solution([math.inf, math.inf]) == math.inf
    assert scoring.trace_time_to_solution([3.0, 3.0]) == 3.0  # every run arrives: one run of 3 s
    runs = [_run([(0.5, 3.0), (1.0, 1.0)]), _run([(2.0, 1.0)]), _run([(1.0, 2.0), (4.0, 1.0)]),
            _run([(1.0, 2.0)], energy=2.0)]
    scored, _ = scoring.score_runs(runs, {"i": {"energy_scale": 10.0}})
    row = scoring.solver_instance_table(scored, n_boot=50)[0]
    assert row["budget"] == "time" and row["tts_basis"] == "trace"
    assert row["tts99"] == pytest.approx(expected)
    assert row["tts99_low"] <= row["tts99"] <= row["tts99_high"]
    assert row["median_time_to_target"] == 3.0  # 1, 2, 4, inf
    work = scoring.solver_instance_table(scoring.score_runs([_run([(1.0, 1.0)], budget="work")],
                                                            {"i": {"energy_scale": 10.0}})[0])[0]
    assert work["budget"] == "work" and work["tts99"] == 5.0  # the run-based definition: one run of 5 s


def test_setup_is_not_charged_to_the_search():
    scored, _ = scoring.score_runs([_run([(3.0, 1.0)], setup=2.5)], {"i": {"energy_scale": 10.0}})
    assert scoring.time_to_target(scored[0]) == pytest.approx(0.5)
    # A set-up claimed past the first solution is cut at it: a solution cannot precede the search.
    scored, _ = scoring.score_runs([_run([(1.0, 2.0), (3.0, 1.0)], setup=100.0)], {"i": {"energy_scale": 10.0}})
    assert scoring.setup_time(scored[0]) == 1.0 and scoring.time_to_target(scored[0]) == pytest.approx(2.0)
    for bad in (-1.0, math.nan, "3", True):
        assert scoring.setup_time(_run([(1.0, 1.0)], setup=bad)) == 0.0


def test_solve_runs_heuristics_on_a_time_budget_by_default(tmp_path, capsys):
    from qubo_bench.cli import main
    from solvers import formats

    path = tmp_path / "p.npz"
    formats.write_energy_npz(path, random_problem(8, seed=1, kind="integer"))
    assert main(["solve", str(path), "--solver", "rank2", "--time-limit", "0.3", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["status"] == "ok" and payload["info"]["budget"] == "time"  # how far it got is the clock's
    assert main(["solve", str(path), "--solver", "rank2", "--time-limit", "5", "--budget", "work", "--json"]) == 0
    work = json.loads(capsys.readouterr().out)
    assert work["info"]["budget"] == "work" and work["info"]["restarts_done"] == 10
    assert main(["solve", str(path), "--solver", "cpsat", "--time-limit", "5"]) == 0  # exact: work by default
    assert "budget      work" in capsys.readouterr().out
    for args, message in ((["--solver", "cpsat", "--time-limit", "5", "--budget", "time"], "no time budget"),
                          (["--solver", "rank2", "--budget", "time"], "needs --time-limit")):
        assert main(["solve", str(path), *args]) == 2
        assert message in capsys.readouterr().err
