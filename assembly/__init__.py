"""Assembly of the Dirichlet-energy matrix Q from patch geometry (MATH.md), numba kernels + validating API.

- ``boundary_matrix_3d`` / ``boundary_matrix_2d``: the boundary method (default), with ε and Λ;
- ``facet_quadrature_matrix``: the paper's facet-pair quadrature (baseline, cross-check);
- ``winding_numbers``, ``patch_winding_numbers``, ``solid_angles``;
- ``ising_energy`` / ``ising_energies``: E(s) = sᵀQs + hᵀs + offset (from ``solvers.problem``).
"""

from assembly.boundary import EnergyMatrix, absolute_eps, boundary_matrix_2d, boundary_matrix_3d
from assembly.constants import (
    BOUNDARY_ORDER_RANGE,
    DEFAULT_BOUNDARY_ORDER,
    DEFAULT_EPS_REL,
    DEFAULT_QUADRATURE_ORDER,
    QUADRATURE_ORDER_RANGE,
)
from assembly.quadrature import facet_quadrature_matrix
from assembly.quadrature_rules import TRIANGLE_RULES, gauss_legendre, segment_rule, triangle_rule
from assembly.winding import patch_winding_numbers, solid_angles, winding_numbers
from solvers.problem import ising_energies, ising_energy

__all__ = [
    "EnergyMatrix",
    "absolute_eps",
    "boundary_matrix_3d",
    "boundary_matrix_2d",
    "facet_quadrature_matrix",
    "winding_numbers",
    "patch_winding_numbers",
    "solid_angles",
    "ising_energy",
    "ising_energies",
    "gauss_legendre",
    "segment_rule",
    "triangle_rule",
    "TRIANGLE_RULES",
    "DEFAULT_EPS_REL",
    "DEFAULT_BOUNDARY_ORDER",
    "DEFAULT_QUADRATURE_ORDER",
    "BOUNDARY_ORDER_RANGE",
    "QUADRATURE_ORDER_RANGE",
]
