"""Nothing a solver claims counts unless the harness checks it (issue 22): each misbehaviour of
tests/misbehaving_solvers.py is caught by the kit, and marked by `solve`, in the store and in the report."""

import json
import math
import sqlite3

import numpy as np
import pytest

from qubo_bench import scoring
from qubo_bench.campaign.prepared import random_ising_problem
from qubo_bench.cli import main
from solvers import formats
from solvers.harness import check_trace, overrun_seconds, overrun_slack, checked_solve
from solvers.params import ParameterError
from solvers.testing import check_conformance, check_time_limit_honoured

import misbehaving_solvers as bad

PROBLEM = random_ising_problem(6, seed=3)


# ------------------------------------------------------------------ the harness's verdicts


def test_made_up_read_energies_are_dropped_and_give_no_read_metric():
    result = checked_solve(bad.MadeUpReads(), PROBLEM, seed=0)
    assert result.status == "ok" and "read_energies" not in result.info
    assert "without the spins of each read" in result.info["read_energies_dropped"]
    run_row = {"status": "ok", "wall_time": 1.0, "info": {"read_energies": [-1e9] * 10}}  # an old, unverified row
    assert all(math.isnan(v) for v in scoring.aggregation._per_read_statistics([run_row], -5.0, 1.0))


def test_reads_count_only_with_their_spins_and_recomputed_energies():
    from solvers.neal import NealSolver

    result = checked_solve(NealSolver(num_reads=4, num_sweeps=20), PROBLEM, seed=1)
    assert result.info["reads_verified"] and result.read_spins is None  # the energies are kept, not the array
    assert len(result.info["read_energies"]) == 4 and min(result.info["read_energies"]) == pytest.approx(result.energy)

    class LyingReads(bad.MadeUpReads):
        name = "lying-reads"

        def solve(self, problem, *, time_limit=None, seed=None):
            claimed = super().solve(problem, time_limit=time_limit, seed=seed)
            claimed.read_spins = np.ones((10, problem.n), np.int8)
            return claimed

    lying = checked_solve(LyingReads(), PROBLEM, seed=0)
    assert lying.status == "failed" and "10 of its 10 per-read energies differ" in lying.info["error"]


def test_bad_traces_are_dropped_with_the_reason():
    result = checked_solve(bad.BadTrace(), PROBLEM, seed=0)
    assert result.status == "ok" and result.trace == []
    assert result.info["trace_dropped"].startswith("the trace was dropped: ")
    e = PROBLEM.energy(np.ones(6))
    assert check_trace([(0.1, e + 1), (0.2, e)], wall_time=1.0, energy=e, tol=1e-9) is None
    assert "not finite" in check_trace([(0.1, math.inf)], wall_time=1.0, energy=e, tol=1e-9)
    assert "not ordered" in check_trace([(0.2, e), (0.1, e)], wall_time=1.0, energy=e, tol=1e-9)
    assert "after the run's end" in check_trace([(2.0, e)], wall_time=1.0, energy=e, tol=1e-9)
    assert "below the final energy" in check_trace([(0.1, e - 1)], wall_time=1.0, energy=e, tol=1e-9)


@pytest.mark.parametrize(("solver", "words"), [(bad.LowEnergy(), "but its spins' energy is"),
                                                (bad.NanEnergy(), "reported energy nan, not a finite number")])
def test_false_energies_fail_the_run(solver, words):
    result = checked_solve(solver, PROBLEM, seed=0)
    assert result.status == "failed" and words in result.info["error"]
    assert result.energy == pytest.approx(PROBLEM.energy(np.ones(6)))  # the recomputed one, kept for diagnosis


def test_the_overrun_rule_is_ten_percent_plus_one_second():
    assert overrun_slack(2.0) == pytest.approx(1.2)
    assert overrun_seconds(3.1, 2.0) is None and overrun_seconds(3.3, 2.0) == pytest.approx(1.3)
    assert overrun_seconds(1e9, None) is None


# ------------------------------------------------------------------ the conformance kit


@pytest.mark.parametrize(("solver", "words"), [
    (bad.MadeUpReads(), "without the spins of each read"),
    (bad.BadTrace(), "the trace was dropped"),
    (bad.LowEnergy(), "but its spins' energy is"),
    (bad.NanEnergy(), "reported energy nan, not a finite number"),
])
def test_the_kit_catches_each_lie(solver, words):
    with pytest.raises(AssertionError, match=words):
        check_conformance(solver)


def test_the_kit_catches_a_solver_running_three_times_its_limit():
    with pytest.raises(AssertionError, match="ran 1.[89].* s with time_limit=0.6 s"):
        check_time_limit_honoured(bad.Sleeper(factor=3.0))


def test_the_kit_raises_assertion_errors_only():
    class Crashing(bad.MadeUpReads):
        name = "crashing"

        def _solve(self, problem, *, seed, deadline):
            raise ZeroDivisionError("deliberate")

    with pytest.raises(AssertionError, match="crashing: check_spins_shape_and_values raised ZeroDivisionError"):
        check_conformance(Crashing())


