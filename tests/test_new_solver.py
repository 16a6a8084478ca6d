"""`qubo-bench new-solver NAME` writes a plugin package that passes the conformance kit as written."""

from qubo_bench.cli import main
from solvers.registry import make_solver
from solvers.testing import check_conformance


def test_the_template_passes_the_kit_and_runs_from_its_file(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["new-solver", "tmpl-descent"]) == 0
    written = capsys.readouterr().out
    for path in ("pyproject.toml", "README.md", "tmpl_descent/solver.py", "tests/test_conformance.py"):
        assert f"tmpl-descent/{path}" in written
    pyproject = (tmp_path / "tmpl-descent" / "pyproject.toml").read_text()
    assert '[project.entry-points."qubo_bench.solvers"]\ntmpl-descent = "tmpl_descent.solver:TmplDescentSolver"' in pyproject
    solver = make_solver("tmpl-descent/tmpl_descent/solver.py:TmplDescentSolver", restarts=4)
    assert solver.label == "tmpl-descent[restarts=4]"
    check_conformance(solver)


def test_new_solver_refuses_bad_names_and_existing_directories(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "taken").mkdir()
    assert main(["new-solver", "taken"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert main(["new-solver", "Bad_Name"]) == 2
    assert "lower-case letters" in capsys.readouterr().err
    assert list((tmp_path / "taken").iterdir()) == []
