"""`qubo-bench solve` runs the solver in the campaign's sandbox: hangs and crashes are one line."""

import pytest

from qubo_bench.campaign.prepared import random_ising_problem
from qubo_bench.sandbox.one_off import solve_in_sandbox
from qubo_bench.cli import main
from solvers import formats


@pytest.fixture
def problem_file(tmp_path):
    path = tmp_path / "p.npz"
    formats.write_energy_npz(path, random_ising_problem(5, seed=1))
    return path


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.startswith("qubo-bench: error: ") and err.count("\n") == 1, err
    return err


def test_a_solver_that_ignores_its_time_limit_is_killed_as_a_timeout(problem_file, capsys):
    code = main(["solve", str(problem_file), "--solver", "campaign_solvers:HangingSolver",
                 "--time-limit", "0.1", "--hard-limit", "1"])
    assert code == 2
    err = _one_error_line(capsys)
    assert "timed out" in err and "hard wall-clock limit 1 s" in err


def test_a_segfaulting_solver_is_one_error_line_not_a_dead_cli(problem_file, capsys):
    code = main(["solve", str(problem_file), "--solver", "campaign_solvers:SegfaultSolver"])
    assert code == 2
    err = _one_error_line(capsys)
    assert "killed by signal 11, SIGSEGV" in err


def test_solve_still_prints_the_result(problem_file, capsys):
    assert main(["solve", str(problem_file), "--solver", "exhaustive", "--time-limit", "30"]) == 0
    out = capsys.readouterr().out
    assert "status      ok" in out and "optimal     proven" in out


def test_solve_in_sandbox_returns_the_harness_result():
    problem = random_ising_problem(6, seed=2)
    outcome = solve_in_sandbox(problem, "exhaustive", {}, seed=0, time_limit=30.0, hard_limit=60.0)
    result = outcome["result"]
    assert outcome["status"] == "ok" and result.proven_optimal
    assert result.energy == problem.energy(result.spins)


@pytest.mark.parametrize("option", ["--time-limit", "--hard-limit", "--setup-limit"])
def test_limits_must_be_positive(problem_file, capsys, option):
    assert main(["solve", str(problem_file), "--solver", "exhaustive", option, "-1"]) == 2
    assert option in _one_error_line(capsys)
