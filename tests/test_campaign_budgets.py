"""Budgets that depend on n: the rule grammar, tables, clipping, the schema's checks, the plan's
resolution per instance and the budget each stored run got."""

import math
import re
from types import SimpleNamespace

import pytest

from qubo_bench.campaign.budgets import parse_size_rule
from qubo_bench.campaign.executors import LocalExecutor
from qubo_bench.campaign.plan import plan_runs
from qubo_bench.campaign.runner import run_campaign
from qubo_bench.campaign.toml_schema import parse_campaign
from qubo_bench.results.store import ResultStore
from qubo_bench.errors import InputError
from qubo_bench.sandbox.limits import hard_limit


@pytest.mark.parametrize("rule, n, expected", [
    ("2e-3 * n", 3000, 6.0),
    ("n", 7, 7.0),
    ("30 + 4e-3 * n", 1000, 34.0),
    ("0.5 * n^2", 4, 8.0),
    ("3e5 * n**-1", 1000, 300.0),
    ("1 + n + 2 * n^0.5", 9, 16.0),
])
def test_rule_values_are_the_closed_form(rule, n, expected):
    assert parse_size_rule(rule, limit=True).at(n) == pytest.approx(expected)


def test_clipping_and_integer_rounding():
    limit = parse_size_rule({"per_n": "2e-3 * n", "lo": 2, "hi": 20}, limit=True)
    assert [limit.at(n) for n in (1, 100, 1000, 3000, 10000, 10**6)] == [2.0, 2.0, 2.0, 6.0, 20.0, 20.0]
    assert isinstance(limit.at(3000), float)  # a limit is seconds: never rounded, even with integer bounds
    sweeps = parse_size_rule({"per_n": "3e5 * n^-1", "lo": 30, "hi": 1000}, limit=False)
    assert [sweeps.at(n) for n in (100, 939, 3000, 10000, 10**5)] == [1000, 319, 100, 30, 30]
    assert all(isinstance(sweeps.at(n), int) for n in (100, 939))
    unclipped = parse_size_rule({"per_n": "0.5 * n"}, limit=False)
    assert unclipped.at(3) == 1.5  # no integer bound: a float


def test_table_takes_the_nearest_size_on_a_log_scale():
    table = parse_size_rule({"per_n": {"100": 2, "1000": 5, "10000": 20}}, limit=False)
    # 316 is the geometric midpoint of 100 and 1000 (a tie goes to the smaller size); 939 is near 1000.
    assert [table.at(n) for n in (1, 100, 316, 317, 939, 3162, 3163, 10**6)] == [2, 2, 2, 5, 5, 5, 20, 20]
    clipped = parse_size_rule({"per_n": {"10": 1.5, "1000": 50.0}, "hi": 10.0}, limit=True)
    assert clipped.at(10) == 1.5 and clipped.at(900) == 10.0


