"""Solvers for Ising problems E(s) = sᵀQs + hᵀs + offset: interface, registry, built-ins.

The package namespace holds the interface only; built-in solvers live in their own modules
(``solvers.exhaustive``, ``solvers.neal``, ``solvers.cpsat``, ``solvers.spectral``,
``solvers.tabu``, ``solvers.steepest_descent``, ``solvers.dimod_solver``) and are reached through :mod:`solvers.registry`, so a missing
optional dependency only affects the solver that needs it.
"""

from solvers.params import ParameterError
from solvers.base import Deadline, Solver, SolverOutput, SolverSkipped
from solvers.harness import checked_solve
from solvers.problem import IsingProblem, ising_energies, ising_energy, sparsify
from solvers.registry import get_solver_class, list_solvers, make_solver
from solvers.result import STATUSES, Result

__all__ = [
    "IsingProblem",
    "ising_energy",
    "ising_energies",
    "sparsify",
    "Solver",
    "SolverOutput",
    "SolverSkipped",
    "Deadline",
    "ParameterError",
    "Result",
    "STATUSES",
    "checked_solve",
    "list_solvers",
    "get_solver_class",
    "make_solver",
]
