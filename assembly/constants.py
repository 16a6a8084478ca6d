"""Tolerances and defaults of the assembly, kept in one place (MATH.md §5 for ε)."""

#: Default regularization length ε, relative to the bounding-box diagonal of the geometry.
#: Boundaries are treated as wires of radius ~ε: 1e-3 of the diagonal is far below the edge
#: length of any mesh we assemble densely (an icosphere of 10⁵ faces has edges ~ 4e-3 of its
#: diagonal), so distinct boundaries are not blurred together, while ln(1/ε) ≈ 6.9 keeps the
#: coincident-boundary terms dominant (the lexicographic order of MATH.md §5) without making Q
#: badly scaled. Separated patch pairs change only by O((ε/distance)²).
DEFAULT_EPS_REL = 1e-3

#: Two boundary pieces (3D segments, 2D endpoints) closer than this, relative to the
#: bounding-box diagonal, count as geometrically coincident for Λ (MATH.md §5).
COINCIDENCE_TOL_REL = 1e-9

#: Two segments are parallel when |d₁ × d₂| ≤ PARALLEL_SINE · |d₁||d₂|.
PARALLEL_SINE = 1e-10

#: Adaptive outer quadrature: a sub-interval of length ℓ is accepted once the softened distance
#: sqrt(D² + ε²) to the other segment is at least ADAPTIVE_ETA · ℓ. The nearest singularity of
#: the integrand then lies 2·ADAPTIVE_ETA half-lengths off the real axis, so an n-point
#: Gauss–Legendre rule errs by about (4.2)^(−2n): ~1e-10 for the default n = 8.
ADAPTIVE_ETA = 1.0

#: Bisection depth cap of the adaptive outer quadrature (reached only for ε ≲ 1e-15 · length).
MAX_SUBDIVISION_DEPTH = 50

#: Gauss–Legendre points per outer sub-interval of the boundary method: default and range.
DEFAULT_BOUNDARY_ORDER = 8
BOUNDARY_ORDER_RANGE = (2, 32)

#: Facet quadrature: polynomial degree of exactness of the rule on each facet: default, range.
DEFAULT_QUADRATURE_ORDER = 5
QUADRATURE_ORDER_RANGE = (1, 40)
