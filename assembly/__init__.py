"""Assembly of the Dirichlet-energy matrix Q from patch geometry (MATH.md), numba kernels + validating API.

- ``boundary_matrix_3d`` / ``boundary_matrix_2d``: the boundary method (default), with ε and Λ;
- ``facet_quadrature_matrix``: the paper's facet-pair quadrature (baseline, cross-check);
- ``winding_numbers``, ``patch_winding_numbers``, ``solid_angles``;
- ``memory_estimate``: bytes the boundary method needs, for callers to check before assembling.

The package depends on numpy and numba only; energy evaluation (E(s) = sᵀQs + hᵀs + offset) is
``solvers.problem.ising_energy``.
"""

from assembly.boundary import (
    CoincidentPairs,
    EnergyMatrix,
    absolute_eps,
    check_eps,
    boundary_matrix_2d,
    boundary_matrix_3d,
    memory_estimate,
)
from assembly.constants import (
    BOUNDARY_ORDER_RANGE,
    DEFAULT_BOUNDARY_ORDER,
    DEFAULT_EPS_REL,
    DEFAULT_FAR_TOL,
    DEFAULT_QUADRATURE_ORDER,
    FAR_TOL_RANGE,
    MAX_EPS_REL,
    QUADRATURE_ORDER_RANGE,
)
from assembly.quadrature import facet_quadrature_matrix
from assembly.quadrature_rules import TRIANGLE_RULES, gauss_legendre, segment_rule, triangle_rule
from assembly.winding import patch_winding_numbers, solid_angles, winding_numbers

__all__ = [
    "EnergyMatrix",
    "CoincidentPairs",
    "absolute_eps",
    "check_eps",
    "boundary_matrix_3d",
    "boundary_matrix_2d",
    "facet_quadrature_matrix",
    "winding_numbers",
    "patch_winding_numbers",
    "solid_angles",
    "memory_estimate",
    "gauss_legendre",
    "segment_rule",
    "triangle_rule",
    "TRIANGLE_RULES",
    "DEFAULT_EPS_REL",
    "DEFAULT_FAR_TOL",
    "FAR_TOL_RANGE",
    "MAX_EPS_REL",
    "DEFAULT_BOUNDARY_ORDER",
    "DEFAULT_QUADRATURE_ORDER",
    "BOUNDARY_ORDER_RANGE",
    "QUADRATURE_ORDER_RANGE",
]
