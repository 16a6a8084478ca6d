"""Registry: built-ins, entry-point plugins, unavailable solvers listed with the reason."""

import importlib.metadata
import importlib.util
import sys
import types

import numpy as np
import pytest

from qubo_bench.cli import main
from solvers import registry
from solvers.base import Solver, SolverOutput
from solvers.harness import checked_solve


class PluginSolver(Solver):
    """A plugin: all spins −1."""

    name = "plugin-down"

    def __init__(self, *, strength: float = 1.0):
        self.strength = strength

    def _solve(self, problem, *, seed, deadline):
        return SolverOutput(-np.ones(problem.n, np.int8))


@pytest.fixture
def fake_plugins(monkeypatch):
    module = types.ModuleType("fake_qubo_plugin")
    module.PluginSolver = PluginSolver
    module.NotASolver = object
    monkeypatch.setitem(sys.modules, "fake_qubo_plugin", module)
    group = registry.ENTRY_POINT_GROUP
    points = [
        importlib.metadata.EntryPoint("down", "fake_qubo_plugin:PluginSolver", group),
        importlib.metadata.EntryPoint("needs-missing", "qubo_bench_missing_dependency_xyz:Solver", group),
        importlib.metadata.EntryPoint("not-a-solver", "fake_qubo_plugin:NotASolver", group),
        importlib.metadata.EntryPoint("neal", "fake_qubo_plugin:PluginSolver", group),
    ]
    real = importlib.metadata.entry_points

    def entry_points(**kwargs):
        if kwargs.get("group") == group:
            return importlib.metadata.EntryPoints(points)
        return real(**kwargs)

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)


def test_builtins_are_listed_and_available():
    entries = {e.name: e for e in registry.list_solvers()}
    optional = {"gurobi": "gurobipy", "openjij-sqa": "openjij", "openjij-sa": "openjij"}  # extras gurobi, openjij
    for name in registry.BUILTIN_SOLVERS:
        assert entries[name].origin == "built-in"
        if name in optional and importlib.util.find_spec(optional[name]) is None:
            assert not entries[name].available and optional[name] in entries[name].reason
        else:
            assert entries[name].available, entries[name].reason
    assert entries["neal"].parameters == {"num_reads": 100, "num_sweeps": 1000, "beta_range": None,
                                          "max_sweep_work": 2e9, "engine": "by-size"}
    assert registry.make_solver("spectral", polish=True).polish is True
    assert registry.get_solver("exhaustive", max_n=10).max_n == 10


def test_plugins_from_entry_points(fake_plugins):
    entries = {e.name: e for e in registry.list_solvers()}
    assert entries["down"].available and entries["down"].origin == "plugin"
    solver = registry.make_solver("down", strength=2.0)
    assert solver.solve(registry_problem()).spins.tolist() == [-1, -1, -1]
    # the harness reports the canonical twin (h = 0: s₀ = +1)
    assert checked_solve(solver, registry_problem()).spins.tolist() == [1, 1, 1]
    missing = entries["needs-missing"]
    assert not missing.available and "qubo_bench_missing_dependency_xyz" in missing.reason
    assert not entries["not-a-solver"].available and "not a solvers.Solver subclass" in entries["not-a-solver"].reason
    assert registry.solver_info("neal").origin == "built-in"  # a plugin cannot shadow a built-in
    clashes = [e for e in registry.list_solvers() if e.name == "neal" and e.origin.startswith("plugin")]
    assert clashes and "already taken" in clashes[0].reason
    with pytest.raises(registry.SolverUnavailableError, match="needs-missing.*unavailable.*No module named"):
        registry.make_solver("needs-missing")


def registry_problem():
    from solvers.problem import IsingProblem

    return IsingProblem(np.eye(3))


def test_missing_builtin_dependency_is_reported(monkeypatch):
    monkeypatch.delitem(sys.modules, "solvers.cpsat", raising=False)
    for name in ("ortools", "ortools.sat", "ortools.sat.python", "ortools.sat.python.cp_model"):
        monkeypatch.setitem(sys.modules, name, None)  # makes "import ortools..." fail
    entry = registry.solver_info("cpsat")
    assert not entry.available and "ortools" in entry.reason
    with pytest.raises(ValueError, match="cpsat.*unavailable"):
        registry.make_solver("cpsat")


def test_unknown_solver_lists_the_known_ones():
    with pytest.raises(ValueError, match="unknown solver 'simplex'; known solvers: exhaustive, neal"):
        registry.make_solver("simplex")


def test_cli_lists_unavailable_plugins_with_reason(fake_plugins, capsys):
    assert main(["solvers"]) == 0
    out = capsys.readouterr().out
    assert "needs-missing" in out and "unavailable: ModuleNotFoundError" in out
    assert "strength=1.0" in out and "num_reads=100" in out