@pytest.mark.parametrize("value, message", [
    ('__import__("os").system("true")', "cannot read the rule"),
    ("2 * m", "terms are joined by '+'"),
    ("2 *", "cannot read the rule"),
    ("n - 1", "terms are joined by '+'"),
    ({"per_n": "n", "clip": 3}, "unknown key 'clip'"),
    ({"per_n": "n", "lo": 5, "hi": 1}, "lo = 5 is above hi = 1"),
    ({"per_n": {"big": 1}}, "table sizes must be positive integers"),
    ({"per_n": {}}, "empty"),
    ({"per_n": {"10": "fast"}}, "must be a finite number"),
    ({"per_n": 3}, "per_n must be a rule string or a table"),
])
def test_bad_rules_are_refused_with_the_reason(value, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        parse_size_rule(value, limit=True)


CAMPAIGN = """
[campaign]
name = "budgets"

[[instances]]
family = "random_ising"
grid = { n = [3, 6] }

[[solvers]]
name = "campaign_solvers:DescentSolver"
label = "descent"
params = { restarts = { per_n = { 3 = 2, 6 = 5 } } }
time_limit = { per_n = "0.1 * n", lo = 0.4, hi = 0.5 }
repetitions = 2
"""


def test_schema_reports_a_bad_rule_with_its_line():
    text = CAMPAIGN.replace('"0.1 * n"', '"0.1 * k"')
    with pytest.raises(InputError) as error:
        parse_campaign(text, path="b.toml")
    assert str(error.value).startswith("b.toml: line 13: [[solvers]] #1 time_limit: cannot read the rule")
    text = CAMPAIGN.replace("{ 3 = 2, 6 = 5 }", '"n ^ x"')
    with pytest.raises(InputError, match=r"b.toml: line 12: \[\[solvers\]\] #1 params.restarts: cannot read"):
        parse_campaign(text, path="b.toml")


def test_schema_checks_the_solver_and_the_limits_at_every_size():
    neal = CAMPAIGN.replace('name = "campaign_solvers:DescentSolver"', 'name = "neal"').replace(
        "params = { restarts = { per_n = { 3 = 2, 6 = 5 } } }", 'params = { num_reads = { per_n = "1e-3 * n", hi = 5 } }')
    with pytest.raises(InputError, match=r"line 12: \[\[solvers\]\] #1 params.num_reads: at n = 1: .*num_reads"):
        parse_campaign(neal, path="b.toml")
    negative = CAMPAIGN.replace('lo = 0.4, hi = 0.5', 'hi = 0.5').replace('"0.1 * n"', '"0 * n"')
    with pytest.raises(InputError, match=r"line 13: .*time_limit: 0 \* n in \[-inf, 0.5\] gives 0.0 s at n = 1"):
        parse_campaign(negative, path="b.toml")
    crossed = CAMPAIGN.replace("repetitions = 2", 'repetitions = 2\nhard_limit = { per_n = "0.05 * n" }')
    with pytest.raises(InputError, match="hard_limit 0.05 is below time_limit 0.4 at n = 1"):
        parse_campaign(crossed, path="b.toml")
    with pytest.raises(InputError, match="a grid takes fixed values"):
        parse_campaign(CAMPAIGN.replace("repetitions = 2", 'grid = { restarts = [{ per_n = "n" }] }'), path="b.toml")


def _prepared(n, key):
    return SimpleNamespace(n=n, key=key, dim=None, instance=None, spec=SimpleNamespace(family="random_ising", label=key))


def test_plan_resolves_the_budget_per_instance_and_keys_runs_by_it():
    campaign = parse_campaign(CAMPAIGN, path="b.toml")
    (spec,) = campaign.solvers
    assert spec.label == "descent" and spec.time_limit is None and set(spec.per_n) == {"time_limit", "restarts"}
    plan = plan_runs(campaign, [_prepared(3, "small"), _prepared(6, "large")])
    settings = {(t["instance_key"], t["seed"]): (t["time_limit"], t["hard_limit"], t["key_params"]) for t in plan.tasks}
    assert settings[("small", 0)] == (0.4, hard_limit(0.4), {"restarts": 2})
    assert settings[("large", 1)] == (0.5, hard_limit(0.5), {"restarts": 5})
    assert {t["solver"] for t in plan.tasks} == {"descent"}  # one label at every size
    assert len({t["run_key"] for t in plan.tasks}) == 4 and not plan.not_applicable


def test_each_stored_run_records_the_budget_it_got(tmp_path):
    campaign = parse_campaign(CAMPAIGN, path="b.toml")
    with ResultStore(tmp_path / "b.sqlite") as store:
        outcome = run_campaign(campaign, store, LocalExecutor(1), progress=False)
        runs = store.runs()
    assert outcome.ran == outcome.total == 4 and outcome.not_applicable == 0
    got = sorted((r["n"], r["seed"], r["time_limit"], r["params"]["restarts"]) for r in runs)
    assert got == [(3, 0, 0.4, 2), (3, 1, 0.4, 2), (6, 0, 0.5, 5), (6, 1, 0.5, 5)]
    assert all(r["status"] == "ok" and math.isfinite(r["energy"]) for r in runs)
