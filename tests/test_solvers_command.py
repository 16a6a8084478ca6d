"""The ``command`` solver: an external program (a script the tests write) through every input and output
format, the conformance kit, its failures as one-line run errors, ``solve`` and a campaign."""

import atexit
import json
import shlex
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from external_solver import SCRIPT
from qubo_bench.cli import main
from solvers import formats
from solvers.command import CommandSolver, parse_mqlib_output, parse_spins_text
from solvers.harness import checked_solve
from solvers.problem import sparsify
from solvers.testing import check_conformance, enumerate_minimum, random_problem

_DIRECTORY = Path(tempfile.mkdtemp(prefix="qb-external-solver-"))
atexit.register(shutil.rmtree, _DIRECTORY, True)
PROGRAM = _DIRECTORY / "external_solver.py"
PROGRAM.write_text(SCRIPT)


def command(input_format="mqlib", output="mqlib", *extra):
    words = [sys.executable, str(PROGRAM), "{problem}", "--format", input_format, "--output", output,
             "--time-limit", "{time_limit}", "--seed", "{seed}", *extra]
    return " ".join(shlex.quote(w) if "{" not in w else w for w in words)


def solver(input_format="mqlib", output="mqlib", *extra, **params):
    return CommandSolver(command=command(input_format, output, *extra), input=input_format, output=output, **params)


@pytest.mark.parametrize("input_format", ["mqlib", "orlib", "qubo", "npz", "bqm"])
def test_every_input_format_gives_the_optimum_and_a_believed_trace(input_format):
    problem = random_problem(9, seed=3, offset=1.25)
    optimum, _, _ = enumerate_minimum(problem)
    result = checked_solve(solver(input_format), problem, time_limit=5, seed=1, catch_errors=False)
    assert result.status == "ok" and abs(result.energy - optimum) <= 1e-9 * max(1.0, abs(optimum))
    # the program's own value, in its format's sign, maps back to the recomputed energy
    assert abs(result.info["program_energy"] - result.energy) <= 1e-9 and "program_energy_mismatch" not in result.info
    energies = [energy for _, energy in result.trace]
    assert energies and energies[-1] == pytest.approx(result.energy, abs=1e-9) and min(energies) >= result.energy
    assert all(t > 0 for t, _ in result.trace) and energies == sorted(energies, reverse=True)


@pytest.mark.parametrize("output,extra", [("spins", ()), ("spins", ("--zero-one",)), ("json", ()),
                                          ("json", ("--out", "{output_file}"))])
def test_every_output_form_is_read(output, extra):
    problem = random_problem(8, seed=4)
    optimum, _, _ = enumerate_minimum(problem)
    result = checked_solve(solver("npz", output, *extra), problem, time_limit=5, seed=0, catch_errors=False)
    assert result.energy == pytest.approx(optimum, abs=1e-9)
    assert bool(result.trace) == (output == "json")


def test_conformance_kit():
    check_conformance(solver("mqlib", "mqlib"))


@pytest.mark.parametrize("fail,message", [
    ("exit", "exited with status 3: the solver gave up"),
    ("short", "the program returned 7 values; the problem has 8 variables"),
    ("garbage", "cannot read the program's mqlib output: no MQLib result line"),
    ("hang", "killed after"),
])
def test_each_failure_is_that_run_s_error_in_one_line(fail, message):
    problem = random_problem(8, seed=5)
    result = checked_solve(solver("mqlib", "mqlib", "--fail", fail, grace=0.5), problem, time_limit=0.5, seed=0)
    assert result.status == "error" and result.spins.size == 0
    assert message in result.info["error"] and "\n" not in result.info["error"]