# ------------------------------------------------------------------ solve


@pytest.fixture
def problem_file(tmp_path):
    path = tmp_path / "p.npz"
    formats.write_energy_npz(path, PROBLEM)
    return str(path)


@pytest.mark.parametrize(("cls", "words"), [("LowEnergy", "but its spins' energy is"),
                                             ("NanEnergy", "not a finite number")])
def test_solve_exits_2_with_one_line_on_a_false_energy(problem_file, capsys, cls, words):
    assert main(["solve", problem_file, "--solver", f"misbehaving_solvers:{cls}"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("qubo-bench: error: ") and err.count("\n") == 1 and "failed" in err and words in err


def test_solve_always_has_a_hard_limit(problem_file, monkeypatch, capsys):
    from qubo_bench.sandbox import limits, one_off

    seen = {}

    def fake(problem, name, params, **kwargs):
        seen.update(kwargs)
        return {"status": "error", "message": "not run"}

    monkeypatch.setattr(one_off, "solve_in_sandbox", fake)
    assert main(["solve", problem_file, "--solver", "exhaustive"]) == 2
    assert seen["hard_limit"] == limits.NO_TIME_LIMIT_HARD_LIMIT == 600.0 and seen["time_limit"] is None
    assert main(["solve", problem_file, "--solver", "exhaustive", "--time-limit", "3"]) == 2
    assert seen["hard_limit"] == limits.hard_limit(3.0)


def test_bound_refuses_a_solver_that_lies(problem_file, capsys):
    assert main(["bound", problem_file, "--solver", "misbehaving_solvers:NanEnergy"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a finite number" in err


def test_solve_warns_of_overruns_and_dropped_claims(problem_file, capsys):
    assert main(["solve", problem_file, "--solver", "misbehaving_solvers:Sleeper", "--time-limit", "0.05",
                 "--param", "factor=0", "--param", "extra=1.2", "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["info"]["overrun_seconds"] > 1.0
    assert err.count("\n") == 1 and "warning: HarnessWarning" in err and "--time-limit 0.05" in err
    assert main(["solve", problem_file, "--solver", "misbehaving_solvers:BadTrace"]) == 0
    assert "the trace was dropped" in capsys.readouterr().err


# ------------------------------------------------------------------ campaign, store and report

CAMPAIGN = """
[campaign]
name = "liars"
time_limit = 0.05

[[instances]]
family = "random_ising"
params = { n = 6 }

[[solvers]]
name = "campaign_solvers:InstantSolver"

[[solvers]]
name = "misbehaving_solvers:MadeUpReads"

[[solvers]]
name = "misbehaving_solvers:BadTrace"

[[solvers]]
name = "misbehaving_solvers:LowEnergy"
repetitions = 2

[[solvers]]
name = "misbehaving_solvers:NanEnergy"

[[solvers]]
name = "misbehaving_solvers:Sleeper"
params = { factor = 0.0, extra = 1.2 }
"""


def test_campaign_store_and_report_mark_every_misbehaviour(tmp_path, capsys):
    toml, db, out = tmp_path / "liars.toml", tmp_path / "liars.sqlite", tmp_path / "report"
    toml.write_text(CAMPAIGN)
    assert main(["run", str(toml), "--db", str(db), "--quiet", "--workers", "2"]) == 0
    err = capsys.readouterr().err
    assert "low-energy: 2 failed runs: failed the harness's checks" in err
    assert "sleeper[factor=0.0,extra=1.2]: 1 of 1 runs over their time limit" in err
    with sqlite3.connect(db) as conn:
        rows = {solver.split("[")[0]: (status, message, json.loads(info or "{}")) for solver, status, message, info in
                conn.execute("SELECT solver, status, message, info FROM runs")}
    assert rows["instant"][0] == "ok"
    assert rows["low-energy"][0] == rows["nan-energy"][0] == "failed"
    assert "not a finite number" in rows["nan-energy"][1]
    assert "read_energies_dropped" in rows["made-up-reads"][2] and "read_energies" not in rows["made-up-reads"][2]
    assert "trace_dropped" in rows["bad-trace"][2]
    assert rows["sleeper"][2]["overrun_seconds"] > 1.0
    assert main(["report", "--db", str(db), "-o", str(out), "--no-gallery"]) == 0
    readme = (out / "README.md").read_text()
    assert "Runs that did not count, or counted with a flag, per solver." in readme
    assert "Distinct failure messages per solver, with their counts." in readme
    problems = {r["solver"].split("[")[0]: r for r in _csv(out / "tables" / "run_problems.csv")}
    assert problems["low-energy"]["failed"] == "2" and problems["nan-energy"]["failed"] == "1"
    assert problems["sleeper"]["overruns"] == "1" and problems["bad-trace"]["traces_dropped"] == "1"
    assert problems["made-up-reads"]["reads_dropped"] == "1" and "instant" not in problems
    messages = _csv(out / "tables" / "failure_messages.csv")
    low = [m for m in messages if m["solver"] == "low-energy"]
    assert len(low) == 1 and low[0]["count"] == "2" and "but its spins' energy is" in low[0]["message"]


def _csv(path):
    import csv

    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# ------------------------------------------------------------------ parameters from type hints


@pytest.mark.parametrize(("value", "words"), [
    ("abc", "parameter restarts must be an integer, got 'abc'"),
    (-3, "parameter restarts must be ≥ 1, got -3"),
    (True, "parameter restarts must be an integer, got True"),
    (99999999999999999999, "parameter restarts must be ≤ 2147483647"),
])
def test_hinted_parameters_are_refused_with_their_name(value, words):
    with pytest.raises(ParameterError, match=words):
        bad.GreedyFlip(restarts=value)


def test_hinted_parameters_are_normalised():
    solver = bad.GreedyFlip(restarts=4.0, scale=2, note=None)
    assert solver.restarts == 4 and isinstance(solver.restarts, int) and solver.scale == 2.0
    assert solver.label == "greedy-flip[restarts=4,scale=2.0]"
    with pytest.raises(ParameterError, match="parameter polish must be true or false"):
        bad.GreedyFlip(polish=1)
    with pytest.raises(ParameterError, match="parameter note must be a string"):
        bad.GreedyFlip(note=3)


def test_solve_refuses_a_bad_parameter_before_any_work(capsys):
    assert main(["solve", "no-such-file.npz", "--solver", "misbehaving_solvers:GreedyFlip",
                 "--param", "restarts=abc"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "greedy-flip: parameter restarts must be an integer, got 'abc'" in err


# ------------------------------------------------------------------ loading plugins


PLUGIN = '''
import numpy as np
from solvers import Solver
from solvers.base import SolverOutput

class Plus(Solver):
    name = "plus"

    def __init__(self):
        pass

    def _solve(self, problem, *, seed, deadline):
        return SolverOutput(np.ones(problem.n, np.int8))
'''


@pytest.fixture
def plugin_dir(tmp_path, monkeypatch):
    (tmp_path / "here_plugin.py").write_text(PLUGIN)
    (tmp_path / "broken_plugin.py").write_text("raise ImportError('deliberately broken')\n")
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("target", ["here_plugin:Plus", "sub/../here_plugin.py:Plus"])
def test_plugins_load_from_the_current_directory_and_by_file(plugin_dir, problem_file, capsys, target):
    (plugin_dir / "sub").mkdir(exist_ok=True)
    from solvers.registry import make_solver

    assert make_solver(target).name == "plus"
    assert main(["bound", problem_file, "--solver", target, "--max-sweeps", "50"]) == 0
    assert "plus" in capsys.readouterr().out


@pytest.mark.parametrize(("target", "words"), [
    ("json:JSONDecoder", "is a class, not a solver"),
    ("os:getcwd", "is a builtin_function_or_method, not a solver"),
    ("broken_plugin:Plus", "importing broken_plugin failed: ImportError: deliberately broken"),
    ("misbehaving_solvers:RaisesInInit", "building it failed: ZeroDivisionError"),
    ("missing.py:Plus", "no such file missing.py"),
])
@pytest.mark.parametrize("command", ["solve", "bound"])
def test_non_solvers_and_broken_plugins_are_one_line(plugin_dir, problem_file, capsys, target, words, command):
    assert main([command, problem_file, "--solver", target]) == 2
    err = capsys.readouterr().err
    assert err.startswith("qubo-bench: error: ") and err.count("\n") == 1 and words in err, err


def test_orient_plans_with_a_plugin_solver(plugin_dir):
    from qubo_bench.orienters.solve_plan import plan_solver

    assert plan_solver(8, "here_plugin:Plus").stages[0][0] == "here_plugin:Plus"


@pytest.mark.parametrize(("table", "name", "words"), [
    ("solvers", "misbehaving_solvers:RaisesInInit", "building it failed"),
    ("solvers", "json:JSONDecoder", "is a class, not a solver"),
    ("orienters", "broken_plugin:Plus", "importing broken_plugin failed"),
    ("orienters", "here_plugin:Plus", "is a class, not an orienter"),
])
def test_run_refuses_a_broken_plugin_in_one_line(plugin_dir, capsys, table, name, words):
    (plugin_dir / "c.toml").write_text(f'[[instances]]\nfamily = "random_ising"\nparams = {{ n = 4 }}\n[[{table}]]\nname = "{name}"\n')
    assert main(["run", "c.toml", "--db", "c.sqlite"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("qubo-bench: error: ") and err.count("\n") == 1 and words in err, err
    assert not (plugin_dir / "c.sqlite").exists()
