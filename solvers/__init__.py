"""Solvers for Ising problems E(s) = sᵀQs + hᵀs + offset: interface, registry, built-ins."""

from solvers.problem import IsingProblem, ising_energies, ising_energy

__all__ = ["IsingProblem", "ising_energy", "ising_energies"]