def test_missing_executable_and_bad_templates():
    problem = random_problem(4, seed=6)
    missing = CommandSolver(command="/no/such/solver {problem}", output="spins")
    result = checked_solve(missing, problem, seed=0)
    assert result.status == "error" and result.info["error"] == "CommandFailed: executable not found: /no/such/solver"
    for template, message in [("prog --seed {seed}", "must name the problem file with {problem}"),
                              ("prog {problem} {budget}", "unknown placeholder {budget}"),
                              ("prog '{problem}", "cannot split the command"),
                              ("", "parameter command is required")]:
        with pytest.raises(ValueError, match=message.replace("{", r"\{").replace("}", r"\}")):
            CommandSolver(command=template)
    with pytest.raises(ValueError, match="parameter input must be one of"):
        CommandSolver(command="prog {problem}", input="csv")


def test_parsers_refuse_what_they_cannot_read():
    with pytest.raises(ValueError, match="no solution"):
        parse_mqlib_output('1,BURER2002,"f",3,0.1,[3:0.05]\n')
    x, best, runtime, history = parse_mqlib_output('2,B,"a,b.txt",45607,1.0,[0:2e-06;45607:0.5]\n\nSolution:\n1 0 1\n')
    assert x.tolist() == [1, 0, 1] and best == 45607 and runtime == 1.0 and history == [(2e-06, 0.0), (0.5, 45607.0)]
    assert parse_spins_text("1 -1 +1").tolist() == [1, -1, 1] and parse_spins_text("0 1").tolist() == [-1, 1]
    for text in ("0 -1", "1 2", "a"):
        with pytest.raises(ValueError):
            parse_spins_text(text)


def test_sparse_problems_are_written_in_every_format():
    problem = sparsify(random_problem(9, seed=7), 0.6)
    optimum, _, _ = enumerate_minimum(problem)
    for input_format in ("mqlib", "qubo", "bqm"):  # the script reads dense .npz files only
        assert checked_solve(solver(input_format), problem, seed=0, catch_errors=False).energy == pytest.approx(optimum, abs=1e-9)


def test_solve_command_line(tmp_path, capsys):
    problem = random_problem(10, seed=8, kind="integer")
    path = tmp_path / "p.bqp"
    formats.write_orlib(path, [random_problem(5, seed=9, kind="integer"), problem])
    template = command("mqlib", "mqlib")
    assert main(["solve", str(path), "--index", "2", "--solver", "command", "--param", f"command={template}",
                 "--param", "input=mqlib", "--param", "output=mqlib", "--time-limit", "2", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["energy"] == enumerate_minimum(formats.read_orlib(path, index=2))[0] and payload["trace"]
    broken = command("mqlib", "mqlib", "--fail", "exit")
    assert main(["solve", str(path), "--index", "2", "--solver", "command", "--param", f"command={broken}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "exited with status 3" in err[0]


def test_campaign_with_command_solvers_loses_no_run(tmp_path):
    from qubo_bench.campaign.executors import LocalExecutor
    from qubo_bench.campaign.runner import run_campaign
    from qubo_bench.campaign.toml_schema import parse_campaign
    from qubo_bench.results.store import ResultStore

    good, bad = command("mqlib", "mqlib"), command("mqlib", "mqlib", "--fail", "exit")
    text = f"""
[campaign]
name = "programs"
time_limit = 1.0
seeds = [1, 2]

[[instances]]
family = "random_ising"
grid = {{ n = [6] }}

[[solvers]]
name = "command"
label = "script"
params = {{ command = {json.dumps(good)}, input = "mqlib", output = "mqlib" }}

[[solvers]]
name = "command"
label = "broken"
params = {{ command = {json.dumps(bad)}, input = "mqlib", output = "mqlib" }}
"""
    campaign = parse_campaign(text, path="programs.toml")
    with ResultStore(tmp_path / "r.sqlite") as store:
        run_campaign(campaign, store, LocalExecutor(1), progress=False)
        runs = store.runs()
    by_label = {}
    for row in runs:
        by_label.setdefault(row["solver"], []).append(row)
    assert sorted(by_label) == ["broken", "script"] and all(len(rows) == 2 for rows in by_label.values())
    assert all(r["status"] == "ok" and r["trace"] for r in by_label["script"])
    assert all(r["status"] == "error" and "exited with status 3" in r["message"] for r in by_label["broken"])
    assert np.isfinite([r["energy"] for r in by_label["script"]]).all()
