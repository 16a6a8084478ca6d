"""Quadrature rules on [0, 1] and on triangles, as flat arrays for the kernels.

Weights are normalized to sum to 1, so an integral is (length or area) × Σ wₖ f(xₖ).
Triangle points are barycentric coordinates (λ_a, λ_b, λ_c) of the vertices (a, b, c).
"""

from __future__ import annotations

from functools import lru_cache
from itertools import permutations

import numpy as np

from assembly._validate import integer_in_range
from assembly.constants import QUADRATURE_ORDER_RANGE

__all__ = ["gauss_legendre", "gauss_legendre_table", "segment_rule", "triangle_rule", "TRIANGLE_RULES", "DUNAVANT_DEGREES"]

#: Triangle rule families: "dunavant" (tabled, fewest points, degree ≤ 6), "gauss" (collapsed
#: Gauss–Legendre product, any degree), "auto" (Dunavant where tabled, else Gauss).
TRIANGLE_RULES = ("auto", "dunavant", "gauss")

# Dunavant (1985), "High degree efficient symmetrical Gaussian quadrature rules for the triangle":
# per degree, orbits (barycentric generator, weight); every distinct permutation of a generator
# is a point.
_DUNAVANT = {
    1: [((1 / 3, 1 / 3, 1 / 3), 1.0)],
    2: [((2 / 3, 1 / 6, 1 / 6), 1 / 3)],
    3: [((1 / 3, 1 / 3, 1 / 3), -27 / 48), ((0.6, 0.2, 0.2), 25 / 48)],
    4: [
        ((0.108103018168070, 0.445948490915965, 0.445948490915965), 0.223381589678011),
        ((0.816847572980459, 0.091576213509771, 0.091576213509771), 0.109951743655322),
    ],
    5: [
        ((1 / 3, 1 / 3, 1 / 3), 0.225),
        ((0.059715871789770, 0.470142064105115, 0.470142064105115), 0.132394152788506),
        ((0.797426985353087, 0.101286507323456, 0.101286507323456), 0.125939180544827),
    ],
    6: [
        ((0.501426509658179, 0.249286745170910, 0.249286745170910), 0.116786275726379),
        ((0.873821971016996, 0.063089014491502, 0.063089014491502), 0.050844906370207),
        ((0.053145049844817, 0.310352451033784, 0.636502499121399), 0.082851075618374),
    ],
}
DUNAVANT_DEGREES = tuple(sorted(_DUNAVANT))


@lru_cache(maxsize=None)
def gauss_legendre(n_points: int):
    """Gauss–Legendre rule on [0, 1], exact for polynomials of degree 2n − 1.

    Returns
    -------
    nodes : (n,) float64
    weights : (n,) float64, summing to 1
    """
    if n_points < 1:
        raise ValueError(f"a Gauss–Legendre rule needs at least 1 point, got {n_points}")
    x, w = np.polynomial.legendre.leggauss(int(n_points))
    nodes, weights = 0.5 * (x + 1.0), 0.5 * w
    nodes.setflags(write=False)
    weights.setflags(write=False)
    return nodes, weights


@lru_cache(maxsize=None)
def gauss_legendre_table(max_points: int):
    """Gauss–Legendre rules of 1..max_points points on [0, 1], padded into square tables.

    Returns
    -------
    nodes, weights : (max_points, max_points) float64
        Row n − 1 holds the n-point rule in its first n entries (zeros after).
    """
    nodes = np.zeros((max_points, max_points))
    weights = np.zeros((max_points, max_points))
    for n in range(1, max_points + 1):
        nodes[n - 1, :n], weights[n - 1, :n] = gauss_legendre(n)
    nodes.setflags(write=False)
    weights.setflags(write=False)
    return nodes, weights


def _check_degree(degree) -> int:
    return integer_in_range(degree, "quadrature order", QUADRATURE_ORDER_RANGE)


def segment_rule(degree: int):
    """The Gauss–Legendre rule on [0, 1] with the fewest points exact to ``degree``.

    Returns
    -------
    nodes : (K,) float64
    weights : (K,) float64, summing to 1
    """
    degree = _check_degree(degree)
    return gauss_legendre((degree + 2) // 2)


def triangle_rule(degree: int, rule: str = "auto"):
    """A triangle rule exact for polynomials of total degree ``degree``.

    Parameters
    ----------
    degree : int
        Polynomial degree of exactness, in ``QUADRATURE_ORDER_RANGE``.
    rule : {"auto", "dunavant", "gauss"}
        "dunavant" exists for degrees 1–6; "gauss" is the collapsed (Duffy) product of
        Gauss–Legendre rules, ⌈(d+2)/2⌉ × ⌈(d+1)/2⌉ points; "auto" takes Dunavant where tabled.

    Returns
    -------
    barycentric : (K, 3) float64
    weights : (K,) float64, summing to 1
    """
    degree = _check_degree(degree)
    if rule not in TRIANGLE_RULES:
        raise ValueError(f"unknown triangle rule {rule!r}; choose one of {', '.join(TRIANGLE_RULES)}")
    if rule == "dunavant" and degree not in _DUNAVANT:
        raise ValueError(
            f"Dunavant rules are tabled for degrees {DUNAVANT_DEGREES[0]}-{DUNAVANT_DEGREES[-1]}, "
            f"got {degree}; use rule='gauss'"
        )
    if rule == "dunavant" or (rule == "auto" and degree in _DUNAVANT):
        return _dunavant(degree)
    return _collapsed_gauss(degree)


@lru_cache(maxsize=None)
def _dunavant(degree: int):
    points, weights = [], []
    for generator, weight in _DUNAVANT[degree]:
        for perm in sorted(set(permutations(generator))):
            points.append(perm)
            weights.append(weight)
    return _frozen(np.array(points), np.array(weights))


@lru_cache(maxsize=None)
def _collapsed_gauss(degree: int):
    # (ξ, η) = (u, (1 − u) v) maps the unit square onto the triangle with Jacobian (1 − u); the
    # extra factor raises the degree in u by one, hence one more point in u.
    u, wu = gauss_legendre((degree + 3) // 2)
    v, wv = gauss_legendre((degree + 2) // 2)
    xi = np.repeat(u, len(v))
    eta = np.repeat(1.0 - u, len(v)) * np.tile(v, len(u))
    weights = 2.0 * np.repeat(wu * (1.0 - u), len(v)) * np.tile(wv, len(u))
    return _frozen(np.column_stack([1.0 - xi - eta, xi, eta]), weights)


def _frozen(points: np.ndarray, weights: np.ndarray):
    points = np.ascontiguousarray(points, dtype=np.float64)
    weights = np.ascontiguousarray(weights / weights.sum(), dtype=np.float64)
    points.setflags(write=False)
    weights.setflags(write=False)
    return points, weights
